"""A campaign: several seeds x several impact velocities, run with LAMMPS, then one report.

:class:`ImpactDeck` is the one place that knows the impact deck's file and variables
(``inputs/impact.in``, run from ``inputs/`` because it includes ``copper.in`` and builds its
specimen relative to it; ``-var v``, ``-var seed``, ``-var out``). :func:`plan` lists the runs,
:func:`run_campaign` runs what is missing (one at a time, each on ``np`` MPI ranks), analyses
every run and writes the validation report (into its own folder, e.g. docs/validation; the runs
stay in out/).
"""

import json
import os
import shlex
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from .pipeline import analyze_and_report
from .repo import repo_root


@dataclass(frozen=True)
class ImpactDeck:
    """The impact deck and its variables (the only place in the package that names them).

    ``path`` the deck; it is run from its own folder (``-in <name>``) since it includes files
    relative to it. ``variables`` maps the campaign's parameters to the deck's variable names.
    """

    path: Path
    velocity_var: str = "v"
    seed_var: str = "seed"
    out_var: str = "out"
    resume_var: str = "resume"
    overwrite_var: str = "overwrite"

    @classmethod
    def default(cls, root=None):
        return cls(repo_root(root) / "inputs" / "impact.in")

    @property
    def cwd(self):
        return Path(self.path).resolve().parent

    def command(self, v, seed, out, np=1, lmp="lmp", mpirun="mpirun", mode=None):
        """The argv that runs one impact, ``mpirun -np N lmp -in <deck> -var v V -var seed S
        -var out OUT`` (run in :attr:`cwd`; ``out`` absolute; LAMMPS's log before the deck's
        own ``log`` command goes to OUT/log.setup.lammps). ``mode`` ``"resume"`` adds
        ``-var resume yes`` (continue an incomplete run from its last checkpoint),
        ``"overwrite"`` ``-var overwrite yes`` (clear the folder, start afresh): without
        either the deck refuses a folder that holds a run.json."""
        out = Path(out).resolve()
        cmd = [mpirun, "-np", str(np), lmp, "-nocite", "-log", str(out / "log.setup.lammps"),
               "-in", Path(self.path).name, "-var", self.velocity_var, f"{v:g}",
               "-var", self.seed_var, str(seed), "-var", self.out_var, str(out)]
        if mode == "resume":
            cmd += ["-var", self.resume_var, "yes"]
        elif mode == "overwrite":
            cmd += ["-var", self.overwrite_var, "yes"]
        elif mode is not None:
            raise ValueError(f"unknown run mode {mode!r} (resume, overwrite or None)")
        return cmd


@dataclass
class PlannedRun:
    v: float
    seed: int
    out: Path
    cmd: list
    done: bool
    state: str = ""

    def shell(self, cwd):
        return f"cd {shlex.quote(str(cwd))} && " + " ".join(shlex.quote(c) for c in self.cmd)


def run_is_complete(out):
    """The run folder holds the ``complete.json`` marker the deck writes last, when the run
    reached its end (``"complete": true``); nothing else counts (not the log)."""
    marker = Path(out) / "complete.json"
    if not marker.is_file():
        return False
    try:
        return json.loads(marker.read_text(errors="replace")).get("complete") is True
    except (json.JSONDecodeError, AttributeError):
        return False


def has_checkpoints(out):
    """The folder holds restart files of the deck's checkpoints (``checkpoint.*.restart``)."""
    return any(Path(out).glob("checkpoint.*.restart"))


def run_mode(out, force=False):
    """How the deck is to be run into ``out``: (mode, state). ``mode`` is None (a new folder,
    or one without run.json), ``"resume"`` (an incomplete run with checkpoints),
    ``"overwrite"`` (an incomplete run without, or a complete one with ``force``) or
    ``"skip"`` (complete)."""
    out = Path(out)
    if run_is_complete(out):
        return ("overwrite", "complete, run again (--force)") if force \
            else ("skip", "done, skipped")
    if not (out / "run.json").is_file():
        return None, "to run"
    if has_checkpoints(out):
        return "resume", "incomplete, to resume from its last checkpoint"
    return "overwrite", "incomplete without checkpoint, to run again from the start"


def plan(deck, velocities, seeds, out_root, np=1, lmp="lmp", mpirun="mpirun", force=False):
    """The runs of a campaign: one per (velocity, seed), in out_root/v<V>_s<seed>/, each with
    the command for its folder's state (:func:`run_mode`)."""
    runs = []
    for v in velocities:
        for seed in seeds:
            out = Path(out_root) / f"v{v:g}_s{seed}"
            mode, state = run_mode(out, force)
            cmd = deck.command(v, seed, out, np, lmp, mpirun,
                               mode=None if mode == "skip" else mode)
            runs.append(PlannedRun(v, seed, out, cmd, mode == "skip", state))
    return runs


def run_campaign(deck, velocities, seeds, out_root, np=1, lmp="lmp", mpirun="mpirun",
                 dry_run=False, force=False, analyze=True, verbose=True, echo=print,
                 report_dir=None, command=None, reuse=False, partial=False):
    """Run (what is missing of) a campaign, analyse each run and write the report.

    The runs go to ``out_root``/v<V>_s<seed>/, the report (:func:`dm2tools.report.build_report`)
    to ``report_dir`` (default ``out_root``/report); ``command`` is written at its top; with
    ``reuse`` runs already analysed are not analysed again; ``partial`` is the analysis's
    ``--partial``. A run is done when its folder has ``complete.json``; an incomplete one is
    resumed from its checkpoints (``-var resume yes``) or run again (``-var overwrite yes``),
    as :func:`run_mode` says. Returns the planned runs. With ``dry_run`` only prints the
    commands.
    """
    runs = plan(deck, velocities, seeds, out_root, np, lmp, mpirun, force)
    for r in runs:
        echo(f"{r.shell(deck.cwd)}    # {r.state}")
    report_dir = Path(report_dir) if report_dir else Path(out_root) / "report"
    echo(f"[campaign] runs in {out_root}, report in {report_dir}")
    if dry_run:
        return runs
    if not Path(deck.path).is_file():
        raise FileNotFoundError(f"{deck.path} is missing: the impact deck the campaign runs")
    exe = lmp if os.sep in lmp else shutil.which(lmp)
    if exe is None:
        raise FileNotFoundError(f"{lmp} is not on PATH: source env.sh first")
    for r in runs:
        if r.done:
            continue
        r.out.mkdir(parents=True, exist_ok=True)
        echo(f"[campaign] v = {r.v:g} m/s, seed {r.seed} -> {r.out}")
        with open(r.out / "screen.txt", "w") as screen:
            proc = subprocess.run(r.cmd, cwd=deck.cwd, stdout=screen, stderr=subprocess.STDOUT)
        if proc.returncode != 0:
            tail = (r.out / "screen.txt").read_text(errors="replace").splitlines()[-15:]
            raise RuntimeError(f"{' '.join(r.cmd)} exited with {proc.returncode} (in "
                               f"{deck.cwd}); last lines of {r.out / 'screen.txt'}:\n"
                               + "\n".join(tail))
        if not run_is_complete(r.out):
            raise RuntimeError(f"{' '.join(r.cmd)} ended without writing "
                               f"{r.out / 'complete.json'} (the deck writes it last, when the "
                               f"run reached its end); see {r.out / 'screen.txt'}")
        r.done = True
    if analyze:
        analyze_and_report([r.out for r in runs], report_dir, verbose=verbose, echo=echo,
                           command=command, reuse=reuse, partial=partial)
    return runs


if __name__ == "__main__":  # pragma: no cover
    sys.exit("use: dm2 campaign --help")
