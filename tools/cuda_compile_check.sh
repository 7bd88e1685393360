#!/usr/bin/env bash
# CUDA compile check: the set-up's own CUDA build (GRAINSTATE_CUDA=ARCH bash tools/setup.sh), every target,
# without running anything on a GPU.
#
#   bash tools/cuda_compile_check.sh        # needs nvcc; prints "skipped" and exits 0 without it
#
# What it proves: the kernels hold no host-only code (nvcc compiles each Kokkos::Cuda instantiation of the
# pair loop, integrator, neighbour list and reductions for the device), the CMake set-up of a CUDA build
# (nvcc_wrapper, host-only sources, --fmad=false) works, nvcc warns about none of grainstate's files, and the
# CLI of a CUDA build lists cuda and, without a GPU, refuses to run with a one-line error and exit status 1.
# The Kokkos is the one set-up builds (tools/provision.sh), with CUDA, OpenMP and Serial, cached per architecture.
#
# Environment: GRAINSTATE_DEPS, GRAINSTATE_KOKKOS (as provision.sh), GRAINSTATE_CUDA_CHECK_DIR (build-cuda),
#              GRAINSTATE_CUDA_ARCH (a Kokkos architecture name, default AMPERE80).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
say() { echo "[cuda-check] $*" >&2; }

nvcc_bin="$(command -v nvcc || true)"
[ -n "$nvcc_bin" ] || { [ -x /usr/local/cuda/bin/nvcc ] && nvcc_bin=/usr/local/cuda/bin/nvcc; } || true
if [ -z "$nvcc_bin" ]; then
  say "no nvcc on this machine: CUDA compile check skipped"
  exit 0
fi
export PATH="$(dirname "$nvcc_bin"):$PATH"
say "$("$nvcc_bin" --version | tail -n 1)"
ARCH="${GRAINSTATE_CUDA_ARCH:-AMPERE80}"
BUILD="${GRAINSTATE_CUDA_CHECK_DIR:-build-cuda}"

say "GRAINSTATE_CUDA=$ARCH bash tools/setup.sh (into $BUILD)"
start=$(date +%s)
if ! env -u Kokkos_ROOT GRAINSTATE_CUDA="$ARCH" GRAINSTATE_BUILD_DIR="$BUILD" bash tools/setup.sh > "$BUILD.setup.log" 2>&1; then
  grep -v '^\[' "$BUILD.setup.log" | head -n 80 >&2 || true
  say "CUDA build FAILED (log: $BUILD.setup.log, $BUILD/build.log)"
  exit 1
fi
grep -h '^\[provision\]' "$BUILD.setup.log" >&2 || true
rm -f "$BUILD.setup.log"
grep -q 'grainstate: Kokkos .* devices: .*CUDA' "$BUILD/configure.log" ||
  { cat "$BUILD/configure.log" >&2; say "configured without CUDA"; exit 1; }
kokkos=$(sed -n -E 's/.*grainstate: Kokkos ([0-9.]+) devices: (.*)/\1 (\2)/p' "$BUILD/configure.log")
# nvcc's warnings about our own code (host calls from device code, ignored annotations, ...) fail the check;
# those inside Kokkos, Eigen or the system headers do not.
ours=$(grep -E "^($here/)?(kernels|src|analysis|tests|bench)/[^(:]*(\([0-9]+\)|:[0-9]+:[0-9]+:) warning" "$BUILD/build.log" | sort -u || true)
if [ -n "$ours" ]; then
  echo "$ours" >&2
  say "nvcc warned about grainstate's code (above; log: $BUILD/build.log)"
  exit 1
fi
# The CLI: `backends` lists cuda without starting Kokkos; a run with a GPU goes on, without one it stops with a
# one-line error and exit status 1 (not an abort).
"$BUILD/bin/grainstate" backends | grep -qx cuda || { say "'grainstate backends' lists no cuda"; exit 1; }
out=$(mktemp -d)
set +e
msg=$("$BUILD/bin/grainstate" run scenes/default.toml --out "$out/run" --backend cuda --stop-after 10 \
      --set sample.particles=50 output.progress_seconds=0 --quiet 2>&1); rc=$?
set -e
rm -rf "$out"
if nvidia-smi -L >/dev/null 2>&1; then
  [ "$rc" = 0 ] || [ "$rc" = 4 ] || { echo "$msg" >&2; say "a GPU is here but a short cuda run failed (rc $rc)"; exit 1; }
  say "OK: every target compiled for CUDA ($ARCH, Kokkos $kokkos) in $(( $(date +%s) - start )) s; a GPU is here:" \
      "run ctest --test-dir $BUILD"
else
  { [ "$rc" = 1 ] && [ "$(echo "$msg" | wc -l)" = 1 ] && echo "$msg" | grep -q '^error: cannot start Kokkos'; } ||
    { echo "$msg" >&2; say "without a GPU a cuda run must stop with a one-line error and exit status 1 (rc $rc)"; exit 1; }
  say "OK: every target compiled for CUDA ($ARCH, Kokkos $kokkos) in $(( $(date +%s) - start )) s; no GPU here, so" \
      "nothing ran (the CLI says: $(echo "$msg" | cut -c1-110)...)"
fi
