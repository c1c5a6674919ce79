"""Helpers shared by the report figure scripts (plot_*.py in this folder)."""
import csv
import os


def read(path):
    """The rows of a CSV file as dicts by column name."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def save(plt, fig, out_dir, name):
    """Writes NAME.png and NAME.svg into OUT_DIR and closes the figure."""
    fig.tight_layout()
    for ext in ("png", "svg"):
        # SVGs without dates or random ids, so reruns give the same files.
        meta = {"Date": None} if ext == "svg" else {}
        fig.savefig(os.path.join(out_dir, f"{name}.{ext}"), dpi=110, metadata=meta)
    plt.close(fig)
