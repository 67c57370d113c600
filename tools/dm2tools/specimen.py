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
import math
import sys
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

#: the pairs taken: same grain, r < NEAR d (nearest neighbours; the second shell is at 1.73 d)
NEAR = 1.01
#: the reported thresholds of r/d
BEYOND = (1.005, 1.009)


def read_data(path):
    """(box, atoms) of a write_data file: box = dict(xlo, xhi, ylo, yhi, zlo, zhi); atoms = dict
    of arrays id, x, y, z, diameter, mol (mol from the `props` section, 0 if there is none),
    sorted by id."""
    lines = Path(path).read_text().splitlines()
    box = {}
    natoms = None
    sections = {}
    i = 0
    while i < len(lines):
        line = lines[i].split("#")[0].strip()
        words = line.split()
        if len(words) == 2 and words[1] == "atoms":
            natoms = int(words[0])
        elif len(words) == 4 and words[2:] == ["xlo", "xhi"]:
            box["xlo"], box["xhi"] = float(words[0]), float(words[1])
        elif len(words) == 4 and words[2:] == ["ylo", "yhi"]:
            box["ylo"], box["yhi"] = float(words[0]), float(words[1])
        elif len(words) == 4 and words[2:] == ["zlo", "zhi"]:
            box["zlo"], box["zhi"] = float(words[0]), float(words[1])
        elif len(words) == 1 and natoms is not None and words[0][0].isalpha():
            rows = [lines[k].split() for k in range(i + 2, i + 2 + natoms)]
            sections[words[0]] = rows
            i += 1 + natoms
        i += 1
    if "Atoms" not in sections:
        raise ValueError(f"{path}: no Atoms section")
    a = np.array(sections["Atoms"], dtype=float)
    # Atoms # sphere: id type diameter density x y z [ix iy iz]
    order = np.argsort(a[:, 0])
    a = a[order]
    atoms = {"id": a[:, 0].astype(int), "diameter": a[:, 2], "x": a[:, 4], "y": a[:, 5],
             "z": a[:, 6]}
    if "props" in sections:
        p = np.array(sections["props"], dtype=float)
        p = p[np.argsort(p[:, 0])]
        assert np.array_equal(p[:, 0].astype(int), atoms["id"]), "props IDs do not match Atoms"
        atoms["mol"] = p[:, 1].astype(int)
    else:
        atoms["mol"] = np.zeros(len(a), dtype=int)
    return box, atoms


def specimen_arrays(path):
    """Positions (n, 2), grain IDs, the element diameter and the periodic x extent of a 2D
    specimen data file (:func:`read_data`), for :func:`lattice_stretch`; a file without the
    grains' molecule IDs, or with elements of several diameters, is refused."""
    box, atoms = read_data(path)
    if not atoms["mol"].any():
        raise ValueError(f"{path}: no molecule IDs (section 'props # mol ...' of fix props)")
    diam = np.unique(atoms["diameter"])
    if diam.size != 1:
        raise ValueError(f"{path}: elements of {diam.size} diameters; the lattice has one")
    return (np.column_stack([atoms["x"], atoms["y"]]), atoms["mol"], float(diam[0]),
            (box["xlo"], box["xhi"]))


def face_offsets(box, atoms, d=None):
    """The impact face: over columns ~2 d wide (floor(width / 2d) of them), the height of each
    column's lowest element centre above the specimen's lowest (m); 0 everywhere for a face
    that is a plane. ``d`` the element diameter (default the file's)."""
    d = float(np.max(atoms["diameter"])) if d is None else d
    width = box["xhi"] - box["xlo"]
    nb = int(math.floor(width / (2.0 * d) + 1e-9))
    col = np.minimum(np.floor((atoms["x"] - box["xlo"]) / width * nb).astype(int), nb - 1)
    return np.array([atoms["y"][col == k].min() for k in range(nb)]) - atoms["y"].min()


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
              "beyond 1.005 d and 1.009 d; the impact face's flatness, the mean and largest "
              "height of the lowest element of ~2 d columns above the lowest (JSON, one "
              "object per file)")
        return 0 if argv else 2
    for path in argv:
        stats, _ = lattice_stretch(*specimen_arrays(path))
        face = face_offsets(*read_data(path))
        print(json.dumps({"file": str(path), **stats, "face_mean_m": float(face.mean()),
                          "face_max_m": float(face.max())}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
