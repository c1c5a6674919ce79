#!/usr/bin/env python3
"""One Markdown table of `sightline explore` runs: distance, finished, explored
and observed fractions, map error, the largest pose error over the decisions,
cameras, camera median error, gated / updated detections and the median
decision time (summary.json and decisions.csv of each run).

Usage: tools/bench/explore_table.py DIR [DIR...]
  (each DIR an `explore --out` directory; rows in the order given)
       tools/bench/explore_table.py --matched BASE:OTHER [BASE:OTHER...]
  (accuracy at comparable distance: at the shorter run's total distance, its
  final state against the other's last decisions.csv row at or below it; the
  median pose error and the median hop, distance between decisions, of each
  over the run; then the paired means, mean difference +- SE and seeds won,
  at comparable distance and at each run's end, i.e. at comparable coverage
  when both finished)
"""
import csv
import json
import sys


def row(d):
    s = json.load(open(d + "/summary.json"))
    dec = list(csv.DictReader(open(d + "/decisions.csv")))
    max_pose = max((float(x["pose_error_m"]) for x in dec), default=0.0)
    times = sorted(float(x["decision_seconds"]) for x in dec)
    median = times[len(times) // 2] if times else 0.0
    u = s.get("detection_updates", {})
    finished = "yes" if s["finished"] else "no: " + s["stop_reason"]
    name = s["strategy"] + (" alpha %g" % s["alpha"] if s["strategy"] == "infogain" else "")
    return (f"| {s['seed']} | {name} | {s['distance_m']:.0f} m | {finished} | "
            f"{100 * s['explored_fraction']:.1f} / {100 * s['observed_fraction']:.1f} % | "
            f"{100 * s['map_error']:.2f} % | {max_pose:.2f} m | "
            f"{s['cameras_mapped']} / {s['cameras_total']} | "
            f"{s['camera_median_error_m']:.3f} m / {s['camera_median_error_deg']:.2f} deg | "
            f"{u.get('gated', 0)} / {u.get('updated', 0)} | {median:.2f} s |")


def decisions(d):
    dec = list(csv.DictReader(open(d + "/decisions.csv")))
    if not dec:
        sys.exit(f"{d}/decisions.csv: no decisions")
    return dec


def at_distance(d, limit):
    rows = [x for x in decisions(d) if float(x["distance_m"]) <= limit + 1e-9]
    if not rows:
        sys.exit(f"{d}/decisions.csv: no decision at or below {limit:.0f} m")
    return rows[-1]


def median(values):
    v = sorted(values)
    if not v:
        return float("nan")
    m = len(v) // 2
    return v[m] if len(v) % 2 else 0.5 * (v[m - 1] + v[m])


def camera(mapped, error_m):
    return f"{float(error_m):.3f} m" if int(mapped) > 0 else "-"


def run_stats(d):
    dec = decisions(d)
    dist = [float(x["distance_m"]) for x in dec]
    hops = [b - a for a, b in zip(dist, dist[1:]) if b > a]
    return median(float(x["pose_error_m"]) for x in dec), median(hops)


def final_state(d):
    s = json.load(open(d + "/summary.json"))
    return {"distance_m": s["distance_m"], "explored_fraction": s["explored_fraction"],
            "map_error": s["map_error"], "cameras_mapped": s["cameras_mapped"],
            "camera_median_error_m": s["camera_median_error_m"]}


def state_at(d, limit):
    """d's final state if it ended at or before 'limit' metres, else its last
    decision at or below 'limit' (as `report --suite strategies` pairs)."""
    f = final_state(d)
    return f if f["distance_m"] <= limit + 1e-6 else at_distance(d, limit)


def paired_summary(rows, title):
    """Mean of each side, mean paired difference +- its standard error, and
    on how many seeds OTHER is lower (explored: higher)."""
    print()
    print(f"| {title} | base | other | difference (mean +- SE) | other better on |")
    print("|---|---:|---:|---:|---:|")
    for key, label, scale, fmt, higher in (
            ("map_error", "map error (%)", 100, "%.2f", False),
            ("camera_median_error_m", "camera median (cm)", 100, "%.1f", False),
            ("explored_fraction", "explored (%)", 100, "%.1f", True)):
        pairs = [(scale * float(b[key]), scale * float(o[key])) for b, o in rows
                 if not key.startswith("camera") or
                 (int(b["cameras_mapped"]) > 0 and int(o["cameras_mapped"]) > 0)]
        if not pairs:
            continue
        n = len(pairs)
        diff = [y - x for x, y in pairs]
        mean = sum(diff) / n
        se = (sum((v - mean) ** 2 for v in diff) / (n - 1) / n) ** 0.5 if n > 1 else 0.0
        better = sum(1 for x, y in pairs if (y > x if higher else y < x))
        print(f"| {label} | {fmt % (sum(x for x, _ in pairs) / n)} | "
              f"{fmt % (sum(y for _, y in pairs) / n)} | {fmt % mean} +- {fmt % se} | "
              f"{better} of {n} |")


def matched(pairs):
    print("| seed | base: distance | explored / map error / camera median | other: distance | "
          "explored / map error / camera median | median pose error base / other | "
          "median hop base / other |")
    print("|---:|---:|---|---:|---|---|---|")
    rows, finals = [], []
    for pair in pairs:
        base, sep, other = pair.rpartition(":")
        if not sep or not base or not other:
            sys.exit(f"--matched: '{pair}' is not BASE:OTHER")
        seed = json.load(open(base + "/summary.json"))["seed"]
        limit = min(final_state(base)["distance_m"], final_state(other)["distance_m"])
        b, o = state_at(base, limit), state_at(other, limit)
        rows.append((b, o))
        finals.append((final_state(base), final_state(other)))
        pb, hb = run_stats(base)
        po, ho = run_stats(other)
        print(f"| {seed} | {float(b['distance_m']):.0f} m | "
              f"{100 * float(b['explored_fraction']):.1f} % / "
              f"{100 * float(b['map_error']):.2f} % / "
              f"{camera(b['cameras_mapped'], b['camera_median_error_m'])} | "
              f"{float(o['distance_m']):.0f} m | {100 * float(o['explored_fraction']):.1f} % / "
              f"{100 * float(o['map_error']):.2f} % / "
              f"{camera(o['cameras_mapped'], o['camera_median_error_m'])} | "
              f"{pb:.3f} / {po:.3f} m | {hb:.1f} / {ho:.1f} m |")
    paired_summary(rows, "at comparable distance")
    paired_summary(finals, "at each run's end")


def main(dirs):
    print("| seed | strategy | distance | finished | explored / observed | map error | "
          "max pose error | cameras | camera median | gated / updated | decision time (median) |")
    print("|---:|---|---:|---|---:|---:|---:|---:|---|---:|---:|")
    for d in dirs:
        print(row(d))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    if sys.argv[1] == "--matched":
        matched(sys.argv[2:])
    else:
        main(sys.argv[1:])
