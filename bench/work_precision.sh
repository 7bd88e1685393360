#!/bin/bash
# Work-precision study: how far Phi, z*, P and the bulk modulus B of procedure A move from a converged
# reference when the time-step factor, the damping ratio zeta or the equilibrium tolerance change, against
# the wall time each run takes. One parameter varies at a time from the shipped defaults (time step factor
# 0.2, zeta 0.98, tolerances 1e-4); the reference is time step factor 0.05 with tolerances 1e-5, damped.
# Every other setting runs once per relaxation method (`stages.0.method`: damped dynamics; local damping or
# FIRE after the gas has jammed; docs/relaxation.md), against the same reference.
#
#   bash bench/work_precision.sh [--particles N] [--seeds 1,2,3] [--methods damped,cundall,fire] [--threads T] [--out DIR]
#
# Writes DIR/work_precision.csv (one row per run) and DIR/work_precision.md (errors against the reference of
# the same seed, averaged over seeds, beside the seed-to-seed spread of the reference: below that spread a
# difference is protocol noise, not numerical error). vis/plot_work_precision.py draws DIR/work_precision.png.
set -euo pipefail
particles=500 seeds=1,2,3 methods=damped,cundall,fire threads=1 out=out/work_precision
while [ $# -gt 0 ]; do
  case "$1" in
    --particles) particles=$2; shift 2 ;;
    --seeds) seeds=$2; shift 2 ;;
    --methods) methods=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "work_precision: unknown option $1" >&2; exit 1 ;;
  esac
done
root=$(cd "$(dirname "$0")/.." && pwd)
gs=${GRAINSTATE_BIN:-$root/build/bin/grainstate}  # GRAINSTATE_BIN: another build
[ -x "$gs" ] || { echo "work_precision: build first (bash tools/setup.sh)" >&2; exit 1; }
for m in ${methods//,/ }; do
  case "$m" in damped|cundall|fire) ;; *) echo "work_precision: --methods: unknown method '$m' (damped, cundall, fire)" >&2; exit 1 ;; esac
done
mkdir -p "$out/runs"
csv=$out/work_precision.csv
# label  time_step_factor  damping_ratio  tolerance
configs="reference:0.05:0.98:1e-5
dt0.1:0.1:0.98:1e-4
default:0.2:0.98:1e-4
dt0.4:0.4:0.98:1e-4
zeta0.6:0.2:0.6:1e-4
zeta0.3:0.2:0.3:1e-4
tol1e-3:0.2:0.98:1e-3
tol1e-5:0.2:0.98:1e-5"
echo "label,method,seed,time_step_factor,damping_ratio,tolerance,equilibrium,steps,wall_seconds,phi,z_star,pressure,bulk_modulus" > "$csv.tmp"
for seed in ${seeds//,/ }; do
  while IFS=: read -r label dt zeta tol; do
    for method in ${methods//,/ }; do
      [ "$label" = reference ] && [ "$method" != damped ] && continue  # one reference, damped
      name=$label
      [ "$method" = damped ] || name=$method-$label
      dir=$out/runs/${name}_s$seed
      kin=$(awk -v t="$tol" 'BEGIN { printf "%g", t / 100 }')
      echo "[work_precision] $name seed $seed (dt factor $dt, zeta $zeta, tolerance $tol, $method)" >&2
      OMP_PROC_BIND=false "$gs" --threads "$threads" run "$root/scenes/procedure_A.toml" --out "$dir" --quiet --overwrite \
        --set sample.particles="$particles" --set sample.seed="$seed" --set numerics.time_step_factor="$dt" \
        --set material.damping_ratio="$zeta" --set equilibrium.force_tolerance="$tol" \
        --set equilibrium.stress_tolerance="$tol" --set equilibrium.kinetic_tolerance="$kin" \
        --set "stages.0.method=\"$method\"" > "$dir.log" 2>&1 ||
        { echo "work_precision: run $name seed $seed failed (log $dir.log)" >&2; exit 1; }
      "$gs" moduli "$dir/state.h5" > "$dir/moduli.json"
      /usr/bin/python3 - "$dir" "$name" "$method" "$seed" "$dt" "$zeta" "$tol" >> "$csv.tmp" <<'EOF'
import json, sys
d, label, method, seed, dt, zeta, tol = sys.argv[1:]
s = json.load(open(f"{d}/summary.json"))
m = json.load(open(f"{d}/moduli.json"))
print(f"{label},{method},{seed},{dt},{zeta},{tol},{int(s['equilibrium'])},{s['steps']},{s['wall_seconds']:.3f},"
      f"{s['phi']:.6f},{s['z_star']:.5f},{s['pressure']:.3f},{m['bulk_modulus']:.6e}")
EOF
    done
  done <<< "$configs"
done
mv "$csv.tmp" "$csv"
/usr/bin/python3 - "$csv" > "$out/work_precision.md" <<'EOF'
import csv, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
ref = {r["seed"]: r for r in rows if r["label"] == "reference"}
def spread(key):
    v = [float(r[key]) for r in ref.values()]
    return statistics.pstdev(v) if len(v) > 1 else float("nan")
labels = list(dict.fromkeys(r["label"] for r in rows))
print("| run | method | dt factor | zeta | tolerance | wall s | steps | dPhi | dz* | dP/P | dB/B |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for lab in labels:
    rs = [r for r in rows if r["label"] == lab]
    mean = lambda f: statistics.mean(f(r) for r in rs)
    err = lambda key, rel: mean(lambda r: abs(float(r[key]) - float(ref[r["seed"]][key])) /
                                (float(ref[r["seed"]][key]) if rel else 1.0))
    r0 = rs[0]
    print(f"| {lab} | {r0.get('method', 'damped')} | {r0['time_step_factor']} | {r0['damping_ratio']} | {r0['tolerance']} | "
          f"{mean(lambda r: float(r['wall_seconds'])):.1f} | {mean(lambda r: float(r['steps'])):.0f} | "
          f"{err('phi', False):.1e} | {err('z_star', False):.3f} | {err('pressure', True):.1e} | "
          f"{err('bulk_modulus', True):.1e} |")
print(f"| seed-to-seed spread of the reference | | | | | | | {spread('phi'):.1e} | {spread('z_star'):.3f} | | "
      f"{spread('bulk_modulus') / statistics.mean(float(r['bulk_modulus']) for r in ref.values()):.1e} |")
EOF
cat "$out/work_precision.md"
