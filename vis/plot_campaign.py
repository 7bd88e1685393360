#!/usr/bin/python3
"""Figures of a campaign (grainstate campaign / grainstate report; docs/campaign.md):

    /usr/bin/python3 vis/plot_campaign.py DIR

DIR/figures/sweeps.png: Phi, z*, V_P and V_S against P (log axes) for the runs of groups with plot = "sweep",
one line per run, from the stages listed in DIR/runs/NAME/summary.json (the sound speeds where the stages
computed moduli: `moduli = true`, as scenes/sweep.toml does). DIR/figures/triaxial.png: eps_3, Phi and the
fabric anisotropy chi against sigma_3 / sigma_1 for the runs of groups with plot = "triaxial"
(DIR/runs/NAME/triaxial.csv).
Runs that have not finished are left out. Uses Debian's python3-matplotlib; exits 3 when it is missing.
"""
import csv
import json
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("matplotlib is not installed (Debian: apt-get install python3-matplotlib)")
    sys.exit(3)


def finished_runs(campaign, plot):
    groups = {g["name"] for g in campaign["groups"] if g.get("plot") == plot}
    return [r for r in campaign["runs"] if r["group"] in groups and r["state"] in ("done", "skipped")]


def finish(fig, axes, xlabel, ylabels, path, log_x=False):
    for a, y in zip(axes, ylabels):
        if log_x:
            a.set_xscale("log")
        a.set_xlabel(xlabel)
        a.set_ylabel(y)
        a.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def sweep_points(run_dir):
    with open(os.path.join(run_dir, "summary.json")) as f:
        stages = json.load(f).get("stages", [])
    pts = [(s["pressure"], s["phi"], s["z_star"], s.get("v_p"), s.get("v_s"))
           for s in stages if "pressure" in s and "phi" in s]
    return sorted(pts, key=lambda p: p[0])


def plot_sweeps(out, runs):
    fig, axes = plt.subplots(2, 2, figsize=(10, 8))
    panels = axes.ravel()
    for r in runs:
        pts = sweep_points(os.path.join(out, r["dir"]))
        if not pts:
            continue
        for k, a in enumerate(panels):
            ys = [(x[0], x[k + 1]) for x in pts if x[k + 1] is not None]
            if ys:
                a.plot([y[0] for y in ys], [y[1] for y in ys], "o-", label=r["name"])
    for a in panels[2:]:
        a.set_yscale("log")
    finish(fig, panels, "P (Pa)", ("Φ", "z*", "V_P (m/s)", "V_S (m/s)"), os.path.join(out, "figures", "sweeps.png"),
           log_x=True)


def plot_triaxial(out, runs):
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    for r in runs:
        path = os.path.join(out, r["dir"], "triaxial.csv")
        if not os.path.exists(path):
            continue
        with open(path) as f:
            rows = list(csv.DictReader(f))
        ratio = [float(x["s3_over_s1"]) for x in rows]
        for a, key in zip(axes, ("eps3", "phi", "chi")):
            a.plot(ratio, [float(x[key]) for x in rows], "o-", label=r["name"])
    finish(fig, axes, "σ₃ / σ₁", ("ε₃", "Φ", "χ (fabric anisotropy)"), os.path.join(out, "figures", "triaxial.png"))


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_campaign.py DIR")
    out = sys.argv[1]
    with open(os.path.join(out, "campaign.json")) as f:
        campaign = json.load(f)
    os.makedirs(os.path.join(out, "figures"), exist_ok=True)
    sweeps, triaxial = finished_runs(campaign, "sweep"), finished_runs(campaign, "triaxial")
    if sweeps:
        plot_sweeps(out, sweeps)
    if triaxial:
        plot_triaxial(out, triaxial)
    print("figures: %d sweep runs, %d triaxial runs" % (len(sweeps), len(triaxial)))


if __name__ == "__main__":
    main()
