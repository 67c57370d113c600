"""The validation report (dm2tools.validation, dm2tools.report.build_report): verdicts against
the bands, the findings inserted in the reason column, the command at the top, the detector
check on synthetic fields, and no reference to files outside the project."""

import json

import numpy as np
import pytest

from dm2tools import validation as val
from dm2tools.cli import main as dm2_main
from dm2tools.report import build_report, representative_runs

UM, NS = 1e-6, 1e-9


def check(row, v=None, label=None):
    cs = [c for c in val.BANDS[row] if (v is None or c.v == v)
          and (label is None or c.label == label)]
    assert len(cs) == 1, cs
    return cs[0]


def fake_run(v, seed, tmp=None, **over):
    """A run's metrics as dm2 analyze writes them (only what the report reads)."""
    m = {"run": str((tmp or "/nonexistent") and f"{tmp or '/nonexistent'}/v{v}_s{seed}"),
         "v": float(v), "seed": seed, "n_elements": 12000, "n_grains": 100,
         "specimen_width": 96e-6, "specimen_length": 140e-6, "notes": [],
         "front": {"at_time": {"mean": 40e-6, "p05": 36e-6, "p95": 44e-6, "std": 2e-6},
                   "shock_speed": 4100.0, "t0_start": 0.1e-9},
         "stress": {"pressure": 8.2e9, "stress_yy": 9e9, "pressure_jump": 9.6e9},
         "freesurface": {"du_fs": 14.0 if v < 120 else 40.0, "n_grains": 8,
                         "du_p_over_up": 0.08, "t_max_dispersion": 30e-9,
                         "t_median": 35e-9, "source": "fs_grains.txt"},
         "reynolds": {"re": 0.03 if v < 120 else 0.8},
         "vortices": {"median_diameter": 9e-6 if v < 120 else 3e-6, "time_of_interest": 14e-9,
                      "largest3_diameter": 9e-6 if v < 120 else 3e-6,
                      "snapshot": [{"time": 14e-9, "x": 1e-5, "height": 2e-5,
                                    "diameter": 12e-6, "v_theta": 45.0, "shear_rate": 7e6,
                                    "location": "triple point", "sign": 1, "track": 1}]},
         "distributions": {"relaxation_time": 11e-9, "relaxation_length": 45e-6,
                           "grains": {"B": {"std": 3.0}, "C": {"std": 4.0}}},
         "ejecta": {"n_ejecta_final": 0 if v < 120 else 12},
         "breaks": {"compression_cracks": {
             "n_breaks": 4, "n_cracks": 0, "crack_lengths": [], "n_isolated": 4,
             "n_small_clusters": 0, "n_in_cracks": 0, "link": 1.5e-6, "min_extent": 3e-6,
             "orientation": {"angle_bins": [0, 30, 60, 90], "counts": [0, 1, 3],
                             "fractions": [0, 0.25, 0.75],
                             "tension_fraction_by_bin": [None, 1.0, 1.0], "n_oriented": 4,
                             "kinds": {"tension": 4, "shear": 0}},
             "cause": "links at 60–90° to the wave"}}}
    for path, value in over.items():
        cur = m
        keys = path.split("__")
        for k in keys[:-1]:
            cur = cur.setdefault(k, {})
        cur[keys[-1]] = value
    return m


# ---------------------------------------------------------------------------------------------
# verdicts


def test_verdict_outside_with_the_deviation_from_the_band():
    vd = val.evaluate(check("R2", label="mean front at 14 ns"), [27e-6])
    assert vd["status"] == "outside"
    assert vd["text"] == "outside: 27 µm vs 35–45 µm (−23 %)"
    vd = val.evaluate(check("R2", label="mean front at 14 ns"), [(1, 50e-6), (2, 52e-6)])
    assert vd["status"] == "outside" and "(+13 %)" in vd["text"] and "(0/2 seeds)" in vd["text"]


def test_verdict_within_counts_the_seeds_inside():
    vd = val.evaluate(check("R2", label="mean front at 14 ns"), [(1, 40e-6), (2, 44e-6), (3, 47e-6)])
    assert vd["status"] == "within" and vd["text"] == "within band (2/3 seeds)"
    assert vd["mean"] == pytest.approx(131e-6 / 3)
    assert vd["std"] == pytest.approx(np.std([40e-6, 44e-6, 47e-6], ddof=1))
    assert vd["n"] == 3 and vd["n_inside"] == 2
    # the band's edges are inside
    assert val.evaluate(check("R5"), [10.0])["status"] == "within"
    assert val.evaluate(check("R5"), [18.0])["status"] == "within"
    assert val.evaluate(check("R5"), [18.5])["status"] == "outside"


def test_verdict_of_counts_and_open_bands():
    r12 = check("R12")
    assert val.evaluate(r12, [0, 0, 0])["status"] == "within"
    vd = val.evaluate(r12, [0, 2])
    assert vd["status"] == "outside" and vd["text"].startswith("outside: 1 vs 0")
    r11 = check("R11", 250)
    assert val.evaluate(r11, [5, 0])["status"] == "within"          # mean 2.5 > 0
    assert val.evaluate(r11, [0, 0])["status"] == "outside"
    assert val.evaluate(check("R4", 250), [3e-6])["text"].startswith("within")


def test_verdict_length_dependent_and_none_found():
    vd = val.evaluate(check("R8", 89), [30e-9, 32e-9])
    assert vd["status"] == "length-dependent"
    assert vd["ratio"] == pytest.approx(31 / 40.8)
    assert "ratio 0.76" in vd["text"]
    vd = val.evaluate(check("R10"), [(1, None), (2, None)])
    assert vd["status"] == "none found" and vd["mean"] is None
    assert val.evaluate(check("R10"), [])["status"] == "no data"
    vd = val.evaluate(check("R10"), [(1, 11e-9), (2, None)])
    assert vd["status"] == "within" and "none in 1 of 2 runs" in vd["text"]


def test_ratio_check_pairs_the_seeds():
    groups = {89: [fake_run(89, 1), fake_run(89, 2, vortices__largest3_diameter=6e-6)],
              250: [fake_run(250, 1), fake_run(250, 2)]}
    c = check("R4", 89)
    vals = val.check_values(c, groups)
    assert vals == [(1, pytest.approx(3.0)), (2, pytest.approx(2.0))]
    assert val.evaluate(c, vals)["status"] == "within"


def test_every_row_and_velocity_of_the_paper_is_in_the_table():
    rows, verdicts = val.table({})
    got = [(r["id"], r["v"]) for r in rows]
    assert got == [("R1", 250), ("R2", 89), ("R3", 89), ("R4", 250), ("R5", 89), ("R6", 250),
                   ("R7", 89), ("R7", 175), ("R7", 250), ("R8", 89), ("R8", 250), ("R9", 89),
                   ("R9", 250), ("R10", 89), ("R11", 250), ("R11", 89), ("R12", 89)]
    assert all(r["reason"] == "—" for r in rows)
    assert all(vd["status"] == "no data" for vd in verdicts.values())


def test_representative_run_is_the_median_seed():
    runs = [fake_run(89, s, freesurface__du_fs=x) for s, x in ((1, 10.0), (2, 20.0), (3, 13.0))]
    m, why = representative_runs({89: runs})[89]
    assert m["seed"] == 3 and "median" in why


# ---------------------------------------------------------------------------------------------
# the report


@pytest.fixture
def runs():
    return [fake_run(v, s) for v in (89, 175, 250) for s in (11, 12)]


def table_line(text, rid, v):
    return next(line for line in text.splitlines() if line.startswith(f"| {rid} |")
                and f", {v} m/s:" in line)


def test_findings_are_inserted(tmp_path, runs):
    out = tmp_path / "validation"
    out.mkdir()
    (out / "findings.json").write_text(json.dumps({
        "R2": "front slowed by the porosity (measured by X)", "R7@250": "see issue 12"}))
    report, mpath = build_report(runs, out, detector=False)
    text = report.read_text()
    assert table_line(text, "R2", 89).endswith("| front slowed by the porosity (measured by X) |")
    assert table_line(text, "R7", 250).endswith("| see issue 12 |")
    assert table_line(text, "R7", 89).endswith("| — |")
    assert "`findings.json`" in text
    m = json.loads(mpath.read_text())
    assert m["findings_file"] == "findings.json"
    assert next(r for r in m["table"] if r["id"] == "R2")["reason"].startswith("front slowed")


def test_findings_md_and_no_findings(tmp_path, runs):
    out = tmp_path / "a"
    out.mkdir()
    (out / "findings.md").write_text("# Findings\n\n## R5\nThe grains are too small\nhere.\n\n"
                                     "## R9@250 — viscosity\nη of the run.\n")
    text = build_report(runs, out, detector=False)[0].read_text()
    assert table_line(text, "R5", 89).endswith("| The grains are too small here. |")
    assert table_line(text, "R9", 250).endswith("| viscosity η of the run. |")
    assert table_line(text, "R9", 89).endswith("| — |")
    text = build_report(runs, tmp_path / "b", detector=False)[0].read_text()
    assert all(line.endswith("| — |") for line in text.splitlines()
               if line.startswith("| R") and ", " in line and " m/s:" in line)


def test_verdicts_in_the_table(tmp_path, runs):
    text = build_report(runs, tmp_path, detector=False)[0].read_text()
    assert "mean front at 14 ns: within band (2/2 seeds); front leaves the wall at: within " \
        "band (2/2 seeds) |" in table_line(text, "R2", 89)
    r5 = table_line(text, "R5", 89)
    assert "14 m/s (n = 2)" in r5
    assert "length-dependent" in table_line(text, "R8", 250)
    assert "outside: 40 m/s" not in table_line(text, "R6", 250)          # 40 is within 31-58
    assert "dm2tools.validation.BANDS" in text


def test_command_at_the_top_and_no_outside_references(tmp_path, runs):
    folders = []
    for k, m in enumerate(runs[:2]):
        d = tmp_path / f"run{k}"
        (d / "analysis").mkdir(parents=True)
        m = dict(m, run=str(d))
        (d / "analysis" / "metrics.json").write_text(json.dumps(m))
        folders.append(str(d))
    out = tmp_path / "docs" / "validation"
    assert dm2_main(["report", *folders, "--out", str(out), "--no-detector-check"]) == 0
    lines = (out / "report.md").read_text().splitlines()
    assert lines[0] == "# DM2 validation report"
    assert lines[2].startswith(f"Generated by `dm2 report {folders[0]} {folders[1]} --out "
                               f"{out} --no-detector-check`")
    for name in ("report.md", "metrics.json"):
        text = (out / name).read_text()
        # no path outside the repository (spelled in pieces, so that this file names none)
        for outside in ("/".join(["..", "shared"]), "/".join(["", "work", "shared"]),
                        "VALIDATION" + ".md"):
            assert outside not in text
    assert json.loads((out / "metrics.json").read_text())["command"].startswith("dm2 report ")


def test_detector_check_on_synthetic_fields(tmp_path):
    """The report's check of the vortex detector: the known vortices found with their
    diameters, no false detection on pure noise, a figure."""
    runs = [fake_run(89, 1)]
    report, mpath = build_report(runs, tmp_path, detector=True)
    m = json.loads(mpath.read_text())
    (ch,) = m["detector_check"]
    assert ch["v"] == 89 and ch["noise"] == pytest.approx(3.5)     # median of 3 and 4 m/s
    assert ch["n_true"] == 24 and ch["found"] >= 21 and ch["false"] == 0
    assert ch["median_abs_diameter_error"] < 0.05
    assert ch["pure_noise"]["1x"]["false_detections"] == 0
    big = [t for t in ch["vortices"] if t["diameter"] >= 6e-6]
    assert all(t["n_found"] == 3 for t in big)
    for t in big:
        assert t["mean_found_diameter"] == pytest.approx(t["diameter"], rel=0.1)
    assert (tmp_path / "figures" / "vortex_detector_check.png").stat().st_size > 10000
    assert (tmp_path / "figures" / "summary.png").stat().st_size > 10000
    text = report.read_text()
    assert "threshold" in text and "| 89 | 3.5 | 4.45 |" in text
