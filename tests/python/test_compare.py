"""dm2tools.compare (``dm2 compare A B``): two analyses of one run, metric by metric, within
the tolerance between machines (dm2tools.compare.RTOL), and the verdicts equal."""

import copy
import json

import pytest

from dm2tools import cli
from dm2tools.compare import RTOL, compare, differences, relative_difference

METRICS = {"run": "/x/impact_89", "v": 89.0, "seed": 3,
           "front": {"shock_speed": 3999.97, "t0": -2.15e-12, "fit_frames": 30},
           "stress": {"available": False, "pressure": None},
           "vortices": {"count": [3, 4], "median_v_theta": 39.75},
           "freesurface": {"du_fs": 5.893, "du_p_over_up": 0.0331}}


def test_relative_difference():
    assert relative_difference(1.0, 1.0) == 0.0
    assert relative_difference(float("nan"), float("nan")) == 0.0
    assert relative_difference(2.0, 1.0) == pytest.approx(0.5)
    assert relative_difference(-1.0, 1.0) == pytest.approx(2.0)
    assert relative_difference(1.0, float("nan")) == float("inf")
    assert relative_difference(0.0, 1e-300) == pytest.approx(1.0)


def test_round_off_passes_and_a_change_does_not():
    b = copy.deepcopy(METRICS)
    b["front"]["shock_speed"] *= 1 + 0.5 * RTOL           # round-off: within
    b["front"]["t0"] *= 1 + 1e-14
    assert differences(METRICS, b) == []
    b["front"]["shock_speed"] = METRICS["front"]["shock_speed"] * (1 + 2 * RTOL)
    assert [k for k, _, _ in differences(METRICS, b)] == ["/front/shock_speed"]
    c = copy.deepcopy(METRICS)
    c["vortices"]["count"][1] = 5                           # a count: exactly
    c["stress"]["pressure"] = 0.0                           # None against a number
    del c["freesurface"]["du_fs"]                           # a metric gone
    assert [k for k, _, _ in differences(METRICS, c)] == \
        ["/freesurface/du_fs", "/stress/pressure", "/vortices/count[1]"]
    assert differences(METRICS, {**METRICS, "run": "/y"}, ignore=("/run",)) == []


def test_verdicts_follow_the_metrics():
    """The mean front at 14 ns moved out of the paper's 35-45 um changes the R2 verdict;
    compare names it."""
    from dm2tools.validation import BANDS

    a = copy.deepcopy(METRICS)
    a["front"]["at_time"] = {"mean": 40.6e-6}
    res = compare(a, copy.deepcopy(a))
    assert res["differences"] == [] and res["verdicts_differ"] == []
    assert res["verdicts"] == sum(len(cs) for cs in BANDS.values())
    b = copy.deepcopy(a)
    b["front"]["at_time"]["mean"] = 46e-6
    res = compare(a, b)
    [key] = res["verdicts_differ"]
    assert key.startswith("R2") and [k for k, _, _ in res["differences"]] == \
        ["/front/at_time/mean"]


def test_cli_exit_status(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    (a / "analysis").mkdir(parents=True)
    b.mkdir()
    (a / "analysis" / "metrics.json").write_text(json.dumps(METRICS))
    other = copy.deepcopy(METRICS)
    other["run"] = "/elsewhere/impact_89"
    (b / "metrics.json").write_text(json.dumps(other))
    assert cli.main(["compare", str(a), str(b)]) == 0
    assert "same within the tolerance" in capsys.readouterr().out
    other["freesurface"]["du_fs"] *= 1.001
    (b / "metrics.json").write_text(json.dumps(other))
    assert cli.main(["compare", str(a), str(b / "metrics.json")]) == 1
    out = capsys.readouterr().out
    assert "/freesurface/du_fs" in out and "NOT the same" in out
    assert cli.main(["compare", str(a), str(b), "--rtol", "0.01"]) == 0
    assert cli.main(["compare", str(a), str(tmp_path / "none")]) == 1
    assert "none: no such file or folder" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert cli.main(["compare", str(a), str(tmp_path / "empty")]) == 1
    assert "no metrics.json in it or in its analysis/" in capsys.readouterr().err


def test_a_report_is_compared_by_its_own_verdicts():
    """A report's metrics.json (runs, verdicts): its verdicts as written, its command, date,
    commit and run paths left out."""
    report = {"command": "dm2 analyze a", "generated": "2026-12-21T17:00:00+00:00",
              "git": "abc", "runs": [copy.deepcopy(METRICS)],
              "verdicts": {"R2@89:x": {"status": "within"}}, "mean": 1.0}
    other = copy.deepcopy(report)
    other.update(command="dm2 analyze b", generated="2026-12-22T00:00:00+00:00", git="def")
    other["runs"][0]["run"] = "/elsewhere"
    res = compare(report, other)
    assert res["differences"] == [] and res["verdicts"] == 1 and res["verdicts_differ"] == []
    other["verdicts"]["R2@89:x"]["status"] = "outside"
    assert compare(report, other)["verdicts_differ"] == ["R2@89:x"]
