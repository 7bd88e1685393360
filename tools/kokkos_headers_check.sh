#!/usr/bin/env bash
# Compile check against Debian unstable's binary Kokkos 5.2.2 (libkokkos-dev: OpenMP only, no Serial backend,
# C++20): configures grainstate against it and compiles every object file of every target, tests and
# benchmarks included, without linking (Debian unstable's libkokkoscore needs a newer C library than Debian 12's).
#
#   bash tools/kokkos_headers_check.sh     # after tools/provision.sh (Debian packages); CI runs it
#
# What it proves: grainstate's code compiles against Kokkos 5.x in C++20, and against a Kokkos without the Serial
# backend (every use of a backend is behind its KOKKOS_ENABLE_* guard); nvcc-free. Warnings in grainstate's own
# files fail it. The packages' SHA-256 are recorded below: a package whose checksum differs fails the check; a
# Debian unstable that no longer lists the version skips it, saying what to record.
# Environment: GRAINSTATE_DEPS (as provision.sh), GRAINSTATE_HEADERS_CHECK_DIR (build-kokkos5-headers).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
say() { echo "[kokkos5-check] $*" >&2; }
DEPS="${GRAINSTATE_DEPS:-${HOME:-/root}/.cache/grainstate}"
export GRAINSTATE_DEPS="$DEPS"
source tools/debian_archive.sh
BUILD="${GRAINSTATE_HEADERS_CHECK_DIR:-build-kokkos5-headers}"
[ "$(dpkg --print-architecture 2>/dev/null)" = amd64 ] || { say "the recorded packages are amd64's: check skipped"; exit 0; }

version=5.2.2-2
prefix="$DEPS/kokkos-5.2.2-debian-binary"
if [ ! -f "$prefix/.grainstate-ok" ]; then
  rm -rf "$prefix" && mkdir -p "$prefix"
  while read -r pkg sha; do
    file="${pkg}_${version}_amd64.deb"
    if ! debian_fetch binary "$pkg" "$version" unstable "$file" "$sha" "$DEPS/deb" 2> "$DEPS/headers-fetch.err"; then
      cat "$DEPS/headers-fetch.err" >&2
      if grep -q "no longer lists" "$DEPS/headers-fetch.err"; then
        # Debian keeps only the newest version in unstable: the check cannot run until the new one is recorded
        say "SKIPPED: Debian unstable has moved past Kokkos $version; record its new libkokkos-dev and libkokkos" \
            "packages (version, SHA-256) in tools/kokkos_headers_check.sh"
        exit 0
      fi
      say "cannot get $file (above)"
      exit 1
    fi
    dpkg-deb -x "$DEPS/deb/$file" "$prefix"
  done <<'EOF'
libkokkos-dev 4a8f580267c100400c53cad45b5b7962cf0343df0fe7b1ab00ffcbd0f929d1a7
libkokkos5.2 ce9e61d3492985948dd29dfee58315fa629ac6b93fd66c77c6b22ce3ead06d11
EOF
  # Unpacked outside /usr, Debian's libkokkos-dev 5.2.2-2 needs two changes to configure: its targets name
  # /usr/include/kokkos by absolute path (made relative to the unpacked prefix), and two static libraries it does
  # not ship (algorithms and simd, whose code is in the headers; empty archives stand in). Nothing is linked.
  lib="$prefix/usr/lib/x86_64-linux-gnu"
  sed -i 's|"/usr/include/kokkos"|"${_IMPORT_PREFIX}/include/kokkos"|' "$lib/cmake/Kokkos/KokkosTargets.cmake"
  for a in libkokkosalgorithms.a libkokkossimd.a; do [ -f "$lib/$a" ] || ar rc "$lib/$a"; done
  touch "$prefix/.grainstate-ok"
fi

say "configuring against Debian's Kokkos $version (OpenMP only) into $BUILD"
start=$(date +%s)
rm -rf "$BUILD/CMakeCache.txt" "$BUILD/CMakeFiles"
mkdir -p "$BUILD"
# Executables are "linked" by touch: every object file of every target compiles, nothing links.
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DKokkos_ROOT="$prefix/usr" \
  -DCMAKE_CXX_LINK_EXECUTABLE="touch <TARGET>" -DGRAINSTATE_DISCOVER_AT_TEST=ON > "$BUILD/configure.log" 2>&1 ||
  { cat "$BUILD/configure.log" >&2; say "configure FAILED"; exit 1; }
grep -q 'grainstate: Kokkos 5\.2\.2 devices: OPENMP, C++20' "$BUILD/configure.log" ||
  { cat "$BUILD/configure.log" >&2; say "configured with another Kokkos, backend set or standard"; exit 1; }
if ! cmake --build "$BUILD" -j"$(nproc)" > "$BUILD/build.log" 2>&1; then
  grep -v '^\[' "$BUILD/build.log" | head -n 80 >&2 || true
  say "compile FAILED (log: $BUILD/build.log)"
  exit 1
fi
objects=$(find "$BUILD" -name '*.o' | wc -l)
[ "$objects" -gt 20 ] || { say "only $objects object files compiled"; exit 1; }
ours=$(grep -E "^($here/)?(kernels|src|analysis|tests|bench)/[^:]*:[0-9]+:[0-9]+: warning" "$BUILD/build.log" | sort -u || true)
if [ -n "$ours" ]; then
  echo "$ours" >&2
  say "warnings in grainstate's code against Kokkos $version (above; log: $BUILD/build.log)"
  exit 1
fi
say "OK: $objects object files of every target compiled against Kokkos $version (OpenMP, no Serial," \
    "C++20) in $(( $(date +%s) - start )) s; not linked"
