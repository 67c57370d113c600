"""Copper's numbers in one place: the decks' inputs/copper.in, read by dm2tools.copper (checked
against LAMMPS's own evaluation of it); no module of dm2tools writes one as a literal."""

import ast
import math
from pathlib import Path

import pytest

import dm2tools

PACKAGE = Path(dm2tools.__file__).resolve().parent
REPO = PACKAGE.parents[1]


def parsed():
    """{module path: its ast} of every dm2tools module."""
    return {str(p.relative_to(PACKAGE.parent)): ast.parse(p.read_text(), str(p))
            for p in sorted(PACKAGE.rglob("*.py"))}


#: copper's numbers as copper.in has them (and values derived from them that were once
#: written out: C_n at 89 m/s, the element mass rounded)
def copper_numbers():
    from dm2tools.copper import COPPER
    return {COPPER.rho0: "rho0", COPPER.c0: "c0", COPPER.s: "s_hug",
            COPPER.grady_k: "Grady's k", round(COPPER.cn(89.0), 1): "C_n at 89 m/s",
            round(COPPER.mass, 12): "mass", 1.01e-6: "rmax", 1.005e-6: "rlink",
            0.9e-6: "rmin", 1.1e-6: "cutoff"}


def test_copper_numbers_only_in_copper_in():
    """No module of dm2tools writes one of copper's numbers as a literal: they come from
    inputs/copper.in through dm2tools.copper (docstrings and comments may quote them)."""
    numbers = copper_numbers()
    found = []
    for name, tree in parsed().items():
        for node in ast.walk(tree):
            if (isinstance(node, ast.Constant) and isinstance(node.value, (int, float))
                    and not isinstance(node.value, bool)):
                for value, what in numbers.items():
                    if math.isclose(node.value, value, rel_tol=1e-12):
                        found.append(f"{name}:{node.lineno}: {node.value!r} ({what})")
    assert not found, "\n".join(found)


def test_copper_values_read_from_copper_in():
    from dm2tools.copper import COPPER, deck_variables
    from dm2tools.hugoniot import Hugoniot

    text = (REPO / "inputs" / "copper.in").read_text()
    assert "variable rho0    index 8930.0" in text and "271.4/(v_p_jump^2)" in text
    assert (COPPER.rho0, COPPER.c0, COPPER.s, COPPER.grady_k) == (8930.0, 3940.0, 1.489, 271.4)
    assert (COPPER.d, COPPER.rmax, COPPER.rmin) == (1.0e-6, 1.01 * 1.0e-6, 0.90 * 1.0e-6)
    assert COPPER.mass == 8930.0 * math.sqrt(3.0) / 2.0 * 1.0e-6 ** 2
    h = Hugoniot()
    assert (h.rho0, h.c0, h.s, h.grady_k) == (COPPER.rho0, COPPER.c0, COPPER.s, COPPER.grady_k)
    # copper.in's C_n comment: 25.9, 6.30, 2.93 at 89, 175, 250 m/s
    for v, cn in ((89.0, 25.9), (175.0, 6.30), (250.0, 2.93)):
        assert deck_variables(v=v)["cn"] == pytest.approx(cn, abs=0.01)
        assert COPPER.cn(v) == pytest.approx(h.grady_viscosity(h.pressure(v)), rel=1e-14)


def test_copper_in_as_lammps_evaluates_it(make_lammps):
    """dm2tools.copper's evaluation of copper.in against LAMMPS's own, variable by
    variable."""
    from dm2tools.copper import COPPER_IN, deck_variables

    lmp = make_lammps(["-var", "v", "175.0"])
    lmp.command(f"include {COPPER_IN}")
    ours = deck_variables(v=175.0)
    assert len(ours) > 20
    for name, value in ours.items():
        # index-style variables come back as strings
        assert float(lmp.extract_variable(name)) == pytest.approx(value, rel=1e-14), name


@pytest.mark.parametrize("name", ["lattice", "heat", "impact"])
def test_examples_write_out_copper_in_s_values(name, tmp_path):
    """The examples (examples/in.*, self-contained as LAMMPS's examples are) write copper's
    values out: each is copper.in's (C_n at 89 m/s as written, to its 3 digits: 25.9 for
    25.906), so that no example runs another material (they had alpha 53.4e-3, an earlier
    calibration, while saying "as inputs/copper.in")."""
    from dm2tools.copper import deck_variables

    copper = deck_variables(v=89.0)
    # the example's head: its variable lines before its first command (units si)
    lines = (REPO / "examples" / f"in.{name}").read_text().splitlines()
    head = lines[:next(k for k, line in enumerate(lines) if line.startswith("units"))]
    (tmp_path / "head.in").write_text("\n".join(head) + "\n")
    example = deck_variables(tmp_path / "head.in")
    shared = [k for k in ("d", "mass", "alpha", "cv", "lambda") if k in example]
    assert {"d", "mass", "alpha"} <= set(shared)
    for key in shared:
        assert example[key] == pytest.approx(copper[key], rel=1e-12), key
    if "cn" in example:
        assert example["cn"] == pytest.approx(copper["cn"], abs=0.05)
    if "v" in example:
        assert example["v"] == 89.0


def test_smoke_deck_includes_copper_in():
    """inputs/smoke.in takes copper's values from copper.in (include), none of its own."""
    text = (REPO / "inputs" / "smoke.in").read_text()
    assert "include         ${copper}" in text and "variable copper index copper.in" in text
    own = [line for line in text.splitlines()
           if line.split()[:1] == ["variable"] and line.split()[1] in
           ("d", "mass", "alpha", "cn", "rho0", "rmin", "rmax", "m_exp", "n_exp")]
    assert own == []
