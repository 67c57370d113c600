"""Vortex detection (dm2tools.analysis.vortices) on Lamb-Oseen vortices of known size.

Known answers: the centre, core radius r_c, radius of peak circumferential velocity
r_v = 1.1209 r_c and that peak velocity of each vortex, which are sampled at the element
centres of a dense hexagonal packing (1 um elements, as the impact specimens) in a uniform flow,
with 2 m/s of noise per velocity component (about the velocity noise behind a shock front).
Tolerances: issue 7's, radius within 10 %, centre within 1 um; the peak velocity within 10 %.
The noise-free fit is exact, so the margin covers the noise and the sampling of a 1.5 um core by
1 um elements.
"""

import numpy as np
import pytest

from dm2tools.analysis.vortices import (LAMB_OSEEN_RMAX, Vortices, find_vortices,
                                        gamma_fields, grid_velocity, track_vortices)
from dm2tools.rundir import RunDir
from dm2tools.synthetic import (MATERIAL_KEYS, hex_lattice, lamb_oseen_field, voronoi_grains,
                                write_dump, write_run_json)

WIDTH = 60e-6
#: x0, y0, r_c, peak v_theta, sign
VORTICES = [(15.3e-6, 20.7e-6, 2.0e-6, 40.0, 1), (40.2e-6, 30.1e-6, 4.0e-6, 50.0, -1),
            (30.6e-6, 44.4e-6, 1.5e-6, 30.0, 1)]


def lattice_flow(vortices, background=(20.0, -89.0), noise=2.0, seed=0):
    pos = hex_lattice(60, 30)
    vel = lamb_oseen_field(pos, vortices, background=background, width=WIDTH)
    vel += np.random.default_rng(seed).normal(0, noise, vel.shape)
    return pos, vel


def match(found, x0, y0):
    """The found vortex nearest (x0, y0), and its distance."""
    d = [np.hypot(f["x"] - x0, f["y"] - y0) for f in found]
    k = int(np.argmin(d))
    return found[k], d[k]


def test_lamb_oseen_vortices_in_a_uniform_flow():
    pos, vel = lattice_flow(VORTICES)
    found, _, _, _ = find_vortices(pos, vel, 0.0, WIDTH, -0.5e-6, pos[:, 1].max() + 1e-6,
                                   min_vtheta=5.0)
    assert len(found) == len(VORTICES), [(f["x"], f["y"], f["v_theta"]) for f in found]
    for x0, y0, rc, vmax, sign in VORTICES:
        f, dist = match(found, x0, y0)
        assert dist < 1e-6, f"centre of the r_c = {rc:g} vortex off by {dist:g} m"
        assert f["sign"] == sign
        assert f["core_radius"] == pytest.approx(rc, rel=0.10)
        assert f["radius"] == pytest.approx(LAMB_OSEEN_RMAX * rc, rel=0.10)
        assert f["v_theta"] == pytest.approx(vmax, rel=0.10)
        # the model-free profile agrees more loosely (0.5 um rings)
        assert f["radius_profile"] == pytest.approx(LAMB_OSEEN_RMAX * rc, rel=0.2)


def test_no_vortex_in_a_plane_wave_with_noise():
    """A plane front (u jumps from 0 to 89 m/s), a uniform lateral flow and noise: no vortex."""
    pos = hex_lattice(60, 30)
    rng = np.random.default_rng(1)
    vel = np.zeros_like(pos)
    vel[:, 0] = 20.0
    vel[:, 1] = np.where(pos[:, 1] < 25e-6 + 3e-6 * np.sin(2 * np.pi * pos[:, 0] / WIDTH),
                         0.0, -89.0)
    vel += rng.normal(0, 2.0, vel.shape)
    found, _, _, _ = find_vortices(pos, vel, 0.0, WIDTH, -0.5e-6, pos[:, 1].max() + 1e-6,
                                   min_vtheta=4.45)
    assert found == []


def test_gamma2_is_galilean_invariant():
    """Graftieaux's Gamma_2 subtracts the local mean: adding a uniform flow changes nothing."""
    pos, vel = lattice_flow(VORTICES[:1], background=(0.0, 0.0), noise=0.0)
    args = (0.0, WIDTH, -0.5e-6, pos[:, 1].max() + 1e-6)
    g_a = gamma_fields(grid_velocity(pos, vel, *args), 2e-6)[1]
    g_b = gamma_fields(grid_velocity(pos, vel + [35.0, -89.0], *args), 2e-6)[1]
    ok = np.isfinite(g_a)
    assert ok.sum() > 1000
    assert np.allclose(g_a[ok], g_b[ok], atol=1e-9)
    # and its core is about the circle of the largest circumferential velocity
    assert np.nanmax(g_a) > 0.9


def test_tracking_links_a_moving_vortex_and_separates_two():
    frame = np.array([0, 1, 2, 3, 3, 5])
    x = np.array([10, 10.3, 10.6, 10.9, 30, 11.0]) * 1e-6
    y = np.full(6, 20e-6)
    sign = np.array([1, 1, 1, 1, -1, 1])
    radius = np.full(6, 3e-6)
    track = track_vortices(frame, x, y, sign, radius, WIDTH)
    assert len(set(track[:4])) == 1                  # one vortex over frames 0-3
    assert track[4] != track[3]                      # the other sign, far away
    assert track[5] != track[3]                      # a gap of a frame starts a new track


@pytest.fixture(scope="module")
def vortex_run(tmp_path_factory):
    """A dump of 10 frames: one vortex inside a big grain in frames 2-6, one at a triple
    junction in frames 4-5 (grains: three sectors meeting at its centre)."""
    path = tmp_path_factory.mktemp("vortex_run")
    pos = hex_lattice(60, 30)
    rng = np.random.default_rng(4)
    mol = np.ones(len(pos), dtype=int)                       # grain 1 everywhere ...
    cx, cy = 42e-6, 30e-6
    ang = np.arctan2(pos[:, 1] - cy, pos[:, 0] - cx)
    near = np.hypot(pos[:, 0] - cx, pos[:, 1] - cy) < 12e-6
    sector = np.floor((ang + np.pi) / (2 * np.pi / 3)).astype(int) % 3
    mol[near] = 2 + sector[near]                              # ... three sectors
    frames = []
    for k in range(10):
        vs = []
        if 2 <= k <= 6:
            vs.append((15e-6, 20e-6, 3e-6, 40.0, 1))
        if 4 <= k <= 5:
            vs.append((cx, cy, 2.5e-6, 30.0, -1))
        vel = lamb_oseen_field(pos, vs, background=(0.0, 0.0), width=WIDTH)
        vel += rng.normal(0, 1.0, vel.shape)
        frames.append((k * 50, {"x": pos[:, 0], "y": pos[:, 1], "vx": vel[:, 0],
                                "vy": vel[:, 1], "mol": mol}))
    write_dump(path / "dump.lammpstrj.gz", frames, (0, WIDTH, -0.5e-6, pos[:, 1].max() + 1e-6))
    write_run_json(path / "run.json", v=89.0, dt=1e-11, dump_every=50, width=WIDTH,
                   y_wall=-1.0e-6, **MATERIAL_KEYS)
    return path


def test_vortices_analysis_lifetime_and_location(vortex_run):
    run = RunDir(vortex_run)
    va = Vortices(run.universe, run.params, run.reference, time_of_interest=2.0e-9).run()
    vt = va.results.vortices
    assert list(va.results.count) == [0, 0, 1, 1, 2, 2, 1, 0, 0, 0]
    tracks = va.results.tracks
    assert sorted(tracks["n_frames"]) == [2, 5]
    # lifetime = frames seen x frame interval (0.5 ns)
    assert sorted(tracks["lifetime"]) == pytest.approx([1.0e-9, 2.5e-9])
    inside = vt["x"] < 30e-6
    assert set(vt["location"][inside]) == {"grain"}
    assert set(vt["location"][~inside]) == {"triple point"}
    summary = va.summary()
    assert summary["max_lifetime"] == pytest.approx(2.5e-9)
    assert summary["snapshot"][0]["diameter"] == pytest.approx(2 * LAMB_OSEEN_RMAX * 3e-6,
                                                               rel=0.1)


def test_voronoi_grains_are_periodic():
    """Each element belongs to the seed nearest to it or to one of its images x +- width (the
    lattice is periodic in x), computed here with the images written out; the seeds are the
    first draws of the same generator. Without the images 47 of the 400 elements (those near
    the seam) would be assigned differently: the test tells the two apart."""
    width = 20e-6
    pos = hex_lattice(20, 10)
    mol = voronoi_grains(pos, 6, width, np.random.default_rng(0))
    assert set(mol) <= set(range(1, 7)) and len(set(mol)) >= 4
    seeds = np.random.default_rng(0).uniform(pos.min(axis=0), pos.max(axis=0), size=(6, 2))
    dy2 = (pos[:, None, 1] - seeds[None, :, 1]) ** 2
    d2 = {s: (pos[:, None, 0] - seeds[None, :, 0] - s) ** 2 + dy2 for s in (-width, 0.0, width)}
    periodic = np.argmin(np.minimum(np.minimum(d2[-width], d2[0.0]), d2[width]), axis=1) + 1
    plain = np.argmin(d2[0.0], axis=1) + 1
    np.testing.assert_array_equal(mol, periodic)
    assert np.sum(plain != mol) >= 20, "no element is nearer a seed's image: the test is void"


def test_fit_is_scipy_least_squares():
    """The vortex fit calls MINPACK directly (_LambOseenFit.fit); with its numpy residual and
    Jacobian it gives the numbers of scipy.optimize.least_squares(method="lm") with lamb_oseen
    and _lamb_oseen_jacobian bit for bit (the same numpy operations in one process). The
    compiled residual (the default where it is built) calls the C library's exp, which differs
    from numpy's AVX-512 exp by up to 1 ulp: it agrees within the tolerance that
    test_vortex_fit_compiled.py derives (1e-9 of x_scale)."""
    from scipy import optimize

    from dm2tools.analysis.vortices import (_background, _lamb_oseen_jacobian, _LambOseenFit,
                                            lamb_oseen)

    pos, vel = lattice_flow(VORTICES[:1], background=(3.0, -40.0), noise=2.0, seed=7)
    x0, y0, rc, _, _ = VORTICES[0]
    dx, dy = pos[:, 0] - (x0 + 0.4e-6), pos[:, 1] - (y0 - 0.3e-6)
    near = dx * dx + dy * dy < (7e-6) ** 2
    dx, dy, u, v = dx[near], dy[near], vel[near, 0], vel[near, 1]
    rc0 = 1.3e-6
    p0 = [0.0, 0.0, 2 * np.pi * rc0 * 20 / 0.6382, 0.0, u.mean(), v.mean(), 0.0, 0.0, 0.0]
    xs = [6e-6, 6e-6, p0[2], 1.0, 20.0, 20.0] + [20.0 / 7e-6] * 3

    def residual(p):
        mu, mv = lamb_oseen(dx - p[0], dy - p[1], p[2], rc0 * np.exp(p[3]))
        bu, bv = _background(p, dx, dy)
        return np.concatenate([mu + bu - u, mv + bv - v])

    ref = optimize.least_squares(residual, p0, method="lm", x_scale=xs,
                                 jac=lambda p: _lamb_oseen_jacobian(dx, dy, p, rc0))
    p, res, ok = _LambOseenFit(dx, dy, u, v, rc0, compiled=False).fit(p0, xs)
    assert ok == ref.success
    assert np.array_equal(p, ref.x) and np.array_equal(res, ref.fun)
    pc, resc, okc = _LambOseenFit(dx, dy, u, v, rc0).fit(p0, xs)
    assert okc == ok and np.all(np.abs(pc - p) <= 1e-9 * np.abs(xs))
    assert rc0 * np.exp(p[3]) == pytest.approx(rc, rel=0.1)


def test_worker_processes_give_the_same_vortices(vortex_run):
    run = RunDir(vortex_run)
    one = Vortices(run.universe, run.params, run.reference, workers=1).run()
    two = Vortices(run.frames, run.params, run.reference, workers=2).run()
    assert list(one.results.count) == list(two.results.count)
    for key, col in one.results.vortices.items():
        assert np.array_equal(col, two.results.vortices[key]), key


def test_location_of_a_vortex_over_many_small_grains():
    """No grain holds 15 % of the elements within r_v (eight grains of 1/8 each): the vortex
    is over all eight, a 'triple point' or more (it used to count zero grains, a KeyError)."""
    from dm2tools.analysis.vortices import vortex_location

    pos = hex_lattice(40, 40)
    ang = np.arctan2(pos[:, 1] - 20e-6, pos[:, 0] - 20e-6)
    mol = 1 + np.floor((ang + np.pi) / (np.pi / 4)).astype(int) % 8
    assert vortex_location(pos, mol, (20e-6, 20e-6), 10e-6, WIDTH) == 8
    assert vortex_location(pos, np.ones(len(pos), int), (20e-6, 20e-6), 10e-6, WIDTH) == 1


def test_the_wait_for_the_vortex_fits_reports_progress(vortex_run):
    """While the results wait for the worker processes, a line to on_progress every
    progress_every seconds (0 here: one per frame), counting the frames; the same vortices."""
    run = RunDir(vortex_run)
    lines = []
    va = Vortices(run.frames, run.params, run.reference, workers=2)
    va.on_progress, va.progress_every = lines.append, 0.0
    va.run()
    assert lines == [f"the vortex search: {k} of 10 frames" for k in range(1, 11)]
    assert list(va.results.count) == [0, 0, 1, 1, 2, 2, 1, 0, 0, 0]
