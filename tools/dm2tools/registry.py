"""The declaration of an analysis, and the registry the pipeline, the command line, the figures
and the report iterate over.

An analysis is declared once, as an :class:`AnalysisSpec`: its name, what makes it, the
sections of metrics.json it fills, the result rows (R1-R12) those sections feed and the rows'
text in the report, its command-line options, its figures and the analyses whose results it
uses. :mod:`dm2tools.catalog` holds the declarations of the package's analyses; a new
analysis is a new module plus one ``REGISTRY.register(AnalysisSpec(...))`` there.

This module imports nothing of dm2tools: every other module may import it.
"""

from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable, Optional


@dataclass(frozen=True)
class CliOption:
    """A command-line option and the keyword argument(s) of the analyses it sets.

    ``flag`` (e.g. ``"--time"``) and ``argparse`` (the keyword arguments of
    ``ArgumentParser.add_argument``) make the option; ``keyword`` is the analysis's keyword it
    sets, to ``convert(value)``. Several analyses may declare the same flag (the same
    ``argparse`` keywords): the command line has it once and it sets each one's keyword.
    """

    flag: str
    argparse: dict
    keyword: str
    convert: Callable = None

    @property
    def dest(self):
        return self.flag.lstrip("-").replace("-", "_")

    def value(self, raw):
        return self.convert(raw) if self.convert is not None else raw


@dataclass(frozen=True)
class Figure:
    """A figure of one run: ``draw(analysis, folder)`` writes ``<folder>/<name>.png`` and returns
    its path; ``ready(analysis)`` says whether what it draws was computed (default: the
    declaring analysis was run)."""

    name: str
    draw: Callable
    ready: Callable = None


@dataclass(frozen=True)
class ReportRow:
    """The report's text of result ``id`` (R1-R12): its row of the section 'Details per result
    and the definitions in full' (``figure``, ``paper``, ``experiment``, ``how`` and
    ``project(groups)``, this project's numbers) and ``extra(groups)``, {velocity: the context
    appended to the main table's 'this project' cell}. ``groups``: the runs' metrics by
    velocity, {v: [metrics, ...]}; :class:`dm2tools.tabulate.Cell` formats them."""

    id: str
    figure: str
    paper: str
    experiment: str
    how: str
    project: Callable
    extra: Callable = None

    @property
    def number(self):
        return int(self.id.lstrip("R"))


@dataclass
class RunContext:
    """What the analyses of one run share after the pass over its frames: the run
    (:class:`dm2tools.rundir.RunDir`), the analysis objects that were run (by name), the
    run's broken links (``breaks``, None without breaks.dump), the free-surface dispersion
    (``surface``, set by the free-surface declaration), the metrics sections made so far and
    the notes for metrics.json."""

    run: object
    analyses: dict
    breaks: object = None
    surface: object = None
    metrics: dict = field(default_factory=dict)
    notes: list = field(default_factory=list)

    def analysis(self, name):
        """The analysis object ``name`` if it was run, else None."""
        return self.analyses.get(name)


@dataclass(frozen=True)
class AnalysisSpec:
    """The declaration of one analysis.

    name
        its name: the key of its metrics section, its ``dm2`` subcommand, its ``--only`` name.
    help
        one line for ``dm2 --help``.
    make
        ``make(run, breaks, **options)``: the analysis object (a
        :class:`dm2tools.analysis.base.Dm2Analysis`) over the run's frames in memory, not yet
        run. None for a result computed from the run's files and the other analyses' results
        only (no pass over the frames, no subcommand; e.g. the Reynolds number).
    metrics
        ``metrics(ctx)`` with a :class:`RunContext`: {section: dict} for metrics.json, or None
        when there is nothing (the analysis was not run and no file gives it). Called for
        every declared analysis, in :meth:`Registry.specs` order.
    conclude
        ``conclude(ctx)``, optional: run after the pass and before any ``metrics``, to set
        what other analyses use (e.g. ``ctx.surface``).
    rows
        the result rows (ids of :data:`dm2tools.validation.BANDS`) its sections feed.
    report_rows
        :class:`ReportRow` per row and velocity: the report's text of those rows.
    summary_items
        (label, metric path, scale, digits) of the report's per-velocity table.
    options
        :class:`CliOption` of its keyword arguments.
    figures
        :class:`Figure` of one run.
    uses
        the analyses whose results (objects or metrics sections) it uses when they were run;
        they come before it. They are not run for it: ``--only stress`` runs the stress
        without the front, with the jump conditions' U_s.
    """

    name: str
    help: str
    make: Optional[Callable]
    metrics: Callable
    conclude: Callable = None
    rows: tuple = ()
    report_rows: tuple = ()
    summary_items: tuple = ()
    options: tuple = ()
    figures: tuple = ()
    uses: tuple = ()

    @property
    def runs_over_frames(self):
        return self.make is not None


class Registry:
    """The declared analyses, in an order where every analysis comes after those it uses."""

    def __init__(self):
        self._specs = {}

    def register(self, spec):
        if spec.name in self._specs:
            raise ValueError(f"an analysis named {spec.name!r} is declared already")
        unknown = [u for u in spec.uses if u not in self._specs]
        if unknown:
            raise ValueError(f"{spec.name!r} uses {unknown}, not declared before it "
                             f"(declared: {', '.join(self._specs)})")
        self._specs[spec.name] = spec
        return spec

    def unregister(self, name):
        del self._specs[name]

    @contextmanager
    def added(self, spec):
        """``spec`` registered for the ``with`` block only (for tests)."""
        self.register(spec)
        try:
            yield spec
        finally:
            self.unregister(spec.name)

    def specs(self):
        """Every declaration, each after those it uses (declaration order)."""
        return list(self._specs.values())

    def get(self, name):
        try:
            return self._specs[name]
        except KeyError:
            raise ValueError(f"unknown analysis {name!r}; known: "
                             f"{', '.join(self.frame_analyses())}") from None

    def frame_analyses(self):
        """The names of the analyses that run over the frames (the ``dm2`` subcommands and
        ``--only`` names), in order."""
        return [s.name for s in self._specs.values() if s.runs_over_frames]

    def derived(self):
        """The declarations computed from the files and the other results only."""
        return [s for s in self._specs.values() if not s.runs_over_frames]

    def options(self, names=None):
        """{flag: CliOption} of the analyses ``names`` (default all), each flag once; a flag
        declared twice with different argparse keywords is an error."""
        out = {}
        for spec in self._specs.values():
            if names is not None and spec.name not in names:
                continue
            for opt in spec.options:
                seen = out.get(opt.flag)
                if seen is not None and seen.argparse != opt.argparse:
                    raise ValueError(f"{opt.flag} is declared with different arguments by "
                                     f"two analyses")
                out.setdefault(opt.flag, opt)
        return out

    def keyword_options(self, values, names=None):
        """{analysis: {keyword: value}} from the command line's option values (``values``:
        {dest: value}, None when not given)."""
        out = {}
        for spec in self._specs.values():
            if names is not None and spec.name not in names:
                continue
            for opt in spec.options:
                raw = values.get(opt.dest)
                if raw is not None:
                    out.setdefault(spec.name, {})[opt.keyword] = opt.value(raw)
        return out

    def figures(self):
        """(spec, Figure) of every declared figure, in order."""
        return [(s, f) for s in self._specs.values() for f in s.figures]

    def report_rows(self):
        """Every :class:`ReportRow`, by result number (R1, R2, ...)."""
        rows = [r for s in self._specs.values() for r in s.report_rows]
        return sorted(rows, key=lambda r: r.number)

    def summary_items(self):
        return [item for s in self._specs.values() for item in s.summary_items]
