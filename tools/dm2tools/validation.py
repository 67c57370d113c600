"""The paper's results R1-R12, the bands the project's numbers are judged against, and verdicts.

:data:`BANDS` is the one table of the verdict bands: row id -> the checks of that row, each a
:class:`Check` (the velocity of the runs, the metric of a run's ``metrics.json``, the band, the
paper's value, where the band comes from). :func:`evaluate` computes a check's verdict from
the runs' metrics (the mean over the seeds against the band, and how many seeds fall inside);
:func:`table` gives the rows of the report's main table (one per result and velocity), with
the reasons of a findings file (:func:`load_findings`) inserted.

The paper: Yano & Horie, Phys. Rev. B 59, 13672 (1999), Section IV. The paper gives no
uncertainties; where a band is not the paper's own range, :attr:`Check.source` says how it was
set (a project choice).
"""

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

GPA, UM, NS = 1e-9, 1e6, 1e9
INF = math.inf


@dataclass(frozen=True)
class Check:
    """One number of a result row, judged against a band.

    ``metric`` is a path into a run's metrics (``"front.at_time.mean"``; list items by index);
    with ``over`` set, the value is the ratio of ``metric`` at ``v`` to ``metric`` at ``over``,
    per seed (runs of the same seed at both velocities: the same specimen). ``lo``, ``hi`` the
    band (SI; ``hi`` may be inf); ``kind`` "band" (verdict: within / outside) or "length" (the
    number depends on the specimen length: verdict 'length-dependent', with the ratio to the
    paper's). ``scale``, ``unit``, ``digits`` for display; ``band_text`` overrides the band's
    display (e.g. "> 0"); ``none_text`` the verdict when runs exist but none has the number
    (e.g. R10's 'none found').
    """

    row: str
    v: int
    label: str
    metric: str
    lo: float = None
    hi: float = None
    paper: float = None
    scale: float = 1.0
    unit: str = ""
    digits: int = 3
    source: str = ""
    kind: str = "band"
    over: int = None
    band_text: str = None
    none_text: str = "no value"

    @property
    def key(self):
        return f"{self.row}@{self.v}" + (f"/{self.over}" if self.over else "") + \
            f":{self.label}"

    def show(self, value, digits=None, unit=True):
        """``value`` (SI) in the check's unit, e.g. '27.3 µm' (without it: '27.3')."""
        if value is None or not np.isfinite(value):
            return "—"
        d = self.digits if digits is None else digits
        x = value * self.scale
        text = f"{x:.0f}" if float(x).is_integer() and abs(x) < 1e6 else f"{x:.{d}g}"
        return text + (f" {self.unit}" if self.unit and unit else "")

    def band(self):
        """The band as text, e.g. '35–45 µm', '> 0', '0'."""
        if self.band_text:
            return self.band_text
        if self.lo is None and self.hi is None:
            return "—"
        u = f" {self.unit}" if self.unit else ""
        lo = f"{self.lo * self.scale:.{self.digits}g}"
        if self.hi is None or self.hi == INF:
            return f"≥ {lo}{u}"
        hi = f"{self.hi * self.scale:.{self.digits}g}"
        return f"{lo}{u}" if self.lo == self.hi else f"{lo}–{hi}{u}"


def _pm30(row, v, label, metric, paper, **kw):
    """A check whose band is the paper's value ± 30 % (the project's choice where the paper
    gives one number and no uncertainty)."""
    return Check(row, v, label, metric, 0.7 * paper, 1.3 * paper, paper,
                 source="the paper's value ± 30 % (project's choice: the paper gives no "
                        "uncertainty)", **kw)


#: The verdict bands: row id -> the checks of that row (the one table of them).
BANDS = {
    "R1": (Check("R1", 250, "−σyy of the steady state", "stress.stress_yy_steady", 7e9, 9e9,
                 8.0e9, GPA, "GPa", source="the paper's 8.0 GPa ± 1 GPa (project's choice)"),),
    "R2": (Check("R2", 89, "mean front at 14 ns", "front.at_time.mean", 35e-6, 45e-6, None, UM,
                 "µm", source="the paper's range, 35–45 µm from the impact end"),
           Check("R2", 89, "front leaves the wall at", "front.t0_start", -0.5e-9, 0.5e-9, 0.0,
                 NS, "ns", source="the specimen meets the wall at t = 0 (the paper's set-up): "
                 "the zero-height time of a fit over the front's first 15 µm, within "
                 "± 0.5 ns (project's check of the flat impact face)")),
    "R3": (Check("R3", 89, "largest vortex d", "vortices.snapshot.0.diameter", 10e-6, 15e-6,
                 None, UM, "µm", source="the paper's 10–15 µm across",
                 none_text="no vortex at the 14 ns frame"),
           Check("R3", 89, "its v_θ", "vortices.snapshot.0.v_theta", 35.0, 65.0, 50.0, 1.0,
                 "m/s", source="the paper's 50 m/s ± 30 % (project's choice); the fitted "
                 "Lamb–Oseen peak at the 14 ns frame",
                 none_text="no vortex at the 14 ns frame"),
           Check("R3", 89, "its rim speed, local mean", "vortices.snapshot.0.track_rim_speed_local",
                 35.0, 65.0, 50.0, 1.0, "m/s",
                 source="the paper's 50 m/s ± 30 % (project's choice); the largest over the "
                        "vortex's track",
                 none_text="no vortex at the 14 ns frame"),
           Check("R3", 89, "its rim speed, lab frame", "vortices.snapshot.0.track_rim_speed_lab",
                 35.0, 65.0, 50.0, 1.0, "m/s",
                 source="the paper's 50 m/s ± 30 % (project's choice); the largest over the "
                        "vortex's track, in the rigid wall's frame",
                 none_text="no vortex at the 14 ns frame")),
    "R4": (Check("R4", 250, "d of the 3 largest per frame", "vortices.largest3_diameter", 0.0,
                 5e-6, None, UM, "µm", band_text="< 5 µm",
                 source="the paper's 'less than 5 μm' (the vortices of its Fig. 9)"),
           Check("R4", 89, "size ratio 89/250, 3 largest per frame", "vortices.largest3_diameter",
                 2.0, 4.0, 3.0, digits=2, over=250,
                 source="the paper's 'three-fold decrease in diameter' (project's band "
                        "2–4)")),
    "R5": (Check("R5", 89, "Δu_FS", "freesurface.du_fs", 10.0, 18.0, 13.5, 1.0, "m/s",
                 source="the experiment's 14 m/s ± 4 m/s (project's choice; paper 13.5 m/s)"),),
    "R6": (_pm30("R6", 250, "Δu_FS", "freesurface.du_fs", 44.6, unit="m/s"),),
    "R7": tuple(Check("R7", v, "Δu_p/u_p", "freesurface.du_p_over_up", 0.07, 0.10, p, digits=3,
                      source="0.07–0.10, around the paper's 0.076–0.089 and steel's 0.089 "
                             "(project's choice)")
                for v, p in ((89, 6.75 / 89), (175, 14.5 / 175), (250, 22.3 / 250))),
    "R8": tuple(Check("R8", v, "t of the largest dispersion", "freesurface.t_max_dispersion",
                      paper=p, scale=NS, unit="ns", kind="length",
                      source="no band: the time depends on the specimen length, which the "
                             "paper does not give")
                for v, p in ((89, 40.8e-9), (250, 33.5e-9))),
    "R9": (_pm30("R9", 89, "Re", "reynolds.re", 0.029, digits=2),
           _pm30("R9", 250, "Re", "reynolds.re", 0.87, digits=2)),
    "R10": (Check("R10", 89, "τ = l/U_s", "distributions.relaxation_time", 8e-9, 15e-9, 11.5e-9,
                  NS, "ns", source="the paper's 11.5 ns, band 8–15 ns (project's choice)",
                  none_text="none found"),),
    "R11": (Check("R11", 250, "ejected elements", "ejecta.n_ejecta_final", 1, INF, None,
                  band_text="> 0", source="the paper: ejection at 250 m/s"),
            Check("R11", 89, "ejected elements", "ejecta.n_ejecta_final", 0, 0, 0,
                  band_text="0", source="the paper: no ejection at 89 m/s")),
    "R12": (Check("R12", 89, "interior cracks above the chance floor",
                  "breaks.compression_cracks.n_cracks_above_floor", 0, 0, 0, band_text="0",
                  source="the paper: no fracture inside grains in compression; counted at "
                         "least L* long, L* where breaks placed at random give fewer than "
                         "one crack on average"),),
}

#: what the paper and the experiments report, per (row, velocity)
PAPER = {
    ("R1", 250): "8.0 GPa", ("R2", 89): "non-uniform, 35–45 µm from the impact end",
    ("R3", 89): "transient (a few ns), the two major ones 10–15 µm across, one in a grain, one "
                "at a triple point; that one (Fig. 7b) about 10 µm across, circumferential "
                "velocity 50 m/s, read off a vector plot; shear rate ~1e7 1/s",
    ("R4", 250): "ubiquitous, < 5 µm; ~3× smaller than at 89 m/s",
    ("R5", 89): "13.5 m/s", ("R6", 250): "44.6 m/s", ("R7", 89): "6.75/89 = 0.076",
    ("R7", 175): "14.5/175 = 0.083", ("R7", 250): "22.3/250 = 0.089", ("R8", 89): "40.8 ns",
    ("R8", 250): "33.5 ns", ("R9", 89): "0.029 (ρ 9.13 g/cm³, η 252 dyn s/cm²)",
    ("R9", 250): "0.87 (ρ 9.48 g/cm³, η 29 dyn s/cm²)",
    ("R10", 89): "Poisson-like in the front → Maxwellian behind; multi-peaked; τ ≈ 11.5 ns",
    ("R11", 250): "ejection; by grain-boundary cracks parallel to the surface; ejecta almost "
                  "along the wave at ~1.3× the mean free-surface velocity",
    ("R11", 89): "no ejection", ("R12", 89): "no fracture inside grains",
}
EXPERIMENT = {
    ("R1", 250): "jump conditions 9.6 GPa",
    ("R5", 89): "14 m/s (Mescheryakov, 178 m/s symmetric)", ("R7", 250): "steel 12.4/139 = 0.089",
    ("R9", 89): "threshold ~1 (Mescheryakov)", ("R9", 250): "threshold ~1 (Mescheryakov)",
    ("R11", 250): "ejecta (Remiot et al.)", ("R12", 89): "shear bands and fracture",
}

#: the quantity and its definition, in this project's words (concise; the full definitions
#: are in the report's section "Definitions in full")
DEFINITIONS = {
    "R1": "mean longitudinal stress −σyy (Eq. 1) of the steady state: per 2 µm column the "
          "elements below the first cell (from the front down) whose mean u_y reaches 0.97 v, "
          "more than 3 µm above the impact end, in the frames with the mean front between "
          "15 µm and 0.8 L; p = −(σxx+σyy)/2 of the same elements and the momentum jump "
          "ρ00 U_s v (ρ00 the specimen's unloaded density, U_s measured) beside it",
    "R2": "per 2 µm column the first crossing of u_y = v/2 scanning down "
          "from the undisturbed top (u_y = vy + v); mean over the columns, height above the "
          "impact end",
    "R3": "Graftieaux Γ2 > 2/π cores of the gridded velocity field, a Lamb–Oseen "
          "vortex fitted to the element velocities (d = 2 × 1.1209 r_c, v_θ its peak); "
          "the largest at the 14 ns frame; its rim speed, the largest azimuthal average of "
          "|u_θ| in 1 µm rings over its rim (r_v/2 to r_v), relative to the mean velocity of "
          "its disk (local mean) and in the rigid wall's frame (lab), each the largest over "
          "the vortex's track",
    "R4": "as R3; per frame the mean d of its 3 largest vortices, the median over the frames "
          "with the front inside the specimen: at 250 m/s, and at 89 m/s over 250 m/s per "
          "seed (the size ratio); the median d of all detections beside it",
    "R5": "Δu_FS = standard deviation over the n free-surface grains of each grain's mean "
          "free-surface u_y, when the mean first reaches v (half of the 2v rise); its "
          "sampling error per run Δu_FS/√(2(n−1)); R5, R6, R7 and R9 restate this one "
          "measurement",
    "R6": "Δu_FS, as R5 (the same measurement)",
    "R7": "Δu_p/u_p with Δu_p = Δu_FS/2 (R5) and u_p = v: R5's measurement restated",
    "R8": "time after impact of the largest Δu_FS during the rise (10–90 % of 2v); depends on "
          "the specimen length",
    "R9": "Re = ρ D Δu_p/η: ρ of the jump conditions, D = 12 µm, Δu_p "
          "of R5/R6 (their measurement restated), η = the run's C_n (Grady's model at the jump "
          "pressure)",
    "R10": "τ = l/U_s, l = the distance behind the front where the fraction of "
           "grains whose u_y, less the grain's least-squares affine velocity field (mean "
           "motion, gradient, rotation), is not normal (D'Agostino–Pearson p < 0.05) falls "
           "through 0.2 (6 µm bins, all frames)",
    "R11": "ejecta = specimen elements outside the largest cluster of pairs closer than r_max, "
           "above the free surface and faster than it by > 5 % of v, at the last frame, "
           "detached after the front reached the surface",
    "R12": "cracks = clusters of interior (gb = 0) broken-link midpoints, two breaks connected "
           "within 1.5 µm, a crack ≥ 3 µm long; breaks behind the front, > 3 µm from the "
           "impact end, before the front reaches the free surface; counted at least L* long, "
           "L* the length where the same number of breaks placed at random over the eligible "
           "interior link sites (20 draws) gives fewer than one crack on average",
}

ROW_TITLES = {
    "R1": "steady shock stress", "R2": "wave front at 14 ns", "R3": "vortices",
    "R4": "vortices", "R5": "free-surface dispersion", "R6": "free-surface dispersion",
    "R7": "Δu_p/u_p", "R8": "time of the largest dispersion", "R9": "grain Reynolds number",
    "R10": "velocity distributions, relaxation", "R11": "ejection from the free surface",
    "R12": "fracture inside grains in compression",
}


# ---------------------------------------------------------------------------------------------
# values and verdicts


def get(metrics, path):
    """metrics["a"]["b"]... for path "a.b..." (None if any part is missing)."""
    cur = metrics
    for key in path.split("."):
        if isinstance(cur, list):
            try:
                cur = cur[int(key)]
            except (ValueError, IndexError):
                return None
        elif isinstance(cur, dict) and key in cur:
            cur = cur[key]
        else:
            return None
    return cur


def _finite(x):
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def check_values(check, groups):
    """[(seed, value)] of a check over the runs ``groups`` ({v: [metrics, ...]}); None values
    where a run lacks the metric (kept, to count them)."""
    runs = groups.get(check.v, [])
    if check.over is None:
        return [(m.get("seed"), get(m, check.metric)) for m in runs]
    below = {m.get("seed"): get(m, check.metric) for m in groups.get(check.over, [])}
    out = []
    for m in runs:
        a, b = get(m, check.metric), below.get(m.get("seed"))
        out.append((m.get("seed"), a / b if _finite(a) and _finite(b) and b else None))
    return out


def inside(check, x):
    lo = -INF if check.lo is None else check.lo
    hi = INF if check.hi is None else check.hi
    return lo - 1e-12 * abs(lo) <= x <= hi + 1e-12 * abs(hi)


def evaluate(check, values, n_runs=None):
    """The verdict of ``check`` for the per-seed ``values`` ([(seed, value or None)] or a list
    of numbers).

    Returns a dict: status ('within', 'outside', 'length-dependent', 'no data', 'none
    found'), text (e.g. 'within band (5/5 seeds)', 'outside: 27 µm vs 35–45 µm (−23 %)'),
    mean, std (ddof 1; None for one value), n, n_runs, values, seeds, n_inside.
    """
    pairs = [v if isinstance(v, tuple) else (None, v) for v in values]
    seeds = [s for s, x in pairs if _finite(x)]
    vals = [float(x) for _, x in pairs if _finite(x)]
    n_runs = len(pairs) if n_runs is None else n_runs
    out = {"check": check.key, "row": check.row, "v": check.v, "label": check.label,
           "band": [check.lo, check.hi], "band_text": check.band(), "paper": check.paper,
           "unit": check.unit, "scale": check.scale, "source": check.source,
           "values": vals, "seeds": seeds, "n": len(vals), "n_runs": n_runs,
           "mean": None, "std": None, "n_inside": None}
    if not vals:
        out["status"] = "no data" if n_runs == 0 else "none found"
        out["text"] = (f"no run at {check.v} m/s" if n_runs == 0 else
                       f"{check.none_text} (in {n_runs} run{'s' if n_runs > 1 else ''})")
        return out
    arr = np.array(vals)
    mean = float(arr.mean())
    out["mean"] = mean
    out["std"] = float(arr.std(ddof=1)) if len(arr) > 1 else None
    missing = n_runs - len(vals)
    tail = f"; none in {missing} of {n_runs} runs" if missing > 0 else ""
    if check.kind == "length":
        out["status"] = "length-dependent"
        if check.paper:
            ratio = mean / check.paper
            out["ratio"] = ratio
            out["text"] = (f"length-dependent: {check.show(mean)} vs the paper's "
                           f"{check.show(check.paper)} (ratio {ratio:.2f})" + tail)
        else:
            out["text"] = "length-dependent" + tail
        return out
    n_in = sum(inside(check, x) for x in vals)
    out["n_inside"] = n_in
    seeds_note = f" ({n_in}/{len(vals)} seeds)" if len(vals) > 1 else ""
    if inside(check, mean):
        out["status"] = "within"
        out["text"] = "within band" + seeds_note + tail
        return out
    out["status"] = "outside"
    edge = check.lo if check.lo is not None and mean < check.lo else check.hi
    dev = ""
    if edge not in (None, 0) and math.isfinite(edge):
        dev = f" ({100 * (mean - edge) / abs(edge):+.0f} %)".replace("-", "−")
    out["text"] = (f"outside: {check.show(mean)} vs {check.band()}{dev}" + seeds_note
                   + tail)
    return out


def by_velocity(runs):
    """{v: [metrics, ...]} with v rounded to 1 m/s, sorted by v."""
    out = {}
    for m in runs:
        out.setdefault(int(round(m["v"])), []).append(m)
    return dict(sorted(out.items()))


def evaluate_all(groups):
    """{check key: verdict dict} of every check of :data:`BANDS`."""
    out = {}
    for checks in BANDS.values():
        for c in checks:
            out[c.key] = evaluate(c, check_values(c, groups), len(groups.get(c.v, [])))
    return out


# ---------------------------------------------------------------------------------------------
# R10: why there is no relaxation time


def relaxation_reason(runs):
    """Why a run has no relaxation length, from its metrics' relaxation curve (None if it has
    one or nothing is known)."""
    parts = []
    for m in runs:
        if _finite(get(m, "distributions.relaxation_length")):
            continue
        curve = get(m, "distributions.relaxation_curve")
        seed = m.get("seed")
        if not curve:
            parts.append(f"seed {seed}: no relaxation curve in its metrics")
            continue
        d = np.array([np.nan if x is None else x for x in curve["distance"]], dtype=float)
        f = np.array([np.nan if x is None else x for x in curve["fraction_non_maxwellian"]],
                     dtype=float)
        thr = curve.get("max_fraction", 0.2)
        ok = np.isfinite(f) & (d > 0)
        if not ok.any():
            parts.append(f"seed {seed}: no grain of ≥ 20 elements behind the front in enough "
                         "frames (no bin with ≥ 3 grain samples)")
            continue
        k = int(np.nanargmin(np.where(ok, f, np.nan)))
        below = ok & (f <= thr)
        if below.any():
            parts.append(f"seed {seed}: the non-normal fraction reaches {f[k]:.2f} at "
                         f"{d[k] * UM:.0f} µm but not in two successive bins (bins to "
                         f"{np.nanmax(d[ok]) * UM:.0f} µm behind the front)")
        else:
            parts.append(f"seed {seed}: the non-normal fraction stays above {thr:g} out to "
                         f"{np.nanmax(d[ok]) * UM:.0f} µm behind the front (lowest "
                         f"{f[k]:.2f} at {d[k] * UM:.0f} µm)")
    return "; ".join(parts) if parts else None


# ---------------------------------------------------------------------------------------------
# findings (the reasons, written by hand)


FINDINGS_FILES = ("findings.json", "findings.md")


def load_findings(folder):
    """The reasons/notes of the report folder, keyed by row id ('R2') or row and velocity
    ('R7@250'): ``findings.json`` ({"R2": "text", ...}) or ``findings.md`` (sections '## R2'
    or '## R7@250' followed by their text, or lines '- R2: text'). {} if there is neither.
    Returns (findings, the file read or None)."""
    folder = Path(folder)
    js = folder / "findings.json"
    if js.is_file():
        data = json.loads(js.read_text())
        if not isinstance(data, dict):
            raise ValueError(f"{js}: expected an object keyed by row id, e.g. "
                             '{"R2": "the reason ..."}')
        return {str(k).strip(): (" ".join(v) if isinstance(v, list) else str(v)).strip()
                for k, v in data.items()}, js
    md = folder / "findings.md"
    if md.is_file():
        out, key, buf = {}, None, []
        head = re.compile(r"^#{2,}\s*(R\d+(?:\s*@\s*\d+)?)\b[\s:—-]*(.*)$")
        item = re.compile(r"^[-*]\s*\**(R\d+(?:\s*@\s*\d+)?)\**\s*[:—-]\s*(.+)$")
        for line in md.read_text().splitlines():
            h = head.match(line.strip())
            it = item.match(line.strip())
            if h:
                if key:
                    out[key] = " ".join(buf).strip()
                key, buf = re.sub(r"\s+", "", h.group(1)), [h.group(2)] if h.group(2) else []
            elif it and key is None:
                out[re.sub(r"\s+", "", it.group(1))] = it.group(2).strip()
            elif key is not None and line.strip():
                buf.append(line.strip())
        if key:
            out[key] = " ".join(buf).strip()
        return {k: v for k, v in out.items() if v}, md
    return {}, None


def finding_for(findings, row, v):
    """The finding of row ``row`` at velocity ``v``: 'R7@250' first, then 'R7'; '—' if none."""
    for key in (f"{row}@{v}", f"{row} @{v}", f"{row}"):
        if key in findings and findings[key]:
            return findings[key]
    return "—"


# ---------------------------------------------------------------------------------------------
# the main table


def _project_cell(verdicts, checks, extra=""):
    parts = []
    for c in checks:
        vd = verdicts[c.key]
        if vd["mean"] is None:
            val = vd["text"] if vd["status"] in ("no data", "none found") else "—"
        else:
            val = c.show(vd["mean"], unit=False)
            if vd["std"] is not None and vd["std"] > 1e-6 * abs(vd["mean"]):
                val += f" ± {vd['std'] * c.scale:.2g}"      # (no '± 0' for equal seeds)
            val += (f" {c.unit}" if c.unit else "") + f" (n = {vd['n']})"
        parts.append(f"{c.label}: {val}" if len(checks) > 1 or c.over else val)
    return "; ".join(parts) + (f"; {extra}" if extra else "")


def table(groups, findings=None, extras=None):
    """The rows of the main table: one per result and velocity (in the order of
    :data:`BANDS`), dicts with id, v, quantity, paper, experiment, project, verdict, reason,
    checks (their verdict dicts)."""
    findings = findings or {}
    extras = extras or {}
    verdicts = evaluate_all(groups)
    rows = []
    for rid, checks in BANDS.items():
        # a ratio check (R4's 89/250) belongs to the row of its denominator's velocity
        order = []
        for c in checks:
            if (c.over or c.v) not in order:
                order.append(c.over or c.v)
        for v in order:
            cs = [c for c in checks if (c.over or c.v) == v]
            verdict = "; ".join((f"{c.label}: " if len(cs) > 1 else "") + verdicts[c.key]["text"]
                                for c in cs)
            rows.append({
                "id": rid, "v": v,
                "quantity": f"{ROW_TITLES[rid]}, {v} m/s: {DEFINITIONS[rid]}",
                "paper": PAPER.get((rid, v), "—"), "experiment": EXPERIMENT.get((rid, v), "—"),
                "project": _project_cell(verdicts, cs, extras.get((rid, v), "")),
                "verdict": verdict, "reason": finding_for(findings, rid, v),
                "checks": [verdicts[c.key] for c in cs]})
    return rows, verdicts


def band_table():
    """[(check, band text, paper, source)] of every check, for the report."""
    out = []
    for checks in BANDS.values():
        for c in checks:
            out.append((c, c.band() if c.kind == "band" else "— (length-dependent)",
                        c.show(c.paper) if c.paper is not None else "—", c.source))
    return out
