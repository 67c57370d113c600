#!/usr/bin/env python
"""Picture of a DM2 polycrystal specimen (the paper's Figs. 4-5), read from its LAMMPS data file.

    python tools/plot_specimen.py polycrystal.data [-o polycrystal.png] [--zoom X0 X1 Y0 Y1]
    python tools/plot_specimen.py polycrystal.data --boundaries [polycrystal_gbpairs.txt]

Elements are drawn as disks of their diameter, coloured by grain (molecule ID); each grain gets a
short black segment through its centre along its lattice orientation: the direction of one of
its close-packed rows, measured from the elements themselves (the angle theta of
mean(exp(6 i phi)) over the bonds of the grain, phi the bond angles, theta = arg / 6, in
[0, 60) degrees). --zoom draws only a window (micrometres), like Fig. 5. --boundaries draws
instead every grain-boundary pair within 1.1 d by its state (linked, touching unlinked, open)
and the histogram of the open gaps, from the ${prefix}_gbpairs.txt the builder writes.

The data file is the one inputs/build_polycrystal.in writes: atom_style sphere, and the molecule
IDs in the section of `fix props all property/atom mol temperature` ("props # mol temperature").
The functions read_data() and grain_orientations() are used by tests/python/test_polycrystal.py.
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from dm2tools.copper import COPPER
from dm2tools.specimen import read_data  # noqa: F401  (the one reader of a data file)


def _bonds(x, y, width, rcut):
    """Pairs (i, j), i < j, closer than rcut, minimum image in x (periodic width), all-pairs in
    blocks (a grain has ~100 elements; also used on the whole specimen through a cell list)."""
    pts = np.column_stack([x, y])
    n = len(pts)
    cell = rcut
    ix = np.floor(x / cell).astype(int)
    iy = np.floor(y / cell).astype(int)
    ncx = max(1, int(math.floor(width / cell)))
    ix %= ncx
    buckets = {}
    for k in range(n):
        buckets.setdefault((ix[k], iy[k]), []).append(k)
    pi, pj = [], []
    for (cx, cy), members in buckets.items():
        cand = []
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                cand.extend(buckets.get(((cx + dx) % ncx, cy + dy), []))
        cand = np.array(sorted(set(cand)))
        mem = np.array(members)
        d = pts[cand][None, :, :] - pts[mem][:, None, :]
        d[..., 0] -= width * np.round(d[..., 0] / width)
        r = np.hypot(d[..., 0], d[..., 1])
        a, b = np.nonzero((r < rcut) & (mem[:, None] < cand[None, :]))
        pi.extend(mem[a])
        pj.extend(cand[b])
    return np.array(pi, dtype=int), np.array(pj, dtype=int)


def grain_orientations(box, atoms, rcut_factor=1.1):
    """dict mol -> (cx, cy, theta_deg, n_elements, order) for every grain (mol > 0).

    theta is the orientation of the grain's close-packed rows in [0, 60) degrees, from the bonds
    (pairs closer than rcut_factor * d) inside the grain; order = |mean exp(6 i phi)|, 1 for a
    perfect lattice. (cx, cy): the grain's centroid, unwrapped across the periodic width.
    """
    width = box["xhi"] - box["xlo"]
    d = float(np.median(atoms["diameter"]))
    x, y, mol = atoms["x"] - box["xlo"], atoms["y"], atoms["mol"]
    i, j = _bonds(x, y, width, rcut_factor * d)
    same = mol[i] == mol[j]
    i, j = i[same], j[same]
    dx = x[j] - x[i]
    dx -= width * np.round(dx / width)
    phi = np.arctan2(y[j] - y[i], dx)
    z = np.exp(6j * phi)
    out = {}
    for g in np.unique(mol[mol > 0]):
        sel = mol[i] == g
        members = np.nonzero(mol == g)[0]
        ref = x[members[0]]
        ux = ref + np.mean((x[members] - ref) - width * np.round((x[members] - ref) / width))
        cx = ux % width + box["xlo"]
        cy = float(np.mean(y[members]))
        if sel.any():
            m = z[sel].mean()
            theta = (math.degrees(np.angle(m)) / 6.0) % 60.0
            order = float(abs(m))
        else:
            theta, order = float("nan"), 0.0
        out[int(g)] = (cx, cy, theta, len(members), order)
    return out


def _grain_colours(box, atoms, rcut_factor=1.3):
    """RGB per molecule ID (array indexed by mol): a greedy colouring of the grain adjacency
    graph (grains with elements closer than rcut_factor * d are neighbours), so that touching
    grains differ in colour."""
    import matplotlib.pyplot as plt

    width = box["xhi"] - box["xlo"]
    d = float(np.median(atoms["diameter"]))
    mol = atoms["mol"]
    i, j = _bonds(atoms["x"] - box["xlo"], atoms["y"], width, rcut_factor * d)
    cross = mol[i] != mol[j]
    adj = {}
    for a, b in set(zip(mol[i][cross].tolist(), mol[j][cross].tolist())):
        adj.setdefault(a, set()).add(b)
        adj.setdefault(b, set()).add(a)
    palette = 0.3 + 0.7 * plt.get_cmap("tab10")(np.arange(10))[:, :3]
    colours = np.tile([0.6, 0.6, 0.6], (int(mol.max()) + 1, 1))
    chosen = {}
    order = sorted(adj, key=lambda g: -len(adj[g])) + [g for g in np.unique(mol) if g not in adj]
    for g in order:
        used = {chosen[h] for h in adj.get(g, ()) if h in chosen}
        free = [c for c in range(len(palette)) if c not in used] or list(range(len(palette)))
        chosen[g] = free[int(g) % len(free)]
        colours[g] = palette[chosen[g]]
    return colours


STATES = ("linked", "touching", "open")
STATE_COLOURS = {"linked": "#1a7f37", "touching": "#e08a00", "open": "#d1242f"}


def read_gb_pairs(path):
    """The grain-boundary pairs of a specimen, the ``${prefix}_gbpairs.txt`` local dump that
    build_polycrystal.in writes: dict of arrays id1, id2 (int), dist (m) and one 0/1 array per
    state in STATES (linked; touching = unlinked at r <= r0; open = unlinked at r > r0)."""
    lines = Path(path).read_text().splitlines()
    head = next((i for i, line in enumerate(lines) if line.startswith("ITEM: ENTRIES")), None)
    if head is None:
        raise ValueError(f"{path}: no 'ITEM: ENTRIES' line (not a LAMMPS local dump)")
    names = lines[head].split()[2:]
    want = ["id1", "id2", "dist", *STATES]
    if names != want:
        raise ValueError(f"{path}: columns {names}, expected {want}")
    rows = np.loadtxt(lines[head + 1:], ndmin=2).reshape(-1, len(want))
    out = {name: rows[:, k] for k, name in enumerate(want)}
    for name in ("id1", "id2", *STATES):
        out[name] = out[name].astype(int)
    return out


def boundary_summary(pairs, r0=COPPER.d, bin_width=0.01e-6):
    """Counts by state and the histogram of the open gaps r - r0 (bins of bin_width up to the
    largest gap): dict with n_pairs, n_<state>, gap_edges (m), gap_counts."""
    gaps = pairs["dist"][pairs["open"] == 1] - r0
    top = max(bin_width, float(gaps.max()) if len(gaps) else bin_width)
    edges = np.arange(0.0, top + bin_width, bin_width)
    counts, _ = np.histogram(gaps, bins=edges)
    summary = {"n_pairs": int(len(pairs["dist"]))}
    summary.update({f"n_{s}": int(pairs[s].sum()) for s in STATES})
    summary.update(gap_edges=edges, gap_counts=counts)
    return summary


def plot_boundaries(datafile, pairfile, out, zoom=None, dpi=200):
    """The specimen in grey with every grain-boundary pair drawn as a segment between the two
    centres, coloured by its state; beside it the histogram of the open gaps. Returns out."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection, LineCollection

    box, atoms = read_data(datafile)
    pairs = read_gb_pairs(pairfile)
    um = 1e6
    width = (box["xhi"] - box["xlo"]) * um
    x, y, dia = atoms["x"] * um, atoms["y"] * um, atoms["diameter"] * um
    index = {int(t): k for k, t in enumerate(atoms["id"])}
    a = np.array([index[t] for t in pairs["id1"]], dtype=int)
    b = np.array([index[t] for t in pairs["id2"]], dtype=int)
    dx = x[b] - x[a]
    dx -= width * np.round(dx / width)          # the nearest image across the periodic x
    fig, (ax, axh) = plt.subplots(1, 2, figsize=(13, 8), gridspec_kw={"width_ratios": [2.2, 1]})
    ax.add_collection(EllipseCollection(dia, dia, np.zeros_like(dia), units="xy",
                                        offsets=np.column_stack([x, y]),
                                        offset_transform=ax.transData, facecolors="0.85",
                                        edgecolors="none"))
    for state in STATES:
        m = pairs[state] == 1
        segs = np.stack([np.column_stack([x[a[m]], y[a[m]]]),
                         np.column_stack([x[a[m]] + dx[m], y[b[m]]])], axis=1)
        ax.add_collection(LineCollection(segs, colors=STATE_COLOURS[state], linewidths=1.0,
                                         label=f"{state}: {int(m.sum())}"))
    x0, x1, y0, y1 = zoom or (box["xlo"] * um, box["xhi"] * um, y.min() - 1, y.max() + 1)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (µm), periodic")
    ax.set_ylabel("y (µm), impact direction")
    ax.legend(loc="upper right", fontsize=8, title="grain-boundary pairs within 1.1 d")
    s = boundary_summary(pairs)
    centres = 0.5 * (s["gap_edges"][1:] + s["gap_edges"][:-1]) * um
    axh.bar(centres, s["gap_counts"], width=np.diff(s["gap_edges"]) * um,
            color=STATE_COLOURS["open"])
    axh.set_xlabel("open gap r - r0 (µm)")
    axh.set_ylabel("pairs")
    axh.set_title(f"{s['n_open']} open of {s['n_pairs']} pairs", fontsize=10)
    fig.suptitle(f"{Path(datafile).name}: grain boundaries", fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def plot(datafile, out, zoom=None, dpi=200):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection, LineCollection

    box, atoms = read_data(datafile)
    um = 1e6
    x, y, mol, dia = atoms["x"] * um, atoms["y"] * um, atoms["mol"], atoms["diameter"] * um
    grains = grain_orientations(box, atoms)
    colours = _grain_colours(box, atoms)[mol]

    xlo, xhi = box["xlo"] * um, box["xhi"] * um
    ylo, yhi = float(y.min() - dia.max()), float(y.max() + dia.max())
    if zoom:
        x0, x1, y0, y1 = zoom
    else:
        x0, x1, y0, y1 = xlo, xhi, ylo, yhi
    w, h = x1 - x0, y1 - y0
    fig, ax = plt.subplots(figsize=(min(12, 3 + 6 * w / h), 9) if h > w else (9, 3 + 6 * h / w))
    ax.add_collection(EllipseCollection(dia, dia, np.zeros_like(dia), units="xy",
                                        offsets=np.column_stack([x, y]),
                                        offset_transform=ax.transData, facecolors=colours,
                                        edgecolors="none"))
    segs = []
    for g, (cx, cy, theta, n, order) in grains.items():
        if not math.isfinite(theta):
            continue
        half = 0.35 * math.sqrt(n * math.sqrt(3) / 2 / math.pi) * 2 * float(np.median(dia))
        ux, uy = math.cos(math.radians(theta)), math.sin(math.radians(theta))
        cx, cy = cx * um, cy * um
        for shift in (-(xhi - xlo), 0.0, xhi - xlo):
            segs.append([(cx + shift - half * ux, cy - half * uy),
                         (cx + shift + half * ux, cy + half * uy)])
    ax.add_collection(LineCollection(segs, colors="k", linewidths=1.2))
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (µm), periodic")
    ax.set_ylabel("y (µm), impact direction")
    n_elm = len(x)
    ax.set_title(f"{Path(datafile).name}: {len(grains)} grains, {n_elm} elements "
                 f"({n_elm / max(1, len(grains)):.0f} per grain)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("datafile")
    ap.add_argument("-o", "--out", help="image file (default: the data file with .png)")
    ap.add_argument("--zoom", nargs=4, type=float, metavar=("X0", "X1", "Y0", "Y1"),
                    help="window in micrometres")
    ap.add_argument("--dpi", type=int, default=200)
    ap.add_argument("--boundaries", nargs="?", const="auto", metavar="GBPAIRS",
                    help="draw the grain-boundary pairs by state (linked, touching, open) and "
                         "the histogram of the open gaps, from the builder's _gbpairs.txt "
                         "(default: the data file's prefix + _gbpairs.txt)")
    args = ap.parse_args(argv)
    if args.boundaries:
        data = Path(args.datafile)
        pairfile = (data.with_name(data.stem + "_gbpairs.txt") if args.boundaries == "auto"
                    else Path(args.boundaries))
        out = args.out or str(data.with_name(data.stem + "_boundaries.png"))
        plot_boundaries(data, pairfile, out, zoom=args.zoom, dpi=args.dpi)
    else:
        out = args.out or str(Path(args.datafile).with_suffix(".png"))
        plot(args.datafile, out, zoom=args.zoom, dpi=args.dpi)
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
