"""The declarations of the analyses (:class:`dm2tools.registry.AnalysisSpec`), in one table.

:data:`REGISTRY` holds them in the order the pipeline computes their metrics (each after the
analyses it uses); :mod:`dm2tools.pipeline`, the ``dm2`` command (:mod:`dm2tools.cli`), the
figures of a run and the report (:mod:`dm2tools.report`) iterate over it. A new analysis is a
module (an :class:`~dm2tools.analysis.base.Dm2Analysis` with ``summary()``) plus one
``REGISTRY.register(AnalysisSpec(...))`` here; see tools/dm2tools/README.md.
"""

from pathlib import Path

import numpy as np

from . import figures, runplots
from .analysis.cracks import crack_overview
from .analysis.distributions import GrainVelocityDistributions
from .analysis.ejecta import Ejecta, break_summary
from .analysis.freesurface import (FreeSurfaceVelocity, from_grain_histories,
                                   reynolds_summary)
from .analysis.front import ShockFront
from .analysis.stress import ShockStress, unloaded_density
from .analysis.vortices import Vortices
from .registry import AnalysisSpec, CliOption, Figure, Registry, ReportRow
from .tabulate import Cell, fmt_stats, stats
from .validation import get

GPA, UM, NS = 1e-9, 1e6, 1e9

REGISTRY = Registry()


def _over_frames(cls, **fixed):
    """``make`` of an analysis class over the run's frames in memory."""
    def make(ctx, **options):
        run = ctx.run
        return cls(run.frames, run.params, run.reference, **fixed, **options)
    return make


def _summary_of(name):
    """``metrics`` of an analysis whose section is its ``summary()``."""
    def metrics(ctx):
        analysis = ctx.analysis(name)
        return None if analysis is None else {name: analysis.summary()}
    return metrics


def _front_shock_speed(ctx):
    return ctx.metrics.get("front", {}).get("shock_speed")


_TIME = dict(type=float, default=None, metavar="NS",
             help="time after impact (ns) of the snapshots (velocity field, vortex zooms, "
                  "three-grain distributions); default 14 ns below 170 m/s, 18 ns above (the "
                  "paper's Figs. 6 and 9)")


def _time_option(keyword):
    return CliOption("--time", _TIME, keyword, convert=lambda ns: ns * NS)


# ---------------------------------------------------------------------------------------------
# the shock front (R2)


def _length_note(c):
    return f"specimen {c.q('specimen_width', UM, 3)} × {c.q('specimen_length', UM, 3)} µm"


def _front_project(groups):
    c = Cell(groups, 89)
    return c.done(f"mean {c.q('front.at_time.mean', UM, 3)} µm, 5–95 % of the columns "
                  f"{c.q('front.at_time.p05', UM, 3)}–"
                  f"{c.q('front.at_time.p95', UM, 3)} µm, "
                  f"min–max {c.q('front.at_time.min', UM, 3)}–"
                  f"{c.q('front.at_time.max', UM, 3)} µm, roughness (std) "
                  f"{c.q('front.at_time.std', UM, 2)} µm; U_s = "
                  f"{c.q('front.shock_speed', 1, 4, 'm/s')} (jump conditions "
                  f"{c.q('front.shock_speed_jump', 1, 4, 'm/s')})")


def _front_extra(groups):
    c = Cell(groups, 89)
    if not c.runs:
        return {}
    parts = []
    if c.mean_only("front.at_time.p05", UM) != "—":
        parts.append(f"5–95 % of the columns (means) "
                     f"{c.mean_only('front.at_time.p05', UM)}–"
                     f"{c.mean_only('front.at_time.p95', UM)} µm, roughness "
                     f"{c.q('front.at_time.std', UM, 2)} µm")
    parts.append(f"U_s = {c.q('front.shock_speed', 1, 4, 'm/s')} (jump conditions "
                 f"{c.q('front.shock_speed_jump', 1, 4, 'm/s')}; anchors: porous copper's "
                 f"Hugoniot at the specimen's ρ00 "
                 f"{c.q('stress.porous_hugoniot_shock_speed', 1, 4, 'm/s')}, the lattice's "
                 f"c_L {_lattice().c_l:.4g} m/s, `dm2 anchors`)")
    return {89: "; ".join(parts)}


REGISTRY.register(AnalysisSpec(
    name="front",
    help="the shock front per column, its roughness and U_s (R2)",
    make=_over_frames(ShockFront),
    metrics=_summary_of("front"),
    rows=("R2",),
    report_rows=(ReportRow(
        id="R2", figure="wave front at 14 ns, 89 m/s",
        paper="non-uniform, 35–45 µm from the impact end", experiment="—",
        project=_front_project, extra=_front_extra,
        how="per 2 µm column, the first crossing of u_y = v/2 scanning down from the "
            "undisturbed side (1 µm cells, linear interpolation); heights in the lab from the "
            "impact end; statistics over the columns at the dump frame nearest 14 ns; U_s "
            "(relative to the material ahead) = least-squares slope of the mean front against "
            "time + v"),),
    summary_items=(("U_s (m/s)", "front.shock_speed", 1, 4),
                   ("U_s jump (m/s)", "front.shock_speed_jump", 1, 4)),
    options=(_time_option("time_of_interest"),),
    figures=(Figure("front_xt", figures.front_xt),
             Figure("hugoniot", runplots.hugoniot_point)),
))


# ---------------------------------------------------------------------------------------------
# the stress behind the front (R1)


def _stress_metrics(ctx):
    stress = ctx.analysis("stress")
    if stress is None:
        return None
    run = ctx.run
    density = unloaded_density(run.params, run.reference, run.path)
    return {"stress": stress.summary(shock_speed=_front_shock_speed(ctx), density=density)}


def _lattice():
    """The calibrated lattice's sound speeds (an independent anchor, :mod:`dm2tools.anchors`)."""
    from .anchors import lattice_sound_speeds
    return lattice_sound_speeds()


def _stress_project(groups):
    c = Cell(groups, 250)
    return c.done(f"−σyy of the steady state = {c.q('stress.stress_yy_steady', GPA, 3, 'GPa')} "
                  f"(spread over its frames {c.q('stress.stress_yy_steady_std', GPA, 2, 'GPa')}; "
                  f"{c.q('stress.n_steady_per_frame', 1, 3)} elements per frame in "
                  f"{c.q('stress.frames_steady', 1, 3)} frames), p of the same elements "
                  f"{c.q('stress.pressure_steady', GPA, 3, 'GPa')}; with the cut on each "
                  f"element's u_y: −σyy {c.q('stress.stress_yy_steady_elementwise', GPA, 3, 'GPa')}"
                  f"; momentum jump ρ00 U_s v = {c.q('stress.stress_momentum_jump', GPA, 3, 'GPa')}"
                  f" (ρ00 = {c.q('stress.density_unloaded', 1, 4)} ρ0, U_s "
                  f"{c.q('stress.shock_speed', 1, 4, 'm/s')}); anchors: porous copper's "
                  f"Hugoniot at ρ00 {c.q('stress.porous_hugoniot_pressure', GPA, 3, 'GPa')}, "
                  f"ρ00 (c0 + s v) v "
                  f"{c.q('stress.solid_speed_porous_density_pressure', GPA, 3, 'GPa')}, solid "
                  f"jump conditions {c.q('stress.pressure_jump', GPA, 3, 'GPa')}; the former "
                  f"definition (from 4 µm behind the front): p "
                  f"{c.q('stress.pressure', GPA, 3, 'GPa')}, −σyy "
                  f"{c.q('stress.stress_yy', GPA, 3, 'GPa')}")


def _stress_extra(groups):
    c = Cell(groups, 250)
    if not c.runs:
        return {}
    return {250: f"p {c.q('stress.pressure_steady', GPA, 3, 'GPa')}; momentum jump ρ00 U_s v "
                 f"{c.q('stress.stress_momentum_jump', GPA, 3, 'GPa')} (ρ00 = "
                 f"{c.q('stress.density_unloaded', 1, 4)} ρ0); anchors: porous Hugoniot at ρ00 "
                 f"{c.q('stress.porous_hugoniot_pressure', GPA, 3, 'GPa')}, solid jump "
                 f"conditions {c.q('stress.pressure_jump', GPA, 3, 'GPa')}"}


REGISTRY.register(AnalysisSpec(
    name="stress",
    help="the pressure behind the front against the jump conditions (R1)",
    make=_over_frames(ShockStress),
    metrics=_stress_metrics,
    uses=("front",),
    rows=("R1",),
    report_rows=(ReportRow(
        id="R1", figure="steady shock stress behind the front, 250 m/s", paper="8.0 GPa",
        experiment="jump conditions 9.6 GPa", project=_stress_project, extra=_stress_extra,
        how="per frame, the mean −σyy (compute dm2/stress/atom, Eq. 1) over the elements of "
            "each 2 µm column below the first 1 µm cell, from the column's front down, whose "
            "mean u_y reaches 0.97 v (the end of the rise), more than 3 µm above the impact "
            "end, in the frames with the mean front between 15 µm and 0.8 L; the mean over "
            "those frames; p = −(σxx+σyy)/2 over the same elements; momentum jump ρ00 U_s v "
            "with U_s of R2 and ρ00 = the specimen's density_unloaded (run.json, else measured "
            "on the first frame as the builder does) × ρ0; anchors from `dm2 anchors`"),),
    summary_items=(("−σyy steady state (GPa)", "stress.stress_yy_steady", GPA, 3),
                   ("p steady state (GPa)", "stress.pressure_steady", GPA, 3),
                   ("ρ00 U_s v (GPa)", "stress.stress_momentum_jump", GPA, 3),
                   ("p jump (GPa)", "stress.pressure_jump", GPA, 3)),
    figures=(Figure("stress_history", figures.stress_history),),
))


# ---------------------------------------------------------------------------------------------
# the free surface (R5-R8)


def _surface_conclude(ctx):
    """The free-surface dispersion: from fs_grains.txt when the run has it (whether or not the
    dump's free-surface analysis was run), else from that analysis."""
    run = ctx.run
    from_dump = ctx.analysis("freesurface")
    surface = None
    if run.has_fs_grains:
        surface = from_grain_histories(run.fs_grains(), run.params)
    elif from_dump is not None:
        ctx.notes.append(f"{run.path / 'fs_grains.txt'} is missing: free-surface grain "
                         "velocities taken from the dump")
    if surface is None and from_dump is not None:
        surface = from_dump.results.dispersion
    elif surface is not None and from_dump is not None:
        # place the chunk file's grains across the width, from the dump's surface grains
        fs = from_dump.results
        where = dict(zip(fs.grains.tolist(), fs.grain_x))
        x = np.array([where.get(int(g), np.nan) for g in surface.grains])
        surface.grain_x = x if np.isfinite(x).all() else None
    ctx.surface = surface


def _surface_metrics(ctx):
    if ctx.surface is None:
        return None
    out = ctx.surface.summary()
    from_dump = ctx.analysis("freesurface")
    if from_dump is not None and ctx.surface.source != "dump":
        out["dump_cross_check"] = from_dump.summary()
    return {"freesurface": out}


def _du_fs_row(rid, v, paper, experiment):
    def project(groups):
        c = Cell(groups, v)
        return c.done(f"{c.q('freesurface.du_fs', 1, 3, 'm/s')} over "
                      f"{c.q('freesurface.n_median', 1, 3)} surface grains, at "
                      f"t = {c.q('freesurface.t_median', NS, 3, 'ns')}; sampling error per run "
                      f"Δu_FS/√(2(n−1)) {c.q('freesurface.du_fs_se', 1, 2, 'm/s')} (bootstrap "
                      f"over the grains {c.q('freesurface.du_fs_se_bootstrap', 1, 2, 'm/s')})")

    def extra(groups):
        c = Cell(groups, v)
        if not c.runs:
            return {}
        return {v: f"over {c.q('freesurface.n_median', 1, 3)} surface grains at "
                   f"{c.q('freesurface.t_median', NS, 3, 'ns')}; sampling error per run "
                   f"{c.q('freesurface.du_fs_se', 1, 2, 'm/s')} (bootstrap "
                   f"{c.q('freesurface.du_fs_se_bootstrap', 1, 2, 'm/s')}); one measurement "
                   "with R7, R9"}

    return ReportRow(
        id=rid, figure=f"free-surface dispersion Δu_FS, {v} m/s", paper=paper,
        experiment=experiment, project=project, extra=extra,
        how="standard deviation (ddof 1) over the surface grains of each grain's mean "
            "u_FS = vy + v (its elements that start at the free surface), interpolated to "
            "the first time the mean over the grains reaches v (half of the 2v rise); its "
            "sampling error Δu_FS/√(2(n−1)) over the n grains there (a normal population's, to "
            "first order), a bootstrap over the grains (2000 resamples) beside it")


def _r7_project(groups):
    parts = []
    for v in (89, 175, 250):
        c = Cell(groups, v)
        parts.append(f"{v}: " + c.done(f"{c.q('freesurface.du_p_over_up', 1, 2)} (sampling "
                                       f"error per run "
                                       f"{c.q('freesurface.du_p_over_up_se', 1, 2)})"))
    return "; ".join(parts)


def _r7_extra(groups):
    out = {}
    for v in (89, 175, 250):
        c = Cell(groups, v)
        if c.runs:
            out[v] = (f"sampling error per run {c.q('freesurface.du_p_over_up_se', 1, 2)}: "
                      "R5's Δu_FS restated")
    return out


def _r8_project(groups):
    parts = []
    for v in (89, 250):
        c = Cell(groups, v)
        parts.append(f"{v}: " + c.done(f"{c.q('freesurface.t_max_dispersion', NS, 3, 'ns')} "
                                       f"({_length_note(c)})"))
    return "; ".join(parts)


def _r8_extra(groups):
    out = {}
    for v in (89, 250):
        c = Cell(groups, v)
        if c.runs:
            out[v] = f"specimen length {c.q('specimen_length', UM, 3)} µm"
    return out


def _has_surface(analysis):
    return analysis.surface is not None


REGISTRY.register(AnalysisSpec(
    name="freesurface",
    help="free-surface velocity per surface grain and its dispersion (R5-R8)",
    make=_over_frames(FreeSurfaceVelocity),
    conclude=_surface_conclude,
    metrics=_surface_metrics,
    rows=("R5", "R6", "R7", "R8"),
    report_rows=(
        _du_fs_row("R5", 89, "13.5 m/s", "14 m/s (Mescheryakov, 178 m/s symmetric)"),
        _du_fs_row("R6", 250, "44.6 m/s", "—"),
        ReportRow(id="R7", figure="Δu_p / u_p (Δu_p = Δu_FS / 2)",
                  paper="0.076 (89); 0.083 (175); 0.089 (250)",
                  experiment="steel 12.4/139 = 0.089", project=_r7_project, extra=_r7_extra,
                  how="Δu_p = Δu_FS / 2 at the median point, over u_p = v; its sampling error "
                      "is Δu_FS's over 2v"),
        ReportRow(id="R8", figure="time of the largest dispersion after impact",
                  paper="40.8 ns (89), 33.5 ns (250)", experiment="—", project=_r8_project,
                  extra=_r8_extra,
                  how="time of the largest standard deviation over the grains during the rise "
                      "(between the mean's crossings of 10 % and 90 % of 2v); depends on the "
                      "specimen length")),
    summary_items=(("Δu_FS (m/s)", "freesurface.du_fs", 1, 3),
                   ("Δu_FS sampling error (m/s)", "freesurface.du_fs_se", 1, 2),
                   ("Δu_p/u_p", "freesurface.du_p_over_up", 1, 2),
                   ("t median (ns)", "freesurface.t_median", NS, 3),
                   ("t max dispersion (ns)", "freesurface.t_max_dispersion", NS, 3)),
    figures=(Figure("free_surface_deviation", figures.surface_deviations, _has_surface),
             Figure("free_surface_history", figures.surface_histories, _has_surface)),
))


# ---------------------------------------------------------------------------------------------
# the grain Reynolds number (R9), from the free-surface dispersion


def _reynolds_metrics(ctx):
    out = reynolds_summary(ctx.surface, ctx.run.params, ctx.run.reference)
    return None if out is None else {"reynolds": out}


def _reynolds_project(groups):
    parts = []
    for v in (89, 250):
        c = Cell(groups, v)
        parts.append(f"{v}: " + c.done(f"{c.q('reynolds.re', 1, 2)} (ρ "
                                       f"{c.q('reynolds.rho', 1e-3, 3, 'g/cm³')}, η "
                                       f"{c.q('reynolds.eta', 1, 3, 'Pa s')}; sampling error "
                                       f"per run {c.q('reynolds.re_se', 1, 2)})"))
    return "; ".join(parts)


def _reynolds_extra(groups):
    out = {}
    for v in (89, 250):
        c = Cell(groups, v)
        if c.runs:
            out[v] = (f"sampling error per run {c.q('reynolds.re_se', 1, 2)}: R5/R6's Δu_FS "
                      "restated")
    return out


REGISTRY.register(AnalysisSpec(
    name="reynolds",
    help="the grain Reynolds number of the free-surface dispersion (R9)",
    make=None,
    metrics=_reynolds_metrics,
    uses=("freesurface",),
    rows=("R9",),
    report_rows=(ReportRow(
        id="R9", figure="grain Reynolds number Re = ρ D Δu_p / η, D = 12 µm",
        paper="0.029 (89); 0.87 (250)", experiment="Mescheryakov's threshold ~1",
        project=_reynolds_project, extra=_reynolds_extra,
        how="ρ the jump-condition density, D = 12 µm, Δu_p of R5/R6, η = C_n of the run "
            "(Grady's k/p² at the jump pressure); Re ∝ Δu_FS: its sampling error is Re × "
            "Δu_FS's relative one"),),
    summary_items=(("Re", "reynolds.re", 1, 2),),
))


# ---------------------------------------------------------------------------------------------
# vortices (R3, R4)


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
    text += (f"; the 3 largest per frame (median over the frames with the front inside): d "
             f"{c.q('vortices.largest3_diameter', UM, 3, 'µm')}")
    # R3's readings of the largest vortex at the snapshot (model.md §8): at its frame and the
    # largest over its track
    text += (f"; the largest at the snapshot: v_θ (fit) "
             f"{c.q('vortices.snapshot.0.v_theta', 1, 3, 'm/s')}, over its track "
             f"{c.q('vortices.snapshot.0.track_v_theta', 1, 3, 'm/s')}; rim speed relative to "
             f"the local mean {c.q('vortices.snapshot.0.rim_speed_local', 1, 3, 'm/s')}, over "
             f"its track {c.q('vortices.snapshot.0.track_rim_speed_local', 1, 3, 'm/s')}; in "
             f"the lab (wall) frame {c.q('vortices.snapshot.0.rim_speed_lab', 1, 3, 'm/s')}, "
             f"over its track {c.q('vortices.snapshot.0.track_rim_speed_lab', 1, 3, 'm/s')}")
    snap = get(c.runs[0], "vortices.snapshot") or []
    if snap:
        big = "; ".join(f"d {s['diameter'] * UM:.1f} µm, v_θ {s['v_theta']:.0f} m/s, "
                        f"{s['location']}" for s in snap[:2])
        text += f"; the largest two in {Path(c.runs[0]['run']).name}: {big}"
    return text


def _size_ratio(groups):
    """The size ratio 89/250 of R4 (the 3 largest per frame) and, beside it, that of the
    median over all detections (the detector's floor), means over the seeds."""
    parts = []
    for label, path in (("3 largest per frame", "vortices.largest3_diameter"),
                        ("median of all detections", "vortices.median_diameter")):
        a = stats(get(m, path) for m in groups.get(89, []))
        b = stats(get(m, path) for m in groups.get(250, []))
        if a is not None and b is not None and b["mean"]:
            parts.append(f"{label} {a['mean'] / b['mean']:.2g}")
    return f"; size ratio 89/250: {', '.join(parts)}" if parts else ""


def _r3_extra(groups):
    c = Cell(groups, 89)
    if not c.runs:
        return {}
    locs = {}
    for m in c.runs:
        snap = get(m, "vortices.snapshot") or []
        if snap:
            locs[snap[0]["location"]] = locs.get(snap[0]["location"], 0) + 1
    where = ", ".join(f"{name} {n}" for name, n in sorted(locs.items()))
    return {89: f"median lifetime {c.q('vortices.median_lifetime', NS, 2, 'ns')}"
                + (f"; the largest lies in: {where} (runs)" if where else "")}


def _r4_extra(groups):
    c = Cell(groups, 250)
    if not c.runs:
        return {}
    return {250: f"{c.q('vortices.snapshot_count', 1, 3)} vortices at "
                 f"{c.q('vortices.time_of_interest', NS, 3, 'ns')}"}


REGISTRY.register(AnalysisSpec(
    name="vortices",
    help="vortices: centres, diameters, v_theta, shear rate, lifetime, location (R3-R4)",
    make=_over_frames(Vortices),
    metrics=_summary_of("vortices"),
    rows=("R3", "R4"),
    report_rows=(
        ReportRow(id="R3", figure="vortices, 89 m/s",
                  paper="transient (lifetime a few ns), the two major ones 10–15 µm across, "
                        "one inside a grain, one at a triple point; that one (Fig. 7b) about "
                        "10 µm across, circumferential velocity 50 m/s, read off a vector "
                        "plot; shear rate ~1e7 1/s",
                  experiment="—", project=lambda groups: _vortex_cell(groups, 89),
                  extra=_r3_extra,
                  how="Graftieaux's Γ2 > 2/π cores on the gridded field (0.5 µm; Galilean "
                      "invariant, no bulk removal needed), a Lamb–Oseen vortex in a strained "
                      "background fitted to the element velocities: diameter 2 × 1.1209 r_c, "
                      "v_θ its peak, shear rate v_θ/r_v; grains holding ≥ 15 % of the "
                      "elements within r_v; tracked over frames → lifetime; the rim speed "
                      "(what a reader of a vector plot sees): in 1 µm rings over the rim "
                      "(r_v/2 to r_v, ≥ 6 elements) the azimuthal average of each element's "
                      "|u_θ| (weighted by the angle it covers), the largest ring, relative to "
                      "the mean velocity of the elements within r_v (local mean) and in the "
                      "rigid wall's frame (lab; not the specimen's initial frame, where the "
                      "shocked material streams past at v); R3's values: the largest vortex "
                      "at 14 ns, the largest over its track"),
        ReportRow(id="R4", figure="vortices, 250 m/s",
                  paper="ubiquitous, < 5 µm; ~3× smaller than at 89 m/s", experiment="—",
                  project=lambda groups: _vortex_cell(groups, 250) + _size_ratio(groups),
                  extra=_r4_extra,
                  how="as R3; per frame the mean diameter of its 3 largest vortices (all if "
                      "fewer), the median over the frames with the front inside the specimen "
                      "(R2's front below the free surface in ≥ 90 % of the columns); the size "
                      "ratio is that at 89 m/s over that at 250 m/s, per seed; the median of "
                      "all detections (the detector's floor, r_v ≥ 0.75 µm) beside it")),
    summary_items=(("vortices (all frames)", "vortices.n_vortices", 1, 3),
                   ("median vortex d (µm)", "vortices.median_diameter", UM, 3),
                   ("d of the 3 largest per frame (µm)", "vortices.largest3_diameter", UM, 3),
                   ("largest vortex's rim speed, local mean, over its track (m/s)",
                    "vortices.snapshot.0.track_rim_speed_local", 1, 3),
                   ("largest vortex's rim speed, lab frame, over its track (m/s)",
                    "vortices.snapshot.0.track_rim_speed_lab", 1, 3)),
    options=(_time_option("time_of_interest"),),
    figures=(Figure("velocity_field", figures.velocity_field, lambda analysis: True),
             Figure("vortex_zoom", figures.vortex_zooms)),
))


# ---------------------------------------------------------------------------------------------
# particle-velocity distributions in the grains, relaxation (R10)


def _distributions_metrics(ctx):
    dist = ctx.analysis("distributions")
    if dist is None:
        return None
    out = dist.summary(shock_speed=_front_shock_speed(ctx))
    r = dist.results
    # the curve the relaxation length is read from (why there is none, when there is none)
    out["relaxation_curve"] = {
        "distance": r.relaxation_bins, "fraction_non_maxwellian": r.relaxation_fraction,
        "counts": r.relaxation_counts, "max_fraction": dist.max_fraction}
    return {"distributions": out}


def _distributions_project(groups):
    c = Cell(groups, 89)
    return c.done(f"τ = l/U_s = {c.q('distributions.relaxation_time', NS, 3, 'ns')}, "
                  f"l = {c.q('distributions.relaxation_length', UM, 3, 'µm')}; p(normal) "
                  f"A {c.q('distributions.grains.A.p_normal', 1, 2)}, B "
                  f"{c.q('distributions.grains.B.p_normal', 1, 2)}, C "
                  f"{c.q('distributions.grains.C.p_normal', 1, 2)}; the former test (the raw "
                  f"u_y, the grain's flow left in): τ "
                  f"{c.q('distributions.relaxation_time_raw', NS, 3, 'ns')}, l "
                  f"{c.q('distributions.relaxation_length_raw', UM, 3, 'µm')}")


def _distributions_extra(groups):
    c = Cell(groups, 89)
    if not c.runs:
        return {}
    return {89: f"l = {c.q('distributions.relaxation_length', UM, 3, 'µm')}"}


REGISTRY.register(AnalysisSpec(
    name="distributions",
    help="particle-velocity distributions in grains, relaxation (R10)",
    make=_over_frames(GrainVelocityDistributions),
    metrics=_distributions_metrics,
    uses=("front",),
    rows=("R10",),
    report_rows=(ReportRow(
        id="R10", figure="distribution in three grains (front, just behind, farther), 89 m/s",
        paper="Poisson-like in the front → Maxwellian behind; multi-peaked; "
              "τ = l/U_s ≈ 11.5 ns",
        experiment="—", project=_distributions_project, extra=_distributions_extra,
        how="per grain and frame, the u_y = vy + v of its elements less the grain's "
            "least-squares affine velocity field u0 + G (x − x̄) (its mean motion, velocity "
            "gradient and rotation; positions unwrapped across the periodic edges), and "
            "D'Agostino–Pearson's K² normality test of that residual; l: the first distance "
            "behind the front (6 µm bins, all frames) from which ≤ 20 % of the grains reject "
            "normality (p < 0.05); A, B, C: grains nearest 0, l/2 and l behind the front at "
            "14 ns; the former test of the raw u_y beside it"),),
    summary_items=(("τ relaxation (ns)", "distributions.relaxation_time", NS, 3),),
    options=(_time_option("time"),
             CliOption("--grains", dict(type=int, nargs=3, metavar=("A", "B", "C"),
                                        help="molecule ids of the three grains of the "
                                             "distribution figure (default: in the front, "
                                             "l/2 and l behind it)"), "grains")),
    figures=(Figure("distributions", figures.distributions),),
))


# ---------------------------------------------------------------------------------------------
# ejecta (R11)


def _make_ejecta(ctx, **options):
    run = ctx.run
    return Ejecta(run.frames, run.params, run.reference, breaks=ctx.breaks, **options)


def _ejecta_metrics(ctx):
    ejecta = ctx.analysis("ejecta")
    if ejecta is None:
        return None
    arrival = ctx.metrics.get("front", {}).get("t_arrival")
    return {"ejecta": ejecta.summary(after=arrival)}


def _ejecta_project(groups):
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
    return "; ".join(parts)


def _ejecta_extra(groups):
    c = Cell(groups, 250)
    if not c.runs:
        return {}
    return {250: f"at {c.q('ejecta.ratio', 1, 3)} × u_FS, {c.q('ejecta.angle_deg', 1, 2)}° to +y"}


REGISTRY.register(AnalysisSpec(
    name="ejecta",
    help="ejecta from the free surface and the breaks that freed them (R11-R12)",
    make=_make_ejecta,
    metrics=_ejecta_metrics,
    uses=("front",),
    rows=("R11",),
    report_rows=(ReportRow(
        id="R11", figure="ejection from the back free surface",
        paper="at 250 m/s, none at 89 m/s; grain-boundary cracks parallel to the surface; "
              "almost along the wave direction at ~1.3× the mean free-surface velocity",
        experiment="ejecta reported by Remiot et al.", project=_ejecta_project,
        extra=_ejecta_extra,
        how="elements outside the largest cluster of pairs closer than r_max (so certainly "
            "not linked), above the free surface and faster than it by > 5 % of v, at the "
            "last frame, counted if first detached after the front reached the free surface; "
            "velocities in the specimen's initial frame (u = vy + v); freeing breaks: the "
            "breaks.dump links of those elements"),),
    summary_items=(("ejecta (elements)", "ejecta.n_ejecta_final", 1, 3),),
    figures=(Figure("ejecta", figures.ejecta),),
))


# ---------------------------------------------------------------------------------------------
# the broken links, cracks in compression (R12), from breaks.dump


def _breaks_metrics(ctx):
    if ctx.breaks is None:
        return None
    ejecta = ctx.analysis("ejecta")
    run = ctx.run
    return {"breaks": break_summary(ctx.breaks, ctx.metrics.get("front", {}),
                                    ejecta.results if ejecta is not None else None,
                                    run.params, run.reference,
                                    frames=run.frames if run.has_frames else None)}


def _breaks_project(groups):
    c = Cell(groups, 89)
    return c.done(f"{c.q('breaks.in_compression_interior', 1, 3)} interior breaks "
                  f"(grain boundary: {c.q('breaks.in_compression_grain_boundary', 1, 3)}; "
                  f"all breaks of the run: {c.q('breaks.total', 1, 3)}); cracks among the "
                  f"interior ones {c.q('breaks.compression_cracks.n_cracks', 1, 3)} "
                  f"(breaks placed at random: "
                  f"{c.q('breaks.compression_cracks.chance.random_mean', 1, 3)}; excess "
                  f"{c.q('breaks.compression_cracks.chance.excess', 1, 3)}), at least L* = "
                  f"{c.q('breaks.compression_cracks.floor_length', UM, 3, 'µm')} long "
                  f"{c.q('breaks.compression_cracks.n_cracks_above_floor', 1, 3)}, "
                  f"isolated broken links "
                  f"{c.q('breaks.compression_cracks.n_isolated', 1, 3)}")


def _breaks_extra(groups):
    cr = crack_overview(groups).get(89)
    if not cr:
        return {}
    c = Cell(groups, 89)
    return {89: f"{fmt_stats(cr['n_breaks'])} interior breaks in compression: "
                f"{fmt_stats(cr['n_isolated'])} isolated, "
                f"{fmt_stats(cr['n_small_clusters'])} small clusters; cracks ≥ 3 µm "
                f"{fmt_stats(cr['n_cracks'])} against "
                f"{c.q('breaks.compression_cracks.chance.random_mean', 1, 3)} for breaks "
                f"placed at random; L* = "
                f"{c.q('breaks.compression_cracks.floor_length', UM, 3, 'µm')}"
                + (f"; {cr['cause']}" if cr.get("cause") else "")}


REGISTRY.register(AnalysisSpec(
    name="breaks",
    help="the broken links of breaks.dump, cracks in compression (R12)",
    make=None,
    metrics=_breaks_metrics,
    uses=("front", "ejecta"),
    rows=("R12",),
    report_rows=(ReportRow(
        id="R12", figure="fracture inside grains under compression, 89 m/s", paper="none seen",
        experiment="shear bands and fracture (Fig. 8)", project=_breaks_project,
        extra=_breaks_extra,
        how="breaks.dump links with gb = 0 that broke behind the front (the fit of the front) "
            "and more than 3 µm from the impact end, before the front reached the free "
            "surface; cracks: clusters of their midpoints (connected within 1.5 µm) at least "
            "3 µm long; the chance floor: the same number of breaks placed at random over the "
            "interior link sites eligible at each break's time (same-grain pairs closer than "
            "r_max in the nearest dump frame, behind the front, > 3 µm from the impact end), "
            "20 draws with fixed seeds; L* = the first 0.1 µm step from 3 µm at which the "
            "draws give fewer than one crack on average; the verdict counts the real cracks "
            "at least L* long"),),
    summary_items=(("breaks (all)", "breaks.total", 1, 3),
                   ("interior cracks ≥ L* (R12)",
                    "breaks.compression_cracks.n_cracks_above_floor", 1, 3)),
))


# ---------------------------------------------------------------------------------------------
# the energy balance, from energy.txt (no pass over the frames)


def _energy_metrics(ctx):
    path = Path(ctx.run.path) / runplots.ENERGY_FILE
    if not path.is_file():
        return None
    return {"energy": runplots.energy_summary(runplots.read_energy(path))}


REGISTRY.register(AnalysisSpec(
    name="energy",
    help="the energy balance of energy.txt (kinetic, potential, thermal, total)",
    make=None,
    metrics=_energy_metrics,
    figures=(Figure("energy_balance", runplots.energy_balance, runplots.has_energy),),
))
