"""The inline loop of pair dm2 (the paper's model; elastic links of the full model) against the
general law for every pair (`pair_style dm2 ... fastpath no`), in LAMMPS, over whole runs.

A thermalised lattice at 80 m/s rms (3D: 160 m/s) (links break, contacts form and slip, links yield in
shear; the heat fix conducts): the same trajectory both ways. Tolerance: positions to 1e-11
r0, spins and temperatures to 1e-9 relative, the counters of links exactly, the cumulative
dissipation to 1e-10 relative. The two paths do the same arithmetic up to the order of a few
operations (1/r as r / r^2, |dt|^2 against the squared yield limit), so they differ by
round-off, which in 200 steps of this lattice grows to ~1e-14 r0 (measured); a wrong term in
either path moves positions by > 1e-9 r0 within a few steps.
"""

import re

import numpy as np
import pytest

from dm2decks import D, hex_lattice, read_dump, temperature_for_vrms

SEED = 1234577
FULL = "ct 5.0 kt 5.0e10 gammay 0.002 gammares 0.01 mu 0.3"
SHEAR = "kt 5.0e10 gammay 0.002 gammares 0.01"    # shear resistance, no tangential damping
# the paper's model with the tension yield: links stretch plastically on the plateau and then
# carry their plastic stretch in the inline case (as the compacted specimens' links do)
YIELD = "rs 1.008e-6 tmelt 1356"
DUMP = ("write_dump all custom {f} id x y z omegax omegay omegaz c_pT "
        "modify sort id format float %.17g\n")


def deck(model, dim, fastpath, dump):
    extra = {"paper": "", "full": FULL, "shear": SHEAR, "yield": YIELD, "full+yield": FULL + " " + YIELD}[model]
    if dim == 3:
        extra = extra.replace("ct 5.0", f"ct {5.0 * D}").replace("kt 5.0e10", f"kt {5.0e10 * D}")
    head = hex_lattice(8 if dim == 3 else 16, 5 if dim == 3 else 10, extra_coeff=extra, dim=dim)
    head = head.replace("link/init", f"fastpath {fastpath} link/init")
    return (head
            + "fix T all property/atom temperature ghost yes\nset group all temperature 300\n"
            + "compute pT all property/atom temperature\n"
            + "fix heat all dm2/heat 385 401\n"
            + f"velocity all create {temperature_for_vrms(80.0 if dim == 2 else 160.0, dim)} {SEED} dist gaussian "
            + "units box\n"
            + ("velocity all set NULL NULL 0.0 units box\n" if dim == 2 else "")
            + "timestep 1e-11\n"
            + "thermo_style custom step c_dm2[1] c_dm2[2] c_dm2[3] c_dm2[4]\n"
            + "thermo_modify format float %.17g\nthermo 200\nrun 200\n" + DUMP.format(f=dump))


def last_thermo(log):
    block = log.split("Loop time")[0].splitlines()
    return [float(x) for x in block[-1].split()]


@pytest.mark.parametrize("model,dim", [("paper", 2), ("full", 2), ("shear", 2), ("full", 3),
                                       ("yield", 2), ("full+yield", 2)])
def test_inline_loop_equals_general_law(run_lmp, tmp_path, model, dim):
    fast, slow = tmp_path / "fast.dump", tmp_path / "slow.dump"
    run_f = run_lmp(deck(model, dim, "yes", fast)).check()
    run_s = run_lmp(deck(model, dim, "no", slow)).check()
    a, b = read_dump(fast), read_dump(slow)
    assert np.array_equal(a[:, 0], b[:, 0])
    assert np.max(np.abs(a[:, 1:4] - b[:, 1:4])) < 1.0e-11 * D
    wscale = max(np.max(np.abs(b[:, 4:7])), 1.0)
    assert np.max(np.abs(a[:, 4:7] - b[:, 4:7])) <= 1.0e-9 * wscale
    np.testing.assert_allclose(a[:, 7], b[:, 7], rtol=1.0e-9, atol=0)
    tf, ts = last_thermo(run_f.log), last_thermo(run_s.log)
    assert tf[0] == ts[0] == 200
    assert tf[2:] == ts[2:], f"links broken/formed/now differ: {tf} vs {ts}"
    assert abs(tf[1] - ts[1]) <= 1.0e-10 * abs(ts[1])
    # the run exercised transitions, not only the inline states
    assert ts[2] > 0, "no link broke"
    assert np.max(b[:, 7]) > 300.0 + 1.0e-3, "no heat"
    if model not in ("paper", "yield"):
        assert np.max(np.abs(b[:, 4:7])) > 0, "no spin"
    if "yield" in model:
        # the links yielded: the plateau dissipates, so the run without the yield differs, by
        # far more than the 1e-10 the two paths may (measured: 5e-4 full, more without shear)
        plain = run_lmp(deck(model.replace("yield", "").rstrip("+") or "paper", dim, "no",
                             tmp_path / "plain.dump")).check()
        tp = last_thermo(plain.log)
        assert abs(tp[1] - ts[1]) > 1.0e-6 * abs(ts[1]), "no link yielded"


def test_fastpath_keyword_is_checked(run_lmp):
    """`fastpath maybe` is refused by pair dm2's own parsing with LAMMPS' boolean message (the
    log echoes the command, so finding the word "fastpath" in it would prove nothing); yes and
    no are accepted."""
    run = run_lmp("units si\npair_style dm2 1.1e-6 fastpath maybe\n")
    assert run.returncode != 0
    assert re.search(r"^ERROR: Expected boolean parameter instead of 'maybe' .*"
                     r"\(src/pair_dm2\.cpp:\d+\)$", run.stdout, flags=re.M), run.stdout[-2000:]
    for value in ("yes", "no"):
        run_lmp(f"units si\npair_style dm2 1.1e-6 fastpath {value}\n").check()
