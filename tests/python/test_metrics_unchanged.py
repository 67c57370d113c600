"""The metrics of the synthetic runs, number for number, as the analysis gave them before its
declarations were gathered into dm2tools.catalog (commit 512127f, the pipeline's if-chain):
tests/python/data/metrics_<case>.json, written by this file's ``main`` with that code.

A change of dm2tools.synthetic changes the runs, so these files have to be made again with
the old code on the new runs: ``python tests/python/test_metrics_unchanged.py write OUT`` with
the new dm2tools, then ``... analyse OUT`` with the old one on PYTHONPATH; a change of the analysis that changes a number is a change of
these files, said in its commit."""

import json
import sys
from pathlib import Path

import pytest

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
    for key in expected:
        assert got[key] == expected[key], key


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
