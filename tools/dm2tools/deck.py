"""dm2tools.deck: what the decks cannot check in LAMMPS' own input language, and the hold of
a run folder.

The decks (inputs/impact.in, build_polycrystal.in, build_polycrystal_3d.in) call it through
LAMMPS' ``shell`` command, on rank 0; standard library only, so that it runs from ``inputs/``
with any ``python3`` as well as with the project's venv (where dm2tools is installed):

    env PYTHONPATH=../tools python3 -m dm2tools.deck check DECK TMP PID
    env PYTHONPATH=../tools python3 -m dm2tools.deck same DECK TMP PREFIX
    env PYTHONPATH=../tools python3 -m dm2tools.deck hold DECK TMP LOCK PID
    env PYTHONPATH=../tools python3 -m dm2tools.deck release LOCK PID
    (or python3 ../tools/dm2tools/deck.py ... from inputs/)

- ``check``: every numeric variable of the deck (:data:`NUMBERS`) is a number LAMMPS can read
  (its ``if`` has no test for that: a text stops it with "If command boolean can only operate
  on numbers", 1e400 or 1e-400 with an uncaught std::stod exception); the copper parameter
  file is found: ``-var copper PATH`` (relative to the current folder) or, by default,
  ``copper.in`` beside the deck. Its answer defines ``copper_in``, the file's path, for the
  deck's ``include ${copper_in}``.
- ``same``: a resumed build's variables (the ``bld_ck_NAME`` its checkpoint PREFIX.ckpt.vars
  recorded) are those it is given (``NAME``); else the refusal lists each that differs.
- ``hold``: the process PID (the deck's lmp, rank 0) holds the run folder or specimen whose
  hold file is LOCK (impact.in: ``OUT/.lock``; the builders: ``PREFIX.lock``), making LOCK's
  folder if missing. A second start is refused, naming the holder (pid, host, since when); a
  hold whose process has ended (its pid gone, or taken by a process started at another time:
  field 22 of /proc/PID/stat) is cleared, and the answer says so; a hold of another host cannot
  be checked: refused, saying how to clear it. The holding process itself is not refused (a
  deck included by another, in the same lmp).
- ``release``: LOCK is removed if PID holds it (the deck's normal end; a deck stopped by an
  error leaves its hold, which the next start finds stale and clears).

The deck and this module talk through files of the deck's process, TMP = /tmp/dm2deck.PID: the
deck writes TMP.vars (``info variables out overwrite TMP.vars``: every variable, its style and
its value), this module reads and removes it and writes TMP.in, LAMMPS commands the deck then
includes: ``shell rm TMP.in`` first (nothing is left behind), then ``print`` lines (an ERROR
in the decks' style, ``ERROR: DECK: message``, or a note) and ``quit 1`` if the deck must stop.
"""

import errno
import json
import math
import os
import re
import socket
import sys
import time

# ------------------------------------------------------------------------------------------
# the numeric variables of each deck, with an example of the expected form (the default)

#: copper.in's variables that a ``-var`` may set (every deck includes copper.in)
COPPER = {"d": "1.0e-6", "rho0": "8930.0", "m_exp": "1", "n_exp": "2", "alpha": "54.23e-3",
          "c0": "3940.0", "s_hug": "1.489", "v": "89.0", "cv": "385.0", "lambda": "401.0",
          "T0": "300.0", "tmelt": "1358.0"}

BUILD_POLYCRYSTAL = {
    "seed": "12345", "width": "96e-6", "length": "144e-6", "dgrain": "12e-6", "spread": "0.15",
    "target": "0.95", "tol": "0.005", "springback": "0.03", "cycles_max": "3",
    "gb_alpha": "-1", "gb_rmax": "-1", "gap": "0.2e-6", "rate": "1.0e6", "v_unload": "30.0",
    "t_hold": "20e-9", "t_relax": "250e-9", "tau_drag": "5.0e-9", "tau_p": "5.0e-9",
    "dt": "1.0e-11", "thermo_n": "2000", "p_face": "5.0e6", "rs_anneal": "1.00003e-6",
    "relink": "1.0099e-6", "t_polish": "100e-9", "t_settle": "10e-9"}

BUILD_POLYCRYSTAL_3D = {
    "seed": "12345", "width": "18e-6", "depth": "-1", "length": "30e-6", "dgrain": "6e-6",
    "spread": "0.15", "target": "0.86", "tol": "0.01", "springback": "0.11", "cycles_max": "3",
    "gb_alpha": "-1", "gb_rmax": "-1", "rmax_build": "-1", "gap": "0.2e-6",
    "phi_place": "0.58", "rate": "3.0e6", "v_unload": "30.0", "t_hold": "20e-9",
    "t_relax": "50e-9", "tau_drag": "5.0e-9", "tau_p": "5.0e-9", "dt": "1.0e-11",
    "thermo_n": "2000"}

IMPACT = {
    "v": "89.0", "dim": "2", "seed": "12345", "dt": "1.0e-11", "tend": "0", "dump_ns": "0.5",
    "wall_pitch": "0.125", "gzip": "1", "shear": "0", "friction": "0", "yield": "0",
    "tdamp": "0", "heat": "1", "kt_v": "5.0e10", "gammay_v": "0.002", "gammares_v": "0.01",
    "mu_v": "0.3", "rs_v": "1.008e-6", "gb_alpha": "-1", "gb_rmax": "-1",
    "checkpoint_ns": "-1", "halt_at": "0"}

#: {deck: {numeric variable: example}}: impact.in passes its -var values on to the builder it
#: runs when the specimen is missing, so it checks the builders' variables too
NUMBERS = {
    "build_polycrystal.in": {**COPPER, **BUILD_POLYCRYSTAL},
    "build_polycrystal_3d.in": {**COPPER, **BUILD_POLYCRYSTAL_3D},
    "impact.in": {**COPPER, **BUILD_POLYCRYSTAL_3D, **BUILD_POLYCRYSTAL, **IMPACT},
}

#: how each deck gives the value in a message: "(got X)" or ", got X"
GOT = {"impact.in": ", got {}"}
GOT_DEFAULT = " (got {})"

#: how a deck's messages of the hold name what it holds: (what, the rule, the -var of another)
HELD = {"impact.in": ("the run folder", "one deck at a time per run folder", "-var out")}
HELD_DEFAULT = ("the specimen", "one build at a time per specimen", "-var prefix")

#: a number as LAMMPS' formulas and its if command read it (no + sign, no inf, nan or hex;
#: ASCII digits only)
NUMBER = re.compile(r"-?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?\Z")


def number_problem(text):
    """None if ``text`` is a number LAMMPS reads, else "form" (not a number) or "range" (a
    number outside a double's range: std::stod throws for it, an overflow or an underflow)."""
    if not NUMBER.match(text):
        return "form"
    x = float(text)
    if math.isinf(x):
        return "range"
    mantissa = re.split("[eE]", text)[0]
    if x == 0.0 and any(c in "123456789" for c in mantissa):
        return "range"
    if x != 0.0 and abs(x) < sys.float_info.min:
        return "range"
    return None


def number_message(deck, name, value, example):
    """The refusal of a variable that is not a number, in the deck's style."""
    problem = number_problem(value)
    if problem is None:
        return None
    if problem == "form":
        text = (f"{name} must be a number: digits with an optional minus sign, decimal point "
                f"and exponent, such as {example}")
    else:
        text = (f"{name} must be a number within the range of a double (0, or 2.2e-308 to "
                f"1.8e308 in magnitude), such as {example}")
    return f"{deck}: {text}" + GOT.get(deck, GOT_DEFAULT).format(value)


# ------------------------------------------------------------------------------------------
# the deck's variables (info variables) and the answer (TMP.in)

INFO_LINE = re.compile(r"^Variable\[\s*\d+\]: (\S+?),\s+style = (\S+?),\s+def =(.*)$")


def read_variables(path):
    """{name: (style, value)} of an ``info variables`` output (the value as LAMMPS holds it:
    an index variable of several values gives them all, separated by spaces)."""
    out = {}
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            m = INFO_LINE.match(line.rstrip("\n"))
            if m:
                out[m.group(1)] = (m.group(2), m.group(3).strip())
    return out


def lammps_text(text):
    """``text`` for a LAMMPS print in triple quotes, which substitutes variables ($) and stops
    at an unmatched quote: those characters (of a value) shown as others."""
    return text.replace("'", "`").replace('"', "`").replace("$", "(dollar)")


class Answer:
    """The LAMMPS commands of TMP.in: messages, variables, and quit 1 if the deck must stop."""

    def __init__(self, tmp):
        self.tmp = tmp
        self.lines = [f"shell rm {tmp}.in"]
        self.stop = False

    def error(self, message):
        self.lines.append(f'print """ERROR: {lammps_text(message)}"""')
        self.stop = True

    def note(self, message):
        self.lines.append(f'print """{lammps_text(message)}"""')

    def variable(self, name, value):
        self.lines.append(f'variable {name} string "{value}"')

    def write(self):
        lines = self.lines + (["quit 1"] if self.stop else [])
        with open(f"{self.tmp}.in", "w", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n")


def take_variables(tmp):
    """The variables of TMP.vars, which is removed."""
    path = f"{tmp}.vars"
    try:
        return read_variables(path)
    finally:
        try:
            os.unlink(path)
        except OSError:
            pass


# ------------------------------------------------------------------------------------------
# check: the numbers, copper.in

def deck_path(deck, pid):
    """The path of the deck file named ``deck`` that process ``pid`` (LAMMPS, which keeps its
    input file and the files it includes open) reads, else its -in argument; None if neither
    is found (the deck read from standard input, or no /proc)."""
    found = None
    fd_dir = f"/proc/{pid}/fd"
    try:
        fds = sorted(os.listdir(fd_dir), key=lambda s: int(s) if s.isdigit() else -1)
    except OSError:
        fds = []
    for fd in fds:
        try:
            target = os.readlink(os.path.join(fd_dir, fd))
        except OSError:
            continue
        if os.path.basename(target) == deck and os.path.isfile(target):
            found = target     # the last opened (an include's) if several
    if found:
        return found
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            args = f.read().decode(errors="replace").split("\0")
        cwd = os.readlink(f"/proc/{pid}/cwd")
    except OSError:
        return None
    for flag, value in zip(args, args[1:]):
        if flag in ("-in", "-i") and os.path.basename(value) == deck:
            return os.path.normpath(os.path.join(cwd, value))
    return None


def find_copper(deck, value, pid):
    """(path, None) of the copper parameter file, or (None, message)."""
    cwd = os.getcwd()
    advice = ("-var copper PATH names it (the project has inputs/copper.in); there is no "
              "other set of copper values")
    if value != "copper.in":
        path = os.path.normpath(os.path.join(cwd, value))
        if os.path.isfile(path):
            return path, None
        return None, (f"{deck}: the copper parameter file {value} (-var copper {value}) is not "
                      f"found (no file {path}): {advice}")
    here = deck_path(deck, pid)
    folder = os.path.dirname(here) if here else cwd
    path = os.path.join(folder, "copper.in")
    if os.path.isfile(path):
        return path, None
    where = f"beside the deck {here}" if here else f"in the current folder {cwd}"
    return None, (f"{deck}: the copper parameter file copper.in is not found {where} (no file "
                  f"{path}): {advice}")


def check(deck, tmp, pid):
    variables = take_variables(tmp)
    answer = Answer(tmp)
    for name, example in NUMBERS.get(deck, {}).items():
        if name not in variables:
            continue
        style, value = variables[name]
        if style not in ("index", "string"):   # a formula (equal) is LAMMPS' to evaluate
            continue
        message = number_message(deck, name, value, example)
        if message:
            answer.error(message)
    style, value = variables.get("copper", ("index", "copper.in"))
    path, message = find_copper(deck, value, pid)
    if message:
        answer.error(message)
    else:
        answer.variable("copper_in", path)
    answer.write()
    return answer


# ------------------------------------------------------------------------------------------
# same: a resumed build's variables

def as_number(text):
    if number_problem(text) is None:
        return float(text)
    return None


def same_value(a, b):
    """As LAMMPS' if compares them: as numbers when both are, else as text."""
    x, y = as_number(a), as_number(b)
    if x is not None and y is not None:
        return x == y
    return a == b


def same(deck, tmp, prefix):
    variables = take_variables(tmp)
    answer = Answer(tmp)
    differ = []
    for key, (_, started) in variables.items():
        if not key.startswith("bld_ck_"):
            continue
        name = key[len("bld_ck_"):]
        given = variables.get(name, (None, ""))[1]
        if not same_value(started, given):
            differ.append((name, started, given))
    if differ:
        listed = "; ".join(f"{name} {started} at the start, {given} now"
                           for name, started, given in differ)
        again = " ".join(f"-var {name} {started}" for name, started, _ in differ)
        answer.error(f"{deck}: the -var values differ from those the build {prefix} was "
                     f"started with ({prefix}.ckpt.vars): {listed}. Resume with the values it "
                     f"was started with, passed again: {again} (through impact.in too: give "
                     f"them to impact.in)")
    answer.write()
    return answer


# ------------------------------------------------------------------------------------------
# hold and release

def process_stat(pid):
    """(state, start) of process ``pid`` from /proc/PID/stat: field 3, the state (Z: ended, not
    yet reaped by its parent), and field 22, the start (clock ticks after boot); None if there
    is no such process."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            text = f.read()
    except (OSError, TypeError):
        return None
    fields = text[text.rindex(")") + 2:].split()    # fields 3, 4, ... (the name may hold spaces)
    return fields[3 - 3], int(fields[22 - 3])


def start_time(pid):
    """Field 22 of /proc/PID/stat (the process' start), None if there is no such process."""
    stat = process_stat(pid)
    return stat[1] if stat else None


def boot_id():
    try:
        with open("/proc/sys/kernel/random/boot_id", encoding="ascii") as f:
            return f.read().strip()
    except OSError:
        return None


def holder_of(pid, deck):
    return {"pid": int(pid), "start": start_time(pid), "boot": boot_id(),
            "host": socket.gethostname(), "since": time.strftime("%Y-%m-%d %H:%M:%S %z"),
            "deck": deck}


def describe(h):
    return (f"pid {h.get('pid')} ({h.get('deck', 'a deck')}) on host {h.get('host')} "
            f"since {h.get('since')}")


def alive(h):
    """"alive", "ended" (the holding process is gone) or "unknown" (another host)."""
    if h.get("host") != socket.gethostname():
        return "unknown"
    boot = boot_id()
    if h.get("boot") and boot and h["boot"] != boot:
        return "ended"      # held before this host's last boot
    stat = process_stat(h.get("pid"))
    if stat is None or stat[0] in ("Z", "X"):
        return "ended"      # gone, or a zombie (killed, its parent has not reaped it yet)
    if h.get("start") is not None and stat[1] != h["start"]:
        return "ended"      # the pid is another process's now
    return "alive"


def same_process(a, b):
    return (a.get("pid") == b.get("pid") and a.get("start") == b.get("start")
            and a.get("host") == b.get("host") and a.get("boot") == b.get("boot"))


class Folder:
    """A lock on the folder of LOCK (flock on the directory) while a hold is taken, checked or
    released, so that two starts clear a stale hold once; best effort where flock is not
    supported."""

    def __init__(self, path):
        self.path = path
        self.fd = None

    def __enter__(self):
        try:
            import fcntl
            self.fd = os.open(self.path, os.O_RDONLY)
            fcntl.flock(self.fd, fcntl.LOCK_EX)
        except (ImportError, OSError):
            pass
        return self

    def __exit__(self, *exc):
        if self.fd is not None:
            os.close(self.fd)    # releases the flock


def read_hold(lock):
    with open(lock, encoding="utf-8") as f:
        return json.load(f)


def write_hold(lock, holder):
    """Create LOCK with ``holder``, whole or not at all; False if LOCK exists."""
    tmp = f"{lock}.{holder['pid']}.tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(holder, f)
        f.write("\n")
    try:
        os.link(tmp, lock)
        return True
    except FileExistsError:
        return False
    finally:
        os.unlink(tmp)


def take_hold(deck, lock, pid):
    """(ok, [notes], error message or None)."""
    what, rule, other = HELD.get(deck, HELD_DEFAULT)
    name = os.path.dirname(lock) if os.path.basename(lock) == ".lock" else lock[:-len(".lock")]
    folder = os.path.dirname(os.path.abspath(lock))
    os.makedirs(folder, exist_ok=True)
    me = holder_of(pid, deck)
    notes = []
    with Folder(folder):
        for _ in range(3):
            if write_hold(lock, me):
                return True, notes, None
            try:
                h = read_hold(lock)
                if not isinstance(h, dict):
                    raise ValueError("not a hold")
            except FileNotFoundError:
                continue
            except (OSError, ValueError) as exc:
                return False, notes, (f"{deck}: {what} {name} has a hold file {lock} that cannot "
                                      f"be read ({exc}): if no deck uses {name}, remove {lock}")
            if same_process(h, me):
                return True, notes, None     # this process holds it already (an included deck)
            state = alive(h)
            if state == "alive":
                return False, notes, (f"{deck}: {what} {name} is held by another deck, "
                                      f"{describe(h)} ({lock}): {rule}; wait for it to end or "
                                      f"choose another {other}")
            if state == "unknown":
                return False, notes, (f"{deck}: {what} {name} is held by {describe(h)} "
                                      f"({lock}), which cannot be checked from this host "
                                      f"({socket.gethostname()}): if no deck runs on "
                                      f"{name} there any more, remove {lock} and start again")
            os.unlink(lock)
            notes.append(f"{deck}: cleared the stale hold of {what} {name}: {describe(h)}, "
                         f"a process that has ended (killed, or stopped by an error)")
    return False, notes, f"{deck}: cannot take the hold {lock} of {what} {name}"


def hold(deck, tmp, lock, pid):
    answer = Answer(tmp)
    ok, notes, message = take_hold(deck, lock, pid)
    for n in notes:
        answer.note(n)
    if message:
        answer.error(message)
    answer.write()
    return ok


def release(lock, pid):
    """Remove LOCK if process ``pid`` holds it; True if it did."""
    folder = os.path.dirname(os.path.abspath(lock))
    with Folder(folder):
        try:
            h = read_hold(lock)
        except (OSError, ValueError):
            return False
        if isinstance(h, dict) and same_process(h, holder_of(pid, h.get("deck"))):
            try:
                os.unlink(lock)
            except OSError as exc:
                if exc.errno != errno.ENOENT:
                    raise
            return True
    return False


# ------------------------------------------------------------------------------------------

USAGE = """usage: python3 -m dm2tools.deck check DECK TMP PID
       python3 -m dm2tools.deck same DECK TMP PREFIX
       python3 -m dm2tools.deck hold DECK TMP LOCK PID
       python3 -m dm2tools.deck release LOCK PID"""


def main(argv=None):
    args = list(sys.argv[1:] if argv is None else argv)
    cmd, rest = (args[0], args[1:]) if args else ("", [])
    if cmd == "check" and len(rest) == 3:
        check(rest[0], rest[1], int(rest[2]))
    elif cmd == "same" and len(rest) == 3:
        same(*rest)
    elif cmd == "hold" and len(rest) == 4:
        hold(rest[0], rest[1], rest[2], int(rest[3]))
    elif cmd == "release" and len(rest) == 2:
        release(rest[0], int(rest[1]))
    else:
        print(USAGE, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
