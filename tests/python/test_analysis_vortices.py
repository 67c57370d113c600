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


# ---------------------------------------------------------------------------------------------
# R3: the rim speed, relative to the local mean motion and in the lab frame
# (lammps-pkg-dm2/doc/model.md §8, R3)


def rim_average(rc, vmax, rv, translation=(0.0, 0.0), shear=0.0):
    """The known rim speed of a Lamb-Oseen vortex (core radius rc, peak v_theta vmax, counter-
    clockwise) in a flow translation + (shear (y - y_c), 0), from the continuum: in each 1 um
    ring over the rim (:func:`rim_rings`) the area average of |u_theta| by quadrature (200 radii
    x 720 angles), the largest ring value. The tangential parts: the vortex's v_theta(r), the
    translation's -U_x sin(phi) + U_y cos(phi), the shear's -shear r sin(phi)^2."""
    from dm2tools.analysis.vortices import LAMB_OSEEN_VMAX, RIM_RING, rim_rings

    circulation = vmax * 2 * np.pi * rc / LAMB_OSEEN_VMAX
    phi = np.linspace(0, 2 * np.pi, 721)[:-1]
    k0, k1 = rim_rings(rv)
    best = -np.inf
    for k in range(k0, k1 + 1):
        r = k * RIM_RING + (np.arange(200) + 0.5) * RIM_RING / 200
        R, P = np.meshgrid(r, phi)
        ut = (circulation / (2 * np.pi * R) * (1 - np.exp(-R * R / (rc * rc)))
              - translation[0] * np.sin(P) + translation[1] * np.cos(P)
              - shear * R * np.sin(P) ** 2)
        best = max(best, np.sum(np.abs(ut) * R) / np.sum(R))
    return best


#: a vortex of 40 m/s peak v_theta in a translation of 80 m/s (faster than its swirl: in that
#: frame it shows no closed circulation) and a shear of 2e6 1/s (2 m/s per um)
MOVING = dict(translation=(48.0, -64.0), shear=2e6)


@pytest.mark.parametrize("rc", [4.0e-6, 2.5e-6])
def test_rim_speed_in_a_moving_sheared_frame(rc):
    """The rim speed of a Lamb-Oseen vortex (v_theta 40 m/s) sampled at the elements of a
    hexagonal packing, in a translation of 80 m/s plus a uniform shear (u_x = 2e6 (y - y_c)) and
    2 m/s of noise per component, at four centres off the lattice, taken at its true centre and
    radius (the reading alone, not the detector): relative to the local mean motion it is the
    vortex's own rim speed with the shear's rotation (35.4 m/s for r_c = 4 um: the local mean,
    the disk's mean velocity, takes the translation out and the shear's mean over the disk is
    zero); in the lab frame it is the reading of the translation past the vortex (55.7 m/s), as
    the continuum quadrature of rim_average gives them.

    Tolerance 2 m/s: the noise's standard error in a ring (~15 elements) is ~0.5 m/s, the
    largest of two or three rings leans up by about one of those, and the lattice's sampling of
    the rings was measured within 0.5 m/s without noise (20 centres).

    Slips it catches (each tried): the local mean not subtracted (local = lab, 20 m/s off); the
    radial component taken for the circumferential; the ring mean of the signed u_theta instead
    of |u_theta| (the lab reading then equals the local one); a plain mean over the ring's
    elements instead of the weights by angle (the lab reading off by up to 8 m/s)."""
    from dm2tools.analysis.vortices import rim_speeds

    pos = hex_lattice(60, 30)
    rv = LAMB_OSEEN_RMAX * rc
    local_known = rim_average(rc, 40.0, rv, shear=MOVING["shear"])
    lab_known = rim_average(rc, 40.0, rv, **MOVING)
    assert lab_known - local_known > 15.0            # the two frames differ: the test can tell
    rng = np.random.default_rng(11)
    for offset in ((0.0, 0.0), (0.31e-6, 0.17e-6), (0.52e-6, 0.44e-6), (0.77e-6, 0.83e-6)):
        c = (30e-6 + offset[0], 25e-6 + offset[1])
        vel = lamb_oseen_field(pos, [(c[0], c[1], rc, 40.0, 1)],
                               background=MOVING["translation"], width=WIDTH)
        vel[:, 0] += MOVING["shear"] * (pos[:, 1] - c[1])
        vel += rng.normal(0, 2.0, vel.shape)
        local, lab = rim_speeds(pos, vel, c, rv, WIDTH)
        assert local == pytest.approx(local_known, abs=2.0), offset
        assert lab == pytest.approx(lab_known, abs=2.0), offset


def test_rim_speeds_of_the_detected_vortices():
    """Through the detector (find_vortices): each vortex of VORTICES alone (the others' far
    fields would add to its lab reading) in a uniform flow of (20, -89) m/s, faster than its
    swirl, with 2 m/s of noise; the fit is exact there, so the rim speeds about the fitted
    centre and radius are the known ones of rim_average within 2 m/s (as above), both senses of
    rotation, and r_v down to 1.7 um (a rim ring [1, 2) um of >= 6 elements). Slip caught: the
    lab reading taken in the local frame (or the reverse)."""
    for k, (x0, y0, rc, vmax, sign) in enumerate(VORTICES):
        pos, vel = lattice_flow([VORTICES[k]], background=(20.0, -89.0), seed=k)
        found, _, _, _ = find_vortices(pos, vel, 0.0, WIDTH, -0.5e-6,
                                       pos[:, 1].max() + 1e-6, min_vtheta=5.0)
        f, _ = match(found, x0, y0)
        rv = f["radius"]
        assert f["rim_speed_local"] == pytest.approx(rim_average(rc, vmax, rv), abs=2.0)
        assert f["rim_speed_lab"] == pytest.approx(
            rim_average(rc, vmax, rv, translation=(20.0, -89.0)), abs=2.0)


@pytest.fixture(scope="module")
def waxing_run(tmp_path_factory):
    """A dump of 6 frames with one vortex (r_c 3 um) whose peak v_theta is 0, 20, 40, 30, 15, 0
    m/s in frames 0-5, in a uniform flow (0, -89) m/s (the wall frame ahead of a front: the
    lab reading sees it), noise 1 m/s."""
    path = tmp_path_factory.mktemp("waxing_run")
    pos = hex_lattice(60, 30)
    rng = np.random.default_rng(8)
    frames = []
    for k, vmax in enumerate((0.0, 20.0, 40.0, 30.0, 15.0, 0.0)):
        vs = [(30e-6, 25e-6, 3e-6, vmax, 1)] if vmax else []
        vel = lamb_oseen_field(pos, vs, background=(0.0, -89.0), width=WIDTH)
        vel += rng.normal(0, 1.0, vel.shape)
        frames.append((k * 50, {"x": pos[:, 0], "y": pos[:, 1], "vx": vel[:, 0],
                                "vy": vel[:, 1]}))
    write_dump(path / "dump.lammpstrj.gz", frames, (0, WIDTH, -0.5e-6, pos[:, 1].max() + 1e-6))
    write_run_json(path / "run.json", v=89.0, dt=1e-11, dump_every=50, width=WIDTH,
                   y_wall=-1.0e-6, **MATERIAL_KEYS)
    return path


def test_speeds_over_the_vortex_lifetime(waxing_run):
    """R3's readings over a vortex's lifetime: the snapshot at frame 1 (0.5 ns, v_theta 20 m/s)
    carries the largest of its track (frames 1-4, peak 40 m/s at frame 2): the fitted v_theta
    within 10 % (the module's fit tolerance), the local rim speed within 2 m/s of the known 40
    m/s reading (rim_average), the lab one within 3 m/s of the known reading of the vortex in
    the 89 m/s flow; at the snapshot's own frame the readings of the 20 m/s vortex. Slips
    caught: the track's first or snapshot frame taken instead of its largest, the smallest
    instead of the largest (a snapshot value of 20 m/s either way)."""
    run = RunDir(waxing_run)
    va = Vortices(run.frames, run.params, run.reference, time_of_interest=0.5e-9,
                  workers=1).run()
    assert list(va.results.count) == [0, 1, 1, 1, 1, 0]
    s = va.summary()["snapshot"][0]
    rv = LAMB_OSEEN_RMAX * 3e-6
    assert s["track_frames"] == 4
    assert s["v_theta"] == pytest.approx(20.0, rel=0.1)
    assert s["rim_speed_local"] == pytest.approx(rim_average(3e-6, 20.0, rv), abs=2.0)
    assert s["track_v_theta"] == pytest.approx(40.0, rel=0.1)
    assert s["track_rim_speed_local"] == pytest.approx(rim_average(3e-6, 40.0, rv), abs=2.0)
    assert s["track_rim_speed_lab"] == pytest.approx(
        rim_average(3e-6, 40.0, rv, translation=(0.0, -89.0)), abs=3.0)


# ---------------------------------------------------------------------------------------------
# R4: the size of the largest vortices per frame (lammps-pkg-dm2/doc/model.md §8, R4)


def test_largest_three_per_frame_and_their_median():
    """Synthetic detections of known diameters (um) in six frames, the front inside in frames
    1-4: frame 1 (10, 8, 6, 1, 1) -> the 3 largest average 8; frame 2 (12, 2) -> fewer than
    3, all of them: 7; frame 3 (15, 15, 15, 15) -> 15; frame 4 none; frames 0 (20) and 5 (30,
    30, 30) with the front outside. The median over frames 1-3: 8 um, from 3 frames. Slips it
    catches (each tried; the median each would give): the 2 or the 4 largest (9, 7), the 3
    smallest (7), the mean over the frames instead of the median (10), frames with the front
    outside counted (15), frames with fewer than 3 vortices left out (11.5), a frame without a
    vortex counted as 0 (7.5)."""
    from dm2tools.analysis.vortices import largest_diameter, largest_per_frame

    det = {0: [20], 1: [10, 8, 6, 1, 1], 2: [12, 2], 3: [15, 15, 15, 15], 5: [30, 30, 30]}
    frame = np.array([f for f, ds in det.items() for _ in ds])
    diameter = np.array([d for ds in det.values() for d in ds], dtype=float) * 1e-6
    rng = np.random.default_rng(2)
    order = rng.permutation(len(frame))                 # detections in no particular order
    per = largest_per_frame(frame[order], diameter[order], 6)
    np.testing.assert_allclose(per, np.array([20, 8, 7, 15, np.nan, 30]) * 1e-6)
    inside = np.array([False, True, True, True, True, False])
    median, n = largest_diameter(per, inside)
    assert median == pytest.approx(8e-6) and n == 3


def test_front_inside_follows_the_front(tmp_path):
    """front_inside on a plane front moving at a known speed (synthetic.step_front_run: U_s
    4000 m/s, 30 rows of a 52 um specimen): inside from the frame where the front has left the
    impact end until it is within 2 cells of the free surface, as ShockFront's ``inside``."""
    from dm2tools.analysis.front import ShockFront
    from dm2tools.analysis.vortices import front_inside
    from dm2tools.synthetic import step_front_run

    path = step_front_run(tmp_path / "front", nframes=30, wobble=0.0)
    run = RunDir(path)
    sf = ShockFront(run.frames, run.params, run.reference).run()
    got = [front_inside(run.reference, run.frames.frame(i, run.params), run.params.v)
           for i in range(len(run.frames))]
    assert got == list(sf.results.inside)
    assert any(got) and not all(got)
