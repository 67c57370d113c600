"""The common shape of the DM2 analyses: MDAnalysis's ``AnalysisBase`` protocol with the run's
parameters, driven through MDAnalysis's public API only.

Every analysis is used the same way::

    run = RunDir("out/impact_89")
    front = ShockFront(run.universe, run.params, reference=run.reference).run(verbose=True)
    front.results.mean_position, front.results.shock_speed

As in MDAnalysis's ``analysis/base.py``: ``_prepare`` sets up the result arrays,
``_single_frame`` works on one frame with numpy over all elements at once (``self.frame()``
gives the frame's float64 arrays, :class:`dm2tools.rundir.Frame`; ``self.frame_index`` its
index), ``_conclude`` turns the per-frame values into the paper's numbers, all in
``self.results`` (an MDAnalysis ``Results``). :func:`run_frames` is the one loop that drives
them: over a Universe's frames (``for ts in universe.trajectory[start:stop:step]``) or over a
:class:`~dm2tools.rundir.FrameStore` (the dump read into memory), several analyses in one pass
(reading a frame costs more than analysing it), each frame built once for all.
"""

import numpy as np
from MDAnalysis.analysis.results import Results

from ..rundir import Frame, FrameStore, reference_state

#: the paper's snapshots (Figs. 6 and 9): 14 ns after impact below this velocity, 18 ns above
SNAPSHOT_VELOCITY = 170.0


def snapshot_time(v):
    """Time after impact (s) of the paper's snapshot for the impact velocity ``v`` (m/s): 14 ns
    below 170 m/s (Fig. 6, 89 m/s), 18 ns above (Fig. 9, 250 m/s)."""
    return 14e-9 if v < SNAPSHOT_VELOCITY else 18e-9


def grains_of(mol, sel, min_elements):
    """The grains (molecule IDs) of the elements sel with at least min_elements of them.

    Returns (idx, g, grains, counts): idx the elements of sel in a kept grain, g their grain's
    index 0 .. len(grains) - 1, grains the kept molecule IDs (sorted), counts their elements.
    """
    grains, inv, counts = np.unique(mol[sel], return_inverse=True, return_counts=True)
    keep = counts >= min_elements
    remap = np.full(len(grains), -1)
    remap[keep] = np.arange(keep.sum())
    g = remap[inv]
    return sel[g >= 0], g[g >= 0], grains[keep], counts[keep]


class Dm2Analysis:
    """Base of the DM2 analyses.

    Parameters
    ----------
    atoms : Universe, AtomGroup or FrameStore
        the dump (from :func:`dm2tools.rundir.open_dump`, all its atoms are used), or the
        dump in memory (:attr:`dm2tools.rundir.RunDir.frames`).
    params : RunParams
        the run's parameters (impact velocity v, dt, ...).
    reference : Reference, optional
        the initial state; computed from the first frame when not given.
    verbose : bool
        progress bar (also ``run(verbose=True)``).

    After :meth:`run`: ``results``, ``n_frames``, ``frames`` (the dump frame indices),
    ``times`` (the frames' ``ts.time``, s: step x dt, as :class:`dm2tools.rundir.DM2DumpReader`
    gives it).
    """

    def __init__(self, atoms, params, reference=None, verbose=False):
        if isinstance(atoms, FrameStore):
            self.universe = None
            self.store = atoms
            self.reference = reference if reference is not None else atoms.reference(params)
        else:
            self.universe = atoms.universe
            self.store = None
            self.reference = reference if reference is not None else reference_state(
                self.universe, params)
        self.params = params
        self.verbose = verbose
        self.results = Results()
        self.frame_index = None
        self.current_frame = None

    @property
    def source(self):
        """What :func:`run_frames` iterates over: the FrameStore or the Universe."""
        return self.store if self.store is not None else self.universe

    def run(self, start=None, stop=None, step=None, verbose=None):
        """This analysis over the frames ``start:stop:step`` (default all) of its Universe or
        FrameStore (:func:`run_frames`); returns self."""
        run_frames([self], self.source, self.params,
                   verbose=self.verbose if verbose is None else verbose,
                   frames=slice(start, stop, step))
        return self

    def frame(self):
        """The current frame as a :class:`Frame` (float64, absolute coordinates)."""
        return self.current_frame

    def _prepare(self):
        self._time = np.full(self.n_frames, np.nan)

    def _single_frame(self):
        raise NotImplementedError

    def _conclude(self):
        pass

    def _record_time(self):
        self._time[self.frame_index] = self.frame().time

    def summary(self):
        """The analysis's scalar results, for metrics.json (overridden by each analysis)."""
        return {}


def _frames_of(source, params, frames):
    """(dump frame index, time in s (step x dt, the reader's ``ts.time``), Frame) of the frames
    ``frames`` (a slice) of a FrameStore or a Universe, in order; and how many there are."""
    if isinstance(source, FrameStore):
        indices = range(len(source))[frames]
        times = source.steps * params.dt                    # s, as DM2DumpReader's ts.time
        return len(indices), ((i, float(times[i]), source.frame(i, params)) for i in indices)
    trajectory = source.universe.trajectory
    indices = range(trajectory.n_frames)[frames]
    return len(indices), ((ts.frame, ts.time, Frame.from_ts(ts, params))
                          for ts in trajectory[frames])


def run_frames(analyses, source, params, verbose=False, frames=slice(None), conclude=True):
    """Run :class:`Dm2Analysis` objects over the frames of a Universe or a :class:`FrameStore`
    in one pass: each analysis's ``_prepare``, then per frame ``_single_frame`` with
    ``frame_index`` set and ``frame()`` giving that frame (built once for all the analyses),
    then ``_conclude`` (``conclude=False``: not; the caller concludes each, e.g. to time it).
    ``frames``: a slice of the dump's frames (default all)."""
    n, items = _frames_of(source, params, frames)
    for a in analyses:
        a.n_frames = n
        a.frames = np.zeros(n, dtype=int)
        a.times = np.zeros(n, dtype=np.float64)
        a._prepare()
    if verbose:
        from tqdm.auto import tqdm
        items = tqdm(items, total=n)
    try:
        for k, (index, time, frame) in enumerate(items):
            for a in analyses:
                a.frame_index = k
                a.current_frame = frame
                a.frames[k] = index
                a.times[k] = time
                a._single_frame()
    finally:
        for a in analyses:
            a.current_frame = None
    if conclude:
        for a in analyses:
            a._conclude()
    return analyses
