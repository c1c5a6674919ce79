#!/usr/bin/env python3
"""Figures of the strategies report (`sightline report --suite strategies`).

Usage: plot_strategies.py DIR

Reads DIR/summary.csv and DIR/timeline.csv and writes, as PNG and SVG:
  fig_explored_vs_distance   explored area against distance, one panel per
                             world, one line per strategy (mean over seeds,
                             binned by distance)
  fig_METRIC                 per metric of summary.csv: mean ± standard error
                             per world (groups) and strategy (bars)
Exit status 3 when matplotlib is not available (the command then reports the
figures as skipped).
"""
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError as e:  # pragma: no cover - depends on the machine
    print(f"matplotlib not available: {e}", file=sys.stderr)
    sys.exit(3)

from plot_common import read, save  # noqa: E402 (after the matplotlib check)

METRICS = [
    ("explored_fraction", "Explored fraction of the reachable area"),
    ("distance_m", "Distance travelled (m)"),
    ("map_error", "Map error (fraction of known cells)"),
    ("trajectory_error_m", "Trajectory error (m)"),
    ("camera_median_error_m", "Camera position error, median (m)"),
    ("camera_median_error_deg", "Camera orientation error, median (deg)"),
    ("mean_decision_s", "Time per decision (s)"),
]



def ordered(rows, key):
    out = []
    for r in rows:
        if r[key] not in out:
            out.append(r[key])
    return out



def metric_figure(out_dir, summary, worlds, strategies, metric, label):
    fig, ax = plt.subplots(figsize=(max(5.0, 1.6 * len(worlds) + 3.0), 4.0))
    width = 0.8 / max(1, len(strategies))
    for k, s in enumerate(strategies):
        xs, ys, es = [], [], []
        for i, w in enumerate(worlds):
            r = [r for r in summary if r["world"] == w and r["strategy"] == s]
            if not r or r[0][metric + "_mean"] == "":
                continue
            xs.append(i - 0.4 + width * (k + 0.5))
            ys.append(float(r[0][metric + "_mean"]))
            es.append(float(r[0][metric + "_se"]))
        ax.bar(xs, ys, width, yerr=es, capsize=3, label=s)
    ax.set_xticks(range(len(worlds)))
    ax.set_xticklabels(worlds)
    ax.set_ylabel(label)
    ax.set_title(label + " by world and strategy")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize="small")
    save(plt, fig, out_dir, "fig_" + metric)


def explored_figure(out_dir, timeline, worlds, strategies):
    fig, axes = plt.subplots(1, len(worlds), figsize=(5.0 * len(worlds), 4.0), squeeze=False)
    for ax, w in zip(axes[0], worlds):
        for s in strategies:
            runs = {}
            for r in timeline:
                if r["world"] == w and r["strategy"] == s:
                    runs.setdefault(r["seed"], []).append(
                        (float(r["distance_m"]), float(r["explored_area_m2"])))
            for i, pts in enumerate(runs.values()):
                pts.sort()
                ax.plot([p[0] for p in pts], [p[1] for p in pts], alpha=0.8,
                        color=f"C{strategies.index(s)}", label=s if i == 0 else None)
        ax.set_title(w)
        ax.set_xlabel("Distance travelled (m)")
        ax.set_ylabel("Explored area (m²)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    save(plt, fig, out_dir, "fig_explored_vs_distance")


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = sys.argv[1]
    matplotlib.rcParams["svg.hashsalt"] = "sightline"
    summary = read(os.path.join(d, "summary.csv"))
    timeline = read(os.path.join(d, "timeline.csv"))
    worlds, strategies = ordered(summary, "world"), ordered(summary, "strategy")
    explored_figure(d, timeline, worlds, strategies)
    for metric, label in METRICS:
        metric_figure(d, summary, worlds, strategies, metric, label)
    return 0


if __name__ == "__main__":
    sys.exit(main())
