"""pair dm2 keeps only the history values a run can use: in 2D 4 per pair (link, plastic
stretch, previous damping force) while no coefficient set has tangential forces and 7 otherwise
(shear spring, plastic shear strain too), in 3D 5 and 9 (the z components too); doc/pair_dm2.rst,
"Restart info". The layout is storage only: these tests run the same lattice with both layouts and
across every change between them (in one process, between runs; through a restart, either way)
and ask for the same trajectory.

Compact and full layout are told apart by a second atom type with no atoms: its coefficients
(with or without tangential forces) decide the layout and act on no pair. Tolerance: positions
to 1e-12 r0, the counters of links and broken links exactly, the cumulative dissipation to
1e-12 relative -- the same law on the same pairs, so only round-off may differ (none is
expected: the values are copied, not recomputed).
"""

import numpy as np

from dm2decks import ALPHA, CN, D, RMAX, RMIN, hex_lattice, read_dump, temperature_for_vrms

DT = 1.0e-11
SEED = 771203
# the paper's model with a tension plateau (rs < rmax) so that plastic stretch is stored too
PAPER = f"rs {1.006 * D}"
FULL = "ct 5.0 kt 5.0e10 gammay 0.002 gammares 0.01 mu 0.3"
THERMO = ("thermo_style custom step c_dm2[1] c_dm2[2] c_dm2[3] c_dm2[4]\n"
          "thermo_modify format float %.17g\nthermo 50\n")
DUMP = "write_dump all custom {f} id x y vx vy omegaz modify sort id format float %.17g\n"
RESTARTED = ("read_restart {rst}\nneighbor 2.0e-7 bin\nneigh_modify delay 0 every 1 check yes\n"
             "comm_modify vel yes\nfix nve all nve/sphere disc\nfix 2d all enforce2d\n"
             f"compute dm2 all pair dm2\ntimestep {DT}\n" + THERMO)


def coeff(types, extra):
    return f"pair_coeff {types} {ALPHA} 1 2 {D} {RMIN} {RMAX} {CN} {extra}\n"


def deck(full_layout, tail):
    """16 x 10 lattice at 80 m/s rms (links break, contacts form, some links yield) with the
    paper's model on its elements; type 2 (no atoms) has tangential forces iff full_layout."""
    head = hex_lattice(16, 10, extra_coeff=PAPER).replace("create_box 1 box", "create_box 2 box")
    return (head + coeff("1*2 2", FULL if full_layout else "")
            + f"velocity all create {temperature_for_vrms(80.0)} {SEED} dist gaussian\n"
            f"timestep {DT}\n" + THERMO + tail)


def last_thermo(log):
    rows = []
    for line in log.splitlines():
        parts = line.split()
        if len(parts) == 5:
            try:
                rows.append([float(x) for x in parts])
            except ValueError:
                pass
    return rows[-1]


def assert_same(run_a, dump_a, run_b, dump_b, counters=True):
    """Same positions and links now; with counters also the same cumulative dissipation,
    broken and formed links (these count from the start of the process: not after a restart)."""
    a, b = read_dump(dump_a), read_dump(dump_b)
    assert np.array_equal(a[:, 0], b[:, 0])
    assert np.max(np.abs(a[:, 1:3] - b[:, 1:3])) < 1.0e-12 * D
    ta, tb = last_thermo(run_a.log), last_thermo(run_b.log)
    assert ta[0] == tb[0]
    assert ta[4] == tb[4], f"links differ: {ta} vs {tb}"
    if counters:
        assert ta[2:4] == tb[2:4], f"broken/formed differ: {ta} vs {tb}"
        assert abs(ta[1] - tb[1]) <= 1.0e-12 * abs(tb[1])
    return ta


def test_layouts_give_the_same_run_and_every_change_between_them_keeps_the_state(run_lmp, tmp_path):
    f = {k: tmp_path / f"{k}.dump" for k in ("c1", "f1", "c2", "f2", "r2", "q2")}
    rst_c, rst_f = tmp_path / "compact.restart", tmp_path / "full.restart"
    switch_on = coeff("1 1", PAPER + " " + FULL)

    # compact layout: run 100, restart, then tangential forces on (widened in place), run 100
    compact = run_lmp(deck(False, "run 100\n" + DUMP.format(f=f["c1"]) + f"write_restart {rst_c}\n"
                           + switch_on + "run 100\n" + DUMP.format(f=f["c2"]))).check()
    # full layout from the start: the same two runs
    full = run_lmp(deck(True, "run 100\n" + DUMP.format(f=f["f1"]) + f"write_restart {rst_f}\n"
                        + switch_on + "run 100\n" + DUMP.format(f=f["f2"]))).check()
    assert "Loop time" in compact.log and "Loop time" in full.log

    # first runs: the paper's model in either layout
    first_c = compact.log.split("Loop time")[0]
    first_f = full.log.split("Loop time")[0]
    ta = assert_same(type("R", (), {"log": first_c}), f["c1"], type("R", (), {"log": first_f}),
                     f["f1"])
    assert ta[2] > 0, "no link broke in the first run: the test would not see lost state"
    # second runs: widened compact history against the full one
    assert_same(compact, f["c2"], full, f["f2"])

    # a compact restart read into the full layout (tangential forces switched on)
    r2 = run_lmp(RESTARTED.format(rst=rst_c) + switch_on + "run 100\n"
                 + DUMP.format(f=f["r2"])).check()
    assert_same(r2, f["r2"], full, f["f2"], counters=False)
    # the damping forces of the last step came through too: the dissipation of the restarted
    # run equals that of the straight one's second run (1e-10 relative: a difference of sums)
    d_first = last_thermo(first_f)[1]
    d_straight = last_thermo(full.log)[1] - d_first
    assert abs(last_thermo(r2.log)[1] - d_straight) <= 1.0e-10 * abs(d_straight)

    # a full-layout restart read into the compact one (type 2 without tangential forces):
    # the paper's model continues as in the compact process without the switch
    q2 = run_lmp(RESTARTED.format(rst=rst_f) + coeff("1*2 2", "") + "run 100\n"
                 + DUMP.format(f=f["q2"])).check()
    ref = run_lmp(RESTARTED.format(rst=rst_c) + "run 100\n"
                  + DUMP.format(f=tmp_path / "ref.dump")).check()
    assert_same(q2, f["q2"], ref, tmp_path / "ref.dump", counters=False)
    d_q, d_ref = last_thermo(q2.log)[1], last_thermo(ref.log)[1]
    assert d_ref > 0 and abs(d_q - d_ref) <= 1.0e-12 * d_ref


def test_a_2d_system_that_leaves_its_plane_is_an_error(run_lmp):
    """The 2D layouts keep no z components (4 or 7 values per pair): pair dm2 stops a 2D run
    in which an element moves out of the plane instead of dropping what it would need. Without
    fix enforce2d, one element given a spin about x (LAMMPS itself refuses a z velocity in 2D)
    must stop the run, naming that element."""
    deck = (hex_lattice(8, 6).replace("fix 2d all enforce2d\n", "")
            + f"timestep {DT}\n"
            "set atom 17 omega 1.0e3 0.0 0.0\nrun 10\n")
    run = run_lmp(deck)
    assert run.returncode != 0
    text = run.log + run.stdout
    assert "Pair dm2 in 2D: element 17 is out of the plane" in text, text[-2000:]
    assert "fix enforce2d" in text
    # a spin about z (in the plane) runs
    ok = run_lmp(hex_lattice(8, 6) + f"timestep {DT}\n"
                 "set atom 17 omega 0.0 0.0 1.0e3\nrun 10\n").check()
    assert "Loop time" in ok.log
