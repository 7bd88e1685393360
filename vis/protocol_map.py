#!/usr/bin/python3
"""Protocol maps (campaigns/protocol_B.toml, _C, _D; docs/validation.md, "Protocol maps"):

    /usr/bin/python3 vis/protocol_map.py DIR [DIR ...] [--figures FIGDIR]

For each campaign folder DIR: FIGDIR/NAME.png (NAME: the campaign's name) with one column per varied parameter
and rows Phi, z*, x0 (the rattler fraction): the mean over the seeds with the sample standard deviation as its
bar, the shipped recipe's point at its value on every axis (open symbol), the letter's value and error band
across; DIR/map.md, the same numbers as a table, with for every point whether Phi, z* and x0 all lie within the
letter's error bars widened by the point's own standard error, and V_P, V_S of the sound-speed sweeps (the run
groups without a letter). Given the folders of protocol_C and protocol_D
(and an A group in protocol_C), the letter's central finding is checked over every point: C as dense as A
within 0.005 while its z* stays within 0.15 of D's, at every C point against the shipped D, at every D point
against the shipped C, and at the pairs whose final compression is the same (the keys both maps vary, each the
shipped value or the point's own, all equal).

A parameter group is a run group whose matrix has a key besides sample.seed; the shipped group has only seeds.
The shipped value of each key is read from the group's scene file. Runs that have not finished are left out.
Uses Debian's python3-matplotlib for the figures (the tables are written without it).
"""
import argparse
import json
import math
import os
import sys
import tomllib

# The letter's table (docs/validation.md): Phi, z*, x0 with their error bars (x0 of D: "large", none given).
LETTER = {
    "A": {"phi": (0.637, 0.002), "z_star": (6.073, 0.004), "rattler_fraction": (0.013, 0.003)},
    "B": {"phi": (0.627, 0.0002), "z_star": (5.79, 0.007), "rattler_fraction": (0.017, 0.002)},
    "C": {"phi": (0.635, 0.001), "z_star": (4.56, 0.03), "rattler_fraction": (0.133, 0.006)},
    "D": {"phi": (0.606, 0.002), "z_star": (4.62, 0.01)},
}
KEYS = [("phi", "Φ"), ("z_star", "z*"), ("rattler_fraction", "x₀")]
SEED = "sample.seed"


def mean_sd(values):
    n = len(values)
    if n == 0:
        return math.nan, math.nan, 0
    m = sum(values) / n
    sd = math.sqrt(sum((v - m) ** 2 for v in values) / (n - 1)) if n > 1 else math.nan
    return m, sd, n


# A stage key that its stage leaves unset holds the value in force before it: here the scene-level key's (the
# shipped recipes set each of these stage keys in one stage at most).
STAGE_FALLBACK = {"max_inertia_number": "numerics.max_inertia_number", "damping_ratio": "material.damping_ratio",
                  "friction": "material.friction", "skin": "numerics.skin",
                  "cell_mass_factor": "numerics.cell_mass_factor"}


def scene_value(scene_file, key):
    """The value of a dotted scene key in a scene file; a stage key the stage leaves unset, the scene's."""
    value = lookup(scene_file, key)
    parts = key.split(".")
    if value is None and parts[0] == "stages" and parts[-1] in STAGE_FALLBACK:
        value = lookup(scene_file, STAGE_FALLBACK[parts[-1]])
    return value


def lookup(scene_file, key):
    with open(scene_file, "rb") as f:
        node = tomllib.load(f)
    for part in key.split("."):
        if isinstance(node, list):
            node = node[int(part)] if int(part) < len(node) else None
        elif isinstance(node, dict):
            node = node.get(part)
        if node is None:
            return None
    return node


def load_campaign(d):
    with open(os.path.join(d, "campaign.json")) as f:
        campaign = json.load(f)
    groups = {g["name"]: g for g in campaign["groups"]}
    points = {}  # (group, param key or None, value) -> {key: [values over seeds]}
    for r in campaign["runs"]:
        if r["state"] not in ("done", "skipped"):
            continue
        path = os.path.join(d, r["dir"], "summary.json")
        if not os.path.exists(path):
            continue
        with open(path) as f:
            s = json.load(f)
        g = groups[r["group"]]
        if not g["letter"]:
            continue  # the sound-speed sweeps
        params = [k for k in g["matrix"] if k != SEED]
        param = params[0] if params else None
        value = json.loads(r["coords"][param]) if param else None
        entry = points.setdefault((r["group"], param, value), {k: [] for k, _ in KEYS})
        for k, _ in KEYS:
            if k in s:
                entry[k].append(s[k])
    return campaign, groups, points


def within_letter(letter, stats):
    """Whether every key with a letter value lies within the letter's bar widened by the point's standard error."""
    for k, (v, err) in letter.items():
        m, sd, n = stats[k]
        se = sd / math.sqrt(n) if n > 1 else 0.0
        if not abs(m - v) <= err + se:
            return False
    return True


def describe(campaign, groups, points):
    """Rows per parameter: [(param, value, shipped?, stats)], the shipped group's stats, its letter."""
    letter_name = next((g["letter"] for g in groups.values() if g["letter"] and g["letter"] != "A"), "")
    base_group = next((g for g in groups.values()
                       if g["letter"] == letter_name and not [k for k in g["matrix"] if k != SEED]), None)
    base = points.get((base_group["name"], None, None)) if base_group else None
    base_stats = {k: mean_sd(base[k]) for k, _ in KEYS} if base else None
    by_param = {}
    for (group, param, value), vals in points.items():
        if param is None:
            continue
        by_param.setdefault(param, {"group": group, "rows": []})["rows"].append((value, {k: mean_sd(vals[k]) for k, _ in KEYS}))
    for param, p in by_param.items():
        scene = groups[p["group"]]["scene"]
        p["shipped"] = scene_value(scene, param)
        p["rows"].sort(key=lambda r: r[0])
    return letter_name, base_stats, by_param


def fmt(stats, k):
    m, sd, n = stats[k]
    if k == "rattler_fraction":
        return f"{100 * m:.1f} ± {100 * sd:.1f} %" if n > 1 else f"{100 * m:.1f} %"
    digits = 4 if k == "phi" else 3
    return f"{m:.{digits}f} ± {sd:.{digits}f}" if n > 1 else f"{m:.{digits}f}"


def write_table(d, name, letter_name, base_stats, by_param):
    letter = LETTER.get(letter_name, {})
    lines = [f"# {name}: Φ, z*, x₀ against each parameter (mean ± s.d. over the seeds)", "",
             "| parameter | value | seeds | Φ | z* | x₀ | the letter's row |", "|---|---:|---:|---:|---:|---:|---|"]
    if base_stats:
        lines.append(f"| shipped | | {base_stats['phi'][2]} | {fmt(base_stats, 'phi')} | {fmt(base_stats, 'z_star')} | "
                     f"{fmt(base_stats, 'rattler_fraction')} | {'yes' if within_letter(letter, base_stats) else 'no'} |")
    for param, p in by_param.items():
        for value, stats in p["rows"]:
            lines.append(f"| `{param}` (shipped {p['shipped']}) | {value} | {stats['phi'][2]} | {fmt(stats, 'phi')} | "
                         f"{fmt(stats, 'z_star')} | {fmt(stats, 'rattler_fraction')} | "
                         f"{'yes' if within_letter(letter, stats) else 'no'} |")
    if letter:
        lines.append(f"| the letter ({letter_name}) | | 5 | " + " | ".join(
            (f"{100 * letter[k][0]:.1f} ± {100 * letter[k][1]:.1f} %" if k == "rattler_fraction" else
             f"{letter[k][0]} ± {letter[k][1]}") if k in letter else "large" for k, _ in KEYS) + " | |")
    text = "\n".join(lines) + "\n"
    with open(os.path.join(d, "map.md"), "w") as f:
        f.write(text)
    return text


def draw(fig_path, name, letter_name, base_stats, by_param):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = list(by_param)
    fig, axes = plt.subplots(3, len(params), figsize=(3.2 * len(params), 7.5), squeeze=False, sharey="row")
    letter = LETTER.get(letter_name, {})
    for c, param in enumerate(params):
        p = by_param[param]
        xs = [v for v, _ in p["rows"]]
        for r, (k, label) in enumerate(KEYS):
            ax = axes[r][c]
            scale = 100 if k == "rattler_fraction" else 1
            ax.errorbar(xs, [s[k][0] * scale for _, s in p["rows"]], yerr=[s[k][1] * scale for _, s in p["rows"]],
                        fmt="o", color="C0", capsize=3)
            if base_stats and p["shipped"] is not None:
                ax.errorbar([p["shipped"]], [base_stats[k][0] * scale], yerr=[base_stats[k][1] * scale], fmt="o",
                            mfc="white", color="C0", capsize=3)
            if k in letter:
                v, e = letter[k]
                ax.axhline(v * scale, color="C3", lw=1)
                ax.axhspan((v - e) * scale, (v + e) * scale, color="C3", alpha=0.15, lw=0)
            positive = all(x > 0 for x in xs + [p["shipped"] or 1])
            if positive and max(xs + [p["shipped"] or 0]) / min(xs + [p["shipped"] or min(xs)]) > 20:
                ax.set_xscale("log")
            if r == 2:
                ax.set_xlabel(param.split(".")[-1] + (f" (stage {param.split('.')[1]})" if param.startswith("stages")
                                                       else ""))
            if c == 0:
                ax.set_ylabel(label + (" (%)" if k == "rattler_fraction" else ""))
    fig.suptitle(f"{name}: mean ± s.d. over seeds; open: shipped; red: the letter's {letter_name}")
    fig.tight_layout()
    fig.savefig(fig_path, dpi=110)
    plt.close(fig)


def finding_table(title, head, rows, phi_a):
    """Rows (label, C's stats, D's stats): the check at each, and how many hold."""
    held = [(label, round(sc["phi"][0] - phi_a, 4) + 0.0, round(sc["z_star"][0] - sd["z_star"][0], 3) + 0.0)
            for label, sc, sd in rows if sc and sd]
    ok = [abs(dp) <= 0.005 and abs(dz) <= 0.15 for _, dp, dz in held]
    lines = [f"{title}: holds at {sum(ok)} of {len(ok)} points", "", f"| {head} | Φ_C − Φ_A | z*_C − z*_D | holds |",
             "|---|---:|---:|---|"]
    lines += [f"| {label} | {dp:+.4f} | {dz:+.3f} | {'yes' if k else 'no'} |" for (label, dp, dz), k in zip(held, ok)]
    return "\n".join(lines) + "\n"


# The keys of a compression that C's last stage and D share (a stage key or its numerics/material key).
COMPRESSION_KEYS = {"max_inertia_number", "damping_ratio", "cell_mass_factor"}


def central_finding(maps):
    """C as dense as A within 0.005 while its z* stays within 0.15 of D's: at every C point against the shipped D,
    at every D point against the shipped C, and at the pairs whose final compression is the same: the keys of
    COMPRESSION_KEYS that both maps vary all equal, each the shipped value or the point's own."""
    c, d = maps.get("C"), maps.get("D")
    if not c or not d or not d["base"] or not c["base"]:
        return ""
    a_vals = c["points"].get(("A", None, None))
    if not a_vals:
        return ""
    phi_a = mean_sd(a_vals["phi"])[0]

    def points(m):
        return [("shipped", None, None, m["base"])] + [(f"{param} = {v}", param, v, s)
                                                      for param, p in m["by_param"].items() for v, s in p["rows"]]

    c_points, d_points = points(c), points(d)
    tables = [
        finding_table(f"Every C point against A (Φ {phi_a:.4f}) and the shipped D (z* {d['base']['z_star'][0]:.3f})",
                      "C point", [(label, s, d["base"]) for label, _, _, s in c_points], phi_a),
        finding_table(f"The shipped C (Φ {c['base']['phi'][0]:.4f}, z* {c['base']['z_star'][0]:.3f}) against every D "
                      "point", "D point", [(label, c["base"], s) for label, _, _, s in d_points[1:]], phi_a),
    ]
    def last(param):
        return param.split(".")[-1]

    shared = {last(k) for k in c["by_param"]} & {last(k) for k in d["by_param"]} & COMPRESSION_KEYS

    def compressions(m, points):
        """Each point's shared keys' values: the shipped ones with the point's own (None: it varies another key)."""
        shipped = {last(k): p["shipped"] for k, p in m["by_param"].items() if last(k) in shared}
        out = []
        for _, param, value, _ in points:
            if param is None:
                out.append(shipped)
            else:
                out.append({**shipped, last(param): value} if last(param) in shared else None)
        return out

    pairs = [(f"C {c_label} / D {d_label}", sc, sd)
             for (c_label, c_param, _, sc), cc in zip(c_points, compressions(c, c_points))
             for (d_label, d_param, _, sd), dc in zip(d_points, compressions(d, d_points))
             if cc is not None and cc == dc and (c_param or d_param)]
    if pairs:
        tables.append(finding_table("C and D with the same final compression (" + ", ".join(sorted(shared)) + ")",
                                    "C point / D point", pairs, phi_a))
    return "\n".join(tables)


def sound_speeds(d, campaign):
    """V_P and V_S at every pressure of the sound-speed sweeps (the groups without a letter)."""
    groups = {g["name"]: g for g in campaign["groups"]}
    lines = []
    for r in campaign["runs"]:
        if groups[r["group"]]["letter"] or r["state"] not in ("done", "skipped"):
            continue
        with open(os.path.join(d, r["dir"], "summary.json")) as f:
            stages = [st for st in json.load(f)["stages"] if "v_p" in st]
        if not lines:
            lines = ["| run | P (Pa) | Φ | z* | V_P (m/s) | V_S (m/s) |", "|---|---:|---:|---:|---:|---:|"]
        lines += [f"| {r['name']} | {st['pressure']:.3g} | {st['phi']:.4f} | {st['z_star']:.3f} | {st['v_p']:.0f} | "
                  f"{st['v_s']:.0f} |" for st in stages]
    return "\n".join(lines) + "\n" if lines else ""


def run_time(d, campaign):
    """How many runs have finished and the sum of their wall times (each summary.json's wall_seconds)."""
    seconds, n = 0.0, 0
    for r in campaign["runs"]:
        path = os.path.join(d, r["dir"], "summary.json")
        if r["state"] in ("done", "skipped") and os.path.exists(path):
            with open(path) as f:
                seconds += json.load(f).get("wall_seconds", 0.0)
            n += 1
    return f"{n} runs finished; their wall times add up to {seconds / 3600:.2f} h\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--figures", default="", help="folder of the figures (default: DIR/figures)")
    args = ap.parse_args()
    maps = {}
    for d in args.dirs:
        campaign, groups, points = load_campaign(d)
        letter_name, base_stats, by_param = describe(campaign, groups, points)
        table = write_table(d, campaign["campaign"], letter_name, base_stats, by_param)
        sound = sound_speeds(d, campaign)
        cost = run_time(d, campaign)
        with open(os.path.join(d, "map.md"), "a") as f:
            f.write(("\n" + sound if sound else "") + "\n" + cost)
        print(table + ("\n" + sound if sound else "") + "\n" + cost)
        maps[letter_name] = {"points": points, "base": base_stats, "by_param": by_param}
        figs = args.figures or os.path.join(d, "figures")
        os.makedirs(figs, exist_ok=True)
        try:
            draw(os.path.join(figs, campaign["campaign"] + ".png"), campaign["campaign"], letter_name, base_stats,
                 by_param)
        except ImportError:
            print("matplotlib is not installed (Debian: apt-get install python3-matplotlib): no figure")
    check = central_finding(maps)
    if check:
        print(check)


if __name__ == "__main__":
    sys.exit(main())
