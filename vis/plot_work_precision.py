#!/usr/bin/python3
"""Error against wall time from bench/work_precision.sh.

    /usr/bin/python3 vis/plot_work_precision.py DIR/work_precision.csv [OUT.png]

One panel per measured quantity (Phi, z*, B): the difference from the reference run of the same seed,
averaged over seeds, against the mean wall time, one marker per run label (circles: damped dynamics,
squares: FIRE, triangles: local damping); the dashed line is the seed-to-seed spread of the reference
(differences below it are protocol noise, not numerical error).
"""
import csv
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


# marker and colour per relaxation method
MARKS = {"damped": ("o", "C0"), "fire": ("s", "C1"), "cundall": ("^", "C2")}


def main(path, out):
    rows = list(csv.DictReader(open(path)))
    if not rows:
        sys.exit(f"plot_work_precision: {path} has no runs")
    ref = {r["seed"]: r for r in rows if r["label"] == "reference"}
    if not ref:
        sys.exit(f"plot_work_precision: {path} has no 'reference' runs")
    labels = [lab for lab in dict.fromkeys(r["label"] for r in rows) if lab != "reference"]
    panels = [("phi", "|ΔΦ|", False), ("z_star", "|Δz*|", False), ("bulk_modulus", "|ΔB| / B", True)]
    fig, axes = plt.subplots(1, len(panels), figsize=(13, 4))
    for ax, (key, name, relative) in zip(axes, panels):
        for lab in labels:
            rs = [r for r in rows if r["label"] == lab and r["seed"] in ref]
            err = statistics.mean(
                abs(float(r[key]) - float(ref[r["seed"]][key])) / (float(ref[r["seed"]][key]) if relative else 1.0)
                for r in rs)
            wall = statistics.mean(float(r["wall_seconds"]) for r in rs)
            marker, colour = MARKS.get(rs[0].get("method", "damped"), MARKS["damped"])
            ax.loglog([wall], [max(err, 1e-9)], marker, color=colour)
            ax.annotate(lab, (wall, max(err, 1e-9)), textcoords="offset points", xytext=(4, 4), fontsize=8)
        vals = [float(r[key]) for r in ref.values()]
        if len(vals) > 1:
            s = statistics.pstdev(vals) / (statistics.mean(vals) if relative else 1.0)
            ax.axhline(s, color="0.5", ls="--", zorder=0, label="seed-to-seed spread")
            ax.legend(fontsize=8, loc="lower left")
        ax.set_xlabel("wall time per run (s)")
        ax.set_ylabel(name + " from the reference")
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("procedure A: error against run time (time-step factor, ζ, equilibrium tolerance)")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    csv_path = sys.argv[1]
    main(csv_path, sys.argv[2] if len(sys.argv) > 2 else csv_path.rsplit(".", 1)[0] + ".png")
