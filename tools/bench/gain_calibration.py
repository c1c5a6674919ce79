#!/usr/bin/env python3
"""Predicted against realized information gain of the actions of one
`sightline explore` run, by action kind.

Predicted: the chosen candidate's E[I] per filter (candidates.csv, gain_rbpf
and gain_ekf). Realized: the drop of the filter's entropy between that
decision and the next (decisions.csv: map + trajectory entropy for the RBPF,
camera entropy for the EKF). Decisions whose action did not move the robot
are left out.

Usage: tools/bench/gain_calibration.py EXPLORE_DIR [EXPLORE_DIR...]
"""
import csv
import sys
from collections import defaultdict


def table(run_dir):
    with open(f"{run_dir}/decisions.csv", newline="") as f:
        decisions = list(csv.DictReader(f))
    with open(f"{run_dir}/candidates.csv", newline="") as f:
        chosen = {int(r["decision"]): r for r in csv.DictReader(f) if r["chosen"] == "1"}
    sums = defaultdict(lambda: [0, 0.0, 0.0, 0.0, 0.0])
    for k in range(len(decisions) - 1):
        c = chosen.get(k)
        if c is None or not c["gain_rbpf"]:
            continue
        now, nxt = decisions[k], decisions[k + 1]
        if float(nxt["distance_m"]) - float(now["distance_m"]) < 0.1:
            continue
        rbpf = (float(now["map_entropy"]) + float(now["trajectory_entropy"])) - (
            float(nxt["map_entropy"]) + float(nxt["trajectory_entropy"]))
        ekf = float(now["camera_entropy"]) - float(nxt["camera_entropy"])
        s = sums[c["kind"]]
        s[0] += 1
        s[1] += float(c["gain_rbpf"])
        s[2] += rbpf
        s[3] += float(c["gain_ekf"] or 0.0)
        s[4] += ekf
    return sums


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for run_dir in sys.argv[1:]:
        print(f"\n{run_dir}\n")
        print("| kind | actions | RBPF predicted | RBPF realized | EKF predicted | EKF realized |")
        print("|---|---:|---:|---:|---:|---:|")
        for kind, s in sorted(table(run_dir).items()):
            print(f"| {kind} | {s[0]} | {s[1]:.1f} | {s[2]:.1f} | {s[3]:.1f} | {s[4]:.1f} |")


if __name__ == "__main__":
    main()
