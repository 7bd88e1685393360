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
      lammps openmpi-bin libopenmpi-dev)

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
work="$DEPS/src"
source "$(dirname "${BASH_SOURCE[0]}")/kokkos_source.sh"
kokkos_source "$work" kokkos-src
cd "$work"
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
