"""All analyses of one run directory, in one pass over its dump, and their metrics; several runs
and their report.

:func:`analyze_run` is what ``dm2 analyze`` does for each run: it reads ``run.json``, opens the
dump, runs the declared analyses (:data:`dm2tools.catalog.REGISTRY`: the shock front, the
stress behind it, the free surface, the vortices, the grain velocity distributions, the
ejecta) together, reads the optional ``fs_grains.txt`` and ``breaks.dump``, and returns an
:class:`Analysis` holding the analyses and the metrics (the numbers of the validation report's
R1-R12 for this run, JSON-ready). :func:`analyze_one` adds the figures and writes
metrics.json, :func:`analyze_and_report` does it for several runs and writes their report.
"""

import json
import os
import sys
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .analysis.base import run_frames
from .catalog import REGISTRY
from .jsonio import json_ready, write_json
from .registry import RunContext
from .report import build_report
from .rundir import RunDir, RunRefused, inspect_run


class Progress:
    """The phases of an analysis as they end, one line each to ``stream`` (default stderr):
    ``[dm2] <label>: <phase>: 1.2 s (elapsed 3.4 s)``, the seconds of the phase and those
    since this object was made. ``enabled=False``: silent."""

    def __init__(self, enabled=True, stream=None):
        self.enabled = enabled
        self.stream = stream
        self.start = time.perf_counter()

    def line(self, label, text):
        if self.enabled:
            print(f"[dm2] {label}: {text}", file=self.stream or sys.stderr, flush=True)

    @contextmanager
    def phase(self, label, name):
        """``with progress.phase(run, "what"):`` — the line when the block ends (``name`` may be
        a callable, called then: a text that knows the phase's result)."""
        t0 = time.perf_counter()
        yield
        now = time.perf_counter()
        text = name() if callable(name) else name
        self.line(label, f"{text}: {now - t0:.1f} s (elapsed {now - self.start:.1f} s)")


#: a Progress that prints nothing
SILENT = Progress(enabled=False)


def frame_analyses():
    """The names of the declared analyses that run over the frames (all of ``dm2 analyze``)."""
    return REGISTRY.frame_analyses()


@dataclass
class Analysis:
    """The analyses of one run and its metrics."""

    run: RunDir
    analyses: dict
    metrics: dict
    surface: object = None           # the SurfaceDispersion used for R5-R8
    notes: list = field(default_factory=list)


def build_analyses(ctx, names, **options):
    """The analysis objects of the declarations ``names`` (not yet run) over the dump read into
    memory (:attr:`RunDir.frames`), by name; ``options``: {name: keyword arguments}."""
    specs = [REGISTRY.get(name) for name in names]
    derived = [s.name for s in specs if not s.runs_over_frames]
    if derived:
        raise ValueError(f"{derived} are computed from the other analyses, not run; "
                         f"analyses: {', '.join(REGISTRY.frame_analyses())}")
    return {s.name: s.make(ctx, **options.get(s.name, {})) for s in specs}


def checked(path, names=None, partial=False, check=None):
    """The :class:`~dm2tools.rundir.RunCheck` of a run folder for the analyses ``names``
    (``check``: one made already), or :class:`~dm2tools.rundir.RunRefused` listing its
    problems: any problem without ``partial``, a problem not of the incomplete kind with it."""
    names = frame_analyses() if names is None else names
    check = check if check is not None else inspect_run(path, names)
    if check.problems and not (partial and check.partial_ok):
        raise RunRefused(check.message(partial))
    return check


def partial_line(problems):
    """The first line of a partial analysis's output: ``PARTIAL RUN: <problem>; ...``."""
    return "PARTIAL RUN: " + "; ".join(str(p) for p in problems)


def analyze_run(path, names=None, verbose=False, partial=False, check=None, progress=None,
                **options):
    """Run the analyses ``names`` (default all) on the run directory ``path``; returns an
    :class:`Analysis`.

    The folder is checked first (:func:`dm2tools.rundir.check_run`): a problem raises
    :class:`~dm2tools.rundir.RunRefused` before anything is read, unless ``partial`` and every
    problem is of the incomplete kind; then the whole frames there are are analysed and the
    metrics say ``"partial": true`` and list the ``problems``. ``check``: the folder's
    :class:`~dm2tools.rundir.RunCheck` if made already. ``options``: {analysis: keyword
    arguments}. ``progress``: a :class:`Progress` that reports each phase (default silent).
    """
    names = frame_analyses() if names is None else list(names)
    progress = progress or SILENT
    folder = path.path if isinstance(path, RunDir) else path
    label = str(folder)
    with progress.phase(label, "checked the run folder"):
        check = checked(folder, names, partial, check)
    run = path if isinstance(path, RunDir) else RunDir(path, n_frames=check.n_frames)
    if isinstance(path, RunDir) and check.n_frames is not None:
        run.n_frames = check.n_frames
    ctx = RunContext(run, {})
    if run.has_breaks:
        with progress.phase(label, "read breaks.dump"):
            ctx.breaks = run.breaks()
    else:
        ctx.notes.append(f"{run.path / 'breaks.dump'} is missing: no break statistics "
                         "(R11-R12)")
    # the dump in memory: its first frame (the reference state) now, the rest while the
    # analyses that can start on the frames read (the vortex search, the slowest) do so
    with progress.phase(label, lambda: f"read the dump ({len(store)} frames)"
                        + (" and started the vortex search" if early else "")):
        store = run.open_frames()
        ctx.analyses = build_analyses(ctx, names, **options)
        early = [a.prefetch for a in ctx.analyses.values() if hasattr(a, "prefetch")]
        store.load(on_frame=(lambda i: [start(i) for start in early]) if early else None)
    with progress.phase(label, f"the analyses over the frames ({', '.join(names)})"):
        run_frames(list(ctx.analyses.values()), store, run.params, verbose=verbose,
                   conclude=False)
    for name, analysis in ctx.analyses.items():      # each one's results (the vortex fits)
        if progress.enabled:
            analysis.on_progress = lambda text: progress.line(label, text)
        with progress.phase(label, f"the {name} results"):
            analysis._conclude()
    with progress.phase(label, "the metrics"):
        metrics = run_metrics(ctx)
    metrics["partial"] = bool(check.problems)
    metrics["problems"] = [str(p) for p in check.problems]
    if check.problems:
        ctx.notes.insert(0, partial_line(check.problems))
    metrics["notes"] = ctx.notes
    return Analysis(run, ctx.analyses, metrics, ctx.surface, ctx.notes)


def run_metrics(ctx):
    """The metrics dict of one run (see :func:`analyze_run`): the run's own numbers, then the
    sections of every declaration (:attr:`~dm2tools.registry.AnalysisSpec.metrics`)."""
    run = ctx.run
    p = run.params
    hug = p.hugoniot
    ref = run.reference
    ctx.metrics = {
        "run": str(run.path), "v": p.v, "seed": p.seed, "dt": p.dt,
        "frame_interval": p.frame_interval, "n_elements": int(ref.specimen.sum()),
        "n_grains": int(len(np.unique(ref.mol[ref.specimen]))),
        "specimen_width": ref.width, "specimen_length": ref.length,
        "jump": {"up": p.v, "shock_speed": hug.shock_speed(p.v),
                 "pressure": hug.pressure(p.v), "density": hug.density(p.v)}}
    for spec in REGISTRY.specs():
        if spec.conclude is not None:
            spec.conclude(ctx)
    for spec in REGISTRY.specs():
        sections = spec.metrics(ctx)
        if sections:
            ctx.metrics.update(sections)
    return json_ready(ctx.metrics)


def write_metrics(metrics, path):
    return write_json(metrics, path)


# ---------------------------------------------------------------------------------------------
# several runs: figures, metrics.json, the report


def draw_figures(analysis, folder, workers=None, names=None):
    """The figures of the declarations whose analyses were run (each
    :class:`~dm2tools.registry.Figure` that is ready; ``names``: of those only); returns
    {name: path}.

    ``workers`` processes draw them (default: as the vortex search,
    :func:`dm2tools.analysis.vortices.default_workers`); they are forked with the analysis
    in memory, so nothing is recomputed or pickled but the figure names and paths."""
    from .analysis.vortices import default_workers
    from .figures import draw_in_workers

    todo = {}
    for spec, fig in REGISTRY.figures():
        if names is not None and fig.name not in names:
            continue
        ready = fig.ready(analysis) if fig.ready is not None else spec.name in analysis.analyses
        if ready:
            todo[fig.name] = fig.draw
    workers = default_workers() if workers is None else max(1, int(workers))
    return draw_in_workers(todo, analysis, folder, workers)


def check_runs(runs, names=None, partial=False):
    """Check every run folder first (:func:`dm2tools.rundir.inspect_run`), so that nothing is
    written when one of them is refused: {run: RunCheck}, or RunRefused naming the problems
    of every refused folder."""
    names = names or frame_analyses()
    checks, refused = {}, []
    for r in runs:
        try:
            checks[str(r)] = checked(r, names, partial, inspect_run(r, names))
        except RunRefused as err:
            refused.append(str(err))
    if refused:
        raise RunRefused("\n".join(refused))
    return checks


def analyze_one(run_dir, names=None, figures=True, verbose=True, options=None, echo=print,
                partial=False, check=None, folder=None, progress=None):
    """Analyse one run: metrics.json and the figures in ``folder`` (default <run>/analysis/).
    Returns (metrics, {figure: path}). The folder is checked first (RunRefused, nothing
    written, on a problem; with ``partial`` on problems of the incomplete kind only).
    ``progress``: a :class:`Progress` that reports each phase (default silent)."""
    progress = progress or SILENT
    analysis = analyze_run(run_dir, names, verbose=verbose, partial=partial, check=check,
                           progress=progress, **(options or {}))
    out = Path(folder) if folder is not None else Path(run_dir) / "analysis"
    label = str(run_dir)
    with progress.phase(label, f"wrote {out / 'metrics.json'}"):
        write_metrics(analysis.metrics, out / "metrics.json")
    made = {}
    if figures:
        with progress.phase(label, lambda: f"drew {len(made)} figures in {out}"):
            made = draw_figures(analysis, out)
    echo(f"[dm2] {run_dir}: {out / 'metrics.json'}" + (f", {len(made)} figures" if made
                                                        else ""))
    for note in analysis.notes:
        echo(f"[dm2]   note: {note}")
    return analysis.metrics, {k: str(v) for k, v in made.items()}


def analysis_dirs(runs, out=None):
    """{run: the folder of its metrics.json and figures}: ``<run>/analysis/`` without ``out``;
    with it (``dm2 analyze --out``), ``<out>/analysis/`` for one run and
    ``<out>/<name of the run folder>/analysis/`` for several (``-2``, ``-3``, ... added to a
    name that two runs share). Each such folder is one ``dm2 report`` takes: it holds
    ``analysis/metrics.json``."""
    if out is None:
        return {str(r): Path(r) / "analysis" for r in runs}
    out = Path(out)
    if len(runs) == 1:
        return {str(runs[0]): out / "analysis"}
    dirs, used = {}, set()
    for r in runs:
        base = Path(r).resolve().name or "run"
        name, k = base, 1
        while name in used:
            k += 1
            name = f"{base}-{k}"
        used.add(name)
        dirs[str(r)] = out / name / "analysis"
    return dirs


def default_report_dir(runs):
    """One run: the run directory itself (its analysis/ holds the run's own metrics.json);
    several: report/ in their common parent."""
    runs = [Path(r).resolve() for r in runs]
    if len(runs) == 1:
        return runs[0]
    common = Path(os.path.commonpath([str(r) for r in runs]))
    return common / "report"


def analyze_and_report(runs, out=None, names=None, figures=True, verbose=True, options=None,
                       echo=print, command=None, reuse=False, detector=True, partial=False,
                       analysis_out=None, progress=None):
    """``dm2 analyze``: every run, then the report of all of them (``command``: the command
    line, written at the report's top) in ``out`` (default :func:`default_report_dir`). Each
    run's metrics.json and figures go to :func:`analysis_dirs` of ``analysis_out`` (``dm2
    analyze --out``: under it; default ``<run>/analysis/``). With ``reuse``, a run that
    already has its metrics.json there is not analysed again (its metrics and figures are
    used) unless they are of another state of the folder (partial then, whole now). Every
    folder is checked first (:func:`check_runs`): nothing is written when one is refused;
    ``partial`` goes on past problems of the incomplete kind, and the report's first line
    says so. ``progress``: a :class:`Progress` that reports each phase (default silent)."""
    progress = progress or SILENT
    with progress.phase("dm2 analyze", f"checked {len(runs)} run folder(s)"):
        checks = check_runs(runs, names, partial)
    folders = analysis_dirs(runs, analysis_out)
    all_metrics, all_figs = [], {}
    for r in runs:
        check = checks[str(r)]
        folder = folders[str(r)]
        old = None
        if reuse and (folder / "metrics.json").is_file():
            old = json.loads((folder / "metrics.json").read_text())
            if old.get("problems", []) != [str(p) for p in check.problems]:
                old = None                 # analysed in another state of the folder
        if old is not None:
            m = old
            f = {p.stem: str(p) for p in sorted(folder.glob("*.png"))}
            echo(f"[dm2] {r}: {folder / 'metrics.json'} reused"
                 if analysis_out is not None else f"[dm2] {r}: analysis/metrics.json reused")
        else:
            m, f = analyze_one(r, names, figures, verbose, options, echo, partial=partial,
                               check=check, folder=folder, progress=progress)
        all_metrics.append(m)
        all_figs[m["run"]] = f
    out = Path(out) if out else default_report_dir(runs)
    with progress.phase("dm2 analyze", f"the report in {out}"):
        report, mpath = build_report(all_metrics, out, all_figs, command=command,
                                     detector=detector)
    echo(f"[dm2] report: {report}  metrics: {mpath}")
    return report
