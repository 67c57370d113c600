"""Small LAMMPS decks shared by the DM2 tests: copper elements on a dense hexagonal lattice.

Values follow lammps-pkg-dm2/doc/model.md (§2, §3, §7): element diameter d = 1 um, mass
M = rho0 (sqrt(3)/2) d^2 (1 m depth), alpha = 53.4 mJ per metre (calibrated sound speed), m = 1,
n = 2, rmin = 0.9 r0, rmax = 1.01 r0, C_n = 25.9 kg/s (89 m/s impact).
"""

import math
import shutil
import subprocess
from pathlib import Path

import numpy as np

D = 1.0e-6                                # element diameter = r0 (m)
MASS = 8930.0 * math.sqrt(3.0) / 2.0 * D * D   # kg per metre of depth
ALPHA = 53.4e-3                           # J per metre of depth
CN = 25.9                                 # kg/s
RMIN = 0.9 * D
RMAX = 1.01 * D
KB = 1.380649e-23


MASS3 = 8930.0 * D ** 3 / math.sqrt(2.0)  # 3D: FCC packing of spheres of diameter d has rho0


def temperature_for_vrms(vrms, dim=2):
    """LAMMPS temperature (translational) that gives an rms speed vrms to the elements."""
    mass = MASS if dim == 2 else MASS3
    return mass * vrms * vrms / (dim * KB)


def hex_lattice(nx, ny, boundary="p p p", newton="on", cutoff=1.1e-6, extra_coeff="",
                cn=CN, alpha=ALPHA, rmax=RMAX, link=True, dim=2):
    """Header of a deck: a periodic nx x ny dense hexagonal lattice of copper elements, pair dm2.

    Lattice: a1 = (d, 0), a2 = (0, sqrt(3) d) with two basis atoms, so the box is commensurate
    and every element has six neighbours at exactly r0.
    """
    link_kw = f" link/init {1.005 * D}" if link else ""
    if dim == 3:
        lattice = f"lattice fcc {D * math.sqrt(2.0)}\n"
        region = f"region box block 0 {nx} 0 {ny} 0 {ny}\n"
        mass = MASS3
        alpha, cn = alpha * D, cn * D               # per metre of depth -> per element
        header = "units si\ndimension 3\n"
        integrate = "fix nve all nve/sphere\n"
    else:
        lattice = (f"lattice custom {D} a1 1 0 0 a2 0 {math.sqrt(3.0)} 0 a3 0 0 1 "
                   "basis 0 0 0 basis 0.5 0.5 0\n")
        region = f"region box block 0 {nx} 0 {ny} -0.5 0.5\n"
        mass = MASS
        header = "units si\ndimension 2\n"
        integrate = "fix nve all nve/sphere disc\nfix 2d all enforce2d\n"
    return (
        header
        + f"boundary {boundary}\n"
        "atom_style sphere\n"
        "atom_modify map array\n"
        "comm_modify vel yes\n"
        f"newton {newton}\n"
        + lattice + region
        + "create_box 1 box\n"
        "create_atoms 1 box\n"
        f"set type 1 mass {mass}\n"
        f"set type 1 diameter {D}\n"
        f"pair_style dm2 {cutoff}{link_kw}\n"
        f"pair_coeff 1 1 {alpha} 1 2 {D} {RMIN} {rmax} {cn} {extra_coeff}\n"
        "neighbor 2.0e-7 bin\n"
        "neigh_modify delay 0 every 1 check yes\n"
        + integrate
        + "compute dm2 all pair dm2\n"
    )


def central_force(r, alpha=ALPHA, m=1.0, n=2.0, r0=D):
    """Eq. (5) written out here, independently of the C++: positive = repulsive."""
    x = r / r0
    return alpha * m * n / (r0 * (n - m)) * (x ** -(n + 1) - x ** -(m + 1))


def read_dump(path):
    """The rows of a one-snapshot text dump (write_dump ... custom), sorted by the first column
    (the atom id), as a numpy array."""
    lines = path.read_text().splitlines()
    start = next(k for k, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
    data = np.array([[float(x) for x in l.split()] for l in lines[start:]])
    return data[np.argsort(data[:, 0])]


def run_deck(lmp_exe, env, workdir, deck, variables, np_=1, timeout=900, cwd=None):
    """lmp -in deck -var NAME VALUE ... (through mpirun -np np_ when np_ > 1) in workdir (or
    cwd), log in workdir; asserts that it succeeded and returns the screen text."""
    workdir.mkdir(parents=True, exist_ok=True)
    cmd = [lmp_exe, "-nocite", "-in", str(deck), "-log", str(workdir / "log.lammps")]
    for key, value in variables.items():
        cmd += ["-var", key, str(value)]
    if np_ > 1:
        cmd = [shutil.which("mpirun", path=env["PATH"]), "-np", str(np_)] + cmd
    proc = subprocess.run(cmd, cwd=cwd or workdir, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(cmd)} failed:\n{proc.stdout[-4000:]}"
    return proc.stdout


# ---- examples/ and their reference logs (test_examples, test_intree) ---------------------------
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE_NAMES = ("lattice", "heat", "impact")
EXAMPLE_RTOL = 1e-8   # of the column's largest magnitude: below the last printed digit (test_examples)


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


def check_example_log(name, text):
    """Asserts that the thermo output of a log of examples/in.<name> is that of its reference
    log, to EXAMPLE_RTOL of each column's largest magnitude (test_examples explains it)."""
    got = thermo_blocks(text)
    want = thermo_blocks(reference_log(name).read_text())
    assert len(got) == len(want), f"in.{name}: {len(got)} runs, the reference {len(want)}"
    for k, ((gcols, grows), (wcols, wrows)) in enumerate(zip(got, want)):
        assert gcols == wcols, f"in.{name}, run {k + 1}: thermo columns"
        assert len(grows) == len(wrows), f"in.{name}, run {k + 1}: number of thermo lines"
        scale = [max(abs(row[c]) for row in wrows) for c in range(len(wcols))]
        for grow, wrow in zip(grows, wrows):
            bad = [(c, g, w) for c, g, w, sc in zip(wcols, grow, wrow, scale)
                   if abs(g - w) > EXAMPLE_RTOL * sc]
            assert not bad, f"in.{name}, run {k + 1}, step {wrow[0]:g}: {bad}"


# every DM2 style at once, after examples/in.heat: pair, fix dm2/heat and the five computes, dumped
EVERY_STYLE_DECK = """
include         {heat}
compute         s all dm2/stress/atom
compute         e all dm2/strain/atom
compute         a all dm2/atom
compute         b all dm2/break/local
compute         en all dm2/energy
dump            d all custom 100 atoms.dump id c_s[1] c_e[1] c_a[1]
dump            db all local 100 breaks.dump c_b[*]
thermo_style    custom step c_en[1] f_heat
run             200
"""


def run_every_style(lmp_exe, env, workdir):
    """Runs EVERY_STYLE_DECK in workdir; asserts exit status 0 (run_deck) and the dumps."""
    deck = workdir / "in.every_style"
    deck.write_text(EVERY_STYLE_DECK.format(heat=EXAMPLES / "in.heat"))
    run_deck(lmp_exe, env, workdir, deck, {}, cwd=workdir, timeout=300)
    for name in ("atoms.dump", "breaks.dump"):
        assert (workdir / name).is_file(), f"{name} was not written"
