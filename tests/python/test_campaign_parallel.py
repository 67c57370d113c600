"""``dm2 campaign --jobs`` (several runs at once on this machine) and ``dm2 campaign --slurm``
(job arrays and a report job for a cluster), with stand-ins for lmp, mpirun, srun and sbatch
(campaign_standins.py): the runs overlap in time, a seed's specimen is built once and never by
two runs at once, a failure does not stop the others, the Slurm scripts map every task to its
run and wait for what they need, and the whole Slurm campaign runs here end to end.

No assertion depends on timing (issue 25): what must overlap or come first is made so by the
stand-ins waiting on each other's marker files (``STANDIN_TOGETHER``: runs that wait until the
others of their group have started; ``STANDIN_BUILD_UNTIL_<seed>``: a build held until given
runs have ended; see campaign_standins.py). A campaign that runs them one after the other makes
a stand-in wait past its deadline (120 s), and the test fails with a message saying what did not
run at once; a campaign that runs them at once passes however slow the machine. "At most N at
once" is read from the logged start and end events: the campaign enforces it."""

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import campaign_standins as standins
from dm2tools.campaign import ImpactDeck, plan, resolve_jobs, usable_cores

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def site(tmp_path, dm2_env):
    """A stand-in world: bin/ (the stand-ins, first on PATH), inputs/impact.in (a deck the
    stand-in lmp takes), the specimens in out/specimens/ beside it, the runs in camp/; run(...)
    runs dm2 there."""
    bin_dir = standins.install(tmp_path / "bin")
    deck = tmp_path / "inputs" / "impact.in"
    deck.parent.mkdir()
    deck.write_text("# the stand-in lmp reads no deck\n")
    log = tmp_path / "events.jsonl"
    # the sleeps of a build and an impact only make them take some time: no assertion depends
    # on how long (the order and overlap the tests need are held by STANDIN_SYNC's markers)
    env = dict(dm2_env, PATH=f"{bin_dir}:{dm2_env['PATH']}", STANDIN_LOG=str(log),
               STANDIN_BUILD_S="0.1", STANDIN_RUN_S="0.1", STANDIN_SYNC=str(tmp_path / "sync"),
               SBATCH_STANDIN_DIR=str(tmp_path / "slurm-state"))
    env["PYTHONPATH"] = f"{Path(__file__).parent}:{env.get('PYTHONPATH', '')}"

    class Site:
        root, camp, specimens = tmp_path, tmp_path / "camp", tmp_path / "out" / "specimens"
        state = tmp_path / "slurm-state"

        def __init__(self):
            self.deck, self.bin, self.log, self.env = deck, bin_dir, log, env

        def run(self, *args, check=True, **extra):
            argv = [sys.executable, "-m", "dm2tools", "campaign", *map(str, args)]
            if "--deck" not in args:
                argv += ["--deck", str(deck)]
            if "--runs" not in args:
                argv += ["--runs", str(self.camp)]
            proc = subprocess.run(argv, env=dict(env, **extra), cwd=tmp_path,
                                  capture_output=True, text=True, timeout=600)
            self.no_deadline()
            if check:
                assert proc.returncode == 0, f"{argv}:\n{proc.stdout}\n{proc.stderr[-3000:]}"
            return proc

        def events(self):
            return standins.events(log)

        def no_deadline(self):
            """Fail with their messages if stand-ins waited past their deadline for runs
            that should have been in flight at the same time."""
            late = [e["message"] for e in self.events() if e["event"] == "deadline"]
            if late:
                pytest.fail("\n".join(late), pytrace=False)

        def wait_jobs(self):
            """standins.wait_jobs, then :meth:`no_deadline`."""
            ends = standins.wait_jobs(self.state)
            self.no_deadline()
            return ends

        def built(self, seed):
            (self.specimens).mkdir(parents=True, exist_ok=True)
            (self.specimens / f"polycrystal_{seed}_summary.json").write_text("{}")

    return Site()


def intervals(events):
    """{run: (start, end)} of the runs that ended, from the stand-in's events."""
    start = {e["run"]: e["t"] for e in events if e["event"] == "start"}
    return {e["run"]: (start[e["run"]], e["t"]) for e in events if e["event"] == "end"}


def most_at_once(spans):
    """The largest number of the intervals ``spans`` that overlap at one time."""
    marks = sorted([(a, 1) for a, b in spans] + [(b, -1) for a, b in spans])
    n = best = 0
    for _, d in marks:
        n += d
        best = max(best, n)
    return best


def local(site, *args, **extra):
    return site.run("--np", 1, "--lmp", site.bin / "lmp", "--mpirun", site.bin / "mpirun",
                    "--no-analyze", *args, **extra)


# ------------------------------------------------------------------------------ --jobs here


def test_jobs_run_at_once_and_build_each_specimen_once(site):
    """3 velocities x 2 seeds, --jobs 2, seed 2's specimen slow to build: two runs at a time
    (never three), every run in its folder with its velocity and seed, each specimen built
    once, no two builds of one specimen at once, a seed's other runs start only once its
    specimen is built, and meanwhile the runs of the other seed go ahead of them."""
    # the builders v89_s1 and v89_s2 each wait until the other has started (two at once);
    # seed 2's build holds until seed 1's other runs have ended (they go ahead of seed 2's)
    local(site, "--seeds", 2, "--velocities", 89, 175, 250, "--jobs", 2,
          STANDIN_TOGETHER="v89_s1,v89_s2", STANDIN_BUILD_UNTIL_2="v175_s1,v250_s1")
    ev = site.events()
    assert [e for e in ev if e["event"] == "clash"] == []
    spans = intervals(ev)
    assert sorted(spans) == sorted(f"v{v}_s{s}" for v in (89, 175, 250) for s in (1, 2))
    assert most_at_once(spans.values()) == 2
    # runs at once are not bound: Open MPI's default binding put every 1-rank mpirun on core 0
    assert {e["bind"] for e in ev if e["event"] == "start"} == {"none"}
    for v in (89, 175, 250):
        for s in (1, 2):
            run = json.loads((site.camp / f"v{v}_s{s}" / "run.json").read_text())
            assert run == {"v": v, "seed": s}
            assert (site.camp / f"v{v}_s{s}" / "complete.json").is_file()
            assert (site.camp / f"v{v}_s{s}" / "screen.txt").read_text().startswith(
                f"stand-in lmp: v = {v}, seed {s}")
    for s in ("1", "2"):
        builds = [e for e in ev if e["event"] == "build" and e["seed"] == s]
        assert [e["run"] for e in builds] == [f"v89_s{s}"]
        built = next(e["t"] for e in ev if e["event"] == "built" and e["seed"] == s)
        for v in (175, 250):
            assert spans[f"v{v}_s{s}"][0] >= built
    assert spans["v250_s1"][0] < spans["v175_s2"][0]


def test_runs_of_one_seed_wait_for_its_specimen_only(site):
    """One seed, 3 velocities, --jobs 3: the first run builds the specimen alone; the two
    others start when it is built (not when that run ends) and run together."""
    # each of the three waits, after the build, until the two others have started: v89_s1
    # ends only after they started, and the three are in flight at one time
    local(site, "--seeds", 1, "--velocities", 89, 175, 250, "--jobs", 3,
          STANDIN_TOGETHER="v89_s1,v175_s1,v250_s1")
    ev = site.events()
    assert [e for e in ev if e["event"] == "clash"] == []
    assert [e["run"] for e in ev if e["event"] == "build"] == ["v89_s1"]
    built = next(e["t"] for e in ev if e["event"] == "built")
    spans = intervals(ev)
    for run in ("v175_s1", "v250_s1"):
        assert built <= spans[run][0] < spans["v89_s1"][1]
    assert most_at_once(spans.values()) == 3


def test_jobs_1_runs_one_after_the_other(site):
    site.built(1)
    site.built(2)
    local(site, "--seeds", 2, "--velocities", 89)
    spans = intervals(site.events())
    assert len(spans) == 2 and most_at_once(spans.values()) == 1
    # one run at a time keeps mpirun's own binding (one rank to a core)
    assert {e["bind"] for e in site.events() if e["event"] == "start"} == {None}


def test_a_failure_does_not_stop_the_other_runs(site):
    """v175_s1 fails in its impact, v89_s2 in its specimen's build: the others run, v175_s2
    (whose specimen v89_s2 was to build) is not started, and the exit names them all with the
    last lines of the failed runs' screen.txt."""
    p = local(site, "--seeds", 2, "--velocities", 89, 175, "--jobs", 2, check=False,
              STANDIN_FAIL="v175_s1", STANDIN_FAIL_BUILD="2")
    assert p.returncode == 1
    assert (site.camp / "v89_s1" / "complete.json").is_file()
    assert not (site.camp / "v175_s2").exists()
    err = p.stderr
    assert "2 run(s) failed: " in err and "v175_s1" in err and "v89_s2" in err
    assert "not run: v175_s2" in err
    assert "the impact failed on purpose" in err and "the specimen build failed on purpose" in err
    assert "exited with 3" in err and "exited with 5" in err
    assert "no analysis and no report" in err
    # the failure was told as it happened, with its tail, on stdout
    assert "[campaign] FAILED v175_s1" in p.stdout
    # a second campaign does the rest (the failed build again, then its seed's other run)
    local(site, "--seeds", 2, "--velocities", 89, 175, "--jobs", 2)
    for run in ("v89_s1", "v89_s2", "v175_s1", "v175_s2"):
        assert (site.camp / run / "complete.json").is_file()


@pytest.mark.parametrize("value", ["0", "-1", "x", "1.5", ""])
def test_bad_jobs_values_are_refused(site, value):
    p = site.run("--jobs", value, "--dry-run", check=False)
    assert p.returncode == 2
    assert "argument --jobs: must be a positive integer" in p.stderr
    assert "'auto'" in p.stderr and repr(value) in p.stderr


def test_jobs_auto_is_cores_over_np(site):
    cores = usable_cores()
    assert resolve_jobs("auto", np=1) == cores
    assert resolve_jobs("auto", np=cores) == 1 and resolve_jobs("auto", np=4 * cores) == 1
    with pytest.raises(ValueError, match="positive integer or 'auto'"):
        resolve_jobs(0)
    out = site.run("--jobs", "auto", "--np", 1, "--dry-run").stdout
    assert (f"{cores} runs at once" in out) == (cores > 1)


def test_report_only_runs_nothing_and_needs_complete_runs(site):
    """--report-only (the Slurm report job) starts no LAMMPS: with a run not complete it
    refuses, naming it, and writes nothing."""
    done = site.camp / "v89_s1"
    done.mkdir(parents=True)
    (done / "complete.json").write_text('{"complete": true}')
    p = site.run("--seeds", 2, "--velocities", 89, "--report-only", "--lmp", site.bin / "lmp",
                 check=False)
    assert p.returncode == 1
    assert "not complete (no complete.json): v89_s2; nothing written" in p.stderr
    assert site.events() == [] and not (site.camp / "report").exists()
    p = site.run("--report-only", "--no-analyze", check=False)
    assert p.returncode == 2 and "--report-only and --no-analyze exclude each other" in p.stderr


# ----------------------------------------------------------------------------- --slurm DIR


def sbatch_options(script):
    """The #SBATCH lines of a script, in order."""
    return [line[len("#SBATCH "):] for line in Path(script).read_text().splitlines()
            if line.startswith("#SBATCH ")]


def array_range(script):
    spec = next(o for o in sbatch_options(script) if o.startswith("--array="))
    return standins.parse_array(spec.split("=", 1)[1])


def table(folder):
    rows = [line.split("\t") for line in (Path(folder) / "runs.tsv").read_text().splitlines()
            if not line.startswith("#")]
    return {int(r[0]): r[1:] for r in rows}


def test_slurm_scripts(site):
    """The scripts of 3 velocities x 2 seeds with v89_s1 complete and seed 2's specimen built:
    builders.sh holds the first run to do of seed 1 (it builds the specimen), runs.sh the
    other four; the arrays cover the table's tasks once each; the table maps every task to
    its velocity, seed and folder (and seed 1's runs to their builder); the dependencies;
    the #SBATCH lines; the scripts source env.sh and cd to the deck's folder; bash -n."""
    site.built(2)
    done = site.camp / "v89_s1"
    done.mkdir(parents=True)
    (done / "run.json").write_text("{}")
    (done / "complete.json").write_text('{"complete": true}')
    folder = site.root / "slurm"
    p = site.run("--seeds", 2, "--velocities", 89, 175, 250, "--np", 3, "--out",
                 site.root / "report", "--slurm", folder, "--partition", "short", "--time",
                 "02:00:00", "--account", "proj7", "--sbatch-extra", "--qos long --mem=2G",
                 "--lmp", "lmp")
    rows = table(folder)
    expected = [(175, 1), (89, 2), (175, 2), (250, 1), (250, 2)]      # builder first
    assert sorted(rows) == list(range(5))
    for task, (v, s) in enumerate(expected):
        out = site.camp / f"v{v}_s{s}"
        after = str(site.camp / "v175_s1") if s == 1 and task > 0 else "-"
        assert rows[task] == [f"{v}", f"{s}", str(out), after,
                              str(site.specimens / f"polycrystal_{s}")]
    builders, runs, report = (folder / n for n in ("builders.sh", "runs.sh", "report.sh"))
    assert array_range(builders) == [0] and array_range(runs) == [1, 2, 3, 4]
    assert sorted(array_range(builders) + array_range(runs)) == sorted(rows)
    common = ["--partition=short", "--time=02:00:00", "--account=proj7", "--qos long",
              "--mem=2G"]
    assert sbatch_options(builders) == ["--job-name=dm2-builders", "--array=0-0",
                                        f"--output={folder}/logs/%x-%A_%a.out", "--ntasks=3",
                                        *common]
    assert sbatch_options(runs)[:2] == ["--job-name=dm2-runs", "--array=1-4"]
    assert sbatch_options(report) == ["--job-name=dm2-report",
                                      f"--output={folder}/logs/%x-%j.out", "--ntasks=1",
                                      "--cpus-per-task=3", *common]
    for script in (builders, runs, report, folder / "submit.sh"):
        assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
        assert os.access(script, os.X_OK)
    for script in (builders, runs):
        text = script.read_text()
        assert f"source {REPO / 'env.sh'}\n" in text
        assert f"\ncd {site.deck.parent}\n" in text
        assert 'srun -n 3 lmp -nocite -log "${out}/log.setup.lammps" -in impact.in -var v ' \
               '"${v}" -var seed "${seed}" -var out "${out}"' in text
    rep = report.read_text()
    assert f"source {REPO / 'env.sh'}\n" in rep
    assert rep.rstrip().endswith(
        f"exec dm2 campaign --report-only --velocities 89 175 250 --seeds 2 --seed0 1 --runs "
        f"{site.camp} --out {site.root / 'report'} --deck {site.deck} --quiet")
    # the dependencies: runs after builders, the report after both, IDs without ";cluster"
    lines = (folder / "submit.sh").read_text().splitlines()
    assert f"builders=$(sbatch --parsable {builders}); builders=${{builders%%;*}}" in lines
    assert (f"runs=$(sbatch --parsable --dependency=afterok:$builders {runs}); "
            f"runs=${{runs%%;*}}") in lines
    assert (f"report=$(sbatch --parsable --dependency=afterok:$builders:$runs {report}); "
            f"report=${{report%%;*}}") in lines
    assert [x.strip() for x in p.stdout.splitlines() if "sbatch" in x] == \
        [x for x in lines if "sbatch" in x and not x.startswith("#")]
    assert "1 complete" in p.stdout and "5 run(s) to do" in p.stdout


def test_slurm_without_missing_specimens_is_one_array(site):
    """Every specimen built: one array of all runs, no builders, the report after it;
    --no-analyze: no report job; --jobs N throttles the array."""
    site.built(1)
    site.built(2)
    folder = site.root / "slurm"
    site.run("--seeds", 2, "--velocities", 89, 175, "--slurm", folder, "--no-analyze",
             "--jobs", 3)
    assert not (folder / "builders.sh").exists() and not (folder / "report.sh").exists()
    assert array_range(folder / "runs.sh") == [0, 1, 2, 3]
    assert "--array=0-3%3" in sbatch_options(folder / "runs.sh")
    assert all(row[3] == "-" for row in table(folder).values())
    assert "--dependency" not in (folder / "submit.sh").read_text()


@pytest.mark.parametrize("args, code, message", [
    (["--submit"], 2, "--submit: only with --slurm DIR"),
    (["--partition", "p"], 2, "--partition: only with --slurm DIR"),
    (["--slurm", "S", "--jobs", "auto"], 2, "'auto' counts this machine's cores"),
    (["--slurm", "S", "--time", "1h"], 2, "argument --time: must be a Slurm time limit"),
    (["--slurm", "S", "--launcher", "ssh"], 2, "argument --launcher: invalid choice"),
    (["--slurm", "S", "--ntasks-per-run", "0"], 2, "argument --ntasks-per-run: must be a "
                                                    "positive integer"),
    (["--slurm", "S", "--partition", "a b"], 1, "--partition must be one word"),
    (["--slurm", "S", "--sbatch-extra", "qos=long"], 1, "--sbatch-extra must be sbatch "
                                                         "options"),
    (["--slurm", "S", "--report-only"], 2, "--report-only and --slurm exclude each other"),
])
def test_slurm_options_are_checked(site, args, code, message):
    p = site.run(*args, check=False)
    assert p.returncode == code and message in p.stderr, p.stderr
    assert not (site.root / "S").exists()


def test_slurm_task_decides_the_run_mode_as_run_mode(site):
    """A task looks at its folder when it runs, as dm2tools.campaign.run_mode does: new, to
    resume (run.json and a checkpoint), to run again (run.json only), complete (skipped, and
    run again with --force); a task whose builder has not completed refuses to start."""
    for s in (1, 2, 3, 4):
        site.built(s)
    folder = site.root / "slurm"
    site.run("--seeds", 4, "--velocities", 89, "--slurm", folder, "--no-analyze", "--lmp",
             site.bin / "lmp", "--np", 2)
    runs = {s: site.camp / f"v89_s{s}" for s in (1, 2, 3, 4)}
    for s, files in ((2, ["run.json"]), (3, ["run.json", "checkpoint.500.restart"]),
                     (4, ["run.json", "complete.json"])):
        runs[s].mkdir(parents=True)
        for f in files:
            (runs[s] / f).write_text('{"complete": true}' if f == "complete.json" else "{}")
    deck = ImpactDeck(site.deck)
    expected = {r.seed: r for r in plan(deck, [89.0], [1, 2, 3, 4], site.camp)}
    rows = table(folder)
    for task, row in rows.items():
        p = subprocess.run(["bash", str(folder / "runs.sh")], capture_output=True, text=True,
                           env=dict(site.env, SLURM_ARRAY_TASK_ID=str(task)))
        assert p.returncode == 0, p.stdout + p.stderr
    started = {e["seed"]: e for e in site.events() if e["event"] == "start"}
    assert sorted(started) == ["1", "2", "3"] and expected[4].done
    for s in (1, 2, 3):
        assert started[str(s)]["argv"] == expected[s].cmd[4:]     # lmp's args, mode included
        assert started[str(s)]["np"] == "2"
    # --force: the complete run again, over its folder
    site.run("--seeds", 4, "--velocities", 89, "--slurm", folder, "--no-analyze", "--lmp",
             site.bin / "lmp", "--force")
    task = next(t for t, row in table(folder).items() if row[1] == "4")
    p = subprocess.run(["bash", str(folder / "runs.sh")], capture_output=True, text=True,
                       env=dict(site.env, SLURM_ARRAY_TASK_ID=str(task)))
    assert p.returncode == 0, p.stderr
    assert site.events()[-1]["run"] == "v89_s4" and site.events()[-1]["event"] == "end"
    assert "overwrite" in next(e for e in site.events()[::-1] if e["event"] == "start")["mode"]
    # a run after a builder that has not completed: refused, lmp not started
    n = len(site.events())
    site.run("--seeds", 1, "--seed0", 9, "--velocities", 89, 175, "--slurm", folder,
             "--no-analyze", "--lmp", site.bin / "lmp")
    p = subprocess.run(["bash", str(folder / "runs.sh")], capture_output=True, text=True,
                       env=dict(site.env, SLURM_ARRAY_TASK_ID="1"))
    assert p.returncode == 3 and "its specimen" in p.stderr and "is not built" in p.stderr
    assert len(site.events()) == n


def slurm_world(site):
    """The stand-in sbatch on PATH: check that the real one is not what runs."""
    assert shutil.which("sbatch", path=site.env["PATH"]) == str(site.bin / "sbatch")
    return site.state


def test_slurm_submit_end_to_end(site):
    """dm2 campaign --slurm DIR --submit with the stand-in sbatch and srun: the builder array,
    the runs array after it, the report job after both, each given the IDs of those before;
    every run made by its task with its ranks, one build per specimen, and the report of all
    runs (the stand-in lmp writes synthetic runs the analysis takes)."""
    state = slurm_world(site)
    folder = site.root / "slurm"
    report = site.root / "validation"
    p = site.run("--seeds", 1, "--seed0", 4, "--velocities", 89, 175, "--out", report,
                 "--slurm", folder, "--submit", "--ntasks-per-run", 2, "--lmp",
                 site.bin / "lmp", STANDIN_DEMO="1")
    ends = site.wait_jobs()
    subs = standins.submissions(state)
    assert [Path(s["script"]).name for s in subs] == ["builders.sh", "runs.sh", "report.sh"]
    ids = [s["id"] for s in subs]
    assert [s["after"] for s in subs] == [[], [ids[0]], [ids[0], ids[1]]]
    assert all("--parsable" in s["argv"] for s in subs)
    assert {j: e["state"] for j, e in ends.items()} == dict.fromkeys(ids, "ok"), ends
    assert json.loads((folder / "jobs.json").read_text()) == dict(zip(
        ["builders", "runs", "report"], ids))
    assert f"submitted builders.sh (1 tasks): job {ids[0]}" in p.stdout
    assert f"submitted report.sh: job {ids[2]}, after {ids[0]} {ids[1]}" in p.stdout
    ev = site.events()
    assert [e["run"] for e in ev if e["event"] == "build"] == ["v89_s4"]
    assert [e for e in ev if e["event"] == "clash"] == []
    for v in (89, 175):
        run = site.camp / f"v{v}_s4"
        assert json.loads((run / "run.json").read_text())["v"] == v
        assert json.loads((run / "run.json").read_text())["seed"] == 4
        assert json.loads((run / "standin.json").read_text())["np"] == "2"
        assert (run / "analysis" / "metrics.json").is_file()
    text = (report / "report.md").read_text()
    assert "89 m/s × 1" in text and "175 m/s × 1" in text
    assert "Generated by `dm2 campaign --report-only --velocities 89 175 " in text
    logs = sorted(x.name for x in (folder / "logs").iterdir())
    assert logs == [f"dm2-builders-{ids[0]}_0.out", f"dm2-report-{ids[2]}.out",
                    f"dm2-runs-{ids[1]}_1.out"]


def test_slurm_arrays_run_every_task_with_mpirun(site):
    """3 velocities x 2 seeds, --launcher mpirun, no analysis, the tasks of each array run at
    once by the stand-in: every run folder made by the task of its table row, with its
    velocity and seed, each specimen built once and no two builds at once."""
    slurm_world(site)
    folder = site.root / "slurm"
    site.run("--seeds", 2, "--velocities", 89, 175, 250, "--slurm", folder, "--submit",
             "--no-analyze", "--launcher", "mpirun", "--mpirun", site.bin / "mpirun", "--np",
             3, "--lmp", site.bin / "lmp",
             # the tasks of an array each wait until the others of that array have started
             STANDIN_TOGETHER="v89_s1,v89_s2 v175_s1,v175_s2,v250_s1,v250_s2")
    ends = site.wait_jobs()
    assert [e["state"] for e in ends.values()] == ["ok", "ok"], ends
    ev = site.events()
    assert [e for e in ev if e["event"] == "clash"] == []
    assert sorted(e["run"] for e in ev if e["event"] == "build") == ["v89_s1", "v89_s2"]
    for task, (v, s, out, after, specimen) in table(folder).items():
        run = json.loads((Path(out) / "run.json").read_text())
        assert run == {"v": float(v), "seed": int(s)} and Path(out).name == f"v{v}_s{s}"
        assert json.loads((Path(out) / "standin.json").read_text())["np"] == "3"
        assert (Path(out) / "complete.json").is_file()
    assert len(table(folder)) == 6
    spans = intervals(ev)
    assert most_at_once([spans["v89_s1"], spans["v89_s2"]]) == 2       # one array, at once
    assert most_at_once([spans[f"v{v}_s{s}"] for v in (175, 250) for s in (1, 2)]) == 4
    assert re.search(r"\[dm2 campaign\] task 0: .*v89_s1 complete",
                     next((folder / "logs").glob("dm2-builders-*_0.out")).read_text())
