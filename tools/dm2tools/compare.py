"""Two analyses of one run compared metric by metric: ``dm2 compare A B``.

The analysis of a run is reproducible to round-off, not bit for bit, across machines: numpy
picks its exp and its BLAS kernels by CPU (its own AVX-512 routines where the CPU has them,
within 1 ulp of the C library's; OpenBLAS's kernels by CPU family), and the fits and sums of
the analyses move in their last digits. ``RTOL`` is the tolerance to which the metrics of one
run agree between CPUs, and the verdicts of the validation checks are equal
(lammps-pkg-dm2/doc/model.md, "Reproducibility across machines", gives the measurement).

A and B are metrics.json files of ``dm2 analyze`` (one run's, ``<run>/analysis/metrics.json``,
or a report's) or folders holding one. Floats are compared relative to the larger of the two,
everything else (counts, flags, strings, None) exactly; the verdicts are those of
:func:`dm2tools.validation.evaluate_all` on each run's metrics.
"""

import json
import math
from pathlib import Path

#: relative tolerance of a float metric between two machines (doc/model.md, "Reproducibility
#: across machines"). The vortex fits stop within their convergence tolerance (xtol = 1e-8) of
#: a minimum, so two fits that differ by round-off agree to about that, and so do the metrics
#: made of them; the rest of the analysis agrees to ~1e-14. Measured on the 89 m/s run of seed
#: 12345: 1.5e-14 between numpy's AVX-512 and AVX2 code, 1.2e-11 between the compiled fit and
#: numpy's AVX-512 exp (tests/python/test_metrics_unchanged.py: 1.1e-14 on the synthetic runs)
RTOL = 1e-8


def leaves(tree, path=""):
    """(path, value) of every number, string, boolean and None of a metrics tree."""
    if isinstance(tree, dict):
        for key, value in tree.items():
            yield from leaves(value, f"{path}/{key}")
    elif isinstance(tree, list):
        for k, value in enumerate(tree):
            yield from leaves(value, f"{path}[{k}]")
    else:
        yield path, tree


def relative_difference(x, y):
    """|x - y| relative to the larger of |x|, |y| (0 when equal, NaN against NaN included)."""
    if x == y or (x != x and y != y):
        return 0.0
    if x != x or y != y or math.isinf(x) or math.isinf(y):
        return math.inf
    return abs(x - y) / max(abs(x), abs(y))


def differences(expected, got, rtol=RTOL, ignore=()):
    """The leaves of ``got`` that are not those of ``expected``, sorted by path, as (path,
    expected value, got value): floats beyond ``rtol`` of the larger of the two, anything else
    not equal, a leaf missing on either side ("<missing>"). Paths starting with one of
    ``ignore`` (and, with any ``ignore``, a report's run paths) are left out."""
    a = {k: v for k, v in leaves(expected) if not (ignore and ignored(k, ignore))}
    b = {k: v for k, v in leaves(got) if not (ignore and ignored(k, ignore))}
    out = [(k, a.get(k, "<missing>"), b.get(k, "<missing>")) for k in a.keys() ^ b.keys()]
    for key in a.keys() & b.keys():
        x, y = a[key], b[key]
        if isinstance(x, float) and isinstance(y, float):
            if relative_difference(x, y) > rtol:
                out.append((key, x, y))
        elif type(x) is not type(y) or x != y:
            out.append((key, x, y))
    return sorted(out, key=lambda row: row[0])


def largest_float_difference(expected, got):
    """(relative difference, path) of the float leaf that differs most (0.0, None if none)."""
    a, b = dict(leaves(expected)), dict(leaves(got))
    best = (0.0, None)
    for key in a.keys() & b.keys():
        if isinstance(a[key], float) and isinstance(b[key], float):
            d = relative_difference(a[key], b[key])
            if d > best[0]:
                best = (d, key)
    return best


def is_report(metrics):
    """Whether a metrics tree is a report's (runs, verdicts, ...) rather than one run's."""
    return isinstance(metrics.get("runs"), list) and isinstance(metrics.get("verdicts"), dict)


def verdicts(metrics):
    """{check key: status} of the validation checks: a report's own, or those of one run's
    metrics."""
    if is_report(metrics):
        return {key: vd["status"] for key, vd in metrics["verdicts"].items()}
    from .validation import by_velocity, evaluate_all

    return {key: vd["status"] for key, vd in evaluate_all(by_velocity([metrics])).items()}


#: leaves that are not results: a run folder's path, a report's command line, date and commit
IGNORE = ("/run", "/command", "/generated", "/git")


def ignored(path, ignore=IGNORE):
    """Whether a leaf's path is one of ``ignore`` or a run's path inside a report."""
    return path.startswith(tuple(ignore)) or path.endswith("/run")


def load(path):
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file or folder (a metrics.json, or a run or "
                                "report folder holding one)")
    if path.is_dir():
        for candidate in (path / "metrics.json", path / "analysis" / "metrics.json"):
            if candidate.is_file():
                path = candidate
                break
        else:
            raise FileNotFoundError(f"{path}: no metrics.json in it or in its analysis/")
    return json.loads(path.read_text())


def compare(a, b, rtol=RTOL):
    """The comparison of two metrics trees: a dict with the number of leaves, the largest
    float difference, the differences beyond ``rtol`` and the verdicts that differ."""
    rel, where = largest_float_difference(a, b)
    va, vb = verdicts(a), verdicts(b)
    return {"leaves": sum(1 for _ in leaves(a)),
            "floats": sum(1 for _, x in leaves(a) if isinstance(x, float)),
            "largest": rel, "largest_at": where,
            "differences": differences(a, b, rtol, IGNORE),
            "verdicts": len(va),
            "verdicts_differ": sorted(k for k in va.keys() | vb.keys() if va.get(k) != vb.get(k))}


def main(args):
    """``dm2 compare A B [--rtol R]``: prints the comparison; 0 when every metric agrees within
    rtol and every verdict is equal, 1 otherwise."""
    a, b = load(args.a), load(args.b)
    res = compare(a, b, args.rtol)
    print(f"{res['leaves']} metrics ({res['floats']} floats); largest relative difference "
          f"{res['largest']:.3g}" + (f" ({res['largest_at']})" if res["largest_at"] else ""))
    for key, x, y in res["differences"]:
        print(f"  differs beyond {args.rtol:g}: {key}: {x!r} against {y!r}")
    print(f"{res['verdicts']} verdicts, {len(res['verdicts_differ'])} differ"
          + (": " + ", ".join(res["verdicts_differ"]) if res["verdicts_differ"] else ""))
    ok = not res["differences"] and not res["verdicts_differ"]
    print("same within the tolerance" if ok else "NOT the same within the tolerance")
    return 0 if ok else 1
