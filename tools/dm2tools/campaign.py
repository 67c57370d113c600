"""A campaign: several seeds x several impact velocities, run with LAMMPS, then one report.

:class:`ImpactDeck` is the one place that knows the impact deck's file and variables
(``inputs/impact.in``, run from ``inputs/`` because it includes ``copper.in`` and builds its
specimen relative to it; ``-var v``, ``-var seed``, ``-var out``; the specimen of a seed,
``../out/specimens/polycrystal_<seed>``). :func:`plan` lists the runs, :func:`run_campaign` runs
what is missing (``jobs`` runs at once, each on ``np`` MPI ranks: :func:`run_runs`), analyses
every run and writes the validation report (into its own folder, e.g. docs/validation; the runs
stay in out/). :mod:`dm2tools.slurm` writes the same plan as Slurm job arrays.

The specimen of a seed is shared by every velocity of that seed, and the deck builds it inside
the first run that finds it missing (finished when ``<specimen>_summary.json`` exists). Two runs
of one seed must not build it at the same time, so :func:`plan` makes the first run of each
seed whose specimen is missing its *builder* and the seed's other runs wait for it
(:attr:`PlannedRun.after`): they start when the specimen is finished or when the builder
succeeded, and are not started if it failed without finishing the specimen. The deck itself
builds the specimen, as it does in a single run, so the specimen is the same whatever the
order; a separate build-only step would have to repeat the deck's choice of builder, its
variables and its resume of a killed build. What it costs: while specimens are missing, at
most one run per seed is in flight, and the first runs (one per seed) come first in the plan,
so with several seeds the slots stay full (3 velocities x 5 seeds: 5 builders, then 10 runs
free to go).
"""

import json
import os
import shlex
import shutil
import subprocess
import sys
import time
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
    #: the prefix of a seed's specimen files, relative to :attr:`cwd` (the deck's default)
    specimen: str = "../out/specimens/polycrystal_{seed}"

    @classmethod
    def default(cls, root=None):
        return cls(repo_root(root) / "inputs" / "impact.in")

    @property
    def cwd(self):
        return Path(self.path).resolve().parent

    def specimen_prefix(self, seed):
        """The specimen of ``seed``: the prefix of its files (``<prefix>.restart``, ...)."""
        return Path(os.path.normpath(self.cwd / self.specimen.format(seed=seed)))

    def specimen_ready(self, seed):
        """The specimen of ``seed`` is finished: its builder wrote ``<prefix>_summary.json``
        (last, atomically), as the deck decides it."""
        prefix = self.specimen_prefix(seed)
        return (prefix.parent / f"{prefix.name}_summary.json").is_file()

    def lmp_args(self, v, seed, out, mode=None):
        """The arguments of ``lmp`` for one impact (after ``lmp``), with ``v``, ``seed`` and
        ``out`` as the text to pass (:meth:`command` formats them; :mod:`dm2tools.slurm`
        passes shell variables)."""
        args = ["-nocite", "-log", f"{out}{os.sep}log.setup.lammps", "-in",
                Path(self.path).name, "-var", self.velocity_var, v, "-var", self.seed_var,
                seed, "-var", self.out_var, out]
        if mode == "resume":
            args += ["-var", self.resume_var, "yes"]
        elif mode == "overwrite":
            args += ["-var", self.overwrite_var, "yes"]
        elif mode is not None:
            raise ValueError(f"unknown run mode {mode!r} (resume, overwrite or None)")
        return args

    def command(self, v, seed, out, np=1, lmp="lmp", mpirun="mpirun", mode=None, bind=None):
        """The argv that runs one impact, ``mpirun -np N lmp -in <deck> -var v V -var seed S
        -var out OUT`` (run in :attr:`cwd`; ``out`` absolute; LAMMPS's log before the deck's
        own ``log`` command goes to OUT/log.setup.lammps). ``mode`` ``"resume"`` adds
        ``-var resume yes`` (continue an incomplete run from its last checkpoint),
        ``"overwrite"`` ``-var overwrite yes`` (clear the folder, start afresh): without
        either the deck refuses a folder that holds a run.json. ``bind``: ``mpirun --bind-to
        BIND`` (Open MPI's option; see :data:`CONCURRENT_BIND`)."""
        out = Path(out).resolve()
        launch = [mpirun] + (["--bind-to", bind] if bind else []) + ["-np", str(np)]
        return launch + [lmp] + self.lmp_args(f"{v:g}", str(seed), str(out), mode)


@dataclass(eq=False)
class PlannedRun:
    """One run of a campaign: its velocity, seed, folder, command and state; ``builds``: it
    is the run that builds its seed's missing specimen, ``after``: the run that does (this one
    waits for it), both as :func:`plan` found the specimens."""

    v: float
    seed: int
    out: Path
    cmd: list
    done: bool
    state: str = ""
    builds: bool = False
    after: "PlannedRun | None" = None

    @property
    def name(self):
        return Path(self.out).name

    def shell(self, cwd):
        return f"cd {shlex.quote(str(cwd))} && " + " ".join(shlex.quote(c) for c in self.cmd)

    def note(self, deck):
        """The specimen part of the dry-run line: what this run waits for or builds."""
        if self.builds:
            return f"; builds the specimen {deck.specimen_prefix(self.seed)}"
        if self.after is not None:
            return f"; after {self.after.name} (it builds the specimen)"
        return ""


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


#: the binding of runs launched at once (--jobs > 1): Open MPI binds the ranks of each mpirun to
#: cores from core 0 on (its default for up to 2 ranks), unaware of the other mpiruns, so two
#: runs of 1 rank both ran on core 0 while core 1 stayed idle (measured: two default specimen
#: builds took 577 and 589 s at once against 269 s alone). Unbound, the kernel spreads them.
CONCURRENT_BIND = "none"


def plan(deck, velocities, seeds, out_root, np=1, lmp="lmp", mpirun="mpirun", force=False,
         bind=None):
    """The runs of a campaign: one per (velocity, seed), in out_root/v<V>_s<seed>/, each with
    the command for its folder's state (:func:`run_mode`), velocity by velocity (``bind``: see
    :meth:`ImpactDeck.command`). For each seed
    whose specimen is not finished (:meth:`ImpactDeck.specimen_ready`), its first run to do
    ``builds`` it and the seed's other runs to do are ``after`` that one (see the module's
    docstring)."""
    runs = []
    for v in velocities:
        for seed in seeds:
            out = Path(out_root) / f"v{v:g}_s{seed}"
            mode, state = run_mode(out, force)
            cmd = deck.command(v, seed, out, np, lmp, mpirun,
                               mode=None if mode == "skip" else mode, bind=bind)
            runs.append(PlannedRun(v, seed, out, cmd, mode == "skip", state))
    builders = {}
    for r in runs:
        if r.done or deck.specimen_ready(r.seed):
            continue
        if r.seed in builders:
            r.after = builders[r.seed]
        else:
            builders[r.seed] = r
            r.builds = True
    return runs


def usable_cores():
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:
        return max(1, os.cpu_count() or 1)


def resolve_jobs(jobs, np=1):
    """The number of runs at once: ``jobs`` (a positive int), or ``"auto"``: the usable
    cores // ``np`` (at least 1). ValueError otherwise."""
    if jobs == "auto":
        return max(1, usable_cores() // max(1, int(np)))
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise ValueError(f"jobs must be a positive integer or 'auto' (cores // np), got {jobs!r}")
    return jobs


class CampaignFailed(RuntimeError):
    """Runs of a campaign failed (or could not start); the others were run. ``failed``:
    {run name: message}, ``not_run``: {run name: reason}."""

    def __init__(self, failed, not_run):
        self.failed, self.not_run = failed, not_run
        lines = [f"{len(failed)} run(s) failed: {', '.join(failed)}"
                 + (f"; not run: {', '.join(not_run)}" if not_run else "")]
        lines += [msg for msg in failed.values()]
        lines += [f"{name}: not run: {why}" for name, why in not_run.items()]
        lines.append("the other runs are complete; run the campaign again to do the rest "
                     "(complete runs are skipped, incomplete ones resumed from their "
                     "checkpoints); no analysis and no report were made")
        super().__init__("\n".join(lines))


def _tail(path, n=15):
    try:
        return Path(path).read_text(errors="replace").splitlines()[-n:]
    except OSError:
        return []


def run_runs(deck, runs, jobs=1, echo=print, poll=0.1):
    """Run the planned runs that are not done, at most ``jobs`` at once, each in its folder
    with its output in ``screen.txt``; returns ({run name: failure}, {run name: why not run}),
    empty when every run is complete.

    A run that waits for its seed's specimen (:attr:`PlannedRun.after`) starts once the
    specimen is finished or its builder succeeded; if the builder failed and the specimen is
    not finished it is not started (another build of the same specimen would most likely fail
    alike; the next campaign resumes the build from its checkpoint). A failure (a non-zero
    exit, or an end without ``complete.json``) is echoed with the last lines of its
    screen.txt as it happens, and the other runs go on. Interrupted (Ctrl-C), the runs in
    flight are terminated."""
    todo = [r for r in runs if not r.done]
    running = {}                                    # run -> (Popen, screen file, start time)
    failed, not_run = {}, {}
    stopped = set()                                 # runs that ended without success

    def start(r):
        r.out.mkdir(parents=True, exist_ok=True)
        screen = open(r.out / "screen.txt", "w")
        try:
            proc = subprocess.Popen(r.cmd, cwd=deck.cwd, stdout=screen, stderr=subprocess.STDOUT)
        except BaseException:
            screen.close()
            raise
        running[r] = (proc, screen, time.monotonic())
        extra = f" ({len(running)} of {jobs} running)" if jobs > 1 else ""
        what = " (builds its specimen)" if r.builds else ""
        echo(f"[campaign] v = {r.v:g} m/s, seed {r.seed} -> {r.out}{what}{extra}")

    def finish(r, rc, seconds):
        screen = r.out / "screen.txt"
        if rc != 0:
            msg = (f"{r.name}: {' '.join(r.cmd)} exited with {rc} (in {deck.cwd}); last lines "
                   f"of {screen}:\n" + "\n".join(_tail(screen)))
        elif not run_is_complete(r.out):
            msg = (f"{r.name}: {' '.join(r.cmd)} ended without writing "
                   f"{r.out / 'complete.json'} (the deck writes it last, when the run reached "
                   f"its end); see {screen}")
        else:
            r.done = True
            echo(f"[campaign] {r.name} complete ({seconds:.0f} s)")
            return
        failed[r.name] = msg
        stopped.add(r)
        echo(f"[campaign] FAILED {msg}")

    try:
        while todo or running:
            for r in list(todo):
                if len(running) >= jobs:
                    break
                b = r.after
                if b is not None and not b.done and not deck.specimen_ready(r.seed):
                    if b in stopped:
                        todo.remove(r)
                        stopped.add(r)
                        not_run[r.name] = (f"its specimen {deck.specimen_prefix(r.seed)} was to "
                                           f"be built by {b.name}, which did not succeed")
                        echo(f"[campaign] {r.name}: not run ({not_run[r.name]})")
                    continue                        # waits for its builder
                todo.remove(r)
                start(r)
            if not running:
                if todo:                            # cannot happen: a builder precedes its runs
                    raise RuntimeError("campaign scheduling: runs wait for nothing that runs: "
                                       + ", ".join(r.name for r in todo))
                break
            time.sleep(poll)
            for r, (proc, screen, t0) in list(running.items()):
                rc = proc.poll()
                if rc is None:
                    continue
                screen.close()
                del running[r]
                finish(r, rc, time.monotonic() - t0)
    finally:
        for r, (proc, screen, _) in running.items():
            proc.terminate()
        for r, (proc, screen, _) in running.items():
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            screen.close()
    return failed, not_run


def run_campaign(deck, velocities, seeds, out_root, np=1, lmp="lmp", mpirun="mpirun",
                 dry_run=False, force=False, analyze=True, verbose=True, echo=print,
                 report_dir=None, command=None, reuse=False, partial=False, jobs=1, run=True):
    """Run (what is missing of) a campaign, analyse each run and write the report.

    The runs go to ``out_root``/v<V>_s<seed>/, the report (:func:`dm2tools.report.build_report`)
    to ``report_dir`` (default ``out_root``/report); ``command`` is written at its top; with
    ``reuse`` runs already analysed are not analysed again; ``partial`` is the analysis's
    ``--partial``. A run is done when its folder has ``complete.json``; an incomplete one is
    resumed from its checkpoints (``-var resume yes``) or run again (``-var overwrite yes``),
    as :func:`run_mode` says. ``jobs`` runs at once (a positive int or ``"auto"``,
    :func:`resolve_jobs`; the runs of a seed wait for the one that builds its specimen:
    :func:`run_runs`). When runs fail the others are still run and then
    :class:`CampaignFailed` names them (no analysis). ``run=False``: no LAMMPS run, the runs
    must be complete (or ``partial``); only the analysis and the report (the report job of
    :mod:`dm2tools.slurm`). Returns the planned runs. With ``dry_run`` only prints the
    commands.
    """
    jobs = resolve_jobs(jobs, np)
    runs = plan(deck, velocities, seeds, out_root, np, lmp, mpirun, force,
                bind=CONCURRENT_BIND if run and jobs > 1 else None)
    for r in runs:
        echo(f"{r.shell(deck.cwd)}    # {r.state}{r.note(deck)}")
    report_dir = Path(report_dir) if report_dir else Path(out_root) / "report"
    echo(f"[campaign] runs in {out_root}, report in {report_dir}"
         + (f"; {jobs} runs at once, {jobs * np} ranks on {usable_cores()} cores"
            if run and jobs > 1 else ""))
    if dry_run:
        return runs
    if not run:
        todo = [r for r in runs if not r.done]
        if todo and not partial:
            raise RuntimeError("no run asked for, but these runs are not complete (no "
                               "complete.json): " + ", ".join(r.name for r in todo)
                               + "; nothing written (--partial reports them as partial)")
    else:
        if not Path(deck.path).is_file():
            raise FileNotFoundError(f"{deck.path} is missing: the impact deck the campaign "
                                    "runs")
        exe = lmp if os.sep in lmp else shutil.which(lmp)
        if exe is None:
            raise FileNotFoundError(f"{lmp} is not on PATH: source env.sh first")
        failed, not_run = run_runs(deck, runs, jobs, echo)
        if failed or not_run:
            raise CampaignFailed(failed, not_run)
    if analyze:
        analyze_and_report([r.out for r in runs], report_dir, verbose=verbose, echo=echo,
                           command=command, reuse=reuse, partial=partial)
    return runs


if __name__ == "__main__":  # pragma: no cover
    sys.exit("use: dm2 campaign --help")
