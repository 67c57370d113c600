"""The bad-input corpus (issue 14): malformed commands and inconsistent inputs, each refused with
an error or flagged with a warning whose text names the argument and what is allowed.

Each case is a small deck (two copper elements, run 0 or a few steps) run in this process
through the LAMMPS Python module, where an error raises an exception carrying its message; the
log file holds the warnings. One LAMMPS instance per case (an error leaves it unusable), closed
before the next (one plugin registry per process). The builder decks' variables are checked by
running lmp on inputs/build_polycrystal*.in: each must stop before it writes a file.
Then the finite-value check of pair dm2 (elements at the same point, a vanishing mass: the run
stops naming the elements and the step, exit code not 0) and the compression time-step warning.
"""

import re
import shutil
import subprocess

import numpy as np
import pytest

from dm2decks import ALPHA, CN, D, MASS

GOOD = f"{ALPHA} 1 2 1e-6 0.9e-6 1.01e-6 {CN}"    # as dm2decks (D, RMIN, RMAX), written plainly
FULL = GOOD + " kt 5.0e10 ct 5.0"
INTEGRATE = "fix nve all nve/sphere disc\nfix 2d all enforce2d\n"
NEIGHBOR = "neighbor 2.0e-7 bin\n"
HEAT = "fix T all property/atom temperature ghost yes\nset group all temperature 300\n"


def deck(style="1.1e-6", coeff=GOOD, setup="", integrate=INTEGRATE, dt="1e-11",
         neighbor=NEIGHBOR, extra="", run="run 0\n", ntypes=1, second="3e-6 1e-6",
         diameter=True, more_coeff=""):
    """Two copper elements d apart in a periodic 2D box, pair dm2, run 0."""
    return (
        "units si\ndimension 2\nboundary p p p\natom_style sphere\natom_modify map array\n"
        "comm_modify vel yes\n"
        "region box block 0 6e-6 0 4e-6 -0.5e-6 0.5e-6\n"
        f"create_box {ntypes} box\n"
        "create_atoms 1 single 2e-6 1e-6 0 units box\n"
        f"create_atoms 1 single {second} 0 units box\n"
        f"set type 1 mass {MASS}\n"
        + (f"set type 1 diameter {D}\n" if diameter else "")
        + setup
        + f"pair_style dm2 {style}\n"
        + (f"pair_coeff 1 1 {coeff}\n" if coeff is not None else "")
        + more_coeff
        + neighbor + integrate
        + f"timestep {dt}\n"
        + extra + run
    )


E, W = "error", "warning"
CASES = []


def case(name, text, message, kind=E):
    CASES.append(pytest.param(text, message, kind, id=name))


# ---------------------------------------------------------------------------------------------
# pair_style dm2 cutoff keyword value ...

case("style-no-args", deck(style=""), "Illegal pair_style dm2 command: missing argument(s)")
case("style-cutoff-nan", deck(style="abc"), "Pair style dm2 cutoff must be a number, got 'abc'")
case("style-cutoff-inf", deck(style="1e400"), "Pair style dm2 cutoff must be a finite number")
case("style-cutoff-neg", deck(style="-1"), "Pair style dm2 cutoff must be > 0, got -1")
case("style-cutoff-zero", deck(style="0"), "Pair style dm2 cutoff must be > 0, got 0")
case("style-cutoff-below-rmax", deck(style="1.0e-6"), "exceeds the pair_style cutoff")
case("style-unknown-keyword", deck(style="1.1e-6 bar 1"),
     "Unknown pair_style dm2 keyword bar: allowed are link/init, fastpath and contact/damping")
for kw, bad in (("link/init", "abc"), ("fastpath", "maybe"), ("contact/damping", "soft")):
    case(f"style-{kw}-missing", deck(style=f"1.1e-6 {kw}"),
         f"Illegal pair_style dm2 {kw} command: missing argument(s)")
    good = {"link/init": "1.005e-6", "fastpath": "yes", "contact/damping": "full"}[kw]
    case(f"style-{kw}-twice", deck(style=f"1.1e-6 {kw} {good} {kw} {good}"),
         f"Pair style dm2 keyword {kw} given twice")
case("style-link/init-nan", deck(style="1.1e-6 link/init abc"),
     "Pair style dm2 link/init must be a number, got 'abc'")
case("style-link/init-neg", deck(style="1.1e-6 link/init -1e-6"),
     "Pair style dm2 link/init distance must be > 0")
case("style-link/init-beyond-cutoff", deck(style="1.1e-6 link/init 1.2e-6"),
     "Pair style dm2 link/init distance 1.2e-06 exceeds the cutoff 1.1e-06")
case("style-link/init-beyond-rmax", deck(style="1.1e-6 link/init 1.05e-6"),
     "Pair style dm2 link/init 1.05e-06 exceeds rmax 1.01e-06 of pair_coeff 1 1: the pairs it "
     "links beyond rmax break at the first step; link/init must be <= rmax")
case("style-link/init-beyond-gb-rmax",
     deck(style="1.1e-6 link/init 1.005e-6", coeff=GOOD + " gb/rmax 1.002e-6",
          setup="fix M all property/atom mol ghost yes\n"),
     "Pair style dm2 link/init 1.005e-06 exceeds the grain-boundary rmax 1.002e-06", W)
case("style-fastpath-bad", deck(style="1.1e-6 fastpath maybe"),
     "Expected boolean parameter instead of 'maybe'")
case("style-contact/damping-bad", deck(style="1.1e-6 contact/damping soft"),
     "Pair style dm2 contact/damping must be limited or full, got soft")

# ---------------------------------------------------------------------------------------------
# pair_coeff I J alpha m n r0 rmin rmax cn keyword value ...

POSITIONAL = ["alpha", "m", "n", "r0", "rmin", "rmax", "cn"]
good_values = GOOD.split()
case("coeff-too-few", deck(coeff=" ".join(good_values[:6])),
     "Illegal pair_coeff dm2 command: missing argument(s)")
for k, name in enumerate(POSITIONAL):
    for bad, message in (("abc", f"Pair_coeff dm2 {name} must be a number, got 'abc'"),
                         ("1e400", f"Pair_coeff dm2 {name} must be a finite number, got '1e400'")):
        values = list(good_values)
        values[k] = bad
        case(f"coeff-{name}-{'nan' if bad == 'abc' else 'inf'}", deck(coeff=" ".join(values)),
             message)


def coeff_with(**kw):
    values = dict(zip(POSITIONAL, good_values))
    values.update({k: str(v) for k, v in kw.items()})
    return " ".join(values[k] for k in POSITIONAL)


for name, kw, message in [
    ("alpha-neg", {"alpha": -1}, "alpha must be > 0"),
    ("alpha-zero", {"alpha": 0}, "alpha must be > 0"),
    ("alpha-huge", {"alpha": 1e300}, "the stiffness U''(r0) = alpha m n / r0^2 is not a finite "
                                     "positive number"),
    ("m-zero", {"m": 0}, "m must be > 0"),
    ("m-neg", {"m": -1}, "m must be > 0"),
    ("n-below-m", {"m": 2, "n": 1}, "n must be > m"),
    ("n-equal-m", {"m": 2, "n": 2}, "n must be > m"),
    ("n-huge", {"n": 1000}, "n must satisfy m < n <= 100"),
    ("r0-zero", {"r0": 0}, "r0 must be > 0"),
    ("r0-neg", {"r0": -1e-6}, "r0 must be > 0"),
    ("rmin-zero", {"rmin": 0}, "rmin must satisfy 0 < rmin <= r0"),
    ("rmin-above-r0", {"rmin": 1.05e-6}, "rmin must satisfy 0 < rmin <= r0"),
    ("rmax-below-r0", {"rmax": 0.99e-6}, "rmax must be >= r0"),
    ("cn-neg", {"cn": -1}, "cn must be >= 0"),
]:
    case(f"coeff-{name}", deck(coeff=coeff_with(**kw)), f"Pair_coeff dm2 1 1: {message}")
case("coeff-type-out-of-range", deck(coeff=None, more_coeff=f"pair_coeff 3 3 {GOOD}\n"),
     "Numeric index 3 is out of bounds (1-1)")
case("coeff-unknown-keyword", deck(coeff=GOOD + " foo 1"),
     "Unknown pair_coeff dm2 keyword foo: allowed are ct kt gammay gammares mu rs tmelt")
case("coeff-unknown-gb-keyword", deck(coeff=GOOD + " gb/foo 1"),
     "Unknown pair_coeff dm2 keyword gb/foo: allowed grain-boundary keywords are")
KEYWORDS = {"ct": "5.0", "kt": "5e10", "gammay": "0.002", "gammares": "0.01", "mu": "0.3",
            "rs": "1.008e-6", "tmelt": "1358", "gb/alpha": "0.04", "gb/rmax": "1.005e-6",
            "gb/rs": "1.004e-6", "gb/kt": "4e10", "gb/gammay": "0.001", "gb/gammares": "0.005"}
for kw, good in KEYWORDS.items():
    case(f"coeff-{kw}-missing", deck(coeff=f"{GOOD} {kw}"),
         f"Illegal pair_coeff dm2 {kw} command: missing argument(s)")
    case(f"coeff-{kw}-nan", deck(coeff=f"{GOOD} {kw} abc"),
         f"Pair_coeff dm2 {kw} must be a number, got 'abc'")
    case(f"coeff-{kw}-neg", deck(coeff=f"{GOOD} {kw} -1"), f"Pair_coeff dm2 {kw} must be >= 0, got -1")
    case(f"coeff-{kw}-twice", deck(coeff=f"{GOOD} {kw} {good} {kw} {good}"),
         f"Pair_coeff dm2 keyword {kw} given twice")
case("coeff-mu-without-kt", deck(coeff=GOOD + " mu 0.3"), "mu > 0 needs a friction spring kt > 0")
case("coeff-gammares-without-gammay", deck(coeff=GOOD + " kt 5e10 gammares 0.01"),
     "gammares needs a yield strain gammay")
case("coeff-rs-below-r0", deck(coeff=GOOD + " rs 0.99e-6"),
     "rs must satisfy r0 < rs <= rmax (rs = r0 only when rmax = r0)")
case("coeff-rs-equal-r0", deck(coeff=GOOD + " rs 1e-6"), "rs must satisfy r0 < rs <= rmax")
case("coeff-rs-beyond-rmax", deck(coeff=GOOD + " rs 1.05e-6"),
     "Pair_coeff dm2 1 1: rs 1.05e-06 exceeds rmax 1.01e-06: rs must satisfy r0 < rs <= rmax")
case("coeff-rs-beyond-peak",
     deck(style="1.8e-6", coeff=coeff_with(rmax=1.7e-6) + " rs 1.6e-6"),
     "rs must not lie beyond the largest tensile force")
case("coeff-gb/rs-beyond-gb/rmax", deck(coeff=GOOD + " gb/rmax 1.005e-6 gb/rs 1.008e-6"),
     "gb/rs 1.008e-06 exceeds the grain-boundary rmax 1.005e-06")
case("coeff-gb/alpha-zero", deck(coeff=GOOD + " gb/alpha 0"),
     "Pair_coeff dm2 1 1 grain-boundary values: alpha must be > 0")
case("coeff-gb/rmax-below-r0", deck(coeff=GOOD + " gb/rmax 0.99e-6"),
     "Pair_coeff dm2 1 1 grain-boundary values: rmax must be >= r0")
case("coeff-gb/rmax-beyond-cutoff", deck(coeff=GOOD + " gb/rmax 1.2e-6"),
     "rmax 1.2e-06 exceeds the pair_style cutoff 1.1e-06")
case("coeff-gb-without-molecules", deck(coeff=GOOD + " gb/rmax 1.005e-6"),
     "grain-boundary (gb/) coefficients need molecule IDs")
case("coeff-tmelt-without-temperature", deck(coeff=GOOD + " tmelt 1358"),
     "tmelt needs a per-atom temperature")
case("coeff-missing-type", deck(ntypes=2), "All pair coeffs are not set")
case("coeff-missing-pair", deck(ntypes=2, more_coeff=f"pair_coeff 2 2 {GOOD}\n"),
     "Pair style dm2 has no mixing rule: set pair_coeff 1 2 explicitly")
case("style-cutoff-below-earlier-rmax",
     deck(extra="pair_style dm2 1.0e-6\n", run=""), "cutoff 1e-06 is less than an rmax 1.01e-06")

# ---------------------------------------------------------------------------------------------
# the setup of a run: checked by pair dm2 init

case("timestep-negative", deck(dt="-1e-11"),
     "Pair style dm2: the time step must be a finite number > 0, got -1e-11")
case("timestep-zero", deck(dt="0"), "Pair style dm2: the time step must be a finite number > 0")
case("nve-sphere-without-disc", deck(integrate="fix nve all nve/sphere\nfix 2d all enforce2d\n"),
     "Pair style dm2 in 2D: fix nve (nve/sphere) integrates the elements as spheres (inertia "
     "0.4 M R^2): add the disc option, fix nve all nve/sphere disc")
case("neighbor-skin-default", deck(neighbor=""),
     "Pair style dm2: the neighbor skin 0.001 is 909 times the pair cutoff 1.1e-06")
case("atom-style-atomic",
     deck(integrate="").replace("atom_style sphere", "atom_style atomic").replace(
         f"set type 1 mass {MASS}\nset type 1 diameter {D}\n", "mass 1 1e-9\n"),
     "requires atom attributes radius, rmass, omega and torque")
case("no-ghost-velocities", deck().replace("comm_modify vel yes\n", ""), "comm_modify vel yes")
case("r0-vs-default-diameter", deck(diameter=False),
     "Pair style dm2: r0 1e-06 of pair_coeff 1 1 is not within 0.8-1.25 of the contact "
     "distance R_i + R_j = 1 of the elements of types 1 and 1", W)
case("r0-twice-the-diameter",
     deck(coeff=coeff_with(r0=2e-6, rmin=1.8e-6, rmax=2.02e-6), style="2.2e-6",
          second="4e-6 1e-6", neighbor="neighbor 4e-7 bin\n"),
     "r0 2e-06 of pair_coeff 1 1 is not within 0.8-1.25 of the contact distance R_i + R_j = "
     "1e-06", W)
case("out-of-plane", deck(extra="set atom 2 z 1e-7\n"),
     "Pair dm2 in 2D: element 2 is out of the plane of the others")
case("same-point", deck(second="2e-6 1e-6"),
     "Pair dm2: non-finite force of element(s) 1 2 at step 0: elements 1 and 2 are at the "
     "same point (r = 0)")
case("timestep-above-bound", deck(dt="1e-10", coeff=coeff_with(cn=0)),
     "Pair dm2: time step 1e-10 exceeds 0.25 of the stable bound", W)

# ---------------------------------------------------------------------------------------------
# fix ID group dm2/heat cv lambda keyword value ...


def heat(args, setup=HEAT, extra="", **kw):
    return deck(setup=setup, extra=f"fix heat all dm2/heat {args}\n" + extra, **kw)


case("heat-no-args", heat("385"), "Illegal fix dm2/heat command: missing argument(s)")
case("heat-cv-nan", heat("abc 401"), "Fix dm2/heat cv must be a number, got 'abc'")
case("heat-cv-inf", heat("1e400 401"), "Fix dm2/heat cv must be a finite number, got '1e400'")
case("heat-cv-zero", heat("0 401"), "Fix dm2/heat cv must be > 0, got 0")
case("heat-cv-neg", heat("-385 401"), "Fix dm2/heat cv must be > 0, got -385")
case("heat-cv-tiny", heat("1e-300 401"),
     "Fix dm2/heat: the heat capacity cv M = 1e-300 x 7.7")
case("heat-cv-unphysical", heat("0.385 401 conduction no"),
     "Fix dm2/heat cv 0.385 J/(kg K) is outside 50-20000 J/(kg K)", W)
case("heat-lambda-nan", heat("385 abc"), "Fix dm2/heat lambda must be a number, got 'abc'")
case("heat-lambda-inf", heat("385 1e400"), "Fix dm2/heat lambda must be a finite number")
case("heat-lambda-neg", heat("385 -1"), "Fix dm2/heat lambda must be >= 0, got -1")
case("heat-lambda-unstable", heat("385 1e9"), "explicit conduction is unstable at time step")
case("heat-tref-missing", heat("385 401 tref"), "Illegal fix dm2/heat tref command: missing")
case("heat-tref-nan", heat("385 401 tref abc"), "Fix dm2/heat tref must be a number, got 'abc'")
case("heat-tref-neg", heat("385 401 tref -1"), "Fix dm2/heat tref must be >= 0, got -1")
case("heat-tref-twice", heat("385 401 tref 300 tref 300"),
     "Fix dm2/heat keyword tref given twice")
case("heat-conduction-missing", heat("385 401 conduction"),
     "Illegal fix dm2/heat conduction command: missing")
case("heat-conduction-bad", heat("385 401 conduction maybe"),
     "Expected boolean parameter instead of 'maybe'")
case("heat-conduction-twice", heat("385 401 conduction no conduction no"),
     "Fix dm2/heat keyword conduction given twice")
case("heat-unknown-keyword", heat("385 401 foo 1"),
     "Unknown fix dm2/heat keyword foo: allowed are tref and conduction")
case("heat-twice", heat("385 401", extra="fix heat2 all dm2/heat 385 401\n"),
     "Fix dm2/heat: 2 fixes dm2/heat are defined (IDs heat and heat2) and an element is in the "
     "groups of two: each element may be heated by one fix dm2/heat")
case("heat-two-conducting", heat("385 401", extra="group g1 id 1\ngroup g2 id 2\nunfix heat\n"
                                 "fix heat1 g1 dm2/heat 385 401\nfix heat2 g2 dm2/heat 385 401\n"),
     "Fix dm2/heat: 2 of the 2 fixes dm2/heat conduct (lambda > 0, conduction yes): one at most")
case("heat-no-temperature", heat("385 401", setup=""), "Fix dm2/heat needs a per-atom temperature")
case("heat-temperature-never-set",
     heat("385 401", setup="fix T all property/atom temperature ghost yes\n"),
     "Fix dm2/heat heat: every temperature of group all is 0: the run starts at 0 K", W)
case("heat-negative-timestep", heat("385 401", dt="-1e-11"),
     "the time step must be a finite number > 0, got -1e-11")

# ---------------------------------------------------------------------------------------------
# computes dm2/*

for style in ("dm2/atom", "dm2/break/local"):
    case(f"compute-{style}-args", deck(extra=f"compute c all {style} foo\n"),
         f"Compute {style} takes no arguments")
case("compute-dm2/break/local-twice",
     deck(extra="compute b1 all dm2/break/local\ncompute b2 all dm2/break/local\n"),
     "Compute dm2/break/local: 2 computes dm2/break/local are defined (IDs b1 and b2): each "
     "broken link is reported once, to one of them; define one")
case("compute-dm2/energy-group",
     deck(extra="group one id 1\ncompute e one dm2/energy\n"),
     "Compute dm2/energy must use group all, got group one")
case("compute-dm2/energy-inertia-missing", deck(extra="compute e all dm2/energy inertia\n"),
     "Illegal compute dm2/energy inertia command: missing argument(s)")
case("compute-dm2/energy-inertia-nan", deck(extra="compute e all dm2/energy inertia abc\n"),
     "Compute dm2/energy inertia must be a number, got 'abc'")
case("compute-dm2/energy-inertia-value", deck(extra="compute e all dm2/energy inertia 0.3\n"),
     "Compute dm2/energy inertia must be 0.5 (disc) or 0.4 (sphere), got 0.3")
case("compute-dm2/energy-inertia-twice",
     deck(extra="compute e all dm2/energy inertia 0.5 inertia 0.5\n"),
     "Compute dm2/energy keyword inertia given twice")
case("compute-dm2/energy-unknown", deck(extra="compute e all dm2/energy foo 1\n"),
     "Unknown compute dm2/energy keyword foo: allowed is inertia")
case("compute-dm2/stress/atom-area-missing", deck(extra="compute s all dm2/stress/atom area\n"),
     "Illegal compute dm2/stress/atom area command: missing argument(s)")
case("compute-dm2/stress/atom-area-bad", deck(extra="compute s all dm2/stress/atom area foo\n"),
     "Compute dm2/stress/atom area must be paper or packing, got foo")
case("compute-dm2/stress/atom-area-twice",
     deck(extra="compute s all dm2/stress/atom area paper area packing\n"),
     "Compute dm2/stress/atom keyword area given twice")
case("compute-dm2/stress/atom-unknown", deck(extra="compute s all dm2/stress/atom foo 1\n"),
     "Unknown compute dm2/stress/atom keyword foo: allowed is area")
case("compute-dm2/strain/atom-fabric-missing",
     deck(extra="compute s all dm2/strain/atom fabric\n"),
     "Illegal compute dm2/strain/atom fabric command: missing argument(s)")
case("compute-dm2/strain/atom-fabric-bad",
     deck(extra="compute s all dm2/strain/atom fabric maybe\n"),
     "Expected boolean parameter instead of 'maybe'")
case("compute-dm2/strain/atom-fabric-twice",
     deck(extra="compute s all dm2/strain/atom fabric yes fabric no\n"),
     "Compute dm2/strain/atom keyword fabric given twice")
case("compute-dm2/strain/atom-unknown", deck(extra="compute s all dm2/strain/atom foo 1\n"),
     "Unknown compute dm2/strain/atom keyword foo: allowed is fabric")
ZERO_PAIR = deck().replace("pair_style dm2 1.1e-6\n", "pair_style zero 1.1e-6\n").replace(
    f"pair_coeff 1 1 {GOOD}\n", "pair_coeff * *\n")
for style, name in (("dm2/atom", "dm2/atom"), ("dm2/break/local", "dm2/break/local"),
                    ("dm2/energy", "dm2/energy"), ("dm2/stress/atom", "dm2/stress/atom"),
                    ("dm2/strain/atom", "dm2/strain/atom")):
    case(f"compute-{name}-without-pair",
         ZERO_PAIR.replace("run 0\n", f"compute c all {style}\nrun 0\n"),
         f"Compute {name} requires pair style dm2")


@pytest.mark.parametrize("text,message,kind", CASES)
def test_bad_input(dm2_env, tmp_path, text, message, kind):
    """Each malformed input stops with an error (or gives a warning) that says what is wrong."""
    import lammps

    log = tmp_path / "log.lammps"
    lmp = lammps.lammps(cmdargs=["-nocite", "-log", str(log), "-screen", "none"])
    error = None
    try:
        lmp.commands_string(text)
    except Exception as exc:  # LAMMPS errors raise with their message
        error = str(exc)
    finally:
        lmp.close()
    text = log.read_text()    # the exception's message is cut at 100 characters: the log's is whole
    if kind == E:
        assert error is not None, f"accepted silently; expected an error: {message}"
        errors = [l for l in text.splitlines() if l.startswith("ERROR")]
        assert any(message in e for e in errors), (error, errors)
    else:
        assert error is None, error
        warnings = [l for l in text.splitlines() if l.startswith("WARNING")]
        assert any(message in w for w in warnings), warnings


def test_corpus_size():
    assert len(CASES) >= 100


# ---------------------------------------------------------------------------------------------
# accepted: the consistent inputs next to the refused ones

@pytest.mark.parametrize("text", [
    pytest.param(deck(coeff=coeff_with(rmax=1e-6)), id="rmax-equal-r0"),
    pytest.param(deck(style="1.1e-6 link/init 1.01e-6"), id="link/init-equal-rmax"),
    pytest.param(deck(coeff=GOOD + " rs 1.01e-6"), id="rs-equal-rmax"),
    pytest.param(deck(coeff=GOOD + " rs 1.008e-6 gb/rmax 1.005e-6",
                      setup="fix M all property/atom mol ghost yes\n"),
                 id="rs-inherited-beyond-gb-rmax"),
    pytest.param(heat("385 401 tref 300 conduction yes"), id="heat"),
])
def test_consistent_input_accepted(dm2_env, tmp_path, text):
    import lammps

    log = tmp_path / "log.lammps"
    lmp = lammps.lammps(cmdargs=["-nocite", "-log", str(log), "-screen", "none"])
    try:
        lmp.commands_string(text + "run 5\n")
    finally:
        lmp.close()
    assert "WARNING" not in log.read_text()


# ---------------------------------------------------------------------------------------------
# the builder decks: every -var checked before a file is written

BUILD2 = [
    ("seed", "0", "seed must be an integer in 1-900000000 (got 0)"),
    ("seed", "-5", "seed must be an integer in 1-900000000 (got -5)"),
    ("seed", "1.5", "seed must be an integer in 1-900000000 (got 1.5)"),
    ("seed", "1000000000", "seed must be an integer in 1-900000000 (got 1000000000)"),
    ("width", "0", "width must be > 0 m (got 0)"),
    ("width", "-96e-6", "width must be > 0 m (got -96e-6)"),
    ("length", "0", "length must be > 0 m (got 0)"),
    ("dgrain", "-1", "dgrain must be > 0 m (got -1)"),
    ("spread", "0.5", "spread must be in [0, 0.5) (got 0.5)"),
    ("spread", "-0.1", "spread must be in [0, 0.5) (got -0.1)"),
    ("target", "0", "target must be in (0, 1) (got 0)"),
    ("target", "1", "target must be in (0, 1) (got 1)"),
    ("target", "1.2", "target must be in (0, 1) (got 1.2)"),
    ("target_at", "middle", "target_at must be unloaded or loaded (got middle)"),
    ("tol", "0", "tol must be in (0, 1) (got 0)"),
    ("springback", "-0.1", "springback must be in [0, 1) (got -0.1)"),
    ("cycles_max", "0", "cycles_max must be an integer >= 1 (got 0)"),
    ("cycles_max", "2.5", "cycles_max must be an integer >= 1 (got 2.5)"),
    ("gb_alpha", "0", "gb_alpha must be > 0 J/m or -1 (the interior alpha) (got 0)"),
    ("gb_rmax", "0.9e-6", "gb_rmax must be in [r0, 1.1 d] = [1e-06, 1.1e-06] m or -1"),
    ("gb_rmax", "2e-6", "gb_rmax must be in [r0, 1.1 d]"),
    ("gap", "-1e-7", "gap must be >= 0 m (got -1e-7)"),
    ("rate", "0", "rate must be > 0 1/s (got 0)"),
    ("v_unload", "-30", "v_unload must be > 0 m/s (got -30)"),
    ("t_hold", "-1e-9", "t_hold must be >= 0 s (got -1e-9)"),
    ("t_relax", "-1e-9", "t_relax must be >= 0 s (got -1e-9)"),
    ("tau_drag", "0", "tau_drag must be > 0 s (got 0)"),
    ("relax_width", "maybe", "relax_width must be yes or no (got maybe)"),
    ("tau_p", "0", "tau_p must be > 0 s (got 0)"),
    ("dt", "-1e-11", "dt must be > 0 s (got -1e-11)"),
    ("dt", "0", "dt must be > 0 s (got 0)"),
    ("dt", "1", "dt must be at most 1e-10 s (copper is stable below ~4e-11 s) (got 1)"),
    ("thermo_n", "-1", "thermo_n must be an integer >= 0 (got -1)"),
    ("face", "round", "face must be flat or free (got round)"),
    ("p_face", "-1", "p_face must be >= 0 Pa (got -1)"),
    ("anneal", "maybe", "anneal must be yes, all or no (got maybe)"),
    ("relink", "1e-6", "relink must be in (r0, rmax) = (1e-06, 1.01e-06) m (got 1e-6)"),
    ("relink", "1.01e-6", "relink must be in (r0, rmax)"),
    ("t_polish", "-1", "t_polish must be >= 0 s (got -1)"),
    ("rs_anneal", "1e-6", "rs_anneal must be in (r0, rmax] = (1e-06, 1.01e-06] m (got 1e-6)"),
    ("rs_anneal", "1.02e-6", "rs_anneal must be in (r0, rmax]"),
    ("t_settle", "-1", "t_settle must be >= 0 s (got -1)"),
    ("stop_after", "compact", "stop_after must be none or place (got compact)"),
    # a text or a number beyond a double where a number is expected: refused by
    # tools/dm2tools/deck.py before LAMMPS' if sees it (LAMMPS has no test of a number)
    ("width", "abc", "width must be a number: digits with an optional minus sign, decimal point "
                     "and exponent, such as 96e-6 (got abc)"),
    ("width", "1e400", "width must be a number within the range of a double (0, or 2.2e-308 to "
                       "1.8e308 in magnitude), such as 96e-6 (got 1e400)"),
    ("dt", "1e-400", "dt must be a number within the range of a double"),
    ("seed", "abc", "seed must be a number: digits with an optional minus sign, decimal point and "
                    "exponent, such as 12345 (got abc)"),
    ("seed", "+5", "seed must be a number: digits with an optional minus sign"),
    ("rate", "1e6/s", "rate must be a number: digits with an optional minus sign, decimal point "
                      "and exponent, such as 1.0e6 (got 1e6/s)"),
    ("t_hold", "1,5e-9", "t_hold must be a number"),
    ("rs_anneal", "1e400", "rs_anneal must be a number within the range of a double"),
    ("alpha", "abc", "alpha must be a number: digits with an optional minus sign, decimal point "
                     "and exponent, such as 54.23e-3 (got abc)"),    # copper.in's, -var'd
]
BUILD2 += [
    ("resume", "maybe", "resume must be yes or no, got maybe"),
    ("overwrite", "always", "overwrite must be yes or no, got always"),
]
BUILD3 = [
    ("seed", "0", "seed must be an integer in 1-900000000 (got 0)"),
    ("width", "0", "width must be > 0 m (got 0)"),
    ("depth", "0", "depth must be > 0 m or -1 (the width) (got 0)"),
    ("length", "-1", "length must be > 0 m (got -1)"),
    ("target", "1", "target must be in (0, 1) (got 1)"),
    ("phi_place", "0.7", "phi_place must be in (0.05, 0.64)"),
    ("compaction", "shear", "compaction must be iso or uniaxial (got shear)"),
    ("rmax_build", "5e-6", "rmax_build must be in [r0, 1.1 d] = [1e-06, 1.1e-06] m or -1"),
    ("gb_rmax", "0.5e-6", "gb_rmax must be in [r0, 1.1 d]"),
    ("dt", "-1e-11", "dt must be > 0 s (got -1e-11)"),
    ("relax_width", "maybe", "relax_width must be yes or no (got maybe)"),
    ("stop_after", "compact", "stop_after must be none or place (got compact)"),
    ("width", "abc", "width must be a number: digits with an optional minus sign, decimal point "
                     "and exponent, such as 18e-6 (got abc)"),
    ("depth", "1e400", "depth must be a number within the range of a double (0, or 2.2e-308 to "
                       "1.8e308 in magnitude), such as -1 (got 1e400)"),
    ("phi_place", "0.5.8", "phi_place must be a number: digits with an optional minus sign"),
    ("rmax_build", "1e-400", "rmax_build must be a number within the range of a double"),
    ("cycles_max", "three", "cycles_max must be a number"),
]


@pytest.mark.parametrize("deckname,var,value,message",
                         [pytest.param("build_polycrystal", *c, id=f"2d-{c[0]}={c[1]}")
                          for c in BUILD2]
                         + [pytest.param("build_polycrystal_3d", *c, id=f"3d-{c[0]}={c[1]}")
                            for c in BUILD3])
def test_builder_variables_checked(dm2_env, lmp, repo_root, tmp_path, deckname, var, value,
                                   message):
    deckfile = repo_root / "inputs" / f"{deckname}.in"
    cmd = [lmp, "-nocite", "-in", str(deckfile), "-log", "none", "-var", "copper",
           str(repo_root / "inputs" / "copper.in"), "-var", "prefix", "out", "-var", var, value]
    proc = subprocess.run(cmd, cwd=tmp_path, env=dm2_env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=120)
    assert proc.returncode != 0, proc.stdout[-2000:]
    assert "ERROR" in proc.stdout and message in proc.stdout, proc.stdout[-2000:]
    assert f"ERROR: {deckname}.in: {var} " in proc.stdout
    assert list(tmp_path.iterdir()) == [], "a file was written before the check"


# the impact deck's variables: checked before anything is written (no run folder, no specimen)
IMPACT = [
    ("v", "1e5", "v (impact velocity) must be in (0, 1000] m/s, got 1e5"),
    ("v", "0", "v (impact velocity) must be in (0, 1000] m/s, got 0"),
    ("v", "-89", "v (impact velocity) must be in (0, 1000] m/s, got -89"),
    ("heat", "2", "heat must be 0 or 1, got 2"),
    ("dt", "-1e-11", "dt must be in (0, 1e-10] s, got -1e-11"),
    ("dt", "1e-9", "dt must be in (0, 1e-10] s, got 1e-9"),
    ("tend", "-1", "tend must be >= 0 s"),
    ("dump_ns", "0", "dump_ns must be > 0, got 0"),
    ("checkpoint_ns", "-2", "checkpoint_ns must be -1 (four per run), 0 (none) or > 0 ns, got -2"),
    ("wall_pitch", "0.9", "wall_pitch must be in (0, 0.5] d, got 0.9"),
    ("gzip", "0", "gzip must be an integer 1-9, got 0"),
    ("gzip", "2.5", "gzip must be an integer 1-9, got 2.5"),
    ("dump_ns", "0.0001", "dump_ns must be at least one time step (dt = 1.0e-11 s), got 0.0001"),
    ("tend", "1e-12", "tend must be 0 (until the free surface has risen) or at least one time step"),
    ("seed", "1.5", "seed must be a positive integer, got 1.5"),
    ("seed", "0", "seed must be a positive integer, got 0"),
    ("shear", "2", "shear and friction must be 0 or 1, got 2 and 0"),
    ("friction", "-1", "shear and friction must be 0 or 1, got 0 and -1"),
    ("yield", "3", "yield and tdamp must be 0 or 1, got 3 and 0"),
    ("tdamp", "0.5", "yield and tdamp must be 0 or 1, got 0 and 0.5"),
    ("contact_damping", "some", "contact_damping must be limited or full, got some"),
    ("resume", "maybe", "resume must be yes or no, got maybe"),
    ("overwrite", "sometimes", "overwrite must be yes or no, got sometimes"),
    ("gb_alpha", "-2", "gb_alpha must be -1 (as built) or >= 0 J/m, got -2"),
    ("gb_rmax", "2e-6", "gb_rmax must be -1 (as built) or in (r0, 1.1 r0]"),
    ("kt_v", "-1", "kt_v, mu_v, gammay_v and gammares_v must be >= 0"),
    ("rs_v", "1.02e-6", "rs_v must be in (r0, rmax] = (1e-06, 1.01e-06] m, got 1.02e-6"),
    ("dim", "4", "dim must be 2 or 3 (got 4)"),
    ("halt_at", "-5", "halt_at must be 0 (no halt) or a step > 0, got -5"),
    ("halt_at", "2.5", "halt_at must be 0 (no halt) or a step > 0, got 2.5"),
    # not a number, or beyond a double (tools/dm2tools/deck.py, before LAMMPS sees them)
    ("v", "abc", "v must be a number: digits with an optional minus sign, decimal point and "
                 "exponent, such as 89.0, got abc"),
    ("v", "1e400", "v must be a number within the range of a double (0, or 2.2e-308 to 1.8e308 in "
                   "magnitude), such as 89.0, got 1e400"),
    ("dt", "1e-400", "dt must be a number within the range of a double (0, or 2.2e-308 to "
                     "1.8e308 in magnitude), such as 1.0e-11, got 1e-400"),
    ("dim", "two", "dim must be a number: digits with an optional minus sign, decimal point and "
                   "exponent, such as 2, got two"),
    ("checkpoint_ns", "1e400", "checkpoint_ns must be a number within the range of a double"),
    ("gzip", "fast", "gzip must be a number: digits with an optional minus sign"),
    ("kt_v", "5e10N", "kt_v must be a number: digits with an optional minus sign"),
    ("shear", "yes", "shear must be a number: digits with an optional minus sign"),
    ("tmelt", "abc", "tmelt must be a number: digits with an optional minus sign, decimal point "
                     "and exponent, such as 1358.0, got abc"),
    # the builder's variables, which impact.in passes on to the builder it may run
    ("width", "abc", "width must be a number: digits with an optional minus sign"),
    ("length", "1e400", "length must be a number within the range of a double"),
    # tmelt (copper.in's) at or below 0: no material (at or below T0: a warning, below)
    ("tmelt", "0", "tmelt (melting point, copper.in) must be > 0 K, got 0"),
    ("tmelt", "-1358", "tmelt (melting point, copper.in) must be > 0 K, got -1358"),
]


@pytest.mark.parametrize("var,value,message", [pytest.param(*c, id=f"{c[0]}={c[1]}")
                                               for c in IMPACT])
def test_impact_variables_checked(dm2_env, lmp, repo_root, tmp_path, var, value, message):
    cmd = [lmp, "-nocite", "-in", "impact.in", "-log", "none", "-var", "out",
           str(tmp_path / "run"), "-var", "specimen", str(tmp_path / "spec"), "-var", var, value]
    proc = subprocess.run(cmd, cwd=repo_root / "inputs", env=dm2_env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=120)
    assert proc.returncode != 0, proc.stdout[-2000:]
    assert f"ERROR: impact.in: {message}" in proc.stdout, proc.stdout[-2000:]
    assert list(tmp_path.iterdir()) == [], "a file was written before the check"


def deck_run(lmp, env, cwd, deck, *variables, timeout=300, options=()):
    """lmp -in deck -var ... in cwd, stdout and stderr together."""
    cmd = [lmp, "-nocite", "-in", str(deck), "-log", "none", *options]
    for name, value in zip(variables[::2], variables[1::2]):
        cmd += ["-var", name, str(value)]
    return subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=timeout)


# copper's values from copper.in alone: a file not found stops the deck, naming the path and
# -var copper (there is no other set of values)
COPPER_ADVICE = ("-var copper PATH names it (the project has inputs/copper.in); there is no other "
                 "set of copper values")


@pytest.mark.parametrize("deckname", ["build_polycrystal", "build_polycrystal_3d", "impact"])
def test_copper_file_given_not_found(dm2_env, lmp, repo_root, tmp_path, deckname):
    missing = tmp_path / "nowhere" / "copper.in"
    proc = deck_run(lmp, dm2_env, repo_root / "inputs", f"{deckname}.in", "copper", missing,
                    "prefix", tmp_path / "p", "out", tmp_path / "run", "specimen",
                    tmp_path / "spec")
    assert proc.returncode != 0, proc.stdout[-2000:]
    assert (f"ERROR: {deckname}.in: the copper parameter file {missing} (-var copper {missing}) "
            f"is not found (no file {missing}): {COPPER_ADVICE}") in proc.stdout, \
        proc.stdout[-2000:]
    assert list(tmp_path.iterdir()) == [], "a file was written before the check"


@pytest.mark.parametrize("deckname", ["build_polycrystal", "build_polycrystal_3d", "impact"])
def test_copper_file_beside_the_deck_missing(dm2_env, lmp, repo_root, tmp_path, deckname):
    """The deck alone in a folder, run from there without -var copper: copper.in is looked for
    beside it (not found: refused; the builders once built with inline values instead)."""
    deck = tmp_path / f"{deckname}.in"
    shutil.copy(repo_root / "inputs" / f"{deckname}.in", deck)
    proc = deck_run(lmp, dm2_env, tmp_path, deck.name, "prefix", "p", "out", "run")
    assert proc.returncode != 0, proc.stdout[-2000:]
    assert (f"ERROR: {deckname}.in: the copper parameter file copper.in is not found beside the "
            f"deck {deck} (no file {tmp_path / 'copper.in'}): {COPPER_ADVICE}") in proc.stdout, \
        proc.stdout[-2000:]
    assert list(tmp_path.iterdir()) == [deck], "a file was written before the check"


def test_builder_takes_copper_in_beside_the_deck(dm2_env, lmp, repo_root, tmp_path):
    """Run from another folder without -var copper, the builder takes inputs/copper.in (its
    alpha, 54.23e-3, not the inline 53.4e-3 it fell back to before)."""
    proc = deck_run(lmp, dm2_env, tmp_path, repo_root / "inputs" / "build_polycrystal.in",
                    "prefix", "p", "width", "24e-6", "length", "36e-6", "stop_after", "place",
                    options=["-echo", "screen"])
    assert proc.returncode == 0, proc.stdout[-2000:]
    # the echo of deck.py's answer, then of copper.in's alpha
    assert f'variable copper_in string "{repo_root / "inputs" / "copper.in"}"' in proc.stdout
    assert re.search(r"^variable alpha +index 54\.23e-3 ", proc.stdout, re.M), proc.stdout[:3000]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.data", "p_grains.txt"]


# tmelt at or below T0: a warning naming both, and the deck goes on (here to the run folder's
# guard, which refuses -var resume yes on an empty folder)
@pytest.mark.parametrize("tmelt", ["250", "300"])
def test_tmelt_below_t0_warns(dm2_env, lmp, repo_root, tmp_path, tmelt):
    proc = deck_run(lmp, dm2_env, repo_root / "inputs", "impact.in", "tmelt", tmelt, "out",
                    tmp_path / "run", "specimen", tmp_path / "spec", "resume", "yes")
    warning = (f"WARNING: impact.in: tmelt {tmelt} K is at or below the initial temperature T0 "
               f"300.0 K: with -var yield 1 the specimen starts molten and no link carries "
               f"tension")
    refusal = f"ERROR: impact.in: {tmp_path / 'run'} holds no run to resume (no run.json)"
    assert warning in proc.stdout, proc.stdout[-2000:]
    assert refusal in proc.stdout, proc.stdout[-2000:]
    assert proc.stdout.index(warning) < proc.stdout.index(refusal)
    assert proc.stdout.count("WARNING: impact.in: tmelt") == 1


def test_tmelt_above_t0_quiet(dm2_env, lmp, repo_root, tmp_path):
    proc = deck_run(lmp, dm2_env, repo_root / "inputs", "impact.in", "tmelt", "300.5", "out",
                    tmp_path / "run", "specimen", tmp_path / "spec", "resume", "yes")
    assert "holds no run to resume" in proc.stdout, proc.stdout[-2000:]
    assert "WARNING" not in proc.stdout


# ---------------------------------------------------------------------------------------------
# one process at a time per run folder (impact.in: OUT/.lock) and per specimen (the builders:
# PREFIX.lock), held by the lmp process (rank 0) with its start time (field 22 of
# /proc/PID/stat)


def hold_of(pid, deck, host=None, start=None, since="2026-12-01 12:00:00 +0000"):
    """A hold as tools/dm2tools/deck.py writes it, for process ``pid``."""
    from dm2tools import deck as dk
    holder = dk.holder_of(pid, deck)
    holder["since"] = since
    if host is not None:
        holder["host"] = host
    if start is not None:
        holder["start"] = start
    return holder


@pytest.fixture
def dead_pid():
    """The pid of a process that has ended."""
    proc = subprocess.Popen(["true"])
    proc.wait()
    return proc.pid


def write_hold(path, holder):
    import json
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(holder) + "\n")
    return path.read_text()


def test_held_run_folder_refused(dm2_env, lmp, repo_root, tmp_path, live_process):
    import socket
    out = tmp_path / "run"
    lock = out / ".lock"
    text = write_hold(lock, hold_of(live_process, "impact.in"))
    proc = deck_run(lmp, dm2_env, repo_root / "inputs", "impact.in", "out", out, "specimen",
                    tmp_path / "spec")
    assert proc.returncode != 0
    assert (f"ERROR: impact.in: the run folder {out} is held by another deck, pid {live_process} "
            f"(impact.in) on host {socket.gethostname()} since 2026-12-01 12:00:00 +0000 ({lock}): "
            f"one deck at a time per run folder; wait for it to end or choose another -var out"
            ) in proc.stdout, proc.stdout[-2000:]
    assert lock.read_text() == text, "the hold was changed"
    assert [p.name for p in out.iterdir()] == [".lock"], "the refused deck wrote into the folder"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.parametrize("deckname", ["build_polycrystal", "build_polycrystal_3d"])
def test_held_specimen_refused(dm2_env, lmp, repo_root, tmp_path, live_process, deckname):
    import socket
    lock = tmp_path / "p.lock"
    text = write_hold(lock, hold_of(live_process, f"{deckname}.in"))
    proc = deck_run(lmp, dm2_env, tmp_path, repo_root / "inputs" / f"{deckname}.in", "prefix",
                    tmp_path / "p", "stop_after", "place")
    assert proc.returncode != 0
    assert (f"ERROR: {deckname}.in: the specimen {tmp_path / 'p'} is held by another deck, pid "
            f"{live_process} ({deckname}.in) on host {socket.gethostname()} since 2026-12-01 "
            f"12:00:00 +0000 ({lock}): one build at a time per specimen; wait for it to end or "
            f"choose another -var prefix") in proc.stdout, proc.stdout[-2000:]
    assert lock.read_text() == text
    assert list(tmp_path.iterdir()) == [lock]


def test_hold_of_another_host_refused(dm2_env, lmp, repo_root, tmp_path):
    import socket
    lock = tmp_path / "p.lock"
    text = write_hold(lock, hold_of(1, "build_polycrystal.in", host="elsewhere.invalid"))
    proc = deck_run(lmp, dm2_env, tmp_path, repo_root / "inputs" / "build_polycrystal.in",
                    "prefix", tmp_path / "p", "stop_after", "place")
    assert proc.returncode != 0
    assert (f"ERROR: build_polycrystal.in: the specimen {tmp_path / 'p'} is held by pid 1 "
            f"(build_polycrystal.in) on host elsewhere.invalid since 2026-12-01 12:00:00 +0000 "
            f"({lock}), which cannot be checked from this host ({socket.gethostname()}): if no "
            f"deck runs on {tmp_path / 'p'} there any more, remove {lock} and start again"
            ) in proc.stdout, proc.stdout[-2000:]
    assert lock.read_text() == text
    assert list(tmp_path.iterdir()) == [lock]


@pytest.mark.parametrize("how", ["dead-pid", "pid-reused"])
def test_stale_specimen_hold_cleared(dm2_env, lmp, repo_root, tmp_path, live_process, dead_pid,
                                     how):
    """A hold whose process has ended (its pid gone, or now a process started at another
    time) is cleared, the deck says so and goes on; its own hold ends with it."""
    import socket
    lock = tmp_path / "p.lock"
    if how == "dead-pid":
        pid, holder = dead_pid, hold_of(dead_pid, "build_polycrystal.in", start=12345)
    else:
        pid, holder = live_process, hold_of(live_process, "build_polycrystal.in")
        holder["start"] -= 1
    write_hold(lock, holder)
    proc = deck_run(lmp, dm2_env, tmp_path, repo_root / "inputs" / "build_polycrystal.in",
                    "prefix", tmp_path / "p", "width", "24e-6", "length", "36e-6",
                    "stop_after", "place")
    assert proc.returncode == 0, proc.stdout[-2000:]
    assert (f"build_polycrystal.in: cleared the stale hold of the specimen {tmp_path / 'p'}: pid "
            f"{pid} (build_polycrystal.in) on host {socket.gethostname()} since 2026-12-01 "
            f"12:00:00 +0000, a process that has ended (killed, or stopped by an error)"
            ) in proc.stdout, proc.stdout[-2000:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.data", "p_grains.txt"], \
        "the deck's own hold was not released at its end"


def test_stale_run_folder_hold_cleared(dm2_env, lmp, repo_root, tmp_path, dead_pid):
    out = tmp_path / "run"
    write_hold(out / ".lock", hold_of(dead_pid, "impact.in", start=12345))
    proc = deck_run(lmp, dm2_env, repo_root / "inputs", "impact.in", "out", out, "specimen",
                    tmp_path / "spec", "resume", "yes")
    assert f"impact.in: cleared the stale hold of the run folder {out}: pid {dead_pid}" \
        in proc.stdout, proc.stdout[-2000:]
    # past the hold: the guard's refusal
    assert f"ERROR: impact.in: {out} holds no run to resume (no run.json)" in proc.stdout


def test_second_deck_on_a_running_deck_refused(dm2_env, lmp, repo_root, tmp_path):
    """A real build holding its specimen: a second start on the same prefix is refused naming
    the first's lmp process; the first goes on (killed here: its hold is then stale)."""
    import os
    import signal
    import time
    prefix = tmp_path / "p"
    first = subprocess.Popen(
        [lmp, "-nocite", "-log", "none", "-in", str(repo_root / "inputs" / "build_polycrystal.in"),
         "-var", "prefix", str(prefix), "-var", "width", "24e-6", "-var", "length", "36e-6"],
        cwd=tmp_path, env=dm2_env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True)
    try:
        t0 = time.time()
        while not (tmp_path / "p_grains.txt").exists():
            assert first.poll() is None and time.time() - t0 < 120
            time.sleep(0.05)
        second = deck_run(lmp, dm2_env, tmp_path, repo_root / "inputs" / "build_polycrystal.in",
                          "prefix", prefix, "width", "24e-6", "length", "36e-6")
        assert second.returncode != 0
        assert (f"ERROR: build_polycrystal.in: the specimen {prefix} is held by another deck, "
                f"pid {first.pid} (build_polycrystal.in)") in second.stdout, second.stdout[-2000:]
        assert first.poll() is None, "the first deck stopped"
    finally:
        os.killpg(first.pid, signal.SIGKILL)
        first.wait()


# ---------------------------------------------------------------------------------------------
# impact.in makes only the folders it writes into: the run folder, and the specimen's when it
# builds one there (not ../out/specimens when -var specimen points elsewhere)

def test_impact_makes_no_specimens_folder_elsewhere(dm2_env, lmp, repo_root, tmp_path):
    inputs = tmp_path / "work" / "inputs"
    inputs.mkdir(parents=True)
    for name in ("impact.in", "build_polycrystal.in", "copper.in", "runfolder.sh"):
        shutil.copy(repo_root / "inputs" / name, inputs / name)
    spec = tmp_path / "elsewhere" / "spec"
    # the builder stops after its placement (and ends the process)
    proc = deck_run(lmp, dm2_env, inputs, "impact.in", "out", tmp_path / "run", "specimen", spec,
                    "width", "24e-6", "length", "36e-6", "stop_after", "place")
    assert proc.returncode == 0, proc.stdout[-2000:]
    assert f"impact: building the specimen {spec}" in proc.stdout
    assert (spec.parent / "spec.data").is_file()
    assert not (tmp_path / "work" / "out").exists(), "impact.in made ../out (../out/specimens)"
    assert sorted(p.name for p in (tmp_path / "work").iterdir()) == ["inputs"]


# ---------------------------------------------------------------------------------------------
# a killed build resumed with other -var values: the refusal lists each, with both values, and
# says to pass them again (also through impact.in, which resumes the build by itself)

def test_resumed_build_names_the_values_it_needs(dm2_env, lmp, repo_root, tmp_path):
    import os
    import signal
    import time
    prefix = tmp_path / "k"
    deck = repo_root / "inputs" / "build_polycrystal.in"
    small = ["width", "24e-6", "length", "36e-6", "seed", "4242"]
    first = subprocess.Popen(
        [lmp, "-nocite", "-log", "none", "-in", str(deck), "-var", "prefix", str(prefix)]
        + sum((["-var", a, b] for a, b in zip(small[::2], small[1::2])), []),
        cwd=tmp_path, env=dm2_env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True)
    ckvars = tmp_path / "k.ckpt.vars"
    t0 = time.time()
    while not ckvars.is_file():
        assert first.poll() is None, "the build ended before its first checkpoint"
        assert time.time() - t0 < 120
        time.sleep(0.05)
    time.sleep(0.3)
    os.killpg(first.pid, signal.SIGKILL)
    first.wait()
    assert (tmp_path / "k.lock").is_file(), "the killed build left no hold"

    proc = deck_run(lmp, dm2_env, tmp_path, deck, "prefix", prefix, "resume", "yes", "width",
                    "24e-6", "length", "36e-6", "seed", "4243", "t_hold", "21e-9")
    assert proc.returncode != 0
    # the killed build's hold (kill -9) is stale: cleared
    assert f"cleared the stale hold of the specimen {prefix}: pid {first.pid}" in proc.stdout
    assert (f"ERROR: build_polycrystal.in: the -var values differ from those the build {prefix} "
            f"was started with ({prefix}.ckpt.vars): seed 4242 at the start, 4243 now; t_hold "
            f"20e-9 at the start, 21e-9 now. Resume with the values it was started with, passed "
            f"again: -var seed 4242 -var t_hold 20e-9 (through impact.in too: give them to "
            f"impact.in)") in proc.stdout, proc.stdout[-2000:]

    # through impact.in, which resumes the killed build (it has a checkpoint) with its -var
    # values: here without the width and length the build was started with
    proc = deck_run(lmp, dm2_env, repo_root / "inputs", "impact.in", "out", tmp_path / "run",
                    "specimen", prefix, "seed", "4242")
    assert proc.returncode != 0
    assert f"impact: building the specimen {prefix} (build_polycrystal.in, resume yes)" \
        in proc.stdout
    assert (f"ERROR: build_polycrystal.in: the -var values differ from those the build {prefix} "
            f"was started with ({prefix}.ckpt.vars): width 24e-6 at the start, 96e-6 now; length "
            f"36e-6 at the start, 144e-6 now. Resume with the values it was started with, passed "
            f"again: -var width 24e-6 -var length 36e-6 (through impact.in too: give them to "
            f"impact.in)") in proc.stdout, proc.stdout[-2000:]


# ---------------------------------------------------------------------------------------------
# the finite-value check: the run stops naming the elements and the step, exit code not 0


def test_same_point_stops_lmp(run_lmp):
    """Two elements at the same point (periodic box): 1/r is infinite, every force NaN."""
    run = run_lmp(deck(second="2e-6 1e-6", run="run 10\n"))
    assert run.returncode != 0
    assert ("Pair dm2: non-finite force of element(s) 1 2 at step 0: elements 1 and 2 are at the "
            "same point (r = 0)") in run.stdout


def test_infinite_velocity_stops_lmp_at_its_step(run_lmp):
    """Five good steps, then element 2 given an infinite velocity (an atom-style variable; the
    set command refuses such a number typed in): the next run stops at its first step, 5,
    naming element 2's velocity (and the NaN force it gives the pair)."""
    text = deck(style="1.1e-6 link/init 1.005e-6", run="run 5\n",
                extra="variable big atom 1e300*1e300*(id==2)\n") + (
        "set group all vx v_big\nrun 5\n")
    run = run_lmp(text)
    assert run.returncode != 0
    m = re.search(r"Pair dm2: non-finite (.*) of element\(s\) ([\d ]+) at step (\d+)",
                  run.stdout)
    assert m, run.stdout[-3000:]
    assert "velocity" in m.group(1) and "2" in m.group(2).split() and m.group(3) == "5"


def test_zero_mass_refused_at_init(dm2_env, tmp_path):
    """A zero mass (which the set command refuses, but a library call or a fix can make)."""
    import lammps

    lmp = lammps.lammps(cmdargs=["-nocite", "-log", "none", "-screen", "none"])
    try:
        lmp.commands_string(deck(run="run 0\n"))
        lmp.numpy.extract_atom("rmass")[1] = 0.0
        with pytest.raises(Exception, match=re.escape(
                "Pair style dm2: element 2 has a mass that is not a finite normal number > 0 "
                "(at step 0)")):
            lmp.command("run 5")
    finally:
        lmp.close()


def test_finite_check_quiet_on_a_normal_run(run_lmp):
    run = run_lmp(deck(run="velocity all create 1e15 1 dist gaussian\nrun 200\n",
                       style="1.1e-6 link/init 1.005e-6")).check()
    assert "non-finite" not in run.stdout


# ---------------------------------------------------------------------------------------------
# the compression time-step warning

COLLIDE = dict(coeff=coeff_with(cn=0), dt="3e-11", second="3e-6 1e-6",
               extra="velocity all set 0 0 0\nset atom 1 vx VX\nset atom 2 vx -VX\n"
                     "thermo 20\n", run="run 400\n")


def collide(run_lmp, v):
    text = deck(**COLLIDE).replace("-VX", str(-v)).replace("VX", str(v))
    return run_lmp(text).check()


def test_compression_warns_once(run_lmp):
    """Two elements approaching at 2 x 400 m/s with dt = 3e-11 s (0.19 of the stable bound at
    r0, no warning there) compress to r/r0 = 0.87, where U''(r) = 2.3 U''(r0) and dt is 0.29 of
    the local bound: one warning, though the pair bounces (and meets again, periodic) twice."""
    run = collide(run_lmp, 400.0)
    assert "WARNING: Pair dm2: time step" not in run.stdout
    warns = [l for l in run.stdout.splitlines() if "a pair was compressed" in l]
    assert len(warns) == 1, warns
    m = re.search(r"at step (\d+) a pair was compressed to r/r0 = (\S+) \(below r_crit/r0 = "
                  r"(\S+)\), where the time step 3e-11 exceeds 0.25 of the stable bound (\S+) ",
                  warns[0])
    assert m, warns[0]
    step, ratio, rcrit, bound = int(m.group(1)), float(m.group(2)), float(m.group(3)), \
        float(m.group(4))
    assert 0 < step < 20
    # U''(x r0)/U''(r0) = (3 x^-4 - 2 x^-3) for m = 1, n = 2; the bound scales as its -1/2 power
    k = lambda x: 3 * x ** -4 - 2 * x ** -3
    assert ratio < rcrit
    bound0 = 2 / np.sqrt(12 * ALPHA * 2 / D ** 2 / MASS)
    assert bound == pytest.approx(bound0 / np.sqrt(k(ratio)), rel=2e-3)   # ratio: 4 digits
    assert 3e-11 > 0.25 * bound
    assert k(rcrit) == pytest.approx((0.5 / 3e-11) ** 2 * MASS / 12 / (ALPHA * 2 / D ** 2),
                                     rel=1e-3)    # r_crit/r0: 4 digits


def test_gentle_compression_does_not_warn(run_lmp):
    """The same pair at 2 x 100 m/s: r/r0 stays above 0.96 (r_crit/r0 = 0.914): no warning."""
    run = collide(run_lmp, 100.0)
    assert "a pair was compressed" not in run.stdout
    assert "WARNING" not in run.stdout
