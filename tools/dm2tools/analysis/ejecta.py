"""Ejecta from the back free surface and the bond breaks behind them (R11, R12).

Paper (Section IV, Fig. 12): "we have observed the ejection of copper elements from grain
boundaries at the free surface" at 250 m/s; "there was no ejection of elements for 89 m/s".
"The key factor that controls the ejection is cracking along grain boundaries in the horizontal
direction"; "the velocity vectors of ejecting elements are almost parallel to the direction of
wave propagation, and the ejection velocities were about 1.3 times larger than the average free
surface velocity". And (R12): "we have not observed fracturing of grains in the interior of the
specimen while it was in compression". Definitions (the validation report's R11-R12):
elements no longer linked to the specimen, moving away from the free surface; bonds broken
inside grains during compression.

Here, per frame:

* **Detached.** A link cannot survive beyond r_max, so two elements farther apart than r_max are
  not linked. The connected components of the graph of pairs closer than r_max (periodic in x)
  over-connect (a contact is not always a link), so an element outside the largest component
  is certainly detached from the specimen. The wall is not part of the specimen.
* **Ejecta.** Detached specimen elements above the free surface (their height is above the 10th
  percentile of the heights of the surface elements still attached) moving away from it (vy
  more than ``min_relative`` (default 5 % of v) above the mean vy of the attached surface
  elements). Elements already detached in the first frame (loose debris of the specimen's
  preparation) are not ejecta.
* **Velocities.** Their mean velocity relative to the mean free-surface velocity, in the
  specimen's initial frame (u = vy + v, the frame of the free-surface velocities of R5) and in
  the lab frame; the angle of each ejected element's velocity to the wave direction (+y).
  The summary counts, at the last frame, the elements that became ejecta after the front
  reached the free surface (shock-induced ejection; elements shaken off the surface before
  are reported apart).
* **Breaks that freed them** (``breaks.dump``): the breaks of links of an element that ended as
  ejecta; grain boundary or interior, tension or shear, and the orientation of the broken link
  (|cos| of its angle to y, from the positions of its two elements in the dump frame nearest
  the break time: a crack parallel to the surface breaks links near the y direction, |cos| ~
  1). The orientation of every break is kept (``results.break_cos_y``) for the crack
  statistics of :mod:`.cracks`.
* **Breaks in compression (R12)**: interior (not grain-boundary) breaks behind the front while
  the front is still inside the specimen, more than ``margin`` (3 um) from the impact end, where
  the wall contact tears links (``compression_breaks``).
"""

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..rundir import wrap_periodic
from .base import Dm2Analysis
from .cracks import crack_summary


def detached(pos, x0, width, rmax, keep=None):
    """Elements outside the largest component of the pairs closer than ``rmax``.

    ``keep`` (mask) restricts the graph to those elements (e.g. the specimen without the
    wall). Returns (detached mask, component labels, number of components).
    """
    n = len(pos)
    keep = np.ones(n, dtype=bool) if keep is None else keep
    idx = np.nonzero(keep)[0]
    p = pos[idx].copy()
    p[:, 0] = wrap_periodic(p[:, 0], x0, width)      # in [0, width), as cKDTree needs
    p[:, 1] -= p[:, 1].min()
    ymax = p[:, 1].max() + 2 * rmax + 1e-12
    tree = cKDTree(p, boxsize=[width, 2 * ymax])
    pairs = tree.query_pairs(rmax, output_type="ndarray")
    m = len(idx)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(m, m))
    ncomp, lab = connected_components(graph, directed=False)
    main = np.argmax(np.bincount(lab))
    out = np.zeros(n, dtype=bool)
    out[idx] = lab != main
    labels = np.full(n, -1)
    labels[idx] = lab
    return out, labels, ncomp


def compression_breaks(breaks, t0, front_speed, t_arrival, y_impact, margin=3e-6,
                       t_impact=0.0):
    """Mask of the breaks behind the front while the front is inside the specimen, and more
    than ``margin`` above the impact end.

    ``breaks`` from :func:`dm2tools.rundir.read_breaks` (LAMMPS times; ``t_impact``
    subtracted); the front height above the impact end is front_speed (t - t0), front_speed
    the lab-frame speed of the front (:class:`~dm2tools.analysis.front.ShockFront`).
    """
    t = breaks["time"] - t_impact
    h = breaks["y"] - y_impact
    front = front_speed * (t - t0)
    return (t < t_arrival) & (t > t0) & (h < front) & (h > margin)


class Ejecta(Dm2Analysis):
    """Elements ejected from the free surface, per frame, and the breaks that freed them (R11).

    Parameters (beyond :class:`Dm2Analysis`'s)
    ----------
    breaks : dict, optional
        from :func:`dm2tools.rundir.read_breaks`; without it the break statistics are left out.
    rmax : float
        link break distance, m (default params.rmax, times 1.001 for float32 positions).
    min_relative : float
        how much faster than the free surface an ejected element moves, m/s (default 0.05 v).

    Results
    -------
    time (F,), n_detached, n_ejecta, n_clusters, u_fs (mean free-surface velocity, initial
    frame), u_ejecta (mean vy + v of the ejecta), ratio (u_ejecta / u_fs), ratio_lab (lab
    frame), angle (mean angle of the ejecta velocities to +y, degrees) per frame;
    ejected_ids (elements that are ejecta in the last frame), ejected_by_frame (frame -> (ids,
    velocities, mean vy of the free surface)),
    first_ejected (s, per element id that was ever ejecta), n_loose (elements detached in the
    first frame); freeing: dict of the breaks that freed the final ejecta (gb, kind,
    cos_y arrays) when ``breaks`` was given.
    """

    def __init__(self, atoms, params, reference=None, breaks=None, rmax=None,
                 min_relative=None, **kwargs):
        super().__init__(atoms, params, reference, **kwargs)
        self.breaks = breaks
        self.rmax = (params.rmax if rmax is None else rmax) * 1.001
        self.min_relative = 0.05 * params.v if min_relative is None else min_relative

    def _prepare(self):
        super()._prepare()
        F = self.n_frames
        self._cols = {k: np.full(F, np.nan) for k in
                      ("n_detached", "n_ejecta", "n_clusters", "u_fs", "u_ejecta", "ratio",
                       "ratio_lab", "angle", "vy_fs")}
        self._first = {}
        self._loose = None
        self._by_frame = {}
        self._last_ejecta = np.zeros(0, dtype=np.int64)
        self._last_labels = None
        # break events sorted by time, to find each one's frame
        if self.breaks is not None and len(self.breaks["time"]):
            self._bt = self.breaks["time"] - self.params.impact_time
            self._cos = np.full(len(self._bt), np.nan)
            self._cos_done = np.zeros(len(self._bt), dtype=bool)

    def _single_frame(self):
        self._record_time()
        frame = self.frame()
        ref = self.reference
        i = self.frame_index
        det, labels, ncomp = detached(frame.pos, ref.x0, ref.width, self.rmax, ref.specimen)
        if self._loose is None:
            self._loose = det.copy()            # detached from the start: not ejecta
        surf = ref.surface & ~det
        c = self._cols
        c["n_detached"][i] = det.sum()
        if surf.any():
            vy_fs = frame.vel[surf, 1].mean()
            y_fs = np.percentile(frame.pos[surf, 1], 10)
        else:
            vy_fs, y_fs = np.nan, np.inf
        c["vy_fs"][i] = vy_fs
        c["u_fs"][i] = vy_fs + self.params.v
        ej = (det & ~self._loose & (frame.pos[:, 1] > y_fs)
              & (frame.vel[:, 1] > vy_fs + self.min_relative))
        c["n_ejecta"][i] = ej.sum()
        c["n_clusters"][i] = len(np.unique(labels[ej]))
        if ej.any():
            vel = frame.vel[ej]
            c["u_ejecta"][i] = vel[:, 1].mean() + self.params.v
            c["ratio"][i] = c["u_ejecta"][i] / c["u_fs"][i]
            c["ratio_lab"][i] = vel[:, 1].mean() / vy_fs if vy_fs != 0 else np.nan
            c["angle"][i] = np.degrees(np.mean(np.abs(np.arctan2(vel[:, 0], vel[:, 1]))))
            for eid in ref.ids[ej]:
                self._first.setdefault(int(eid), frame.time)
            self._by_frame[i] = (ref.ids[ej], frame.vel[ej].copy(), vy_fs)
        self._last_ejecta = ref.ids[ej]
        self._last_labels = labels
        if hasattr(self, "_bt"):
            # orientation of the links that break nearest this frame (within half a frame
            # interval; before the first frame: the first; after the last: the last), from
            # the positions of their two elements in it
            todo = ~self._cos_done
            if i < self.n_frames - 1:
                todo &= self._bt < frame.time + 0.5 * self.params.frame_interval
            self._cos_done |= todo
            k = np.nonzero(todo)[0]
            if len(k):
                a = ref.index_of(self.breaks["id1"][k])
                b = ref.index_of(self.breaks["id2"][k])
                d = frame.pos[b] - frame.pos[a]
                d[:, 0] = np.mod(d[:, 0] + ref.width / 2, ref.width) - ref.width / 2
                self._cos[k] = np.abs(d[:, 1]) / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-300)

    def _conclude(self):
        r = self.results
        r.time = self._time
        for key, val in self._cols.items():
            setattr(r, key, val)
        r.ejected_ids = np.asarray(self._last_ejecta)
        r.n_loose = int(self._loose.sum()) if self._loose is not None else 0
        r.ejected_by_frame = self._by_frame
        r.first_ejected = self._first
        r.freeing = None
        if self.breaks is not None:
            br = self.breaks
            final = np.isin(br["id1"], r.ejected_ids) ^ np.isin(br["id2"], r.ejected_ids)
            both = np.isin(br["id1"], r.ejected_ids) & np.isin(br["id2"], r.ejected_ids)
            if both.any() and self._last_labels is not None:
                # links between two ejecta of different clusters also freed them
                la = self._last_labels[self.reference.index_of(br["id1"][both])]
                lb = self._last_labels[self.reference.index_of(br["id2"][both])]
                idx = np.nonzero(both)[0]
                final[idx[la != lb]] = True
            cos = self._cos if hasattr(self, "_cos") else np.full(len(br["time"]), np.nan)
            r.freeing = {"index": np.nonzero(final)[0], "gb": br["gb"][final],
                         "kind": br["kind"][final], "cos_y": cos[final],
                         "time": br["time"][final] - self.params.impact_time}
            r.break_cos_y = cos

    def summary(self, after=None):
        """Metrics of the last frame's ejecta; with ``after`` (s after impact, e.g. the time
        the front reaches the free surface) only elements that first became ejecta then or
        later count (the others are reported as ``n_before``)."""
        r = self.results
        after = -np.inf if after is None or not np.isfinite(after) else after
        last = len(r.time) - 1
        ids, vel, vy_fs = r.ejected_by_frame.get(last, (np.zeros(0, int), np.zeros((0, 2)),
                                                        np.nan))
        keep = np.array([r.first_ejected[int(k)] >= after - 1e-15 for k in ids], dtype=bool)
        ids, vel = ids[keep], vel[keep]
        ever = [k for k, t in r.first_ejected.items() if t >= after - 1e-15]
        out = {"n_ejecta_final": int(len(ids)), "n_ever_ejected": len(ever),
               "n_before": len(r.first_ejected) - len(ever),
               "counted_from": None if after == -np.inf else float(after),
               "first_ejection_time": min((r.first_ejected[k] for k in ever), default=None)}
        if len(ids):
            u_fs = vy_fs + self.params.v
            uy = vel[:, 1] + self.params.v
            out.update({"u_ejecta": float(uy.mean()), "u_fs": float(u_fs),
                        "ratio": float(uy.mean() / u_fs),
                        "ratio_lab": float(vel[:, 1].mean() / vy_fs) if vy_fs else None,
                        "angle_deg": float(np.degrees(np.mean(np.abs(np.arctan2(vel[:, 0],
                                                                                vel[:, 1])))))})
        if r.freeing is not None:
            f = r.freeing
            sel = np.isin(self.breaks["id1"][f["index"]], ids) | np.isin(
                self.breaks["id2"][f["index"]], ids)
            n = int(sel.sum())
            out["freeing_breaks"] = n
            if n:
                out["freeing_gb_fraction"] = float(np.mean(f["gb"][sel] == 1))
                out["freeing_tension_fraction"] = float(np.mean(f["kind"][sel] == 1))
                if np.isfinite(f["cos_y"][sel]).any():
                    out["freeing_mean_cos_y"] = float(np.nanmean(f["cos_y"][sel]))
        return out


def break_summary(breaks, front, ejecta_results, params, reference, frames=None):
    """The broken links of a run for metrics.json (R11-R12): counts by kind and place, and,
    with the front's metrics (``front``: its summary, or {}), the breaks in compression and
    the cracks among the interior ones (:func:`dm2tools.analysis.cracks.crack_summary`), with
    the orientation of the links from ``ejecta_results`` (``break_cos_y``) when the ejecta
    analysis was run, and with the dump's ``frames`` (a FrameStore) their chance floor."""
    gb = breaks["gb"] == 1
    b = {"total": int(len(gb)), "grain_boundary": int(gb.sum()),
         "interior": int((~gb).sum()), "tension": int((breaks["kind"] == 1).sum()),
         "shear": int((breaks["kind"] == 2).sum())}
    f = front or {}
    if f and np.isfinite(f.get("shock_speed", np.nan)) and np.isfinite(f.get("t_arrival",
                                                                              np.nan)):
        comp = compression_breaks(breaks, f["t0"], f["front_speed"], f["t_arrival"],
                                  reference.y_impact, t_impact=params.impact_time)
        b["in_compression_interior"] = int((comp & ~gb).sum())
        b["in_compression_grain_boundary"] = int((comp & gb).sum())
        cos = getattr(ejecta_results, "break_cos_y", None)
        if cos is not None and len(cos) != len(gb):
            cos = None
        floor = (frames, params, reference, f) if frames is not None else None
        b["compression_cracks"] = crack_summary(breaks, comp & ~gb, cos, reference.width,
                                                reference.x0, floor=floor)
    return b
