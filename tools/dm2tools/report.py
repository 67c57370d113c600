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
* ``figures/``: ``summary.png`` (every check across the seeds), ``validation_overview.png``
  (every check on one page, normalised to its band), ``vortex_detector_check.png``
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

from .analysis.cracks import crack_overview
from .catalog import REGISTRY
from .jsonio import json_ready
from .repo import repo_root
from .tabulate import Cell, fmt, fmt_stats, stats
from .validation import by_velocity, get

GPA, UM, NS = 1e-9, 1e6, 1e9


def table_rows(groups):
    """The rows of the section 'Details per result': dicts with keys id, figure, paper,
    experiment, project, how, from the declarations' :class:`~dm2tools.registry.ReportRow`."""
    return [dict(id=r.id, figure=r.figure, paper=r.paper, experiment=r.experiment,
                 project=r.project(groups), how=r.how) for r in REGISTRY.report_rows()]


def summary_items():
    """(label, metric path, scale, digits) of the per-velocity table, from the declarations."""
    return REGISTRY.summary_items()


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
    height, track_v_theta, track_rim_speed_local, track_rim_speed_lab (stats dicts; track_*:
    the largest over the vortex's track), locations {name: count}, time}]}."""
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
                          **{key: stats(it.get(key) for it in items)
                             for key in ("track_v_theta", "track_rim_speed_local",
                                         "track_rim_speed_lab")},
                          "locations": locs})
        out[v] = ranks
    return out


def _row_extras(groups):
    """Context appended to the 'this project' cells: {(row, v): text}, from the declarations."""
    extras = {}
    for row in REGISTRY.report_rows():
        if row.extra is not None:
            for v, text in row.extra(groups).items():
                extras[(row.id, v)] = text
    return extras


def r12_floor_lines(cracks):
    """The report's lines of R12's chance floor (model.md §8): per velocity the real cracks
    against the same number of breaks placed at random, L* and the cracks at least L* long."""
    from .analysis.cracks import CHANCE_DRAWS, FLOOR_STEP
    L = ["", "The chance floor: broken links scattered at random also touch by chance. Each run's "
             "interior breaks in compression are placed again at random, each among the "
             "interior link sites eligible at its time (the midpoints of the pairs of elements "
             "of one grain closer than r_max in the dump frame nearest the break, behind the "
             "front at the break's time, more than 3 µm from the impact end; breaks of one "
             f"frame on distinct sites), {CHANCE_DRAWS} times with fixed seeds, and clustered "
             f"alike. L* is the first length on a {FLOOR_STEP * UM:g} µm grid from 3 µm at "
             "which the random draws give on average fewer than one crack at least L* long; "
             "the verdict (R12) counts the real cracks at least L* long. The uniform draw is "
             "the hypothesis of no correlation between breaks: where the real breaks crowd "
             "together, chance clusters them more than this floor says, so the count above it "
             "errs towards finding cracks.", "",
         "| v (m/s) | runs | cracks ≥ 3 µm | at random (mean over the draws) | spread of the "
         "draws (std) | excess at 3 µm (real − random) | L* (µm) | random cracks ≥ L* | "
         "real cracks ≥ L* |", "|---|---|---|---|---|---|---|---|---|"]
    for v, cr in cracks.items():
        if not cr:
            L.append(f"| {v} | 0 | no break statistics | | | | | | |")
            continue
        L.append(f"| {v} | {cr['n_runs']} | {fmt_stats(cr['n_cracks'])} | "
                 f"{fmt_stats(cr.get('random_mean'))} | {fmt_stats(cr.get('random_std'))} | "
                 f"{fmt_stats(cr.get('excess'))} | {fmt_stats(cr.get('floor_length'), UM, 3)} | "
                 f"{fmt_stats(cr.get('random_mean_at_floor'))} | "
                 f"{fmt_stats(cr.get('n_cracks_above_floor'))} |")
    return L


def dispersion_lines(groups):
    """The report's lines of R5-R9 as one measurement: per velocity Δu_FS, its sampling error
    per run and what R7 and R9 make of it."""
    L = ["", "## R5–R9: one measurement, and its sampling error", "",
         "R5 and R6 are Δu_FS, the standard deviation over the n surface grains of a run at the "
         "median point; R7 is Δu_FS/(2v); R9's Re is proportional to Δu_FS/2; R8 is the time of "
         "the largest Δu_FS. **R5, R6, R7 and R9 are one measurement restated, not independent "
         "agreements.** Its sampling error per run is Δu_FS/√(2(n−1)), the first-order "
         "standard error of a standard deviation of n values of a normal population, carried "
         "to R7 (÷ 2v) and R9 (Re × the relative error); a bootstrap over the grains (2000 "
         "resamples) is beside it as a check, lower for a few grains (a resample of n values "
         "repeats some). Mean ± standard deviation over the seeds.", "",
         "| v (m/s) | runs | grains n | Δu_FS (m/s) | sampling error per run (m/s) | relative | "
         "bootstrap (m/s) | Δu_p/u_p (R7) | its error | Re (R9) | its error |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
    for v, ms in groups.items():
        q = column_stats(ms)
        L.append(f"| {v} | {len(ms)} | {q('freesurface.n_median')} | {q('freesurface.du_fs')} | "
                 f"{q('freesurface.du_fs_se', 1, 2)} | {q('freesurface.du_fs_rse', 1, 2)} | "
                 f"{q('freesurface.du_fs_se_bootstrap', 1, 2)} | "
                 f"{q('freesurface.du_p_over_up', 1, 2)} | "
                 f"{q('freesurface.du_p_over_up_se', 1, 2)} | {q('reynolds.re', 1, 2)} | "
                 f"{q('reynolds.re_se', 1, 2)} |")
    return L


def column_stats(ms, digits=3):
    """``q(path, scale=1.0, digits=digits)``: the mean ± standard deviation over the runs
    ``ms`` of the metric at ``path``, formatted for a table cell."""
    def q(path, scale=1.0, digits=digits):
        return fmt_stats(stats(get(m, path) for m in ms), scale, digits)
    return q


def anchor_numbers(groups):
    """:func:`dm2tools.anchors.anchors` at the runs' measured unloaded density (the mean over
    every run of ``stress.density_unloaded``; the paper's 95 % without one) and at the paper's
    velocities and the runs'."""
    from .anchors import VELOCITIES, anchors
    dens = stats(get(m, "stress.density_unloaded") for ms in groups.values() for m in ms)
    velocities = sorted(set(VELOCITIES) | {float(v) for v in groups})
    a = anchors(dens["mean"] if dens else None, tuple(velocities))
    if dens:
        a["density_fraction_source"] = ("the runs' measured unloaded density, "
                                        f"stress.density_unloaded, mean over {dens['n']} "
                                        f"run{'s' if dens['n'] > 1 else ''}")
    return a


def anchor_lines(a, groups):
    """The report's section 'Independent anchors' of :func:`anchor_numbers` ``a``, with the
    runs' measured U_s (R2) and steady −σyy (R1) beside them."""
    lat = a["lattice"]
    frac = a["density_fraction"]
    L = ["", "## Independent anchors", "",
         f"Numbers that do not come from the runs (`dm2 anchors --density {frac:.4g}`; "
         "lammps-pkg-dm2/doc/model.md §8, 'Independent anchors'), against which R1 and R2's "
         "U_s are read. Porous copper's Hugoniot at the specimen's density ρ00 = "
         f"{frac:.4g} ρ0 ({a['density_fraction_source']}), with full compaction onto copper's "
         f"Hugoniot U_s = {a['c0']:g} + {a['s']:g} u_p and a Mie–Grüneisen offset with "
         f"ρΓ = ρ0Γ0, Γ0 = {a['gamma0']:g} ({a['gamma0_source']}); beside it the solid's jump "
         "conditions ρ0 (c0 + s u_p) u_p, and ρ00 (c0 + s u_p) u_p (the voids changing "
         "nothing but the density). The runs' numbers: mean ± standard deviation over the "
         "seeds.", "",
         "| u_p (m/s) | porous U_s (m/s) | porous P (GPa) | solid U_s (m/s) | solid P (GPa) | "
         "ρ00 (c0 + s u_p) u_p (GPa) | runs: U_s (R2's fit + v, m/s) | runs: −σyy steady "
         "(GPa) | runs: ρ00 U_s v (GPa) |", "|---|---|---|---|---|---|---|---|---|"]
    for key, r in a["by_velocity"].items():
        q = column_stats(groups.get(int(round(r["up"])), []), digits=4)
        L.append(f"| {key} | {r['porous_us']:.4g} | {r['porous_pressure'] * GPA:.3g} | "
                 f"{r['solid_us']:.4g} | {r['solid_pressure'] * GPA:.3g} | "
                 f"{r['solid_speed_porous_density_pressure'] * GPA:.3g} | "
                 f"{q('front.shock_speed')} | {q('stress.stress_yy_steady', GPA, 3)} | "
                 f"{q('stress.stress_momentum_jump', GPA, 3)} |")
    L += ["", "The calibrated lattice (inputs/copper.in): a 2D hexagonal lattice of "
              "nearest-neighbour central springs k = U''(r0) = α m n / r0² (Eq. 5) is "
              "elastically isotropic with λ = μ = (√3/4) k, so the grains' orientation does "
              "not change its sound speeds: c_L = d √(9k/(8M)) = "
              f"{lat['c_l']:.4g} m/s, c_B = √(2/3) c_L = {lat['c_b']:.4g} m/s, c_S = c_L/√3 = "
              f"{lat['c_s']:.4g} m/s (k = {lat['k']:.4g} N/m per metre, M = "
              f"{lat['mass']:.4g} kg per metre)."]
    return L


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
    from .validation import BANDS, band_table, load_findings, relaxation_reason, table

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    groups = by_velocity(runs)
    findings, ffile = load_findings(out_dir)
    cracks = crack_overview(groups)
    rows, verdicts = table(groups, findings, _row_extras(groups))
    reason10 = relaxation_reason(groups.get(89, []))
    for r in rows:
        if r["id"] == "R10" and reason10:
            r["verdict"] += f" — {reason10}"
    reps = representative_runs(groups)
    staged = _stage_figures(out_dir, reps, figures)
    fig_dir = out_dir / "figures"
    figs.validation_summary(verdicts, fig_dir)
    from .overview import validation_overview
    validation_overview(verdicts, fig_dir)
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
          "project's mean ± standard deviation (square) and each seed (dots).*",
          "", "![one page: every check, normalised to its band]"
              "(figures/validation_overview.png)", "",
          "*Every check on one page, normalised to its band (lower edge 0, upper edge 1): "
          "the band (grey), the paper's value (star), this project's mean with the spread "
          "over the seeds (square, error bar: the standard deviation) and each seed (dots).*"]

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
          "at a triple point), counted over the seeds. The speeds (model.md §8, R3): v_θ the "
          "fitted Lamb–Oseen peak at the snapshot; over the vortex's track (the largest over "
          "its frames) the fitted v_θ and the rim speed, the largest azimuthal average of "
          "|u_θ| in 1 µm rings over its rim (r_v/2 to r_v), relative to the mean velocity of "
          "its disk (local) and in the rigid wall's frame (lab).", "",
          "| v (m/s) | rank | runs | diameter (µm) | v_θ (m/s) | over its track: v_θ, rim "
          "speed local, lab (m/s) | shear rate (1/s) | height (µm) | location |",
          "|---|---|---|---|---|---|---|---|---|"]
    for v, ranks in big.items():
        if not ranks:
            L.append(f"| {v} | — | 0 | no vortex at the snapshot | | | | | |")
        for rk in ranks:
            locs = ", ".join(f"{k} {n}" for k, n in sorted(rk["locations"].items(),
                                                             key=lambda t: -t[1]))
            track = "; ".join(fmt_stats(rk.get(key), 1, 3) for key in (
                "track_v_theta", "track_rim_speed_local", "track_rim_speed_lab"))
            L.append(f"| {v} | {rk['rank']} | {rk['n']} | {fmt_stats(rk['diameter'], UM, 3)} | "
                     f"{fmt_stats(rk['v_theta'], 1, 3)} | {track} | "
                     f"{fmt_stats(rk['shear_rate'], 1, 2)} | "
                     f"{fmt_stats(rk['height'], UM, 3)} | {locs} |")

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
          "less the grain's least-squares affine velocity field (its mean motion, velocity "
          "gradient and rotation; model.md §8, R10) "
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
        L.append(f"- the former test, of the raw u_y (the grain's flow left in): τ = "
                 f"{c.q('distributions.relaxation_time_raw', NS, 3, 'ns')}, l = "
                 f"{c.q('distributions.relaxation_length_raw', UM, 3, 'µm')}")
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
        L.append(f"| {v} | {cr['n_runs']} | {fmt_stats(cr['n_breaks'])} | "
                 f"{fmt_stats(cr['n_cracks'])} | {lengths} | {fmt_stats(cr['n_isolated'])} | "
                 f"{fmt_stats(cr['n_small_clusters'])} | {fr} (of {o['n_oriented']}) | {tb} | "
                 f"{o['kinds']['tension']} / {o['kinds']['shear']} | "
                 f"{_cell(cr['cause'] or '—')} |")

    L += r12_floor_lines(cracks)
    L += dispersion_lines(groups)
    anchor_data = anchor_numbers(groups)
    L += anchor_lines(anchor_data, groups)

    # details and full definitions
    details = table_rows(groups)
    L += ["", "## Details per result and the definitions in full", "",
          "| # | this project, in detail | how it was computed |", "|---|---|---|"]
    for r in details:
        L.append(f"| {r['id']} | {_cell(r['project'])} | {_cell(r['how'])} |")

    L += ["", "## Per velocity", "",
          "| quantity | " + " | ".join(f"{v} m/s" for v in groups) + " |",
          "|---|" + "---|" * len(groups)]
    for label, path, scale, digits in summary_items():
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
                    for label, path, _, _ in summary_items()} for v, ms in groups.items()}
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
        "anchors": anchor_data,
        "relaxation_reason": reason10,
        "detector_check": checks,
        "details": [{k: r[k] for k in ("id", "figure", "paper", "experiment", "project", "how")}
                    for r in details]}
    mpath = out_dir / "metrics.json"
    mpath.write_text(json.dumps(json_ready(metrics), indent=2) + "\n")
    return report, mpath


def load_run_metrics(run_dir):
    """The metrics.json that ``dm2 analyze`` wrote for a run (``<run>/analysis/metrics.json``)."""
    path = Path(run_dir) / "analysis" / "metrics.json"
    if not path.is_file():
        from .rundir import MissingRunFile
        raise MissingRunFile(f"{path} is missing: run `dm2 analyze {run_dir}` first")
    return json.loads(path.read_text())
