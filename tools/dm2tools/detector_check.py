"""The vortex detector on synthetic fields with known answers (for the validation report).

A specimen-like field: 1 um elements on a dense hexagonal packing 96 um wide (periodic) and
68 um high, Voronoi grains of ~12 um, a plane shock front at 60 um (the material below at rest,
above it moving at -v, a tanh rise 1.5 um wide), and on it:

* **vortices**: :data:`TRUTH`, eight Lamb-Oseen vortices of known centre, diameter 2 r_v
  (r_v = 1.1209 r_c, the radius of the largest circumferential velocity) from 2 to 15 um and
  peak circumferential velocity v_theta from 0.1 v to 0.56 v (50 m/s at 89 m/s), both senses;
* **noise**: every element's velocity components get independent Gaussian noise of standard
  deviation ``noise`` (velocity noise at the 1 um scale of the elements), by default the
  spread of the element velocities inside the grains of the real runs behind the front.

The detector is the analysis' own per-frame search,
:func:`dm2tools.analysis.vortices.frame_vortices`, with the defaults of
:class:`~dm2tools.analysis.vortices.Vortices` (its threshold: v_theta >= 5 % of v, fit R^2 >=
0.5, r_v >= 0.75 um, Graftieaux Gamma_2 > 2/pi cores of >= pi (1 um)^2). A detection matches a
true vortex of the same sense whose centre is within max(1.5 um, r_v / 2) (one to one, nearest
first); unmatched detections are false, unmatched true vortices missed. On pure noise (the
same field without vortices) every detection is false.
"""

import math

import numpy as np

from .analysis.vortices import LAMB_OSEEN_RMAX, frame_vortices, grid_velocity
from .synthetic import hex_lattice, lamb_oseen_field, voronoi_grains

UM = 1e6
WIDTH = 96e-6
NX, NY = 96, 40
FRONT = 60e-6
#: the known vortices: (x, height above the impact end, diameter, v_theta / v, sense)
TRUTH = (
    (14e-6, 16e-6, 15e-6, 0.56, 1), (46e-6, 17e-6, 12e-6, 0.40, -1),
    (78e-6, 15e-6, 10e-6, 0.30, 1), (10e-6, 43e-6, 8e-6, 0.25, -1),
    (31e-6, 45e-6, 6e-6, 0.20, 1), (50e-6, 42e-6, 4e-6, 0.15, -1),
    (68e-6, 46e-6, 3e-6, 0.12, 1), (86e-6, 42e-6, 2e-6, 0.10, -1))

#: the detector's settings (Vortices' defaults; min_vtheta = MIN_VTHETA_FRACTION * v)
DETECTOR = {"h": 0.5e-6, "sigma": 0.6e-6, "radius": 2e-6, "min_radius": 0.75e-6,
            "wall_margin": 3e-6}
MIN_VTHETA_FRACTION = 0.05
MIN_FIT_R2 = 0.5
DEFAULT_NOISE = 2.0


def specimen(seed=0):
    """Positions (N, 2), grain ids and y of the impact end of the synthetic specimen."""
    pos = hex_lattice(NX, NY, y0=0.5e-6)
    rng = np.random.default_rng(1000 + seed)
    mol = voronoi_grains(pos, int(round(WIDTH * pos[:, 1].max() / (math.pi * 36e-12))),
                         WIDTH, rng)
    return pos, mol, 0.0


def synthetic_field(v, noise, vortices=TRUTH, seed=0):
    """Element velocities (lab frame) of the synthetic field (module docstring)."""
    pos, mol, y_imp = specimen(seed)
    u = 0.5 * v * (1 - np.tanh((pos[:, 1] - y_imp - FRONT) / 0.75e-6))     # u_y = vy + v
    vel = np.zeros_like(pos)
    vel[:, 1] = u - v
    if vortices:
        vs = [(x, y_imp + y, d / (2 * LAMB_OSEEN_RMAX), f * v, s)
              for x, y, d, f, s in vortices]
        vel += lamb_oseen_field(pos, vs, width=WIDTH)
    rng = np.random.default_rng(seed)
    vel += rng.normal(0.0, noise, vel.shape)
    return pos, vel, mol, y_imp


def detect(pos, vel, mol, y_imp, v):
    """The analysis' per-frame vortex search on one field."""
    d = DETECTOR
    return frame_vortices(pos, vel, mol, 0.0, WIDTH, y_imp, d["h"], d["sigma"], d["radius"],
                          MIN_VTHETA_FRACTION * v, d["min_radius"], d["wall_margin"])


def match(found, truth, y_imp=0.0):
    """One-to-one matches of detections to true vortices (same sense, centre within
    max(1.5 um, r_v / 2), nearest first). Returns (pairs [(i_true, j_found, distance)],
    missed true indices, false found indices)."""
    cand = []
    for i, (x, y, d, _, s) in enumerate(truth):
        tol = max(1.5e-6, 0.25 * d)
        for j, f in enumerate(found):
            if f["sign"] != s:
                continue
            dx = (f["x"] - x + WIDTH / 2) % WIDTH - WIDTH / 2
            dist = math.hypot(dx, f["y"] - y_imp - y)
            if dist <= tol:
                cand.append((dist, i, j))
    cand.sort()
    used_t, used_f, pairs = set(), set(), []
    for dist, i, j in cand:
        if i in used_t or j in used_f:
            continue
        used_t.add(i)
        used_f.add(j)
        pairs.append((i, j, dist))
    missed = [i for i in range(len(truth)) if i not in used_t]
    false = [j for j in range(len(found)) if j not in used_f]
    return pairs, missed, false


def run_check(v, noise=DEFAULT_NOISE, realisations=3, noise_only=5, noise_source=""):
    """The detector on ``realisations`` fields with :data:`TRUTH` and on ``noise_only`` fields
    of pure noise at ``noise`` and at twice it, at impact velocity ``v``. Returns a JSON-ready
    dict (per true vortex the found diameters and v_theta over the realisations)."""
    per_true = [{"x": x, "height": y, "diameter": d, "v_theta": f * v, "sign": s,
                 "found_diameter": [], "found_v_theta": [], "centre_error": []}
                for x, y, d, f, s in TRUTH]
    n_found = n_false = n_missed = 0
    false_list = []
    example = None
    for k in range(realisations):
        pos, vel, mol, y_imp = synthetic_field(v, noise, TRUTH, seed=k)
        found = detect(pos, vel, mol, y_imp, v)
        pairs, missed, false = match(found, TRUTH, y_imp)
        for i, j, dist in pairs:
            per_true[i]["found_diameter"].append(found[j]["radius"] * 2)
            per_true[i]["found_v_theta"].append(found[j]["v_theta"])
            per_true[i]["centre_error"].append(dist)
        n_found += len(pairs)
        n_missed += len(missed)
        n_false += len(false)
        false_list += [{"x": found[j]["x"], "height": found[j]["y"] - y_imp,
                        "diameter": 2 * found[j]["radius"], "v_theta": found[j]["v_theta"]}
                       for j in false]
        if k == 0:
            example = {"found": [{"x": f["x"], "height": f["y"] - y_imp,
                                  "diameter": 2 * f["radius"], "v_theta": f["v_theta"],
                                  "sign": f["sign"]} for f in found]}
    rel_err = []
    for t in per_true:
        t["n_found"] = len(t["found_diameter"])
        if t["n_found"]:
            t["mean_found_diameter"] = float(np.mean(t["found_diameter"]))
            t["mean_found_v_theta"] = float(np.mean(t["found_v_theta"]))
            rel_err += [abs(d / t["diameter"] - 1) for d in t["found_diameter"]]
    pure = {}
    for mult in (1, 2):
        counts = []
        for k in range(noise_only):
            pos, vel, mol, y_imp = synthetic_field(v, mult * noise, (), seed=100 + k)
            counts.append(len(detect(pos, vel, mol, y_imp, v)))
        pure[f"{mult}x"] = {"noise": mult * noise, "fields": noise_only,
                            "false_detections": int(sum(counts)), "per_field": counts}
    return {"v": v, "noise": noise, "noise_source": noise_source,
            "threshold_v_theta": MIN_VTHETA_FRACTION * v, "realisations": realisations,
            "n_true": len(TRUTH) * realisations, "found": n_found, "missed": n_missed,
            "false": n_false, "false_detections": false_list,
            "median_abs_diameter_error": float(np.median(rel_err)) if rel_err else None,
            "max_abs_diameter_error": float(np.max(rel_err)) if rel_err else None,
            "vortices": per_true, "pure_noise": pure, "example": example}


def field_for_figure(v, noise, seed=0):
    """The first realisation's vorticity (for the figure): (x, y) cell centres in um (height
    above the impact end), the vorticity dv/dx - du/dy (1/s, (ny, nx)) of the gridded field
    (0.5 um cells, 0.6 um kernel, as the detector's)."""
    pos, vel, _, y_imp = synthetic_field(v, noise, TRUTH, seed=seed)
    d = DETECTOR
    field = grid_velocity(pos, vel, 0.0, WIDTH, y_imp, pos[:, 1].max() + 1e-6,
                          h=d["h"], sigma=d["sigma"])
    _, dudy = np.gradient(field.u, field.h, axis=(1, 0))
    dvdx, _ = np.gradient(field.v, field.h, axis=(1, 0))
    return field.x * UM, (field.y - y_imp) * UM, dvdx - dudy
