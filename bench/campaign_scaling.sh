#!/bin/bash
# Campaign scaling: one campaign of RUNS procedure-A preparations (seeds 1..RUNS, PARTICLES beads each, one
# thread per run), timed on this machine with --jobs 1 .. J and under mpirun with 1 .. R worker ranks (rank 0
# only schedules, so `mpirun -n r+1`). Every variant must give the same summaries; the script checks that.
#
#   bash bench/campaign_scaling.sh [--runs 16] [--particles 500] [--jobs 1,2] [--ranks 1,2] [--out DIR]
#
# Prints a table: variant, wall seconds, runs per minute, speed-up against the first variant.
set -euo pipefail
runs=16 particles=500 jobs=1,2 ranks=1,2 out=out/campaign_scaling
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs=$2; shift 2 ;;
    --particles) particles=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --ranks) ranks=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "campaign_scaling: unknown option $1" >&2; exit 1 ;;
  esac
done
root=$(cd "$(dirname "$0")/.." && pwd)
gs=${GRAINSTATE_BIN:-$root/build/bin/grainstate}  # GRAINSTATE_BIN: another build
[ -x "$gs" ] || { echo "campaign_scaling: build first (bash tools/setup.sh)" >&2; exit 1; }
rm -rf "$out"
mkdir -p "$out"
seeds=$(seq -s, 1 "$runs")
cat > "$out/scaling.toml" <<TOML
name = "scaling"
[[runs]]
name = "A"
scene = "$root/scenes/procedure_A.toml"
set = ["sample.particles=$particles"]
[runs.matrix]
"sample.seed" = [$seeds]
TOML
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
variants=()
for j in ${jobs//,/ }; do variants+=("jobs$j"); done
if command -v mpirun > /dev/null && "$gs" backends 2>/dev/null | grep -q "campaigns across MPI ranks: yes"; then
  for r in ${ranks//,/ }; do variants+=("ranks$r"); done
else
  echo "campaign_scaling: no mpirun or a build without MPI: local variants only" >&2
fi
echo "| variant | wall s | runs per minute | speed-up |"
echo "|---|---:|---:|---:|"
first=""
for v in "${variants[@]}"; do
  dir=$out/$v
  t0=$(date +%s.%N)
  case "$v" in
    jobs*) "$gs" campaign "$out/scaling.toml" --out "$dir" --jobs "${v#jobs}" --threads 1 --quiet ;;
    ranks*) mpirun -n $(( ${v#ranks} + 1 )) --bind-to none "$gs" campaign "$out/scaling.toml" --out "$dir" --threads 1 --quiet ;;
  esac
  t1=$(date +%s.%N)
  wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }')
  [ -n "$first" ] || first=$wall
  awk -v v="$v" -v w="$wall" -v n="$runs" -v f="$first" 'BEGIN { printf "| %s | %.1f | %.2f | %.2f |\n", v, w, 60 * n / w, f / w }'
done
# the same summaries from every variant (without the keys that time the machine)
/usr/bin/python3 - "$out" "${variants[@]}" <<'PY'
import json, os, sys
out, variants = sys.argv[1], sys.argv[2:]
def comparable(j):
    if isinstance(j, dict):
        return {k: comparable(v) for k, v in j.items() if k not in ("wall_seconds", "particle_steps_per_second", "neighbor_seconds")}
    if isinstance(j, list):
        return [comparable(v) for v in j]
    return j
ref = None
for v in variants:
    runs = sorted(os.listdir(os.path.join(out, v, "runs")))
    s = {r: comparable(json.load(open(os.path.join(out, v, "runs", r, "summary.json")))) for r in runs}
    if ref is None:
        ref = s
    elif s != ref:
        sys.exit(f"campaign_scaling: {v} gave other summaries than {variants[0]}")
print(f"same summaries from {len(variants)} variants, {len(ref)} runs each")
PY
