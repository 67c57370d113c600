"""dm2tools.specimen: the stretch of the grains' lattices, read from a data file.

Known answers: two grains of a hexagonal lattice of spacing s d written as a LAMMPS data file
(the layout of build_polycrystal.in's write_data): every same-grain nearest-neighbour pair is
at s d, so the mean r/d is s to round-off, and the fractions beyond 1.005 d and 1.009 d are 0
or 1 by where s lies. Pairs of two grains (at 1 d across the boundary here) are not counted.
"""
import numpy as np
import pytest

from dm2tools import specimen

D = 1e-6


def write_lattice(path, s, nx=24, ny=20, lift_from=None, lift=0.004):
    """A periodic hexagonal lattice of spacing s*D, nx columns (x) and ny rows: grain 1 a band
    in the middle, grain 2 the rest (across the periodic seam: a slip in the periodic wrap of
    x shows in its pairs); the rows from lift_from on moved up by lift*D."""
    a = s * D
    pts, mol = [], []
    for j in range(ny):
        for i in range(nx):
            x = (i + 0.5 * (j % 2)) * a
            y = j * a * np.sqrt(3) / 2 + (lift * D if lift_from is not None and j >= lift_from else 0)
            pts.append((x, y))
            mol.append(1 if nx // 4 <= i < 3 * nx // 4 else 2)
    lx = nx * a
    with open(path, "w") as f:
        f.write("LAMMPS data file via write_data, test\n\n")
        f.write(f"{len(pts)} atoms\n1 atom types\n\n")
        f.write(f"0 {float(lx)!r} xlo xhi\n-1e-6 {float(ny * a + 1e-6)!r} ylo yhi\n-5e-7 5e-7 zlo zhi\n\n")
        f.write("Atoms # sphere\n\n")
        for k, (x, y) in enumerate(pts, 1):
            f.write(f"{k} 1 {D!r} 1.0 {float(x)!r} {float(y)!r} 0 0 0 0\n")
        f.write("\nprops # mol temperature\n\n")
        for k, m in enumerate(mol, 1):
            f.write(f"{k} {m} 300\n")
    return len(pts)


@pytest.mark.parametrize("s", [1.0, 1.003, 1.007])
def test_uniform_lattice(tmp_path, s):
    write_lattice(tmp_path / "a.data", s)
    stats, r = specimen.lattice_stretch(*specimen.specimen_arrays(tmp_path / "a.data"))
    assert np.allclose(r, s, rtol=1e-12, atol=0)     # round-off of positions of ~1e-5 m
    assert stats["fraction_beyond_1.005d"] == (1.0 if s > 1.005 else 0.0)
    assert stats["fraction_beyond_1.009d"] == 0.0


def test_pair_count_and_grains(tmp_path):
    """Every element has 6 neighbours; pairs across the two boundaries are left out. A slip that counted pairs of
    two grains, or dropped the periodic image, changes the count."""
    n = write_lattice(tmp_path / "a.data", 1.0)
    stats, _ = specimen.lattice_stretch(*specimen.specimen_arrays(tmp_path / "a.data"))
    ny = 20
    # horizontal: 24 per row (periodic); diagonal: 2 per element below the top row
    all_pairs = 3 * n - 2 * 24
    horizontal, diagonal = 24 * ny, 2 * 24 * (ny - 1)
    assert all_pairs == horizontal + diagonal
    # across the two boundaries: per row 2 horizontal pairs, per pair of rows 2 diagonal ones
    cross = 2 * ny + 2 * (ny - 1)
    assert stats["pairs"] == horizontal + diagonal - cross


def test_a_lifted_half_is_seen(tmp_path):
    """The rows from 8 on lifted by 0.004 d: the diagonal pairs between rows 7 and 8 are at
    sqrt(1/4 + (sqrt(3)/2 + 0.004)^2) d = 1.00347 d, every other pair at d. The fraction
    beyond 1.003 d is their share (2 x 24 less the 2 that cross a boundary), the mean moves by
    that share of the stretch. A slip in the distance (no periodic wrap in x, the wrong
    diameter) or in the grain test moves these."""
    write_lattice(tmp_path / "a.data", 1.0, lift_from=8)
    stats, r = specimen.lattice_stretch(*specimen.specimen_arrays(tmp_path / "a.data"))
    rs = np.sqrt(0.25 + (np.sqrt(3) / 2 + 0.004) ** 2)
    assert np.isclose(stats["max_r_over_d"], rs, rtol=1e-12)
    n_lifted = 2 * 24 - 2
    assert np.sum(r > 1.003) == n_lifted
    assert np.isclose(stats["mean_r_over_d"], 1 + n_lifted * (rs - 1) / r.size, rtol=1e-12)


def test_face_offsets(tmp_path):
    """The lattice's bottom row is a plane: every column's lowest element at 0. Without the
    bottom-row elements of the first 2 um column, that column's lowest is the next row, sqrt(3)/2
    d up: the largest offset is that, the mean that over the 12 columns (24 d / 2 d). A slip in
    the columns (their number, x not taken from xlo) or the reference height moves these."""
    write_lattice(tmp_path / "a.data", 1.0)
    box, atoms = specimen.read_data(tmp_path / "a.data")
    assert np.allclose(specimen.face_offsets(box, atoms), 0.0, atol=1e-18)
    keep = ~((atoms["y"] < 0.1 * D) & (atoms["x"] < 2 * D - 1e-9))
    cut = {k: v[keep] for k, v in atoms.items()}
    off = specimen.face_offsets(box, cut)
    assert off.size == 12
    assert np.isclose(off.max(), np.sqrt(3) / 2 * D, rtol=1e-12)
    assert np.isclose(off.mean(), np.sqrt(3) / 2 * D / 12, rtol=1e-12)


def test_data_without_molecules_is_refused(tmp_path):
    write_lattice(tmp_path / "a.data", 1.0)
    text = (tmp_path / "a.data").read_text().split("\nprops")[0]
    (tmp_path / "b.data").write_text(text)
    with pytest.raises(ValueError, match="no molecule IDs"):
        specimen.specimen_arrays(tmp_path / "b.data")
