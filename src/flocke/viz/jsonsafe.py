"""JSON-ready values for the dashboard's answers: plain Python, finite numbers, compact charts.

`clean` turns numpy values into Python ones, non-finite floats into None and binary blobs
into a size note; `compact` shortens chart values to a few significant digits; `figure_json`
writes a `flocke.viz.figures.Figure` as a dict with every line downsampled.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from flocke.viz.figures import Figure, Line
from flocke.viz.series import downsample


def clean(v: Any) -> Any:
    """JSON-safe copy: numpy to Python values, non-finite floats to None, binary blobs to a size note."""
    if isinstance(v, dict):
        return {str(k): clean(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [clean(x) for x in v]
    if isinstance(v, np.ndarray):
        return clean(v.tolist())
    if isinstance(v, np.generic):
        return clean(v.item())
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, bytes | bytearray):
        return f"<{len(v)} bytes>"
    return v


def compact(values: np.ndarray, digits: int = 6) -> list:
    """Chart values for JSON: ``digits`` significant digits, non-finite values as None."""
    return [float(f"{v:.{digits}g}") if math.isfinite(v) else None for v in np.asarray(values, dtype=float).tolist()]


def _line_json(line: Line, n: int) -> dict:
    x, y = downsample(line.x, line.y, n)
    return {"label": line.label, "style": line.style, "n": len(line.x), "x": x, "y": compact(y)}


def figure_json(f: Figure, n: int) -> dict:
    """A figure as the dashboard charts it: its panels' lines downsampled to about ``n`` points each."""
    return {
        "key": f.key,
        "title": f.title,
        "panels": [
            {
                "key": p.key,
                "title": p.title,
                "ylabel": p.ylabel,
                "marks": p.marks,
                "lines": [_line_json(line, n) for line in p.lines],
            }
            for p in f.panels
        ],
        "timelines": [{"key": t.key, "title": t.title, "segments": t.segments} for t in f.timelines],
    }
