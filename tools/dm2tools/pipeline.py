"""All analyses of one run directory, in one pass over its dump, and their metrics.

:func:`analyze_run` is what ``dm2 analyze`` does for each run: it reads ``run.json``, opens the
dump, runs :class:`ShockFront`, :class:`ShockStress`, :class:`FreeSurfaceVelocity`,
:class:`Vortices`, :class:`GrainVelocityDistributions` and :class:`Ejecta` together, reads the
optional ``fs_grains.txt`` and ``breaks.dump``, and returns an :class:`Analysis` holding the
analyses and the metrics (the numbers of the validation report's R1-R12 for this run,
JSON-ready).
"""

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .analysis.base import run_frames
from .analysis.cracks import crack_summary
from .analysis.distributions import GrainVelocityDistributions
from .analysis.ejecta import Ejecta, compression_breaks
from .analysis.freesurface import FreeSurfaceVelocity, from_grain_histories
from .analysis.front import ShockFront
from .analysis.stress import ShockStress
from .analysis.vortices import Vortices
from .hugoniot import grain_reynolds
from .rundir import RunDir, RunRefused, inspect_run

ANALYSES = ("front", "stress", "freesurface", "vortices", "distributions", "ejecta")


@dataclass
class Analysis:
    """The analyses of one run and its metrics."""

    run: RunDir
    analyses: dict
    metrics: dict
    surface: object = None           # the SurfaceDispersion used for R5-R8
    notes: list = field(default_factory=list)


def build_analyses(run, names=ANALYSES, breaks=None, **options):
    """The analysis objects for ``run`` (not yet run), by name, over the dump read into
    memory (:attr:`RunDir.frames`)."""
    u, p, ref = run.frames, run.params, run.reference
    makers = {
        "front": lambda: ShockFront(u, p, ref, **options.get("front", {})),
        "stress": lambda: ShockStress(u, p, ref, **options.get("stress", {})),
        "freesurface": lambda: FreeSurfaceVelocity(u, p, ref, **options.get("freesurface",
                                                                               {})),
        "vortices": lambda: Vortices(u, p, ref, **options.get("vortices", {})),
        "distributions": lambda: GrainVelocityDistributions(u, p, ref,
                                                            **options.get("distributions", {})),
        "ejecta": lambda: Ejecta(u, p, ref, breaks=breaks, **options.get("ejecta", {})),
    }
    unknown = set(names) - set(makers)
    if unknown:
        raise ValueError(f"unknown analyses {sorted(unknown)}; known: {', '.join(makers)}")
    return {name: makers[name]() for name in names}


def checked(path, names=ANALYSES, partial=False, check=None):
    """The :class:`~dm2tools.rundir.RunCheck` of a run folder for the analyses ``names``
    (``check``: one made already), or :class:`~dm2tools.rundir.RunRefused` listing its
    problems: any problem without ``partial``, a problem not of the incomplete kind with it."""
    check = check if check is not None else inspect_run(path, names)
    if check.problems and not (partial and check.partial_ok):
        raise RunRefused(check.message(partial))
    return check


def partial_line(problems):
    """The first line of a partial analysis's output: ``PARTIAL RUN: <problem>; ...``."""
    return "PARTIAL RUN: " + "; ".join(str(p) for p in problems)


def analyze_run(path, names=ANALYSES, verbose=False, partial=False, check=None, **options):
    """Run the analyses ``names`` on the run directory ``path``; returns an :class:`Analysis`.

    The folder is checked first (:func:`dm2tools.rundir.check_run`): a problem raises
    :class:`~dm2tools.rundir.RunRefused` before anything is read, unless ``partial`` and every
    problem is of the incomplete kind; then the whole frames there are are analysed and the
    metrics say ``"partial": true`` and list the ``problems``. ``check``: the folder's
    :class:`~dm2tools.rundir.RunCheck` if made already.
    """
    names = list(names)
    folder = path.path if isinstance(path, RunDir) else path
    check = checked(folder, names, partial, check)
    run = path if isinstance(path, RunDir) else RunDir(path, n_frames=check.n_frames)
    if isinstance(path, RunDir) and check.n_frames is not None:
        run.n_frames = check.n_frames
    notes = []
    breaks = None
    if run.has_breaks:
        breaks = run.breaks()
    else:
        notes.append(f"{run.path / 'breaks.dump'} is missing: no break statistics (R11-R12)")
    names = list(names)
    # the dump in memory: its first frame (the reference state) now, the rest while the
    # vortex search, the slowest analysis, already works on the frames read
    store = run.open_frames()
    analyses = build_analyses(run, names, breaks=breaks, **options)
    vortices = analyses.get("vortices")
    store.load(on_frame=vortices.prefetch if vortices is not None else None)
    run_frames(list(analyses.values()), store, run.params, verbose=verbose)
    surface = None
    if run.has_fs_grains:
        surface = from_grain_histories(run.fs_grains(), run.params)
    elif "freesurface" in analyses:
        notes.append(f"{run.path / 'fs_grains.txt'} is missing: free-surface grain velocities "
                     "taken from the dump")
    if surface is None and "freesurface" in analyses:
        surface = analyses["freesurface"].results.dispersion
    elif surface is not None and "freesurface" in analyses:
        # place the chunk file's grains across the width, from the dump's surface grains
        fs = analyses["freesurface"].results
        where = dict(zip(fs.grains.tolist(), fs.grain_x))
        x = np.array([where.get(int(g), np.nan) for g in surface.grains])
        surface.grain_x = x if np.isfinite(x).all() else None
    metrics = run_metrics(run, analyses, surface, breaks)
    metrics["partial"] = bool(check.problems)
    metrics["problems"] = [str(p) for p in check.problems]
    if check.problems:
        notes.insert(0, partial_line(check.problems))
    metrics["notes"] = notes
    return Analysis(run, analyses, metrics, surface, notes)


def run_metrics(run, analyses, surface, breaks):
    """The metrics dict of one run (see :func:`analyze_run`)."""
    p = run.params
    hug = p.hugoniot
    m = {"run": str(run.path), "v": p.v, "seed": p.seed, "dt": p.dt,
         "frame_interval": p.frame_interval, "n_elements": int(run.reference.specimen.sum()),
         "n_grains": int(len(np.unique(run.reference.mol[run.reference.specimen]))),
         "specimen_width": run.reference.width, "specimen_length": run.reference.length,
         "jump": {"up": p.v, "shock_speed": hug.shock_speed(p.v),
                  "pressure": hug.pressure(p.v), "density": hug.density(p.v)}}
    us = None
    if "front" in analyses:
        m["front"] = analyses["front"].summary()
        us = m["front"]["shock_speed"]
    if "stress" in analyses:
        m["stress"] = analyses["stress"].summary(shock_speed=us)
    if surface is not None:
        m["freesurface"] = surface.summary()
        if "freesurface" in analyses and surface.source != "dump":
            m["freesurface"]["dump_cross_check"] = analyses["freesurface"].summary()
    if "vortices" in analyses:
        m["vortices"] = analyses["vortices"].summary()
    if "distributions" in analyses:
        m["distributions"] = analyses["distributions"].summary(shock_speed=us)
        r = analyses["distributions"].results
        # the curve the relaxation length is read from (why there is none, when there is none)
        m["distributions"]["relaxation_curve"] = {
            "distance": r.relaxation_bins, "fraction_non_maxwellian": r.relaxation_fraction,
            "counts": r.relaxation_counts,
            "max_fraction": analyses["distributions"].max_fraction}
    if "ejecta" in analyses:
        arrival = m.get("front", {}).get("t_arrival")
        m["ejecta"] = analyses["ejecta"].summary(after=arrival)
    if surface is not None and np.isfinite(surface.du_p):
        eta = p.eta if p.eta else hug.grady_viscosity(hug.pressure(p.v))
        rho = hug.density(p.v)
        dg = p.grain_diameter or p.PAPER_GRAIN_DIAMETER
        m["reynolds"] = {
            "rho": rho, "eta": eta, "eta_source": "run.json" if p.eta else "Grady k/p^2",
            "grain_diameter": dg, "du_p": surface.du_p,
            "grain_diameter_source": ("run.json" if p.grain_diameter
                                      else "the paper's 12 um (run.json has none)"),
            "re": grain_reynolds(rho, dg, surface.du_p, eta)}
        ref = run.reference
        if ref.specimen.any():
            n_per_grain = np.bincount(np.unique(ref.mol[ref.specimen], return_inverse=True)[1])
            area = n_per_grain.mean() * p.mass / p.rho0          # per metre of depth
            m["reynolds"]["grain_diameter_measured"] = math.sqrt(4 * area / math.pi)
    if breaks is not None:
        gb = breaks["gb"] == 1
        b = {"total": int(len(gb)), "grain_boundary": int(gb.sum()),
             "interior": int((~gb).sum()), "tension": int((breaks["kind"] == 1).sum()),
             "shear": int((breaks["kind"] == 2).sum())}
        f = m.get("front", {})
        if f and np.isfinite(f.get("shock_speed", np.nan)) and np.isfinite(f.get("t_arrival",
                                                                                  np.nan)):
            comp = compression_breaks(breaks, f["t0"], f["front_speed"], f["t_arrival"],
                                      run.reference.y_impact, t_impact=p.impact_time)
            b["in_compression_interior"] = int((comp & ~gb).sum())
            b["in_compression_grain_boundary"] = int((comp & gb).sum())
            # R12: cracks among the interior breaks in compression, and what broke them
            cos = (analyses["ejecta"].results.break_cos_y if "ejecta" in analyses
                   and hasattr(analyses["ejecta"].results, "break_cos_y") else None)
            if cos is not None and len(cos) != len(gb):
                cos = None
            b["compression_cracks"] = crack_summary(breaks, comp & ~gb, cos,
                                                    run.reference.width, run.reference.x0)
        m["breaks"] = b
    return clean(m)


def clean(obj):
    """``obj`` with numpy scalars and arrays made JSON-ready (NaN/inf -> None)."""
    if isinstance(obj, dict):
        return {str(k): clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return clean(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def write_metrics(metrics, path):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(clean(metrics), indent=2) + "\n")
    return path
