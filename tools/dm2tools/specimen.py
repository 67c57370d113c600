"""The geometry of a specimen's data file: how far the grains' own lattices are stretched.

A specimen written by ``build_polycrystal.in`` (``write_data``) holds each element's position
and, in the section of ``fix props all property/atom mol temperature``, its grain (molecule
ID). :func:`lattice_stretch` takes the pairs of elements of one grain closer than ``1.01 d``
(the nearest neighbours of the grain's hexagonal lattice, ``d`` the element diameter) and
gives the distribution of their distance ``r/d``: its mean, and the fractions beyond
``1.005 d`` (half-way from ``d`` to copper's ``rmax`` = 1.01 d) and ``1.009 d`` (a thousandth
of d from breaking). An unloaded specimen whose grains are at rest at their natural spacing
has a mean ``r/d`` of 1 to the residual strain (~1e-4 for 0.05 GPa: copper's lattice
modulus is ~1.4e11 Pa), and next to no pair beyond ``1.005 d``.

Geometry alone: nothing here needs LAMMPS (``dm2 specimen FILE.data``).
"""

import json
import sys

import numpy as np
from scipy.spatial import cKDTree

#: the pairs taken: same grain, r < NEAR d (nearest neighbours; the second shell is at 1.73 d)
NEAR = 1.01
#: the reported thresholds of r/d
BEYOND = (1.005, 1.009)


def read_data(path):
    """Positions (m), grain IDs, diameter (m) and the periodic x extent of a 2D data file.

    Returns ``(xy (n, 2), mol (n,), d, (xlo, xhi))``; the molecule IDs come from the section
    of ``fix props`` (``props # mol temperature``) that ``build_polycrystal.in`` writes.
    """
    lines = open(path).read().splitlines()
    xlo = xhi = None
    atoms = {}
    mol = {}
    i = 0
    n = len(lines)
    while i < n:
        s = lines[i].strip()
        if s.endswith("xlo xhi"):
            xlo, xhi = (float(t) for t in s.split()[:2])
        head = s.split("#")[0].strip()
        if head in ("Atoms", "props") and i + 1 < n:
            section = head
            if section == "Atoms" and "sphere" not in s:
                raise ValueError(f"{path}: Atoms section is '{s}', need atom_style sphere")
            if section == "props" and "mol" not in s.split("#", 1)[-1].split():
                raise ValueError(f"{path}: section '{s}' holds no mol column")
            cols = s.split("#", 1)[-1].split() if section == "props" else None
            i += 2
            while i < n and lines[i].strip():
                t = lines[i].split()
                if section == "Atoms":   # id type diameter density x y z [ix iy iz]
                    atoms[int(t[0])] = (float(t[2]), float(t[4]), float(t[5]))
                else:
                    mol[int(t[0])] = int(float(t[1 + cols.index("mol")]))
                i += 1
            continue
        i += 1
    if not atoms:
        raise ValueError(f"{path}: no Atoms section")
    if not mol:
        raise ValueError(f"{path}: no molecule IDs (section 'props # mol ...' of fix props)")
    if xlo is None:
        raise ValueError(f"{path}: no 'xlo xhi' line")
    ids = np.array(sorted(atoms))
    a = np.array([atoms[k] for k in ids])
    diam = np.unique(a[:, 0])
    if diam.size != 1:
        raise ValueError(f"{path}: elements of {diam.size} diameters; the lattice has one")
    return a[:, 1:3], np.array([mol[k] for k in ids]), float(diam[0]), (xlo, xhi)


def lattice_stretch(xy, mol, d, xbox, near=NEAR, beyond=BEYOND):
    """The distances r/d of the same-grain pairs closer than ``near d`` (periodic in x)."""
    xlo, xhi = xbox
    lx = xhi - xlo
    p = np.column_stack([(xy[:, 0] - xlo) % lx, xy[:, 1] - xy[:, 1].min()])
    ly = p[:, 1].max() + 2.0 * near * d     # no periodic image in y
    tree = cKDTree(p, boxsize=[lx, ly])
    pairs = tree.query_pairs(near * d, output_type="ndarray")
    same = mol[pairs[:, 0]] == mol[pairs[:, 1]]
    pairs = pairs[same]
    dxy = p[pairs[:, 0]] - p[pairs[:, 1]]
    dxy[:, 0] -= lx * np.round(dxy[:, 0] / lx)
    r = np.hypot(dxy[:, 0], dxy[:, 1]) / d
    out = {"pairs": int(r.size), "near_d": near, "mean_r_over_d": float(r.mean()),
           "median_r_over_d": float(np.median(r)),
           "max_r_over_d": float(r.max())}
    for b in beyond:
        out[f"fraction_beyond_{b:g}d"] = float(np.mean(r > b))
    return out, r


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help"):
        print("usage: dm2 specimen FILE.data [FILE.data ...]\n"
              "the same-grain pairs within 1.01 d of each specimen: mean r/d, fractions "
              "beyond 1.005 d and 1.009 d (JSON, one object per file)")
        return 0 if argv else 2
    for path in argv:
        stats, _ = lattice_stretch(*read_data(path))
        print(json.dumps({"file": path, **stats}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
