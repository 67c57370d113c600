"""Figures of one run (PNG, matplotlib's Agg backend), after the paper's Figs. 6, 7, 9-12.

Each function takes an :class:`dm2tools.pipeline.Analysis` and a folder, writes one PNG and
returns its path (the declarations of :mod:`dm2tools.catalog` say which analysis draws
which): :func:`velocity_field` (Figs. 6 and 9), :func:`vortex_zooms` (Fig. 7),
:func:`surface_deviations` (Fig. 10), :func:`surface_histories`, :func:`distributions`
(Fig. 11), :func:`ejecta` (Fig. 12), :func:`front_xt` (x-t diagram of the front),
:func:`stress_history` (R1).
Lengths are drawn in um, times in ns, velocities in m/s; u_y is the particle velocity relative
to the specimen's initial motion (vy + v), as everywhere in the package.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402
from matplotlib.patches import Circle, Rectangle  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

from .analysis.base import snapshot_time  # noqa: E402
from .analysis.vortices import grid_velocity  # noqa: E402
from .rundir import wrap_periodic  # noqa: E402

UM, NS, GPA = 1e6, 1e9, 1e-9
DPI = 130


def _save(fig, folder, name):
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return path


def _discs(ax, x, y, diameter, colors=None, values=None, cmap=None, vmin=None, vmax=None,
           edgecolor="none", linewidth=0.0, zorder=1):
    """Elements as discs of ``diameter`` in data units (exact whatever the layout); either
    ``colors`` (RGBA per disc) or ``values`` with ``cmap`` (returns the mappable)."""
    n = len(x)
    col = EllipseCollection(np.full(n, diameter), np.full(n, diameter), np.zeros(n),
                            units="xy", offsets=np.column_stack([x, y]),
                            offset_transform=ax.transData, edgecolors=edgecolor,
                            linewidths=linewidth, zorder=zorder)
    if values is not None:
        col.set_array(np.asarray(values))
        col.set_cmap(cmap)
        col.set_clim(vmin, vmax)
    else:
        col.set_facecolor(colors)
    ax.add_collection(col)
    return col


def _grain_colours(mol):
    """A light, distinct colour per grain (a hash of its id into a qualitative map)."""
    cmap = plt.get_cmap("tab20")
    k = (np.asarray(mol) * 7919) % 20
    rgba = cmap(k)
    rgba[:, :3] = 0.55 * rgba[:, :3] + 0.45           # lighten
    return rgba


def _snapshot(analysis, time):
    run = analysis.run
    i = run.frame_at(time)
    return i, run.frame(i)


def _arrows(ax, x, y, u, v, spacing, cap, cmap="inferno_r", width=0.0022):
    """Quiver of (u, v) whose arrows are at most ``1.6 spacing`` long (at |u| >= cap) and
    coloured by |u| (0..cap, larger values in the top colour)."""
    speed = np.hypot(u, v)
    f = np.minimum(speed, cap) / np.maximum(speed, 1e-300)
    q = ax.quiver(x, y, u * f, v * f, np.minimum(speed, cap), cmap=cmap, clim=(0, cap),
                  angles="xy", scale_units="xy", scale=cap / (1.6 * spacing), width=width,
                  headwidth=3.5, headlength=4, pivot="mid", zorder=3)
    return q


def velocity_field(analysis, folder, time=None):
    """Figs. 6 and 9: the velocity field at ``time`` (default: the vortex analysis's time).

    Left: every element coloured by u_y, with the front per column. Right: the velocity
    relative to the bulk motion (the median of each grid row) on a grid, over the grains, with
    the vortices found (circles of radius r_v); arrows longer than the 95th percentile of the
    relative speed (at least 5 % of v) are drawn at that length (their colour is the top one).
    """
    run, ref, p = analysis.run, analysis.run.reference, analysis.run.params
    vort = analysis.analyses.get("vortices")
    time = time if time is not None else (vort.time_of_interest if vort
                                          else snapshot_time(p.v))
    i, fr = _snapshot(analysis, time)
    sel = ref.specimen
    pos = fr.pos[sel]
    top = pos[:, 1].max()
    x = (ref.wrap_x(pos[:, 0])) * UM
    y = (pos[:, 1] - ref.y_impact) * UM
    width, height = ref.width * UM, (top - ref.y_impact) * UM + 2
    aspect = height / width
    fig, axes = plt.subplots(1, 2, figsize=(12, min(13, 1.0 + 4.6 * aspect)), sharey=True,
                             constrained_layout=True)
    fig.suptitle(f"velocity field at t = {fr.time * NS:.1f} ns after the {p.v:g} m/s impact",
                 fontsize=12)
    front = analysis.analyses.get("front")
    f = front.results.fronts[i] if front is not None else None
    for ax in axes:
        ax.set_xlim(0, width)
        ax.set_ylim(-1, height)
        ax.set_aspect("equal")
        ax.set_xlabel("x (um)")
    ax = axes[0]
    sc = _discs(ax, x, y, 1.0, values=fr.u[sel, 1], cmap="viridis", vmin=0, vmax=2 * p.v)
    fig.colorbar(sc, ax=ax, shrink=0.7, label="u_y = v_y + v (m/s)")
    ax.set_ylabel("height above the impact end (um)")
    ax.set_title("particle velocity (relative to the initial motion)", fontsize=10)

    ax = axes[1]
    _discs(ax, x, y, 1.0, colors=_grain_colours(ref.mol[sel]))
    spacing = max(1e-6, ref.width / 48)
    field = grid_velocity(pos, fr.vel[sel], ref.x0, ref.width, ref.y_impact, top + 1e-6,
                          h=spacing, sigma=0.7 * spacing)
    rel, _, _ = field.minus_bulk()
    gx, gy = np.meshgrid((rel.x - ref.x0) * UM, (rel.y - ref.y_impact) * UM)
    speed = np.hypot(rel.u, rel.v)
    ok = rel.valid & np.isfinite(speed)
    # arrows: full length at the 95th percentile of the relative speed, but never for less
    # than 5 % of v (a quiet field is drawn quiet, not blown up to full-length noise)
    cap = max(np.nanpercentile(speed[ok], 95) if ok.any() else 0.0, 0.05 * p.v)
    q = _arrows(ax, gx[ok], gy[ok], rel.u[ok], rel.v[ok], spacing * UM, cap)
    fig.colorbar(q, ax=ax, shrink=0.7, extend="max", label="|u - row median| (m/s)")
    n = 0
    if vort is not None:
        vt = vort.results.vortices
        for k in np.nonzero(vt["frame"] == i)[0]:
            ax.add_patch(Circle(((vt["x"][k] - ref.x0) * UM, vt["height"][k] * UM),
                                vt["radius"][k] * UM, fill=False, lw=2, zorder=4,
                                color="tab:blue" if vt["sign"][k] > 0 else "tab:red"))
            n += 1
    ax.set_title(f"relative to the bulk motion (row medians), over the grains\n{n} "
                 f"vort{'ex' if n == 1 else 'ices'} (circles of radius r_v; blue "
                 "counter-clockwise, red clockwise)", fontsize=10)
    if f is not None:
        ncol = len(f)
        xc = (np.arange(ncol) + 0.5) * width / ncol
        for ax in axes:
            ax.step(xc, f * UM, where="mid", color="w", lw=2.2)
            ax.step(xc, f * UM, where="mid", color="k", lw=0.9, label="front per column")
        axes[0].legend(loc="upper right", fontsize=8, framealpha=0.8)
    return _save(fig, folder, "velocity_field.png")


def vortex_zooms(analysis, folder, count=2, time=None):
    """Fig. 7: the ``count`` largest vortices at ``time`` (default: the analysis's time)."""
    run, ref, p = analysis.run, analysis.run.reference, analysis.run.params
    vort = analysis.analyses["vortices"]
    idx = vort.at(time)[:count]
    vt = vort.results.vortices
    if not len(idx):
        # the largest of the whole run, if the snapshot has none
        order = np.argsort(-vt["diameter"]) if len(vt["x"]) else []
        idx = np.asarray(order[:count], dtype=int)
    n = max(1, len(idx))
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 5.0), squeeze=False,
                             constrained_layout=True)
    if not len(idx):
        ax = axes[0, 0]
        ax.text(0.5, 0.5, "no vortex found in this run", ha="center", va="center",
                transform=ax.transAxes)
        ax.set_axis_off()
        return _save(fig, folder, "vortex_zoom.png")
    for ax, k in zip(axes[0], idx):
        fr = run.frame(int(vt["frame"][k]))
        r = vt["radius"][k]
        half = max(2.5 * r, 4e-6)
        cx, cy = vt["x"][k], vt["y"][k]
        dx = np.mod(fr.pos[:, 0] - cx + ref.width / 2, ref.width) - ref.width / 2
        dy = fr.pos[:, 1] - cy
        near = ref.specimen & (np.abs(dx) < half) & (np.abs(dy) < half)
        vel = fr.vel[near]
        rel = vel - np.median(vel, axis=0)
        ax.set_xlim(-half * UM, half * UM)
        ax.set_ylim(-half * UM, half * UM)
        ax.set_aspect("equal")
        _discs(ax, dx[near] * UM, dy[near] * UM, 1.0, colors=_grain_colours(ref.mol[near]),
               edgecolor="0.6", linewidth=0.3)
        sp = np.hypot(rel[:, 0], rel[:, 1])
        vmax = max(np.percentile(sp, 95), 1e-3)
        ax.quiver(dx[near] * UM, dy[near] * UM, rel[:, 0], rel[:, 1], sp, cmap="inferno_r",
                  clim=(0, vmax), angles="xy", scale_units="xy", scale=vmax / 0.9,
                  width=0.005, zorder=3)
        ax.add_patch(Circle((0, 0), r * UM, fill=False, lw=1.5, ls="--", color="k", zorder=4))
        ax.plot(0, 0, "k+", ms=10, zorder=5)
        ax.set_title(f"t = {vt['time'][k] * NS:.1f} ns, {vt['location'][k]}\n"
                     f"d = {vt['diameter'][k] * UM:.1f} um, v_theta = {vt['v_theta'][k]:.0f} "
                     f"m/s, shear {vt['shear_rate'][k]:.1e} 1/s\nrim speed "
                     f"{vt['rim_speed_local'][k]:.0f} m/s (local mean), "
                     f"{vt['rim_speed_lab'][k]:.0f} m/s (lab)", fontsize=10)
        ax.set_xlabel("x - x_c (um)")
        ax.set_ylabel("y - y_c (um)")
    return _save(fig, folder, "vortex_zoom.png")


def surface_deviations(analysis, folder):
    """Fig. 10: each surface grain's free-surface velocity minus the mean, at the median point."""
    s = analysis.surface
    p = analysis.run.params
    fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
    dev = s.deviations
    order = np.argsort(s.grain_x) if s.grain_x is not None else np.arange(len(dev))
    k = np.arange(len(dev))
    ax.bar(k, dev[order], color=np.where(dev[order] >= 0, "tab:red", "tab:blue"), width=0.8)
    if np.isfinite(s.du_fs):
        for sgn in (1, -1):
            ax.axhline(sgn * s.du_fs, color="k", ls="--", lw=1)
        ax.text(len(dev) - 0.5, s.du_fs, f"  +std = {s.du_fs:.1f} m/s", va="bottom", ha="right")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xticks(k)
    ax.set_xticklabels([str(g) for g in s.grains[order]], rotation=90, fontsize=7)
    ax.set_xlabel("free-surface grain (id" + (", in order across the width)"
                                              if s.grain_x is not None else ")"))
    ax.set_ylabel("u_FS - mean (m/s)")
    ax.set_title(f"v = {p.v:g} m/s: deviation of each surface grain at the median point "
                 f"t = {s.t_median * NS:.2f} ns ({s.source})")
    return _save(fig, folder, "free_surface_deviation.png")


def surface_histories(analysis, folder):
    """Free-surface velocity of every surface grain against time, the mean, and the spread."""
    s = analysis.surface
    p = analysis.run.params
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6.5), sharex=True,
                                  gridspec_kw={"height_ratios": [2.2, 1]},
                                  constrained_layout=True)
    t = s.time * NS
    ax.plot(t, s.u, color="0.6", lw=0.7)
    ax.plot(t, s.mean, color="k", lw=2, label="mean over the grains")
    ax.axhline(s.level, color="tab:green", ls=":", label=f"median level {s.level:g} m/s")
    ax.axhline(2 * p.v, color="0.3", ls="--", lw=0.8, label="2v")
    if np.isfinite(s.t_median):
        ax.axvline(s.t_median * NS, color="tab:green", lw=1)
    ax.set_ylabel("u_FS = v_y + v (m/s)")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"v = {p.v:g} m/s: free-surface velocity of {len(s.grains)} surface grains "
                 f"({s.source})")
    ax2.plot(t, s.std, color="tab:purple")
    if np.isfinite(s.t_median):
        ax2.plot(s.t_median * NS, s.du_fs, "o", color="tab:green",
                 label=f"median point: {s.du_fs:.1f} m/s")
    if np.isfinite(s.t_max):
        ax2.plot(s.t_max * NS, s.du_fs_max, "v", color="tab:red",
                 label=f"largest in the rise: {s.du_fs_max:.1f} m/s at {s.t_max * NS:.1f} ns")
    ax2.set_ylabel("std over grains (m/s)")
    ax2.set_xlabel("time after impact (ns)")
    ax2.legend(fontsize=8)
    return _save(fig, folder, "free_surface_history.png")


def distributions(analysis, folder):
    """Fig. 11: u_y histograms in grains A (in the front), B, C (behind), and the relaxation.

    Each grain: the u_y tested (the grain's affine flow removed, its mean added back; bars,
    with the Maxwellian of the same mean and spread) and its raw u_y (outline); the relaxation
    curve of the test and that of the former test of the raw u_y."""
    d = analysis.analyses["distributions"]
    r = d.results
    p = analysis.run.params
    names = [n for n in ("A", "B", "C") if n in r.samples]
    fig, axes = plt.subplots(1, len(names) + 1, figsize=(4.2 * (len(names) + 1), 3.8),
                             constrained_layout=True, squeeze=False)
    axes = axes[0]
    for ax, name in zip(axes, names):
        i, k = r.selected[name]
        raw = r.samples[name]
        u = r.residual_samples[name] + raw.mean()
        # a grain whose affine field is undetermined (its elements on one line: no residual)
        # has no finite residual: its raw u_y alone is drawn
        u = u[np.isfinite(u)]
        both = np.concatenate([u, raw[np.isfinite(raw)]])
        bins = np.histogram_bin_edges(both, bins=max(8, int(np.sqrt(max(len(u), len(raw)))
                                                             * 1.5)))
        if len(u):
            ax.hist(u, bins=bins, density=True, color="tab:blue", alpha=0.6,
                    label="less the grain's affine flow")
        ax.hist(raw, bins=bins, density=True, histtype="step", color="0.3", lw=1,
                label="raw u_y")
        m, sd = (u.mean(), u.std()) if len(u) else (0.0, 0.0)
        if sd > 0:
            xs = np.linspace(u.min() - sd, u.max() + sd, 200)
            ax.plot(xs, np.exp(-0.5 * ((xs - m) / sd) ** 2) / (sd * np.sqrt(2 * np.pi)), "k-",
                    lw=1.2, label="Maxwellian (same mean, std)")
        ax.set_title(f"grain {name} (id {r.grains[k]}): {r.distance[i, k] * UM:+.0f} um behind "
                     "the front", fontsize=10)
        ax.text(0.02, 0.97, f"n = {int(r.n[i, k])}\nskew {r.skew[i, k]:+.2f}\n"
                f"ex. kurt {r.kurtosis[i, k]:+.2f}\np(normal) {r.p[i, k]:.3f}",
                transform=ax.transAxes, va="top", fontsize=8)
        ax.set_xlabel("u_y (m/s)")
        ax.legend(fontsize=7, loc="upper right")
    axes[0].set_ylabel("probability density (s/m)")
    ax = axes[-1]
    if len(r.relaxation_bins):
        ax.plot(r.relaxation_bins * UM, r.relaxation_fraction, "o-",
                label="affine flow removed")
        if len(getattr(r, "relaxation_bins_raw", ())):
            ax.plot(r.relaxation_bins_raw * UM, r.relaxation_fraction_raw, "s:", color="0.5",
                    ms=3, label="raw u_y (former test)")
        ax.axhline(d.alpha, color="0.5", ls=":", label=f"false-alarm rate {d.alpha:g}")
        ax.axhline(d.max_fraction, color="tab:red", ls="--", lw=0.8,
                   label=f"threshold {d.max_fraction:g}")
        if np.isfinite(r.relaxation_length):
            ax.axvline(r.relaxation_length * UM, color="tab:green",
                       label=f"l = {r.relaxation_length * UM:.0f} um")
    ax.set_xlabel("distance behind the front (um)")
    ax.set_ylabel("fraction of non-Maxwellian grains")
    ax.set_ylim(-0.03, 1.05)
    ax.legend(fontsize=7)
    ax.set_title(f"v = {p.v:g} m/s, all grains and frames", fontsize=10)
    return _save(fig, folder, "distributions.png")


def ejecta(analysis, folder):
    """Fig. 12: the free surface at the last frame: ejecta, their velocities, candidate links.

    Links are drawn between elements closer than r_max (the dump has no link list: these are
    the pairs that can be linked; a pair farther apart cannot). Breaks that freed ejecta are
    marked at their midpoints.
    """
    run, ref, p = analysis.run, analysis.run.reference, analysis.run.params
    ej = analysis.analyses["ejecta"]
    r = ej.results
    n_ej = np.nan_to_num(r.n_ejecta)
    i = int(np.nonzero(n_ej == n_ej.max())[0][-1]) if n_ej.max() > 0 else len(r.time) - 1
    fr = run.frame(i)
    sel = ref.specimen
    pos = fr.pos
    surf_y = np.percentile(pos[ref.surface, 1], 50)
    lo = surf_y - 12e-6
    hi = max(pos[sel, 1].max(), surf_y) + 3e-6
    shown = sel & (pos[:, 1] > lo)
    ids = r.ejected_by_frame.get(i, (np.zeros(0, int),))[0]
    after = (analysis.metrics.get("ejecta") or {}).get("counted_from")
    after = -np.inf if after is None else after
    early_ids = [k for k in ids if r.first_ejected[int(k)] < after - 1e-15]
    is_ej = np.isin(ref.ids, ids) & ~np.isin(ref.ids, early_ids)
    is_early = np.isin(ref.ids, early_ids)
    x = ref.wrap_x(pos[:, 0]) * UM
    y = (pos[:, 1] - ref.y_impact) * UM
    width = ref.width * UM
    fig, ax = plt.subplots(figsize=(12, max(3.5, 12 * (hi - lo) / ref.width + 1)),
                           constrained_layout=True)
    ax.set_xlim(0, width)
    ax.set_ylim((lo - ref.y_impact) * UM, (hi - ref.y_impact) * UM)
    ax.set_aspect("equal")
    # candidate links
    idx = np.nonzero(shown)[0]
    pts = np.column_stack([wrap_periodic(x[idx], 0.0, width), y[idx]])   # [0, width)
    tree = cKDTree(pts, boxsize=[width, 1e9])
    pairs = tree.query_pairs(ej.rmax * UM, output_type="ndarray")
    a, b = pts[pairs[:, 0]], pts[pairs[:, 1]]
    wrap = np.abs(a[:, 0] - b[:, 0]) < width / 2
    ax.add_collection(LineCollection(np.stack([a[wrap], b[wrap]], axis=1), colors="0.3",
                                     linewidths=0.45, zorder=3))
    body = shown & ~is_ej & ~is_early
    _discs(ax, x[body], y[body], 1.0, colors=_grain_colours(ref.mol[body]), edgecolor="0.5",
           linewidth=0.2)
    if is_early.any():
        _discs(ax, x[is_early], y[is_early], 1.0, colors="tab:orange", zorder=2)
        ax.plot([], [], "o", color="tab:orange", label="detached before the wave arrived")
    moving = is_ej | is_early
    if is_ej.any():
        _discs(ax, x[is_ej], y[is_ej], 1.0, colors="tab:red", zorder=2)
        ax.plot([], [], "o", color="tab:red", label="ejecta")
    if moving.any():
        rel = fr.vel[moving] - [0.0, r.vy_fs[i]]
        ax.quiver(x[moving], y[moving], rel[:, 0], rel[:, 1], color="k", angles="xy",
                  scale_units="xy", scale=max(np.abs(rel).max(), 1e-3) / 3, width=0.002,
                  zorder=4, label="velocity relative to the free surface")
    f = r.freeing
    if f is not None and len(f["index"]):
        br = run.breaks()
        k = f["index"]
        gb = br["gb"][k] == 1
        bx, by = ref.wrap_x(br["x"][k]) * UM, (br["y"][k] - ref.y_impact) * UM
        ax.plot(bx[gb], by[gb], "x", color="tab:purple", ms=6, label="freeing break, grain "
                "boundary")
        ax.plot(bx[~gb], by[~gb], "x", color="tab:orange", ms=6, label="freeing break, "
                "interior")
    n = int(is_ej.sum())
    title = (f"v = {p.v:g} m/s, t = {fr.time * NS:.1f} ns: {n} ejected elements"
             if n else f"v = {p.v:g} m/s, t = {fr.time * NS:.1f} ns: no ejecta")
    if n:
        uy = fr.vel[is_ej, 1].mean() + p.v
        ang = np.degrees(np.mean(np.abs(np.arctan2(fr.vel[is_ej, 0], fr.vel[is_ej, 1]))))
        title += (f", mean velocity {uy / (r.vy_fs[i] + p.v):.2f} x the mean free-surface "
                  f"velocity (angle to +y {ang:.0f} deg)")
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("x (um)")
    ax.set_ylabel("height above the impact end (um)")
    if moving.any() or (f is not None and len(f["index"])):
        ax.legend(fontsize=8, loc="lower right", framealpha=0.9)
    return _save(fig, folder, "ejecta.png")


def front_xt(analysis, folder):
    """x-t diagram: the width-averaged u_y over height and time, the front and its fit."""
    front = analysis.analyses["front"]
    r = front.results
    p = analysis.run.params
    fig, ax = plt.subplots(figsize=(8, 5.5), constrained_layout=True)
    if r.profile.size:
        t = r.time * NS
        dt = np.median(np.diff(t)) if len(t) > 1 else 1.0
        y = r.profile_y * UM
        dy = y[1] - y[0] if len(y) > 1 else 1.0
        im = ax.imshow(r.profile.T, origin="lower", aspect="auto", cmap="viridis",
                       extent=(t[0] - dt / 2, t[-1] + dt / 2, y[0] - dy / 2, y[-1] + dy / 2),
                       vmin=0, vmax=2 * p.v)
        fig.colorbar(im, ax=ax, label="width-averaged u_y (m/s)")
        ok = np.isfinite(r.mean_position)
        ax.fill_between(t[ok], r.p05[ok] * UM, r.p95[ok] * UM, color="w", alpha=0.35,
                        label="front, 5-95 % over the columns")
        ax.plot(t[ok], r.mean_position[ok] * UM, "w.-", lw=1, label="mean front")
        if np.isfinite(r.shock_speed):
            tt = np.linspace(r.t0, np.nanmax(r.time[r.fit_frames]) if len(r.fit_frames)
                             else r.t0, 2)
            ax.plot(tt * NS, r.front_speed * (tt - r.t0) * UM, "r--",
                    label=f"fit: {r.front_speed:.0f} m/s in the lab, U_s = "
                          f"{r.shock_speed:.0f} m/s (jump conditions "
                          f"{p.hugoniot.shock_speed(front.jump):.0f})")
        if p.v < 120:
            ax.add_patch(Rectangle((13.8, 35), 0.4, 10, color="tab:orange", zorder=5,
                                   label="paper, 14 ns: 35-45 um"))
        ax.set_ylim(y[0] - dy / 2, min(y[-1], analysis.run.reference.length * UM + 5))
    ax.set_xlabel("time after impact (ns)")
    ax.set_ylabel("height above the impact end (um)")
    ax.set_title(f"v = {p.v:g} m/s: the front per column, from u_y = v/2")
    ax.legend(fontsize=8, loc="upper left")
    return _save(fig, folder, "front_xt.png")


def stress_history(analysis, folder):
    """R1: the mean pressure and longitudinal stress behind the front per frame, against the
    jump conditions (rho0 (c0 + s v) v) and the momentum jump with the measured U_s."""
    st = analysis.analyses["stress"]
    r = st.results
    p = analysis.run.params
    fig, ax = plt.subplots(figsize=(7.5, 4.2), constrained_layout=True)
    if not r.available:
        ax.text(0.5, 0.5, r.reason, ha="center", va="center", transform=ax.transAxes, wrap=True)
        ax.set_axis_off()
        return _save(fig, folder, "stress_history.png")
    t = r.time * NS
    ax.plot(t, r.pressure * GPA, "o-", ms=3, label="p = -(sxx+syy)/2 behind the front")
    if np.isfinite(r.stress_yy).any():
        ax.plot(t, r.stress_yy * GPA, "s-", ms=3, label="-syy (longitudinal)")
    ax.axhline(r.pressure_jump * GPA, color="k", ls="--",
               label=f"jump conditions {r.pressure_jump * GPA:.2f} GPa")
    front = analysis.analyses.get("front")
    if front is not None and np.isfinite(front.results.shock_speed) and np.isfinite(r.up_mean):
        pm = p.rho0 * front.results.shock_speed * r.up_mean
        ax.axhline(pm * GPA, color="tab:green", ls=":",
                   label=f"rho0 U_s u_p measured {pm * GPA:.2f} GPa")
    ax.set_xlabel("time after impact (ns)")
    ax.set_ylabel("stress (GPa)")
    ax.set_title(f"v = {p.v:g} m/s: stress behind the front (mean {r.pressure_mean * GPA:.2f} "
                 "GPa)")
    ax.legend(fontsize=8)
    return _save(fig, folder, "stress_history.png")


#: the figures that take longest to draw (thousands of discs and arrows): drawn first
_SLOW = ("velocity_field", "ejecta", "vortex_zoom")
_JOB = None


def _draw(name):
    draws, analysis, folder = _JOB
    return name, draws[name](analysis, folder)


def draw_in_workers(draws, analysis, folder, workers):
    """Draw the figures ``draws`` ({name: figure function}) of ``analysis`` into ``folder``
    in ``workers`` processes (forked with the analysis in memory: nothing is recomputed or
    pickled but the names and paths); returns {name: path} in the order of ``draws``."""
    global _JOB
    import multiprocessing

    names = list(draws)
    if workers < 2 or len(names) < 2 or "fork" not in multiprocessing.get_all_start_methods():
        return {name: draws[name](analysis, folder) for name in names}
    order = sorted(names, key=lambda n: n not in _SLOW)
    Path(folder).mkdir(parents=True, exist_ok=True)
    _JOB = (draws, analysis, folder)
    try:
        with multiprocessing.get_context("fork").Pool(min(workers, len(names))) as pool:
            made = dict(pool.imap_unordered(_draw, order))
    finally:
        _JOB = None
    return {name: made[name] for name in names}


# ---------------------------------------------------------------------------------------------
# the validation report's figures (over all runs, not one run)


def validation_summary(verdicts, folder, name="summary.png"):
    """One panel per check of :data:`dm2tools.validation.BANDS` (the R rows; R3 and R4 have
    two): the band (shaded), the paper's value (star), this project's mean ± standard deviation
    over the seeds (error bar) and every seed (points), per velocity.

    ``verdicts``: {check key: verdict dict} of :func:`dm2tools.validation.evaluate_all`.
    """
    from .validation import BANDS

    panels = []            # (title, [(check, verdict)])
    for rid, checks in BANDS.items():
        groups = {}
        for c in checks:
            groups.setdefault((c.label, c.unit, c.over is not None), []).append(c)
        for (label, unit, _), cs in groups.items():
            panels.append((f"{rid}: {label}" + (f" ({unit})" if unit else ""),
                           [(c, verdicts[c.key]) for c in cs]))
    ncol = 4
    nrow = int(np.ceil(len(panels) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 2.7 * nrow),
                             constrained_layout=True, squeeze=False)
    colours = {"within": "tab:green", "outside": "tab:red", "length-dependent": "tab:blue"}
    for ax, (title, items) in zip(axes.ravel(), panels):
        ax.set_title(title, fontsize=9)
        xt, xl = [], []
        allv = []
        for k, (c, vd) in enumerate(items):
            s = c.scale
            lo = c.lo if c.lo is not None else None
            hi = c.hi if c.hi is not None else None
            if c.kind == "band" and lo is not None:
                top = hi if hi is not None and np.isfinite(hi) else None
                vals = [x for x in vd["values"]] + [lo] + ([top] if top is not None else [])
                ref = max(vals) if vals else lo
                top = top if top is not None else max(ref * 1.5, lo + 1)
                ax.add_patch(Rectangle((k - 0.35, lo * s), 0.7, (top - lo) * s,
                                       color="0.8", zorder=0))
                if lo == top:
                    ax.plot([k - 0.35, k + 0.35], [lo * s] * 2, color="0.5", lw=3, zorder=0)
                allv += [lo * s, top * s]
            if c.paper is not None:
                ax.plot(k, c.paper * s, "*", color="k", ms=9, zorder=3)
                allv.append(c.paper * s)
            vals = np.array(vd["values"], dtype=float) * s
            if len(vals):
                col = colours.get(vd["status"], "0.3")
                jit = np.linspace(-0.12, 0.12, len(vals)) if len(vals) > 1 else [0.0]
                ax.plot(k + 0.18 + np.asarray(jit), vals, "o", ms=3.5, color=col, alpha=0.7,
                        zorder=4)
                err = (vd["std"] or 0.0) * s
                ax.errorbar(k - 0.1, vd["mean"] * s, yerr=err, fmt="s", color=col, ms=5,
                            capsize=3, zorder=5)
                allv += list(vals)
            else:
                ax.text(k, 0.04, vd["text"], transform=ax.get_xaxis_transform(),
                        ha="center", va="bottom", fontsize=7, color="0.3",
                        bbox=dict(fc="w", ec="none", alpha=0.8, pad=1))
            xt.append(k)
            xl.append(f"{c.v}/{c.over}" if c.over else f"{c.v} m/s")
        ax.set_xticks(xt)
        ax.set_xticklabels(xl, fontsize=8)
        ax.set_xlim(-0.6, len(items) - 0.4)
        finite = [a for a in allv if np.isfinite(a)]
        if finite:
            lo_, hi_ = min(finite), max(finite)
            if lo_ > 0 and hi_ / lo_ > 20:
                ax.set_yscale("log")
            else:
                pad = 0.12 * (hi_ - lo_) if hi_ > lo_ else max(abs(hi_) * 0.2, 0.5)
                ax.set_ylim(lo_ - pad, hi_ + pad)
        ax.tick_params(labelsize=8)
    for ax in axes.ravel()[len(panels):]:
        ax.set_axis_off()
    fig.suptitle("paper's band (grey), paper's value (star), this project: mean ± std over "
                 "the seeds (square) and each seed (dots); green within, red outside, blue "
                 "length-dependent", fontsize=9)
    return _save(fig, folder, name)


def detector_check(checks, folder, name="vortex_detector_check.png"):
    """The vortex detector on the synthetic fields (:mod:`dm2tools.detector_check`), one row
    per velocity: the field of the first realisation relative to its row medians with the true
    vortices (dashed) and the detections (solid); found against true diameter; found against
    true v_theta (all realisations)."""
    from .detector_check import TRUTH, field_for_figure

    fig, axes = plt.subplots(len(checks), 3, figsize=(14, 3.6 * len(checks)),
                             gridspec_kw={"width_ratios": [2.2, 1, 1]},
                             constrained_layout=True, squeeze=False)
    for row, ch in zip(axes, checks):
        v, noise = ch["v"], ch["noise"]
        x, y, omega = field_for_figure(v, noise)
        ax = row[0]
        dx = x[1] - x[0] if len(x) > 1 else 1.0
        lim = max(np.nanpercentile(np.abs(omega), 99.5), 1e-3)
        im = ax.imshow(omega, origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim,
                       extent=(x[0] - dx / 2, x[-1] + dx / 2, y[0] - dx / 2, y[-1] + dx / 2))
        fig.colorbar(im, ax=ax, shrink=0.8, label="vorticity (1/s)")
        for tx, ty, d, _, s in TRUTH:
            ax.add_patch(Circle((tx * UM, ty * UM), d / 2 * UM, fill=False, ls="--", lw=1.2,
                                color="k"))
        for f in ch["example"]["found"]:
            ax.add_patch(Circle((f["x"] * UM, f["height"] * UM), f["diameter"] / 2 * UM,
                                fill=False, lw=1.6, color="tab:green"))
        ax.set_aspect("equal")
        ax.set_xlabel("x (um)")
        ax.set_ylabel("height (um)")
        ax.set_title(f"v = {v:g} m/s, noise {noise:.2g} m/s per component: true (dashed "
                     f"black), found (green); {ch['found']}/{ch['n_true']} found, "
                     f"{ch['false']} false over {ch['realisations']} fields", fontsize=9)
        ax = row[1]
        td = np.array([t["diameter"] for t in ch["vortices"]]) * UM
        for t in ch["vortices"]:
            if t["found_diameter"]:
                ax.plot([t["diameter"] * UM] * len(t["found_diameter"]),
                        np.array(t["found_diameter"]) * UM, "o", color="tab:blue", ms=4)
            else:
                ax.plot(t["diameter"] * UM, 0, "x", color="tab:red", ms=7)
        ax.plot([0, td.max() * 1.1], [0, td.max() * 1.1], "k:", lw=1)
        ax.set_xlabel("true diameter 2 r_v (um)")
        ax.set_ylabel("found diameter (um)")
        ax.set_title("diameters (x: missed)", fontsize=9)
        ax = row[2]
        tv = np.array([t["v_theta"] for t in ch["vortices"]])
        for t in ch["vortices"]:
            if t["found_v_theta"]:
                ax.plot([t["v_theta"]] * len(t["found_v_theta"]), t["found_v_theta"], "o",
                        color="tab:blue", ms=4)
            else:
                ax.plot(t["v_theta"], 0, "x", color="tab:red", ms=7)
        ax.plot([0, tv.max() * 1.1], [0, tv.max() * 1.1], "k:", lw=1)
        ax.axhline(ch["threshold_v_theta"], color="tab:orange", ls="--", lw=1,
                   label=f"threshold {ch['threshold_v_theta']:.3g} m/s")
        ax.legend(fontsize=7, loc="upper left")
        ax.set_xlabel("true v_theta (m/s)")
        ax.set_ylabel("found v_theta (m/s)")
        pure = ch["pure_noise"]
        ax.set_title("pure noise: " + ", ".join(f"{p['false_detections']} false in "
                                               f"{p['fields']} fields at {p['noise']:.2g} m/s"
                                               for p in pure.values()), fontsize=8)
    return _save(fig, folder, name)
