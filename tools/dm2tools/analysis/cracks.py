"""Cracks from the broken links of ``breaks.dump`` (R12), and what broke the links.

A broken link is recorded at its midpoint (``breaks.dump`` columns ``time id1 id2 x y z gb
kind``). Cracks are told apart from scattered broken links by clustering the midpoints:

* two breaks are connected when their midpoints are closer than ``link`` (default 1.5 um, one
  and a half element diameters: neighbouring links of a crack face are ~0.5-1 um apart);
  periodic in x;
* a connected cluster is a **crack** when its extent (the largest distance between two of its
  midpoints, measured across the periodic boundary as the cluster lies) is at least
  ``min_extent`` (default 3 um, three element diameters); its length is that extent;
* a cluster of one break is an **isolated** broken link; clusters of several breaks shorter
  than ``min_extent`` are **small clusters**.

The orientation of a broken link is |cos| of its angle to the shock direction +y, from the
positions of its two elements in the dump frame nearest the break time
(:class:`~dm2tools.analysis.ejecta.Ejecta` computes it for every break); as an angle to the
wave, 0 deg is a link along the wave (broken by longitudinal tension or shear), 90 deg a link
across it (broken by lateral tension when ``kind`` = 1). ``kind`` is 1 for a tension break, 2
for a shear break (``compute dm2/break/local``).

**The chance floor** (lammps-pkg-dm2/doc/model.md §8, "R12: cracks above the chance floor"):
breaks scattered at random also touch by chance. :func:`chance_floor` replaces each of the run's
interior breaks in compression by a site drawn uniformly among the interior link sites eligible
at its time (:func:`interior_sites`: the midpoints of the pairs of elements of one grain closer
than r_max, in the dump frame nearest the break's time, behind the fitted front at the break's
time and more than 3 um above the impact end; breaks that share a frame draw distinct sites),
``CHANCE_DRAWS`` times with fixed seeds, and clusters each draw as the real breaks are. It
gives the random count of cracks (mean, standard deviation), the real count minus the random
mean, and L*: the smallest length on a ``FLOOR_STEP`` grid from ``min_extent`` up at which the
draws give on average fewer than one crack at least L* long; the real count of cracks at least
L* long is R12's verdict number (``n_cracks_above_floor``).
"""

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..rundir import wrap_periodic
from ..tabulate import stats
from ..validation import get

#: breaks closer than this are connected (m)
CRACK_LINK = 1.5e-6
#: a cluster at least this long is a crack (m)
CRACK_MIN_EXTENT = 3.0e-6
#: bins of the angle between a broken link and the wave direction (deg)
ANGLE_BINS = (0.0, 30.0, 60.0, 90.0)
KIND_NAMES = {1: "tension", 2: "shear"}
#: the chance floor: random placements, their seeds (draw k uses (CHANCE_SEED, k)) and the
#: grid of L* (m)
CHANCE_DRAWS = 20
CHANCE_SEED = 1999
FLOOR_STEP = 0.1e-6
#: the breaks' rule: more than this above the impact end (m; as ejecta.compression_breaks)
CHANCE_MARGIN = 3e-6


def break_clusters(x, y, width, x0=0.0, link=CRACK_LINK):
    """Connected clusters of points closer than ``link`` (periodic in x over ``width``).

    Returns (labels (n,), number of clusters, unwrapped x (n,): each cluster's x made
    continuous across the periodic boundary, so that its extent can be measured).
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    n = len(x)
    if n == 0:
        return np.zeros(0, dtype=np.int64), 0, np.zeros(0)
    xw = wrap_periodic(x, x0, width)         # in [0, width), as cKDTree's box needs
    yy = y - y.min()
    tree = cKDTree(np.column_stack([xw, yy]), boxsize=[width, 2 * (yy.max() + 2 * link) + 1])
    pairs = tree.query_pairs(link, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n)).tocsr()
    ncl, labels = connected_components(graph, directed=False)
    # unwrap each cluster from one of its points along its graph's edges (minimum image per
    # edge), so that a crack across the periodic boundary keeps its true length
    xu = xw.copy()
    sym = (graph + graph.T).tocsr()
    indptr, indices = sym.indptr, sym.indices
    seen = np.zeros(n, dtype=bool)
    seen[np.bincount(labels, minlength=ncl)[labels] == 1] = True     # isolated: nothing to do
    for start in np.nonzero(~seen)[0]:
        if seen[start]:
            continue
        seen[start] = True
        queue = [start]
        while queue:
            p = queue.pop()
            for i in indices[indptr[p]:indptr[p + 1]]:
                if not seen[i]:
                    seen[i] = True
                    d = xw[i] - xw[p]
                    xu[i] = xu[p] + (d - width * np.round(d / width))
                    queue.append(i)
    return labels.astype(np.int64), int(ncl), xu


def _extent(px, py):
    """Largest distance between two of the points (its convex hull's diameter for many)."""
    if len(px) < 2:
        return 0.0
    pts = np.column_stack([px, py])
    if len(pts) > 400:
        try:
            from scipy.spatial import ConvexHull
            pts = pts[ConvexHull(pts).vertices]
        except Exception:                      # collinear points: the ends of the line
            pass
    d = pts[:, None, :] - pts[None, :, :]
    return float(np.sqrt((d * d).sum(axis=-1)).max())


def find_cracks(x, y, width, x0=0.0, link=CRACK_LINK, min_extent=CRACK_MIN_EXTENT):
    """The cracks among broken-link midpoints (see the module docstring).

    Returns a dict: n_breaks, n_cracks, crack_lengths (m, longest first), crack_sizes (breaks
    per crack, same order), n_isolated, n_small_clusters, n_in_cracks, labels (cluster per
    break), crack_of (crack index per break, -1 if none), link, min_extent.
    """
    labels, ncl, xu = break_clusters(x, y, width, x0, link)
    y = np.asarray(y, dtype=np.float64)
    sizes = np.bincount(labels, minlength=ncl) if ncl else np.zeros(0, dtype=np.int64)
    cracks = []
    for c in range(ncl):
        if sizes[c] < 2:
            continue
        members = np.nonzero(labels == c)[0]
        ext = _extent(xu[members], y[members])
        if ext >= min_extent - 1e-15:
            cracks.append((ext, c, len(members)))
    cracks.sort(key=lambda t: -t[0])
    crack_of = np.full(len(labels), -1, dtype=np.int64)
    for k, (_, c, _) in enumerate(cracks):
        crack_of[labels == c] = k
    n_iso = int(np.sum(sizes == 1))
    return {"n_breaks": int(len(labels)), "n_cracks": len(cracks),
            "crack_lengths": [float(e) for e, _, _ in cracks],
            "crack_sizes": [int(s) for _, _, s in cracks],
            "n_isolated": n_iso,
            "n_small_clusters": int(ncl - n_iso - len(cracks)),
            "n_in_cracks": int(sum(s for _, _, s in cracks)),
            "labels": labels, "crack_of": crack_of, "link": link, "min_extent": min_extent}


def interior_sites(pos, mol, keep, width, x0, rmax):
    """Midpoints (n, 2) of the pairs of elements of one grain (same ``mol``) closer than
    ``rmax``, among the elements ``keep`` (mask), periodic in x over ``width`` from ``x0``:
    where an interior link can be. Their x is in [x0, x0 + width)."""
    idx = np.nonzero(keep)[0]
    if len(idx) < 2:
        return np.zeros((0, 2))
    p = pos[idx]
    xw = wrap_periodic(p[:, 0], x0, width)
    yy = p[:, 1] - p[:, 1].min()
    tree = cKDTree(np.column_stack([xw, yy]), boxsize=[width, 2 * (yy.max() + 2 * rmax) + 1])
    pairs = tree.query_pairs(rmax, output_type="ndarray")
    same = mol[idx[pairs[:, 0]]] == mol[idx[pairs[:, 1]]]
    a, b = pairs[same, 0], pairs[same, 1]
    dx = xw[b] - xw[a]
    dx -= width * np.round(dx / width)
    mx = wrap_periodic(xw[a] + 0.5 * dx, 0.0, width) + x0
    my = 0.5 * (p[a, 1] + p[b, 1])
    return np.column_stack([mx, my])


def floor_length(lengths_by_draw, min_extent=CRACK_MIN_EXTENT, step=FLOOR_STEP):
    """L*: the smallest length min_extent + k step (k = 0, 1, ...) at which the draws
    (``lengths_by_draw``: each draw's crack lengths) give on average fewer than one crack at
    least that long; and that average. With N draws, fewer than one on average means fewer
    than N cracks in all, so L* is the first grid length above the N-th longest of all."""
    n = len(lengths_by_draw)
    pooled = np.sort(np.concatenate([np.asarray(ls, dtype=np.float64)
                                     for ls in lengths_by_draw] or [np.zeros(0)]))[::-1]
    if n == 0:
        return np.nan, np.nan
    if len(pooled) < n:
        k = 0
    else:
        k = max(0, int(np.floor((pooled[n - 1] - min_extent) / step + 1e-9)) + 1)
    ell = min_extent + k * step
    mean = float(np.sum(pooled >= ell - 1e-15)) / n
    return float(ell), mean


def chance_floor(breaks, mask, frames, params, reference, front, real_lengths,
                 margin=CHANCE_MARGIN, draws=CHANCE_DRAWS, seed=CHANCE_SEED, link=CRACK_LINK,
                 min_extent=CRACK_MIN_EXTENT, step=FLOOR_STEP):
    """The chance floor of the cracks among the breaks ``mask`` of ``breaks`` (module
    docstring). ``frames`` a :class:`~dm2tools.rundir.FrameStore` (the run's dump in memory),
    ``front`` the front's metrics (its fit: ``t0``, ``front_speed``), ``real_lengths`` the
    real cracks' lengths (:func:`find_cracks`). Returns a dict (JSON-ready)."""
    mask = np.asarray(mask, dtype=bool)
    n = int(mask.sum())
    t_imp = params.impact_time
    tb = np.asarray(breaks["time"], dtype=np.float64)[mask] - t_imp
    hb = front["front_speed"] * (tb - front["t0"])          # the front's height at each break
    times = frames.steps * params.dt - t_imp
    fi = np.abs(times[None, :] - tb[:, None]).argmin(axis=1) if n else np.zeros(0, int)
    ref = reference
    rmax = params.rmax * 1.001                              # float32 positions, as Ejecta's
    sites, order = {}, {}
    for f in np.unique(fi):
        fr = frames.frame(int(f), params)
        s = interior_sites(fr.pos, ref.mol, ref.specimen, ref.width, ref.x0, rmax)
        h = s[:, 1] - ref.y_impact
        s, h = s[h > margin], h[h > margin]
        o = np.argsort(h, kind="stable")
        sites[int(f)], order[int(f)] = s[o], h[o]
    # each break's eligible sites: a prefix (by height) of its frame's sites
    upto = np.array([np.searchsorted(order[int(f)], hb[k]) for k, f in enumerate(fi)],
                    dtype=np.int64)
    counts, lengths, placed = [], [], []
    for k in range(draws):
        rng = np.random.default_rng((seed, k))
        xy = []
        used = {}
        for b in range(n):
            f = int(fi[b])
            m = int(upto[b])
            taken = used.setdefault(f, set())
            if m - len(taken) <= 0:              # no eligible site left in its frame
                continue
            while True:
                j = int(rng.integers(0, m))
                if j not in taken:
                    break
            taken.add(j)
            xy.append(sites[f][j])
        xy = np.array(xy).reshape(-1, 2)
        placed.append(len(xy))
        cr = find_cracks(xy[:, 0], xy[:, 1], ref.width, ref.x0, link, min_extent)
        counts.append(cr["n_cracks"])
        lengths.append(cr["crack_lengths"])
    counts = np.array(counts, dtype=np.float64)
    mean = float(counts.mean()) if draws else np.nan
    ell, at_floor = floor_length(lengths, min_extent, step)
    real = np.asarray(real_lengths, dtype=np.float64)
    return {"draws": int(draws), "seed": int(seed), "n_breaks": n,
            "n_placed": int(min(placed)) if placed else 0,
            "random_n_cracks": counts.astype(int).tolist(),
            "random_mean": mean,
            "random_std": float(counts.std(ddof=1)) if draws > 1 else np.nan,
            "excess": float(len(real) - mean),
            "floor_length": ell, "random_mean_at_floor": at_floor,
            "n_cracks_above_floor": int(np.sum(real >= ell - 1e-15)) if np.isfinite(ell)
            else None,
            "random_longest": [float(max(ls)) if ls else None for ls in lengths],
            "step": step, "margin": margin}


def orientation_stats(cos_y, kind, bins=ANGLE_BINS):
    """Distribution of the angle between broken links and the wave direction, and the kinds.

    ``cos_y`` |cos| of each link to +y (NaN where unknown), ``kind`` 1 tension / 2 shear.
    Returns a dict: angle_bins (deg), counts and fractions per bin (of the breaks with a known
    orientation), n_oriented, mean_cos_y, kinds {tension, shear} counts and fractions, and per
    angle bin the tension fraction.
    """
    cos_y = np.asarray(cos_y, dtype=np.float64)
    kind = np.asarray(kind, dtype=np.int64)
    ok = np.isfinite(cos_y)
    ang = np.degrees(np.arccos(np.clip(cos_y[ok], 0.0, 1.0)))
    edges = np.asarray(bins, dtype=np.float64)
    k = np.clip(np.searchsorted(edges, ang, side="right") - 1, 0, len(edges) - 2)
    counts = np.bincount(k, minlength=len(edges) - 1)
    n_ok = int(ok.sum())
    kinds_ok = kind[ok]
    tension_by_bin = []
    for b in range(len(edges) - 1):
        sel = k == b
        tension_by_bin.append(float(np.mean(kinds_ok[sel] == 1)) if sel.any() else None)
    n = len(kind)
    kinds = {name: int(np.sum(kind == code)) for code, name in KIND_NAMES.items()}
    return {"angle_bins": [float(e) for e in edges], "counts": counts.tolist(),
            "fractions": [float(c / n_ok) if n_ok else None for c in counts],
            "tension_fraction_by_bin": tension_by_bin,
            "n_oriented": n_ok,
            "mean_cos_y": float(cos_y[ok].mean()) if n_ok else None,
            "kinds": kinds,
            "kind_fractions": {name: (c / n if n else None) for name, c in kinds.items()}}


def cause_sentence(orient):
    """A short reading of :func:`orientation_stats`: the most common angle bin and the kind
    of its breaks, e.g. 'links at 60-90 deg to the wave (71 %), broken in tension (95 %):
    lateral tension'. None without oriented breaks."""
    fr = orient.get("fractions") or []
    if not orient.get("n_oriented") or not fr:
        return None
    b = int(np.argmax([f or 0.0 for f in fr]))
    lo, hi = orient["angle_bins"][b], orient["angle_bins"][b + 1]
    t = orient["tension_fraction_by_bin"][b]
    text = f"links at {lo:.0f}–{hi:.0f}° to the wave ({100 * fr[b]:.0f} % of the oriented)"
    if t is not None:
        main = "tension" if t >= 0.5 else "shear"
        share = t if t >= 0.5 else 1 - t
        text += f", broken in {main} ({100 * share:.0f} %)"
        if main == "tension":
            text += (": lateral tension" if lo >= 45 else
                     ": longitudinal tension" if hi <= 45 else "")
    return text


def crack_summary(breaks, mask, cos_y, width, x0=0.0, link=CRACK_LINK,
                  min_extent=CRACK_MIN_EXTENT, floor=None):
    """Metrics of the breaks ``mask`` of ``breaks`` (from :func:`dm2tools.rundir.read_breaks`):
    :func:`find_cracks` of their midpoints (without the per-break arrays) and
    :func:`orientation_stats` of their links (``cos_y`` per break of ``breaks``, or None).
    ``floor``: (frames, params, reference, front) for :func:`chance_floor` (its results under
    ``chance`` and its verdict number as ``n_cracks_above_floor``), or None."""
    mask = np.asarray(mask, dtype=bool)
    cr = find_cracks(breaks["x"][mask], breaks["y"][mask], width, x0, link, min_extent)
    out = {k: v for k, v in cr.items() if k not in ("labels", "crack_of")}
    cos = (np.full(int(mask.sum()), np.nan) if cos_y is None
           else np.asarray(cos_y, dtype=np.float64)[mask])
    out["orientation"] = orientation_stats(cos, breaks["kind"][mask])
    out["cause"] = cause_sentence(out["orientation"])
    if floor is not None:
        frames, params, reference, front = floor
        ch = chance_floor(breaks, mask, frames, params, reference, front, cr["crack_lengths"],
                          link=link, min_extent=min_extent)
        out["chance"] = ch
        out["n_cracks_above_floor"] = ch["n_cracks_above_floor"]
        out["floor_length"] = ch["floor_length"]
    if cr["n_cracks"]:
        in_crack = cr["crack_of"] >= 0
        out["orientation_in_cracks"] = orientation_stats(cos[in_crack],
                                                         breaks["kind"][mask][in_crack])
    return out


def crack_overview(groups):
    """Per velocity, the R12 crack statistics over the seeds: counts (stats), all crack
    lengths by seed, and the orientation and kind of the interior compression breaks pooled
    over the seeds (with the reading of :func:`dm2tools.analysis.cracks.cause_sentence`)."""
    out = {}
    for v, ms in groups.items():
        cc = [(m.get("seed"), get(m, "breaks.compression_cracks")) for m in ms]
        cc = [(s, c) for s, c in cc if c]
        if not cc:
            out[v] = None
            continue
        nb = len(ANGLE_BINS) - 1
        counts = np.zeros(nb)
        tension = np.zeros(nb)
        kinds = {"tension": 0, "shear": 0}
        for _, c in cc:
            o = c.get("orientation") or {}
            cnt = np.array(o.get("counts") or [0] * nb, dtype=float)
            counts += cnt
            tf = [0.0 if t is None else t for t in (o.get("tension_fraction_by_bin")
                                                    or [0] * nb)]
            tension += cnt * np.array(tf)
            for name in kinds:
                kinds[name] += (o.get("kinds") or {}).get(name, 0)
        total = counts.sum()
        pooled = {"angle_bins": list(ANGLE_BINS), "counts": counts.tolist(),
                  "fractions": [float(c / total) if total else None for c in counts],
                  "tension_fraction_by_bin": [float(t / c) if c else None
                                              for t, c in zip(tension, counts)],
                  "n_oriented": int(total), "kinds": kinds}
        out[v] = {
            "n_runs": len(cc),
            "n_breaks": stats(c["n_breaks"] for _, c in cc),
            "n_cracks": stats(c["n_cracks"] for _, c in cc),
            "n_isolated": stats(c["n_isolated"] for _, c in cc),
            "n_small_clusters": stats(c["n_small_clusters"] for _, c in cc),
            "n_in_cracks": stats(c["n_in_cracks"] for _, c in cc),
            "n_cracks_above_floor": stats(c.get("n_cracks_above_floor") for _, c in cc),
            "floor_length": stats(c.get("floor_length") for _, c in cc),
            "random_mean": stats((c.get("chance") or {}).get("random_mean") for _, c in cc),
            "random_std": stats((c.get("chance") or {}).get("random_std") for _, c in cc),
            "excess": stats((c.get("chance") or {}).get("excess") for _, c in cc),
            "random_mean_at_floor": stats((c.get("chance") or {}).get("random_mean_at_floor")
                                          for _, c in cc),
            "draws": (cc[0][1].get("chance") or {}).get("draws"),
            "crack_lengths": {str(s): c["crack_lengths"] for s, c in cc},
            "link": cc[0][1].get("link"), "min_extent": cc[0][1].get("min_extent"),
            "orientation": pooled, "cause": cause_sentence(pooled)}
    return out
