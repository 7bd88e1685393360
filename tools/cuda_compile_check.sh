#!/usr/bin/env bash
# CUDA compile check: builds every grainstate target for a CUDA GPU, without running anything.
#
#   bash tools/cuda_compile_check.sh        # needs nvcc; prints "skipped" and exits 0 without it
#
# What it proves: the kernels hold no host-only code (nvcc compiles each Kokkos::Cuda instantiation of the
# pair loop, integrator, neighbour list and reductions for the device), and the CMake set-up of a CUDA build
# (nvcc_wrapper, host-only sources, --fmad=false) works. What it cannot: run anything; a GPU is needed for that.
#
# The Kokkos it builds against is compile-only: Debian's Kokkos 3.4 (the trilinos source package that
# tools/kokkos_source.sh fetches) predates CUDA 13, and three small edits let it compile there: nvcc_wrapper's
# default architecture (CUDA 13 dropped sm_35), Kokkos' CUDA half type (cuda_fp16 changed; Kokkos then uses
# its portable half type), and cudaMemPrefetchAsync's CUDA 13 signature. Real CUDA builds use a Kokkos >= 4.7
# (README). The check's Kokkos goes to $GRAINSTATE_DEPS/kokkos-cuda-check, the build to build-cuda-check/.
#
# Environment: GRAINSTATE_DEPS (as provision.sh), GRAINSTATE_CUDA_CHECK_DIR (build-cuda-check),
#              GRAINSTATE_CUDA_ARCH (Kokkos 3.4 architecture option, default AMPERE80).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
say() { echo "[cuda-check] $*" >&2; }
as_root() { if [ "$(id -u)" = 0 ]; then "$@"; else sudo "$@"; fi; }
source tools/kokkos_source.sh

nvcc_bin="$(command -v nvcc || true)"
[ -n "$nvcc_bin" ] || { [ -x /usr/local/cuda/bin/nvcc ] && nvcc_bin=/usr/local/cuda/bin/nvcc; } || true
if [ -z "$nvcc_bin" ]; then
  say "no nvcc on this machine: CUDA compile check skipped"
  exit 0
fi
export PATH="$(dirname "$nvcc_bin"):$PATH"
say "$("$nvcc_bin" --version | tail -n 1)"

DEPS="${GRAINSTATE_DEPS:-${HOME:-/root}/.cache/grainstate}"
PREFIX="$DEPS/kokkos-cuda-check"
ARCH="${GRAINSTATE_CUDA_ARCH:-AMPERE80}"
BUILD="${GRAINSTATE_CUDA_CHECK_DIR:-build-cuda-check}"
export NVCC_WRAPPER_DEFAULT_COMPILER="${NVCC_WRAPPER_DEFAULT_COMPILER:-g++}"

env -u Kokkos_ROOT bash tools/provision.sh   # Debian packages (and the OpenMP Kokkos, if missing)

if [ ! -f "$PREFIX/.grainstate-ok-$ARCH" ]; then
  say "building a compile-only Kokkos 3.4 (CUDA $ARCH + Serial) into $PREFIX"
  work="$DEPS/src"
  kokkos_source "$work" kokkos-cuda-src
  cd "$work"
  rm -rf kokkos-cuda-build
  src=kokkos-cuda-src
  # The three edits; each is checked, so a different Kokkos fails here rather than later.
  sed -i 's/^default_arch="sm_35"/default_arch="sm_80"/' "$src/bin/nvcc_wrapper"
  grep -q '^default_arch="sm_80"' "$src/bin/nvcc_wrapper" || { say "edit 1 (nvcc_wrapper arch) failed"; exit 1; }
  half="$src/core/src/Cuda/Kokkos_Cuda_Half.hpp"
  sed -i 's/defined(KOKKOS_ARCH_MAXWELL52))$/defined(KOKKOS_ARCH_MAXWELL52)) \&\& 0/' "$half"
  grep -q 'MAXWELL52)) && 0$' "$half" || { say "edit 2 (CUDA half type) failed"; exit 1; }
  space="$src/core/src/Cuda/Kokkos_CudaSpace.cpp"
  sed -i 's/cudaMemPrefetchAsync(ptr, bytes, space.cuda_device(),/cudaMemPrefetchAsync(ptr, bytes, gs_loc, 0,/' "$space"
  sed -i 's/^\( *\)CUDA_SAFE_CALL(cudaMemPrefetchAsync(ptr, bytes, gs_loc/\1cudaMemLocation gs_loc{}; gs_loc.type = cudaMemLocationTypeDevice; gs_loc.id = space.cuda_device();\n\1CUDA_SAFE_CALL(cudaMemPrefetchAsync(ptr, bytes, gs_loc/' "$space"
  grep -q 'gs_loc.id = space.cuda_device();' "$space" || { say "edit 3 (cudaMemPrefetchAsync) failed"; exit 1; }
  cmake -S "$src" -B kokkos-cuda-build -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$PREFIX" \
    -DCMAKE_CXX_COMPILER="$work/$src/bin/nvcc_wrapper" -DCMAKE_CXX_STANDARD=17 \
    -DKokkos_ENABLE_CUDA=ON -DKokkos_ENABLE_CUDA_LAMBDA=ON -DKokkos_ENABLE_SERIAL=ON -DKokkos_ARCH_"$ARCH"=ON \
    -DKokkos_ENABLE_TESTS=OFF -DKokkos_ENABLE_EXAMPLES=OFF > kokkos-cuda-configure.log 2>&1 ||
    { cat kokkos-cuda-configure.log >&2; say "Kokkos configure FAILED"; exit 1; }
  cmake --build kokkos-cuda-build -j"$(nproc)" > kokkos-cuda-build.log 2>&1 ||
    { tail -n 60 kokkos-cuda-build.log >&2; say "Kokkos build FAILED (log: $work/kokkos-cuda-build.log)"; exit 1; }
  cmake --install kokkos-cuda-build > /dev/null
  rm -rf kokkos-cuda-build kokkos-cuda-src
  touch "$PREFIX/.grainstate-ok-$ARCH"
  cd "$here"
fi

say "configuring and building every target into $BUILD (nvcc_wrapper, Kokkos at $PREFIX)"
start=$(date +%s)
cmake -S . -B "$BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release -DKokkos_ROOT="$PREFIX" \
  -DCMAKE_CXX_COMPILER="$PREFIX/bin/nvcc_wrapper" > "$BUILD.configure.log" 2>&1 ||
  { cat "$BUILD.configure.log" >&2; say "configure FAILED"; exit 1; }
grep -q 'grainstate: Kokkos .* devices: .*CUDA' "$BUILD.configure.log" ||
  { cat "$BUILD.configure.log" >&2; say "configured without CUDA"; exit 1; }
rm -f "$BUILD.configure.log"
if ! cmake --build "$BUILD" -j"$(nproc)" > "$BUILD/build.log" 2>&1; then
  grep -v '^\[' "$BUILD/build.log" | head -n 80 >&2
  say "CUDA build FAILED (log: $BUILD/build.log)"
  exit 1
fi
# nvcc's warnings about our own code (host calls from device code, ignored annotations, ...) fail the check;
# those inside Kokkos, Eigen or the system headers do not.
ours=$(grep -E "^$here/(kernels|src|analysis|tests|bench)/[^(]*\([0-9]+\): warning" "$BUILD/build.log" | sort -u || true)
if [ -n "$ours" ]; then
  echo "$ours" >&2
  say "nvcc warned about grainstate's code (above; log: $BUILD/build.log)"
  exit 1
fi
# The one thing that runs: the CLI starts Kokkos. With a GPU it lists the cuda backend; without one it must stop
# with a one-line error and exit status 1 (not an abort).
set +e
backends=$("$BUILD/bin/grainstate" backends 2>&1); rc=$?
set -e
if [ "$rc" = 0 ]; then
  echo "$backends" | grep -qx cuda || { echo "$backends" >&2; say "a GPU is here but 'backends' lists no cuda"; exit 1; }
  say "OK: every target compiled for CUDA ($ARCH) in $(( $(date +%s) - start )) s; this machine has a GPU:" \
      "run ctest --test-dir $BUILD"
else
  { [ "$rc" = 1 ] && echo "$backends" | grep -q '^error: cannot start Kokkos'; } ||
    { echo "$backends" >&2; say "without a GPU 'grainstate backends' must fail with a clear error (rc $rc)"; exit 1; }
  say "OK: every target compiled for CUDA ($ARCH) in $(( $(date +%s) - start )) s; no GPU here, so nothing ran" \
      "(the CLI says: $(echo "$backends" | head -n 1 | cut -c1-100)...)"
fi
