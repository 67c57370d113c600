"""The dm2 command end to end: on a real small LAMMPS run, on a synthetic run with known
answers, the report over several runs, the campaign (dry run and a real one with the tiny
deck), and the error messages for missing files."""

import json
import shutil
import subprocess

import pytest

from dm2tools.synthetic import TINY_DECK, demo_run
from test_analysis_lammps import run_tiny

SUBCOMMANDS = ("analyze", "report", "campaign", "front", "stress", "freesurface", "vortices",
               "distributions", "ejecta")


@pytest.fixture(scope="module")
def dm2(dm2_env):
    exe = shutil.which("dm2", path=dm2_env["PATH"])
    if exe is None:
        pytest.fail("no dm2 on PATH after sourcing env.sh: tools/setup installs the tools/ "
                    "package (pip install --no-build-isolation --no-deps -e tools)")

    def run(*args, cwd=None, check=True):
        proc = subprocess.run([exe, *map(str, args)], env=dm2_env, cwd=cwd,
                              capture_output=True, text=True, timeout=600)
        if check:
            assert proc.returncode == 0, f"dm2 {' '.join(map(str, args))}:\n{proc.stdout}\n" \
                                         f"{proc.stderr[-3000:]}"
        return proc
    return run


@pytest.fixture(scope="module")
def demo(tmp_path_factory, dm2):
    """The synthetic demo run, analysed by `dm2 analyze --no-figures`."""
    path = tmp_path_factory.mktemp("cli") / "demo_a"
    truth = demo_run(path, sigma_fs=6.0, seed=3)
    dm2("analyze", path, "--quiet", "--no-figures")
    return path, truth


def test_help_lists_every_subcommand(dm2):
    out = dm2("--help").stdout
    for name in SUBCOMMANDS + ("calibrate",):
        assert name in out
    for name in SUBCOMMANDS:
        assert dm2(name, "--help").stdout.startswith("usage: dm2 " + name)


def test_analyze_a_real_run(dm2, dm2_env, lmp, tmp_path):
    run = run_tiny(lmp, dm2_env, tmp_path / "impact_89")
    dm2("analyze", run, "--quiet")
    out = run / "analysis"
    m = json.loads((out / "metrics.json").read_text())
    assert m["v"] == 89.0 and m["n_elements"] == 980
    assert m["front"]["shock_speed"] == pytest.approx(4000, rel=0.05)
    assert m["stress"]["available"] and m["stress"]["stress_yy"] > 2e9
    assert m["freesurface"]["source"] == "fs_grains.txt"
    assert m["breaks"]["total"] > 0
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == sorted(["velocity_field.png", "vortex_zoom.png", "free_surface_history.png",
                           "free_surface_deviation.png", "distributions.png", "ejecta.png",
                           "front_xt.png", "stress_history.png"])
    for p in pngs:
        data = (out / p).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 3000, p
    # the report of one run is in the run directory, beside its analysis/
    report = (run / "report.md").read_text()
    assert json.loads((run / "metrics.json").read_text())["runs"][0]["v"] == 89.0
    for rid in [f"R{k}" for k in range(1, 13)]:
        assert f"| {rid} |" in report
    assert "| paper | experiment | this project | how it was computed |" in report


def test_analyze_known_answers(dm2, demo):
    path, truth = demo
    m = json.loads((path / "analysis" / "metrics.json").read_text())
    assert m["front"]["shock_speed"] == pytest.approx(truth["shock_speed"], rel=0.01)
    assert m["freesurface"]["du_fs"] == pytest.approx(truth["du_fs"], rel=0.01)
    assert m["freesurface"]["t_median"] == pytest.approx(truth["t_median"], abs=0.05e-9)
    assert m["ejecta"]["n_ejecta_final"] == len(truth["ejected_ids"])
    assert m["ejecta"]["ratio"] == pytest.approx(1.3, rel=1e-3)
    assert m["vortices"]["n_tracks"] == 2
    lifetimes = sorted([t[6] - t[5] + truth["frame_interval"] for t in truth["vortices"]])
    assert m["vortices"]["max_lifetime"] == pytest.approx(lifetimes[-1], rel=1e-6)
    assert m["reynolds"]["re"] == pytest.approx(9129.5 * 12e-6 * truth["du_fs"] / 2 / 25.9,
                                                rel=0.01)


def test_report_over_two_seeds(dm2, demo, tmp_path):
    path_a, truth_a = demo
    path_b = tmp_path / "demo_b"
    truth_b = demo_run(path_b, sigma_fs=9.0, seed=4)
    dm2("analyze", path_b, "--quiet", "--no-figures", "--only", "front,freesurface")
    dm2("report", path_a, path_b, "--out", tmp_path / "report")
    agg = json.loads((tmp_path / "report" / "metrics.json").read_text())
    du = agg["by_velocity"]["89"]["Δu_FS (m/s)"]
    assert du["n"] == 2
    assert du["mean"] == pytest.approx((truth_a["du_fs"] + truth_b["du_fs"]) / 2, rel=0.01)
    assert du["std"] == pytest.approx(abs(truth_a["du_fs"] - truth_b["du_fs"]) / 2 ** 0.5,
                                      rel=0.02)
    text = (tmp_path / "report" / "report.md").read_text()
    r5 = next(line for line in text.splitlines() if line.startswith("| R5 |"))
    assert "±" in r5 and "(2 runs)" in r5


def test_single_analysis_subcommand(dm2, demo):
    path, truth = demo
    out = dm2("freesurface", path, "--quiet").stdout
    summary = json.loads(out[: out.rindex("}") + 1])
    assert summary["freesurface"]["du_fs"] == pytest.approx(truth["du_fs"], rel=0.01)
    assert (path / "analysis" / "free_surface_history.png").is_file()
    assert (path / "analysis" / "freesurface.json").is_file()


def test_campaign_dry_run(dm2, tmp_path):
    out = dm2("campaign", "--seeds", 2, "--velocities", 89, 250, "--np", 2, "--dry-run",
              "--out", tmp_path / "camp").stdout
    lines = [line for line in out.splitlines() if "lmp" in line]
    assert len(lines) == 4
    for v in (89, 250):
        for seed in (1, 2):
            line = next(x for x in lines if f"v{v}_s{seed}" in x)
            assert "mpirun -np 2 lmp" in line and "-in impact.in" in line
            assert f"-var v {v} " in line and f"-var seed {seed} " in line
            assert f"-var out {tmp_path / 'camp' / f'v{v}_s{seed}'}" in line
            assert "/inputs &&" in line                  # run from inputs/
    assert not (tmp_path / "camp").exists()


def test_campaign_with_the_tiny_deck(dm2, tmp_path):
    deck = tmp_path / "tiny.in"
    deck.write_text(TINY_DECK.replace("variable steps index 2000",
                                      "variable steps index 1500"))
    camp = tmp_path / "camp"
    dm2("campaign", "--seeds", 2, "--velocities", 89, "--np", 2, "--deck", deck, "--out", camp,
        "--quiet")
    for seed in (1, 2):
        run = json.loads((camp / f"v89_s{seed}" / "run.json").read_text())
        assert run["seed"] == seed and run["v"] == 89
        assert (camp / f"v89_s{seed}" / "analysis" / "metrics.json").is_file()
    text = (camp / "report" / "report.md").read_text()
    assert "89 m/s × 2" in text
    r2 = next(line for line in text.splitlines() if line.startswith("| R2 |"))
    assert "(2 runs)" in r2
    # a second campaign skips the complete runs
    out = dm2("campaign", "--seeds", 2, "--velocities", 89, "--deck", deck, "--out", camp,
              "--dry-run").stdout
    assert out.count("done, skipped") == 2


def test_missing_files_give_clear_errors(dm2, tmp_path):
    p = dm2("analyze", tmp_path, check=False)
    assert p.returncode == 1 and "run.json" in p.stderr
    (tmp_path / "run.json").write_text('{"v": 89}')
    p = dm2("analyze", tmp_path, check=False)
    assert p.returncode == 1 and "dump.lammpstrj.gz" in p.stderr
    p = dm2("report", tmp_path, check=False)
    assert p.returncode == 1 and "metrics.json" in p.stderr and "dm2 analyze" in p.stderr
