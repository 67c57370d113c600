"""Two figures of one run a shock physicist looks at first: the energy balance from the run's
``energy.txt`` and the run's own point on the U_s-u_p plane beside copper's Hugoniot.

``energy.txt`` is written by ``inputs/impact.in`` (``fix print`` every dump interval, columns
``step time ke_trans ke_rot pe thermal total broken``: the five elements of ``compute
dm2/energy`` -- translational and rotational kinetic energy, pair dm2's potential energy, the
thermal energy of ``fix dm2/heat`` (or, without it, the energy pair dm2 dissipated) and their
sum -- and the cumulative number of broken links of ``compute pair dm2``); :func:`read_energy`
reads it.

Each figure function takes an :class:`dm2tools.pipeline.Analysis` and a folder, writes one PNG
and returns its path (:class:`dm2tools.registry.Figure`); the drawing itself is
:func:`plot_energy_balance` and :func:`plot_hugoniot_point`, which return the arrays they
plotted (for the tests: the data drawn are the run's numbers).
"""

from pathlib import Path

import numpy as np

from .hugoniot import COPPER

NS = 1e9

#: the columns of energy.txt, as impact.in's ``fix print`` title names them
ENERGY_COLUMNS = ("step", "time", "ke_trans", "ke_rot", "pe", "thermal", "total", "broken")
ENERGY_FILE = "energy.txt"

#: the curves of the energy-balance figure: (column, label)
ENERGY_CURVES = (("ke_trans", "kinetic, translational"), ("ke_rot", "kinetic, rotational"),
                 ("pe", "potential (pair dm2)"), ("thermal", "thermal / dissipated"),
                 ("total", "total"))


def read_energy(path):
    """The columns of an ``energy.txt`` (impact.in's ``fix print``): {name: float64 array} with
    the names of its ``# step time ...`` title line (else :data:`ENERGY_COLUMNS`), in SI
    (time s, energies J)."""
    path = Path(path)
    names = None
    rows = []
    with open(path) as f:
        for line in f:
            text = line.strip()
            if not text:
                continue
            if text.startswith("#"):
                words = text.lstrip("#").split()
                if words and words[0] == "step":
                    names = words
                continue
            try:
                row = [float(x) for x in text.split()]
            except ValueError:
                break                   # damaged from here on (dm2 analyze --partial)
            if rows and len(row) != len(rows[0]):
                break                   # a row cut short
            rows.append(row)
    names = names or list(ENERGY_COLUMNS)
    if not rows:
        raise ValueError(f"{path} has no row of numbers")
    table = np.array(rows, dtype=np.float64)
    if table.shape[1] != len(names):
        raise ValueError(f"{path}: {table.shape[1]} columns, the title names {len(names)} "
                         f"({' '.join(names)})")
    return {name: table[:, k] for k, name in enumerate(names)}


def energy_summary(energy):
    """The energy balance in numbers: the largest change of the total relative to the initial
    kinetic energy (``max_drift``), the thermal (dissipated) energy at the end over it
    (``thermal_fraction``), the number of rows."""
    ke0 = energy["ke_trans"][0] + (energy["ke_rot"][0] if "ke_rot" in energy else 0.0)
    total = energy["total"]
    out = {"rows": int(len(total)), "kinetic_initial": float(ke0),
           "max_drift": float(np.max(np.abs(total - total[0])) / ke0) if ke0 else None,
           "thermal_fraction": float(energy["thermal"][-1] / ke0)
           if ke0 and "thermal" in energy else None}
    return out


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, folder, name):
    from .figures import _save as save
    return save(fig, folder, name)


# ---------------------------------------------------------------------------------------------
# the energy balance


def plot_energy_balance(fig, energy, params):
    """Draw the energy balance of ``energy`` (:func:`read_energy`) on ``fig``: the five
    energies against the time after impact (upper panel) and the total's change relative to
    the initial kinetic energy (lower panel). Returns what was plotted: {"time": s after
    impact, column: J, ..., "drift": (total - total[0]) / kinetic[0]}."""
    ax, ax2 = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2.4, 1]})
    time = energy["step"] * params.dt - params.impact_time
    t = time * NS
    plotted = {"time": time}
    for name, label in ENERGY_CURVES:
        if name not in energy:
            continue
        y = energy[name]
        ax.plot(t, y, "-", lw=2.2 if name == "total" else 1.4, label=label,
                color="k" if name == "total" else None)
        plotted[name] = y
    ax.set_ylabel("energy (J, 1 m deep)")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    ke0 = energy["ke_trans"][0] + energy.get("ke_rot", np.zeros(1))[0]
    total = energy["total"]
    drift = (total - total[0]) / ke0 if ke0 else np.full_like(total, np.nan)
    plotted["drift"] = drift
    ax2.plot(t, drift, "-", color="tab:red")
    ax2.axhline(0, color="0.5", lw=0.8)
    ax2.set_ylabel("(total − total(0)) / kinetic(0)")
    ax2.set_xlabel("time after impact (ns)")
    ax2.grid(alpha=0.3)
    worst = np.nanmax(np.abs(drift)) if np.isfinite(drift).any() else np.nan
    plotted["max_drift"] = worst
    title = f"v = {params.v:g} m/s: energy balance (compute dm2/energy)"
    if np.isfinite(worst):
        title += f"; largest change of the total {worst:.2e} of the initial kinetic energy"
    ax.set_title(title, fontsize=10)
    if "broken" in energy:
        plotted["broken"] = energy["broken"]
        ax3 = ax2.twinx()
        ax3.plot(t, energy["broken"], ":", color="0.4")
        ax3.set_ylabel("broken links (cumulative)", fontsize=8, color="0.4")
        ax3.tick_params(labelsize=7, colors="0.4")
    return plotted


def has_energy(analysis):
    """The run has an energy.txt (the figure's ``ready``)."""
    return (Path(analysis.run.path) / ENERGY_FILE).is_file()


def energy_balance(analysis, folder):
    """The energy-balance figure of a run (from its energy.txt): ``energy_balance.png``."""
    plt = _plt()
    run = analysis.run
    energy = read_energy(Path(run.path) / ENERGY_FILE)
    fig = plt.figure(figsize=(8, 6), constrained_layout=True)
    plot_energy_balance(fig, energy, run.params)
    return _save(fig, folder, "energy_balance.png")


# ---------------------------------------------------------------------------------------------
# the run's point on the U_s-u_p plane


def shock_point(analysis):
    """(u_p, U_s, U_s error, u_p measured or None) of the run: u_p = v (the rigid-wall impact,
    :mod:`dm2tools.hugoniot`), U_s the front analysis's ``front.shock_speed`` (and
    ``front.shock_speed_err``) of the metrics; the measured u_p behind the front of the stress
    analysis when it was run."""
    front = (analysis.metrics or {}).get("front", {})
    us = front.get("shock_speed")
    err = front.get("shock_speed_err")
    up_measured = None
    stress = analysis.analyses.get("stress") if analysis.analyses else None
    if stress is not None:
        up = getattr(stress.results, "up_mean", None)
        if up is not None and np.isfinite(up):
            up_measured = float(up)
    return (float(analysis.run.params.v), np.nan if us is None else float(us),
            np.nan if err is None else float(err), up_measured)


def plot_hugoniot_point(ax, up, us, us_err, params, up_measured=None, hugoniot=COPPER):
    """Draw copper's Hugoniot U_s = c0 + s u_p (``hugoniot``, from inputs/copper.in), the run's
    own Hugoniot if run.json's differs, and the run's point (``up``, ``us`` ± ``us_err``; also
    at ``up_measured`` if given) on ``ax``. Returns what was plotted: {"up_line", "us_line"
    (copper's), "point": (u_p, U_s), "err", "jump": (u_p, U_s of the jump conditions)}."""
    top = max(500.0, 1.6 * up, 1.2 * (up_measured or 0.0))
    up_line = np.linspace(0.0, top, 101)
    us_line = hugoniot.shock_speed(up_line)
    ax.plot(up_line, us_line, "k-", lw=1.5,
            label=f"copper: U_s = {hugoniot.c0:g} m/s + {hugoniot.s:g} u_p")
    own = params.hugoniot
    if (own.c0, own.s) != (hugoniot.c0, hugoniot.s):
        ax.plot(up_line, own.shock_speed(up_line), "k--", lw=1,
                label=f"run.json: U_s = {own.c0:g} m/s + {own.s:g} u_p")
    jump = (up, own.shock_speed(up))
    ax.plot(*jump, "o", mfc="w", mec="k", ms=8, label=f"jump conditions at u_p = v: "
                                                       f"{jump[1]:.0f} m/s")
    out = {"up_line": up_line, "us_line": us_line, "point": (up, us), "err": us_err,
           "jump": jump}
    if np.isfinite(us):
        ax.errorbar(up, us, yerr=us_err if np.isfinite(us_err) else None, fmt="s",
                    color="tab:red", ms=7, capsize=4, zorder=5,
                    label=f"this run: U_s = {us:.0f} m/s (front fit) at u_p = v = {up:g} m/s")
        if up_measured is not None:
            ax.errorbar(up_measured, us, yerr=us_err if np.isfinite(us_err) else None,
                        fmt="D", color="tab:orange", ms=6, capsize=3, zorder=5,
                        label=f"at the measured u_p behind the front, {up_measured:.0f} m/s")
            out["point_measured"] = (up_measured, us)
        dev = us / jump[1] - 1
        title = (f"v = {params.v:g} m/s: the run on the U_s–u_p plane (U_s {dev:+.1%} from "
                 "copper's)")
    else:
        ax.text(0.5, 0.15, "no shock speed (the front analysis was not run or found no fit)",
                transform=ax.transAxes, ha="center", fontsize=9)
        title = f"v = {params.v:g} m/s: copper's Hugoniot (no shock speed of the run)"
    ax.set_xlim(0, top)
    ax.set_xlabel("particle velocity u_p (m/s)")
    ax.set_ylabel("shock speed U_s (m/s)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    return out


def hugoniot_point(analysis, folder):
    """The run's point on the U_s-u_p plane beside copper's Hugoniot: ``hugoniot.png``."""
    plt = _plt()
    up, us, err, up_measured = shock_point(analysis)
    fig, ax = plt.subplots(figsize=(7, 5), constrained_layout=True)
    plot_hugoniot_point(ax, up, us, err, analysis.run.params, up_measured)
    return _save(fig, folder, "hugoniot.png")
