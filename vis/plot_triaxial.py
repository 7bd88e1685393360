#!/usr/bin/python3
"""Triaxial compression at constant P (a run with a `triaxial` stage, e.g. scenes/triaxial_A.toml), as in
Roux's letter: strains eps_3, eps_v and Phi against sigma_3/sigma_1; the fabric chi (and its force-weighted
version) against sigma_3/sigma_1; C33/C11 against sigma_3/sigma_1. Several runs overlay.

    /usr/bin/python3 vis/plot_triaxial.py DIR [DIR ...] [--out docs/figures/triaxial.png]

Reads DIR/triaxial.csv (one row per equilibrated level). Uses Debian's python3-matplotlib and python3-numpy;
call /usr/bin/python3.
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(run):
    path = os.path.join(run, "triaxial.csv")
    if not os.path.exists(path):
        sys.exit("plot_triaxial: %s has no triaxial.csv (did the scene have a triaxial stage?)" % run)
    d = np.genfromtxt(path, delimiter=",", names=True)
    if d.size == 0:
        sys.exit("plot_triaxial: %s is empty: no level reached equilibrium" % path)
    return np.atleast_1d(d)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run folders holding triaxial.csv")
    ap.add_argument("--out", default="triaxial.png", help="PNG to write")
    a = ap.parse_args()

    fig, ax = plt.subplots(2, 2, figsize=(10, 8))
    for run in a.runs:
        d = load(run)
        label = os.path.basename(os.path.normpath(run))
        r = d["s3_over_s1"]
        ax[0, 0].plot(r, d["eps3"], "o-", label=label + r" $\varepsilon_3$")
        ax[0, 0].plot(r, d["eps_v"], "s--", label=label + r" $\varepsilon_v$")
        ax[0, 1].plot(r, d["phi"], "o-", label=label)
        ax[1, 0].plot(r, d["chi"], "o-", label=label + r" $\chi$")
        ax[1, 0].plot(r, d["chi_force"], "s--", label=label + r" $\chi_F$ (force-weighted)")
        if np.any(d["c11"] > 0):
            ax[1, 1].plot(r, d["c33_over_c11"], "o-", label=label)
    labels = [r"strain (compression > 0)", r"$\Phi$", r"fabric $\langle 3\cos^2\theta - 1\rangle$", r"$C_{33}/C_{11}$"]
    for axis, name in zip(ax.flat, labels):
        axis.set_xlabel(r"$\sigma_3/\sigma_1$")
        axis.set_ylabel(name)
        axis.grid(True, alpha=0.3)
        axis.legend(fontsize=8)
    fig.suptitle("Triaxial compression at constant P")
    fig.tight_layout()
    tmp = a.out + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, a.out)
    print("wrote %s" % a.out)


if __name__ == "__main__":
    main()
