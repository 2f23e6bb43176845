"""Numbers and tables as text, shared by the report, the study summaries and the command line."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def fmt(x: Any) -> str:
    """A number for a table or a sentence: three significant digits, ``—`` for none."""
    if x is None:
        return "—"
    if isinstance(x, (float, np.floating)):
        x = float(x)
        if math.isnan(x):
            return "nan"
        if x == 0:
            return "0"
        return f"{x:.3g}"
    return str(x)


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table (a ``|`` inside a cell escaped)."""

    def cell(x: str) -> str:
        return x.replace("|", "\\|")  # "max|e|" must not split the column

    lines = ["| " + " | ".join(map(cell, header)) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(map(cell, r)) + " |" for r in rows]
    return "\n".join(lines)


def text_table(header: list[str], rows: list[list[str]]) -> str:
    """A plain-text table with aligned columns (the command line's output)."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))
    sep = "  ".join("-" * w for w in widths)
    body = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in rows]
    return "\n".join([line, sep] + body)
