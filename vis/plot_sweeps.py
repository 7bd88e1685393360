#!/usr/bin/python3
"""Pressure sweeps as in Roux's letter: Phi, z*, V_P and V_S against P (log axes) for several runs of
scenes/sweep.toml (or sweep_D.toml), with power-law fits V ~ P^n; and a CSV table of every state.

    /usr/bin/python3 vis/plot_sweeps.py A=out/sweepA C=out/sweepC "A (K_T)=out/sweepA@on" ... [--out sweeps.png]
        [--grainstate build/bin/grainstate] [--tangential auto|on|off] [--fit-from 1e4]

Each LABEL=DIR (optionally LABEL=DIR@auto|on|off, overriding --tangential for that run) is a run folder whose summary.json lists its stages with a state file (states/NAME.h5). The
moduli of a state come from `grainstate moduli STATE.h5 --tangential T`, cached beside it as
NAME.moduli-T.json (delete to recompute). Writes OUT (PNG) and OUT with .csv (one row per state).
Uses Debian's python3-matplotlib and python3-numpy; call /usr/bin/python3.
"""
import argparse
import csv
import json
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def moduli_of(state, grainstate, tangential):
    cache = os.path.splitext(state)[0] + ".moduli-%s.json" % tangential
    if os.path.exists(cache) and os.path.getmtime(cache) >= os.path.getmtime(state):
        with open(cache) as f:
            return json.load(f)
    r = subprocess.run([grainstate, "moduli", state, "--tangential", tangential], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("plot_sweeps: `grainstate moduli %s` failed (exit %d): %s" % (state, r.returncode, r.stderr.strip()))
    j = json.loads(r.stdout)
    tmp = cache + ".tmp"
    with open(tmp, "w") as f:
        json.dump(j, f, indent=1)
    os.replace(tmp, cache)
    return j


def rows_of(label, run, grainstate, tangential):
    path = os.path.join(run, "summary.json")
    if not os.path.exists(path):
        sys.exit("plot_sweeps: %s has no summary.json (is it a finished run folder?)" % run)
    with open(path) as f:
        summary = json.load(f)
    rows = []
    for st in summary.get("stages", []):
        if "state" not in st or not st.get("equilibrium", False):
            continue
        m = moduli_of(os.path.join(run, st["state"]), grainstate, tangential)
        rows.append({"label": label, "stage": st["name"], "pressure": m["pressure"], "phi": m["phi"],
                     "z_star": m["z_star"], "rattler_fraction": m["rattler_fraction"],
                     "bulk_modulus": m["bulk_modulus"], "shear_modulus": m["shear_modulus"], "c11": m["c11"],
                     "c33": m["c33"], "v_p": m["v_p"], "v_s": m["v_s"], "bulk_voigt": m["bulk_voigt"],
                     "bulk_reuss": m["bulk_reuss"], "shear_voigt": m["shear_voigt"],
                     "tangential": m["options"]["tangential"]})
    if not rows:
        sys.exit("plot_sweeps: %s has no equilibrated stage with a state file" % run)
    return sorted(rows, key=lambda r: r["pressure"])


def fit_exponent(p, v, p_min):
    """Least-squares slope of log v against log p for p >= p_min."""
    p, v = np.asarray(p), np.asarray(v)
    keep = (p >= p_min * (1 - 1e-9)) & (v > 0)
    if keep.sum() < 2:
        return float("nan")
    return float(np.polyfit(np.log(p[keep]), np.log(v[keep]), 1)[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="LABEL=DIR pairs")
    ap.add_argument("--out", default="sweeps.png", help="PNG to write (a CSV beside it)")
    ap.add_argument("--grainstate", default="build/bin/grainstate", help="the grainstate binary")
    ap.add_argument("--tangential", default="auto", choices=["auto", "on", "off"],
                    help="passed to `grainstate moduli` (on: frictionless states with K_T, as the letter does for A)")
    ap.add_argument("--fit-from", type=float, default=0.0, help="fit exponents on P >= this (Pa)")
    a = ap.parse_args()
    if not os.path.exists(a.grainstate):
        sys.exit("plot_sweeps: no grainstate binary at %s (give --grainstate)" % a.grainstate)

    data = []
    for spec in a.runs:
        if "=" not in spec:
            sys.exit("plot_sweeps: '%s' is not LABEL=DIR" % spec)
        label, run = spec.split("=", 1)
        mode = a.tangential
        if "@" in run:
            run, mode = run.rsplit("@", 1)
            if mode not in ("auto", "on", "off"):
                sys.exit("plot_sweeps: '%s': the suffix must be @auto, @on or @off" % spec)
        data.append((label, rows_of(label, run, a.grainstate, mode)))

    fig, ax = plt.subplots(2, 2, figsize=(10, 8))
    panels = [("phi", r"$\Phi$", False), ("z_star", r"$z^*$", False), ("v_p", r"$V_P$ (m/s)", True),
              ("v_s", r"$V_S$ (m/s)", True)]
    exponents = {}
    for label, rows in data:
        p = [r["pressure"] for r in rows]
        for (key, name, loglog), axis in zip(panels, ax.flat):
            y = [r[key] for r in rows]
            text = label
            if loglog:
                n = fit_exponent(p, y, a.fit_from)
                exponents[(label, key)] = n
                text = "%s  ($\\propto P^{%.3f}$)" % (label, n)
            axis.plot(p, y, "o-", label=text)
            axis.set_xscale("log")
            if loglog:
                axis.set_yscale("log")
            axis.set_xlabel("P (Pa)")
            axis.set_ylabel(name)
    for axis in ax.flat:
        axis.legend(fontsize=8)
        axis.grid(True, which="both", alpha=0.3)
    fig.suptitle("Isotropic compression, 10 kPa - 100 MPa (stiffness-matrix moduli)")
    fig.tight_layout()
    tmp = a.out + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, a.out)

    table = os.path.splitext(a.out)[0] + ".csv"
    cols = list(data[0][1][0].keys())
    with open(table + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols)
        w.writeheader()
        for _, rows in data:
            w.writerows(rows)
    os.replace(table + ".tmp", table)
    for (label, key), n in sorted(exponents.items()):
        print("%s %s ~ P^%.3f" % (label, key, n))
    print("wrote %s and %s" % (a.out, table))


if __name__ == "__main__":
    main()
