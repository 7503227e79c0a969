"""Plot specs for an analysis's ``results["plots"]`` (the live statistics' plots, issue 10).

A spec is what ``templates/analysis/_plot.html`` and ``static/js/app.js`` draw (uPlot):
``{"id", "title", "x_label", "y_label", "x": [...], "series": [{"label", "values", "color",
"dash"}], "log_x"}``, every value a finite float (JSON-able), every series as long as ``x``.
The colours are the logbook's (:mod:`app.web.logbook`).

Examples
--------
>>> p = plot("p", "T", "n", "′", [1, 2], [series("a", [0.5, 0.25])])
>>> p["x"], p["series"][0]["values"], p["series"][0]["dash"]
([1.0, 2.0], [0.5, 0.25], False)
>>> downsample_indices(5, 3)
[0, 2, 4]
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any

__all__ = ["BLUE", "GREY", "ORANGE", "PURPLE", "RED", "downsample_indices", "plot", "series"]

BLUE = "#1f5f99"
PURPLE = "#6b4c9a"
ORANGE = "#b35900"
RED = "#a31515"
GREY = "#666666"

MAX_POINTS = 400
"""The most points a plot carries (a drift run's chart is downsampled to it)."""


def _finite(values: Iterable[float], what: str) -> list[float]:
    out = [float(v) for v in values]
    for v in out:
        if not math.isfinite(v):
            raise ValueError(f"plot {what}: a value is not finite ({v})")
    return out


def series(
    label: str, values: Iterable[float], color: str = BLUE, *, dash: bool = False
) -> dict[str, Any]:
    """One line of a plot.

    Parameters
    ----------
    label : str
        Its legend.
    values : iterable of float
        One finite value per x.
    color : str
        CSS colour.
    dash : bool
        Dashed (a limit, a target, a marker).

    Returns
    -------
    dict
    """
    return {"label": label, "values": _finite(values, label), "color": color, "dash": dash}


def plot(
    pid: str,
    title: str,
    x_label: str,
    y_label: str,
    x: Iterable[float],
    lines: list[dict[str, Any]],
    *,
    log_x: bool = False,
) -> dict[str, Any]:
    """A plot spec, checked: finite values, every series as long as ``x``.

    Parameters
    ----------
    pid : str
        Its id (unique on a page).
    title, x_label, y_label : str
        What it shows, in words with units.
    x : iterable of float
        The abscissae.
    lines : list of dict
        :func:`series`.
    log_x : bool
        A logarithmic x axis.

    Returns
    -------
    dict

    Raises
    ------
    ValueError
        A non-finite value or a series of another length than ``x``.
    """
    xs = _finite(x, "x")
    for s in lines:
        if len(s["values"]) != len(xs):
            raise ValueError(
                f"plot {pid}: series {s['label']!r} has {len(s['values'])} values for {len(xs)} x"
            )
    return {
        "id": pid,
        "title": title,
        "x_label": x_label,
        "y_label": y_label,
        "x": xs,
        "series": lines,
        "log_x": log_x,
    }


def downsample_indices(n: int, most: int = MAX_POINTS) -> list[int]:
    """At most ``most`` indices of ``n`` samples, evenly spread, the first and last kept.

    Parameters
    ----------
    n : int
        The samples.
    most : int
        The most to keep (≥ 2).

    Returns
    -------
    list of int
        Increasing indices.
    """
    if n <= most:
        return list(range(n))
    step = (n - 1) / (most - 1)
    return sorted({round(i * step) for i in range(most)})
