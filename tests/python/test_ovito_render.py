"""tools/ovito_render.py: the breaks as points (any python, no OVITO), and with OVITO's Python
module in its own venv (tools/dm2tools/README.md, OVITO; $DM2_OVITO_PYTHON, default
~/.cache/dm2/ovito-venv/bin/python) what OVITO reads of a run's dump (radius, grains, the 2D
flag; the dumps before the radius column and after) and a rendered PNG coloured by u_y.
The OVITO tests are skipped, saying why, when that venv does not exist (CI has none)."""

import gzip
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dm2tools import synthetic
from dm2tools.rundir import RunDir, read_breaks

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "tools" / "ovito_render.py"
OVITO_PYTHON = Path(os.environ.get("DM2_OVITO_PYTHON",
                                   Path.home() / ".cache/dm2/ovito-venv/bin/python"))


def ovito_ready():
    if not OVITO_PYTHON.is_file():
        return False, (f"no OVITO venv ({OVITO_PYTHON}): make it as in tools/dm2tools/README.md "
                       "(OVITO), or set DM2_OVITO_PYTHON")
    proc = subprocess.run([str(OVITO_PYTHON), "-c", "import ovito"], capture_output=True,
                          text=True, timeout=120)
    if proc.returncode != 0:
        return False, f"{OVITO_PYTHON} cannot import ovito: {proc.stderr.strip()[-300:]}"
    return True, ""


OVITO_OK, OVITO_WHY = ovito_ready()
needs_ovito = pytest.mark.skipif(not OVITO_OK, reason=OVITO_WHY)


def script(python, *args, timeout=600):
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)             # the OVITO venv is not the project's
    proc = subprocess.run([str(python), str(SCRIPT), *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env=env)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    return proc.stdout


@pytest.fixture(scope="module")
def old_run(tmp_path_factory):
    """A synthetic run whose dump has no radius column (as before inputs/impact.in had it)."""
    path = tmp_path_factory.mktemp("ovito") / "old"
    answers = synthetic.demo_run(path)
    return path, answers


@pytest.fixture(scope="module")
def new_run(old_run, tmp_path_factory):
    """The same run with the radius column last, as inputs/impact.in writes it now."""
    src, answers = old_run
    path = tmp_path_factory.mktemp("ovito") / "new"
    path.mkdir()
    for name in ("run.json", "breaks.dump", "fs_grains.txt", "complete.json"):
        (path / name).write_bytes((src / name).read_bytes())
    # the radius appended to the header and to every row
    with gzip.open(src / "dump.lammpstrj.gz", "rt") as f:
        text = f.read().splitlines()
    out, rows_left, n_atoms = [], 0, 0
    for line in text:
        if rows_left:
            out.append(line + " 5e-07")
            rows_left -= 1
            continue
        out.append(line + (" radius" if line.startswith("ITEM: ATOMS") else ""))
        if line.startswith("ITEM: ATOMS"):
            rows_left = n_atoms
        if out[-2:-1] == ["ITEM: NUMBER OF ATOMS"]:
            n_atoms = int(line)
    with gzip.open(path / "dump.lammpstrj.gz", "wt") as f:
        f.write("\n".join(out) + "\n")
    return path, answers


@pytest.mark.parametrize("which", ["old", "new"])
def test_the_analyses_read_old_and_new_dumps(old_run, new_run, which):
    """dm2tools reads the dump with and without the radius column alike."""
    path = (old_run if which == "old" else new_run)[0]
    run = RunDir(path)
    assert len(run.frames) == len(RunDir(old_run[0]).frames) > 2
    ref = run.reference
    assert ref.specimen.sum() > 100
    cols = run.universe.trajectory.ts.data
    assert "mol" in cols


def test_breaks_as_points(old_run, tmp_path):
    """--breaks: breaks.dump as a custom dump of points, every frame up to its step."""
    path, answers = old_run
    out = tmp_path / "breaks.lammpstrj"
    text = script(sys.executable, "--breaks", path, "-o", out)
    n = answers["n_breaks"]
    assert f"{n} breaks" in text
    brk = read_breaks(path / "breaks.dump")
    lines = out.read_text().splitlines()
    heads = [i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")]
    assert lines[heads[0]].split()[2:] == ["id", "x", "y", "z", "radius", "time", "id1", "id2",
                                           "gb", "kind"]
    counts = [int(lines[i + 1]) for i, l in enumerate(lines)
              if l.startswith("ITEM: NUMBER OF ATOMS")]
    assert counts == sorted(counts) and counts[-1] == n
    last = np.array([l.split() for l in lines[heads[-1] + 1:]], dtype=float)
    assert np.allclose(last[:, 1], brk["x"]) and np.allclose(last[:, 2], brk["y"])
    assert np.array_equal(last[:, 6].astype(int), brk["id1"])


@needs_ovito
@pytest.mark.parametrize("which", ["old", "new"])
def test_what_ovito_reads(old_run, new_run, which):
    """OVITO maps the dump with no hand work: radius (the column, or d/2 of run.json for the
    old dumps), mol as the Molecule Identifier, vy as Velocity; the cell is 2D."""
    path = (old_run if which == "old" else new_run)[0]
    got = json.loads(script(OVITO_PYTHON, path, "--info", "--frame", "0").splitlines()[-1])
    meta = json.loads((path / "run.json").read_text())
    assert got["count"] > meta["n_elements"]
    assert got["radius_min"] == pytest.approx(0.5e-6) and got["radius_max"] == \
        pytest.approx(0.5e-6)
    assert got["is2D"] is True
    assert "Molecule Identifier" in got["properties"] and "Velocity" in got["properties"]
    assert got["molecules"] >= 10
    if which == "new":
        assert "Radius" in got["properties"]


@needs_ovito
def test_ovito_reads_the_breaks_points(old_run, tmp_path):
    path, answers = old_run
    out = tmp_path / "breaks.lammpstrj"
    script(sys.executable, "--breaks", path, "-o", out)
    code = ("import sys; from ovito.io import import_file\n"
            "p = import_file(sys.argv[1]); d = p.compute(p.source.num_frames - 1)\n"
            "print(d.particles.count, sorted(d.particles.keys()))")
    proc = subprocess.run([str(OVITO_PYTHON), "-c", code, str(out)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    count, _, keys = proc.stdout.strip().partition(" ")
    assert int(count) == answers["n_breaks"]
    for name in ("Position", "Radius", "time", "id1", "id2", "gb", "kind"):
        assert f"'{name}'" in keys


@needs_ovito
def test_render_uy_png(new_run, tmp_path):
    """A frame coloured by u_y, rendered to PNG: the picture has the specimen in many colours
    on a white background."""
    from PIL import Image
    path, _ = new_run
    png = tmp_path / "uy.png"
    got = json.loads(script(OVITO_PYTHON, path, "-o", png, "--size", "400", "300")
                     .splitlines()[-1])
    assert got["property"] == "Displacement.Y" and got["range"][0] < got["range"][1]
    img = np.asarray(Image.open(png).convert("RGB")).reshape(-1, 3)
    assert img.shape[0] == 400 * 300
    white = np.all(img > 245, axis=1)
    assert 0.05 < white.mean() < 0.95, white.mean()
    colours = {tuple(c // 32) for c in img[~white]}
    assert len(colours) > 8, colours
