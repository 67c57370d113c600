"""The 3D polycrystal (inputs/build_polycrystal_3d.in) and the 3D impact (impact.in -var dim 3).

- the builder reaches its target density within its tolerance (n_elm / N of the unloaded
  specimen, N = its volume over d^3/sqrt(2)), recomputed here from the data file;
- grain orientations are uniform on SO(3): the lattice of every placed grain is the rotation
  the deck drew (measured from its elements), those rotations have the rotation-angle
  distribution of the uniform (Haar) measure, and the lab axes seen in the grains' crystal
  frames are uniform on the sphere (Kolmogorov-Smirnov tests, with a power check);
- a short 3D impact: the total momentum changes only by the wall's impulse, no element is lost,
  the energy balance holds.

One small build (SMALL, ~1 min on 2 ranks) is shared by the tests of this module.
"""

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from dm2tools import lammpsbin

REPO = Path(__file__).resolve().parents[2]
DECK = REPO / "inputs" / "build_polycrystal_3d.in"
sys.path.insert(0, str(REPO / "tools"))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from plot_specimen import read_data  # noqa: E402
from test_polycrystal import ks_uniform  # noqa: E402
from dm2decks import run_deck  # noqa: E402

D = 1.0e-6
VE = D ** 3 / math.sqrt(2.0)                 # volume of one element in a dense FCC packing
SMALL = {"width": "12e-6", "length": "18e-6", "seed": "2468"}


@pytest.fixture(scope="module")
def small3d(lmp, dm2_env, tmp_path_factory):
    """The small 3D specimen, built once on 2 ranks: folder, summary, data."""
    work = tmp_path_factory.mktemp("polycrystal3d_small")
    screen = run_deck(lmp, dm2_env, work, DECK, dict(SMALL, prefix="small"), np_=2)
    summary = json.loads((work / "small_summary.json").read_text())
    box, atoms = read_data(work / "small.data")
    return {"dir": work, "screen": screen, "summary": summary, "box": box, "atoms": atoms}


@pytest.fixture(scope="module")
def placed3d(lmp, dm2_env, tmp_path_factory):
    """Placements only (stop_after place, no compaction) of the default size, three seeds:
    (box, atoms, grains table) each, ~140 grains each."""
    out = []
    for seed in (21, 22, 23):
        work = tmp_path_factory.mktemp(f"polycrystal3d_place{seed}")
        run_deck(lmp, dm2_env, work, DECK, {"seed": seed, "prefix": "p", "stop_after": "place"})
        box, atoms = read_data(work / "p.data")
        out.append((box, atoms, np.loadtxt(work / "p_grains.txt", ndmin=2)))
    return out


# ---------------------------------------------------------------------------------------------
# density


def mean_surface_height(box, atoms):
    """Height between the mean top and bottom surfaces, as the deck defines it: floor(lx / 2d) x
    floor(lz / 2d) columns of equal size; per column the highest and the lowest element centre;
    the difference of their means, + d."""
    lx, lz = box["xhi"] - box["xlo"], box["zhi"] - box["zlo"]
    nx, nz = int(math.floor(lx / (2.0 * D) + 1e-9)), int(math.floor(lz / (2.0 * D) + 1e-9))
    ix = np.minimum(np.floor((atoms["x"] - box["xlo"]) / lx * nx).astype(int), nx - 1)
    iz = np.minimum(np.floor((atoms["z"] - box["zlo"]) / lz * nz).astype(int), nz - 1)
    col = ix * nz + iz
    y = atoms["y"]
    top = [y[col == k].max() for k in range(nx * nz)]
    bottom = [y[col == k].min() for k in range(nx * nz)]
    return float(np.mean(top) - np.mean(bottom) + D)


def test_builds_to_target_density(small3d):
    """Unloaded density = the deck's target within the deck's tolerance (its defaults, read
    from the deck's report): n_elm (d^3/sqrt 2) over width x depth x mean-surface height,
    recomputed from the data file, equal to the report's to 1e-6."""
    s, box, atoms = small3d["summary"], small3d["box"], small3d["atoms"]
    n = len(atoms["id"])
    lx, lz = box["xhi"] - box["xlo"], box["zhi"] - box["zlo"]
    density = n * VE / (lx * lz * mean_surface_height(box, atoms))
    assert n == s["n_elements"]
    assert density == pytest.approx(s["density_unloaded"], rel=1e-6)
    assert abs(density - s["target"]) <= s["tol"] + 1e-12, f"unloaded density {density:.4f}"
    assert s["density_compacted"] > density, "no spring-back: was it unloaded?"
    # a 3D specimen, periodic in x and z, sitting on y = 0
    assert np.ptp(atoms["z"]) > 0.5 * lz
    assert atoms["y"].min() == pytest.approx(0.5 * D, abs=1e-12)


def test_summary_reports(small3d):
    """The end-of-build report: grains, elements per grain, links, residual stress."""
    s = small3d["summary"]
    assert s["dimension"] == 3
    assert s["n_grains"] == len(np.unique(small3d["atoms"]["mol"]))
    assert s["elements_per_grain"] == pytest.approx(s["n_elements"] / s["n_grains"])
    assert 0 < s["gb_links"] < s["links"]
    assert 0 < s["n_gb_elements"] < s["n_elements"]
    assert s["n_elements_unlinked"] == 0
    for kind in ("eq1", "virial"):
        assert s[f"{kind}_gb_pressure_min_GPa"] <= s[f"{kind}_gb_pressure_max_GPa"]
        assert 0 < s[f"{kind}_gb_stress_rms_GPa"] < math.inf
    # unloaded: the mean stresses are small next to the local ones
    for c in ("xx", "yy", "zz"):
        assert abs(s[f"mean_p{c}_Pa"]) < 0.05e9, c
    assert "build_polycrystal_3d summary" in small3d["screen"]


# ---------------------------------------------------------------------------------------------
# orientations


def quat_matrix(q):
    """Rotation matrix of the unit quaternion (w, x, y, z)."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def grain_frames(box, atoms):
    """{grain: 3x3 matrix whose columns are three orthogonal cube axes of its FCC lattice},
    measured from the elements: the second-neighbour vectors (length sqrt(2) d) of an FCC
    lattice are its <100> directions. Defined up to the 24 rotations of the cube."""
    lx, lz = box["xhi"] - box["xlo"], box["zhi"] - box["zlo"]
    frames = {}
    for g in np.unique(atoms["mol"]):
        sel = atoms["mol"] == g
        p = np.c_[atoms["x"][sel], atoms["y"][sel], atoms["z"][sel]]
        dr = p[None, :, :] - p[:, None, :]
        dr[..., 0] -= lx * np.round(dr[..., 0] / lx)
        dr[..., 2] -= lz * np.round(dr[..., 2] / lz)
        r = np.linalg.norm(dr, axis=-1)
        u = dr[np.abs(r - math.sqrt(2.0) * D) < 1e-3 * D]
        u = u / np.linalg.norm(u, axis=1)[:, None]
        u1 = u[0]
        u2 = u[np.argmax(np.abs(u @ u1) < 0.1)]
        frames[int(g)] = np.c_[u1, u2, np.cross(u1, u2)]
    return frames


def test_lattice_orientation_is_the_placed_rotation(placed3d):
    """Each grain's lattice, measured from its elements, is the deck's rotation R(q) of the
    cube: R(q)^T F is one of the 24 signed permutation matrices of determinant 1, within 1e-6
    (placement only: rotation and translation, no deformation); the quaternions are unit."""
    for box, atoms, grains in placed3d:
        frames = grain_frames(box, atoms)
        assert len(frames) == len(grains)
        for row in grains:
            q = row[5:9]
            assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-12) and q[0] >= 0
            m = quat_matrix(q).T @ frames[int(row[0])]
            perm = np.round(m)
            assert np.max(np.abs(m - perm)) < 1e-6, (row[0], m)
            assert np.allclose(np.abs(perm).sum(axis=0), 1) and round(np.linalg.det(perm)) == 1
            assert int(row[-1]) == np.sum(atoms["mol"] == row[0])


def angle_cdf(w):
    """CDF of the rotation angle w in [0, pi] of a rotation uniform on SO(3) (Haar measure:
    density (1 - cos w) / pi)."""
    return (w - np.sin(w)) / math.pi


def ks_against(cdf_values):
    """KS test of samples already mapped through their null CDF (uniform on [0, 1) if null)."""
    return ks_uniform(cdf_values, 0.0, 1.0)


def axis_components(frames, rng):
    """For each grain and each lab axis e (x, y, z): |n_i| with n = F^T e (the lab axis in the
    crystal frame) and i drawn uniformly from {1, 2, 3} independently of the grain. F is known
    only up to the cube's rotations, which permute and flip the components of n, so |n_i| of a
    random i has the distribution of |n_1|; for F uniform on SO(3), n is uniform on the sphere
    and |n_1| is uniform on [0, 1] (Archimedes). Three arrays of len(frames)."""
    f = np.array([frames[g] for g in sorted(frames)])
    pick = rng.integers(0, 3, size=(len(f), 3))
    out = []
    for k in range(3):
        n = f[:, k, :]                        # row k of F = (F^T e_k) components
        out.append(np.abs(n[np.arange(len(f)), pick[:, k]]))
    return out


def haar_or_not(n, rng, uniform_angle=False):
    """n rotation matrices: uniform on SO(3) (normalised 4D normal quaternions), or the common
    wrong recipe (uniform axis, angle uniform in [0, pi]) for the power check."""
    if not uniform_angle:
        q = rng.normal(size=(n, 4))
        q /= np.linalg.norm(q, axis=1)[:, None]
    else:
        axis = rng.normal(size=(n, 3))
        axis /= np.linalg.norm(axis, axis=1)[:, None]
        w = rng.uniform(0.0, math.pi, size=n)
        q = np.c_[np.cos(w / 2), np.sin(w / 2)[:, None] * axis]
    return np.array([quat_matrix(x) for x in q])


def test_orientations_uniform_on_so3(placed3d):
    """Uniform on SO(3), four KS tests over the ~420 grains of three placements, each p > 1e-3
    (family-wise false-failure rate of a correct deck <= 4e-3):
    (1) the drawn rotation angle w = 2 acos(qw) against the Haar CDF (w - sin w) / pi;
    (2-4) for the lab x, y and z axes, their components in the measured crystal frames
    (axis_components) against uniform [0, 1].
    Power check: the same four tests on as many rotations of the wrong recipe (uniform axis,
    uniform angle) reject it, the smallest p < 1e-6 (a Haar sample of that size passes)."""
    rng = np.random.default_rng(20240611)
    frames, angles = {}, []
    for k, (box, atoms, grains) in enumerate(placed3d):
        for g, f in grain_frames(box, atoms).items():
            frames[(k, g)] = f
        angles.extend(2.0 * np.arccos(np.clip(grains[:, 5], -1.0, 1.0)))
    angles = np.array(angles)
    n = len(angles)
    assert n >= 300
    # the table's angle column is the same angle, in degrees
    table_deg = np.concatenate([grains[:, 9] for _, _, grains in placed3d])
    assert np.allclose(np.degrees(angles), table_deg, atol=1e-9)

    def pvalues(frames_, angles_):
        ps = [ks_against(angle_cdf(angles_))[1]]
        ps += [ks_uniform(c, 0.0, 1.0)[1] for c in axis_components(frames_, rng)]
        return ps

    ps = pvalues(frames, angles)
    assert min(ps) > 1e-3, f"orientations not uniform on SO(3): p = {ps}"
    # power: the wrong recipe of the same size is rejected, a Haar sample is not
    for wrong, expect in ((True, "reject"), (False, "pass")):
        mats = haar_or_not(n, rng, uniform_angle=wrong)
        w = np.arccos(np.clip((np.trace(mats, axis1=1, axis2=2) - 1.0) / 2.0, -1.0, 1.0))
        p_sim = pvalues({i: m for i, m in enumerate(mats)}, w)
        if expect == "reject":
            assert min(p_sim) < 1e-6, f"the tests cannot tell a non-uniform set: p = {p_sim}"
        else:
            assert min(p_sim) > 1e-3, f"a Haar sample failed: p = {p_sim}"


# ---------------------------------------------------------------------------------------------
# the 3D impact


def test_impact_3d_momentum_and_no_loss(small3d, lmp, dm2_env):
    """A 10 ns 3D impact at 89 m/s on 2 ranks (impact.in -var dim 3) on the small specimen: the
    specimen's momentum changes only by the wall's impulse (sum of the forces on the frozen wall
    elements over the steps), to 1e-4 of the initial momentum (the rectangle-rule sum differs
    from velocity Verlet's trapezoid by half a step of the last force); every element is still
    there (lost atoms are an error in the deck, and the count is checked here); kinetic +
    potential + thermal stays within 1e-3 of the initial kinetic energy; the run wrote the 3D
    dump columns. dt = 1e-11 s, which pair dm2 warns is 0.49 of its damping bound in 3D:
    the energy balance is the check that it is stable (measured: 1.5e-5 of KE0)."""
    work = small3d["dir"]
    out = work / "impact3d"
    run_deck(lmp, dm2_env, work / "impact_log", REPO / "inputs" / "impact.in",
             {"dim": 3, "v": 89, "specimen": work / "small", "out": out, "tend": "10e-9",
              "dump_ns": "5"}, np_=2, cwd=REPO / "inputs")
    log = (out / "log.lammps").read_text()
    assert "building the specimen" not in log
    vals = [l.split() for l in log.splitlines() if l.startswith("MOMENTUM")]
    assert vals, "no MOMENTUM line"
    p0, p1, impulse = (float(x) for x in vals[-1][1:4])
    # the wall has stopped most of the specimen: the fraction is ~U_s t / L, and a front at half
    # copper's sound speed crosses 20 um in 10 ns, more than the ~18 um specimen (measured 0.93)
    assert impulse > 0.5 * abs(p0), "the wall took little momentum: was there an impact?"
    assert abs((p1 - p0) - impulse) < 1e-4 * abs(p0), (p0, p1, impulse)
    meta = json.loads((out / "run.json").read_text())
    assert meta["dim"] == 3 and meta["n_elements"] == small3d["summary"]["n_elements"]
    frames = lammpsbin.whole_frames(out / "dump.bin")
    counts = {fr.natoms for fr in frames}
    nwall = counts.pop()
    assert not counts, "the number of atoms in the dump changed"
    cols = frames[0].columns
    assert cols[:12] == ["id", "mol", "type", "x", "y", "z", "vx", "vy", "vz", "omegax",
                         "omegay", "omegaz"]
    assert cols[13:23] == ["sxx", "sxy", "sxz", "syx", "syy", "syz", "szx", "szy", "szz",
                           "press"]
    assert nwall > meta["n_elements"]
    text = (out / "energy.txt").read_text().splitlines()
    rows = np.array([[float(x) for x in l.split()] for l in text if not l.startswith("#")])
    e = rows[:, 6]
    assert np.max(np.abs(e - e[0])) < 1e-3 * rows[0, 2]
