"""The common shape of the DM2 analyses: MDAnalysis ``AnalysisBase`` with the run's parameters.

Every analysis is used the same way::

    run = RunDir("out/impact_89")
    front = ShockFront(run.universe, run.params, reference=run.reference).run(verbose=True)
    front.results.mean_position, front.results.shock_speed

``_prepare`` sets up the result arrays, ``_single_frame`` works on one frame with numpy over
all elements at once (``self.frame()`` gives the frame's float64 arrays, see
:class:`dm2tools.rundir.Frame`), ``_conclude`` turns the per-frame values into the paper's
numbers, all in ``self.results``. :class:`AnalysisCollection` runs several analyses in one pass
over the dump (reading a frame costs more than analysing it).
"""

import numpy as np
from MDAnalysis.analysis.base import AnalysisBase

from ..rundir import Frame, FrameStore, reference_state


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


class Dm2Analysis(AnalysisBase):
    """Base of the DM2 analyses.

    Parameters
    ----------
    atoms : Universe or AtomGroup
        the dump (from :func:`dm2tools.rundir.open_dump`); all its atoms are used.
    params : RunParams
        the run's parameters (impact velocity v, dt, ...).
    reference : Reference, optional
        the initial state; computed from the first frame when not given.
    verbose : bool
        progress bar (also ``run(verbose=True)``).
    """

    def __init__(self, atoms, params, reference=None, verbose=False):
        if isinstance(atoms, FrameStore):
            # the dump already in memory: run() goes over its frames (see run_frames)
            super().__init__(None, verbose=verbose)
            self.universe = None
            self.store = atoms
            self.reference = reference if reference is not None else atoms.reference(params)
        else:
            universe = atoms.universe
            super().__init__(universe.trajectory, verbose=verbose)
            self.universe = universe
            self.store = None
            self.reference = reference if reference is not None else reference_state(universe,
                                                                                      params)
        self.params = params
        self._frame_cache = None
        self._store_frame = None

    def run(self, *args, verbose=None, **kwargs):
        """MDAnalysis's ``run`` over the trajectory, or :func:`run_frames` over the
        :class:`FrameStore` the analysis was made with (all frames)."""
        if self.store is not None:
            run_frames([self], self.store, self.params,
                       verbose=self._verbose if verbose is None else verbose)
            return self
        return super().run(*args, verbose=verbose, **kwargs)

    def frame(self):
        """The current frame as a :class:`Frame` (float64, absolute coordinates)."""
        if self._store_frame is not None:
            return self._store_frame
        ts = self._ts
        key = (ts.frame, id(ts))
        if self._frame_cache is None or self._frame_cache[0] != key:
            self._frame_cache = (key, Frame.from_ts(ts, self.params))
        return self._frame_cache[1]

    def _prepare(self):
        self._time = np.full(self.n_frames, np.nan)

    def _record_time(self):
        self._time[self._frame_index] = self.frame().time

    def summary(self):
        """The analysis's scalar results, for metrics.json (overridden by each analysis)."""
        return {}


class AnalysisCollection(AnalysisBase):
    """Run several :class:`Dm2Analysis` on the same trajectory in one pass.

    Each analysis gets the same frame (``_ts``, ``_frame_index``) and its own ``_prepare``,
    ``_single_frame`` and ``_conclude``, exactly as if it had been run on its own. (MDAnalysis's
    development branch has the same idea as ``AnalysisCollection``; 2.11 lacks it.)
    """

    def __init__(self, *analyses, verbose=False):
        if not analyses:
            raise ValueError("AnalysisCollection needs at least one analysis")
        traj = analyses[0]._trajectory
        for a in analyses[1:]:
            if a._trajectory is not traj:
                raise ValueError("all analyses of a collection must use the same trajectory")
        super().__init__(traj, verbose=verbose)
        self.analyses = analyses

    def _prepare(self):
        for a in self.analyses:
            a._sliced_trajectory = self._sliced_trajectory
            a.n_frames = self.n_frames
            a.frames = np.zeros(self.n_frames, dtype=int)
            a.times = np.zeros(self.n_frames)
            a.start, a.stop, a.step = self.start, self.stop, self.step
            a._prepare()

    def _single_frame(self):
        for a in self.analyses:
            a._frame_index = self._frame_index
            a._ts = self._ts
            a.frames[self._frame_index] = self._ts.frame
            a.times[self._frame_index] = self._ts.time
            a._single_frame()

    def _conclude(self):
        for a in self.analyses:
            a._conclude()


def run_frames(analyses, store, params, verbose=False):
    """Run :class:`Dm2Analysis` objects over every frame of a :class:`FrameStore` in one pass.

    The same calls as MDAnalysis's ``run`` (and :class:`AnalysisCollection`): each analysis's
    ``_prepare``, ``_single_frame`` per frame with ``_frame_index`` set and ``frame()`` giving
    that frame (each frame built once for all the analyses), then ``_conclude``.
    """
    n = len(store)
    times = store.steps * params.dt * 1e12             # ps, as MDAnalysis's ts.time
    for a in analyses:
        a.n_frames = n
        a.frames = np.arange(n)
        a.times = times.astype(np.float64)
        a.start, a.stop, a.step = 0, n, 1
        a._prepare()
    frames = range(n)
    if verbose:
        from tqdm.auto import tqdm
        frames = tqdm(frames, total=n)
    try:
        for i in frames:
            fr = store.frame(i, params)
            for a in analyses:
                a._frame_index = i
                a._store_frame = fr
                a._single_frame()
    finally:
        for a in analyses:
            a._store_frame = None
    for a in analyses:
        a._conclude()
    return analyses
