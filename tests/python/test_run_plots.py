"""The movie (dm2 movie), the energy-balance and Hugoniot figures of a run, and the validation
report's one-page overview: the files are written, are valid PNGs (or a GIF with the frames
expected), and the data drawn are the inputs."""

import json
import shutil
import subprocess

import numpy as np
import pytest

from dm2tools import cli, validation as val
from dm2tools.hugoniot import COPPER
from dm2tools.overview import normalisation, validation_overview
from dm2tools.pipeline import analyze_run, draw_figures
from dm2tools.report import build_report
from dm2tools.runplots import (ENERGY_COLUMNS, plot_energy_balance, plot_hugoniot_point,
                               read_energy, shock_point)
from dm2tools.synthetic import demo_run
from test_validation_report import fake_run

PNG = b"\x89PNG\r\n\x1a\n"


def is_png(path, min_size=3000):
    data = path.read_bytes()
    return data[:8] == PNG and len(data) > min_size


def write_energy(path, dt, every, n_steps, seed=0):
    """An energy.txt as impact.in's fix print writes it: a row every ``every`` steps to
    n_steps (kinetic energy turning into potential and thermal, the total nearly constant)."""
    rng = np.random.default_rng(seed)
    steps = np.arange(0, n_steps + 1, every)
    s = steps / max(steps[-1], 1)
    ke = 0.47 * (1 - 0.6 * s)
    rot = 0.01 * s
    pe = 0.2 * s
    th = 0.47 - ke - rot - pe + 1e-4 * rng.normal(size=len(s))
    total = ke + rot + pe + th
    broken = np.floor(30 * s)
    table = np.column_stack([steps, steps * dt, ke, rot, pe, th, total, broken])
    with open(path, "w") as f:
        f.write("# step time ke_trans ke_rot pe thermal total broken\n")
        for row in table:
            f.write(f"{int(row[0])} " + " ".join(f"{x:.10g}" for x in row[1:]) + "\n")
    return read_energy(path)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("runplots") / "demo"
    demo_run(path, nx=24, ny=24, n_grains=12, t_end=20e-9)
    meta = json.loads((path / "run.json").read_text())
    write_energy(path / "energy.txt", meta["dt"], meta["dump_every"], meta["n_steps"])
    return path


@pytest.fixture(scope="module")
def analysed(run):
    return analyze_run(run, ["front", "stress"])


# ---------------------------------------------------------------------------------------------
# the energy balance


def test_energy_txt_read_as_written(run):
    e = read_energy(run / "energy.txt")
    assert tuple(e) == ENERGY_COLUMNS
    raw = np.loadtxt(run / "energy.txt")
    for k, name in enumerate(ENERGY_COLUMNS):
        assert np.array_equal(e[name], raw[:, k]), name


def test_energy_balance_plots_the_columns(run, analysed, tmp_path):
    import matplotlib.pyplot as plt

    e = read_energy(run / "energy.txt")
    p = analysed.run.params
    fig = plt.figure()
    got = plot_energy_balance(fig, e, p)
    plt.close(fig)
    assert np.array_equal(got["time"], e["step"] * p.dt - p.impact_time)
    for name in ("ke_trans", "ke_rot", "pe", "thermal", "total", "broken"):
        assert np.array_equal(got[name], e[name]), name
    ke0 = e["ke_trans"][0] + e["ke_rot"][0]
    assert np.allclose(got["drift"], (e["total"] - e["total"][0]) / ke0, rtol=0, atol=1e-15)
    # the metrics section of the declaration and the figure among the run's figures
    m = analysed.metrics["energy"]
    assert m["rows"] == len(e["step"])
    assert m["max_drift"] == pytest.approx(np.max(np.abs(got["drift"])), rel=1e-12)
    made = draw_figures(analysed, tmp_path, workers=1)
    assert {"energy_balance", "hugoniot", "front_xt", "stress_history"} <= set(made)
    for name in ("energy_balance", "hugoniot"):
        assert is_png(made[name]), name


def test_no_energy_figure_without_energy_txt(tmp_path):
    path = tmp_path / "demo"
    demo_run(path, nx=24, ny=24, n_grains=12, t_end=20e-9)
    a = analyze_run(path, ["front"])
    assert "energy" not in a.metrics
    made = draw_figures(a, tmp_path / "fig", workers=1)
    assert "energy_balance" not in made and "hugoniot" in made


# ---------------------------------------------------------------------------------------------
# the run on the U_s-u_p plane


def test_hugoniot_point_is_the_front_shock_speed(analysed):
    import matplotlib.pyplot as plt

    up, us, err, up_measured = shock_point(analysed)
    front = analysed.metrics["front"]
    assert up == analysed.run.params.v
    assert us == front["shock_speed"]
    if front["shock_speed_err"] is None:
        assert np.isnan(err)
    else:
        assert err == front["shock_speed_err"]
    assert us == pytest.approx(4000.0, rel=0.05)      # the synthetic run's U_s
    fig, ax = plt.subplots()
    got = plot_hugoniot_point(ax, up, us, err, analysed.run.params, up_measured)
    plt.close(fig)
    assert got["point"] == (up, us)
    assert np.array_equal(got["us_line"], COPPER.shock_speed(got["up_line"]))
    assert got["jump"] == (up, COPPER.shock_speed(up))
    if up_measured is not None:
        assert got["point_measured"] == (up_measured, us)


# ---------------------------------------------------------------------------------------------
# the movie


def gif_frames(path):
    from PIL import Image

    with Image.open(path) as im:
        assert im.format == "GIF"
        return im.n_frames


def test_movie_gif_has_a_frame_per_chosen_dump_frame(run, tmp_path):
    from dm2tools.movie import write_movie
    from dm2tools.rundir import RunDir

    n = len(RunDir(run).frames)
    out, idx = write_movie(run, tmp_path / "m.gif", every=3, fps=5, dpi=60)
    assert idx == list(range(0, n, 3))
    assert out.is_file() and gif_frames(out) == len(idx)
    # the command line, every frame
    assert cli.main(["movie", str(run), "--out", str(tmp_path / "all.gif"), "--quiet",
                     "--dpi", "50"]) == 0
    assert gif_frames(tmp_path / "all.gif") == n


def test_movie_without_ffmpeg(run, tmp_path, monkeypatch, capsys):
    from dm2tools import movie

    monkeypatch.setattr(movie, "ffmpeg_available", lambda: False)
    assert movie.default_output(run).name == "movie.gif"
    assert cli.main(["movie", str(run), "--out", str(tmp_path / "m.mp4"), "--quiet"]) == 1
    assert "needs ffmpeg" in capsys.readouterr().err
    assert not (tmp_path / "m.mp4").exists()


def test_movie_refuses_an_incomplete_run(run, tmp_path, capsys):
    bad = tmp_path / "bad"
    shutil.copytree(run, bad)
    (bad / "complete.json").unlink()
    assert cli.main(["movie", str(bad), "--out", str(tmp_path / "x.gif"), "--quiet"]) == 1
    assert "complete.json" in capsys.readouterr().err
    assert cli.main(["movie", str(bad), "--out", str(tmp_path / "x.gif"), "--quiet",
                     "--every", "4", "--partial"]) == 0
    assert gif_frames(tmp_path / "x.gif") >= 1


@pytest.mark.skipif(shutil.which("ffmpeg") is None or shutil.which("ffprobe") is None,
                    reason="ffmpeg is not installed")
def test_movie_mp4(run, tmp_path):
    from dm2tools.movie import default_output, write_movie

    assert default_output(run).suffix == ".mp4"
    out, idx = write_movie(run, tmp_path / "m.mp4", every=2, fps=5, dpi=60)
    probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
                            "-show_entries", "stream=nb_read_frames", "-of", "csv=p=0",
                            str(out)], capture_output=True, text=True, check=True)
    assert int(probe.stdout.strip()) == len(idx)


# ---------------------------------------------------------------------------------------------
# the validation report's one-page overview


def test_overview_normalises_each_check_to_its_band(tmp_path):
    runs = [fake_run(v, s, stress__stress_yy_steady=p, freesurface__du_fs=du)
            for s, (p, du) in enumerate([(8.2e9, 14.0), (7.6e9, 12.0), (9.4e9, 16.5)])
            for v in (89, 250)]
    verdicts = val.evaluate_all(val.by_velocity(runs))
    path, rows = validation_overview(verdicts, tmp_path)
    assert path.name == "validation_overview.png" and is_png(path, 20000)
    checks = [c for cs in val.BANDS.values() for c in cs]
    assert [r["key"] for r in rows] == [c.key for c in checks]
    by = {r["key"]: r for r in rows}
    # R1: band 7-9 GPa -> 0..1; the mean and the spread over the three seeds
    r1 = val.BANDS["R1"][0]
    p = np.array([8.2e9, 7.6e9, 9.4e9])
    assert by[r1.key]["band"] == (0.0, 1.0)
    assert by[r1.key]["mean"] == pytest.approx((p.mean() - 7e9) / 2e9, rel=1e-12)
    assert by[r1.key]["err"] == pytest.approx(p.std(ddof=1) / 2e9, rel=1e-12)
    assert by[r1.key]["values"] == pytest.approx(list((p - 7e9) / 2e9), rel=1e-12)
    assert by[r1.key]["paper"] == pytest.approx(0.5)
    # R5 at 89 m/s: 10-18 m/s
    r5 = val.BANDS["R5"][0]
    du = np.array([14.0, 12.0, 16.5])
    assert by[r5.key]["mean"] == pytest.approx((du.mean() - 10) / 8, rel=1e-12)
    # a band of one value (R11 at 89 m/s: 0 ejected elements), an open one (> 0 at 250)
    r11 = {c.v: c for c in val.BANDS["R11"]}
    assert by[r11[89].key]["band"] == (0.0, 0.0) and by[r11[89].key]["mean"] == 0.0
    assert by[r11[250].key]["band"][1] == np.inf
    assert by[r11[250].key]["mean"] == pytest.approx(12 - 1)
    # no band (R8): around the paper's value
    r8 = val.BANDS["R8"][0]
    assert by[r8.key]["band"] is None and by[r8.key]["paper"] == pytest.approx(0.5)
    x0, w, _ = normalisation(r8)
    assert by[r8.key]["mean"] == pytest.approx((30e-9 - x0) / w)


def test_report_has_the_overview(tmp_path):
    runs = [fake_run(v, s) for s in (1, 2) for v in (89, 250)]
    report, _ = build_report(runs, tmp_path, detector=False)
    assert is_png(tmp_path / "figures" / "validation_overview.png", 20000)
    assert "(figures/validation_overview.png)" in report.read_text()
