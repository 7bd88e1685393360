#!/usr/bin/env bash
# One-step set-up: Debian packages and Kokkos (tools/provision.sh), then configure and build into build/.
#   bash tools/setup.sh
# Environment: Kokkos_ROOT (use your Kokkos, e.g. >= 4.7 with CUDA), GRAINSTATE_BUILD_TYPE (Release),
#              GRAINSTATE_BUILD_DIR (build), GRAINSTATE_DEPS (see provision.sh).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
bash tools/provision.sh
build="${GRAINSTATE_BUILD_DIR:-build}"
args=(-S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE="${GRAINSTATE_BUILD_TYPE:-Release}")
if [ -n "${Kokkos_ROOT:-}" ]; then
  args+=(-DKokkos_ROOT="$Kokkos_ROOT")
else
  args+=(-DCMAKE_PREFIX_PATH="${GRAINSTATE_DEPS:-${HOME:-/root}/.cache/grainstate}/kokkos-openmp")
fi
if [ ! -f "$build/build.ninja" ] || [ -n "${Kokkos_ROOT:-}" ]; then
  cmake "${args[@]}" >/dev/null
fi
if ! cmake --build "$build" -j"$(nproc)" > "$build/build.log" 2>&1; then
  cat "$build/build.log" >&2
  echo "[setup] build FAILED (log above, also in $build/build.log)" >&2
  exit 1
fi
