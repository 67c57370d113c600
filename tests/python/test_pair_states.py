"""The state of each pair from compute pair/local p1 p2 p3 (PairDM2::single's svector).

p1 = linked, p2 = touching (unlinked, r <= r0), p3 = open (unlinked, r0 < r < cutoff): exactly
one is 1 for every listed pair. Four pairs of elements at rest, far apart from each other, in
known states: two links (one compressed, one stretched: p1 does not follow the distance), made
by link/init at the first run; then, added after it (link/init is applied once), an unlinked
pair in contact and one beyond r0 but inside the cutoff.
"""

import numpy as np

from dm2decks import ALPHA, CN, D, MASS, RMAX, RMIN

# (x of the first element, distance, expected (p1, p2, p3)); pairs 10 r0 apart along x
FIRST = [(0.0, 0.97 * D, (1, 0, 0)),      # link, compressed
         (10 * D, 1.004 * D, (1, 0, 0))]  # link, stretched (r > r0)
LATER = [(20 * D, 0.95 * D, (0, 1, 0)),   # unlinked contact, touching
         (30 * D, 1.05 * D, (0, 0, 1))]   # unlinked, open: r0 < r < cutoff 1.1 r0


def atoms(pairs):
    return "".join(f"create_atoms 1 single {x} 0 0 units box\n"
                   f"create_atoms 1 single {x + r} 0 0 units box\n" for x, r, _ in pairs)


def test_pair_local_reports_linked_touching_open(make_lammps):
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

    lmp = make_lammps()
    lmp.commands_string(
        "units si\ndimension 2\nboundary f f p\natom_style sphere\natom_modify map array\n"
        "comm_modify vel yes\n"
        "region box block -2e-6 34e-6 -2e-6 2e-6 -0.5e-6 0.5e-6\ncreate_box 1 box\n"
        + atoms(FIRST)
        + f"set type 1 mass {MASS}\nset type 1 diameter {D}\n"
        f"pair_style dm2 {1.1 * D} link/init {1.005 * D}\n"
        f"pair_coeff 1 1 {ALPHA} 1 2 {D} {RMIN} {RMAX} {CN}\n"
        "neighbor 2.0e-7 bin\nneigh_modify delay 0 every 1 check yes\n"
        "fix nve all nve/sphere disc\nfix 2d all enforce2d\n"
        "compute dm2 all pair dm2\nthermo_style custom step c_dm2[4]\n"
        "run 0\n"
        + atoms(LATER)
        + f"set type 1 mass {MASS}\nset type 1 diameter {D}\n"
        "compute pl all pair/local dist force p1 p2 p3\n"
        "compute ids all property/local patom1 patom2\n"
        "run 0\n")
    pl = np.array(lmp.numpy.extract_compute("pl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY))
    ids = np.array(lmp.numpy.extract_compute("ids", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)).astype(int)
    assert lmp.extract_compute("dm2", 0, 1)[3] == 2.0, "link/init must have made the 2 links"

    pairs = FIRST + LATER
    assert pl.shape == (len(pairs), 5), pl
    flags = pl[:, 2:5]
    # exactly one state per pair
    assert np.all(np.isin(flags, (0.0, 1.0)))
    assert np.array_equal(flags.sum(axis=1), np.ones(len(pairs)))
    for row, (a, b) in zip(pl, ids):
        k = (min(a, b) - 1) // 2    # atoms 2k+1, 2k+2 make pair k
        assert max(a, b) == min(a, b) + 1 and min(a, b) % 2 == 1, (a, b)
        _, r, expected = pairs[k]
        assert abs(row[0] - r) < 1e-12 * D, (k, row[0], r)
        assert tuple(row[2:5]) == expected, (k, r / D, row)
        if expected[2]:
            assert row[1] == 0.0    # an open pair exerts no force
        elif r < D:
            assert row[1] > 0.0     # compressed: repulsive
    assert sorted((min(a, b) - 1) // 2 for a, b in ids) == list(range(len(pairs)))
