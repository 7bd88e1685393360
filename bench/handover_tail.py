#!/usr/bin/python3
"""How much of each triaxial level a handover could give to FIRE or local damping.

    /usr/bin/python3 bench/handover_tail.py DIR [--handover 10 100] [--pressure 1e4] [--stress-step 0.02]
                                            [--force-tolerance 1e-4] [--stress-tolerance 1e-4]

DIR is a finished run with a triaxial stage (its log.csv, triaxial.csv and summary.json). For each level and each handover
factor h: the steps of the level, and the steps from the last log row at which the Agnolin-Roux criterion
with every tolerance times h failed to the level's end. Those are the steps a method behind that handover
would run (the rest, before the criterion holds for good, is damped dynamics either way); with log rows
every `log_interval` steps the tail is exact to that interval. The log's kinetic energy is that of all
beads, rattlers included, not the criterion's (the beads in contact), so only the force and stress criteria
are tested: the tail is an upper bound.
"""
import argparse
import csv
import json
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--handover", type=float, nargs="+", default=[10.0, 100.0])
    ap.add_argument("--pressure", type=float, default=1e4, help="the stage's mean stress P (Pa)")
    ap.add_argument("--stress-step", type=float, default=0.02, help="the stage's stress_step")
    ap.add_argument("--force-tolerance", type=float, default=1e-4)
    ap.add_argument("--stress-tolerance", type=float, default=1e-4)
    a = ap.parse_args()
    try:
        with open(f"{a.dir}/log.csv") as f:
            rows = list(csv.DictReader(f))
        with open(f"{a.dir}/triaxial.csv") as f:
            levels = list(csv.DictReader(f))
        with open(f"{a.dir}/summary.json") as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"handover_tail: {e}")
    stage = [s for s in summary.get("stages", []) if s.get("type") == "triaxial"]
    if not rows or not levels or len(stage) != 1:
        sys.exit(f"handover_tail: {a.dir} is not a finished run with one triaxial stage")

    # The run ends in its last sustained level: the summary's step count is that level's end, and the sustained
    # levels' steps (triaxial.csv) lead back to the stage's start. (The stage's own `steps` also counts a failed
    # level's, which the run went back over; so do the log rows past that end.)
    ends, end = [], int(summary["steps"]) - sum(int(float(lv["steps"])) for lv in levels)
    start0 = end
    for lv in levels:
        end += int(float(lv["steps"]))
        ends.append(end)

    def holds(row, n, h):
        P, s = a.pressure, a.stress_step
        targets = (P * (1 - n * s / 2), P * (1 - n * s / 2), P * (1 + n * s))
        if float(row["max_force_ratio"]) > a.force_tolerance * h:
            return False
        for target, key in zip(targets, ("sxx", "syy", "szz")):
            if abs(float(row[key]) - target) > a.stress_tolerance * h * P:
                return False
        return True

    print("level,s3_over_s1,steps," + ",".join(f"tail_h{h:g}" for h in a.handover))
    totals = [0] * (1 + len(a.handover))
    start = start0
    for n, (lv, end) in enumerate(zip(levels, ends)):
        level_rows = [r for r in rows if start < int(r["step"]) <= end]
        tails = []
        for h in a.handover:
            last_fail = start
            for r in level_rows:
                if not holds(r, n, h):
                    last_fail = int(r["step"])
            tails.append(end - last_fail)
        totals[0] += end - start
        for k, t in enumerate(tails):
            totals[k + 1] += t
        print(f"{n},{float(lv['s3_over_s1']):.3f},{end - start}," + ",".join(str(t) for t in tails))
        start = end
    print("all,," + ",".join(str(t) for t in totals))


if __name__ == "__main__":
    main()
