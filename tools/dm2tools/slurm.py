"""A campaign on a Slurm cluster: the runs of :func:`dm2tools.campaign.plan` as job arrays.

``dm2 campaign --slurm DIR`` writes into DIR (:func:`write_campaign`):

``runs.tsv``
    the table of the array tasks: ``task v seed out after specimen`` (tab-separated, one line
    per run to do, after a ``#`` header); ``after`` is the run that builds the seed's specimen
    (``-`` for none), ``specimen`` the prefix of its files.
``builders.sh``
    a job array of the first run of each seed whose specimen is missing (tasks ``0..B-1``):
    each builds its seed's specimen (the deck does, as in a single run), then runs its impact.
``runs.sh``
    a job array of the other runs (tasks ``B..N-1``), submitted ``--dependency=afterok:`` on
    builders.sh, so that no two tasks build one specimen (see :mod:`dm2tools.campaign`). A task
    whose ``after`` run has not completed and whose specimen is not finished refuses to start
    (it would build the specimen again), whatever its dependency.
``report.sh``
    ``dm2 campaign --report-only ...`` (the analysis of every run and the report), after both
    arrays (not written with ``--no-analyze``).
``submit.sh``
    the sbatch commands in order, each job's ID passed to the dependencies of the next
    (:meth:`SlurmCampaign.submit_lines`); ``dm2 campaign --slurm DIR --submit`` runs them
    (:func:`submit`) and writes the IDs to ``jobs.json``.
``logs/``
    the jobs' output (``%x-%A_%a.out``); each run's own output goes to its ``screen.txt``.

Every task sources the project's env.sh (absolute path), ``cd``s to the deck's folder and
decides there, from its folder as it is then, whether the run is new, to resume from its
checkpoints or to run again (as :func:`dm2tools.campaign.run_mode`; a complete run is skipped
unless ``--force``), so that a requeued or resubmitted task continues its run. The ranks are
started by ``srun -n N`` (``--launcher srun``, the default) or ``mpirun -np N``.
"""

import json
import re
import shlex
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

#: the files of DIR that write_campaign owns (removed when not written again)
FILES = ("runs.tsv", "builders.sh", "runs.sh", "report.sh", "submit.sh")

_TIME = re.compile(r"^(\d+|\d+:\d{1,2}|\d+:\d{1,2}:\d{1,2}|\d+-\d+|\d+-\d+:\d{1,2}|"
                   r"\d+-\d+:\d{1,2}:\d{1,2}|UNLIMITED|INFINITE)$")


def check_time(text):
    """``text`` if it is a time limit Slurm takes (minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM,
    D-HH:MM:SS, UNLIMITED), else ValueError saying so."""
    if not _TIME.match(str(text)):
        raise ValueError(f"must be a Slurm time limit: HH:MM:SS (e.g. 01:30:00), minutes, "
                         f"MM:SS, D-HH, D-HH:MM or D-HH:MM:SS, got {text!r}")
    return str(text)


def extra_lines(text):
    """The ``--sbatch-extra`` text as #SBATCH option lines: each word that starts with ``-``
    begins a line, the words after it (its value) join it: ``"--qos long --mem=2G"`` ->
    ``["--qos long", "--mem=2G"]``. ValueError if it does not start with an option."""
    words = shlex.split(text)
    lines = []
    for w in words:
        if "\n" in w:
            raise ValueError(f"--sbatch-extra: an option cannot hold a newline: {w!r}")
        if w.startswith("-"):
            lines.append(w)
        elif not lines:
            raise ValueError(f"--sbatch-extra must be sbatch options (each starting with -), "
                             f"got {text!r}")
        else:
            lines[-1] += " " + shlex.quote(w)
    return lines


@dataclass
class SlurmOptions:
    """What goes into the scripts: ``ntasks`` MPI ranks per run (``#SBATCH --ntasks``; the
    report job gets as many CPUs), started by ``launcher`` (``srun`` or ``mpirun``: the
    executable ``mpirun``); ``partition``, ``time``, ``account`` and ``extra`` (option
    lines) for every job; ``throttle``: the most tasks of an array running at once (``%N``);
    ``lmp``: the LAMMPS executable (on PATH after env.sh unless a path)."""

    ntasks: int = 1
    launcher: str = "srun"
    partition: str = None
    time: str = None
    account: str = None
    extra: list = field(default_factory=list)
    throttle: int = None
    lmp: str = "lmp"
    mpirun: str = "mpirun"

    def __post_init__(self):
        if self.launcher not in ("srun", "mpirun"):
            raise ValueError(f"--launcher must be srun or mpirun, got {self.launcher!r}")
        if isinstance(self.ntasks, bool) or not isinstance(self.ntasks, int) or self.ntasks < 1:
            raise ValueError(f"--ntasks-per-run must be a positive integer, got {self.ntasks!r}")
        if self.throttle is not None and (not isinstance(self.throttle, int)
                                          or self.throttle < 1):
            raise ValueError(f"--jobs must be a positive integer with --slurm, got "
                             f"{self.throttle!r}")
        for name in ("partition", "account"):
            value = getattr(self, name)
            if value is not None and (not value or re.search(r"\s", value)):
                raise ValueError(f"--{name} must be one word, got {value!r}")
        if self.time is not None:
            check_time(self.time)

    def sbatch_lines(self):
        """The #SBATCH lines every job has."""
        lines = [f"--partition={self.partition}"] if self.partition else []
        lines += [f"--time={self.time}"] if self.time else []
        lines += [f"--account={self.account}"] if self.account else []
        return lines + list(self.extra)

    def launch(self):
        """The launcher's words before lmp (a relative path of mpirun made absolute)."""
        if self.launcher == "srun":
            return ["srun", "-n", str(self.ntasks)]
        return [_absolute(self.mpirun), "-np", str(self.ntasks)]


@dataclass
class SlurmJob:
    """One script to submit: its ``name`` (builders, runs, report), path, array range
    (first, last task) or None, and the names of the jobs it runs after (afterok)."""

    name: str
    path: Path
    array: tuple = None
    after: list = field(default_factory=list)


@dataclass
class SlurmCampaign:
    """What :func:`write_campaign` wrote: the folder, the table's runs (in task order) and the
    jobs in the order of submission."""

    folder: Path
    tasks: list
    jobs: list

    def sbatch_argv(self, job, ids):
        """The sbatch command of ``job``, ``ids`` {job name: ID or shell text} of those before."""
        cmd = ["sbatch", "--parsable"]
        if job.after:
            cmd.append("--dependency=afterok:" + ":".join(ids[n] for n in job.after))
        return cmd + [str(job.path)]

    def submit_lines(self):
        """The shell lines that submit the jobs in order (submit.sh): each job's ID (of
        ``sbatch --parsable``, without a ``;cluster``) in a variable named after it."""
        lines = []
        for job in self.jobs:
            argv = self.sbatch_argv(job, {n: f"${n}" for n in job.after})
            text = " ".join(a if a.startswith("--dependency=") else shlex.quote(a)
                            for a in argv)
            lines.append(f"{job.name}=$({text}); {job.name}=${{{job.name}%%;*}}")
        if self.jobs:
            lines.append('echo "' + ", ".join(f"{j.name} ${j.name}" for j in self.jobs) + '"')
        return lines


def _absolute(exe):
    """An executable as the scripts name it: a path made absolute (the jobs run elsewhere),
    a bare name kept (found on PATH after env.sh)."""
    return str(Path(exe).resolve()) if "/" in str(exe) else str(exe)


def _quote_template(word, names):
    """Shell text of ``word`` in which the markers ``@name@`` of ``names`` become
    ``${name}`` (in double quotes); other words shell-quoted."""
    if not any(f"@{n}@" in word for n in names):
        return shlex.quote(word)
    text = re.sub(r'(["\\$`])', r"\\\1", word)
    for n in names:
        text = text.replace(f"@{n}@", "${" + n + "}")
    return f'"{text}"'


def _header(name, comment, array, options, folder, ntasks=None, cpus=None):
    lines = ["#!/bin/bash"] + [f"# {c}" if c else "#" for c in comment]
    lines.append(f"#SBATCH --job-name=dm2-{name}")
    if array is not None:
        spec = f"{array[0]}-{array[1]}" + (f"%{options.throttle}" if options.throttle else "")
        lines.append(f"#SBATCH --array={spec}")
        lines.append(f"#SBATCH --output={folder / 'logs'}/%x-%A_%a.out")
    else:
        lines.append(f"#SBATCH --output={folder / 'logs'}/%x-%j.out")
    if ntasks is not None:
        lines.append(f"#SBATCH --ntasks={ntasks}")
    if cpus is not None:
        lines.append(f"#SBATCH --cpus-per-task={cpus}")
    lines += [f"#SBATCH {line}" for line in options.sbatch_lines()]
    return lines


def array_script(deck, name, comment, array, table, options, folder, env_sh, force=False):
    """The text of a job-array script over the tasks ``array`` of ``table``."""
    lmp = _absolute(options.lmp)
    names = ("v", "seed", "out")
    args = deck.lmp_args("@v@", "@seed@", "@out@")
    launch = " ".join(shlex.quote(w) for w in options.launch() + [lmp])
    run = launch + " " + " ".join(_quote_template(a, names) for a in args)
    q = shlex.quote
    lines = _header(name, comment, array, options, folder, ntasks=options.ntasks)
    lines += [
        "set -euo pipefail",
        f"source {q(str(env_sh))}",
        f"table={q(str(table))}",
        f"force={1 if force else 0}",
        'task=${SLURM_ARRAY_TASK_ID:?is not set: this script is a task of a Slurm job array '
        '(see submit.sh)}',
        "row=$(awk -F '\\t' -v t=\"$task\" '$1 == t' \"$table\")",
        'if [ -z "$row" ]; then',
        '  echo "dm2 campaign: task $task is not in $table" >&2',
        "  exit 2",
        "fi",
        "IFS=$'\\t' read -r _ v seed out after specimen <<< \"$row\"",
        "complete() { grep -q '\"complete\": *true' \"$1/complete.json\" 2>/dev/null; }",
        "# the run that builds this seed's specimen must have completed (or the specimen be",
        "# finished): else this task would build the same specimen again",
        'if [ "$after" != - ] && ! complete "$after" && [ ! -f "${specimen}_summary.json" ]; then',
        '  echo "dm2 campaign: task $task ($out): its specimen $specimen is not built: the run '
        '$after, which builds it, has not completed (this array runs after builders.sh: '
        'sbatch --dependency=afterok:<its job ID>)" >&2',
        "  exit 3",
        "fi",
        "# the run's folder as it is now (dm2tools.campaign.run_mode): new, to resume from its",
        "# last checkpoint, to run again, or complete (skipped unless --force)",
        "mode=()",
        'if complete "$out"; then',
        '  if [ "$force" = 1 ]; then',
        f"    mode=(-var {q(deck.overwrite_var)} yes)",
        "  else",
        '    echo "[dm2 campaign] task $task: $out is complete, skipped"',
        "    exit 0",
        "  fi",
        'elif [ -f "$out/run.json" ]; then',
        '  if compgen -G "$out/checkpoint.*.restart" > /dev/null; then',
        f"    mode=(-var {q(deck.resume_var)} yes)",
        "  else",
        f"    mode=(-var {q(deck.overwrite_var)} yes)",
        "  fi",
        "fi",
        f"cd {q(str(deck.cwd))}",
        'mkdir -p "$out"',
        'echo "[dm2 campaign] task $task: v = $v m/s, seed $seed -> $out '
        f'({options.launcher}, {options.ntasks} ranks) ${{mode[*]:-}}"',
        "rc=0",
        run + ' ${mode[@]+"${mode[@]}"} > "$out/screen.txt" 2>&1 || rc=$?',
        'if [ "$rc" -ne 0 ]; then',
        '  echo "dm2 campaign: task $task ($out): LAMMPS exited with $rc; last lines of '
        '$out/screen.txt:" >&2',
        '  tail -n 15 "$out/screen.txt" >&2',
        '  exit "$rc"',
        "fi",
        'if ! complete "$out"; then',
        '  echo "dm2 campaign: task $task ($out): LAMMPS ended without writing '
        '$out/complete.json (the deck writes it last); see $out/screen.txt" >&2',
        "  exit 1",
        "fi",
        'echo "[dm2 campaign] task $task: $out complete"',
    ]
    return "\n".join(lines) + "\n"


def report_script(comment, report_cmd, options, folder, env_sh):
    """The text of the report job: ``report_cmd`` from the repository's root."""
    q = shlex.quote
    lines = _header("report", comment, None, options, folder, ntasks=1, cpus=options.ntasks)
    lines += ["set -euo pipefail", f"source {q(str(env_sh))}",
              f"cd {q(str(Path(env_sh).parent))}", "exec " + shlex.join(report_cmd)]
    return "\n".join(lines) + "\n"


def _row(task, r, deck):
    values = [str(task), f"{r.v:g}", str(r.seed), str(Path(r.out).resolve()),
              str(Path(r.after.out).resolve()) if r.after is not None else "-",
              str(deck.specimen_prefix(r.seed))]
    for x in values:
        if "\t" in x or "\n" in x:
            raise ValueError(f"a path of the campaign holds a tab or a newline: {x!r}")
    return "\t".join(values)


def write_campaign(deck, runs, folder, options, env_sh, report_cmd=None, force=False,
                   command=None, dry_run=False, echo=print):
    """Write the scripts of the runs to do of ``runs`` (:func:`dm2tools.campaign.plan`) into
    ``folder`` (see the module's docstring); ``report_cmd``: the report job's command (argv;
    None: no report job); ``command``: the command line, named in the scripts. Returns a
    :class:`SlurmCampaign`. ``dry_run``: write nothing, say what would be written."""
    folder = Path(folder).resolve()
    env_sh = Path(env_sh).resolve()
    if not env_sh.is_file():
        raise FileNotFoundError(f"{env_sh} is missing: the scripts source it (run tools/setup)")
    if folder.exists() and not folder.is_dir():
        raise FileExistsError(f"--slurm {folder}: is a file, not a folder")
    if re.search(r"\s", str(folder)):
        raise ValueError(f"--slurm {folder}: the path holds a space or tab, which an #SBATCH "
                         "--output line cannot take; choose another folder")
    todo = [r for r in runs if not r.done]
    builders = [r for r in todo if r.builds]
    others = [r for r in todo if not r.builds]
    tasks = builders + others
    table = folder / "runs.tsv"
    by = f"Written by `{command}`." if command else "Written by dm2tools.slurm."
    texts, jobs = {}, []
    if tasks:
        texts["runs.tsv"] = ("# task\tv\tseed\tout\tafter\tspecimen\n"
                             + "".join(_row(i, r, deck) + "\n" for i, r in enumerate(tasks)))
    if builders:
        array = (0, len(builders) - 1)
        texts["builders.sh"] = array_script(
            deck, "builders",
            ["dm2 campaign, Slurm job array: the first run of each seed whose specimen is "
             "missing;", "each builds its seed's specimen, then runs its impact (tasks "
             f"{array[0]}-{array[1]} of runs.tsv).", by,
             "Submit it first (submit.sh does, in order)."],
            array, table, options, folder, env_sh, force)
        jobs.append(SlurmJob("builders", folder / "builders.sh", array))
    if others:
        array = (len(builders), len(tasks) - 1)
        after = [j.name for j in jobs]
        texts["runs.sh"] = array_script(
            deck, "runs",
            ["dm2 campaign, Slurm job array: the runs whose specimen is built already or by",
             f"builders.sh (tasks {array[0]}-{array[1]} of runs.tsv).", by,
             "Submit it after builders.sh: sbatch --dependency=afterok:<its job ID> "
             "(submit.sh does)." if after else "It depends on no other job."],
            array, table, options, folder, env_sh, force)
        jobs.append(SlurmJob("runs", folder / "runs.sh", array, after))
    if report_cmd is not None:
        after = [j.name for j in jobs]
        texts["report.sh"] = report_script(
            ["dm2 campaign, Slurm job: the analysis of every run and the report.", by,
             "Submit it after the arrays: sbatch --dependency=afterok:<their job IDs> "
             "(submit.sh does)." if after else "It depends on no other job."],
            report_cmd, options, folder, env_sh)
        jobs.append(SlurmJob("report", folder / "report.sh", None, after))
    made = SlurmCampaign(folder, tasks, jobs)
    if jobs:
        texts["submit.sh"] = ("#!/bin/bash\n# dm2 campaign: submit the jobs in order, each "
                              "after those it needs (afterok).\n# " + by + "\nset -euo pipefail\n"
                              + "\n".join(made.submit_lines()) + "\n")
    done = len(runs) - len(todo)
    parts = []
    if builders:
        parts.append(f"builders.sh: {len(builders)} task(s), the first run of each seed whose "
                     "specimen is missing")
    if others:
        parts.append(f"runs.sh: {len(others)} task(s)"
                     + (", after builders.sh" if builders else ""))
    if report_cmd is not None:
        parts.append("report.sh: the report" + (", after the arrays" if tasks else ""))
    echo(f"[campaign] {len(todo)} run(s) to do, {done} complete; "
         + ("; ".join(parts) if parts else "nothing to submit"))
    if dry_run:
        echo(f"[campaign] dry run: would write {', '.join(texts) or 'nothing'} in {folder}")
        return made
    if not jobs:
        return made
    (folder / "logs").mkdir(parents=True, exist_ok=True)
    for name in FILES:
        path = folder / name
        if name in texts:
            path.write_text(texts[name])
            if name.endswith(".sh"):
                path.chmod(0o755)
        elif path.is_file():
            path.unlink()
    echo(f"[campaign] wrote {', '.join(str(folder / n) for n in texts)}")
    return made


def submit(made, sbatch="sbatch", echo=print):
    """Submit the jobs of ``made`` in order with ``sbatch --parsable``, each with
    ``--dependency=afterok:`` on the IDs of the jobs it runs after; writes {name: ID} to
    ``jobs.json`` in the folder, echoes and returns it."""
    if not made.jobs:
        return {}
    if shutil.which(sbatch) is None:
        raise FileNotFoundError(f"{sbatch} is not on PATH: --submit needs Slurm (without "
                                f"--submit the scripts are written and the commands printed)")
    ids = {}
    for job in made.jobs:
        argv = made.sbatch_argv(job, ids)
        argv[0] = sbatch
        proc = subprocess.run(argv, capture_output=True, text=True)
        jid = proc.stdout.strip().split(";")[0]
        if proc.returncode != 0 or not jid.isdigit():
            done = (f"; submitted already: {', '.join(f'{n} {i}' for n, i in ids.items())} "
                    f"(scancel them to start again)") if ids else ""
            raise RuntimeError(f"{shlex.join(argv)} exited with {proc.returncode} and printed "
                               f"{proc.stdout.strip()!r} (not a job ID): "
                               f"{proc.stderr.strip()}{done}")
        ids[job.name] = jid
        after = f", after {' '.join(ids[n] for n in job.after)}" if job.after else ""
        size = f" ({job.array[1] - job.array[0] + 1} tasks)" if job.array else ""
        echo(f"[campaign] submitted {job.path.name}{size}: job {jid}{after}")
    (made.folder / "jobs.json").write_text(json.dumps(ids, indent=2) + "\n")
    return ids
