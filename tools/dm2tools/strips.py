"""Strips: specimens made in Python to take the polycrystal's shock-speed deficit apart.

The default specimen (``inputs/build_polycrystal.in``: disks compacted to 95 % density) gives a
shock speed U_s about 30 % below copper's Hugoniot, to which alpha was calibrated on an aligned
single crystal. The strips here isolate what the polycrystal adds to the crystal, one step at a
time, each a periodic strip ``width`` (x) x ``length`` (y, the impact direction) of 1 um
elements on hexagonal lattices:

* ``single`` (c): one crystal whose nearest bond to x is at ``angle`` (0, 15, 30 deg; 30 deg
  has a bond along the impact, the calibration's orientation). The periodic width is a lattice
  vector (i, j) of the rotated lattice (:func:`lattice_vector`), so the crystal closes on itself
  across x with every spacing d;
* ``voronoi`` (a, b): a full-density polycrystal, Voronoi grains (periodic in x) of mean
  equivalent diameter ``dgrain``, each filled with its own randomly rotated and shifted lattice;
  of two elements of different grains closer than ``rmin_gap`` (0.9 d) one is removed
  (:func:`voronoi_polycrystal`). The deck links every grain-boundary contact;
* ``voids`` (e): the single crystal at 0 deg with circular voids (radii ``rvoid``) removed until
  ``fraction`` of its area is gone (:func:`cut_voids`).

:func:`write_data` writes a LAMMPS data file of such a strip (atom_style sphere, the molecule
IDs in the ``props`` section of ``fix props all property/atom mol temperature``);
``inputs/build_strip.in`` reads it, links it, settles it and writes ``PREFIX.restart`` and
``PREFIX_summary.json`` for ``inputs/impact.in``. ``dm2 strips`` (:func:`main`) builds every
strip, runs the impacts, analyses them and prints the tables (doc/polycrystal.md, "Strips").

Lengths are in metres, angles in degrees.
"""

import json
import math
import os
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

D = 1.0e-6
#: the area of one element in a dense hexagonal packing, (sqrt(3)/2) d^2
SQ3 = math.sqrt(3.0)


def element_area(d=D):
    return 0.5 * SQ3 * d * d


# ------------------------------------------------------------------------------------------
# the hexagonal lattice: a1 = d (1, 0), a2 = d (1/2, sqrt(3)/2)

def lattice_vector_angle(i, j):
    """Angle (deg) of the lattice vector i a1 + j a2 to a1."""
    return math.degrees(math.atan2(j * SQ3 / 2.0, i + j / 2.0))


def lattice_vector_length(i, j, d=D):
    """|i a1 + j a2| = d sqrt(i^2 + i j + j^2)."""
    return d * math.sqrt(i * i + i * j + j * j)


def bond_angle(phi):
    """The angle (deg, in [0, 30]) of the nearest bond of a lattice whose a1 is at ``phi`` to x:
    bonds repeat every 60 deg and a mirror x -> -x (which keeps the impact direction y and the
    periodic x) takes theta to -theta."""
    t = phi % 60.0
    return min(t, 60.0 - t)


def lattice_vector(angle, width, d=D, tol=0.08):
    """The lattice vector (i, j), i > 0 <= j, to lay along x for a crystal whose nearest bond to
    x is at ``angle`` (deg, 0-30), with its length within ``tol`` (relative) of ``width``: of
    those, the one of the angle nearest ``angle``, then the length nearest ``width``. The
    crystal's bond a1 is then at -angle(i, j) to x, its nearest bond at angle(i, j)."""
    best = None
    n = int(math.ceil(width * (1.0 + tol) / d)) + 1
    for i in range(1, n + 1):
        for j in range(0, i + 1):
            length = lattice_vector_length(i, j, d)
            if abs(length - width) > tol * width:
                continue
            a = lattice_vector_angle(i, j)
            key = (round(abs(a - angle), 9), abs(length - width))
            if best is None or key < best[0]:
                best = (key, (i, j))
    if best is None:
        raise ValueError(f"no lattice vector of length {width:g} m within {tol:.0%}")
    return best[1]


def rotation(phi):
    c, s = math.cos(math.radians(phi)), math.sin(math.radians(phi))
    return np.array([[c, -s], [s, c]])


def lattice_points(centre, radius, phi, offset=(0.0, 0.0), d=D):
    """Points of the hexagonal lattice of spacing d with a1 at ``phi`` (deg) to x, through the
    point ``offset`` (in lattice units of a1, a2, rotated with them) from the origin, within
    ``radius`` of ``centre``: (n, 2). Two grains of the same ``phi`` and ``offset`` are parts
    of one crystal."""
    rot = rotation(phi)
    basis = np.array([[1.0, 0.5], [0.0, 0.5 * SQ3]]) * d          # columns a1, a2
    u0, v0 = np.linalg.solve(basis, rot.T @ np.asarray(centre, dtype=np.float64))
    m = int(math.ceil(radius / d * 2.0 / SQ3)) + 2
    i, j = np.meshgrid(np.arange(-m, m + 1) + round(u0), np.arange(-m, m + 1) + round(v0),
                       indexing="ij")
    lat = np.column_stack([i.ravel() + offset[0], j.ravel() + offset[1]])
    pts = lat @ basis.T @ rot.T
    dc = pts - np.asarray(centre, dtype=np.float64)
    return pts[(dc * dc).sum(axis=1) <= radius * radius]


def single_crystal(ij, length, d=D):
    """A single crystal with the lattice vector ``ij`` = (i, j) along x: the periodic width is
    its length W = d sqrt(i^2 + i j + j^2) and the crystal closes on itself across x. Element
    centres with 0 <= x < W and d/2 <= y <= length - d/2, the lowest row at y = d/2.

    Returns dict x, y (arrays), width, phi (the angle of a1 to x), angle (of the nearest bond
    to x, :func:`bond_angle`), ij."""
    i, j = ij
    width = lattice_vector_length(i, j, d)
    phi = -lattice_vector_angle(i, j)
    rot = rotation(phi)
    # enumerate lattice points over a parallelogram that covers [0, W) x [0, length]
    span = int(math.ceil((width + length) / d * 2.0 / SQ3)) + 3
    a, b = np.meshgrid(np.arange(-span, span + 1), np.arange(-span, span + 1), indexing="ij")
    a, b = a.ravel(), b.ravel()
    local = np.column_stack([a + 0.5 * b, 0.5 * SQ3 * b]) * d
    pts = local @ rot.T
    # the x of a lattice point is a multiple of d^2 / (2 W): half-open [0, W) by a margin far
    # below that step, so that a point and its image one period away are never both kept
    eps = 1e-6 * d
    keep = (pts[:, 0] >= -eps) & (pts[:, 0] < width - eps)
    pts = pts[keep]
    pts[:, 0] = np.clip(pts[:, 0], 0.0, None)
    # the rows: keep a band of the right height starting at the lowest lattice height >= 0
    y0 = pts[pts[:, 1] >= -eps, 1].min()
    keep = (pts[:, 1] >= y0 - eps) & (pts[:, 1] <= y0 + length - d + eps)
    pts = pts[keep]
    pts[:, 1] += 0.5 * d - y0
    order = np.lexsort((pts[:, 0], pts[:, 1]))
    pts = pts[order]
    return {"x": pts[:, 0], "y": pts[:, 1], "width": width, "length": length, "phi": phi,
            "angle": bond_angle(phi), "ij": (i, j)}


# ------------------------------------------------------------------------------------------
# periodic geometry

def periodic_tree(x, y, width):
    """A cKDTree of points periodic in x over ``width`` (y not periodic: a box far larger)."""
    xw = np.mod(np.asarray(x, dtype=np.float64), width)
    xw = np.where(xw >= width, 0.0, xw)
    y = np.asarray(y, dtype=np.float64)
    ylo = y.min() if len(y) else 0.0
    span = (y.max() - ylo if len(y) else 0.0) + 1.0
    return cKDTree(np.column_stack([xw, y - ylo]), boxsize=[width, 4.0 * span]), ylo


def close_pairs(x, y, width, r):
    """Pairs (k, 2) of points closer than ``r`` (periodic in x)."""
    tree, _ = periodic_tree(x, y, width)
    return tree.query_pairs(r, output_type="ndarray")


def min_distance(x, y, width):
    """The smallest distance between two points (periodic in x) and the pair."""
    tree, ylo = periodic_tree(x, y, width)
    pts = tree.data
    dist, idx = tree.query(pts, k=2)
    k = int(np.argmin(dist[:, 1]))
    return float(dist[k, 1]), (k, int(idx[k, 1]))


def neighbour_counts(x, y, width, r):
    """Number of other points within ``r`` of each point (periodic in x)."""
    tree, _ = periodic_tree(x, y, width)
    return np.array([len(n) - 1 for n in tree.query_ball_point(tree.data, r)])


# ------------------------------------------------------------------------------------------
# the Voronoi polycrystal

def grain_seeds(width, length, dgrain, rng, hard_core=0.5):
    """Seeds of the grains: n = round(width length / (pi dgrain^2 / 4)) points uniform over the
    strip, none closer than ``hard_core`` dgrain to another (periodic in x), so that no grain is
    a sliver. (n, 2)."""
    n = max(1, int(round(width * length / (0.25 * math.pi * dgrain * dgrain))))
    rmin = hard_core * dgrain
    seeds = []
    tries = 0
    while len(seeds) < n:
        tries += 1
        if tries > 1000 * n:
            raise RuntimeError(f"could not place {n} grain seeds {rmin:g} m apart")
        p = np.array([rng.uniform(0.0, width), rng.uniform(0.0, length)])
        if seeds:
            s = np.array(seeds)
            dx = s[:, 0] - p[0]
            dx -= width * np.round(dx / width)
            if np.min(dx * dx + (s[:, 1] - p[1]) ** 2) < rmin * rmin:
                continue
        seeds.append(p)
    return np.array(seeds)


def nearest_seed(points, seeds, width):
    """Index of the nearest seed (periodic in x) of each point."""
    tree = cKDTree(np.vstack([seeds, seeds + [width, 0.0], seeds - [width, 0.0]]))
    _, k = tree.query(points)
    return k % len(seeds)


def seed_depth(points, seeds, width, own):
    """How deep each point (not wrapped into the period) lies in the Voronoi cell of its seed
    ``own`` (the seed itself, not a periodic image of it): the distance to the nearest other
    seed or image, the own seed's images one period away included, less the distance to its
    own; 0 on the cell's edge, negative outside the cell. So of a grain's points one period
    apart at most one has a depth > 0."""
    n = len(seeds)
    images = np.vstack([seeds, seeds + [width, 0.0], seeds - [width, 0.0]])
    dist, k = cKDTree(images).query(points, k=min(6, 3 * n))
    mine = k == own[:, None]
    d_own = np.where(mine, dist, np.inf).min(axis=1)
    d_other = np.where(~mine, dist, np.inf).min(axis=1)
    return d_other - d_own


def voronoi_polycrystal(width, length, dgrain, seed, d=D, rmin_gap=0.9, hard_core=0.5,
                        overlap=1.0, phi=None, shift=None):
    """A full-density polycrystal: Voronoi grains (periodic in x) of the seeds of
    :func:`grain_seeds`, each filled with its own hexagonal lattice (a1 at a random angle in
    [0, 60) deg, a random shift within the cell), d/2 <= y <= length - d/2, no two elements of
    different grains closer than ``rmin_gap`` d.

    Each grain's lattice points are candidates within its cell and up to ``overlap`` d
    beyond its edge (depth, :func:`seed_depth`, > -2 overlap d); the candidates of all grains
    are taken deepest first, each kept unless a kept element of another grain is closer than
    ``rmin_gap`` d. So a grain fills the holes its neighbour's lattice leaves at the edge, as
    far as the minimum distance allows (at 12 um grains, 48 x 144 um, the density n Ae / (W L)
    is 0.920-0.921 for seeds 1-3: the misfit of two lattices at a boundary; with overlap = 0,
    each lattice clipped to its cell, 0.916-0.918).
    ``phi``, ``shift`` (per grain) replace the random orientations and shifts (tests).

    Returns dict x, y, mol (1..n grains), width, length, seeds (n, 2), phi (n,) the angle of
    each grain's a1 to x, angle (n,) of its nearest bond (:func:`bond_angle`), cells (elements
    per grain inside its cell before the removal), removed (candidates inside their cells that
    were not kept), dgrain, rmin_gap."""
    rng = np.random.default_rng(seed)
    seeds = grain_seeds(width, length, dgrain, rng, hard_core)
    n = len(seeds)
    phi_r = rng.uniform(0.0, 60.0, n)
    shift_r = rng.uniform(0.0, 1.0, (n, 2))
    phi = phi_r if phi is None else np.broadcast_to(np.asarray(phi, dtype=float), (n,))
    shift = shift_r if shift is None else np.broadcast_to(np.asarray(shift, dtype=float),
                                                          (n, 2))
    # how far each cell reaches from its seed: a grid of spacing d/2 assigned to the seeds
    h = 0.5 * d
    gx, gy = np.meshgrid(np.arange(0.5 * h, width, h), np.arange(0.5 * h, length, h),
                         indexing="ij")
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    owner = nearest_seed(grid, seeds, width)
    dxg = grid[:, 0] - seeds[owner, 0]
    dxg -= width * np.round(dxg / width)
    reach = np.zeros(n)
    np.maximum.at(reach, owner, np.hypot(dxg, grid[:, 1] - seeds[owner, 1]))
    reach += (2.0 + 2.0 * overlap) * d
    xs, ys, ms, deep, cells = [], [], [], [], []
    for g in range(n):
        pts = lattice_points(seeds[g], reach[g], phi[g], shift[g], d)
        pts = pts[(pts[:, 1] >= 0.5 * d) & (pts[:, 1] <= length - 0.5 * d)]
        depth = seed_depth(pts, seeds, width, np.full(len(pts), g))
        pts[:, 0] = np.mod(pts[:, 0], width)
        pts[:, 0] = np.where(pts[:, 0] >= width, 0.0, pts[:, 0])
        cand = depth > -2.0 * overlap * d
        xs.append(pts[cand, 0])
        ys.append(pts[cand, 1])
        ms.append(np.full(int(cand.sum()), g + 1))
        deep.append(depth[cand])
        cells.append(int((depth >= 0).sum()))
    x, y, mol, depth = (np.concatenate(xs), np.concatenate(ys), np.concatenate(ms),
                        np.concatenate(deep))
    keep = pack_deepest_first(x, y, mol, depth, width, rmin_gap * d)
    removed = int(((depth >= 0) & ~keep).sum())
    x, y, mol = x[keep], y[keep], mol[keep]
    order = np.lexsort((x, y))
    return {"x": x[order], "y": y[order], "mol": mol[order], "width": width, "length": length,
            "seeds": seeds, "phi": np.asarray(phi, dtype=float),
            "angle": np.array([bond_angle(p) for p in phi]), "cells": np.array(cells),
            "removed": removed, "dgrain": dgrain, "rmin_gap": rmin_gap, "overlap": overlap}


def pack_deepest_first(x, y, mol, depth, width, r):
    """Mask of the candidates kept: taken in order of ``depth`` (deepest first), each kept
    unless a kept one of another ``mol`` is closer than ``r`` (periodic in x)."""
    pairs = close_pairs(x, y, width, r)
    if len(pairs):
        pairs = pairs[mol[pairs[:, 0]] != mol[pairs[:, 1]]]
    keep = np.ones(len(x), dtype=bool)
    if not len(pairs):
        return keep
    # the conflicts of each candidate, as a CSR list
    both = np.concatenate([pairs, pairs[:, ::-1]])
    both = both[np.argsort(both[:, 0], kind="stable")]
    start = np.searchsorted(both[:, 0], np.arange(len(x) + 1))
    other = both[:, 1]
    involved = np.unique(pairs)
    keep[involved] = False
    for k in involved[np.argsort(-depth[involved], kind="stable")]:
        nb = other[start[k]:start[k + 1]]
        if not keep[nb].any():
            keep[k] = True
    return keep


# ------------------------------------------------------------------------------------------
# voids

def void_layout(width, length, fraction, seed, rvoid=(1.5e-6, 3.5e-6), gap=2.0e-6,
                margin=4.0e-6, rmin_last=1.0e-6):
    """Circular voids covering ``fraction`` of the strip's area width x length: radii uniform
    in ``rvoid`` while more than the largest void's area is left, then one void of the area
    left (if its radius is at least ``rmin_last``); centres uniform, every two voids at least
    ``gap`` apart (edge to edge, periodic in x), every void at least ``margin`` from the
    bottom (the face the wall meets) and the top. Returns (k, 3): x, y, r."""
    rng = np.random.default_rng(seed)
    target = fraction * width * length
    radii = []
    left = target
    while left > math.pi * rvoid[1] ** 2:
        r = rng.uniform(*rvoid)
        radii.append(r)
        left -= math.pi * r * r
    if left > 0 and math.sqrt(left / math.pi) >= rmin_last:
        radii.append(math.sqrt(left / math.pi))
    radii.sort(reverse=True)                  # the large ones first: they are harder to place
    voids = []
    for r in radii:
        for _ in range(100000):
            p = (rng.uniform(0.0, width), rng.uniform(margin + r, length - margin - r))
            ok = True
            for (vx, vy, vr) in voids:
                dx = p[0] - vx
                dx -= width * round(dx / width)
                if math.hypot(dx, p[1] - vy) < r + vr + gap:
                    ok = False
                    break
            if ok:
                voids.append((p[0], p[1], r))
                break
        else:
            raise RuntimeError(f"could not place a void of radius {r:g} m")
    return np.array(voids).reshape(-1, 3)


def in_voids(x, y, voids, width, periodic=True):
    """Mask of the points inside any void ((k, 3) x, y, r; distances periodic in x unless
    ``periodic`` is False)."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    hit = np.zeros(len(x), dtype=bool)
    for vx, vy, r in voids:
        dx = x - vx
        if periodic:
            dx -= width * np.round(dx / width)
        hit |= dx * dx + (y - vy) ** 2 < r * r
    return hit


def void_count_bounds(voids, d=D):
    """The bounds of the number of lattice points inside the voids: a point's Voronoi cell is a
    hexagon of circumradius h = d / sqrt(3), so the points inside a disk of radius r have cells
    that cover the disk of radius r - h and lie within the disk of radius r + h:
    pi (r - h)^2 <= n Ae <= pi (r + h)^2 for each void (the voids do not overlap). Returns
    (low, high) of the total n."""
    h = d / SQ3
    ae = element_area(d)
    r = np.asarray(voids, dtype=np.float64).reshape(-1, 3)[:, 2]
    low = np.sum(np.pi * np.clip(r - h, 0.0, None) ** 2) / ae
    high = np.sum(np.pi * (r + h) ** 2) / ae
    return float(low), float(high)


def cut_voids(crystal, fraction, seed, **layout):
    """The crystal (a dict of :func:`single_crystal`) with the elements inside the voids of
    :func:`void_layout` removed. Returns a new dict with x, y, voids (k, 3), n_before,
    area (the strip's, width x (the rows' extent + d), of which ``fraction`` is voids), removed, void_fraction (removed / n_before, the area fraction of the voids as elements),
    void_fraction_target."""
    x, y, width = crystal["x"], crystal["y"], crystal["width"]
    length = float(y.max() - y.min()) + D
    voids = void_layout(width, length, fraction, seed, **layout)
    voids[:, 1] += y.min() - 0.5 * D
    hit = in_voids(x, y, voids, width)
    out = dict(crystal)
    out.update({"x": x[~hit], "y": y[~hit], "voids": voids, "n_before": int(len(x)),
                "area": width * length,
                "removed": int(hit.sum()), "void_fraction": float(hit.sum() / len(x)),
                "void_fraction_target": fraction})
    return out


# ------------------------------------------------------------------------------------------
# the data file

def write_data(path, x, y, mol, width, d=D, T0=300.0, title="DM2 strip"):
    """A LAMMPS data file of the elements (atom_style sphere: id type diameter density x y z;
    type 1; type 2 declared for impact.in's wall), box [0, width] x [0, max y + d/2] x [-d/2, d/2], and the ``props`` section of
    ``fix props all property/atom mol temperature`` (id mol T0): read it with that fix and
    ``read_data FILE fix props NULL props``. The density column is the 2D element's mass per
    area of its disk (LAMMPS' 2D convention); the deck sets the mass anyway."""
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    mol = np.broadcast_to(np.asarray(mol, dtype=np.int64), x.shape)
    n = len(x)
    yhi = float(y.max()) + 0.5 * d
    from .copper import read_copper    # copper's density from copper.in, the only source

    rho = read_copper().rho0 * element_area(d) / (math.pi * 0.25 * d * d)
    ids = np.arange(1, n + 1)
    g = "{:.17g}".format
    with open(path, "w") as f:
        f.write(f"LAMMPS data file: {title}\n\n{n} atoms\n2 atom types\n\n")
        f.write(f"0.0 {g(width)} xlo xhi\n0.0 {g(yhi)} ylo yhi\n{g(-0.5 * d)} {g(0.5 * d)} "
                "zlo zhi\n")
        f.write("\nAtoms # sphere\n\n")
        f.writelines(f"{ids[k]} 1 {g(d)} {g(rho)} {g(x[k])} {g(y[k])} 0.0\n" for k in range(n))
        f.write("\nprops\n\n")
        f.writelines(f"{ids[k]} {int(mol[k])} {g(T0)}\n" for k in range(n))
    return path


# ------------------------------------------------------------------------------------------
# the study (dm2 strips): the specimens, the impacts, their analysis, the tables

WIDTH = 48e-6
LENGTH = 144e-6
DGRAIN = 12e-6
VOID_FRACTION = 0.05
VOID_SEED = 1
ANGLES = (0.0, 15.0, 30.0)
#: the non-breaking links of case (b): rmax and the pair cutoff, in d
NOBREAK_RMAX = 1.5
NOBREAK_CUTOFF = 1.6


@dataclass
class Specimen:
    """One specimen of the study: ``kind`` single | voids | voronoi | polycrystal (the last
    built by inputs/build_polycrystal.in, the others generated here and built by
    inputs/build_strip.in with ``build`` as its -var values)."""

    name: str
    kind: str
    params: dict = field(default_factory=dict)
    build: dict = field(default_factory=dict)
    note: str = ""

    def prefix(self, root):
        return Path(root) / "specimens" / self.name

    def ready(self, root):
        p = self.prefix(root)
        return (p.parent / f"{p.name}_summary.json").is_file()


@dataclass
class Case:
    """A row of the table: the runs of ``specimens`` (one per seed), with non-breaking links if
    ``nobreak``."""

    key: str
    label: str
    specimens: list
    nobreak: bool = False


def study(seeds=(1, 2, 3), d_seeds=(12345, 12346, 12347)):
    """The specimens and the cases of ``dm2 strips`` (doc/polycrystal.md, "Strips")."""
    sp = {}
    for a in ANGLES:
        sp[f"c{a:g}"] = Specimen(f"single_{a:g}", "single", {"angle": a})
    sp["e"] = Specimen("voids", "voids", {"angle": 0.0, "fraction": VOID_FRACTION,
                                          "seed": VOID_SEED})
    for s in seeds:
        sp[f"cut{s}"] = Specimen(f"voronoi_cut_s{s}", "voronoi", {"seed": s},
                                 {"relax_width": "yes"})
        sp[f"sq{s}"] = Specimen(f"voronoi_sq3_s{s}", "voronoi", {"seed": s},
                                {"relax_width": "yes", "squeeze": "yes", "anneal": "yes"})
        sp[f"sqall{s}"] = Specimen(f"voronoi_sq_s{s}", "voronoi", {"seed": s},
                                   {"relax_width": "yes", "squeeze": "yes", "anneal": "all"})
        sp[f"tr{s}"] = Specimen(f"voronoi_one_orientation_sq3_s{s}", "voronoi",
                                {"seed": s, "phi": 0.0},
                                {"relax_width": "yes", "squeeze": "yes", "anneal": "yes"})
    sp["sqna"] = Specimen(f"voronoi_sq_noanneal_s{seeds[0]}", "voronoi", {"seed": seeds[0]},
                          {"relax_width": "yes", "squeeze": "yes", "anneal": "no"})
    for s in d_seeds:
        sp[f"d{s}"] = Specimen(f"polycrystal95_s{s}", "polycrystal", {"seed": s})

    def each(key):
        return [sp[f"{key}{s}"] for s in seeds]
    cases = [
        Case("c0", "(c) single crystal 0°", [sp["c0"]]),
        Case("c15", "(c) single crystal 15°", [sp["c15"]]),
        Case("c30", "(c) single crystal 30° (a bond along the impact)", [sp["c30"]]),
        Case("e", "(e) single crystal 0°, 5 % circular voids", [sp["e"]]),
        Case("b_cut", "(b) Voronoi as cut, links unbreakable", each("cut"), True),
        Case("a_cut", "(a) Voronoi as cut (settle, rmin = r0)", each("cut")),
        Case("b", "(b) Voronoi squeezed, annealed as (d), links unbreakable", each("sq"), True),
        Case("a", "(a) Voronoi squeezed, annealed as (d)", each("sq")),
        Case("b_all", "(b) Voronoi squeezed, first-stage anneal only, links unbreakable",
             each("sqall"), True),
        Case("a_all", "(a) Voronoi squeezed, first-stage anneal only (grains pre-stretched)",
             each("sqall")),
        Case("a_na", "(a) Voronoi squeezed, not annealed (residual stress)", [sp["sqna"]]),
        Case("t_nb", "Voronoi of one orientation (0°), squeezed as (a), links unbreakable",
             each("tr"), True),
        Case("t", "Voronoi of one orientation (0°), squeezed as (a)", each("tr")),
        Case("d", "(d) build_polycrystal.in, 95 %, 48 µm", [sp[f"d{s}"] for s in d_seeds]),
    ]
    return list(sp.values()), cases


def nobreak_copper(root):
    """The copper file of the non-breaking links (case b): copper.in, then rmax and the pair
    cutoff raised to NOBREAK_RMAX and NOBREAK_CUTOFF d (no other value changes)."""
    from .repo import repo_root
    path = Path(root) / "copper_nobreak.in"
    copper = repo_root() / "inputs" / "copper.in"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        "# dm2 strips, case (b): copper.in with links that do not break (tools/dm2tools/"
        "strips.py)\n"
        f"include {copper}\n"
        "variable rmax delete\n"
        f"variable rmax equal {NOBREAK_RMAX}*v_r0\n"
        "variable cutoff delete\n"
        f"variable cutoff equal {NOBREAK_CUTOFF}*v_r0\n")
    return path


def generate(spec, path):
    """The data file of a generated specimen; returns the generator's description (JSON)."""
    if spec.kind in ("single", "voids"):
        ij = lattice_vector(spec.params["angle"], WIDTH)
        c = single_crystal(ij, LENGTH)
        info = {"ij": list(ij), "width_m": c["width"], "angle_deg": c["angle"],
                "phi_deg": c["phi"]}
        if spec.kind == "voids":
            c = cut_voids(c, spec.params["fraction"], spec.params["seed"])
            low, high = void_count_bounds(c["voids"])
            info.update({"voids": c["voids"].tolist(), "n_voids": len(c["voids"]),
                         "removed": c["removed"], "n_before": c["n_before"],
                         "void_fraction": c["void_fraction"],
                         "removed_bounds": [low, high]})
        write_data(path, c["x"], c["y"], 1, c["width"], title=f"dm2 strips {spec.name}")
        info["n_elements"] = int(len(c["x"]))
        return info
    if spec.kind == "voronoi":
        p = voronoi_polycrystal(WIDTH, LENGTH, DGRAIN, spec.params["seed"],
                                phi=spec.params.get("phi"))
        write_data(path, p["x"], p["y"], p["mol"], WIDTH, title=f"dm2 strips {spec.name}")
        counts = np.bincount(p["mol"])[1:]
        return {"n_elements": int(len(p["x"])), "n_grains": int(len(p["seeds"])),
                "grain_area_mean_m2": float(counts.mean() * element_area()),
                "grain_diameter_equivalent_m": float(
                    math.sqrt(4.0 * counts.mean() * element_area() / math.pi)),
                "removed_at_boundaries": p["removed"], "phi_deg": p["phi"].tolist(),
                "density_generated": float(len(p["x"]) * element_area() / (WIDTH * LENGTH))}
    raise ValueError(spec.kind)


def git_state(path):
    """The commit that last changed ``path`` and whether it is modified in the tree."""
    from .repo import repo_root
    root = repo_root()
    rel = os.path.relpath(path, root)

    def git(*args):
        try:
            return subprocess.run(["git", "-C", str(root), *args], capture_output=True,
                                  text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return None
    return {"file": rel, "last_commit": git("log", "-1", "--format=%H %cI %s", "--", rel),
            "head": git("rev-parse", "HEAD"),
            "modified_in_tree": bool(git("status", "--porcelain", "--", rel))}


def run_lmp(args, cwd, screen):
    """lmp with ``args`` in ``cwd``, its output into ``screen``; raises on failure."""
    t = time.monotonic()
    with open(screen, "w") as f:
        proc = subprocess.run(args, cwd=cwd, stdout=f, stderr=subprocess.STDOUT)
    if proc.returncode != 0:
        tail = Path(screen).read_text(errors="replace").splitlines()[-15:]
        raise RuntimeError(f"{' '.join(map(str, args))} failed (exit {proc.returncode}); the "
                           f"end of {screen}:\n" + "\n".join(tail))
    return time.monotonic() - t


def build_specimen(spec, root, lmp="lmp", force=False, echo=print):
    """Build ``spec`` into root/specimens/ unless it is finished (its _summary.json)."""
    from .repo import repo_root
    inputs = repo_root() / "inputs"
    prefix = spec.prefix(root).resolve()
    prefix.parent.mkdir(parents=True, exist_ok=True)
    if spec.ready(root) and not force:
        return False
    meta = {"name": spec.name, "kind": spec.kind, "params": spec.params, "build": spec.build}
    if spec.kind == "polycrystal":
        # the deck as committed on the branch now (HEAD), not the tree's uncommitted edits: a
        # copy named build_polycrystal.in (deck.py checks its variables by that name), run from
        # inputs/ with inputs/copper.in
        state = git_state(inputs / "build_polycrystal.in")
        meta["build_polycrystal.in"] = state
        deck = Path(root).resolve() / "decks" / (state["head"] or "tree") / "build_polycrystal.in"
        deck.parent.mkdir(parents=True, exist_ok=True)
        text = subprocess.run(["git", "-C", str(repo_root()), "show",
                               "HEAD:inputs/build_polycrystal.in"], capture_output=True,
                              text=True).stdout if state["head"] else ""
        deck.write_text(text or (inputs / "build_polycrystal.in").read_text())
        meta["deck_used"] = {"path": str(deck), "from": "HEAD" if text else "tree"}
        args = [lmp, "-nocite", "-log", f"{prefix}.log.lammps", "-in", str(deck),
                "-var", "copper", "./copper.in",
                "-var", "width", f"{WIDTH:g}", "-var", "seed", str(spec.params["seed"]),
                "-var", "prefix", str(prefix), "-var", "overwrite", "yes"]
    else:
        data = Path(f"{prefix}_generated.data")
        meta["generator"] = generate(spec, data)
        args = [lmp, "-nocite", "-log", f"{prefix}.log.lammps", "-in", "build_strip.in",
                "-var", "data", str(data), "-var", "prefix", str(prefix),
                "-var", "overwrite", "yes"]
        for k, v in spec.build.items():
            args += ["-var", k, str(v)]
    meta["command"] = "cd inputs && " + " ".join(map(str, args))
    echo(f"[strips] build {spec.name}: {meta['command']}")
    meta["wall_s"] = run_lmp(args, inputs, f"{prefix}.screen.txt")
    from .jsonio import write_json
    write_json(meta, f"{prefix}_strips.json")
    return True


def run_dir(root, spec, nobreak, v):
    return Path(root) / "runs" / f"{spec.name}{'_nobreak' if nobreak else ''}_v{v:g}"


def run_impact(spec, nobreak, v, root, lmp="lmp", force=False, echo=print):
    """inputs/impact.in on ``spec`` at ``v`` into its run folder (skipped if complete)."""
    from .campaign import run_mode
    from .repo import repo_root
    inputs = repo_root() / "inputs"
    out = run_dir(root, spec, nobreak, v).resolve()
    mode, _ = run_mode(out, force)
    if mode == "skip":
        return False
    out.mkdir(parents=True, exist_ok=True)
    args = [lmp, "-nocite", "-log", str(out / "log.setup.lammps"), "-in", "impact.in",
            "-var", "v", f"{v:g}", "-var", "specimen", str(spec.prefix(root).resolve()),
            "-var", "out", str(out)]
    if nobreak:
        args += ["-var", "copper", str(nobreak_copper(root).resolve())]
    if mode is not None:
        args += ["-var", "overwrite", "yes"]
    echo(f"[strips] impact {out.name}")
    run_lmp(args, inputs, out / "screen.txt")
    return True


# --- the measurements of one run ----------------------------------------------------------

def specimen_geometry(ref, d=D):
    """From the first frame: the interior pairs' pre-stretch and the elements at defects.

    Interior pairs: two elements of one grain closer than 1.01 d (the links of a grain, to the
    few broken pairs still that close): mean r/d - 1 and the fractions beyond 1.005 d and
    1.008 d. Defect elements: fewer than 6 neighbours within 1.1 d, more than 3 d from the
    specimen's bottom and top (void and boundary-gap surfaces); boundary elements: a neighbour
    of another grain within 1.1 d."""
    sel = ref.specimen
    x = ref.wrap_x(ref.pos0[sel, 0])
    y = ref.pos0[sel, 1]
    mol = np.asarray(ref.mol)[sel]
    pairs = close_pairs(x, y, ref.width, 1.1 * d)
    dx = x[pairs[:, 0]] - x[pairs[:, 1]]
    dx -= ref.width * np.round(dx / ref.width)
    r = np.hypot(dx, y[pairs[:, 0]] - y[pairs[:, 1]])
    same = mol[pairs[:, 0]] == mol[pairs[:, 1]]
    inner = same & (r < 1.01 * d)
    s = r[inner] / d - 1.0
    count = np.bincount(pairs.ravel(), minlength=len(x))
    gb = np.zeros(len(x), dtype=bool)
    gb[pairs[~same].ravel()] = True
    body = (y > y.min() + 3 * d) & (y < y.max() - 3 * d)
    defect = (count < 6) & body
    return {"x": x, "y": y, "defect": defect, "gb": gb, "body": body,
            "stretch": {"n_pairs": int(inner.sum()), "mean": float(s.mean()) if len(s) else None,
                        "beyond_1.005": float(np.mean(s > 0.005)) if len(s) else None,
                        "beyond_1.008": float(np.mean(s > 0.008)) if len(s) else None},
            "defect_fraction": float(defect.sum() / max(1, body.sum())),
            "gb_fraction": float(gb[body].sum() / max(1, body.sum()))}


def near_fraction(px, py, qx, qy, width, r):
    """Fraction of the points p within ``r`` of any point q (periodic in x); None without p."""
    if not len(px):
        return None
    if not len(qx):
        return 0.0
    ylo = min(np.min(py), np.min(qy))
    span = max(np.max(py), np.max(qy)) - ylo + 1.0
    box = [width, 4.0 * span]
    q = np.column_stack([np.mod(qx, width) % width, np.asarray(qy) - ylo])
    p = np.column_stack([np.mod(px, width) % width, np.asarray(py) - ylo])
    dist, _ = cKDTree(q, boxsize=box).query(p)
    return float(np.mean(dist <= r))


def measure(run, d=D):
    """The numbers of one run for the tables (from dm2tools' analyses front, stress, ejecta
    and the breaks; see :func:`specimen_geometry`)."""
    from .analysis.ejecta import compression_breaks
    from .pipeline import analyze_run, write_metrics
    a = analyze_run(run, ["front", "stress", "ejecta"])
    write_metrics(a.metrics, Path(run) / "analysis" / "metrics.json")
    m = a.metrics
    f, st, b = m["front"], m["stress"], m.get("breaks", {})
    fr = a.analyses["front"].results
    fit = fr.fit_frames
    ref = a.run.reference
    geo = specimen_geometry(ref, d)
    out = {"run": str(run), "v": m["v"], "n_elements": m["n_elements"],
           "n_grains": m["n_grains"], "U_s": f["shock_speed"], "U_s_err": f["shock_speed_err"],
           "roughness_14ns": (f.get("at_time") or {}).get("std"),
           "roughness_fit_mean": float(np.nanmean(fr.roughness[fit])) if len(fit) else None,
           "stress_yy": st.get("stress_yy"), "pressure": st.get("pressure"),
           "breaks_total": b.get("total"), "breaks_gb": b.get("grain_boundary"),
           "interior_compression": b.get("in_compression_interior"),
           "gb_compression": b.get("in_compression_grain_boundary"),
           "cracks": (b.get("compression_cracks") or {}).get("n_cracks"),
           "cracks_longest": ((b.get("compression_cracks") or {}).get("crack_lengths")
                              or [None])[0],
           "isolated": (b.get("compression_cracks") or {}).get("n_isolated"),
           "cause": (b.get("compression_cracks") or {}).get("cause"),
           "prestretch": geo["stretch"], "defect_fraction": geo["defect_fraction"],
           "gb_fraction": geo["gb_fraction"]}
    # where the interior breaks in compression are: near a defect (void or boundary gap)
    # surface, near a boundary, against the share of the specimen that is
    br = a.run.breaks() if a.run.has_breaks else None
    if br is not None and np.isfinite(f.get("t_arrival", np.nan)):
        comp = compression_breaks(br, f["t0"], f["front_speed"], f["t_arrival"], ref.y_impact,
                                  t_impact=a.run.params.impact_time) & (br["gb"] == 0)
        bx = ref.wrap_x(br["x"][comp])
        by = br["y"][comp]
        body_x, body_y = geo["x"][geo["body"]], geo["y"][geo["body"]]
        for what in ("defect", "gb"):
            qx, qy = geo["x"][geo[what]], geo["y"][geo[what]]
            for k, r in (("", 2.0 * d), ("_5d", 5.0 * d)):
                out[f"breaks_near_{what}{k}"] = near_fraction(bx, by, qx, qy, ref.width, r)
                out[f"area_near_{what}{k}"] = near_fraction(body_x, body_y, qx, qy,
                                                            ref.width, r)
    write_json_safe(out, Path(run) / "analysis" / "strips.json")
    return out


def write_json_safe(obj, path):
    from .jsonio import write_json
    return write_json(obj, path)


def measured(run, force=False):
    """:func:`measure` of a complete run, or its stored result when it is newer than the run."""
    stored = Path(run) / "analysis" / "strips.json"
    marker = Path(run) / "complete.json"
    if not force and stored.is_file() and stored.stat().st_mtime >= marker.stat().st_mtime:
        return json.loads(stored.read_text())
    return measure(run)


# --- the tables ---------------------------------------------------------------------------

def mean_std(values):
    v = [x for x in values if x is not None and np.isfinite(x)]
    if not v:
        return None, None
    return float(np.mean(v)), (float(np.std(v, ddof=1)) if len(v) > 1 else None)


def fmt(m, s=None, digits=0, scale=1.0):
    if m is None:
        return "–"
    text = f"{m * scale:.{digits}f}"
    if s is not None:
        text += f" ± {s * scale:.{digits}f}"
    return text


def aggregate(results, cases, velocities):
    """{case key: {v: {quantity: (mean, std over the seeds), "n": runs}}}."""
    keys = ("U_s", "stress_yy", "interior_compression", "cracks", "roughness_14ns",
            "roughness_fit_mean", "breaks_total", "breaks_near_defect", "area_near_defect",
            "breaks_near_gb", "area_near_gb", "breaks_near_defect_5d", "area_near_defect_5d",
            "breaks_near_gb_5d", "area_near_gb_5d", "defect_fraction", "gb_fraction")
    out = {}
    for c in cases:
        out[c.key] = {}
        for v in velocities:
            rs = [results.get((s.name, c.nobreak, v)) for s in c.specimens]
            rs = [r for r in rs if r]
            row = {k: mean_std([r.get(k) for r in rs]) for k in keys}
            row["prestretch_mean"] = mean_std([(r.get("prestretch") or {}).get("mean")
                                               for r in rs])
            row["prestretch_1.005"] = mean_std([(r.get("prestretch") or {}).get(
                "beyond_1.005") for r in rs])
            row["n"] = len(rs)
            row["causes"] = [r.get("cause") for r in rs if r.get("cause")]
            out[c.key][v] = row
    return out


def decomposition(agg, v):
    """The U_s deficit of (d) against the single crystal at 0 deg in steps (m/s); None where
    a case is missing."""
    def u(k):
        return (agg.get(k, {}).get(v, {}).get("U_s") or (None,))[0]
    c0, c15, c30 = u("c0"), u("c15"), u("c30")
    cavg = (0.25 * c0 + 0.5 * c15 + 0.25 * c30) if None not in (c0, c15, c30) else None

    def diff(a, b):
        return None if a is None or b is None else a - b
    steps = {
        "single crystal 0°": c0,
        "orientation: 15° − 0°": diff(c15, c0), "orientation: 30° − 0°": diff(c30, c0),
        "orientation: mean over 0-30° − 0° (weights 1/4, 1/2, 1/4)": diff(cavg, c0),
        "boundaries: (b) − mean crystal": diff(u("b"), cavg),
        "  of which misorientation: (b) − one-orientation Voronoi unbreakable":
            diff(u("b"), u("t_nb")),
        "link breaking: (a) − (b)": diff(u("a"), u("b")),
        "  pre-stretched grains (first-stage anneal): (a all) − (a)": diff(u("a_all"), u("a")),
        "  residual stress (no anneal): (a not annealed) − (a)": diff(u("a_na"), u("a")),
        "voids beyond the boundaries': (d) − (a)": diff(u("d"), u("a")),
        "total: (d) − single crystal 0°": diff(u("d"), c0),
        "cross-check, 5 % voids in the crystal: (e) − (c 0°)": diff(u("e"), c0),
        "as-cut Voronoi boundaries: (b as cut) − mean crystal": diff(u("b_cut"), cavg),
        "as-cut link breaking: (a as cut) − (b as cut)": diff(u("a_cut"), u("b_cut")),
    }
    return steps


def tables(agg, cases, velocities, specimens_info):
    """The report's text (markdown)."""
    lines = []
    lines.append("| case | v (m/s) | runs | U_s (m/s) | −σyy (GPa) | interior breaks in "
                 "compression | cracks | front roughness at 14 ns (µm) | breaks within 2 d of "
                 "a void/gap surface / of the body there |")
    lines.append("|---|---|---|---|---|---|---|---|---|")
    for c in cases:
        for v in velocities:
            r = agg[c.key][v]
            if not r["n"]:
                continue
            near = (f"{fmt(*r['breaks_near_defect'], 2)} / {fmt(*r['area_near_defect'], 2)}"
                    if r["breaks_near_defect"][0] is not None else "–")
            lines.append(
                f"| {c.label} | {v:g} | {r['n']} | {fmt(*r['U_s'])} | "
                f"{fmt(*r['stress_yy'], 2, 1e-9)} | {fmt(*r['interior_compression'])} | "
                f"{fmt(*r['cracks'])} | {fmt(*r['roughness_14ns'], 2, 1e6)} | {near} |")
    lines.append("")
    lines.append("| step (m/s) | " + " | ".join(f"{v:g} m/s" for v in velocities) + " |")
    lines.append("|---|" + "---|" * len(velocities))
    decs = [decomposition(agg, v) for v in velocities]
    for k in decs[0]:
        lines.append(f"| {k} | " + " | ".join(fmt(dd[k]) for dd in decs) + " |")
    lines.append("")
    lines.append("| specimen | elements | grains | density n_elm/N | boundary links | "
                 "interior pairs r/d − 1: mean, beyond 1.005 | defect elements (of the body) |")
    lines.append("|---|---|---|---|---|---|---|")
    for name, info in specimens_info.items():
        s = info.get("summary", {})
        g = info.get("geometry") or {}
        st = g.get("prestretch") or {}
        lines.append(
            f"| {name} | {s.get('n_elements', '–')} | {s.get('n_grains', '–')} | "
            f"{fmt(s.get('density_unloaded'), None, 4)} | {s.get('gb_links', '–')} | "
            f"{fmt(st.get('mean'), None, 5)}, {fmt(st.get('beyond_1.005'), None, 3)} | "
            f"{fmt(g.get('defect_fraction'), None, 3)} |")
    return "\n".join(lines)


def main(args):
    """``dm2 strips``: build, run, measure, tabulate (see the module's docstring)."""
    from .jsonio import write_json
    from .repo import repo_root
    root = Path(args.out).resolve() if args.out else repo_root() / "out" / "strips"
    velocities = [float(v) for v in args.velocities]
    specimens, cases = study(tuple(range(1, args.seeds + 1)),
                             tuple(range(12345, 12345 + args.d_seeds)))
    echo = (lambda *a: None) if args.quiet else (lambda *a: print(*a, flush=True))
    if args.only:
        keep = set(args.only.split(","))
        cases = [c for c in cases if c.key in keep]
        names = {s.name for c in cases for s in c.specimens}
        specimens = [s for s in specimens if s.name in names]
    # (d) last: it is built by build_polycrystal.in as it is on main when its turn comes
    order = [s for s in specimens if s.kind != "polycrystal"] + \
            [s for s in specimens if s.kind == "polycrystal"]
    runs = [(s, c.nobreak, v) for s in order for c in cases if s in c.specimens
            for v in velocities]
    if args.dry_run:
        for s in order:
            print(f"specimen {s.name} ({s.kind}) -> {s.prefix(root)}"
                  f"{' (finished)' if s.ready(root) else ''}")
        for s, nb, v in runs:
            print(f"impact {run_dir(root, s, nb, v)}")
        return 0
    if not args.report_only:
        nobreak_copper(root)
        for s in order:
            build_specimen(s, root, args.lmp, args.force, echo)
            for (s2, nb, v) in runs:
                if s2 is s:
                    run_impact(s, nb, v, root, args.lmp, args.force, echo)
    results = {}
    for s, nb, v in runs:
        folder = run_dir(root, s, nb, v)
        if not (folder / "complete.json").is_file():
            echo(f"[strips] {folder.name}: not complete, left out")
            continue
        echo(f"[strips] measure {folder.name}")
        results[(s.name, nb, v)] = measured(folder, force=args.force_analysis)
    info = {}
    for s in order:
        p = s.prefix(root)
        entry = {}
        for suffix, key in (("_summary.json", "summary"), ("_strips.json", "build")):
            f = p.parent / f"{p.name}{suffix}"
            if f.is_file():
                entry[key] = json.loads(f.read_text())
        r = next((results[k] for k in results if k[0] == s.name and not k[1]), None)
        if r:
            entry["geometry"] = {"prestretch": r["prestretch"],
                                 "defect_fraction": r["defect_fraction"]}
        info[s.name] = entry
    agg = aggregate(results, cases, velocities)
    text = tables(agg, cases, velocities, info)
    (root / "strips.md").write_text(text + "\n")
    write_json({"velocities": velocities, "cases": {c.key: {"label": c.label,
                                                           "specimens": [s.name for s in
                                                                         c.specimens],
                                                           "nobreak": c.nobreak}
                                                   for c in cases},
                "aggregate": {k: {f"{v:g}": row for v, row in d.items()}
                              for k, d in agg.items()},
                "decomposition": {f"{v:g}": decomposition(agg, v) for v in velocities},
                "runs": {f"{n}{'_nobreak' if nb else ''}_v{v:g}": r
                         for (n, nb, v), r in results.items()},
                "specimens": info,
                "nobreak": {"rmax_d": NOBREAK_RMAX, "cutoff_d": NOBREAK_CUTOFF}},
               root / "strips.json")
    print(text)
    print(f"\n[strips] {root / 'strips.md'}, {root / 'strips.json'}")
    return 0


def add_parser(sub):
    p = sub.add_parser(
        "strips", help="the shock-speed deficit taken apart on strips (single crystals, "
                       "Voronoi polycrystals, voids, the 95 %% specimen)",
        description="Build the strips of dm2tools.strips (48 µm periodic x 144 µm: single "
                    "crystals at 0, 15, 30°; a crystal with 5 %% voids; Voronoi polycrystals "
                    "as cut and squeezed, with breaking and unbreakable links, and of one "
                    "orientation; build_polycrystal.in's 95 %% specimen at 48 µm, last), run "
                    "inputs/impact.in on each at each velocity (serial lmp, one at a time), "
                    "measure them and print the tables (also OUT/strips.md, strips.json). "
                    "Finished specimens and complete runs are kept.")
    p.add_argument("--out", help="folder (default out/strips)")
    p.add_argument("--velocities", nargs="+", default=["89", "250"],
                   help="impact velocities, m/s (default 89 250)")
    p.add_argument("--seeds", type=int, default=3, help="Voronoi seeds (default 3: 1, 2, 3)")
    p.add_argument("--d-seeds", type=int, default=3,
                   help="seeds of the 95 %% specimen (default 3: 12345, 12346, 12347)")
    p.add_argument("--only", help="comma-separated case keys: c0,c15,c30,e,b_cut,a_cut,b,a,"
                                  "b_all,a_all,a_na,t_nb,t,d")
    p.add_argument("--lmp", default="lmp", help="LAMMPS executable (default lmp)")
    p.add_argument("--force", action="store_true", help="build and run everything again")
    p.add_argument("--force-analysis", action="store_true", help="measure every run again")
    p.add_argument("--report-only", action="store_true",
                   help="no LAMMPS: the tables from the runs there are")
    p.add_argument("--dry-run", action="store_true", help="list the specimens and runs")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=lambda a: main(a))
    return p
