#!/usr/bin/env python3
"""Figures of the stachniss2005 report (Stachniss, Grisetti & Burgard 2005).

Usage: plot_stachniss2005.py DIR

Reads DIR/entropy.csv, DIR/utilities.csv and DIR/actions.csv (written by
`sightline report --suite stachniss2005`) and writes, as PNG and SVG:
  fig5_entropy     map, trajectory and total entropy against time, the
                   decisions that chose a loop closing marked (Fig. 5)
  fig4_utilities   E[U] of every candidate at three decisions, the chosen one
                   marked (Fig. 4)
  fig7_actions     action kinds chosen per strategy (Fig. 7)
Exit status 3 when matplotlib is not available.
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

KINDS = ["exploration", "place_revisit", "loop_closing", "camera_revisit", "origin"]




def entropy_figure(d, rows):
    """One panel per entropy (their scales differ by orders of magnitude)."""
    t = [float(r["time_s"]) for r in rows]
    closes = [float(r["time_s"]) for r in rows if r["chosen_kind"] == "loop_closing"]
    fig, axes = plt.subplots(3, 1, figsize=(6.5, 6.5), sharex=True)
    for k, (ax, (col, label)) in enumerate(zip(axes, (("total_entropy", "total"),
                                                      ("map_entropy", "map"),
                                                      ("trajectory_entropy", "trajectory")))):
        ax.plot(t, [float(r[col]) for r in rows], marker=".", color=f"C{k}")
        for i, x in enumerate(closes):
            ax.axvline(x, color="grey", ls="--", lw=0.8,
                       label="loop closing chosen" if i == 0 else None)
        ax.set_ylabel(f"{label} (nats)")
        ax.grid(True, alpha=0.3)
        if closes and k == 0:
            ax.legend(fontsize="small")
    axes[0].set_title("Entropy during an infogain run (cf. Stachniss 2005, Fig. 5)")
    axes[-1].set_xlabel("Time (s)")
    save(plt, fig, d, "fig5_entropy")


def utilities_figure(d, rows):
    decisions = []
    for r in rows:
        if r["decision"] not in decisions:
            decisions.append(r["decision"])
    if not decisions:
        return
    fig, axes = plt.subplots(1, len(decisions), figsize=(4.5 * len(decisions), 4.0),
                             squeeze=False)
    for ax, dec in zip(axes[0], decisions):
        rs = [r for r in rows if r["decision"] == dec]
        u = [float(r["utility"]) for r in rs]
        colors = [f"C{KINDS.index(r['kind']) if r['kind'] in KINDS else 0}" for r in rs]
        bars = ax.bar(range(len(rs)), u, color=colors)
        for b, r in zip(bars, rs):
            if r["chosen"] == "1":
                b.set_edgecolor("black")
                b.set_linewidth(2.0)
                ax.annotate("chosen", (b.get_x() + b.get_width() / 2, b.get_height()),
                            ha="center", va="bottom", fontsize="small")
        ax.set_xticks(range(len(rs)))
        ax.set_xticklabels([r["label"] for r in rs], rotation=70, fontsize="x-small")
        ax.set_title(f"decision {dec} (t = {float(rs[0]['time_s']):.0f} s)")
        ax.set_ylabel("E[U] = E[I] - alpha cost")
        ax.axhline(0.0, color="black", lw=0.6)
        ax.grid(True, axis="y", alpha=0.3)
    handles = [plt.Rectangle((0, 0), 1, 1, color=f"C{i}") for i in range(len(KINDS))]
    axes[0][-1].legend(handles, KINDS, fontsize="x-small")
    save(plt, fig, d, "fig4_utilities")


def actions_figure(d, rows):
    fig, ax = plt.subplots(figsize=(6.5, 4.0))
    width = 0.8 / max(1, len(rows))
    for k, r in enumerate(rows):
        xs = [i - 0.4 + width * (k + 0.5) for i in range(len(KINDS))]
        ax.bar(xs, [int(r[c]) for c in KINDS], width, label=r["strategy"])
    ax.set_xticks(range(len(KINDS)))
    ax.set_xticklabels(KINDS, fontsize="small")
    ax.set_ylabel("Times chosen")
    ax.set_title("Actions chosen by strategy (cf. Stachniss 2005, Fig. 7)")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend()
    save(plt, fig, d, "fig7_actions")


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = sys.argv[1]
    matplotlib.rcParams["svg.hashsalt"] = "sightline"
    entropy_figure(d, read(os.path.join(d, "entropy.csv")))
    utilities_figure(d, read(os.path.join(d, "utilities.csv")))
    actions_figure(d, read(os.path.join(d, "actions.csv")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
