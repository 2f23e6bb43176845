"""What every figure shares (the report's and the study summaries'): the colours of the runs,
and PNG files written without a version string, so that regenerating a figure that did not
change gives the same bytes."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display, also on a cluster node
import matplotlib.pyplot as plt  # noqa: E402

#: One colour per run, in the order of the runs.
COLORS = ["tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown"]
PNG_OPTIONS = {"dpi": 110, "metadata": {"Software": None}}


def save_png(fig, path: Path) -> Path:
    """Lay out ``fig``, write it to ``path`` (its folder made if missing) and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, **PNG_OPTIONS)
    plt.close(fig)
    return path
