"""Stand-ins for lmp, mpirun, srun and sbatch, for the tests of ``dm2 campaign --jobs`` and
``--slurm`` (tests/python/test_campaign_parallel.py): no LAMMPS and no Slurm needed.

:func:`install` writes executables ``lmp``, ``mpirun``, ``srun`` and ``sbatch`` into a folder;
each runs this file (``python campaign_standins.py NAME ARGS``).

- ``lmp`` does what the campaign sees of inputs/impact.in: run from the deck's folder with
  ``-var v/seed/out`` (``resume``/``overwrite``), it refuses a folder that holds a run.json
  unless told, builds the seed's specimen ``../out/specimens/polycrystal_<seed>`` when its
  ``_summary.json`` is missing (``<prefix>.building`` is held meanwhile: a second build of the
  same specimen at the same time is a *clash*, logged, and fails), writes run.json, sleeps,
  then ``complete.json``. With ``STANDIN_DEMO=1`` the folder is a synthetic run that the
  analysis takes (:func:`dm2tools.synthetic.demo_run`, small).
- Order and overlap are made by waiting on marker files, never by the length of a sleep (a
  loaded machine can take longer than any sleep to start a process): with ``STANDIN_SYNC``
  (a folder) each run writes ``<run>.started`` once its start is logged and ``<run>.ended``
  when it exits (whatever its outcome); ``STANDIN_TOGETHER`` (groups of run folder names,
  comma-separated, the groups separated by spaces) makes each run of a group wait, after its
  build and before its impact, until every run of its group has started, so the runs of a
  group are all in flight at one time; ``STANDIN_BUILD_UNTIL_<seed>`` (run names) holds the
  build of that seed's specimen until those runs have ended. A wait longer than
  ``STANDIN_DEADLINE_S`` (default 120 s) fails the run (exit 6) with a message saying what
  did not happen, also logged as a ``deadline`` event: the campaign did not run at once what
  it should have. The markers stay: a wait is only meaningful in the first campaign of a
  folder.
- ``mpirun -np N`` and ``srun -n N`` exec their command with ``STANDIN_NP=N`` (and
  ``STANDIN_BIND=X`` for ``--bind-to X``).
- ``sbatch [--parsable] [--dependency=afterok:ID[:ID...]] [--array=SPEC] SCRIPT`` prints a job
  ID (``ID;standin`` with --parsable) and, in a process of its own, waits for the jobs it
  depends on (never runs if one failed, as Slurm's DependencyNeverSatisfied), then runs SCRIPT
  with bash once per task of its array (``#SBATCH --array`` or --array), all tasks at once
  (at most N at once with ``%N``, as Slurm), with SLURM_ARRAY_TASK_ID, SLURM_ARRAY_JOB_ID,
  SLURM_JOB_ID and SLURM_NTASKS set, their output to ``#SBATCH --output`` (%x %A %a %j
  expanded). A dependency on an unknown job is refused as sbatch does.

Environment: ``STANDIN_LOG`` (JSON lines of the events, appended), ``STANDIN_BUILD_S`` and
``STANDIN_RUN_S`` (seconds a build and an impact sleep, default 0.5: only so that they take
some time; no test depends on how long), ``STANDIN_SYNC``, ``STANDIN_TOGETHER``,
``STANDIN_BUILD_UNTIL_<seed>`` and ``STANDIN_DEADLINE_S`` (above), ``STANDIN_FAIL`` (run
folder names, comma-separated, that fail at the end of their impact), ``STANDIN_FAIL_BUILD``
(seeds whose build fails), ``SBATCH_STANDIN_DIR`` (the stand-in Slurm's state: ``sbatch.jsonl``,
one line per submission, ``job_<ID>.done``, the end state of each job, and ``job_<ID>.err``, the
stand-in's own errors).
"""

import fcntl
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

NAMES = ("lmp", "mpirun", "srun", "sbatch")


def install(folder):
    """Write the stand-in executables into ``folder``; returns it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name in NAMES:
        path = folder / name
        path.write_text(f'#!/bin/sh\nexec "{sys.executable}" "{Path(__file__).resolve()}" '
                        f'{name} "$@"\n')
        path.chmod(0o755)
    return folder


def events(log):
    """The events of ``STANDIN_LOG`` ``log``, as dicts."""
    path = Path(log)
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def event(kind, **fields):
    log = os.environ.get("STANDIN_LOG")
    if log:
        line = json.dumps({"event": kind, "t": time.time(), "pid": os.getpid(), **fields})
        with open(log, "a") as f:
            f.write(line + "\n")


def _seconds(name):
    return float(os.environ.get(name, "0.5"))


def _listed(name):
    return [x for x in os.environ.get(name, "").split(",") if x]


def _marker(run, what):
    """The marker file ``<run>.<what>`` in ``STANDIN_SYNC`` (None without it)."""
    folder = os.environ.get("STANDIN_SYNC")
    return Path(folder) / f"{run}.{what}" if folder else None


def _mark(run, what):
    path = _marker(run, what)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("")


def _wait(run, others, what, why):
    """Wait until the marker ``<other>.<what>`` of every run of ``others`` exists; None, or
    past ``STANDIN_DEADLINE_S`` the message of the failure (printed and logged; ``why``: what
    the campaign did not do)."""
    if not others:
        return None
    limit = float(os.environ.get("STANDIN_DEADLINE_S", "120"))
    deadline = time.monotonic() + limit
    while os.environ.get("STANDIN_SYNC"):
        missing = [o for o in others if not _marker(o, what).is_file()]
        if not missing:
            return None
        if time.monotonic() > deadline:
            msg = (f"stand-in lmp {run}: DEADLINE: waited {limit:g} s for "
                   f"{', '.join(missing)} to {what.removesuffix('ed')}: {why}")
            break
        time.sleep(0.02)
    else:
        msg = f"stand-in lmp {run}: STANDIN_SYNC is not set: cannot wait for {others}"
    print(f"ERROR: {msg}", flush=True)
    event("deadline", run=run, missing=others, message=msg)
    return msg


def _together(run):
    """The other runs of ``run``'s group in STANDIN_TOGETHER."""
    for group in os.environ.get("STANDIN_TOGETHER", "").split():
        names = [x for x in group.split(",") if x]
        if run in names:
            return [x for x in names if x != run]
    return []


# ------------------------------------------------------------------------------------- lmp


def lmp(argv):
    started = []
    try:
        return _lmp(argv, started)
    finally:
        if started:
            _mark(started[0], "ended")


def _lmp(argv, started):
    variables, deck, log = {}, None, None
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "-var":
            variables[argv[i + 1]] = argv[i + 2]
            i += 3
        elif a in ("-in", "-log"):
            deck, log = (argv[i + 1], log) if a == "-in" else (deck, argv[i + 1])
            i += 2
        else:
            i += 1
    out = Path(variables["out"])
    seed, v = variables["seed"], variables["v"]
    name = out.name
    mode = [k for k in ("resume", "overwrite") if variables.get(k) == "yes"]
    event("start", run=name, seed=seed, v=v, mode=mode, np=os.environ.get("STANDIN_NP"),
          bind=os.environ.get("STANDIN_BIND"), cwd=os.getcwd(), deck=deck, argv=argv)
    _mark(name, "started")                          # after its start event: see _wait
    started.append(name)
    print(f"stand-in lmp: v = {v}, seed {seed}, out {out}")
    if not Path(deck).is_file():
        print(f"ERROR: Cannot open input script {deck}")
        return 1
    if (out / "run.json").is_file() and not mode:
        print(f"ERROR: impact.in: {out} holds a run (run.json): -var resume yes or "
              "-var overwrite yes")
        event("refused", run=name)
        return 1
    prefix = Path(os.path.normpath(Path.cwd() / f"../out/specimens/polycrystal_{seed}"))
    summary = prefix.parent / f"{prefix.name}_summary.json"
    if not summary.is_file():
        prefix.parent.mkdir(parents=True, exist_ok=True)
        lock = prefix.parent / f"{prefix.name}.building"
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            event("clash", run=name, seed=seed)
            print(f"ERROR: stand-in lmp: {prefix} is being built by another run")
            return 4
        event("build", run=name, seed=seed)
        print(f"impact: building the specimen {prefix}")
        time.sleep(_seconds("STANDIN_BUILD_S"))
        held = _wait(name, _listed(f"STANDIN_BUILD_UNTIL_{seed}"), "ended",
                     f"the build of seed {seed}'s specimen holds until they have ended, and the "
                     f"campaign did not run them while it was in flight")
        os.close(fd)
        if held:
            lock.unlink()
            return 6
        if seed in _listed("STANDIN_FAIL_BUILD"):
            lock.unlink()
            event("build failed", run=name, seed=seed)
            print("ERROR: stand-in lmp: the specimen build failed on purpose")
            return 5
        tmp = summary.with_suffix(".tmp")
        tmp.write_text(json.dumps({"seed": int(seed)}))
        # logged before the summary appears: a run that waits for it starts after this event
        event("built", run=name, seed=seed)
        tmp.replace(summary)
        lock.unlink()
    out.mkdir(parents=True, exist_ok=True)
    for f in ("complete.json", "run.json"):
        if (out / f).is_file() and "overwrite" in mode:
            (out / f).unlink()
    (out / "run.json").write_text(json.dumps({"v": float(v), "seed": int(seed)}))
    (out / "standin.json").write_text(json.dumps({"np": os.environ.get("STANDIN_NP"),
                                                  "mode": mode, "argv": argv}))
    others = _together(name)
    if _wait(name, others, "started", f"{name} waits for them in its impact, and the campaign "
             f"did not run them at once with it"):
        return 6
    time.sleep(_seconds("STANDIN_RUN_S"))
    if name in _listed("STANDIN_FAIL"):
        print("step 1000 ...\nERROR: stand-in lmp: the impact failed on purpose")
        event("failed", run=name)
        return 3
    if os.environ.get("STANDIN_DEMO") == "1":
        from dm2tools.synthetic import demo_run
        demo_run(out, v=float(v), seed=int(seed), nx=16, ny=20, n_grains=8, t_end=20e-9,
                 every=100)
    else:
        from dm2tools.synthetic import write_complete
        write_complete(out, 1000)
    print("Total wall time: 0:00:01")
    event("end", run=name, seed=seed)
    return 0


# ------------------------------------------------------------------------ mpirun and srun


def launcher(argv, flags):
    """``flags``: the options that give the rank count (``-np``, ``-n``, ``--ntasks``);
    ``--bind-to X`` is passed on as STANDIN_BIND=X."""
    n, i = None, 0
    os.environ.pop("STANDIN_BIND", None)
    while i < len(argv) and argv[i].startswith("-"):
        a = argv[i]
        key, _, value = a.partition("=")
        if key in flags or key == "--bind-to":
            if not value:
                value = argv[i + 1]
                i += 1
            if key == "--bind-to":
                os.environ["STANDIN_BIND"] = value
            else:
                n = value
        i += 1
    if n is None or not argv[i:]:
        print(f"stand-in launcher: usage: {flags[0]} N command ...", file=sys.stderr)
        return 2
    os.environ["STANDIN_NP"] = str(n)
    os.execvp(argv[i], argv[i:])


# ----------------------------------------------------------------------------------- sbatch


def parse_array(spec):
    """The task IDs of an --array SPEC (``0-4``, ``1,3,5-7``, ``%N`` ignored: see
    :func:`array_throttle`)."""
    ids = []
    for part in spec.split("%")[0].split(","):
        lo, _, hi = part.partition("-")
        ids += list(range(int(lo), int(hi or lo) + 1))
    return ids


def array_throttle(spec):
    """The N of an --array SPEC's ``%N`` (the most tasks at once), or None."""
    return int(spec.split("%")[1]) if spec and "%" in spec else None


def script_options(script):
    """{option: value} of the script's #SBATCH lines (before its first command)."""
    opts = {}
    for line in Path(script).read_text().splitlines()[1:]:
        if line.startswith("#SBATCH"):
            m = re.match(r"#SBATCH\s+(--[\w-]+)(?:[= ](.*))?$", line)
            if m:
                opts[m.group(1)] = (m.group(2) or "").strip()
        elif line.strip() and not line.startswith("#"):
            break
    return opts


def sbatch(argv):
    state = Path(os.environ["SBATCH_STANDIN_DIR"])
    state.mkdir(parents=True, exist_ok=True)
    parsable, deps, array, i = False, [], None, 0
    while i < len(argv) and argv[i].startswith("-"):
        key, _, value = argv[i].partition("=")
        if key in ("--dependency", "--array") and not value:
            value = argv[i + 1]
            i += 1
        if key == "--parsable":
            parsable = True
        elif key == "--dependency":
            kind, *ids = value.split(":")
            if kind != "afterok" or not ids:
                print(f"stand-in sbatch: only afterok:ID[:ID...] is known, got {value!r}",
                      file=sys.stderr)
                return 1
            deps += ids
        elif key == "--array":
            array = value
        i += 1
    script = Path(argv[i]).resolve()
    opts = script_options(script)
    array = array or opts.get("--array")
    with open(state / "lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        known = [json.loads(x)["id"] for x in (state / "sbatch.jsonl").read_text().splitlines()] \
            if (state / "sbatch.jsonl").is_file() else []
        unknown = [d for d in deps if d not in known]
        if unknown:
            print("sbatch: error: Batch job submission failed: Job dependency problem "
                  f"(unknown job {','.join(unknown)})", file=sys.stderr)
            return 1
        jid = str(1001 + len(known))
        spec = {"id": jid, "argv": argv, "script": str(script), "after": deps,
                "array": array, "name": opts.get("--job-name", script.name),
                "output": opts.get("--output", str(state / "slurm-%j.out")),
                "ntasks": opts.get("--ntasks", "1")}
        with open(state / "sbatch.jsonl", "a") as f:
            f.write(json.dumps(spec) + "\n")
    with open(state / f"job_{jid}.err", "w") as err:
        subprocess.Popen([sys.executable, str(Path(__file__).resolve()), "sbatch-job",
                          str(state), jid], start_new_session=True, stdin=subprocess.DEVNULL,
                         stdout=err, stderr=subprocess.STDOUT)
    print(f"{jid};standin" if parsable else f"Submitted batch job {jid}")
    return 0


def _done(folder, jid, **result):
    tmp = folder / f"job_{jid}.done.tmp"
    tmp.write_text(json.dumps(result))
    tmp.replace(folder / f"job_{jid}.done")


def sbatch_job(state, jid):
    """The job ``jid`` of the stand-in Slurm: its dependencies, then its tasks at once."""
    state = Path(state)
    spec = next(s for s in map(json.loads, (state / "sbatch.jsonl").read_text().splitlines())
                if s["id"] == jid)
    deadline = time.time() + 300
    for dep in spec["after"]:
        done = state / f"job_{dep}.done"
        while not done.is_file():
            if time.time() > deadline or (state / "cancel").is_file():
                _done(state, jid, state="cancelled")
                return 1
            time.sleep(0.05)
        if json.loads(done.read_text())["state"] != "ok":
            _done(state, jid, state="never", reason=f"DependencyNeverSatisfied ({dep})")
            return 0
    tasks = parse_array(spec["array"]) if spec["array"] else [None]
    most = array_throttle(spec["array"]) or len(tasks)
    procs = []
    for task in tasks:
        while sum(p.poll() is None for _, p in procs) >= most:       # %N: N tasks at once
            time.sleep(0.05)
        env = dict(os.environ, SLURM_JOB_ID=jid if task is None else f"{jid}_{task}",
                   SLURM_NTASKS=spec["ntasks"], SLURM_JOB_NAME=spec["name"])
        if task is not None:
            env.update(SLURM_ARRAY_TASK_ID=str(task), SLURM_ARRAY_JOB_ID=jid)
        out = (spec["output"].replace("%x", spec["name"]).replace("%A", jid)
               .replace("%a", str(task)).replace("%j", env["SLURM_JOB_ID"]))
        with open(out, "w") as f:
            procs.append((task, subprocess.Popen(["bash", spec["script"]], stdout=f,
                                                 stderr=subprocess.STDOUT, env=env,
                                                 stdin=subprocess.DEVNULL)))
    rcs = {str(task): p.wait() for task, p in procs}
    _done(state, jid, state="ok" if not any(rcs.values()) else "failed", rc=rcs)
    return 0


def wait_jobs(state, timeout=300):
    """Wait until every job submitted to the stand-in Slurm ``state`` has ended; returns
    {ID: end state (dict)}."""
    state = Path(state)
    ids = [json.loads(x)["id"] for x in (state / "sbatch.jsonl").read_text().splitlines()]
    deadline = time.time() + timeout
    while not all((state / f"job_{j}.done").is_file() for j in ids):
        errors = "".join((state / f"job_{j}.err").read_text() for j in ids
                         if (state / f"job_{j}.err").is_file())
        if time.time() > deadline or errors:
            (state / "cancel").write_text("")         # the jobs still waiting give up
            raise TimeoutError(f"stand-in Slurm jobs {ids} did not end in {timeout} s"
                               if not errors else f"the stand-in Slurm failed: {errors}")
        time.sleep(0.1)
    return {j: json.loads((state / f"job_{j}.done").read_text()) for j in ids}


def submissions(state):
    """The submissions to the stand-in Slurm ``state``, in order (dicts)."""
    path = Path(state) / "sbatch.jsonl"
    return [json.loads(x) for x in path.read_text().splitlines()] if path.is_file() else []


def main(argv):
    name, args = argv[0], argv[1:]
    if name == "lmp":
        return lmp(args)
    if name == "mpirun":
        return launcher(args, ("-np", "-n", "--np"))
    if name == "srun":
        return launcher(args, ("-n", "--ntasks"))
    if name == "sbatch":
        return sbatch(args)
    if name == "sbatch-job":
        return sbatch_job(*args)
    print(f"campaign_standins.py: unknown stand-in {name!r}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
