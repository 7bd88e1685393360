#!/usr/bin/env bash
# grainstate provisioning: Debian packages + a Kokkos with OpenMP (built once into a cache prefix).
#
#   bash tools/provision.sh            # idempotent; quiet when everything is present
#
# Environment:
#   GRAINSTATE_DEPS   cache prefix for built dependencies (default: $HOME/.cache/grainstate)
#   Kokkos_ROOT       use this Kokkos install instead of building one (e.g. a CUDA-enabled Kokkos >= 4.7)
#   GRAINSTATE_NO_APT=1  skip apt (for machines where packages are managed otherwise)
set -euo pipefail

DEPS="${GRAINSTATE_DEPS:-${HOME:-/root}/.cache/grainstate}"
KOKKOS_PREFIX="$DEPS/kokkos-openmp"
say() { echo "[provision] $*" >&2; }

PKGS=(build-essential cmake ninja-build pkg-config
      libeigen3-dev libsuitesparse-dev libopenblas0-pthread libhdf5-dev hdf5-tools libvtk9-dev
      libgtest-dev libgmock-dev libbenchmark-dev
      libtomlplusplus-dev libcli11-dev libfmt-dev nlohmann-json3-dev
      python3-matplotlib python3-h5py python3-numpy
      lammps openmpi-bin)

missing_pkgs() {
  local p
  for p in "${PKGS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
  done
}

as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }

if [ "${GRAINSTATE_NO_APT:-0}" != 1 ]; then
  mapfile -t MISSING < <(missing_pkgs)
  if [ "${#MISSING[@]}" -gt 0 ]; then
    say "installing Debian packages: ${MISSING[*]}"
    as_root apt-get update -qq
    DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq --no-install-recommends "${MISSING[@]}" >/dev/null
  fi
fi

# ---- Kokkos -------------------------------------------------------------------------------------
# A user-supplied Kokkos wins. Otherwise we need one with OpenMP: Debian's binary libtrilinos-kokkos-dev
# is Serial-only, so we build Debian's trilinos *source* package's packages/kokkos.
if [ -n "${Kokkos_ROOT:-}" ]; then
  say "using Kokkos_ROOT=$Kokkos_ROOT"
  exit 0
fi
if [ -f "$KOKKOS_PREFIX/.grainstate-ok" ]; then
  exit 0
fi

say "building Kokkos (OpenMP + Serial) from Debian's trilinos source package into $KOKKOS_PREFIX"
SRC_LIST=/etc/apt/sources.list.d/grainstate-deb-src.sources
if ! apt-get source --print-uris trilinos >/dev/null 2>&1 || \
   [ -z "$(apt-get source --print-uris -qq trilinos 2>/dev/null)" ]; then
  # Derive deb-src entries from the machine's own deb822 / one-line sources; never edit them.
  tmp=$(mktemp)
  for f in /etc/apt/sources.list.d/*.sources; do
    [ -f "$f" ] || continue
    grep -q '^Types:.*\bdeb\b' "$f" || continue
    sed -e 's/^Types:.*/Types: deb-src/' "$f" >> "$tmp"; echo >> "$tmp"
  done
  if [ -f /etc/apt/sources.list ]; then
    grep -E '^deb ' /etc/apt/sources.list | sed -e 's/^deb /deb-src /' > "$tmp.list" || true
  fi
  if [ -s "$tmp" ]; then as_root cp "$tmp" "$SRC_LIST"; fi
  if [ -s "$tmp.list" ]; then as_root cp "$tmp.list" "${SRC_LIST%.sources}.list"; fi
  rm -f "$tmp" "$tmp.list"
  as_root apt-get update -qq
fi

work="$DEPS/src"
mkdir -p "$work"
cd "$work"
if ! ls trilinos_*.orig.tar.* >/dev/null 2>&1; then
  apt-get source --download-only -qq trilinos >/dev/null
fi
tarball=$(ls trilinos_*.orig.tar.* | head -n1)
rm -rf kokkos-src && mkdir kokkos-src
# Extract only packages/kokkos (the tarball has one top-level folder).
top=$( (tar -tf "$tarball" 2>/dev/null || true) | head -n1 | cut -d/ -f1)
[ -n "$top" ] || { say "cannot read $work/$tarball"; exit 1; }
tar -xf "$tarball" -C kokkos-src --strip-components=3 "$top/packages/kokkos"
[ -f kokkos-src/CMakeLists.txt ] || { say "no packages/kokkos in $tarball"; exit 1; }
rm -rf kokkos-build
cmake -S kokkos-src -B kokkos-build -G Ninja \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$KOKKOS_PREFIX" \
  -DCMAKE_CXX_STANDARD=17 -DKokkos_ENABLE_OPENMP=ON -DKokkos_ENABLE_SERIAL=ON \
  -DKokkos_ENABLE_TESTS=OFF -DKokkos_ENABLE_EXAMPLES=OFF -DBUILD_SHARED_LIBS=OFF >/dev/null
cmake --build kokkos-build -j"$(nproc)" >/dev/null
cmake --install kokkos-build >/dev/null
rm -rf kokkos-build kokkos-src
touch "$KOKKOS_PREFIX/.grainstate-ok"
say "Kokkos installed in $KOKKOS_PREFIX"
