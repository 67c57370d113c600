"""The analyses are declared once (dm2tools.catalog.REGISTRY): the declarations against the
validation bands, and a new analysis that is one module plus its declaration, picked up by
the pipeline, the dm2 command, the figures and the report with no other edit."""

import json

import numpy as np
import pytest

from dm2tools import cli, validation
from dm2tools.analysis.base import Dm2Analysis
from dm2tools.catalog import REGISTRY
from dm2tools.pipeline import analyze_run
from dm2tools.registry import AnalysisSpec, CliOption, Figure, ReportRow
from dm2tools.report import build_report, table_rows
from dm2tools.synthetic import demo_run
from dm2tools.tabulate import Cell


def test_every_result_row_is_declared_once():
    owners = {}
    for spec in REGISTRY.specs():
        for rid in spec.rows:
            assert rid not in owners, f"{rid}: {owners.get(rid)} and {spec.name}"
            owners[rid] = spec.name
        assert {r.id for r in spec.report_rows} <= set(spec.rows), spec.name
    assert set(owners) == set(validation.BANDS)
    assert [r.id for r in REGISTRY.report_rows()] == [f"R{k}" for k in range(1, 13)]
    # each check's metric is in a section its row's analysis fills
    for rid, checks in validation.BANDS.items():
        for c in checks:
            assert c.metric.split(".")[0] == owners[rid], c.key


def test_uses_come_first_and_are_declared():
    seen = set()
    for spec in REGISTRY.specs():
        assert set(spec.uses) <= seen, spec.name
        seen.add(spec.name)
    with pytest.raises(ValueError, match="not declared before"):
        with REGISTRY.added(AnalysisSpec("later", "", None, lambda ctx: None,
                                         uses=("nothing",))):
            pass


# ---------------------------------------------------------------------------------------------
# a new analysis: this module and its declaration, nothing else


class MeanSurfaceHeight(Dm2Analysis):
    """Toy analysis: the mean height of the specimen's top elements per frame, times ``scale``."""

    def __init__(self, atoms, params, reference=None, scale=1.0, **kwargs):
        super().__init__(atoms, params, reference, **kwargs)
        self.scale = scale

    def _prepare(self):
        super()._prepare()
        self._height = np.full(self.n_frames, np.nan)

    def _single_frame(self):
        self._record_time()
        ref = self.reference
        self._height[self.frame_index] = self.scale * (
            self.frame().pos[ref.surface, 1].mean() - ref.y_impact)

    def _conclude(self):
        self.results.time = self._time
        self.results.height = self._height

    def summary(self):
        return {"final_height": float(self.results.height[-1]),
                "frames": int(self.n_frames)}


def toy_figure(analysis, folder):
    import matplotlib.pyplot as plt

    r = analysis.analyses["toyheight"].results
    fig, ax = plt.subplots()
    ax.plot(r.time, r.height)
    path = folder / "toyheight.png"
    fig.savefig(path)
    plt.close(fig)
    return path


TOY = AnalysisSpec(
    name="toyheight",
    help="the mean height of the free surface (a test's toy)",
    make=lambda ctx, **kw: MeanSurfaceHeight(ctx.run.frames, ctx.run.params,
                                             ctx.run.reference, **kw),
    metrics=lambda ctx: ({"toyheight": ctx.analysis("toyheight").summary()}
                         if ctx.analysis("toyheight") is not None else None),
    rows=("R99",),
    report_rows=(ReportRow(
        id="R99", figure="the toy's surface height, 89 m/s", paper="—", experiment="—",
        how="mean y of the surface elements above the impact end",
        project=lambda groups: Cell(groups, 89).q("toyheight.final_height", 1e6, 3, "µm"),
        extra=lambda groups: {89: "toy"}),),
    summary_items=(("toy height (µm)", "toyheight.final_height", 1e6, 3),),
    options=(CliOption("--toy-scale", dict(type=float, default=None, help="scale"), "scale"),),
    figures=(Figure("toyheight", toy_figure),),
    uses=("front",),
)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("registry") / "demo"
    demo_run(path, nx=24, ny=24, n_grains=12, t_end=20e-9)
    return path


def test_a_new_analysis_is_one_module_and_its_declaration(run, tmp_path, capsys):
    with REGISTRY.added(TOY):
        # the pipeline runs it and its metrics section is there
        a = analyze_run(run, ["front", "toyheight"], toyheight={"scale": 2.0})
        m = a.metrics
        assert m["toyheight"]["frames"] == len(a.analyses["front"].results.time)
        b = analyze_run(run, ["toyheight"])
        assert m["toyheight"]["final_height"] == pytest.approx(
            2 * b.metrics["toyheight"]["final_height"], rel=1e-12)
        # the command line: its subcommand with its option, --only, its figure
        assert cli.main(["toyheight", str(run), "--quiet", "--toy-scale", "2"]) == 0
        out = capsys.readouterr().out
        summary = json.loads(out[out.index("{"): out.rindex("}") + 1])
        assert summary["toyheight"] == m["toyheight"]
        assert (run / "analysis" / "toyheight.png").is_file()
        assert (run / "analysis" / "toyheight.json").is_file()
        assert cli.main(["analyze", str(run), "--quiet", "--only", "front,toyheight",
                         "--toy-scale", "2", "--out", str(tmp_path / "rep")]) == 0
        # with --out, the run's metrics.json (and figures) go under it
        metrics = json.loads((tmp_path / "rep" / "analysis" / "metrics.json").read_text())
        assert metrics["toyheight"] == m["toyheight"]
        # the report: its row in the details, its summary item
        groups = validation.by_velocity([metrics])
        rows = {r["id"]: r for r in table_rows(groups)}
        assert "µm" in rows["R99"]["project"]
        report, mpath = build_report([metrics], tmp_path / "rep2", detector=False)
        text = report.read_text()
        assert "| R99 |" in text and "toy height (µm)" in text
        agg = json.loads(mpath.read_text())
        assert agg["by_velocity"]["89"]["toy height (µm)"]["n"] == 1
    assert "toyheight" not in REGISTRY.frame_analyses()
    with pytest.raises(SystemExit):
        cli.build_parser().parse_args(["toyheight", str(run)])
