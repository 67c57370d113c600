"""Numbers of several runs as the report's text: mean ± standard deviation over the runs.

:func:`stats` (mean, std with ddof 1, n, values of a metric over runs), :func:`fmt` (its
text), :class:`Cell` (the text of one table cell for the runs at one velocity). Used by the
report (:mod:`dm2tools.report`) and by the analyses' report rows (:mod:`dm2tools.catalog`).
"""

import math

import numpy as np

from .validation import get


def stats(values):
    vals = [float(v) for v in values if v is not None and not (isinstance(v, float)
                                                             and math.isnan(v))]
    if not vals:
        return None
    arr = np.array(vals)
    return {"mean": float(arr.mean()), "std": float(arr.std(ddof=1)) if len(arr) > 1 else None,
            "n": len(arr), "values": vals}


def fmt(st, scale=1.0, digits=3, unit="", runs=True):
    """'mean ± std' of a stats dict, scaled ('—' if None; no ± for one run or a constant);
    ``runs`` appends '(n runs)' when there are several."""
    if st is None:
        return "—"
    m = st["mean"] * scale
    u = f" {unit}" if unit else ""
    integer = scale == 1.0 and all(float(x).is_integer() for x in st["values"])
    text = f"{m:.0f}" if integer and abs(m) < 1e6 and (st["n"] == 1 or not st["std"]) else (
        f"{m:.{digits}g}")
    if st["n"] > 1 and st["std"] and st["std"] > 1e-6 * abs(st["mean"]):
        text += f" ± {st['std'] * scale:.2g}"
    text += u
    return text + (f" ({st['n']} runs)" if runs and st["n"] > 1 else "")


def fmt_stats(st, scale=1.0, digits=3, unit=""):
    """:func:`fmt` without the '(n runs)'."""
    return fmt(st, scale, digits, unit, runs=False)


class Cell:
    """The text of one table cell for the runs at velocity ``v``: ``q(path, ...)`` formats a
    metric (mean ± std over the runs), ``done(text)`` appends '(n runs)' once."""

    def __init__(self, groups, v):
        self.v = v
        self.runs = groups.get(v, [])
        self.n = 0

    @property
    def missing(self):
        return f"no run at {self.v} m/s" if not self.runs else None

    def q(self, path, scale=1.0, digits=3, unit=""):
        st = stats(get(m, path) for m in self.runs)
        if st:
            self.n = max(self.n, st["n"])
        return fmt(st, scale, digits, unit, runs=False)

    def mean_only(self, path, scale=1.0, digits=3):
        st = stats(get(m, path) for m in self.runs)
        return "—" if st is None else f"{st['mean'] * scale:.{digits}g}"

    def done(self, text):
        if self.missing:
            return self.missing
        return text + (f" ({self.n} runs)" if self.n > 1 else "")
