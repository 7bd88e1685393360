#!/usr/bin/python3
"""Plot a run's time series (DIR/log.csv): solid fraction, pressure, largest unbalanced force and
coordination against time steps, one PNG.

    /usr/bin/python3 vis/plot_run.py DIR [--out DIR/run.png]

Uses Debian's python3-matplotlib and python3-numpy (installed by tools/provision.sh); call /usr/bin/python3.
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def positive(x):
    """Zeros (the gas before any contact) would dominate a log axis: leave them out."""
    return np.where(x > 0, x, np.nan)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="output folder of `grainstate run` (holds log.csv)")
    ap.add_argument("--out", help="PNG to write (default RUN/run.png)")
    a = ap.parse_args()
    log = os.path.join(a.run, "log.csv")
    if not os.path.isfile(log):
        sys.exit(f"error: no log.csv in '{a.run}'")
    d = np.genfromtxt(log, delimiter=",", names=True)
    if d.size < 2:
        sys.exit(f"error: '{log}' has fewer than two rows")
    target = None
    summary = os.path.join(a.run, "summary.json")
    if os.path.isfile(summary):
        with open(summary) as f:
            target = json.load(f).get("target_pressure")
    fig, ax = plt.subplots(4, 1, figsize=(7, 9), sharex=True)
    step = d["step"]
    ax[0].plot(step, d["phi"])
    ax[0].set_ylabel("solid fraction Φ")
    ax[1].semilogy(step, positive(d["pressure"]))
    if target:
        ax[1].axhline(target, color="k", lw=0.8, ls="--", label="target")
        ax[1].legend()
    ax[1].set_ylabel("pressure (Pa)")
    ax[2].semilogy(step, positive(d["max_force_ratio"]))
    ax[2].axhline(1e-4, color="k", lw=0.8, ls="--", label="equilibrium tolerance (default)")
    ax[2].legend()
    ax[2].set_ylabel("max |F| / (a² P)")
    ax[3].plot(step, d["contacts"])
    ax[3].set_ylabel("contacts")
    ax[3].set_xlabel("time step")
    fig.suptitle(os.path.basename(os.path.normpath(a.run)))
    fig.tight_layout()
    out = a.out or os.path.join(a.run, "run.png")
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == "__main__":
    main()
