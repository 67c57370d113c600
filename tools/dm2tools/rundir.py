"""Readers of one impact run directory (``out/impact_<v>/``) and the frame data the analyses use.

A run directory holds (written by ``inputs/impact.in``):

``run.json`` (required)
    the run's parameters, see :class:`RunParams`.
``dump.bin`` (the decks' default), else ``dump.lammpstrj.gz``, else ``dump.lammpstrj``
    (required by the dump analyses) LAMMPS custom dump, binary (:mod:`dm2tools.lammpsbin`) or
    text, every 0.5 ns, columns
    ``id mol type x y z vx vy vz omegaz temp sxx sxy syx syy press links radius`` (``radius``
    for dump viewers such as OVITO; older dumps lack it). SI units; 2D (z = 0). Only ``id mol x y z vx vy vz`` are required: the stress, ``temp``, ``omegaz`` and ``links``
    columns are read when present and the analyses that need them say so when they are not.
``fs_grains.txt`` (optional)
    LAMMPS ``fix ave/chunk`` (or ``ave/time`` vector) output: the mean y-velocity of each
    free-surface grain over time, see :func:`read_fs_grains`.
``breaks.dump`` (optional)
    ``dump local`` of ``compute dm2/break/local``: ``time id1 id2 x y z gb kind``, see
    :func:`read_breaks`.

The dump is read into memory by :class:`FrameStore` (the analyses), or as an MDAnalysis
Universe by :func:`open_dump` with :class:`DM2DumpReader`: absolute positions (MDAnalysis's own
LAMMPS reader shifts every frame's box to the origin), times in s from the run's dt, masses in
kg. :class:`Frame` gives the analyses' float64 arrays in absolute LAMMPS coordinates,
comparable with ``y_wall`` and with the break positions.
Heights in the analyses are measured from the impact end (:attr:`Reference.y_impact`).
"""

import gzip
import io
import itertools
import json
import zlib
import warnings
import weakref
from dataclasses import dataclass, field, fields
from functools import cached_property
from pathlib import Path

import numpy as np
import MDAnalysis as mda
from MDAnalysis.coordinates.LAMMPS import DumpReader
from MDAnalysis.topology.LAMMPSParser import LammpsDumpParser
from MDAnalysis.lib import util
from MDAnalysis.lib.util import store_init_arguments

from . import lammpsbin
from .copper import COPPER, break_distance, deck_variables, element_mass
from .hugoniot import Hugoniot

#: columns of the impact dumps the analyses read beyond id, x, y, z, vx, vy, vz
EXTRA_COLUMNS = ("mol", "type", "omegaz", "temp", "sxx", "sxy", "syx", "syy", "press", "links")
REQUIRED_COLUMNS = ("id", "mol", "x", "y", "z", "vx", "vy", "vz")
STRESS_COLUMNS = ("sxx", "sxy", "syx", "syy", "press")

#: the dump of a run, in the order looked for: binary (the decks' default), gzipped text, text
DUMP_NAMES = ("dump.bin", "dump.lammpstrj.gz", "dump.lammpstrj")
FS_GRAINS_NAME = "fs_grains.txt"
BREAKS_NAME = "breaks.dump"
RUN_JSON_NAME = "run.json"


class MissingRunFile(FileNotFoundError):
    """A file of a run directory is missing; the message names it and what needs it."""


# --------------------------------------------------------------------------------------------
# run.json


#: the keys of run.json every analysis needs (no defaults: each changes a number); the run
#: folder check (:func:`check_run`) refuses a run.json without one of them
REQUIRED_KEYS = ("v", "dt", "dump_every", "n_steps", "width", "y_wall", "d", "rho0", "c0", "s")
#: keys needed by one part of the analysis only: ``fs_every`` the interval of fs_grains.txt
#: (checked when the file is there and the free-surface analysis runs)
FS_KEYS = ("fs_every",)
#: keys read when present (optional: ``eta`` else Grady's k/p^2, said in the metrics;
#: ``grain_diameter`` else the paper's 12 um, said in the metrics; ``rmax`` else 1.01 d, the
#: decks' break distance; ``mass`` else rho0 (sqrt 3 / 2) d^2 per metre of depth, the decks'
#: element mass; ``t_impact`` else 0, the step-0 frame of the impact decks)
OPTIONAL_KEYS = ("fs_every", "checkpoint_every", "length", "y_top", "n_elements", "n_grains",
                 "eta", "rmax", "mass", "t_impact", "seed", "grain_diameter")


@dataclass
class RunParams:
    """Parameters of one impact run, from its ``run.json`` (exact keys, top level; no
    aliases, no defaults for what changes a number).

    Required (:data:`REQUIRED_KEYS`): ``v`` impact velocity, m/s (the specimen moves at -v,
    downwards, onto the wall); ``dt`` time step, s; ``dump_every`` dump interval in steps;
    ``n_steps`` the step the run ends at; ``width`` the periodic width of the specimen, m;
    ``y_wall`` the wall position, m (specimen elements start above it); ``d`` element
    diameter, m; copper's ``rho0``, ``c0``, ``s``.

    Optional: ``fs_every`` the interval of fs_grains.txt (required when that file is
    analysed); ``checkpoint_every``; ``length``, ``y_top``, ``n_elements``, ``n_grains``
    (information); ``eta`` the viscosity (= C_n, Pa s; without it Grady's k/p^2, and the
    metrics say so); ``rmax`` the bond-break distance (1.01 d, the decks'); ``mass`` element
    mass (rho0 (sqrt 3 / 2) d^2 x 1 m, the decks'); ``t_impact`` time of impact, s (0: the
    impact decks start the motion at step 0); ``seed``; ``grain_diameter`` (the Reynolds
    number's; without it the paper's 12 um, and the metrics say so).
    """

    v: float
    dt: float
    dump_every: int
    width: float
    y_wall: float
    d: float
    rho0: float
    c0: float
    s: float
    n_steps: int = None
    fs_every: int = None
    checkpoint_every: int = None
    length: float = None
    y_top: float = None
    n_elements: int = None
    n_grains: int = None
    eta: float = None
    rmax: float = None
    mass: float = None
    t_impact: float = None
    seed: int = None
    grain_diameter: float = None
    raw: dict = field(default_factory=dict, repr=False)

    #: the Reynolds number's grain diameter when run.json has none (the paper's 12 um)
    PAPER_GRAIN_DIAMETER = 12e-6

    def __post_init__(self):
        # the decks' own: copper.in's formulas of the run's d and rho0
        if self.rmax is None:
            self.rmax = break_distance(self.d)
        if self.mass is None:
            self.mass = element_mass(self.rho0, self.d)

    @property
    def impact_time(self):
        """``t_impact``, else 0 (the impact decks' first frame, step 0)."""
        return self.t_impact or 0.0

    @property
    def hugoniot(self):
        return Hugoniot(rho0=self.rho0, c0=self.c0, s=self.s)

    @property
    def frame_interval(self):
        """Time between dump frames, s."""
        return self.dt * self.dump_every

    @staticmethod
    def missing_keys(data, keys=REQUIRED_KEYS):
        """The keys of ``keys`` that ``data`` (run.json's object) lacks or has as null."""
        return [k for k in keys if data.get(k) is None]

    @classmethod
    def from_dict(cls, data, source="run.json", required=REQUIRED_KEYS):
        if not isinstance(data, dict):
            raise ValueError(f"{source} is not a JSON object")
        if "v" not in data or data["v"] is None:
            raise ValueError(f"{source} has no impact velocity (key 'v', m/s): keys are "
                             f"{sorted(data)}")
        missing = cls.missing_keys(data, [k for k in required if k != "n_steps"])
        if missing:
            raise ValueError(f"{source} lacks the key(s) {', '.join(missing)} (no defaults: "
                             "each changes the numbers of the analysis)")
        types = {f.name: f.type for f in fields(cls) if f.name != "raw"}
        kwargs = {}
        for name, typ in types.items():
            value = data.get(name)
            if value is None:
                continue
            try:
                kwargs[name] = int(value) if typ is int else float(value)
            except (TypeError, ValueError):
                raise ValueError(f"{source}: '{name}' is {value!r}, not a number") from None
        kwargs["v"] = abs(kwargs["v"])
        return cls(raw=dict(data), **kwargs)

    @classmethod
    def read(cls, path):
        path = Path(path)
        if not path.is_file():
            raise MissingRunFile(f"{path} is missing: every run directory needs its run.json "
                                 "(impact velocity v, dt, dump interval, ...)")
        with open(path) as f:
            try:
                data = json.load(f)
            except json.JSONDecodeError as err:
                raise ValueError(f"{path} is not valid JSON: {err}") from None
        return cls.from_dict(data, source=str(path))


def wrap_periodic(x, x0, width):
    """x - x0 mapped into [0, width): ``np.mod`` less its round-off (an element a hair
    below x0, e.g. x - x0 = -2.5e-22 m, gives mod = width exactly in floating point, which
    cKDTree's periodic box refuses): values equal to width (or beyond) become 0."""
    w = np.mod(np.asarray(x, dtype=np.float64) - x0, width)
    return np.where(w >= width, 0.0, w)


# --------------------------------------------------------------------------------------------
# the dump


def _run_json_dt(path):
    """The time step ``dt`` (s) of the run.json next to a dump, or None."""
    rj = Path(path).parent / RUN_JSON_NAME
    try:
        value = json.loads(rj.read_text()).get("dt")
        return float(value) if value is not None else None
    except (OSError, ValueError, AttributeError, TypeError):
        return None


def is_binary(path):
    """A LAMMPS binary custom dump (read by its first bytes: the name does not decide)."""
    return lammpsbin.is_binary_dump(path)


def binary_table(f, info):
    """The (natoms, ncol) float64 numbers of a whole binary frame (:class:`lammpsbin.FrameInfo`)
    from the open binary file ``f``."""
    parts = []
    for start, count in info.chunks:
        f.seek(start)
        parts.append(np.fromfile(f, dtype=np.float64, count=count))
    flat = parts[0] if len(parts) == 1 else np.concatenate(parts)
    return flat.reshape(info.natoms, info.ncol)


def _binary_frames(path, n=None):
    """The whole frames of a binary dump, as :func:`lammpsbin.whole_frames`, with a clear error
    for a file that is not one. ``n``: only the first n (the headers after them are not read)."""
    try:
        if n is None:
            return lammpsbin.whole_frames(path)
        return [fr for fr in itertools.islice(lammpsbin.frames(path), n) if fr.whole]
    except lammpsbin.BinaryDumpError as err:
        raise ValueError(str(err)) from None


def _first_steps(path):
    """The steps of the first two frames of a LAMMPS dump (one when it has one frame)."""
    if is_binary(path):
        return [fr.step for fr in _binary_frames(path, 2)]
    steps = []
    with util.anyopen(str(path)) as f:
        f.readline()
        steps.append(int(f.readline()))
        f.readline()
        n = int(f.readline())
        for _ in range(n + 5):              # the box, the ATOMS line, the atoms
            f.readline()
        if f.readline().startswith("ITEM: TIMESTEP"):
            steps.append(int(f.readline()))
    return steps


class DM2DumpReader(DumpReader):
    """MDAnalysis reader of a DM2 (LAMMPS custom) dump in SI units: absolute positions, real
    times.

    Unlike MDAnalysis's own LAMMPS dump reader (``format="LAMMPSDUMP"``), which shifts every
    frame's box to the origin and reports ``ts.time`` as the step number times its ``dt`` in
    "ps", this reader gives

    - ``ts.positions``: the dump's x y z as they are (absolute LAMMPS coordinates, m; float32,
      as MDAnalysis stores every position: ``float32(x)`` of the text's number);
    - ``ts.velocities`` (vx vy vz, m/s) and ``ts.forces`` (fx fy fz, N) when in the dump;
    - ``ts.time``: step x ``timestep`` in **s** (``timestep`` the run's MD time step, s: the
      argument, else ``dt`` of the ``run.json`` next to the dump; neither is an error);
      ``trajectory.dt``: the time between the first two frames, s;
    - ``ts.dimensions``: the box lengths (m) and 90° angles; ``ts.data["origin"]`` its lower
      corner (xlo, ylo, zlo), ``ts.data["step"]`` the step, and the ``additional_columns``
      (float64) as in MDAnalysis.

    MDAnalysis labels its units Å, Å/ps and ps; this reader declares none
    (``units`` all None), so MDAnalysis converts nothing, and wherever it (or one of its
    analyses) says Å, Å/ps, ps, amu, read m, m/s, s, kg. Orthogonal boxes only (the DM2
    decks'). Frames read in order are read without seeking (a seek in a gzipped text file
    rewinds it). Use with ``format="DM2DUMP", topology_format="LAMMPSDUMP"``; masses are the
    topology's: :func:`open_dump` sets them.
    """

    format = "DM2DUMP"
    units = {"time": None, "length": None, "velocity": None}

    @store_init_arguments
    def __init__(self, filename, timestep=None, **kwargs):
        dt = float(timestep) if timestep is not None else _run_json_dt(filename)
        self.timestep = float("nan") if dt is None else dt
        steps = _first_steps(filename)
        self._frame_dt = (steps[1] - steps[0]) * self.timestep if len(steps) == 2 else None
        super().__init__(filename, **kwargs)
        if dt is None:                      # (after the base's init: the reader closes)
            self.close()
            raise ValueError(f"{filename}: no MD time step for the frame times: give "
                             "timestep=<dt in s> or put the run's run.json (with 'dt') next "
                             "to the dump")

    def _reopen(self):
        super()._reopen()
        if self._frame_dt is not None:
            self.ts.dt = self._frame_dt

    def _read_next_timestep(self):
        f = self._file
        ts = self.ts
        ts.frame += 1
        if ts.frame >= len(self):
            raise EOFError
        head = [f.readline() for _ in range(9)]
        if (not head[0].startswith("ITEM: TIMESTEP") or not head[2].startswith("ITEM: NUMBER")
                or not head[4].startswith("ITEM: BOX BOUNDS")
                or not head[8].startswith("ITEM: ATOMS")):
            raise ValueError(f"{self.filename}: frame {ts.frame} is not a LAMMPS custom dump "
                             f"frame (header {head!r})")
        step, n = int(head[1]), int(head[3])
        if n != self.n_atoms:
            raise ValueError("Number of atoms in trajectory changed this is not supported in "
                             "MDAnalysis")
        bounds = [line.split() for line in head[5:8]]
        if any(len(b) != 2 for b in bounds):
            raise ValueError(f"{self.filename}: a triclinic box; DM2DumpReader reads orthogonal "
                             "boxes only (MDAnalysis's format='LAMMPSDUMP' reads it, shifted)")
        lo = np.array([float(b[0]) for b in bounds])
        hi = np.array([float(b[1]) for b in bounds])
        names = head[8].split()[2:]
        col = {c: i for i, c in enumerate(names)}
        body = "".join([f.readline() for _ in range(n)])
        table = np.fromstring(body, dtype=np.float64, sep=" ")
        if table.size != n * len(names):
            raise ValueError(f"{self.filename}: the frame of step {step} has {table.size} "
                             f"values, not {n} x {len(names)} (not numbers, or cut short)")
        return self._fill(ts, step, lo, hi, names, table.reshape(n, len(names)))

    def _fill(self, ts, step, lo, hi, names, table):
        """The timestep from one frame's numbers (``table`` (n, ncol), columns ``names``)."""
        col = {c: i for i, c in enumerate(names)}
        if "id" in col:
            table = table[np.argsort(table[:, col["id"]], kind="stable")]
        ts.data["step"] = step
        ts.data["time"] = step * self.timestep
        ts.data["origin"] = lo
        ts.dimensions = [*(hi - lo), 90.0, 90.0, 90.0]
        ts.positions = self._coordinates(table, col, lo, hi)
        for kind, cols in (("velocities", ("vx", "vy", "vz")), ("forces", ("fx", "fy", "fz"))):
            if all(c in col for c in cols):
                setattr(ts, "has_" + kind, True)
                setattr(ts, kind, table[:, [col[c] for c in cols]].astype(np.float32))
        for key in self._extra_keys(names, ts.frame):
            ts.data[key] = table[:, col[key]].copy()
        return ts

    def _coordinates(self, table, col, lo, hi):
        """Absolute float32 positions in the convention of the columns present (MDAnalysis's
        order: x, xs, xu, xsu; ``unwrap_images`` adds the image flags)."""
        conv = self.lammps_coordinate_convention
        names = self._coordtype_column_names
        if conv == "auto":
            conv = next((c for c in names if all(x in col for x in names[c])), None)
            if conv is None:
                raise ValueError("No coordinate information detected")
            self.lammps_coordinate_convention = conv
        if not all(x in col for x in names[conv]):
            raise ValueError(f"No coordinates following convention {conv} found in timestep")
        xyz = table[:, [col[x] for x in names[conv]]]
        if conv.startswith("scaled"):
            xyz = lo + xyz * (hi - lo)
        if self._unwrap:
            if not all(x in col for x in ("ix", "iy", "iz")):
                raise ValueError("Trajectory must have image flag in order to unwrap.")
            xyz = xyz + table[:, [col["ix"], col["iy"], col["iz"]]] * (hi - lo)
        return xyz.astype(np.float32)

    def _extra_keys(self, names, frame):
        """The additional columns to keep (MDAnalysis's rule)."""
        extra = self._additional_columns
        if extra is True:
            return [c for c in names if c not in self._parsable_columns]
        if not extra:
            return []
        if frame == 0 and not all(c in names for c in extra) and not getattr(self, "_warned", 0):
            self._warned = 1                # once, not at each rewind
            warnings.warn("Some of the additional columns are not in the first frame: they are "
                          "read in the frames that have them (ts.data has them there only)")
        return [c for c in extra if c in names]

    def _read_frame(self, frame):
        # the next frame is where the file is: no seek. (MDAnalysis's analyses read frame by
        # frame index, and a seek in a gzipped text file rewinds and decompresses from the
        # start whenever the text layer has read ahead, which makes a pass quadratic.)
        if frame == self.ts.frame + 1 and 0 <= frame < self.n_frames:
            return self._read_next_timestep()
        return super()._read_frame(frame)


class DM2BinaryDumpReader(DM2DumpReader):
    """:class:`DM2DumpReader` for a LAMMPS binary custom dump (``dump custom ... dump.bin``, the
    decks' default): the same timesteps (positions float32 of the dump's float64, velocities,
    ``ts.time`` in s, the additional columns float64), any frame at once (the frames are
    indexed by their headers, the numbers read where they are). Whole frames only: a frame cut
    short at the end of the file (a killed run) is left out. Use with
    ``format="DM2BIN", topology_format="DM2BIN"`` (or :func:`open_dump`)."""

    format = "DM2BIN"

    @property
    def _index(self):
        if not hasattr(self, "_frames_index"):
            self._frames_index = _binary_frames(self.filename)
            if not self._frames_index:
                raise ValueError(f"{self.filename}: no whole frame")
        return self._frames_index

    @property
    def n_atoms(self):
        return int(self._index[0].natoms)

    @property
    def n_frames(self):
        return len(self._index)

    def _reopen(self):
        self.close()
        self._file = open(self.filename, "rb")
        self.ts = self._Timestep(self.n_atoms, **self._ts_kwargs)
        self.ts.frame = -1
        if self._frame_dt is not None:
            self.ts.dt = self._frame_dt

    def _read_next_timestep(self):
        ts = self.ts
        ts.frame += 1
        if ts.frame >= len(self):
            raise EOFError
        info = self._index[ts.frame]
        if info.natoms != self.n_atoms:
            raise ValueError("Number of atoms in trajectory changed this is not supported in "
                             "MDAnalysis")
        if info.triclinic:
            raise ValueError(f"{self.filename}: a triclinic box; DM2BinaryDumpReader reads "
                             "orthogonal boxes only")
        bounds = np.array(info.bounds)
        return self._fill(ts, info.step, bounds[:, 0], bounds[:, 1], info.columns,
                          binary_table(self._file, info))

    def _read_frame(self, frame):
        self.ts.frame = frame - 1
        return self._read_next_timestep()


class DM2BinaryDumpParser(LammpsDumpParser):
    """The topology of a LAMMPS binary custom dump (``topology_format="DM2BIN"``): the first
    frame's ``id``, ``type``, ``mol`` and ``mass`` columns, given to MDAnalysis's LAMMPS dump
    parser as the text it reads (the same attributes as a text dump gives)."""

    format = "DM2BIN"

    def parse(self, **kwargs):
        frames = lammpsbin.frames(self.filename)
        info = next(frames, None)
        if info is None or not info.whole:
            raise ValueError(f"{self.filename}: no whole frame")
        with open(self.filename, "rb") as f:
            table = binary_table(f, info)
        col = {c: i for i, c in enumerate(info.columns)}
        keep = [c for c in ("id", "type", "mol", "mass") if c in col]
        text = io.StringIO()
        (lo, hi) = zip(*info.bounds)
        text.write(f"ITEM: TIMESTEP\n{info.step}\nITEM: NUMBER OF ATOMS\n{info.natoms}\n"
                   "ITEM: BOX BOUNDS pp pp pp\n"
                   + "".join(f"{a!r} {b!r}\n" for a, b in zip(lo, hi))
                   + "ITEM: ATOMS " + " ".join(keep) + "\n")
        sub = table[:, [col[c] for c in keep]]
        fmt = " ".join("%.17g" if c == "mass" else "%d" for c in keep)
        np.savetxt(text, sub, fmt=fmt)
        text.seek(0)
        return LammpsDumpParser(text).parse(**kwargs)


def dump_columns(path):
    """Column names of the first frame of a LAMMPS custom dump (binary, gzipped or text)."""
    if is_binary(path):
        frames = _binary_frames(path, 1)
        if not frames:
            raise ValueError(f"{path}: a binary dump without a whole frame")
        return list(frames[0].columns)
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as f:
        for _ in range(50):
            line = f.readline()
            if not line:
                break
            if line.startswith("ITEM: ATOMS"):
                return line.split()[2:]
    raise ValueError(f"{path} is not a LAMMPS custom dump (no 'ITEM: ATOMS' line)")


def first_step(path):
    """The time step of the first frame of a LAMMPS dump."""
    if is_binary(path):
        frames = _binary_frames(path, 1)
        if not frames:
            raise ValueError(f"{path} has no whole frame")
        return frames[0].step
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as f:
        for line in f:
            if line.startswith("ITEM: TIMESTEP"):
                return int(next(f))
    raise ValueError(f"{path} has no 'ITEM: TIMESTEP' line")


def data_file_masses(path):
    """Per-atom masses (kg) of a LAMMPS data file, as ``read_data`` sets them: {id: mass}.

    ``atom_style sphere`` (the Atoms section ``id type diameter density x y z``, as
    ``write_data`` marks it ``Atoms # sphere``): mass = density x (pi/6) diameter^3 (LAMMPS's
    rule in 2D too), or the density itself for a diameter 0; other styles: the type's mass of
    the Masses section (``atomic``/``charge``: type in column 2, the molecular styles in 3)."""
    masses, atoms, style, section = {}, {}, None, None
    with open(path) as f:
        for line in f:
            text = line.split("#")[0].strip()
            head = line.strip()
            if head and not head[0].isdigit() and not head[0] in "-+.":
                section = text.split()[0] if text else None
                if section == "Atoms" and "#" in line:
                    style = line.split("#", 1)[1].split()[0]
                continue
            if not text:
                continue
            w = text.split()
            if section == "Masses":
                masses[int(w[0])] = float(w[1])
            elif section == "Atoms":
                atoms[int(w[0])] = w
    if not atoms:
        raise ValueError(f"{path}: no Atoms section (not a LAMMPS data file?)")
    out = {}
    for i, w in atoms.items():
        if style in ("sphere", "bpm/sphere"):
            diameter, density = float(w[2]), float(w[3])
            out[i] = density * np.pi / 6.0 * diameter ** 3 if diameter > 0 else density
        else:
            k = 1 if style in (None, "atomic", "charge") else 2
            if int(w[k]) not in masses:
                raise ValueError(f"{path}: no mass of atom type {w[k]} (Masses section)")
            out[i] = masses[int(w[k])]
    return out


def element_masses(ids, present, params=None, data=None):
    """(masses (N,) kg or None, where they come from) for the elements ``ids`` of a dump with
    the columns ``present``: the dump's ``mass`` column (None here: the topology has read it),
    else the data file ``data``, else run.json's ``mass``, else copper's element mass of
    dm2tools.copper (copper.in's formula, with the run's rho0 and d when ``params`` is given;
    ``mass3`` in 3D)."""
    if "mass" in present:
        return None, "the dump's mass column"
    if data is not None:
        by_id = data_file_masses(data)
        missing = [int(i) for i in ids if int(i) not in by_id]
        if missing:
            raise ValueError(f"{data}: no atom(s) {missing[:5]} of the dump")
        return np.array([by_id[int(i)] for i in ids]), f"the data file {data}"
    if params is not None and params.raw.get("mass") is not None:
        return np.full(len(ids), params.mass), "run.json's mass"
    rho0, d = (params.rho0, params.d) if params is not None else (COPPER.rho0, COPPER.d)
    dim3 = params is not None and params.raw.get("dim") == 3
    mass = deck_variables(rho0=rho0, d=d)["mass3" if dim3 else "mass"]
    return np.full(len(ids), mass), (
        f"copper's element mass (dm2tools.copper: copper.in's {'mass3' if dim3 else 'mass'}"
        f" for rho0 = {rho0:g}, d = {d:g}{', 2D: kg per metre of depth' if not dim3 else ''}):"
        " the dump has no mass column")


def open_dump(path, dt=None, columns=EXTRA_COLUMNS, params=None, data=None):
    """An MDAnalysis Universe of a DM2 impact dump (:class:`DM2DumpReader`), in SI units.

    Positions absolute (m), velocities m/s, ``ts.time`` s (step x ``dt``; ``dt`` default the
    run.json next to the dump), ``trajectory.dt`` the frame interval (s). Masses (kg): the
    dump's ``mass`` column, else the LAMMPS data file ``data``, else ``params`` (run.json:
    ``mass``, else copper's element mass of dm2tools.copper; ``params`` default the run.json
    next to the dump, when it reads); ``universe.dm2_mass_source`` says which.
    """
    path = Path(path)
    present = dump_columns(path)
    missing = [c for c in REQUIRED_COLUMNS if c not in present]
    if missing:
        raise ValueError(f"{path} lacks the column(s) {' '.join(missing)} (has: "
                         f"{' '.join(present)}); the analyses need {' '.join(REQUIRED_COLUMNS)}")
    if params is None and (path.parent / RUN_JSON_NAME).is_file():
        try:
            params = RunParams.read(path.parent / RUN_JSON_NAME)
        except ValueError:
            params = None
    if dt is None and params is not None:
        dt = params.dt
    # every column asked for is read in the frames that have it: a resumed run may have
    # appended frames of more columns (radius) to those of an older deck
    later = [c for c in columns if c not in present]
    if later and columns is not EXTRA_COLUMNS:
        warnings.warn(f"{path}: the first frame has no column(s) {' '.join(later)}: they are "
                      "read in the frames that have them (ts.data has them there only)")
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Some of the additional columns")
        warnings.filterwarnings("ignore", message="Guessed all Masses")
        warnings.filterwarnings("ignore", message="No mass column found")
        fmt, topology = ("DM2BIN", "DM2BIN") if is_binary(path) else ("DM2DUMP", "LAMMPSDUMP")
        u = mda.Universe(str(path), format=fmt, topology_format=topology,
                         additional_columns=list(columns), convert_units=False, timestep=dt)
    masses, u.dm2_mass_source = element_masses(u.atoms.ids, present, params, data)
    if masses is not None:
        u.atoms.masses = masses
    return u


#: the extra columns the analyses read from every frame (the others are left in the file by
#: the fast reader, :class:`FrameStore`): grains, and the pressure of Eq. 1 (press, else
#: -(sxx + syy)/2) and -syy
ANALYSIS_COLUMNS = ("mol", "press", "sxx", "syy")

_TIMESTEP = b"ITEM: TIMESTEP"


#: what reading a damaged file raises: a gzip stream cut short (EOFError), corrupt deflate
#: data (zlib.error), a bad gzip header or CRC (gzip.BadGzipFile, an OSError)
READ_ERRORS = (EOFError, zlib.error, OSError)


class DamagedFile(ValueError):
    """A run file cannot be read to its end (truncated or corrupt); the message names it."""


def _read_error(path, err):
    what = ("the gzip stream ends before its end marker (a truncated file: the run was "
            "killed, or the copy cut short)" if isinstance(err, EOFError)
            else f"corrupt data ({type(err).__name__}: {err})")
    return f"{path}: {what}"


def _raw_blocks(path, size):
    """The decompressed bytes of a file in blocks; a read error raises :class:`DamagedFile`
    after the blocks read before it (small blocks: little is lost before the damage)."""
    opener = gzip.open if str(path).endswith(".gz") else open
    try:
        with opener(path, "rb") as f:
            while True:
                block = f.read(size)
                if not block:
                    return
                yield block
    except READ_ERRORS as err:
        if isinstance(err, FileNotFoundError):
            raise
        raise DamagedFile(_read_error(path, err)) from None


def _dump_chunks(path, size=1 << 16):
    """The dump's text frame by frame (bytes, each starting at ``ITEM: TIMESTEP``; the last
    one as far as the file goes). A read error raises :class:`DamagedFile` after the frames
    before it (whole: the next frame's header was read)."""
    buf = bytearray()
    searched = 0
    for block in _raw_blocks(path, size):
        buf += block
        while True:
            cut = buf.find(_TIMESTEP, max(1, searched - len(_TIMESTEP)))
            if cut < 0:
                searched = len(buf)
                break
            yield bytes(buf[:cut])
            del buf[:cut]
            searched = 1
    if buf:
        yield bytes(buf)


def _frame_header(path, frame):
    """(step, n, bounds (3, 2), column names, body bytes) of one frame's text; ValueError
    naming what is wrong when it is not a whole LAMMPS custom dump frame."""
    lines = frame.split(b"\n", 9)
    if (len(lines) < 10 or not lines[0].startswith(_TIMESTEP)
            or not lines[2].startswith(b"ITEM: NUMBER OF ATOMS")
            or not lines[4].startswith(b"ITEM: BOX BOUNDS")
            or not lines[8].startswith(b"ITEM: ATOMS")):
        raise ValueError(f"{path}: a frame (after {len(frame)} bytes of it) is not a whole "
                         f"LAMMPS custom dump frame (header {lines[:9]!r})")
    try:
        step, n = int(lines[1]), int(lines[3])
        bounds = np.array([[float(w) for w in lines[k].split()[:2]] for k in (5, 6, 7)])
    except ValueError:
        raise ValueError(f"{path}: a frame header is not a LAMMPS dump header "
                         f"({lines[:9]!r})") from None
    return step, n, bounds, lines[8].decode(errors="replace").split()[2:], lines[9]


def iter_dump_frames(path, n_frames=None):
    """Each frame of a LAMMPS custom dump as (step, bounds (3, 2) float64, column names,
    table (n, ncol) float64), in file order: one sequential pass, numpy's text parser.
    ``n_frames``: stop after that many (the whole frames before a damage, see
    :func:`scan_dump`)."""
    if n_frames is not None and n_frames <= 0:
        return
    if is_binary(path):
        frames = _binary_frames(path, n_frames)
        with open(path, "rb") as f:
            for info in frames:
                yield info.step, np.array(info.bounds), list(info.columns), binary_table(f, info)
        return
    k = 0
    for chunk in _dump_chunks(path):
        step, n, bounds, names, body = _frame_header(path, chunk)
        table = np.fromstring(body, dtype=np.float64, sep=" ")
        if table.size != n * len(names):
            raise ValueError(f"{path}: the frame of step {step} has {table.size} values, "
                             f"not {n} x {len(names)} (a truncated dump?)")
        yield step, bounds, names, table.reshape(n, len(names))
        k += 1
        if n_frames is not None and k >= n_frames:
            return


@dataclass
class DumpScan:
    """What :func:`scan_dump` found: ``steps`` and ``atoms`` (the number of elements) of the
    whole frames, in file order, up to ``damage`` (None, or what stopped the reading: a read
    error, a frame cut short, a frame of the wrong number of atom lines)."""

    path: Path
    steps: list
    atoms: list
    damage: str = None
    box_x: tuple = None          # (xlo, xhi) of the first frame


def scan_dump(path):
    """Read a dump's frame headers and count each frame's atom lines (the whole file is
    decompressed, nothing parsed but the headers); stops at the first damage."""
    path = Path(path)
    steps, atoms = [], []
    box_x = None
    if is_binary(path):
        return _scan_binary(path)
    try:
        chunks = _dump_chunks(path)
        for chunk in chunks:
            step, n, bounds, _, body = _frame_header(path, chunk)
            if box_x is None:
                box_x = (float(bounds[0, 0]), float(bounds[0, 1]))
            lines = body.count(b"\n") + (1 if body and not body.endswith(b"\n") else 0)
            if lines != n:
                try:
                    last = next(chunks, None) is None
                except DamagedFile:
                    last = False
                return DumpScan(path, steps, atoms,
                                f"{path}: the frame of step {step} has {lines} atom lines, "
                                f"not {n} (ITEM: NUMBER OF ATOMS)"
                                + (" (the file ends there: cut short)" if last else ""), box_x)
            steps.append(step)
            atoms.append(n)
    except ValueError as err:                      # DamagedFile, or a frame that is not one
        return DumpScan(path, steps, atoms, str(err), box_x)
    return DumpScan(path, steps, atoms, None, box_x)


def _scan_binary(path):
    """:func:`scan_dump` of a binary dump: its frame headers, and whether the last is whole."""
    steps, atoms, box_x, end = [], [], None, 0
    try:
        for info in lammpsbin.frames(path):
            end = info.end
            if box_x is None:
                box_x = tuple(float(b) for b in info.bounds[0])
            if not info.whole:
                return DumpScan(path, steps, atoms,
                                f"{path}: the frame of step {info.step} is cut short (the file "
                                "ends inside its numbers)", box_x)
            steps.append(info.step)
            atoms.append(info.natoms)
    except lammpsbin.BinaryDumpError as err:
        return DumpScan(path, steps, atoms, str(err), box_x)
    size = path.stat().st_size
    if end != size:
        return DumpScan(path, steps, atoms, f"{path}: {size - end} bytes after the last whole "
                        "frame are not a frame (a header cut short)", box_x)
    return DumpScan(path, steps, atoms, None, box_x)


class FrameStore:
    """All frames of a dump, read in one pass and kept in memory for the analyses and figures.

    The same numbers as :class:`DM2DumpReader` through :meth:`Frame.from_ts` (positions and
    velocities float32 as MDAnalysis stores them, positions kept relative to the box's lower
    corner, the analyses' numbers; elements in id order), for a fraction of the time: numpy parses each frame's text at
    once, the file is decompressed once, and any frame is at hand afterwards (no seek in the
    gzipped text). Only ``id x y vx vy`` and the extra ``columns`` present (default
    :data:`ANALYSIS_COLUMNS`) are kept (``mol`` of the first frame only, ``sxx`` only without
    ``press``): 16 bytes per element and frame plus 8 per column, 32 for the impact dumps
    (100 MB for the default 89 m/s run).

    ``len(store)``, ``store.steps``, ``store.ids``, ``store.frame(i, params)`` (a
    :class:`Frame`), ``store.reference(params)``. With ``lazy=True`` only the first frame is
    read (enough for the reference state) until :meth:`load` reads the others, calling
    ``on_frame(i)`` after each (so work on the frames can start while the file is read).
    ``n_frames``: read that many frames only (the whole frames before a damaged part, which
    :func:`check_run` found).
    """

    def __init__(self, path, columns=ANALYSIS_COLUMNS, lazy=False, n_frames=None):
        self.path = Path(path)
        self.columns = columns
        self._steps, self.origins, self.lengths = [], [], []
        self.pos, self.vel = [], []
        self.data = []
        self.ids = None
        # n_frames: the whole frames before a damage (a partial analysis, see check_run)
        self._frames = iter_dump_frames(self.path, n_frames)
        if not self._add(next(self._frames, None)):
            raise ValueError(f"{self.path} has no frame")
        if not lazy:
            self.load()

    @property
    def loaded(self):
        return self._frames is None

    @property
    def steps(self):
        return np.array(self._steps, dtype=np.int64)

    def load(self, on_frame=None):
        """Read the frames not read yet; ``on_frame(i)`` after each. Returns the store."""
        if self._frames is None:
            return self
        if on_frame is not None:
            on_frame(0)
        for item in self._frames:
            self._add(item)
            if on_frame is not None:
                on_frame(len(self._steps) - 1)
        self._frames = None
        return self

    def _add(self, item):
        if item is None:
            return False
        columns = self.columns
        step, bounds, names, table = item
        col = {c: i for i, c in enumerate(names)}
        missing = [c for c in REQUIRED_COLUMNS if c not in col]
        if missing:
            raise ValueError(f"{self.path} lacks the column(s) {' '.join(missing)} (has: "
                             f"{' '.join(names)}); the analyses need "
                             f"{' '.join(REQUIRED_COLUMNS)}")
        ids = table[:, col["id"]].astype(np.int64)
        order = np.argsort(ids)
        if self.ids is None:
            self.ids = ids[order]
        elif len(ids) != len(self.ids):
            raise ValueError(f"{self.path}: the number of elements changes at step {step}")
        lo = bounds[:, 0]
        # the analyses' positions (as MDAnalysis's LAMMPS reader stores them, and as
        # Frame.from_ts makes them from DM2DumpReader's absolute ones): float32 coordinates,
        # shifted to the box origin in float64 and stored as float32 again; float32
        # velocities; box lengths float32
        table = table[order]
        xyz = table[:, [col["x"], col["y"], col["z"]]].astype(np.float32)
        xyz -= lo[None, :]
        self.pos.append(xyz[:, :2].copy())
        self.vel.append(table[:, [col["vx"], col["vy"]]].astype(np.float32))
        keep = [c for c in columns if c in col]
        if "press" in keep and "sxx" in keep:
            keep.remove("sxx")                  # the pressure is there: sxx is not needed
        if self._steps and "mol" in keep:
            keep.remove("mol")                  # grains: from the first frame (the reference)
        self.data.append({c: table[:, col[c]].copy() for c in keep})
        self._steps.append(step)
        self.origins.append(lo)
        self.lengths.append(np.array(bounds[:, 1] - bounds[:, 0], dtype=np.float32))
        return True

    def __len__(self):
        return len(self._steps)

    def frame(self, i, params):
        """Frame ``i`` as :meth:`Frame.from_ts` makes it from MDAnalysis's timestep."""
        return Frame.build(int(self._steps[i]), self.origins[i], self.pos[i], self.vel[i],
                           self.lengths[i], dict(self.data[i]), params)

    def reference(self, params, **kwargs):
        """The :class:`Reference` of the first frame (as :func:`reference_state`)."""
        return Reference.from_frame(self.frame(0, params), params, self.ids, **kwargs)


@dataclass
class Frame:
    """The arrays of one dump frame for the analyses, float64, absolute coordinates.

    ``pos`` (N, 2) m, ``vel`` (N, 2) m/s in the lab frame; ``u`` (N, 2) the velocity relative to
    the specimen's initial motion (vy + v), the particle velocity of the paper; ``time`` in s
    after impact; ``data`` the extra dump columns present (``mol``, ``press``, ``links``, ...).
    """

    step: int
    time: float
    pos: np.ndarray
    vel: np.ndarray
    u: np.ndarray
    box: tuple
    data: dict

    @classmethod
    def build(cls, step, origin, positions, velocities, lengths, data, params):
        """The frame of dump step ``step`` from the reader's arrays: ``positions`` (N, >= 2)
        relative to the box's lower corner ``origin`` (3,), ``velocities`` (N, >= 2) in the
        lab frame and the box ``lengths`` (>= 2,), float32 as MDAnalysis stores them;
        ``data`` the extra columns."""
        pos = positions[:, :2].astype(np.float64) + origin[:2]
        vel = velocities[:, :2].astype(np.float64)
        u = vel.copy()
        u[:, 1] += params.v
        lengths = np.asarray(lengths[:2]).astype(np.float64)
        box = (origin[0], origin[0] + lengths[0], origin[1], origin[1] + lengths[1])
        return cls(step, step * params.dt - params.impact_time, pos, vel, u, box, data)

    @classmethod
    def from_ts(cls, ts, params, index=None):
        """The frame of an MDAnalysis timestep of :class:`DM2DumpReader` (``index``: of those
        atoms only), the same numbers as :meth:`FrameStore.frame`: the analyses' positions
        are float32 relative to the box's lower corner plus the corner (float64), as they have
        been since the reader was MDAnalysis's shifting one (their metrics are fixed:
        tests/python/test_metrics_unchanged.py)."""
        sel = slice(None) if index is None else index
        data = {k: np.asarray(v)[sel] for k, v in ts.data.items()
                if isinstance(v, np.ndarray) and v.shape[:1] == (ts.n_atoms,)}
        origin = ts.data.get("origin", np.zeros(3))
        relative = (ts.positions[sel].astype(np.float64) - origin).astype(np.float32)
        return cls.build(int(ts.data["step"]), origin, relative, ts.velocities[sel],
                         ts.dimensions, data, params)

    def column(self, name):
        """An extra column, or a KeyError saying that the dump does not have it."""
        if name not in self.data:
            raise KeyError(f"the dump has no '{name}' column")
        return self.data[name]

    def pressure(self):
        """-(sxx + syy)/2 per element (Pa): the ``press`` column, else from sxx and syy."""
        if "press" in self.data:
            return self.data["press"]
        return -0.5 * (self.column("sxx") + self.column("syy"))


@dataclass
class Reference:
    """What the analyses take from the first frame (the initial state).

    ``ids``, ``mol`` per element; ``pos0`` initial positions; ``specimen`` mask (elements that
    start above the wall or move with the specimen, i.e. not the frozen wall); ``surface``
    mask (elements that start at the free surface: within ``surface_depth`` of the top of
    their 1-element-wide column);
    ``x0``, ``width`` the periodic extent; ``y_impact`` the impact end (the plane between the
    wall and the specimen: the lowest initial element centre of the specimen minus d/2), from
    which all heights are measured; ``y_top`` the highest initial element centre.
    """

    ids: np.ndarray
    mol: np.ndarray
    pos0: np.ndarray
    specimen: np.ndarray
    surface: np.ndarray
    x0: float
    width: float
    y_impact: float
    y_top: float

    @property
    def length(self):
        """Initial length of the specimen from the impact end to its top element centres."""
        return self.y_top - self.y_impact

    def wrap_x(self, x):
        """x mapped into [0, width) relative to the box's left edge (:func:`wrap_periodic`)."""
        return wrap_periodic(x, self.x0, self.width)

    def index_of(self, ids):
        """Row indices of element ids (KeyError for unknown ones)."""
        ids = np.asarray(ids, dtype=np.int64)
        order = np.argsort(self.ids)
        k = np.searchsorted(self.ids, ids, sorter=order)
        k = np.clip(k, 0, len(self.ids) - 1)
        idx = order[k]
        if not np.all(self.ids[idx] == ids):
            bad = ids[self.ids[idx] != ids][:5]
            raise KeyError(f"element id(s) {bad.tolist()} are not in the dump")
        return idx

    @classmethod
    def from_frame(cls, frame, params, ids, surface_depth=None, column=None):
        pos = frame.pos
        mol = np.asarray(frame.data.get("mol", np.ones(len(pos))), dtype=np.int64)
        # the wall is what starts at or below y_wall (its top row is at y_wall in the impact
        # decks: a quarter element of tolerance for the float32 positions) and is at rest;
        # what moves with the specimen (vy < -v/2) is the specimen wherever it starts
        y_wall = params.y_wall
        specimen = (pos[:, 1] > y_wall + 0.25 * params.d) | (frame.vel[:, 1] < -0.5 * params.v)
        if not specimen.any():
            raise ValueError(f"no element starts above y_wall = {y_wall:g} m")
        y_impact = pos[specimen, 1].min() - 0.5 * params.d
        x0, x1 = frame.box[0], frame.box[1]
        width = params.width
        y_top = pos[specimen, 1].max()
        column = column or params.d
        surface_depth = params.d if surface_depth is None else surface_depth
        surface = surface_mask(pos, specimen, x0, width, column, surface_depth)
        return cls(np.asarray(ids), mol, pos.copy(), specimen, surface, x0, width, y_impact,
                   y_top)


def surface_mask(pos, specimen, x0, width, column, depth):
    """Elements within ``depth`` of the top of their column (columns ``column`` wide)."""
    ncol = max(1, int(round(width / column)))
    ci = (np.floor(wrap_periodic(pos[:, 0], x0, width) / width * ncol).astype(np.int64)) % ncol
    top = np.full(ncol, -np.inf)
    np.maximum.at(top, ci[specimen], pos[specimen, 1])
    return specimen & (pos[:, 1] >= top[ci] - depth)


# --------------------------------------------------------------------------------------------
# fs_grains.txt and breaks.dump


@dataclass
class GrainHistories:
    """Per-grain time series from a LAMMPS chunk-average file.

    ``steps`` (T,), ``grains`` (G,) grain (molecule) ids, ``values`` (T, G) the averaged
    quantity (NaN where a grain had no element at that step), ``counts`` (T, G).
    """

    steps: np.ndarray
    grains: np.ndarray
    values: np.ndarray
    counts: np.ndarray
    column: str


def _fs_blocks(path):
    """(column names, [(step, rows (n, ncol))], damage): the whole blocks of a chunk file,
    up to the first that is cut short or not numbers (``damage`` says which, else None)."""
    names = None
    blocks = []
    with open(path, errors="replace") as f:
        lines = iter(f)
        for line in lines:
            if line.startswith("#"):
                words = line[1:].split()
                if words and words[0].lower() in ("chunk", "row"):
                    names = words
                continue
            head = line.split()
            if not head:
                continue
            try:
                step, nrows = int(float(head[0])), int(float(head[1]))
                rows = [next(lines).split() for _ in range(nrows)]
                table = np.array(rows, dtype=np.float64).reshape(nrows, -1)
            except (ValueError, IndexError, StopIteration):
                last = f"step {blocks[-1][0]}" if blocks else "none"
                return names, blocks, (f"{path}: a block is cut short or not numbers after "
                                       f"the last whole one ({last})")
            blocks.append((step, table))
    return names, blocks, None


def read_fs_grains(path):
    """Read ``fs_grains.txt``: per free-surface grain mean y-velocity vs time.

    Format of ``fix ave/chunk`` (and of ``fix ave/time`` in vector mode): ``#`` comment lines,
    the last naming the columns (e.g. ``# Chunk OrigID Ncount vy``), then one block per output
    step: a line ``step nrows [total]`` followed by ``nrows`` rows. The grain id is the
    ``OrigID``/``id`` column when there is one (``compress yes``), else the chunk number; the
    value is the column whose name contains ``vy``, else the last one; rows with a zero
    ``Ncount`` are empty chunks (NaN).
    """
    path = Path(path)
    if not path.is_file():
        raise MissingRunFile(f"{path} is missing: it holds the free-surface grain velocities "
                             "(fix ave/chunk); without it the dump is used instead")
    names, blocks, _ = _fs_blocks(path)
    if not blocks:
        raise ValueError(f"{path} has no data block")
    ncols = blocks[0][1].shape[1]
    names = names if names and len(names) == ncols else [f"c{i}" for i in range(ncols)]
    lower = [n.lower() for n in names]
    id_col = next((i for i, n in enumerate(lower) if n in ("origid", "id")), 0)
    cnt_col = next((i for i, n in enumerate(lower) if n == "ncount"), None)
    val_col = next((i for i, n in enumerate(lower) if "vy" in n), ncols - 1)
    grains = np.unique(np.concatenate([b[:, id_col] for _, b in blocks])).astype(np.int64)
    values = np.full((len(blocks), len(grains)), np.nan)
    counts = np.zeros((len(blocks), len(grains)))
    for t, (_, b) in enumerate(blocks):
        k = np.searchsorted(grains, b[:, id_col].astype(np.int64))
        c = b[:, cnt_col] if cnt_col is not None else np.ones(len(b))
        counts[t, k] = c
        values[t, k] = np.where(c > 0, b[:, val_col], np.nan)
    keep = counts.max(axis=0) > 0
    steps = np.array([s for s, _ in blocks], dtype=np.int64)
    return GrainHistories(steps, grains[keep], values[:, keep], counts[:, keep], names[val_col])


BREAK_COLUMNS = ("time", "id1", "id2", "x", "y", "z", "gb", "kind")


def _break_blocks(path):
    """(header, rows, row steps, block steps, damage) of a ``dump local`` file: its whole
    blocks, up to the first cut short or garbled (``damage`` says where, else None)."""
    opener = gzip.open if Path(path).suffix == ".gz" else open
    rows, steps, blocks = [], [], []
    header = None
    try:
        with opener(path, "rt", errors="replace") as f:
            lines = iter(f)
            step, n = None, None
            for line in lines:
                if line.startswith("ITEM: TIMESTEP"):
                    step = int(next(lines))
                elif line.startswith("ITEM: NUMBER OF ENTRIES"):
                    n = int(next(lines))
                elif line.startswith("ITEM: ENTRIES"):
                    names = line.split()[2:]
                    block = [next(lines).split() for _ in range(n)]
                    if any(len(b) != len(names) for b in block):
                        raise ValueError("a row of the wrong length")
                    header = names
                    rows.extend(block)
                    steps.extend([step] * n)
                    blocks.append(step)
    except (ValueError, TypeError, StopIteration) + READ_ERRORS as err:
        if isinstance(err, FileNotFoundError):
            raise
        last = f"step {blocks[-1]}" if blocks else "none"
        return header, rows, steps, blocks, (f"{path}: a block is cut short or garbled after "
                                             f"the last whole one ({last})")
    return header, rows, steps, blocks, None


def read_breaks(path):
    """Read ``breaks.dump`` (``dump local`` of ``compute dm2/break/local``).

    Returns a dict of 1-D arrays ``time id1 id2 x y z gb kind step`` (one entry per broken link;
    ``gb`` 1 = grain-boundary link, ``kind`` 1 = tension, 2 = shear). The columns are taken by
    name when the ``ITEM: ENTRIES`` line uses these names, else by position in this order.
    """
    path = Path(path)
    if not path.is_file():
        raise MissingRunFile(f"{path} is missing: it holds the broken links (dump local of "
                             "compute dm2/break/local), needed for R11-R12")
    opener = gzip.open if path.suffix == ".gz" else open
    header, rows, steps, _, _ = _break_blocks(path)
    if header is None:
        raise ValueError(f"{path} is not a LAMMPS dump local file (no 'ITEM: ENTRIES' line)")
    arr = np.array(rows, dtype=np.float64).reshape(len(rows), len(header))
    if all(c in header for c in BREAK_COLUMNS):
        cols = [header.index(c) for c in BREAK_COLUMNS]
    elif len(header) >= len(BREAK_COLUMNS):
        cols = list(range(len(BREAK_COLUMNS)))
    else:
        raise ValueError(f"{path}: expected the columns {' '.join(BREAK_COLUMNS)}, "
                         f"found {' '.join(header)}")
    out = {name: arr[:, c] for name, c in zip(BREAK_COLUMNS, cols)}
    for name in ("id1", "id2", "gb", "kind"):
        out[name] = out[name].astype(np.int64)
    out["step"] = np.array(steps, dtype=np.int64)
    return out


# --------------------------------------------------------------------------------------------
# a run directory


class RunDir:
    """One impact run directory: parameters, dump Universe, reference state, optional files."""

    def __init__(self, path, n_frames=None):
        self.path = Path(path)
        #: read only the first n_frames frames of the dump (None: all); a partial analysis
        #: sets it to the whole frames before a damage (see :func:`check_run`)
        self.n_frames = n_frames
        if not self.path.is_dir():
            raise MissingRunFile(f"{self.path} is not a directory (expected a run directory "
                                 "such as out/impact_89 with run.json and dump.bin)")
        self.params = RunParams.read(self.path / RUN_JSON_NAME)
        if self.params.t_impact is None:
            dump = next((self.path / n for n in DUMP_NAMES if (self.path / n).is_file()), None)
            if dump is not None:
                self.params.t_impact = first_step(dump) * self.params.dt

    @property
    def name(self):
        return self.path.name

    @property
    def dump_path(self):
        for name in DUMP_NAMES:
            if (self.path / name).is_file():
                return self.path / name
        raise MissingRunFile(f"{self.path} has no dump ({', '.join(DUMP_NAMES[:-1])} or "
                             f"{DUMP_NAMES[-1]}): the per-element dump (every 0.5 ns) that the "
                             "front, stress, vortex, distribution and ejecta analyses read")

    @cached_property
    def universe(self):
        """The dump as an MDAnalysis Universe (:func:`open_dump`): absolute positions (m),
        ``ts.time`` in s (step x run.json's dt), masses in kg (``dm2_mass_source``)."""
        return open_dump(self.dump_path, dt=self.params.dt, params=self.params)

    @cached_property
    def frames(self):
        """All frames of the dump in memory (:class:`FrameStore`, read once on first use);
        what :func:`dm2tools.pipeline.analyze_run` and the figures use. (The pipeline opens it
        with :meth:`open_frames` and reads the rest while the vortex search starts.)"""
        return FrameStore(self.dump_path, n_frames=self.n_frames)

    def open_frames(self):
        """:attr:`frames` with only its first frame read (``FrameStore(lazy=True)``): call its
        ``load()`` before using more."""
        if not self.has_frames:
            self.__dict__["frames"] = FrameStore(self.dump_path, lazy=True,
                                                 n_frames=self.n_frames)
        return self.frames

    @property
    def has_frames(self):
        """The dump has been read into :attr:`frames`."""
        return "frames" in self.__dict__

    @cached_property
    def reference(self):
        if self.has_frames:
            return self.frames.reference(self.params)
        return reference_state(self.universe, self.params)

    @property
    def has_fs_grains(self):
        return (self.path / FS_GRAINS_NAME).is_file()

    @property
    def has_breaks(self):
        return (self.path / BREAKS_NAME).is_file()

    def fs_grains(self):
        return read_fs_grains(self.path / FS_GRAINS_NAME)

    def breaks(self):
        return read_breaks(self.path / BREAKS_NAME)

    def frame(self, index):
        """The :class:`Frame` of dump frame ``index`` (from :attr:`frames` once the dump has
        been read into memory: then ``data`` holds :data:`ANALYSIS_COLUMNS` only)."""
        if self.has_frames:
            return self.frames.frame(index, self.params)
        ts = self.universe.trajectory[index]
        return Frame.from_ts(ts, self.params)

    def frame_at(self, time):
        """Index of the dump frame nearest to ``time`` (s after impact)."""
        steps = self.frames.steps if self.has_frames else frame_steps(self.universe)
        times = steps * self.params.dt - self.params.impact_time
        return int(np.argmin(np.abs(times - time)))


#: the frame steps of each open dump reader (:func:`frame_steps`), forgotten with the reader
_READER_STEPS = weakref.WeakKeyDictionary()


def frame_steps(universe):
    """Time steps of all frames of a dump Universe, from the frame headers (read once per
    reader)."""
    traj = universe.trajectory
    cache = _READER_STEPS.get(traj)
    if cache is None:
        opener = gzip.open if str(traj.filename).endswith(".gz") else open
        steps = []
        with opener(traj.filename, "rt") as f:
            lines = iter(f)
            for line in lines:
                if line.startswith("ITEM: TIMESTEP"):
                    steps.append(int(next(lines)))
        cache = np.array(steps[: traj.n_frames], dtype=np.int64)
        _READER_STEPS[traj] = cache
    return cache


def reference_state(universe, params, **kwargs):
    """The :class:`Reference` of a dump Universe (its first frame), restoring the current one."""
    traj = universe.trajectory
    current = traj.ts.frame
    frame = Frame.from_ts(traj[0], params)
    ref = Reference.from_frame(frame, params, universe.atoms.ids, **kwargs)
    traj[current]
    return ref


# --------------------------------------------------------------------------------------------
# the run-folder check

COMPLETE_NAME = "complete.json"
ENERGY_NAME = "energy.txt"


@dataclass(frozen=True)
class Problem:
    """One thing wrong with a run folder: the ``file`` it is in and what is wrong (``text``).

    ``partial``: of the incomplete kind (the run stopped early, or a file is cut short or
    damaged from some point on): ``--partial`` analyses what comes before it. Other problems
    (run.json, frames inconsistent with it, a dump of another run) always refuse.
    """

    file: str
    text: str
    partial: bool = False

    def __str__(self):
        return f"{self.file}: {self.text}"


@dataclass
class RunCheck:
    """What :func:`inspect_run` found: ``problems`` (a list of :class:`Problem`), ``params``
    (:class:`RunParams`, None when run.json is unusable), ``n_frames`` the whole frames of the
    dump that a partial analysis reads (None: all)."""

    path: Path
    problems: list
    params: RunParams = None
    n_frames: int = None

    @property
    def ok(self):
        return not self.problems

    @property
    def partial_ok(self):
        """Every problem is of the incomplete kind (``--partial`` may go on)."""
        return all(p.partial for p in self.problems)

    def message(self, partial=False):
        """The refusal: the folder and one line per problem."""
        lines = [f"{self.path} is not a whole, consistent run folder; nothing written:"]
        lines += [f"  - {p}" + ("" if p.partial else "  [--partial cannot go past this]")
                  for p in self.problems]
        if not partial and self.partial_ok:
            lines.append("  (--partial analyses what there is and marks the report "
                         "'PARTIAL RUN:')")
        return "\n".join(lines)


class RunRefused(ValueError):
    """A run folder failed :func:`check_run`; the message lists the problems."""


def last_multiple(n, every):
    """The last multiple of ``every`` <= n (the last output step of a run of n steps)."""
    return (n // every) * every


def _check_steps(problems, file, steps, every, n_steps, what, damaged):
    """Frames/blocks ``steps`` (whole ones, in file order) against 0, every, 2 every, ...,
    last_multiple(n_steps, every). ``damaged``: the file stops early for a damage (reported
    already); Returns nothing, appends to ``problems``."""
    file = str(file)
    if not steps:
        if not damaged:
            problems.append(Problem(file, f"no {what}"))
        return
    if steps[0] != 0:
        problems.append(Problem(file, f"the first {what[:-1]} is at step {steps[0]}, not 0 "
                                      "(the decks write one at step 0)"))
    diffs = np.diff(np.asarray(steps, dtype=np.int64))
    bad = np.nonzero(diffs != every)[0]
    if len(bad):
        if diffs[0] > 0 and np.all(diffs == diffs[0]):
            problems.append(Problem(file, f"{what} are {diffs[0]} steps apart but run.json says "
                                          f"every {every} steps: the file and run.json are not "
                                          "of the same run"))
        else:
            back = [k for k in bad if diffs[k] <= 0]
            gaps = [k for k in bad if diffs[k] > 0 and diffs[k] % every == 0]
            other = [k for k in bad if diffs[k] > 0 and diffs[k] % every != 0]
            for k in back[:3]:
                problems.append(Problem(file, f"step {steps[k + 1]} follows step {steps[k]}: "
                                              f"duplicate or out-of-order {what}"))
            for k in gaps[:3]:
                problems.append(Problem(file, f"{what} missing between steps {steps[k]} and "
                                              f"{steps[k + 1]} (every {every} steps expected)"))
            for k in other[:3]:
                problems.append(Problem(file, f"steps {steps[k]} -> {steps[k + 1]}: not "
                                              f"{every} steps apart as run.json says"))
            more = len(bad) - sum(min(3, len(x)) for x in (back, gaps, other))
            if more > 0:
                problems.append(Problem(file, f"and {more} more irregular {what[:-1]} steps"))
    if n_steps is None:
        return
    end = last_multiple(n_steps, every)
    if steps[-1] > end:
        problems.append(Problem(file, f"the last {what[:-1]} is at step {steps[-1]}, beyond the "
                                      f"run's end (run.json n_steps = {n_steps}): the file and "
                                      "run.json are not of the same run"))
    elif steps[-1] < end:
        problems.append(Problem(file, f"ends at step {steps[-1]}, before the run's last "
                                      f"{what[:-1]} at step {end} (n_steps = {n_steps})",
                                partial=True))


def _text_steps(path):
    """First-column steps of a text table (``#`` comments skipped); (steps, damage)."""
    steps = []
    with open(path, errors="replace") as f:
        for k, line in enumerate(f, start=1):
            if line.startswith("#") or not line.strip():
                continue
            try:
                steps.append(int(float(line.split()[0])))
            except ValueError:
                return steps, f"{path}: line {k} is not a row of numbers"
    return steps, None


def inspect_run(path, analyses=None):
    """Check a run folder for the analyses ``analyses``: a :class:`RunCheck`.

    The checks: ``complete.json`` (the run reached its end: written last by the deck) with
    ``last_step`` = run.json's ``n_steps``; ``run.json`` valid with every key of
    :data:`REQUIRED_KEYS` (and ``fs_every`` when fs_grains.txt is analysed); the dump readable
    to its end, every frame with its number of atom lines, frames at 0, dump_every,
    2 dump_every, ... up to the last multiple of dump_every <= n_steps, no duplicate or missing
    frame, one number of elements, the box as wide as run.json's ``width``; ``breaks.dump`` (needed by the ejecta analysis),
    ``fs_grains.txt`` and ``energy.txt`` (when there) readable and reaching the run's end.
    """
    path = Path(path)
    problems = []
    if not path.is_dir():
        problems.append(Problem(str(path), "not a directory (expected a run folder with "
                                           "run.json, dump.bin, complete.json)"))
        return RunCheck(path, problems)
    def runs(name):
        return not analyses or name in analyses
    rj = path / RUN_JSON_NAME
    params = None
    data = None
    if not rj.is_file():
        problems.append(Problem(str(rj), "missing: every run folder needs its run.json "
                                         "(v, dt, dump_every, n_steps, width, y_wall, ...)"))
    else:
        try:
            data = json.loads(rj.read_text(errors="replace"))
        except json.JSONDecodeError as err:
            problems.append(Problem(str(rj), f"not valid JSON ({err})"))
        if data is not None and not isinstance(data, dict):
            problems.append(Problem(str(rj), "not a JSON object"))
            data = None
    if data is not None:
        need = list(REQUIRED_KEYS)
        if runs("freesurface") and (path / FS_GRAINS_NAME).is_file():
            need += list(FS_KEYS)
        missing = RunParams.missing_keys(data, need)
        if missing:
            problems.append(Problem(str(rj), f"lacks the key(s) {', '.join(missing)} (no "
                                             "defaults: each changes the numbers of the "
                                             "analysis)"))
        else:
            try:
                params = RunParams.from_dict(data, source=str(rj))
            except ValueError as err:
                problems.append(Problem(str(rj), str(err).replace(f"{rj} ", "", 1)))
        for key in ("dump_every", "fs_every", "n_steps"):
            value = getattr(params, key) if params is not None else None
            if value is not None and (value < 0 or (value == 0 and key != "n_steps")):
                problems.append(Problem(str(rj), f"'{key}' is {value}, not a positive number "
                                                 "of steps"))
                params = None
    n_steps = params.n_steps if params is not None else None
    # complete.json: the run reached its end
    cj = path / COMPLETE_NAME
    if not cj.is_file():
        problems.append(Problem(str(cj), "missing: the run did not reach its end (killed, "
                                         "failed, still running, or written before the "
                                         "marker existed)", partial=True))
    else:
        try:
            done = json.loads(cj.read_text(errors="replace"))
            last = done.get("last_step") if isinstance(done, dict) else None
        except json.JSONDecodeError as err:
            done, last = None, None
            problems.append(Problem(str(cj), f"not valid JSON ({err})", partial=True))
        if done is not None:
            if not isinstance(done, dict) or done.get("complete") is not True:
                problems.append(Problem(str(cj), "does not say \"complete\": true",
                                        partial=True))
            elif not isinstance(last, int):
                problems.append(Problem(str(cj), "has no integer last_step", partial=True))
            elif n_steps is not None and last != n_steps:
                problems.append(Problem(str(cj), f"last_step {last} is not run.json's n_steps "
                                                 f"{n_steps}", partial=(last < n_steps)))
    # the dump
    dump = next((path / n for n in DUMP_NAMES if (path / n).is_file()), None)
    n_frames = None
    if dump is None:
        problems.append(Problem(str(path / DUMP_NAMES[0]), "missing (nor "
                                f"{' or '.join(DUMP_NAMES[1:])}): the per-element dump every "
                                "analysis reads"))
    else:
        scan = scan_dump(dump)
        if scan.damage:
            problems.append(Problem(str(dump), scan.damage.replace(f"{dump}: ", "", 1)
                                    + f"; {len(scan.steps)} whole frames before it",
                                    partial=bool(scan.steps)))
            n_frames = len(scan.steps)
        if scan.atoms and len(set(scan.atoms)) > 1:
            k = next(i for i, n in enumerate(scan.atoms) if n != scan.atoms[0])
            problems.append(Problem(str(dump), f"the number of elements changes from "
                                               f"{scan.atoms[0]} to {scan.atoms[k]} at step "
                                               f"{scan.steps[k]}"))
        if params is not None:
            _check_steps(problems, dump, scan.steps, params.dump_every, n_steps, "frames",
                         bool(scan.damage))
            if scan.box_x is not None:
                lx = scan.box_x[1] - scan.box_x[0]
                if abs(lx - params.width) > 1e-6 * params.width:
                    problems.append(Problem(str(dump), f"the box is {lx:.9g} m wide but "
                                                       f"run.json width is {params.width:.9g} "
                                                       "m: the dump and run.json are not of "
                                                       "the same run"))
    # the other outputs
    if params is not None:
        br = path / BREAKS_NAME
        if runs("ejecta") or br.is_file():
            if not br.is_file():
                problems.append(Problem(str(br), "missing: the broken links (dump local of "
                                                 "compute dm2/break/local) that the ejecta "
                                                 "analysis and R11-R12 need"))
            else:
                _, _, _, bsteps, damage = _break_blocks(br)
                if damage:
                    problems.append(Problem(str(br), damage.replace(f"{br}: ", "", 1),
                                            partial=True))
                _check_steps(problems, br, bsteps, params.dump_every, n_steps, "blocks",
                             bool(damage))
        fs = path / FS_GRAINS_NAME
        if runs("freesurface") and fs.is_file() and params.fs_every:
            _, blocks, damage = _fs_blocks(fs)
            if damage:
                problems.append(Problem(str(fs), damage.replace(f"{fs}: ", "", 1),
                                        partial=True))
            _check_steps(problems, fs, [b[0] for b in blocks], params.fs_every, n_steps,
                         "blocks", bool(damage))
        en = path / ENERGY_NAME
        if en.is_file():
            esteps, damage = _text_steps(en)
            if damage:
                problems.append(Problem(str(en), damage.replace(f"{en}: ", "", 1),
                                        partial=True))
            _check_steps(problems, en, esteps, params.dump_every, n_steps, "rows",
                         bool(damage))
    return RunCheck(path, problems, params, n_frames)


def check_run(path, analyses=None):
    """The problems of a run folder (a list of :class:`Problem`, empty when it is whole and
    consistent), for the analyses ``analyses``; see :func:`inspect_run`."""
    return inspect_run(path, analyses).problems
