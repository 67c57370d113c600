"""tools/dm2tools/deck.py, the decks' checks that LAMMPS cannot make and the hold of a run
folder, on its own (the decks' use of it: tests/python/test_bad_input.py)."""

import json
import os
import re
import subprocess
from pathlib import Path

import pytest

from dm2tools import deck

INPUTS = Path(__file__).resolve().parents[2] / "inputs"
INDEX = re.compile(r"^variable\s+(\w+)\s+index\s+(\S+)", re.M)


def index_variables(name):
    """{name: default} of the index variables a deck defines (its -var variables)."""
    return dict(INDEX.findall((INPUTS / name).read_text()))


@pytest.mark.parametrize("name", ["impact.in", "build_polycrystal.in", "build_polycrystal_3d.in"])
def test_every_numeric_variable_is_checked(name):
    """The table names every variable of the deck (and of copper.in, which it includes) whose
    default is a number, with that default as its example, and no other."""
    table = deck.NUMBERS[name]
    own = {**index_variables("copper.in"), **index_variables(name)}
    numeric = {k: v for k, v in own.items() if deck.number_problem(v) is None}
    assert numeric, name
    for var, default in numeric.items():
        assert var in table, f"{name}: {var} (default {default}) is not checked as a number"
    mine = deck.BUILD_POLYCRYSTAL if name == "build_polycrystal.in" else \
        deck.BUILD_POLYCRYSTAL_3D if name == "build_polycrystal_3d.in" else deck.IMPACT
    for var, example in {**deck.COPPER, **mine}.items():
        assert numeric.get(var) == example, f"{name}: {var} is not a numeric variable " \
                                            f"with the default {example}"


def test_impact_checks_the_builders_variables():
    for var in (*deck.BUILD_POLYCRYSTAL, *deck.BUILD_POLYCRYSTAL_3D):
        assert var in deck.NUMBERS["impact.in"]


@pytest.mark.parametrize("text", ["0", "-1", "89", "89.0", "5.", ".5", "-.5", "96e-6", "1E5",
                                  "1e+5", "1.0e-11", "00012", "0e-500", "1e308", "2.3e-308"])
def test_numbers_lammps_reads(text):
    assert deck.number_problem(text) is None


@pytest.mark.parametrize("text,problem", [
    ("abc", "form"), ("", "form"), ("+5", "form"), ("--5", "form"), ("1e5.0", "form"),
    ("0x10", "form"), ("inf", "form"), ("nan", "form"), ("1d5", "form"), ("1_000", "form"),
    ("1,5", "form"), ("1 2", "form"), ("\u0661", "form"), ("v_x", "form"), ("2*3", "form"),
    ("1e-6m", "form"),
    ("1e400", "range"), ("-1e400", "range"), ("1e-400", "range"), ("1e-310", "range")])
def test_not_numbers(text, problem):
    """Each refused (LAMMPS: "Invalid Boolean syntax", "can only operate on numbers", or an
    uncaught std::stod exception for 1e400, 1e-400 and the subnormal 1e-310)."""
    assert deck.number_problem(text) == problem


def test_values_compared_as_lammps_if_does():
    assert deck.same_value("1e-6", "1.0e-6")
    assert deck.same_value("20e-9", "2.0e-8")
    assert not deck.same_value("20e-9", "21e-9")
    assert deck.same_value("yes", "yes") and not deck.same_value("yes", "no")


def test_info_variables_read(tmp_path):
    (tmp_path / "x.vars").write_text(
        "\nInfo-Info-Info\nVariable information:\n"
        "Variable[  0]: width,            style = index,            def = abc\n"
        "Variable[  1]: y,                style = index,            def = 1 2\n"
        "Variable[  2]: m,                style = equal,            def = v_rho0*sqrt(3.0)\n"
        "Variable[  3]: s,                style = string,           def = /a b\n")
    assert deck.read_variables(tmp_path / "x.vars") == {
        "width": ("index", "abc"), "y": ("index", "1 2"), "m": ("equal", "v_rho0*sqrt(3.0)"),
        "s": ("string", "/a b")}


def test_answer_removes_both_files(tmp_path):
    tmp = str(tmp_path / "dm2deck.1")
    Path(tmp + ".vars").write_text("Variable[  0]: width,  style = index,  def = abc\n"
                                   "Variable[  1]: copper,  style = index,  def = /no/such.in\n")
    deck.check("build_polycrystal.in", tmp, os.getpid())
    assert not Path(tmp + ".vars").exists()
    lines = Path(tmp + ".in").read_text().splitlines()
    assert lines[0] == f"shell rm {tmp}.in"
    assert lines[-1] == "quit 1"
    assert sum(l.startswith('print """ERROR: build_polycrystal.in: ') for l in lines) == 2


def test_message_text_safe_for_lammps_print():
    assert deck.lammps_text("got 1'2 \"x\" ${v} $x") == "got 1`2 `x` (dollar){v} (dollar)x"


# ---------------------------------------------------------------------------------------------
# the hold


def test_hold_taken_and_released(tmp_path):
    lock = tmp_path / "run" / ".lock"
    ok, notes, error = deck.take_hold("impact.in", str(lock), os.getpid())
    assert ok and not notes and error is None
    held = json.loads(lock.read_text())
    assert held["pid"] == os.getpid() and held["start"] == deck.start_time(os.getpid())
    assert held["host"] and held["since"] and held["deck"] == "impact.in"
    assert deck.release(str(lock), os.getpid())
    assert not lock.exists()
    assert list((tmp_path / "run").iterdir()) == []


def test_hold_of_this_process_not_refused(tmp_path):
    """A deck included by another in the same lmp (impact.in runs the builder) takes a hold
    that this process has already: not refused."""
    lock = tmp_path / "p.lock"
    assert deck.take_hold("impact.in", str(lock), os.getpid())[0]
    text = lock.read_text()
    ok, notes, error = deck.take_hold("build_polycrystal.in", str(lock), os.getpid())
    assert ok and not notes and error is None
    assert lock.read_text() == text


def test_hold_of_another_live_process_refused(tmp_path, live_process):
    lock = tmp_path / "p.lock"
    assert deck.take_hold("build_polycrystal.in", str(lock), live_process)[0]
    ok, notes, error = deck.take_hold("build_polycrystal.in", str(lock), os.getpid())
    assert not ok and f"is held by another deck, pid {live_process}" in error
    # nor does another process release it
    assert not deck.release(str(lock), os.getpid())
    assert json.loads(lock.read_text())["pid"] == live_process


def test_hold_of_an_ended_process_cleared(tmp_path):
    proc = subprocess.Popen(["true"])
    proc.wait()
    lock = tmp_path / "p.lock"
    lock.write_text(json.dumps(dict(deck.holder_of(os.getpid(), "x.in"), pid=proc.pid,
                                    start=1)))
    ok, notes, error = deck.take_hold("build_polycrystal.in", str(lock), os.getpid())
    assert ok and error is None
    assert len(notes) == 1 and f"cleared the stale hold of the specimen {tmp_path / 'p'}: " \
                               f"pid {proc.pid}" in notes[0]
    assert json.loads(lock.read_text())["pid"] == os.getpid()


def test_hold_of_a_zombie_cleared(tmp_path):
    """A process killed (kill -9) but not yet reaped by its parent (an MPI rank whose launcher
    was killed with it, until init reaps it) has ended: its hold is stale."""
    import time
    proc = subprocess.Popen(["true"])     # not waited for: a zombie once it has exited
    try:
        t0 = time.time()
        while deck.process_stat(proc.pid)[0] != "Z":
            assert time.time() - t0 < 10
            time.sleep(0.01)
        lock = tmp_path / "p.lock"
        lock.write_text(json.dumps(deck.holder_of(proc.pid, "build_polycrystal.in")))
        ok, notes, error = deck.take_hold("build_polycrystal.in", str(lock), os.getpid())
        assert ok and error is None and f"pid {proc.pid}" in notes[0]
    finally:
        proc.wait()


def test_unreadable_hold_refused(tmp_path):
    lock = tmp_path / "p.lock"
    lock.write_text("garbage")
    ok, notes, error = deck.take_hold("build_polycrystal.in", str(lock), os.getpid())
    assert not ok and f"has a hold file {lock} that cannot be read" in error
    assert f"remove {lock}" in error
    assert lock.read_text() == "garbage"
