#!/bin/bash
# grainstate and LAMMPS on the identical dense frictional packing (Hertz-Mindlin, mu = 0.3), same step count
# and time step: particle-steps per second of each and their ratio.
#
#   bash bench/lammps_side_by_side.sh [--ranks R] [--steps N] [--sizes 4096,32768] [--repeat K]
#
# R: LAMMPS MPI ranks and grainstate OpenMP threads (default 2; R = 1 compares LAMMPS serial with
# grainstate's serial backend). The packing is bench_dense_steps' (the protocol of the LAMMPS reference run:
# shared/lammps/in.dense_hertz_mindlin), written as LAMMPS data files; LAMMPS runs
# bench/lammps/in.side_by_side (the reference run's pair style, skin, time step) from them.
# K (default 1): for every size the two codes run alternately K times, so that each grainstate run has a
# LAMMPS run next to it in time (a shared machine's speed drifts by tens of per cent within minutes). The
# table gives the best run of each code, the ratio of the bests, and the lowest and highest ratio of a
# grainstate run to the LAMMPS run after it.
set -euo pipefail
ranks=2 steps=2000 sizes=4096,32768 repeat=1
while [ $# -gt 0 ]; do
  case "$1" in
    --ranks) ranks=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --sizes) sizes=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    *) echo "lammps_side_by_side: unknown option $1" >&2; exit 1 ;;
  esac
done
root=$(cd "$(dirname "$0")/.." && pwd)
bench=$root/build/bin/bench_dense_steps
command -v lmp > /dev/null || { echo "lammps_side_by_side: no lmp (Debian package lammps; tools/provision.sh installs it)" >&2; exit 1; }
[ -x "$bench" ] || { echo "lammps_side_by_side: build first (bash tools/setup.sh)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# One rank / one thread: both codes on core 0 (the two cores of a shared machine can differ by 1.5x for
# minutes: measured here, `taskset -c 0` against `-c 1`), so that the ratio compares the codes, not the cores.
if [ "$ranks" = 1 ]; then
  backend=serial
  if command -v taskset > /dev/null; then pin=(taskset -c 0) bind=none; else pin=() bind=core; fi
else
  backend=openmp pin=() bind=core
fi
[[ "$repeat" =~ ^[1-9][0-9]*$ ]] || { echo "lammps_side_by_side: --repeat must be a positive integer (got '$repeat')" >&2; exit 1; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
# one timed grainstate run of one size: "beads particle-steps/s" (beads: the tiled packing's, the nearest
# 4096 m^3); it also writes that packing's LAMMPS data file
grainstate_run() {
  OMP_NUM_THREADS=$ranks "${pin[@]}" "$bench" --friction 0.3 --steps "$steps" --sizes "$1" --backends $backend \
    --lammps "$work" --packing "$work/base.h5" --triad-mib 0 > "$work/grainstate.md" 2>> "$work/grainstate.err" ||
    { cat "$work/grainstate.err" >&2; exit 1; }
  # the particle-steps/s column, found by its header
  awk -F'|' '/particle-steps\/s/ { for (i = 1; i <= NF; i++) { h = $i; gsub(/ /, "", h); if (h == "particle-steps/s") col = i } next }
             col && $2 + 0 > 0 { b = $2; v = $col; gsub(/ /, "", b); gsub(/ /, "", v); print b, v }' "$work/grainstate.md" | tail -1
}
lammps_run() {
  "${pin[@]}" mpirun -np "$ranks" --bind-to "$bind" lmp -in "$root/bench/lammps/in.side_by_side" -var data "$work/packing_$1.data" \
    -var steps "$steps" -log "$work/log_$1.lammps" -screen none
  # "Loop time of T on R procs for S steps with N atoms" of the last (timed) run
  t=$(grep "^Loop time" "$work/log_$1.lammps" | tail -1 | awk '{print $4}')
  awk -v n="$1" -v s="$steps" -v t="$t" 'BEGIN { printf "%.3g", n * s / t }'
}
echo "| beads | LAMMPS ranks | LAMMPS particle-steps/s | grainstate threads | grainstate particle-steps/s | ratio | paired ratios ($repeat) |"
echo "|---:|---:|---:|---:|---:|---:|---|"
for n in ${sizes//,/ }; do
  gb=0 lb=0 rmin="" rmax=""
  for k in $(seq "$repeat"); do
    read -r beads g < <(grainstate_run "$n")
    l=$(lammps_run "$beads")
    gb=$(awk -v a="$g" -v b="$gb" 'BEGIN { print (a > b ? a : b) }')
    lb=$(awk -v a="$l" -v b="$lb" 'BEGIN { print (a > b ? a : b) }')
    r=$(awk -v a="$g" -v b="$l" 'BEGIN { printf "%.2f", a / b }')
    rmin=$(awk -v a="$r" -v b="${rmin:-$r}" 'BEGIN { print (a < b ? a : b) }')
    rmax=$(awk -v a="$r" -v b="${rmax:-$r}" 'BEGIN { print (a > b ? a : b) }')
  done
  echo "| $beads | $ranks | $(printf '%.3g' "$lb") | $ranks | $(printf '%.3g' "$gb") | $(awk -v a="$gb" -v b="$lb" 'BEGIN { printf "%.2f", a / b }') | $rmin – $rmax |"
done
echo
head -1 "$work/grainstate.md"   # the CPU and the kernels' fast path (build_features())
echo "$(lmp -h | grep -m1 '^Large-scale') | load after the runs: $(cut -d' ' -f1-3 /proc/loadavg)"
