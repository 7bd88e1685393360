#!/bin/bash
# grainstate and LAMMPS on the identical dense frictional packing (Hertz-Mindlin, mu = 0.3), same step count
# and time step: particle-steps per second of each and their ratio.
#
#   bash bench/lammps_side_by_side.sh [--ranks R] [--steps N] [--sizes 4096,32768]
#
# R: LAMMPS MPI ranks and grainstate OpenMP threads (default 2; R = 1 compares LAMMPS serial with
# grainstate's serial backend). The packing is bench_dense_steps' (the LAMMPS anchor's protocol:
# shared/lammps/in.dense_hertz_mindlin), written as LAMMPS data files; LAMMPS runs
# bench/lammps/in.side_by_side (the anchor's pair style, skin, time step) from them.
set -euo pipefail
ranks=2 steps=2000 sizes=4096,32768
while [ $# -gt 0 ]; do
  case "$1" in
    --ranks) ranks=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --sizes) sizes=$2; shift 2 ;;
    *) echo "lammps_side_by_side: unknown option $1" >&2; exit 1 ;;
  esac
done
root=$(cd "$(dirname "$0")/.." && pwd)
bench=$root/build/bin/bench_dense_steps
command -v lmp > /dev/null || { echo "lammps_side_by_side: no lmp (Debian package lammps; tools/provision.sh installs it)" >&2; exit 1; }
[ -x "$bench" ] || { echo "lammps_side_by_side: build first (bash tools/setup.sh)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
if [ "$ranks" = 1 ]; then backend=serial; else backend=openmp; fi
OMP_NUM_THREADS=$ranks "$bench" --friction 0.3 --steps "$steps" --sizes "$sizes" --backends $backend \
  --lammps "$work" > "$work/grainstate.md" 2> "$work/grainstate.err"
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl_vader_single_copy_mechanism=none
echo "| beads | LAMMPS ranks | LAMMPS particle-steps/s | grainstate threads | grainstate particle-steps/s | ratio |"
echo "|---:|---:|---:|---:|---:|---:|"
for f in "$work"/packing_*.data; do
  n=${f##*packing_}; n=${n%.data}
  mpirun -np "$ranks" --bind-to core lmp -in "$root/bench/lammps/in.side_by_side" -var data "$f" -var steps "$steps" \
    -log "$work/log_$n.lammps" -screen none
  # "Loop time of T on R procs for S steps with N atoms" of the last (timed) run
  t=$(grep "^Loop time" "$work/log_$n.lammps" | tail -1 | awk '{print $4}')
  l=$(awk -v n="$n" -v s="$steps" -v t="$t" 'BEGIN { printf "%.3g", n * s / t }')
  g=$(awk -F'|' -v n="$n" '$2 + 0 == n { gsub(/ /, "", $9); print $9 }' "$work/grainstate.md")
  r=$(awk -v a="$g" -v b="$l" 'BEGIN { printf "%.2f", a / b }')
  echo "| $n | $ranks | $l | $ranks | $g | $r |"
done
