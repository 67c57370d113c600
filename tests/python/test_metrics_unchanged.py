"""The metrics of the synthetic runs, number for number, as the analysis gave them before its
declarations were gathered into dm2tools.catalog (commit 512127f, the pipeline's if-chain):
tests/python/data/metrics_<case>.json, written by this file's ``main`` with that code.

A change of dm2tools.synthetic changes the runs, so these files have to be made again with
the old code on the new runs: ``python tests/python/test_metrics_unchanged.py write OUT`` with
the new dm2tools, then ``... analyse OUT`` with the old one on PYTHONPATH; a change of the analysis that changes a number is a change of
these files, said in its commit.

The stored numbers were made on another machine, so they are compared per metric within a
tolerance, not bit for bit: numpy picks its exp and its BLAS kernels by CPU (AVX-512 or AVX2,
OpenBLAS's SkylakeX or Haswell, ...), and the analysis' fits and sums move in their last
digits. Measured on one machine (Intel Xeon with AVX-512, numpy 2.4.6, 2026-12-21), numpy's full
dispatch and numpy held to AVX2 (NPY_ENABLE_CPU_FEATURES) against the stored files and each
other: at most 6 of the 210 values of a case differ, by at most 1.1e-14 relative (front/t0_start,
an intercept of -1.5e-11 s; the rest below 3e-15). RTOL = 1e-8 (dm2tools.compare.RTOL, the
tolerance of ``dm2 compare`` between machines: the vortex fits' own convergence tolerance) is
1e6 times that; a real change of the analysis moves a metric by far more (test_a_slip_exceeds_the_tolerance: the
Lamb-Oseen constant 0.6382 written 0.638, a change of 3e-4, moves the vortex metrics).
Integers, strings, booleans and None are compared exactly (a vortex count, a verdict).
"""

import json
import sys
from pathlib import Path

import pytest

from dm2tools.compare import RTOL, differences

DATA = Path(__file__).resolve().parent / "data"

#: the synthetic runs: keyword arguments of dm2tools.synthetic.demo_run
CASES = {"demo": {}, "demo_without_fs_grains": {"write_fs": False, "seed": 5}}


def metrics_of(folder, case, write=True):
    """metrics.json of ``dm2 analyze`` on the synthetic run ``case`` written into ``folder``
    (``write``: written first), as JSON text with the folder written <run>."""
    from dm2tools.pipeline import analyze_run
    from dm2tools.synthetic import demo_run

    path = Path(folder) / case
    if write:
        demo_run(path, **CASES[case])
    metrics = analyze_run(path).metrics
    return json.dumps(metrics, indent=1).replace(str(path), "<run>")


@pytest.mark.parametrize("case", sorted(CASES))
def test_metrics_as_before(case, tmp_path):
    expected = json.loads((DATA / f"metrics_{case}.json").read_text())
    got = json.loads(metrics_of(tmp_path, case))
    assert got.keys() == expected.keys()
    assert differences(expected, got) == []


def test_a_slip_exceeds_the_tolerance(tmp_path, monkeypatch):
    """The Lamb-Oseen peak constant 0.6382 written 0.638 (a plausible slip, 3e-4): the vortex
    metrics move beyond RTOL, the rest stay."""
    from dm2tools.analysis import vortices

    from dm2tools.synthetic import demo_run

    expected = json.loads((DATA / "metrics_demo.json").read_text())
    demo_run(tmp_path / "demo", **CASES["demo"])     # the run as always, then the slip
    monkeypatch.setattr(vortices, "LAMB_OSEEN_VMAX", 0.638)
    diff = differences(expected, json.loads(metrics_of(tmp_path, "demo", write=False)))
    assert diff and all("vorti" in key for key, _, _ in diff), diff[:5]


def main(what, out):
    from dm2tools.synthetic import demo_run

    for case in CASES:
        if what == "write":
            demo_run(Path(out) / case, **CASES[case])
        else:
            text = metrics_of(out, case, write=False)
            (DATA / f"metrics_{case}.json").write_text(text + "\n")


if __name__ == "__main__":
    main(*sys.argv[1:])
