#!/usr/bin/env bash
# One-step set-up: Debian packages and Kokkos (tools/provision.sh), then configure and build.
#   bash tools/setup.sh                          # host build in build/ (OpenMP + Serial)
#   GRAINSTATE_CUDA=HOPPER90 bash tools/setup.sh # CUDA build in build-cuda/ (or GRAINSTATE_CUDA=auto on a GPU machine)
# Environment: GRAINSTATE_KOKKOS, GRAINSTATE_CUDA, GRAINSTATE_DEPS, Kokkos_ROOT (see provision.sh);
#              GRAINSTATE_BUILD_TYPE (Release), GRAINSTATE_BUILD_DIR (build, or build-cuda with GRAINSTATE_CUDA).
# The build folder is configured anew whenever the Kokkos it should use changes.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
kokkos=$(bash tools/provision.sh | tail -n1)
[ -n "$kokkos" ] || { echo "[setup] provisioning gave no Kokkos" >&2; exit 1; }
default_build=build
[ -n "${GRAINSTATE_CUDA:-}" ] && default_build=build-cuda
build="${GRAINSTATE_BUILD_DIR:-$default_build}"
args=(-S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE="${GRAINSTATE_BUILD_TYPE:-Release}" -DKokkos_ROOT="$kokkos")
if [ -x "$kokkos/bin/nvcc_wrapper" ] && grep -qsiE '^set\(Kokkos_DEVICES .*CUDA' "$kokkos"/lib*/cmake/Kokkos/KokkosConfigCommon.cmake; then
  args+=(-DCMAKE_CXX_COMPILER="$kokkos/bin/nvcc_wrapper")
  export NVCC_WRAPPER_DEFAULT_COMPILER="${NVCC_WRAPPER_DEFAULT_COMPILER:-g++}"
  command -v nvcc >/dev/null || export PATH="/usr/local/cuda/bin:$PATH"
fi
stamp="$build/.grainstate-kokkos"
if [ ! -f "$build/build.ninja" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$kokkos" ]; then
  rm -rf "$build/CMakeCache.txt" "$build/CMakeFiles"
  mkdir -p "$build"
  if ! cmake "${args[@]}" > "$build/configure.log" 2>&1; then
    cat "$build/configure.log" >&2
    echo "[setup] configure FAILED (log above, also in $build/configure.log)" >&2
    exit 1
  fi
  echo "$kokkos" > "$stamp"
fi
if ! cmake --build "$build" -j"$(nproc)" > "$build/build.log" 2>&1; then
  cat "$build/build.log" >&2
  echo "[setup] build FAILED (log above, also in $build/build.log)" >&2
  exit 1
fi
