"""Copper's parameters, read from the decks' own ``inputs/copper.in`` (the one source of them).

:func:`deck_variables` evaluates the file's ``variable NAME index|equal VALUE`` lines (numbers
and LAMMPS equal-style formulas of the other variables: ``v_name``, ``+ - * / ^``, ``sqrt``,
``exp``, ...) as LAMMPS does; :data:`COPPER` holds the numbers the Python side uses (the
element diameter, density, Hugoniot, Grady's coefficient, the bond distances and the element
mass). The impact velocity the file defaults to (``v``) and any other variable can be
overridden, as ``-var NAME VALUE`` does for LAMMPS: ``deck_variables(v=250.0)["cn"]``.
"""

import ast
import math
import operator
import re
from dataclasses import dataclass
from functools import lru_cache

from .repo import PACKAGE_REPO

COPPER_IN = PACKAGE_REPO / "inputs" / "copper.in"

_VARIABLE = re.compile(r"^\s*variable\s+(\w+)\s+(index|equal)\s+(.+?)\s*(?:#.*)?$")
_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.Pow: operator.pow}
_FUNCTIONS = {"sqrt": math.sqrt, "exp": math.exp, "ln": math.log, "abs": abs}


def _evaluate(node, names, source):
    if isinstance(node, ast.Expression):
        return _evaluate(node.body, names, source)
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id not in names:
            raise ValueError(f"{source}: v_{node.id} is used before it is defined")
        return names[node.id]
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        return _BINARY[type(node.op)](_evaluate(node.left, names, source),
                                      _evaluate(node.right, names, source))
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        value = _evaluate(node.operand, names, source)
        return -value if isinstance(node.op, ast.USub) else value
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            and node.func.id in _FUNCTIONS and len(node.args) == 1):
        return _FUNCTIONS[node.func.id](_evaluate(node.args[0], names, source))
    raise ValueError(f"{source}: not a formula of numbers and variables: {ast.dump(node)}")


def _formula(text):
    """A LAMMPS equal-style formula as a Python expression: ``v_name`` -> ``name``, ``^`` ->
    ``**``."""
    return re.sub(r"\bv_(\w+)", r"\1", text).replace("^", "**")


@lru_cache(maxsize=None)
def _definitions(path):
    """[(name, parsed formula, 'file:line')] of a LAMMPS input file's variable lines."""
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: copper's parameters are read from it "
                                "(the decks' inputs/copper.in)")
    out = []
    for k, line in enumerate(path.read_text().splitlines(), start=1):
        match = _VARIABLE.match(line)
        if match:
            name, _, text = match.groups()
            out.append((name, ast.parse(_formula(text), mode="eval"), f"{path}:{k}"))
    return tuple(out)


def deck_variables(path=COPPER_IN, **overrides):
    """{name: value} of the ``variable NAME index|equal VALUE`` lines of a LAMMPS input file,
    in the file's order, each evaluated with the values before it; ``overrides`` replace a
    variable's definition (as ``-var NAME VALUE``). A missing file raises FileNotFoundError
    naming it."""
    names = {}
    for name, formula, source in _definitions(path):
        if name in overrides:
            names[name] = float(overrides[name])
        else:
            names[name] = _evaluate(formula, names, source)
    for name, value in overrides.items():
        names.setdefault(name, float(value))
    return names


@dataclass(frozen=True)
class Copper:
    """The numbers of copper.in the Python side uses (SI; per metre of depth in 2D)."""

    d: float           # element diameter (m)
    rho0: float        # density (kg/m^3)
    c0: float          # Hugoniot U_s = c0 + s u_p (m/s)
    s: float
    grady_k: float     # Grady: eta = k / p^2, p in GPa (GPa^2 Pa s)
    rmin: float        # bond distances (m): repulsion limit, break, initial links, cutoff
    rmax: float
    rlink: float
    cutoff: float
    mass: float        # element mass (kg per metre of depth)

    def cn(self, v, path=None):
        """C_n = Grady's eta at the jump pressure of impact velocity ``v`` (kg/s per metre),
        as copper.in computes it."""
        return deck_variables(path or COPPER_IN, v=v)["cn"]


@lru_cache(maxsize=None)
def read_copper(path=COPPER_IN):
    """:class:`Copper` from ``path`` (default the decks' inputs/copper.in). Grady's k is the
    numerator of copper.in's ``eta = k / p_jump^2``: its eta at p_jump = 1 GPa."""
    var = deck_variables(path)
    return Copper(d=var["d"], rho0=var["rho0"], c0=var["c0"], s=var["s_hug"],
                  grady_k=deck_variables(path, p_jump=1.0)["eta"], rmin=var["rmin"],
                  rmax=var["rmax"], rlink=var["rlink"], cutoff=var["cutoff"], mass=var["mass"])


#: copper, as the decks have it
COPPER = read_copper()


def element_mass(rho0, d, path=COPPER_IN):
    """The element mass copper.in's formula gives for density ``rho0`` and diameter ``d``."""
    return deck_variables(path, rho0=rho0, d=d)["mass"]


def break_distance(d, path=COPPER_IN):
    """The bond-break distance rmax copper.in's formula gives for the diameter ``d``."""
    return deck_variables(path, d=d)["rmax"]
