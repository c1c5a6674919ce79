#!/usr/bin/env python3
"""Figures of the meger2008 report (Meger, Rekleitis & Dudek 2008, Fig. 6 and 7).

Usage: plot_meger2008.py DIR

Reads DIR/summary_single_path.csv and DIR/summary_exploration.csv (written by
`sightline report --suite meger2008`) and writes, as PNG and SVG:
  fig6_distance      route length vs network size, one line per alpha
  fig6_uncertainty   robot covariance trace on arrival vs size, per alpha
  fig7_distance      total distance of the exploration vs size, per strategy
  fig7_uncertainty   final sqrt(trace) of the camera-map covariance vs size
Error bars are standard errors of the mean. Exit status 3 when matplotlib is
not available (the command then reports the figures as skipped).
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

STRATEGY_LABELS = {
    "dfs": "Depth first",
    "return-to-origin": "Return to origin",
    "return-to-nearest": "Return to nearest",
    "astar": "A* planning",
}
STRATEGY_MARKERS = {"dfs": "o", "return-to-origin": "s", "return-to-nearest": "^", "astar": "D"}



def series(rows, key, x, y, e):
    """{key value: ([x], [y], [err])}, in order of first appearance."""
    out = {}
    for r in rows:
        s = out.setdefault(r[key], ([], [], []))
        s[0].append(float(r[x]))
        s[1].append(float(r[y]))
        s[2].append(float(r[e]))
    return out


def plot(out_dir, name, groups, labels, markers, xlabel, ylabel, title):
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    for k, (xs, ys, es) in groups.items():
        ax.errorbar(xs, ys, yerr=es, marker=markers.get(k, "o"), capsize=3, label=labels.get(k, k))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend()
    save(plt, fig, out_dir, name)


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = sys.argv[1]
    matplotlib.rcParams["svg.hashsalt"] = "sightline"
    single = read(os.path.join(d, "summary_single_path.csv"))
    explore = read(os.path.join(d, "summary_exploration.csv"))
    alphas = series(single, "alpha", "size", "distance_mean_m", "distance_se_m")
    alpha_labels = {a: f"alpha = {a}" for a in alphas}
    alpha_markers = {a: m for a, m in zip(alphas, "osD^v<>")}
    plot(d, "fig6_distance", alphas, alpha_labels, alpha_markers, "Number of landmarks",
         "Route length (m)", "Single path: distance vs graph size (Fig. 6a)")
    plot(d, "fig6_uncertainty",
         series(single, "alpha", "size", "final_robot_trace_mean", "final_robot_trace_se"),
         alpha_labels, alpha_markers, "Number of landmarks",
         "Robot covariance trace on arrival (m² + rad²)",
         "Single path: final robot uncertainty (Fig. 6b)")
    plot(d, "fig7_distance", series(explore, "strategy", "size", "distance_mean_m", "distance_se_m"),
         STRATEGY_LABELS, STRATEGY_MARKERS, "Number of landmarks", "Total distance travelled (m)",
         "Exploration: distance vs graph size (Fig. 7a)")
    plot(d, "fig7_uncertainty",
         series(explore, "strategy", "size", "map_sqrt_trace_mean", "map_sqrt_trace_se"),
         STRATEGY_LABELS, STRATEGY_MARKERS, "Number of landmarks",
         "sqrt(trace) of the camera-map covariance",
         "Exploration: final map uncertainty (Fig. 7b)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
