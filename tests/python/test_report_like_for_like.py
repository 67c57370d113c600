"""The report's R1, R5-R9 and R12 made like for like with the paper, and its independent anchors
(dm2tools.validation, dm2tools.report; lammps-pkg-dm2/doc/model.md §8): the verdicts read the
new headline metrics, the sections say what they are, and the anchors' numbers are the
anchors module's."""

import json

import pytest

from dm2tools import validation as val
from dm2tools.anchors import lattice_sound_speeds, porous_hugoniot
from dm2tools.report import build_report
from test_validation_report import fake_run, table_line as line_of


def like_for_like(v, seed, **over):
    """A run's metrics with the R1, R5-R9 and R12 metrics of this change (and ``over``)."""
    base = {
        "stress__stress_yy_steady": 8.4e9, "stress__pressure_steady": 7.1e9,
        "stress__stress_momentum_jump": 8.6e9, "stress__density_unloaded": 0.951,
        "stress__shock_speed": 3600.0, "stress__porous_hugoniot_pressure": 6.2e9,
        "freesurface__n_median": 6, "freesurface__du_fs_se": 14.0 / 10 ** 0.5,
        "freesurface__du_fs_rse": 1 / 10 ** 0.5, "freesurface__du_fs_se_bootstrap": 3.5,
        "freesurface__du_p_over_up_se": 0.5 * 14.0 / 10 ** 0.5 / v,
        "reynolds__re_se": 0.03 / 10 ** 0.5,
        # two cracks of >= 3 um, as many as chance gives; none above the floor
        "breaks__compression_cracks__n_cracks": 2,
        "breaks__compression_cracks__n_cracks_above_floor": 0,
        "breaks__compression_cracks__floor_length": 4.2e-6,
        "breaks__compression_cracks__chance": {"draws": 20, "random_mean": 2.1,
                                               "random_std": 1.3, "excess": -0.1,
                                               "floor_length": 4.2e-6,
                                               "random_mean_at_floor": 0.85,
                                               "n_cracks_above_floor": 0}}
    base.update(over)
    return fake_run(v, seed, **base)


@pytest.fixture
def runs():
    return [like_for_like(v, s) for v in (89, 175, 250) for s in (11, 12)]


def test_the_verdicts_read_the_new_headlines():
    """R1 judges −σyy of the steady state (8.4 GPa: within 7-9 GPa, while the former p of 8.2
    would be too); R12 judges the cracks above the chance floor: two cracks of >= 3 um that
    chance also gives are within the paper's 0, one above the floor is not.

    Slips this catches (tried): R1's check left on stress.pressure (a run with the former p at
    9.5 GPa and the steady −σyy at 8.4 is then outside); R12's left on n_cracks (the two
    chance cracks then make it outside)."""
    groups = val.by_velocity([like_for_like(250, 1, stress__pressure=9.5e9),
                              like_for_like(89, 1)])
    verdicts = val.evaluate_all(groups)
    r1 = verdicts["R1@250:−σyy of the steady state"]
    assert r1["status"] == "within" and r1["mean"] == pytest.approx(8.4e9)
    r12 = verdicts["R12@89:interior cracks above the chance floor"]
    assert r12["status"] == "within"
    above = val.evaluate_all(val.by_velocity([like_for_like(
        89, 1, breaks__compression_cracks__n_cracks_above_floor=1)]))
    assert above["R12@89:interior cracks above the chance floor"]["status"] == "outside"


def test_the_report_says_what_the_rows_are(tmp_path, runs):
    """The main table's R1 row names −σyy of the steady state and carries p, ρ00 U_s v and the
    porous Hugoniot beside it; R5, R7 and R9 carry the sampling error per run; the section
    'R5–R9: one measurement' says that they restate one measurement; R12's chance floor
    table gives the random mean, L* and the real cracks above it."""
    report, mpath = build_report(runs, tmp_path, detector=False)
    text = report.read_text()
    r1 = line_of(text, "R1", 250)
    assert "−σyy" in r1 and "0.97 v" in r1 and "8.4 GPa (n = 2)" in r1
    assert "momentum jump ρ00 U_s v 8.6 GPa" in r1 and "porous Hugoniot at ρ00 6.2 GPa" in r1
    assert "sampling error per run 4.4 m/s" in line_of(text, "R5", 89)
    assert "sampling error per run" in line_of(text, "R7", 89)
    assert "sampling error per run" in line_of(text, "R9", 250)
    assert "R5, R6, R7 and R9 restate this one measurement" in line_of(text, "R5", 89)
    section = text[text.index("## R5–R9: one measurement"):]
    assert "**R5, R6, R7 and R9 are one measurement restated, not independent agreements.**" \
        in section
    assert "| 89 | 2 | 6 | 14 | 4.4 | 0.32 | 3.5 |" in section
    floor = text[text.index("The chance floor"):text.index("## R5–R9")]
    assert "| 89 | 2 | 2 | 2.1 | 1.3 | -0.1 | 4.2 | 0.85 | 0 |" in floor
    assert json.loads(mpath.read_text())["cracks"]["89"]["n_cracks_above_floor"]["mean"] == 0


def test_the_anchors_section(tmp_path, runs):
    """'Independent anchors': the command that gives them at the runs' measured density (the
    mean 0.951 of the runs), the porous Hugoniot's P and U_s at 89, 175, 250 m/s as
    dm2tools.anchors computes them at that density, and the lattice's c_L; the report's
    metrics.json carries them.

    Slip this catches (tried): the anchors taken at the paper's 0.95 in place of the runs'
    measured density."""
    report, mpath = build_report(runs, tmp_path, detector=False)
    text = report.read_text()
    sec = text[text.index("## Independent anchors"):text.index("## Details")]
    assert "`dm2 anchors --density 0.951`" in sec
    for v in (89, 175, 250):
        st = porous_hugoniot(float(v), 0.951)
        assert f"| {v} | {st.us:.4g} | {st.pressure * 1e-9:.3g} |" in sec
    assert f"c_L = d √(9k/(8M)) = {lattice_sound_speeds().c_l:.4g} m/s" in sec
    a = json.loads(mpath.read_text())["anchors"]
    assert a["density_fraction"] == pytest.approx(0.951)
    assert a["by_velocity"]["250"]["porous_pressure"] == pytest.approx(
        porous_hugoniot(250.0, 0.951).pressure)
