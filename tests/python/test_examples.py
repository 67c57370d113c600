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

from pathlib import Path

import pytest

from dm2decks import run_deck

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NAMES = ("lattice", "heat", "impact")
RTOL = 1e-8


def thermo_blocks(text):
    """The thermo output of a LAMMPS log: a list of (column names, rows of floats), one per
    run (the lines of numbers, as many as the columns, between the header that starts with
    'Step' and 'Loop time'; a WARNING line among them is not a row)."""
    blocks, current = [], None
    for line in text.splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            current = (words, [])
            blocks.append(current)
        elif current is not None and line.startswith("Loop time"):
            current = None
        elif current is not None and len(words) == len(current[0]):
            try:
                current[1].append([float(w) for w in words])
            except ValueError:
                pass
    return blocks


def reference_log(name):
    logs = sorted(EXAMPLES.glob(f"log.*.{name}.g++.1"))
    assert len(logs) == 1, f"examples/ should hold one reference log of in.{name}: {logs}"
    return logs[0]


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
    got = thermo_blocks((tmp_path / "log.lammps").read_text())
    want = thermo_blocks(reference_log(name).read_text())
    assert len(got) == len(want), f"in.{name}: {len(got)} runs, the reference {len(want)}"
    for k, ((gcols, grows), (wcols, wrows)) in enumerate(zip(got, want)):
        assert gcols == wcols, f"in.{name}, run {k + 1}: thermo columns"
        assert len(grows) == len(wrows), f"in.{name}, run {k + 1}: number of thermo lines"
        scale = [max(abs(row[c]) for row in wrows) for c in range(len(wcols))]
        for grow, wrow in zip(grows, wrows):
            bad = [(c, g, w) for c, g, w, sc in zip(wcols, grow, wrow, scale)
                   if abs(g - w) > RTOL * sc]
            assert not bad, f"in.{name}, run {k + 1}, step {wrow[0]:g}: {bad}"
