#!/bin/bash
# Two settings of one scene, side by side: the scene's first stage runs a fixed number of steps under
# setting A, then under setting B, alternately, --repeat times, so that both see the same load of the
# machine. Each setting is a list of scene overrides (`--set` keys, space-separated). Prints, per run, the
# wall time and the particle-steps per second that the run reports (summary.json), then the best of each
# setting and the ratio B/A of every pair of runs next to each other in time.
#
#   bash bench/scene_side_by_side.sh --a 'numerics.sort_interval=0' --b 'numerics.sort_interval=10' \
#       [--scene scenes/procedure_A.toml] [--steps 150000] [--threads 2] [--repeat 3] [--out DIR]
#
# The trajectories of A and B may differ (e.g. at round-off): compare the throughputs, not the states.
set -euo pipefail
export LC_ALL=C  # printf and awk read and write numbers with a decimal point
root=$(cd "$(dirname "$0")/.." && pwd)
scene=$root/scenes/procedure_A.toml steps=150000 threads=2 repeat=3 out=out/side_by_side a="" b=""
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || { echo "scene_side_by_side: $1 needs a value" >&2; exit 1; }
  case "$1" in
    --scene) scene=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --a) a=$2; shift 2 ;;
    --b) b=$2; shift 2 ;;
    *) echo "scene_side_by_side: unknown option $1" >&2; exit 1 ;;
  esac
done
[ -n "$a" ] && [ -n "$b" ] || { echo "scene_side_by_side: give both settings, --a '...' and --b '...'" >&2; exit 1; }
for k in steps threads repeat; do
  [[ ${!k} =~ ^[1-9][0-9]*$ ]] || { echo "scene_side_by_side: --$k must be a positive whole number, not '${!k}'" >&2; exit 1; }
done
gs=${GRAINSTATE_BIN:-$root/build/bin/grainstate}  # GRAINSTATE_BIN: another build
[ -x "$gs" ] || { echo "scene_side_by_side: build first (bash tools/setup.sh)" >&2; exit 1; }
[ -f "$scene" ] || { echo "scene_side_by_side: --scene '$scene' does not exist" >&2; exit 1; }
mkdir -p "$out"

# the last value of a key in DIR/summary.json: the run's own, which the writer (keys in alphabetical order)
# puts after the per-stage values inside "stages"
total() { sed -n "s/.*\"$2\": *\([0-9.eE+-]*\).*/\1/p" "$1/summary.json" | tail -n 1; }
declare -A best=([A]=0 [B]=0)
pairs=""
echo "scene $scene, $steps steps, $threads threads; A: $a; B: $b"
for r in $(seq 1 "$repeat"); do
  for s in A B; do
    [ $s = A ] && set_=$a || set_=$b
    dir=$out/$s$r
    # shellcheck disable=SC2086  # the setting is a list of overrides
    "$gs" run "$scene" --out "$dir" --overwrite -q --threads "$threads" \
        --set stages.0.max_steps="$steps" $set_ > "$dir.txt" 2>&1 || { echo "run $s$r failed: $dir.txt" >&2; exit 1; }
    v=$(total "$dir" particle_steps_per_second)
    [ -n "$v" ] || { echo "run $s$r: no particle_steps_per_second in $dir/summary.json" >&2; exit 1; }
    wall=$(total "$dir" wall_seconds)
    printf '%s%d: %8.2f s  %.3g particle-steps/s\n' "$s" "$r" "$wall" "$v"
    best[$s]=$(awk -v x="$v" -v y="${best[$s]}" 'BEGIN { print (x > y ? x : y) }')
    [ $s = A ] && va=$v || pairs="$pairs $(awk -v x="$v" -v y="$va" 'BEGIN { printf "%.3f", x / y }')"
  done
done
printf 'best: A %.3g, B %.3g particle-steps/s; B/A %.3f; paired B/A:%s\n' "${best[A]}" "${best[B]}" \
    "$(awk -v x="${best[B]}" -v y="${best[A]}" 'BEGIN { print x / y }')" "$pairs"
