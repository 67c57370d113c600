"""examples/: each input runs (1 MPI rank, as its reference log log.<date>.<name>.g++.1) and
prints the thermo output of its reference log.

Tolerance: 1e-8 of the largest magnitude of the number's column in that run (so a round-off
residue such as the potential energy 1e-28 J/m of the unstrained crystal of in.impact at step
0, in a column that reaches 1e-2, is compared at 1e-10, not at 1e-36). LAMMPS prints thermo
floats with 8 significant digits, so 1e-8 of the column's largest number is below one unit of
its last printed digit: in effect the same printed numbers. The same build of
LAMMPS and the plugin on one rank gives bit-identical numbers (the runs are deterministic: no
random numbers, one rank, a fixed order of the pairs), so a difference is a change of the model
or of the inputs; a reference log made by another build (compiler, flags, LAMMPS version) may
differ in the last digits and is to be made again with that build (examples/README.md). The
examples print no timing column (cpu, cpuremain).
"""

import pytest

from dm2decks import EXAMPLE_NAMES as NAMES
from dm2decks import EXAMPLES, check_example_log, reference_log, run_deck, run_every_style
from dm2decks import thermo_blocks


def test_every_example_has_a_reference_log_and_a_test():
    inputs = sorted(p.name[3:] for p in EXAMPLES.glob("in.*"))
    assert inputs == sorted(NAMES)
    for name in NAMES:
        blocks = thermo_blocks(reference_log(name).read_text())
        assert blocks and all(rows for _, rows in blocks), name


@pytest.mark.parametrize("name", NAMES)
def test_example_reproduces_its_reference_log(name, lmp, dm2_env, plugin_file, tmp_path):
    deck = EXAMPLES / f"in.{name}"
    run_deck(lmp, dm2_env, tmp_path, deck, {}, cwd=tmp_path, timeout=300)
    check_example_log(name, (tmp_path / "log.lammps").read_text())


def test_every_style_exits_cleanly(lmp, dm2_env, plugin_file, tmp_path):
    """Every DM2 style at once (pair, fix dm2/heat, the five computes, dumped), plugin loaded:
    exit status 0 after the run too, when LAMMPS deletes its styles. Since LAMMPS 4 Jul 2026
    plugins are no longer unloaded first: Force is deleted before Modify, and a fix or compute
    that tells the pair style it goes must not follow the null Force (fix dm2/heat did: a
    segmentation fault at exit, after a finished run). The in-tree twin: test_intree."""
    run_every_style(lmp, dm2_env, tmp_path)
