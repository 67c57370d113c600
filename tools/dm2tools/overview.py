"""The validation report's one-page overview: every check of :data:`dm2tools.validation.BANDS`
on one axis, each normalised to its own band.

One row per check (R1 ... R12, per velocity): the paper's band is the grey bar from 0 to 1
(the band's lower edge at 0, its upper edge at 1), the paper's value a star, this project's
mean over the seeds a square with the standard deviation over the seeds as its error bar, each
seed a dot; the numbers themselves, the band and the verdict are written beside the row. A band
of one value (e.g. 0 ejected elements) is a line at 0 and one unit of the value (|value|, or 1
for 0) per step; an open band (> 0) a bar from 0 to the right edge; a check without a band
(R8, length-dependent) is drawn around the paper's value (0.7-1.3 of it from 0 to 1, an
outline only). Points beyond the axis are drawn at its edge as triangles.
"""

import math

import numpy as np

#: the range of the normalised axis (the band is 0..1)
ZMIN, ZMAX = -1.5, 2.5
COLOURS = {"within": "tab:green", "outside": "tab:red", "length-dependent": "tab:blue"}


def normalisation(check):
    """(x0, w, band) of a check: its values x are drawn at z = (x - x0) / w, the band at
    ``band`` = (z_lo, z_hi) (None for a check without a band; z_hi may be inf)."""
    lo, hi, paper = check.lo, check.hi, check.paper
    if check.kind == "length" or (lo is None and hi is None):
        if paper:
            return 0.7 * paper, 0.6 * abs(paper), None
        return 0.0, 1.0, None
    if lo is None:
        w = abs(hi) or 1.0
        return hi - w, w, (-math.inf, 1.0)
    if hi is None or not math.isfinite(hi):
        return lo, abs(lo) or 1.0, (0.0, math.inf)
    if hi == lo:
        return lo, abs(lo) or 1.0, (0.0, 0.0)
    return lo, hi - lo, (0.0, 1.0)


def normalised(check, verdict):
    """The normalised numbers of one check's verdict (:func:`dm2tools.validation.evaluate`):
    a dict with key, x0, w, band, paper, mean, err (std / w, 0 without a std), values (one
    per seed; None where there is no number)."""
    x0, w, band = normalisation(check)

    def z(x):
        return None if x is None else (float(x) - x0) / w

    mean = verdict.get("mean")
    std = verdict.get("std")
    return {"key": check.key, "x0": x0, "w": w, "band": band,
            "paper": z(check.paper), "mean": z(mean),
            "err": (std / w) if (std is not None and mean is not None) else 0.0,
            "values": [z(x) for x in verdict.get("values", [])],
            "status": verdict.get("status")}


def _value_text(check, vd):
    if vd.get("mean") is None:
        return vd.get("text", "no value")
    text = check.show(vd["mean"], unit=False)
    if vd.get("std") is not None and vd["std"] > 1e-6 * abs(vd["mean"]):
        text += f" ± {vd['std'] * check.scale:.2g}"
    return text + (f" {check.unit}" if check.unit else "") + f" (n = {vd['n']})"


def _short_verdict(vd):
    status = vd.get("status", "")
    if status == "within":
        n = vd.get("n_inside")
        return "within" + (f" ({n}/{vd['n']})" if n is not None and vd["n"] > 1 else "")
    if status == "outside":
        n = vd.get("n_inside")
        return "outside" + (f" ({n}/{vd['n']} in)" if n is not None and vd["n"] > 1 else "")
    if status == "length-dependent":
        ratio = vd.get("ratio")
        return "length-dep." + (f" (×{ratio:.2f})" if ratio is not None else "")
    return status


def _clip(z):
    return min(max(z, ZMIN), ZMAX)


def validation_overview(verdicts, folder, name="validation_overview.png"):
    """Draw the one-page overview of ``verdicts`` ({check key: verdict} of
    :func:`dm2tools.validation.evaluate_all`) into ``<folder>/<name>``. Returns (path, rows):
    rows the :func:`normalised` numbers of every check drawn, top to bottom."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from .figures import _save
    from .validation import BANDS

    checks = [c for cs in BANDS.values() for c in cs]
    n = len(checks)
    fig, ax = plt.subplots(figsize=(12, 0.42 * n + 1.8), constrained_layout=True)
    rows = []
    labels = []
    for k, c in enumerate(checks):
        y = n - 1 - k
        vd = verdicts[c.key]
        r = normalised(c, vd)
        rows.append(r)
        at = f"{c.v}/{c.over}" if c.over else f"{c.v} m/s"
        labels.append(f"{c.row} {at}: {c.label}")
        band = r["band"]
        if band is None:
            ax.add_patch(Rectangle((0, y - 0.3), 1, 0.6, fill=False, ec="0.55", ls="--",
                                   lw=1, zorder=0))
        elif band[0] == band[1]:
            ax.plot([band[0]] * 2, [y - 0.32, y + 0.32], color="0.55", lw=4, zorder=0)
        else:
            b0, b1 = max(band[0], ZMIN - 1), min(band[1], ZMAX + 1)
            ax.add_patch(Rectangle((b0, y - 0.3), b1 - b0, 0.6, color="0.82", zorder=0))
        if r["paper"] is not None:
            ax.plot(_clip(r["paper"]), y, "*", color="k", ms=10, zorder=3)
        col = COLOURS.get(r["status"], "0.3")
        vals = [v for v in r["values"] if v is not None]
        if vals:
            jit = np.linspace(-0.15, 0.15, len(vals)) if len(vals) > 1 else [0.0]
            for j, v in zip(jit, vals):
                ax.plot(_clip(v), y + 0.18 + j * 0.5, "<" if v < ZMIN else ">" if v > ZMAX
                        else "o", ms=3.5, color=col, alpha=0.7, zorder=4, clip_on=False)
        if r["mean"] is not None:
            m = r["mean"]
            ax.errorbar(_clip(m), y - 0.12, xerr=r["err"] if ZMIN <= m <= ZMAX else None,
                        fmt="<" if m < ZMIN else ">" if m > ZMAX else "s", color=col, ms=6,
                        capsize=3, zorder=5, clip_on=False)
        ax.text(1.01, y, f"{_value_text(c, vd)};  band {c.band()};  {_short_verdict(vd)}",
                transform=ax.get_yaxis_transform(), va="center", fontsize=7.5, color="0.15")
    ax.set_yticks(range(n))
    ax.set_yticklabels(labels[::-1], fontsize=8)
    ax.set_ylim(-0.7, n - 0.3)
    ax.set_xlim(ZMIN, ZMAX)
    ax.axvline(0, color="0.6", lw=0.6, ls=":")
    ax.axvline(1, color="0.6", lw=0.6, ls=":")
    for k in range(n - 1):
        if checks[k].row != checks[k + 1].row:
            ax.axhline(n - 1 - k - 0.5, color="0.85", lw=0.8)
    ax.set_xlabel("normalised to each check's band: lower edge 0, upper edge 1 (one value: "
                  "0, one unit of it per step; no band: 0.7–1.3 × the paper's value)",
                  fontsize=8)
    ax.set_title("Validation overview: the paper's band (grey), its value (star), this "
                 "project's mean ± std over the seeds (square), each seed (dots); green "
                 "within, red outside, blue length-dependent; beyond the axis: triangles",
                 fontsize=9)
    return _save(fig, folder, name), rows
