"""The validation report: VALIDATION.md's table with this project's values beside the paper's.

:func:`build_report` takes the metrics of one or more runs (each a ``metrics.json`` written by
``dm2 analyze``), groups them by impact velocity, and writes ``report.md`` (the table with the
columns paper | experiment | this project | how it was computed, then the main numbers of every
velocity run) and ``metrics.json`` (every run's metrics, and mean, standard deviation and count
per velocity). With several runs at one velocity (different seeds) the project's value is
mean +- standard deviation (ddof = 1) over them.
"""

import json
import math
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from .pipeline import clean

GPA, UM, NS = 1e-9, 1e6, 1e9


def get(metrics, path):
    """metrics["a"]["b"]... for path "a.b..." (None if any part is missing)."""
    cur = metrics
    for key in path.split("."):
        if isinstance(cur, list):
            try:
                cur = cur[int(key)]
            except (ValueError, IndexError):
                return None
        elif isinstance(cur, dict) and key in cur:
            cur = cur[key]
        else:
            return None
    return cur


def by_velocity(runs):
    """{v: [metrics, ...]} with v rounded to 1 m/s."""
    out = {}
    for m in runs:
        out.setdefault(int(round(m["v"])), []).append(m)
    return dict(sorted(out.items()))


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
    if st["n"] > 1 and st["std"]:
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
                       f"all breaks of the run: {c.q('breaks.total', 1, 3)})"),
        how="breaks.dump links with gb = 0 that broke behind the front (the fit of the front) "
            "and more than 3 µm from the impact end, before the front reached the free surface"))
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


def build_report(runs, out_dir, figures=None):
    """Write ``report.md`` and ``metrics.json`` for the metrics dicts ``runs`` into ``out_dir``.

    ``figures``: {run path: {name: png path}} to link. Returns (report path, metrics path).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    groups = by_velocity(runs)
    rows = table_rows(groups)
    lines = ["# DM2 validation report", "",
             f"Generated {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC by `dm2 report` from "
             f"{len(runs)} run(s): " + ", ".join(
                 f"{v} m/s × {len(ms)}" for v, ms in groups.items()) + ".",
             "",
             "Definitions: `../shared/VALIDATION.md`; velocities u are relative to the "
             "specimen's initial motion (u_y = vy + v), heights from the impact end. "
             "With several runs at one velocity: mean ± standard deviation over the runs.",
             "", "| # | figure | paper | experiment | this project | how it was computed |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        cells = [r["id"], r["figure"], r["paper"], r["experiment"], r["project"], r["how"]]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines += ["", "## Per velocity", "",
              "| quantity | " + " | ".join(f"{v} m/s" for v in groups) + " |",
              "|---|" + "---|" * len(groups)]
    for label, path, scale, digits in SUMMARY_ITEMS:
        vals = [fmt(stats(get(m, path) for m in ms), scale, digits) for ms in groups.values()]
        lines.append(f"| {label} | " + " | ".join(vals) + " |")
    lines += ["", "## Runs", ""]
    for m in runs:
        name = m["run"]
        lines.append(f"- `{name}`: v = {m['v']:g} m/s, seed {m.get('seed')}, "
                     f"{m['n_elements']} elements, {m['n_grains']} grains, specimen "
                     f"{m['specimen_width'] * UM:.0f} × {m['specimen_length'] * UM:.0f} µm, "
                     f"free surface from {get(m, 'freesurface.source') or '—'}")
        for note in m.get("notes") or []:
            lines.append(f"  - note: {note}")
        for fig_name, fig_path in (figures or {}).get(name, {}).items():
            try:
                rel = Path(fig_path).resolve().relative_to(out_dir.resolve())
            except ValueError:
                rel = Path(fig_path).resolve()
            lines.append(f"  - [{fig_name}]({rel})")
    report = out_dir / "report.md"
    report.write_text("\n".join(lines) + "\n")
    agg = {str(v): {label: stats(get(m, path) for m in ms)
                    for label, path, _, _ in SUMMARY_ITEMS} for v, ms in groups.items()}
    metrics = {"runs": runs, "by_velocity": agg,
               "table": [{k: r[k] for k in ("id", "figure", "paper", "experiment", "project",
                                            "how")} for r in rows]}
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
