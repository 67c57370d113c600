"""The validation report: the paper's results R1-R12 beside this project's, with verdicts.

:func:`build_report` takes the metrics of one or more runs (each a ``metrics.json`` written by
``dm2 analyze``), groups them by impact velocity, and writes into its folder:

* ``report.md``: first the command that generated it; the main table, one row per result and
  velocity: # | quantity and definition | paper | experiment | this project (mean ± standard
  deviation over the seeds, n) | verdict (against the bands of
  :data:`dm2tools.validation.BANDS`) | reason / note (from a hand-written ``findings.json`` or
  ``findings.md`` in the folder); the bands and their sources; the largest vortices per
  velocity; the vortex detector on synthetic fields (:mod:`dm2tools.detector_check`); R10's
  relaxation time or why there is none; R12's cracks and what broke the links; the details and
  the definitions in full; the main numbers per velocity; the runs;
* ``metrics.json``: every run's metrics, mean, standard deviation and count per velocity, the
  table, the verdicts, the detector check, the crack statistics;
* ``figures/``: ``summary.png`` (every check across the seeds), ``vortex_detector_check.png``
  and the figures of one representative run per velocity, ``figures/v<V>_s<seed>/``.

With several runs at one velocity (different seeds) the project's value is mean ± standard
deviation (ddof = 1) over them.
"""

import json
import math
import os
import re
import shutil
import subprocess
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .pipeline import clean
from .validation import by_velocity, get  # noqa: F401 (get: part of this module's API)

GPA, UM, NS = 1e-9, 1e6, 1e9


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

    def done(self, text):
        if self.missing:
            return self.missing
        return text + (f" ({self.n} runs)" if self.n > 1 else "")


def _length_note(c):
    return f"specimen {c.q('specimen_width', UM, 3)} × {c.q('specimen_length', UM, 3)} µm"


def table_rows(groups):
    """The rows of the validation table: dicts with keys id, figure, paper, experiment,
    project, how."""
    rows = []
    c = Cell(groups, 250)
    rows.append(dict(
        id="R1", figure="steady shock pressure behind the front, 250 m/s", paper="8.0 GPa",
        experiment="jump conditions 9.6 GPa",
        project=c.done(f"p = {c.q('stress.pressure', GPA, 3, 'GPa')}; longitudinal -σyy = "
                       f"{c.q('stress.stress_yy', GPA, 3, 'GPa')}; jump conditions "
                       f"{c.q('stress.pressure_jump', GPA, 3, 'GPa')}; ρ0 U_s u_p with the "
                       f"measured U_s, u_p: {c.q('stress.pressure_momentum_jump', GPA, 3, 'GPa')}"),
        how="per frame, mean of press = -(σxx+σyy)/2 (compute dm2/stress/atom, Eq. 1) over the "
            "elements from 3 µm above the impact end to 4 µm below the front of their 2 µm "
            "column, in the frames with the mean front 15 µm in and still inside; mean over "
            "those frames"))
    c = Cell(groups, 89)
    rows.append(dict(
        id="R2", figure="wave front at 14 ns, 89 m/s",
        paper="non-uniform, 35–45 µm from the impact end", experiment="—",
        project=c.done(f"mean {c.q('front.at_time.mean', UM, 3)} µm, 5–95 % of the columns "
                       f"{c.q('front.at_time.p05', UM, 3)}–"
                       f"{c.q('front.at_time.p95', UM, 3)} µm, "
                       f"min–max {c.q('front.at_time.min', UM, 3)}–"
                       f"{c.q('front.at_time.max', UM, 3)} µm, roughness (std) "
                       f"{c.q('front.at_time.std', UM, 2)} µm; U_s = "
                       f"{c.q('front.shock_speed', 1, 4, 'm/s')} (jump conditions "
                       f"{c.q('front.shock_speed_jump', 1, 4, 'm/s')})"),
        how="per 2 µm column, the first crossing of u_y = v/2 scanning down from the undisturbed "
            "side (1 µm cells, linear interpolation); heights in the lab from the impact end; "
            "statistics over the columns at the dump frame nearest 14 ns; U_s (relative to the "
            "material ahead) = least-squares slope of the mean front against time + v"))
    rows.append(dict(
        id="R3", figure="vortices, 89 m/s",
        paper="transient (lifetime a few ns), 10–15 µm across, one inside a grain, one at a "
              "triple point; ~50 m/s; shear rate ~1e7 1/s", experiment="—",
        project=_vortex_cell(groups, 89),
        how="Graftieaux's Γ2 > 2/π cores on the gridded field (0.5 µm; Galilean invariant, no "
            "bulk removal needed), a Lamb–Oseen vortex in a strained background fitted to the "
            "element velocities: diameter 2 × 1.1209 r_c, v_θ its peak, shear rate v_θ/r_v; "
            "grains holding ≥ 15 % of the elements within r_v; tracked over frames → lifetime"))
    rows.append(dict(
        id="R4", figure="vortices, 250 m/s",
        paper="ubiquitous, < 5 µm; ~3× smaller than at 89 m/s", experiment="—",
        project=_vortex_cell(groups, 250) + _size_ratio(groups),
        how="as R3; the size ratio is the median diameter over all frames at 89 m/s over that "
            "at 250 m/s"))
    for rid, v, paper, exp in (("R5", 89, "13.5 m/s", "14 m/s (Mescheryakov, 178 m/s "
                                                      "symmetric)"),
                               ("R6", 250, "44.6 m/s", "—")):
        c = Cell(groups, v)
        rows.append(dict(
            id=rid, figure=f"free-surface dispersion Δu_FS, {v} m/s", paper=paper,
            experiment=exp,
            project=c.done(f"{c.q('freesurface.du_fs', 1, 3, 'm/s')} over "
                           f"{c.q('freesurface.n_grains', 1, 3)} surface grains, at "
                           f"t = {c.q('freesurface.t_median', NS, 3, 'ns')}"),
            how="standard deviation (ddof 1) over the surface grains of each grain's mean "
                "u_FS = vy + v (its elements that start at the free surface), interpolated to "
                "the first time the mean over the grains reaches v (half of the 2v rise)"))
    parts = []
    for v in (89, 175, 250):
        c = Cell(groups, v)
        parts.append(f"{v}: " + c.done(c.q("freesurface.du_p_over_up", 1, 2)))
    rows.append(dict(
        id="R7", figure="Δu_p / u_p (Δu_p = Δu_FS / 2)",
        paper="0.076 (89); 0.083 (175); 0.089 (250)", experiment="steel 12.4/139 = 0.089",
        project="; ".join(parts), how="Δu_p = Δu_FS / 2 at the median point, over u_p = v"))
    parts = []
    for v in (89, 250):
        c = Cell(groups, v)
        parts.append(f"{v}: " + c.done(f"{c.q('freesurface.t_max_dispersion', NS, 3, 'ns')} "
                                       f"({_length_note(c)})"))
    rows.append(dict(
        id="R8", figure="time of the largest dispersion after impact",
        paper="40.8 ns (89), 33.5 ns (250)", experiment="—", project="; ".join(parts),
        how="time of the largest standard deviation over the grains during the rise (between "
            "the mean's crossings of 10 % and 90 % of 2v); depends on the specimen length"))
    parts = []
    for v in (89, 250):
        c = Cell(groups, v)
        parts.append(f"{v}: " + c.done(f"{c.q('reynolds.re', 1, 2)} (ρ "
                                       f"{c.q('reynolds.rho', 1e-3, 3, 'g/cm³')}, η "
                                       f"{c.q('reynolds.eta', 1, 3, 'Pa s')})"))
    rows.append(dict(
        id="R9", figure="grain Reynolds number Re = ρ D Δu_p / η, D = 12 µm",
        paper="0.029 (89); 0.87 (250)", experiment="Mescheryakov's threshold ~1",
        project="; ".join(parts),
        how="ρ the jump-condition density, D = 12 µm, Δu_p of R5/R6, η = C_n of the run "
            "(Grady's k/p² at the jump pressure)"))
    c = Cell(groups, 89)
    rows.append(dict(
        id="R10", figure="distribution in three grains (front, just behind, farther), 89 m/s",
        paper="Poisson-like in the front → Maxwellian behind; multi-peaked; "
              "τ = l/U_s ≈ 11.5 ns",
        experiment="—",
        project=c.done(f"τ = l/U_s = {c.q('distributions.relaxation_time', NS, 3, 'ns')}, "
                       f"l = {c.q('distributions.relaxation_length', UM, 3, 'µm')}; p(normal) "
                       f"A {c.q('distributions.grains.A.p_normal', 1, 2)}, B "
                       f"{c.q('distributions.grains.B.p_normal', 1, 2)}, C "
                       f"{c.q('distributions.grains.C.p_normal', 1, 2)}"),
        how="per grain, D'Agostino–Pearson K² normality test of u_y = vy + v; l: the first "
            "distance behind the front (6 µm bins, all frames) from which ≤ 20 % of the grains "
            "reject normality (p < 0.05); A, B, C: grains nearest 0, l/2 and l behind the front "
            "at 14 ns"))
    parts = []
    for v in (250, 89):
        c = Cell(groups, v)
        parts.append(f"{v}: " + c.done(
            f"{c.q('ejecta.n_ejecta_final', 1, 3)} ejected elements (and "
            f"{c.q('ejecta.n_before', 1, 3)} detached before the wave arrived), at "
            f"{c.q('ejecta.ratio', 1, 3)} × u_FS, angle to +y {c.q('ejecta.angle_deg', 1, 2)}°, "
            f"grain-boundary share of the freeing breaks "
            f"{c.q('ejecta.freeing_gb_fraction', 1, 2)}, their mean |cos(link, y)| "
            f"{c.q('ejecta.freeing_mean_cos_y', 1, 2)}"))
    rows.append(dict(
        id="R11", figure="ejection from the back free surface",
        paper="at 250 m/s, none at 89 m/s; grain-boundary cracks parallel to the surface; "
              "almost along the wave direction at ~1.3× the mean free-surface velocity",
        experiment="ejecta reported by Remiot et al.", project="; ".join(parts),
        how="elements outside the largest cluster of pairs closer than r_max (so certainly not "
            "linked), above the free surface and faster than it by > 5 % of v, at the last "
            "frame, counted if first detached after the front reached the free surface; "
            "velocities in the specimen's initial frame (u = vy + v); freeing breaks: the "
            "breaks.dump links of those elements"))
    c = Cell(groups, 89)
    rows.append(dict(
        id="R12", figure="fracture inside grains under compression, 89 m/s", paper="none seen",
        experiment="shear bands and fracture (Fig. 8)",
        project=c.done(f"{c.q('breaks.in_compression_interior', 1, 3)} interior breaks "
                       f"(grain boundary: {c.q('breaks.in_compression_grain_boundary', 1, 3)}; "
                       f"all breaks of the run: {c.q('breaks.total', 1, 3)}); cracks among the "
                       f"interior ones {c.q('breaks.compression_cracks.n_cracks', 1, 3)}, "
                       f"isolated broken links "
                       f"{c.q('breaks.compression_cracks.n_isolated', 1, 3)}"),
        how="breaks.dump links with gb = 0 that broke behind the front (the fit of the front) "
            "and more than 3 µm from the impact end, before the front reached the free "
            "surface; cracks: clusters of their midpoints (connected within 1.5 µm) at least "
            "3 µm long"))
    return rows


def _vortex_cell(groups, v):
    c = Cell(groups, v)
    if c.missing:
        return c.missing
    text = c.done(f"at the snapshot ({c.q('vortices.time_of_interest', NS, 3, 'ns')}) "
                  f"{c.q('vortices.snapshot_count', 1, 3)} vortices, median d "
                  f"{c.q('vortices.snapshot_median_diameter', UM, 3, 'µm')}; all frames: "
                  f"{c.q('vortices.n_vortices', 1, 3)} detections, median d "
                  f"{c.q('vortices.median_diameter', UM, 3, 'µm')}, v_θ "
                  f"{c.q('vortices.median_v_theta', 1, 3, 'm/s')}, shear rate "
                  f"{c.q('vortices.median_shear_rate', 1, 2, '1/s')}, median lifetime "
                  f"{c.q('vortices.median_lifetime', NS, 2, 'ns')}; at a grain boundary or "
                  f"triple point: {c.q('vortices.boundary_fraction', 1, 2)}")
    snap = get(c.runs[0], "vortices.snapshot") or []
    if snap:
        big = "; ".join(f"d {s['diameter'] * UM:.1f} µm, v_θ {s['v_theta']:.0f} m/s, "
                        f"{s['location']}" for s in snap[:2])
        text += f"; the largest two in {Path(c.runs[0]['run']).name}: {big}"
    return text


def _size_ratio(groups):
    a = stats(get(m, "vortices.median_diameter") for m in groups.get(89, []))
    b = stats(get(m, "vortices.median_diameter") for m in groups.get(250, []))
    if a is None or b is None or not b["mean"]:
        return ""
    return f"; size ratio 89/250 = {a['mean'] / b['mean']:.2g}"


SUMMARY_ITEMS = (
    ("U_s (m/s)", "front.shock_speed", 1, 4),
    ("U_s jump (m/s)", "front.shock_speed_jump", 1, 4),
    ("p behind front (GPa)", "stress.pressure", GPA, 3),
    ("p jump (GPa)", "stress.pressure_jump", GPA, 3),
    ("Δu_FS (m/s)", "freesurface.du_fs", 1, 3),
    ("Δu_p/u_p", "freesurface.du_p_over_up", 1, 2),
    ("t median (ns)", "freesurface.t_median", NS, 3),
    ("t max dispersion (ns)", "freesurface.t_max_dispersion", NS, 3),
    ("Re", "reynolds.re", 1, 2),
    ("vortices (all frames)", "vortices.n_vortices", 1, 3),
    ("median vortex d (µm)", "vortices.median_diameter", UM, 3),
    ("τ relaxation (ns)", "distributions.relaxation_time", NS, 3),
    ("ejecta (elements)", "ejecta.n_ejecta_final", 1, 3),
    ("breaks (all)", "breaks.total", 1, 3),
)


def _git_state(root):
    """'abc1234' or 'abc1234 (with uncommitted changes)' of the repository at ``root``."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root,
                              capture_output=True, text=True, timeout=10)
        if head.returncode != 0:
            return None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, capture_output=True, text=True, timeout=20)
        return head.stdout.strip() + (" (with uncommitted changes)" if dirty.stdout.strip()
                                      else "")
    except (OSError, subprocess.SubprocessError):
        return None


def _rel(path, base=None):
    """``path`` relative to ``base`` (default the repository root) when inside it."""
    from .campaign import repo_root

    base = Path(base) if base is not None else repo_root()
    try:
        return str(Path(path).resolve().relative_to(Path(base).resolve()))
    except ValueError:
        return str(path)


def _cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def _pm(values, scale=1.0, digits=3, unit=""):
    """'mean ± std unit' of a list of numbers (None/NaN left out), '—' if none."""
    return fmt(stats(values), scale, digits, unit, runs=False)


def representative_runs(groups, key="freesurface.du_fs"):
    """{v: (metrics, why)}: per velocity the run whose ``key`` (Δu_FS, R5-R7) is nearest the
    median over the seeds (the lower seed on a tie); the first seed if no run has it."""
    out = {}
    for v, ms in groups.items():
        ms = sorted(ms, key=lambda m: (m.get("seed") is None, m.get("seed") or 0))
        vals = [(m, get(m, key)) for m in ms]
        ok = [(m, x) for m, x in vals if isinstance(x, (int, float)) and math.isfinite(x)]
        if ok:
            med = float(np.median([x for _, x in ok]))
            m = min(ok, key=lambda t: abs(t[1] - med))[0]
            why = (f"Δu_FS nearest the median over the {len(ok)} seeds ({med:.3g} m/s)"
                   if len(ok) > 1 else "the only run")
        else:
            m, why = ms[0], "the first seed (no run has Δu_FS)"
        out[v] = (m, why)
    return out


def run_label(m):
    return f"v{m['v']:g}_s{m.get('seed')}"


#: PNGs larger than this are stored as 256-colour palette PNGs in the report folder
PNG_QUANTIZE_ABOVE = 300_000


def _copy_png(src, dst):
    """Copy a figure into the report folder (``src`` may be ``dst``: shrunk in place); large
    ones as a 256-colour palette PNG (the figures are flat colour maps and lines: 3-5x
    smaller, visually the same)."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    if Path(src).stat().st_size > PNG_QUANTIZE_ABOVE:
        try:
            from PIL import Image
            with Image.open(src) as im:
                q = im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                                               dither=Image.Dither.NONE)
                q.save(dst, optimize=True)
            return dst
        except Exception:                          # no PIL or an odd file: copy it as it is
            pass
    if Path(src).resolve() != Path(dst).resolve():
        shutil.copyfile(src, dst)
    return dst


def _run_figures(m, figures):
    """{name: png path} of a run: from ``figures`` (as dm2 analyze made them), else the PNGs
    in <run>/analysis/."""
    figs = (figures or {}).get(m["run"])
    if figs:
        return {k: Path(v) for k, v in figs.items() if Path(v).is_file()}
    folder = Path(m["run"]) / "analysis"
    return {p.stem: p for p in sorted(folder.glob("*.png"))} if folder.is_dir() else {}


def _stage_figures(out_dir, reps, figures):
    """The representative runs' figures in out_dir/figures/<v..._s...>/ (copied unless they
    are already inside out_dir); stale folders of that name pattern are removed. Returns
    {v: {name: path relative to out_dir}}."""
    fig_root = out_dir / "figures"
    keep = set()
    out = {}
    for v, (m, _) in reps.items():
        label = run_label(m)
        made = {}
        for name, src in _run_figures(m, figures).items():
            try:
                made[name] = str(src.resolve().relative_to(out_dir.resolve()))
                continue
            except ValueError:
                pass
            dst = _copy_png(src, fig_root / label / f"{name}.png")
            made[name] = str(dst.relative_to(out_dir))
            keep.add(label)
        out[v] = made
    if fig_root.is_dir():
        for d in fig_root.iterdir():
            if d.is_dir() and re.fullmatch(r"v[\d.]+_s-?\w+", d.name) and d.name not in keep:
                shutil.rmtree(d)
    return out


def _noise_estimate(ms):
    """Velocity noise at the element scale for the detector check at one velocity: the median
    standard deviation of u_y inside grains B and C (behind the front) of the runs."""
    vals = [get(m, f"distributions.grains.{g}.std") for m in ms for g in ("B", "C")]
    vals = [x for x in vals if isinstance(x, (int, float)) and math.isfinite(x) and x > 0]
    if not vals:
        return None, None
    return (float(np.median(vals)), "median standard deviation of u_y inside the grains B and "
            "C (behind the front) of its runs")


def largest_vortices(groups, k=3):
    """Per velocity, the ``k`` largest vortices of the snapshot frame (14 ns below 170 m/s,
    18 ns above), rank by rank over the seeds: {v: [{rank, n, diameter, v_theta, shear_rate,
    height (stats dicts), locations {name: count}, time}]}."""
    out = {}
    for v, ms in groups.items():
        ranks = []
        for r in range(k):
            items = [s[r] for m in ms for s in [get(m, "vortices.snapshot") or []]
                     if len(s) > r]
            if not items:
                continue
            locs = {}
            for it in items:
                locs[it.get("location")] = locs.get(it.get("location"), 0) + 1
            ranks.append({"rank": r + 1, "n": len(items),
                          "time": stats(it.get("time") for it in items),
                          "diameter": stats(it.get("diameter") for it in items),
                          "v_theta": stats(it.get("v_theta") for it in items),
                          "shear_rate": stats(it.get("shear_rate") for it in items),
                          "height": stats(it.get("height") for it in items),
                          "locations": locs})
        out[v] = ranks
    return out


def crack_overview(groups):
    """Per velocity, the R12 crack statistics over the seeds: counts (stats), all crack
    lengths by seed, and the orientation and kind of the interior compression breaks pooled
    over the seeds (with the reading of :func:`dm2tools.analysis.cracks.cause_sentence`)."""
    from .analysis.cracks import ANGLE_BINS, cause_sentence

    out = {}
    for v, ms in groups.items():
        cc = [(m.get("seed"), get(m, "breaks.compression_cracks")) for m in ms]
        cc = [(s, c) for s, c in cc if c]
        if not cc:
            out[v] = None
            continue
        nb = len(ANGLE_BINS) - 1
        counts = np.zeros(nb)
        tension = np.zeros(nb)
        kinds = {"tension": 0, "shear": 0}
        for _, c in cc:
            o = c.get("orientation") or {}
            cnt = np.array(o.get("counts") or [0] * nb, dtype=float)
            counts += cnt
            tf = [0.0 if t is None else t for t in (o.get("tension_fraction_by_bin")
                                                    or [0] * nb)]
            tension += cnt * np.array(tf)
            for name in kinds:
                kinds[name] += (o.get("kinds") or {}).get(name, 0)
        total = counts.sum()
        pooled = {"angle_bins": list(ANGLE_BINS), "counts": counts.tolist(),
                  "fractions": [float(c / total) if total else None for c in counts],
                  "tension_fraction_by_bin": [float(t / c) if c else None
                                              for t, c in zip(tension, counts)],
                  "n_oriented": int(total), "kinds": kinds}
        out[v] = {
            "n_runs": len(cc),
            "n_breaks": stats(c["n_breaks"] for _, c in cc),
            "n_cracks": stats(c["n_cracks"] for _, c in cc),
            "n_isolated": stats(c["n_isolated"] for _, c in cc),
            "n_small_clusters": stats(c["n_small_clusters"] for _, c in cc),
            "n_in_cracks": stats(c["n_in_cracks"] for _, c in cc),
            "crack_lengths": {str(s): c["crack_lengths"] for s, c in cc},
            "link": cc[0][1].get("link"), "min_extent": cc[0][1].get("min_extent"),
            "orientation": pooled, "cause": cause_sentence(pooled)}
    return out


def _row_extras(groups, cracks):
    """Context appended to the 'this project' cells: {(row, v): text}."""
    ex = {}
    c = Cell(groups, 250)
    if c.runs:
        ex[("R1", 250)] = (f"−σyy {c.q('stress.stress_yy', GPA, 3, 'GPa')}, jump conditions "
                           f"{c.q('stress.pressure_jump', GPA, 3, 'GPa')}")
    c = Cell(groups, 89)
    if c.runs:
        parts = []
        if _mean_only(c, "front.at_time.p05", UM) != "—":
            parts.append(f"5–95 % of the columns (means) "
                         f"{_mean_only(c, 'front.at_time.p05', UM)}–"
                         f"{_mean_only(c, 'front.at_time.p95', UM)} µm, roughness "
                         f"{c.q('front.at_time.std', UM, 2)} µm")
        parts.append(f"U_s = {c.q('front.shock_speed', 1, 4, 'm/s')} (jump conditions "
                     f"{c.q('front.shock_speed_jump', 1, 4, 'm/s')})")
        ex[("R2", 89)] = "; ".join(parts)
    for v in (89,):
        c = Cell(groups, v)
        if c.runs:
            locs = {}
            for m in c.runs:
                snap = get(m, "vortices.snapshot") or []
                if snap:
                    locs[snap[0]["location"]] = locs.get(snap[0]["location"], 0) + 1
            where = ", ".join(f"{name} {n}" for name, n in sorted(locs.items()))
            ex[("R3", v)] = (f"median lifetime {c.q('vortices.median_lifetime', NS, 2, 'ns')}"
                             + (f"; the largest lies in: {where} (runs)" if where else ""))
    c = Cell(groups, 250)
    if c.runs:
        ex[("R4", 250)] = (f"{c.q('vortices.snapshot_count', 1, 3)} vortices at "
                           f"{c.q('vortices.time_of_interest', NS, 3, 'ns')}")
    for rid, v in (("R5", 89), ("R6", 250)):
        c = Cell(groups, v)
        if c.runs:
            ex[(rid, v)] = (f"over {c.q('freesurface.n_grains', 1, 3)} surface grains at "
                            f"{c.q('freesurface.t_median', NS, 3, 'ns')}")
    for v in (89, 250):
        c = Cell(groups, v)
        if c.runs:
            ex[("R8", v)] = f"specimen length {c.q('specimen_length', UM, 3)} µm"
    c = Cell(groups, 89)
    if c.runs:
        ex[("R10", 89)] = f"l = {c.q('distributions.relaxation_length', UM, 3, 'µm')}"
    c = Cell(groups, 250)
    if c.runs:
        ex[("R11", 250)] = (f"at {c.q('ejecta.ratio', 1, 3)} × u_FS, "
                            f"{c.q('ejecta.angle_deg', 1, 2)}° to +y")
    cr = cracks.get(89)
    if cr:
        ex[("R12", 89)] = (f"{_fmt_st(cr['n_breaks'])} interior breaks in compression: "
                           f"{_fmt_st(cr['n_isolated'])} isolated, "
                           f"{_fmt_st(cr['n_small_clusters'])} small clusters"
                           + (f"; {cr['cause']}" if cr.get("cause") else ""))
    return ex


def _mean_only(cell, path, scale=1.0, digits=3):
    st = stats(get(m, path) for m in cell.runs)
    return "—" if st is None else f"{st['mean'] * scale:.{digits}g}"


def _fmt_st(st, scale=1.0, digits=3, unit=""):
    return fmt(st, scale, digits, unit, runs=False)


def build_report(runs, out_dir, figures=None, command=None, detector=True):
    """Write the validation report of the metrics dicts ``runs`` into ``out_dir``:
    ``report.md``, ``metrics.json``, ``figures/summary.png`` (the checks across the seeds),
    ``figures/vortex_detector_check.png`` (with ``detector``) and the figures of one
    representative run per velocity in ``figures/v<V>_s<seed>/``.

    ``figures``: {run path: {name: png path}} (default: the PNGs in each <run>/analysis/);
    ``command``: the command line that made the report, written at its top. A findings file in
    ``out_dir`` (``findings.json`` or ``findings.md``, see
    :func:`dm2tools.validation.load_findings`) fills the reason column. Returns (report path,
    metrics path).
    """
    from . import figures as figs
    from .campaign import repo_root
    from .validation import BANDS, band_table, load_findings, relaxation_reason, table

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    groups = by_velocity(runs)
    findings, ffile = load_findings(out_dir)
    cracks = crack_overview(groups)
    rows, verdicts = table(groups, findings, _row_extras(groups, cracks))
    reason10 = relaxation_reason(groups.get(89, []))
    for r in rows:
        if r["id"] == "R10" and reason10:
            r["verdict"] += f" — {reason10}"
    reps = representative_runs(groups)
    staged = _stage_figures(out_dir, reps, figures)
    fig_dir = out_dir / "figures"
    figs.validation_summary(verdicts, fig_dir)
    checks = []
    if detector:
        from .detector_check import DEFAULT_NOISE, run_check
        for v, ms in groups.items():
            noise, source = _noise_estimate(ms)
            if noise is None:
                noise, source = DEFAULT_NOISE, "default (no noise estimate in the runs' metrics)"
            checks.append(run_check(v, noise, noise_source=source))
        detector_png = figs.detector_check(checks, fig_dir) if checks else None
        if detector_png:
            _copy_png(detector_png, detector_png)
    big = largest_vortices(groups)
    root = repo_root()
    cmd = command or "dm2tools.report.build_report(...) (from Python)"
    cwd = Path(os.getcwd()).resolve()
    where = "the repository root" if cwd == root.resolve() else f"`{_rel(cwd)}`"
    git = _git_state(root)
    now = datetime.now(timezone.utc)
    model = root / "lammps-pkg-dm2" / "doc" / "model.md"
    model_link = None
    if model.is_file():
        inside = root.resolve() in (out_dir.resolve(), *out_dir.resolve().parents)
        model_link = (Path(os.path.relpath(model, out_dir.resolve())).as_posix() if inside
                      else str(model)) + "#8-the-papers-results-and-how-each-is-defined"

    L = ["# DM2 validation report", "",
         f"Generated by `{cmd}`, run from {where}, on {now:%Y-%m-%d %H:%M} UTC"
         + (f" (repository at commit {git})" if git else "") + ".", "",
         "Runs: " + ", ".join(f"{v} m/s × {len(ms)} (seeds "
                              f"{', '.join(str(m.get('seed')) for m in ms)})"
                              for v, ms in groups.items()) + ". The paper: Yano & Horie, "
         "Phys. Rev. B 59, 13672 (1999), Section IV" + (
             f" (the project's summary of its results: [model.md §8]({model_link}))"
             if model_link else "") + ". Velocities u are relative to the "
         "specimen's initial motion (u_y = vy + v: 0 ahead of the front, v behind it); heights "
         "are from the impact end. 'This project' is the mean ± standard deviation (ddof 1) "
         "over the seeds, n the number of runs that have the number. The verdict compares the "
         "mean with the band of the section 'Verdict bands' and counts the seeds inside it; "
         "the reason column is "
         + (f"from `{ffile.name}` in this folder (written by hand)." if ffile else
            "filled from a `findings.json` or `findings.md` in this folder, written by hand "
            "(none yet: '—')."),
         "", "| # | quantity and definition | paper | experiment | this project | verdict | "
             "reason / note |",
         "|---|---|---|---|---|---|---|"]
    for r in rows:
        L.append("| " + " | ".join(_cell(x) for x in (
            r["id"], r["quantity"], r["paper"], r["experiment"], r["project"], r["verdict"],
            r["reason"])) + " |")
    L += ["", "![across the seeds](figures/summary.png)", "",
          "*Each check across the seeds: the band (grey), the paper's value (star), this "
          "project's mean ± standard deviation (square) and each seed (dots).*"]

    # the bands
    L += ["", "## Verdict bands", "",
          "Declared in one table, `dm2tools.validation.BANDS`. The paper gives no "
          "uncertainties: a band that is not the paper's own range is the project's choice, "
          "as its source says.", "",
          "| check | runs at | band | paper | source of the band |", "|---|---|---|---|---|"]
    for c, band, paper, source in band_table():
        at = f"{c.v} and {c.over} m/s" if c.over else f"{c.v} m/s"
        L.append(f"| {c.row} {_cell(c.label)} | {at} | {_cell(band)} | {_cell(paper)} | "
                 f"{_cell(source)} |")

    # R3/R4: the paper's own reading
    L += ["", "## R3, R4: the paper's own reading — the largest vortices", "",
          "The paper describes the few largest vortices of one snapshot. Here: the three "
          "largest (by diameter) of the frame nearest 14 ns (below 170 m/s; 18 ns above), "
          "rank by rank, mean ± standard deviation over the seeds; location = the grains "
          "holding ≥ 15 % of the elements within r_v (1: in a grain, 2: at a boundary, 3+: "
          "at a triple point), counted over the seeds.", "",
          "| v (m/s) | rank | runs | diameter (µm) | v_θ (m/s) | shear rate (1/s) | height "
          "(µm) | location |", "|---|---|---|---|---|---|---|---|"]
    for v, ranks in big.items():
        if not ranks:
            L.append(f"| {v} | — | 0 | no vortex at the snapshot | | | | |")
        for rk in ranks:
            locs = ", ".join(f"{k} {n}" for k, n in sorted(rk["locations"].items(),
                                                             key=lambda t: -t[1]))
            L.append(f"| {v} | {rk['rank']} | {rk['n']} | {_fmt_st(rk['diameter'], UM, 3)} | "
                     f"{_fmt_st(rk['v_theta'], 1, 3)} | {_fmt_st(rk['shear_rate'], 1, 2)} | "
                     f"{_fmt_st(rk['height'], UM, 3)} | {locs} |")

    # the detector on synthetic fields
    if detector:
        from .detector_check import (DETECTOR, MIN_FIT_R2, MIN_VTHETA_FRACTION, NX, NY, TRUTH,
                                     WIDTH)
        L += ["", "## The vortex detector on synthetic fields", "",
              "The detector (the analysis' own per-frame search) has a threshold, a project "
              f"choice: a vortex counts if its fitted peak v_θ ≥ {100 * MIN_VTHETA_FRACTION:g} "
              f"% of v, the Lamb–Oseen fit explains ≥ {MIN_FIT_R2:g} of the velocity variance "
              f"around it, r_v ≥ {DETECTOR['min_radius'] * UM:g} µm, its Γ2 > 2/π core covers "
              f"≥ π (1 µm)², and it is > {DETECTOR['wall_margin'] * UM:g} µm from the impact "
              f"end. Synthetic field: {2 * NX * NY} elements of 1 µm on a hexagonal packing "
              f"{WIDTH * UM:g} µm wide (periodic) with Voronoi grains, a plane front at 60 µm, "
              f"{len(TRUTH)} Lamb–Oseen vortices of known centre, diameter (2–15 µm) and v_θ "
              "(0.10–0.56 v, both senses), and independent Gaussian noise on every element's "
              "two velocity components (velocity noise at the 1 µm scale) of the amplitude "
              "given, measured in the real runs. A detection matches a true vortex of the same "
              "sense centred within max(1.5 µm, r_v/2); pure noise: the same field without "
              "the vortices (every detection is false).", "",
              "| v (m/s) | noise (m/s) | threshold v_θ (m/s) | found / true | missed | false | "
              "diameter error (median, max) | pure noise: false detections |",
              "|---|---|---|---|---|---|---|---|"]
        for ch in checks:
            pure = "; ".join(f"{p['false_detections']} in {p['fields']} fields at "
                             f"{p['noise']:.2g} m/s" for p in ch["pure_noise"].values())
            err = (f"{100 * ch['median_abs_diameter_error']:.1f} %, "
                   f"{100 * ch['max_abs_diameter_error']:.1f} %"
                   if ch["median_abs_diameter_error"] is not None else "—")
            L.append(f"| {ch['v']:g} | {ch['noise']:.2g} | {ch['threshold_v_theta']:.3g} | "
                     f"{ch['found']} / {ch['n_true']} | {ch['missed']} | {ch['false']} | "
                     f"{err} | {pure} |")
        sources = {ch["noise_source"] for ch in checks}
        L += ["", "Noise amplitude: " + (
            f"at each velocity the {next(iter(sources))}" if len(sources) == 1 else
            "; ".join(f"{ch['v']:g} m/s: {ch['noise_source']}" for ch in checks)) + ".", "",
              "| true d (µm) | true v_θ / v | " + " | ".join(
                  f"found d at {ch['v']:g} m/s (µm), v_θ (m/s)" for ch in checks) + " |",
              "|---|---|" + "---|" * len(checks)]
        for k, (_, _, d, f, _) in enumerate(TRUTH):
            cells = []
            for ch in checks:
                t = ch["vortices"][k]
                cells.append(f"{t['n_found']}/{ch['realisations']}: "
                             f"{_pm(t['found_diameter'], UM, 3)}, "
                             f"{_pm(t['found_v_theta'], 1, 3)}" if t["n_found"] else
                             f"missed ({t['v_theta']:.3g} m/s true)")
            L.append(f"| {d * UM:g} | {f:g} | " + " | ".join(cells) + " |")
        if detector_png:
            L += ["", "![vortex detector check](figures/vortex_detector_check.png)"]

    # R10
    c = Cell(groups, 89)
    L += ["", "## R10: the relaxation time", "",
          "Per grain and frame the D'Agostino–Pearson K² test of the u_y of its elements "
          "(normal = Maxwellian if p ≥ 0.05); the grains of all frames with the front inside "
          "the specimen pooled in 6 µm bins of their distance behind the front; l = the "
          "distance where the fraction of non-normal grains falls through 0.2 and stays at "
          "or below it in the next bin; τ = l/U_s with the measured U_s. Without such a "
          "distance there is no τ, and the reason is the curve itself.", ""]
    if c.runs:
        L.append(f"- 89 m/s: τ = {c.q('distributions.relaxation_time', NS, 3, 'ns')}, l = "
                 f"{c.q('distributions.relaxation_length', UM, 3, 'µm')} (n = "
                 f"{sum(1 for m in c.runs if get(m, 'distributions.relaxation_time'))} of "
                 f"{len(c.runs)} runs); grains A–C at 14 ns: p(normal) "
                 f"A {c.q('distributions.grains.A.p_normal', 1, 2)}, "
                 f"B {c.q('distributions.grains.B.p_normal', 1, 2)}, "
                 f"C {c.q('distributions.grains.C.p_normal', 1, 2)}")
        if reason10:
            L.append(f"- none found: {reason10}")
    else:
        L.append("- no run at 89 m/s")

    # R12
    from .analysis.cracks import CRACK_LINK, CRACK_MIN_EXTENT
    L += ["", "## R12: cracks inside grains under compression", "",
          "The interior (gb = 0) broken links of `breaks.dump` that broke behind the front "
          "(the fitted front), more than 3 µm from the impact end, before the front reached "
          "the free surface. Their midpoints are clustered: two breaks are connected when "
          f"their midpoints are within {CRACK_LINK * UM:g} µm (periodic in x); a cluster whose "
          f"extent (largest distance between two of its midpoints) is ≥ "
          f"{CRACK_MIN_EXTENT * UM:g} µm is a crack, its length that extent; a cluster of one "
          "break is an isolated broken link. What broke them: the angle between each broken "
          "link and the wave direction (+y), from the positions of its two elements in the "
          "dump frame nearest the break time, and the break's kind (tension: the link "
          "stretched past its range; shear).", "",
          "| v (m/s) | runs | interior breaks | cracks | crack lengths (µm, by seed) | "
          "isolated | small clusters | angle to the wave 0–30° / 30–60° / 60–90° | "
          "tension per angle bin | kind (tension / shear) | reading |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for v, cr in cracks.items():
        if not cr:
            L.append(f"| {v} | 0 | no break statistics (no breaks.dump or no front) "
                     "| | | | | | | | |")
            continue
        o = cr["orientation"]
        fr = " / ".join("—" if f is None else f"{100 * f:.0f} %" for f in o["fractions"])
        tb = " / ".join("—" if t is None else f"{100 * t:.0f} %"
                        for t in o["tension_fraction_by_bin"])
        lengths = "; ".join(f"{s}: " + (", ".join(f"{x * UM:.1f}" for x in ls) if ls else "none")
                            for s, ls in cr["crack_lengths"].items())
        L.append(f"| {v} | {cr['n_runs']} | {_fmt_st(cr['n_breaks'])} | "
                 f"{_fmt_st(cr['n_cracks'])} | {lengths} | {_fmt_st(cr['n_isolated'])} | "
                 f"{_fmt_st(cr['n_small_clusters'])} | {fr} (of {o['n_oriented']}) | {tb} | "
                 f"{o['kinds']['tension']} / {o['kinds']['shear']} | "
                 f"{_cell(cr['cause'] or '—')} |")

    # details and full definitions
    details = table_rows(groups)
    L += ["", "## Details per result and the definitions in full", "",
          "| # | this project, in detail | how it was computed |", "|---|---|---|"]
    for r in details:
        L.append(f"| {r['id']} | {_cell(r['project'])} | {_cell(r['how'])} |")

    L += ["", "## Per velocity", "",
          "| quantity | " + " | ".join(f"{v} m/s" for v in groups) + " |",
          "|---|" + "---|" * len(groups)]
    for label, path, scale, digits in SUMMARY_ITEMS:
        vals = [fmt(stats(get(m, path) for m in ms), scale, digits) for ms in groups.values()]
        L.append(f"| {label} | " + " | ".join(vals) + " |")

    L += ["", "## Figures of one run per velocity", ""]
    for v, (m, why) in reps.items():
        L.append(f"- {v} m/s: `{run_label(m)}` ({why}):")
        for name, rel in staged.get(v, {}).items():
            L.append(f"  - [{name}]({rel})")
        if not staged.get(v):
            L.append("  - no figures (run analysed with --no-figures)")

    L += ["", "## Runs", ""]
    for m in sorted(runs, key=lambda m: (m["v"], str(m.get("seed")))):
        L.append(f"- `{_rel(m['run'])}`: v = {m['v']:g} m/s, seed {m.get('seed')}, "
                 f"{m['n_elements']} elements, {m['n_grains']} grains, specimen "
                 f"{m['specimen_width'] * UM:.0f} × {m['specimen_length'] * UM:.0f} µm, "
                 f"free surface from {get(m, 'freesurface.source') or '—'}")
        for note in m.get("notes") or []:
            L.append(f"  - note: {note}")
    partial = {m["run"]: m.get("problems", []) for m in runs if m.get("partial")}
    if partial:
        # the first line says that some runs are not whole (dm2 analyze --partial)
        L = ["PARTIAL RUN: " + " | ".join(f"{_rel(r)}: " + "; ".join(ps)
                                          for r, ps in partial.items()), ""] + L
    report = out_dir / "report.md"
    report.write_text("\n".join(L) + "\n")

    agg = {str(v): {label: stats(get(m, path) for m in ms)
                    for label, path, _, _ in SUMMARY_ITEMS} for v, ms in groups.items()}
    metrics = {
        "command": cmd, "generated": now.isoformat(timespec="seconds"), "git": git,
        "partial": bool(partial), "problems": partial,
        "runs": runs, "by_velocity": agg,
        "table": [{k: r[k] for k in ("id", "v", "quantity", "paper", "experiment", "project",
                                     "verdict", "reason")} for r in rows],
        "verdicts": verdicts,
        "bands": {rid: [{"v": c.v, "over": c.over, "label": c.label, "metric": c.metric,
                         "lo": c.lo, "hi": c.hi, "paper": c.paper, "kind": c.kind,
                         "source": c.source} for c in cs] for rid, cs in BANDS.items()},
        "findings_file": ffile.name if ffile else None,
        "representative_runs": {str(v): {"run": _rel(m["run"]), "seed": m.get("seed"),
                                         "why": why, "figures": staged.get(v, {})}
                                for v, (m, why) in reps.items()},
        "largest_vortices": {str(v): r for v, r in big.items()},
        "cracks": {str(v): c for v, c in cracks.items()},
        "relaxation_reason": reason10,
        "detector_check": checks,
        "details": [{k: r[k] for k in ("id", "figure", "paper", "experiment", "project", "how")}
                    for r in details]}
    mpath = out_dir / "metrics.json"
    mpath.write_text(json.dumps(clean(metrics), indent=2) + "\n")
    return report, mpath


def load_run_metrics(run_dir):
    """The metrics.json that ``dm2 analyze`` wrote for a run (``<run>/analysis/metrics.json``)."""
    path = Path(run_dir) / "analysis" / "metrics.json"
    if not path.is_file():
        from .rundir import MissingRunFile
        raise MissingRunFile(f"{path} is missing: run `dm2 analyze {run_dir}` first")
    return json.loads(path.read_text())
