"""``dm2 movie RUN``: the velocity field of a run over time, as a movie.

Every ``every``-th frame of the run's dump (read through :class:`dm2tools.rundir.RunDir`, the
frames in memory) is drawn as the specimen's elements at their positions (discs of the element
diameter), coloured by the particle velocity u_y = vy + v (relative to the specimen's initial
motion: 0 ahead of the front, v behind it, 2v at the free surface after the reflection; the
colour scale 0..2v as in the velocity-field figure). The frames are written with
``matplotlib.animation``: an mp4 (or any other container ffmpeg writes) through
``FFMpegWriter`` when ``ffmpeg`` is on PATH, else a GIF through ``PillowWriter``; the writer
follows the name of ``--out`` (``.gif``: Pillow; other suffixes need ffmpeg), by default
``<run>/analysis/movie.mp4`` (``movie.gif`` without ffmpeg).

The run folder is checked first, as for ``dm2 analyze`` (:func:`dm2tools.rundir.inspect_run`);
``--partial`` draws the whole frames of an incomplete run.
"""

from pathlib import Path

import numpy as np

UM, NS = 1e6, 1e9

#: the file name of the default movie (the suffix by the writer)
DEFAULT_NAME = "movie"


def ffmpeg_available():
    """matplotlib's FFMpegWriter can run (its ``ffmpeg`` is on PATH)."""
    from matplotlib.animation import FFMpegWriter
    return FFMpegWriter.isAvailable()


def default_output(run_path):
    """``<run>/analysis/movie.mp4`` with ffmpeg, else ``movie.gif``."""
    suffix = ".mp4" if ffmpeg_available() else ".gif"
    return Path(run_path) / "analysis" / (DEFAULT_NAME + suffix)


def make_writer(out, fps):
    """The matplotlib writer of the file ``out``: PillowWriter for ``.gif``, FFMpegWriter for
    anything else (a RuntimeError when ffmpeg is not on PATH)."""
    from matplotlib.animation import FFMpegWriter, PillowWriter

    suffix = Path(out).suffix.lower()
    if suffix == ".gif":
        return PillowWriter(fps=fps)
    if not suffix:
        raise ValueError(f"{out}: no suffix; name the movie .mp4 (ffmpeg) or .gif")
    if not ffmpeg_available():
        raise RuntimeError(f"{out}: writing a {suffix} file needs ffmpeg, which is not on PATH "
                           "(apt-get install ffmpeg), or name the movie .gif")
    return FFMpegWriter(fps=fps)


def frame_indices(n_frames, every):
    """The dump frames of the movie: 0, every, 2 every, ... < n_frames."""
    if every < 1:
        raise ValueError(f"--every {every}: need a positive number of frames")
    return list(range(0, n_frames, every))


def write_movie(run, out=None, every=1, fps=8.0, dpi=100, partial=False, echo=None):
    """Write the movie of the run folder ``run`` (a path or a :class:`~dm2tools.rundir.RunDir`)
    to ``out`` (default :func:`default_output`): the dump frames 0, ``every``, ... at ``fps``
    frames per second. Returns (path, the dump frame indices drawn)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import EllipseCollection

    from .pipeline import checked
    from .rundir import RunDir

    folder = run.path if isinstance(run, RunDir) else Path(run)
    check = checked(folder, ["movie"], partial)
    if not isinstance(run, RunDir):
        run = RunDir(folder, n_frames=check.n_frames)
    out = Path(out) if out else default_output(folder)
    if fps <= 0:
        raise ValueError(f"--fps {fps}: need a positive frame rate")
    writer = make_writer(out, fps)
    store = run.frames
    params, ref = run.params, run.reference
    indices = frame_indices(len(store), every)
    sel = ref.specimen
    first = store.frame(0, params)
    top0 = first.pos[sel, 1].max()
    length = top0 - ref.y_impact
    # the height shown: the specimen's top over the frames drawn, at most a quarter of the
    # specimen's length above its first top (ejecta fly on)
    top = max(store.frame(i, params).pos[sel, 1].max() for i in indices)
    top = min(top, top0 + 0.25 * length)
    width_um = ref.width * UM
    height_um = (top - ref.y_impact) * UM + 2
    aspect = height_um / width_um
    fig_w = 6.4
    fig_h = float(np.clip(1.4 + 0.78 * fig_w * aspect, 3.0, 12.0))
    fig = plt.figure(figsize=(fig_w, fig_h), dpi=dpi)
    ax = fig.add_axes([0.13, 0.07, 0.66, 0.85])
    cax = fig.add_axes([0.84, 0.2, 0.03, 0.6])
    ax.set_xlim(0, width_um)
    ax.set_ylim(-1, height_um)
    ax.set_aspect("equal")
    ax.set_xlabel("x (µm)")
    ax.set_ylabel("height above the impact end (µm)")
    n = int(sel.sum())
    d = params.d * UM
    discs = EllipseCollection(np.full(n, d), np.full(n, d), np.zeros(n), units="xy",
                              offsets=np.zeros((n, 2)), offset_transform=ax.transData,
                              edgecolors="none", cmap="viridis")
    discs.set_array(np.zeros(n))
    discs.set_clim(0, 2 * params.v)
    ax.add_collection(discs)
    fig.colorbar(discs, cax=cax, label="u_y = v_y + v (m/s)")
    title = ax.set_title("", fontsize=10)
    out.parent.mkdir(parents=True, exist_ok=True)
    with writer.saving(fig, str(out), dpi):
        for k, i in enumerate(indices):
            fr = store.frame(i, params)
            pos = fr.pos[sel]
            discs.set_offsets(np.column_stack([ref.wrap_x(pos[:, 0]) * UM,
                                               (pos[:, 1] - ref.y_impact) * UM]))
            discs.set_array(fr.u[sel, 1])
            title.set_text(f"v = {params.v:g} m/s, t = {fr.time * NS:.1f} ns after impact "
                           f"(frame {i}, step {fr.step})")
            writer.grab_frame()
            if echo is not None and (k + 1) % 20 == 0:
                echo(f"[dm2] movie: {k + 1}/{len(indices)} frames")
    plt.close(fig)
    return out, indices


def cmd_movie(args):
    """``dm2 movie``: the movie of one run."""
    echo = None if args.quiet else print
    path, indices = write_movie(args.run, args.out, every=args.every, fps=args.fps,
                                dpi=args.dpi, partial=args.partial, echo=echo)
    print(f"[dm2] movie: {path} ({len(indices)} frames)")
    return 0


def add_parser(sub, partial):
    """The ``movie`` subcommand on the subparsers ``sub`` (``partial(p)`` adds --partial)."""
    p = sub.add_parser("movie", help="a movie of the velocity field over time (mp4 through "
                                     "ffmpeg, else GIF)",
                       description="Draw every N-th dump frame of a run (the elements at "
                                   "their positions, coloured by u_y = vy + v) into a movie: "
                                   "mp4 through ffmpeg when it is on PATH, else a GIF "
                                   "(the suffix of --out chooses: .gif is always Pillow's).")
    p.add_argument("run", help="run directory")
    p.add_argument("--out", help="the movie file (default <run>/analysis/movie.mp4, or "
                                 "movie.gif without ffmpeg)")
    p.add_argument("--every", type=int, default=1, metavar="N",
                   help="every N-th dump frame (default 1: all)")
    p.add_argument("--fps", type=float, default=8.0, metavar="F",
                   help="frames per second of the movie (default 8)")
    p.add_argument("--dpi", type=int, default=100, help="resolution (default 100)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    partial(p)
    p.set_defaults(func=cmd_movie)
    return p
