"""The readers on a real small DM2 run written by lmp (dm2tools.synthetic.TINY_DECK).

The deck: a 20 x 41.6 um dense hexagonal copper crystal (16 blocks 5 x 10.5 um as grains,
molecule ids 1-16), on two rows of frozen wall elements (mol 100), moving at 89 m/s onto them;
it writes the impact decks' files: dump.lammpstrj.gz (the impact columns, the Eq. (1) stress of
compute dm2/stress/atom), fs_grains.txt (fix ave/chunk of the top three rows per grain),
breaks.dump and run.json. 3000 steps (30 ns): the front crosses, the free surface rises and
the release reaches the wall, where links break.
"""

import json
import subprocess

import numpy as np
import pytest

from dm2tools.analysis.front import ShockFront
from dm2tools.analysis.stress import ShockStress
from dm2tools.rundir import Frame, MissingRunFile, RunDir, dump_columns, frame_steps
from dm2tools.synthetic import TINY_DECK

STEPS = 3000


def run_tiny(lmp, env, folder, np_=1, v=89.0, seed=1, steps=STEPS):
    """Run the tiny deck into ``folder``; returns the folder."""
    folder.mkdir(parents=True, exist_ok=True)
    deck = folder / "in.tiny"
    deck.write_text(TINY_DECK)
    cmd = [lmp, "-nocite", "-log", str(folder / "log.lammps"), "-in", str(deck), "-var", "out",
           str(folder), "-var", "steps", str(steps), "-var", "v", str(v), "-var", "seed",
           str(seed)]
    if np_ > 1:
        cmd = ["mpirun", "-np", str(np_)] + cmd
    proc = subprocess.run(cmd, cwd=folder, env=env, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    return folder


@pytest.fixture(scope="module")
def tiny(tmp_path_factory, dm2_env, lmp):
    return RunDir(run_tiny(lmp, dm2_env, tmp_path_factory.mktemp("tiny") / "run"))


def test_dump_columns_and_frames(tiny):
    cols = dump_columns(tiny.dump_path)
    assert cols == ["id", "mol", "type", "x", "y", "z", "vx", "vy", "vz", "omegaz", "temp",
                    "sxx", "sxy", "syx", "syy", "press", "links", "radius"]
    u = tiny.universe
    assert u.trajectory.n_frames == STEPS // 50 + 1
    assert list(frame_steps(u)[:3]) == [0, 50, 100]
    ts = u.trajectory[10]
    # DM2DumpReader's time is step x dt in s: 500 x 1e-11 s
    assert ts.time == pytest.approx(5e-9, rel=1e-12)
    assert set(ts.data) >= {"mol", "temp", "sxx", "syy", "press", "links", "origin"}
    fr = Frame.from_ts(ts, tiny.params)
    assert fr.time == pytest.approx(5e-9)
    assert fr.pos.dtype == np.float64 and fr.pos.shape == (980, 2)


def test_positions_are_absolute(tiny):
    """MDAnalysis's own reader shifts each box to the origin; DM2DumpReader does not: element 1
    of the wall was created at (0, 0), while the shrink-wrapped box starts at y = -4.2e-9 m."""
    fr = tiny.frame(0)
    assert fr.box[2] < -1e-9
    assert fr.pos[0] == pytest.approx([0.0, 0.0], abs=1e-12)
    last = tiny.frame(-1)
    assert last.pos[0] == pytest.approx([0.0, 0.0], abs=1e-12)   # the frozen wall stays put
    ts = tiny.universe.trajectory[0]                             # and the Universe's own
    assert ts.positions[0, :2] == pytest.approx([0.0, 0.0], abs=1e-12)


def test_initial_state_and_reference(tiny):
    ref = tiny.reference
    fr = tiny.frame(0)
    assert set(np.unique(ref.mol)) == set(range(1, 17)) | {100}
    assert ref.specimen.sum() == 980 - 40                       # two wall rows of 20
    assert np.all(ref.mol[~ref.specimen] == 100)
    assert fr.vel[ref.specimen, 1] == pytest.approx(-89.0, abs=0.5)
    assert fr.u[ref.specimen, 1] == pytest.approx(0.0, abs=0.5)
    assert np.all(fr.data["temp"] == 300.0)
    assert np.all(fr.data["links"][ref.specimen] >= 2)
    # the surface: the top two rows (within one element of the top of each column)
    assert ref.surface.sum() == 40
    assert ref.pos0[ref.surface, 1].min() > ref.y_top - 1e-6
    assert ref.y_impact == pytest.approx(1.7320508e-6 - 0.5e-6, abs=1e-9)
    assert ref.width == pytest.approx(20e-6)


def test_fs_grains_matches_the_dump(tiny):
    """fs_grains.txt (chunk averages of the top three rows, y > 39.5 um, by grain) equals the
    same average computed from the dump at the dump's steps (to the dump's 6 digits)."""
    hist = tiny.fs_grains()
    assert list(hist.grains) == [13, 14, 15, 16]
    assert hist.steps[1] - hist.steps[0] == 10 and hist.steps[-1] == STEPS
    ref = tiny.reference
    top = ref.pos0[:, 1] > 39.5e-6
    for k in (0, 20, 40, 60):
        fr = tiny.frame(k)
        row = np.searchsorted(hist.steps, fr.step)
        assert hist.steps[row] == fr.step
        for j, g in enumerate(hist.grains):
            sel = top & (ref.mol == g)
            assert hist.values[row, j] == pytest.approx(fr.vel[sel, 1].mean(), abs=2e-3)


def test_breaks_reader(tiny):
    br = tiny.breaks()
    assert len(br["time"]) > 0, "the release at the wall should break links"
    assert set(np.unique(br["gb"])) <= {0, 1} and set(np.unique(br["kind"])) <= {1, 2}
    assert np.all(br["time"] <= STEPS * 1e-11 + 1e-15) and np.all(br["time"] > 0)
    idx1 = tiny.reference.index_of(br["id1"])     # every id is an element of the dump
    tiny.reference.index_of(br["id2"])
    # a grain-boundary break joins two molecule ids
    gb = tiny.reference.mol[idx1] != tiny.reference.mol[tiny.reference.index_of(br["id2"])]
    assert np.array_equal(gb, br["gb"] == 1)


def test_stress_behind_the_front_is_the_momentum_jump(tiny):
    """Momentum across a steady front: -syy = rho0 U_s u_p, U_s relative to the material ahead
    (the front's lab speed + v). Eq. (1) with the paper's section is exact for sections
    parallel to the rows (compute dm2/stress/atom's page), which the aligned crystal has normal
    to y: -syy within 3 % (the U_s fit over a 40 um crystal and the rise's transient)."""
    front = ShockFront(tiny.universe, tiny.params, tiny.reference).run()
    st = ShockStress(tiny.universe, tiny.params, tiny.reference).run()
    r = st.results
    assert r.available and len(r.frames_used) >= 5
    expected = tiny.params.rho0 * front.results.shock_speed * r.up_mean
    assert r.stress_yy_mean == pytest.approx(expected, rel=0.03)
    # the aligned crystal is near the jump conditions' U_s (the deck's alpha, 53.4 mJ, is the
    # linear estimate, 1.5 % below copper.in's calibrated 54.23 mJ: U_s ~ sqrt(alpha))
    assert front.results.shock_speed == pytest.approx(4073, rel=0.03)


def test_two_ranks_give_the_same_frames(tiny, tmp_path, dm2_env, lmp):
    """A 2-rank dump is not sorted by id; the reader sorts it: same elements, same places."""
    two = RunDir(run_tiny(lmp, dm2_env, tmp_path / "np2", np_=2, steps=500))
    a, b = tiny.frame(5), two.frame(5)
    assert np.array_equal(tiny.reference.ids, two.reference.ids)
    assert b.pos == pytest.approx(a.pos, abs=1e-12)
    assert b.vel == pytest.approx(a.vel, abs=1e-3)


def test_missing_files_are_named(tmp_path, tiny):
    with pytest.raises(MissingRunFile, match="run.json"):
        RunDir(tmp_path)
    keys = {"v": 89, "dt": 1e-11, "dump_every": 50, "width": 2e-5, "y_wall": 0.0, "d": 1e-6,
            "rho0": 8930, "c0": 3940, "s": 1.489}
    (tmp_path / "run.json").write_text(json.dumps(keys))
    run = RunDir(tmp_path)
    with pytest.raises(MissingRunFile, match=r"no dump \(dump.bin, dump.lammpstrj.gz or "
                       r"dump.lammpstrj\)"):
        run.dump_path
    with pytest.raises(MissingRunFile, match="breaks.dump"):
        run.breaks()
    # exact keys only: no alias (velocity for v, cn for eta), no default for what changes a
    # number
    (tmp_path / "run.json").write_text(json.dumps(dict(keys, cn=25.9)))
    assert RunDir(tmp_path).params.eta is None
    (tmp_path / "run.json").write_text(json.dumps({k: x for k, x in keys.items() if k != "v"}
                                                  | {"velocity": 89}))
    with pytest.raises(ValueError, match="impact velocity"):
        RunDir(tmp_path)
    (tmp_path / "run.json").write_text(json.dumps({k: x for k, x in keys.items()
                                                   if k != "dump_every"}))
    with pytest.raises(ValueError, match="lacks the key.s. dump_every"):
        RunDir(tmp_path)


def test_frame_store_gives_the_numbers_of_the_mdanalysis_reader(tiny):
    """dm2tools.rundir.FrameStore (the fast one-pass reader the pipeline uses) against
    MDAnalysis's reader through Frame.from_ts: every frame, bit for bit."""
    from dm2tools.rundir import ANALYSIS_COLUMNS, FrameStore, reference_state

    store = FrameStore(tiny.dump_path)
    traj = tiny.universe.trajectory
    assert len(store) == traj.n_frames
    assert np.array_equal(store.steps, frame_steps(tiny.universe))
    assert np.array_equal(store.ids, tiny.universe.atoms.ids)
    for i, ts in enumerate(traj):
        a, b = Frame.from_ts(ts, tiny.params), store.frame(i, tiny.params)
        assert (a.step, a.time, a.box) == (b.step, b.time, b.box)
        for key in ("pos", "vel", "u"):
            assert np.array_equal(getattr(a, key), getattr(b, key)), (i, key)
        kept = set(ANALYSIS_COLUMNS) & set(a.data) - ({"sxx"} if "press" in a.data else set())
        assert set(b.data) == (kept if i == 0 else kept - {"mol"})
        for key in b.data:
            assert np.array_equal(a.data[key], b.data[key]), (i, key)
    ra, rb = reference_state(tiny.universe, tiny.params), store.reference(tiny.params)
    for key in ("ids", "mol", "pos0", "specimen", "surface"):
        assert np.array_equal(getattr(ra, key), getattr(rb, key)), key
    assert (ra.x0, ra.width, ra.y_impact, ra.y_top) == (rb.x0, rb.width, rb.y_impact, rb.y_top)
    # read lazily: the first frame at once, the others on load(), with a call per frame
    lazy = FrameStore(tiny.dump_path, lazy=True)
    assert len(lazy) == 1 and not lazy.loaded
    seen = []
    lazy.load(on_frame=seen.append)
    assert seen == list(range(len(store))) and lazy.loaded


def test_analyses_over_the_frame_store_equal_the_mdanalysis_pass(tiny):
    """The same analysis run over the trajectory (MDAnalysis) and over the FrameStore."""
    from dm2tools.rundir import FrameStore

    store = FrameStore(tiny.dump_path)
    a = ShockFront(tiny.universe, tiny.params, tiny.reference).run()
    b = ShockFront(store, tiny.params, tiny.reference).run()
    assert np.array_equal(a.results.fronts, b.results.fronts, equal_nan=True)
    assert a.results.shock_speed == b.results.shock_speed
    a = ShockStress(tiny.universe, tiny.params, tiny.reference).run()
    b = ShockStress(store, tiny.params, tiny.reference).run()
    assert np.array_equal(a.results.pressure, b.results.pressure, equal_nan=True)
