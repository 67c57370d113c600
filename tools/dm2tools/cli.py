"""The ``dm2`` command: the analyses of DM2 impact runs, the report and the campaign.

    dm2 analyze out/impact_89 [out/impact_250 ...]   all analyses, figures, metrics, report
    dm2 report out/impact_89 [...]                   the report from existing metrics
    dm2 campaign --seeds 5 --seed0 12345 --velocities 89 175 250 --np 2 --out docs/validation
                                                     LAMMPS runs in out/campaign/, analyses,
                                                     the validation report in --out
                 ... --np 1 --jobs auto              as many runs at once as cores // --np
                 ... --slurm DIR [--submit]          Slurm job arrays and the report job
    dm2 front | stress | freesurface | vortices | distributions | ejecta RUN
                                                     one analysis, its summary and figures
    dm2 movie RUN [--out FILE] [--every N] [--fps F] the velocity field over time (mp4, GIF)
    dm2 calibrate ...                                the Hugoniot calibration (issue 5)
    dm2 strips [--velocities 89 250]                 the shock-speed deficit taken apart on
                                                     strips (dm2tools.strips; LAMMPS runs in
                                                     out/strips/, the tables)
    dm2 anchors [--density F]                        porous copper's Hugoniot, the lattice's
                                                     sound speeds (anchors of R1, R2)

Every command that analyses first checks the run folders (dm2tools.rundir.check_run:
complete.json, run.json's keys, the dump's frames against run.json, the other outputs) and
refuses, writing nothing, when one has a problem; ``--partial`` analyses an incomplete run
and marks the report "PARTIAL RUN:".

Run ``dm2 <command> --help`` for the options. ``dm2 analyze`` writes each run's figures and
its ``metrics.json`` to ``<run>/analysis/``, and ``report.md``, the report's ``metrics.json``
(all runs, mean and std per velocity, verdicts) and ``figures/`` to the run directory for one
run and to ``report/`` in the runs' common parent for several. With ``--out DIR`` everything
goes under DIR and nothing into the run folders: the report there, each run's figures and
metrics.json in ``DIR/analysis/`` (one run) or ``DIR/<run folder's name>/analysis/`` (several;
``dm2 report`` takes those folders). The report names the command that made it on its first
lines. ``dm2 analyze`` prints a line per phase (check, breaks, dump, analyses, metrics,
figures, report) with its seconds to stderr (not with ``--quiet``).
"""

import argparse
import json
import shlex
import sys
from pathlib import Path

from . import __version__

def _registry():
    from .catalog import REGISTRY
    return REGISTRY


def _options(args, names=None):
    """Per-analysis keyword options from the command line (the declared
    :class:`~dm2tools.registry.CliOption` of the analyses ``names``, default all)."""
    return _registry().keyword_options(vars(args), names)


def cmd_analyze(args):
    from .pipeline import Progress, analyze_and_report

    names = args.only.split(",") if args.only else None
    analyze_and_report(args.runs, args.out, names, not args.no_figures, not args.quiet,
                       _options(args), command=getattr(args, "command_line", None),
                       partial=args.partial, analysis_out=args.out,
                       progress=Progress(enabled=not args.quiet))
    return 0


def cmd_report(args):
    from .pipeline import check_runs, default_report_dir
    from .report import build_report, load_run_metrics
    from .rundir import RUN_JSON_NAME, RunRefused

    # a run folder (with its run.json) is checked as dm2 analyze checks it; a folder that only
    # holds analysis/metrics.json is reported from those metrics (their "partial" flag)
    real = [r for r in args.runs if (Path(r) / RUN_JSON_NAME).is_file()]
    check_runs(real, partial=args.partial)
    metrics = [load_run_metrics(r) for r in args.runs]
    marked = [f"{r}: analysis/metrics.json is of a partial analysis ({'; '.join(m['problems'])})"
              for r, m in zip(args.runs, metrics) if m.get("partial")]
    if marked and not args.partial:
        raise RunRefused("\n".join(marked) + "\n  (--partial reports them, marked "
                                              "'PARTIAL RUN:'); nothing written")
    figs = {}
    for r, m in zip(args.runs, metrics):
        folder = Path(r) / "analysis"
        figs[m["run"]] = {p.stem: str(p) for p in sorted(folder.glob("*.png"))}
    out = Path(args.out) if args.out else default_report_dir(args.runs)
    report, mpath = build_report(metrics, out, figs, command=getattr(args, "command_line", None),
                                 detector=not args.no_detector_check)
    print(f"[dm2] report: {report}  metrics: {mpath}")
    return 0


SLURM_ONLY = ("submit", "partition", "time", "account", "ntasks_per_run", "sbatch_extra",
              "launcher")


def campaign_arguments(args, ap_error):
    """The checks of ``dm2 campaign``'s options that argparse cannot make alone; each error
    names the option and what it allows (``ap_error``: the parser's error, exit 2)."""
    if not args.slurm:
        given = [f"--{n.replace('_', '-')}" for n in SLURM_ONLY
                 if getattr(args, n) not in (None, False)]
        if given:
            ap_error(f"{', '.join(given)}: only with --slurm DIR (the Slurm scripts' options)")
    else:
        if args.jobs == "auto":
            ap_error("argument --jobs: 'auto' counts this machine's cores; with --slurm give "
                     "a number (the most array tasks at once) or leave it out (no limit)")
        if args.report_only:
            ap_error("--report-only and --slurm exclude each other (the Slurm report job is "
                     "dm2 campaign --report-only)")
    if args.report_only and args.no_analyze:
        ap_error("--report-only and --no-analyze exclude each other (--report-only runs no "
                 "LAMMPS and only analyses)")


def cmd_campaign(args):
    from .campaign import ImpactDeck, repo_root, run_campaign

    root = repo_root()
    deck = ImpactDeck(Path(args.deck).resolve()) if args.deck else ImpactDeck.default(root)
    runs = Path(args.runs) if args.runs else root / "out" / "campaign"
    report = Path(args.out).resolve() if args.out else None
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    if args.slurm:
        return slurm_campaign(args, root, deck, runs.resolve(), report, seeds)
    run_campaign(deck, args.velocities, seeds, runs.resolve(), np=args.np, lmp=args.lmp,
                 mpirun=args.mpirun, dry_run=args.dry_run, force=args.force,
                 analyze=not args.no_analyze, verbose=not args.quiet, report_dir=report,
                 command=getattr(args, "command_line", None), reuse=args.reuse_analysis,
                 partial=args.partial, jobs=args.jobs or 1, run=not args.report_only)
    return 0


def slurm_campaign(args, root, deck, runs, report, seeds):
    """``dm2 campaign --slurm DIR``: the scripts of :mod:`dm2tools.slurm` for the runs to do,
    submitted with ``--submit`` or their sbatch commands printed."""
    from . import slurm
    from .campaign import plan

    planned = plan(deck, args.velocities, seeds, runs, args.np, args.lmp, args.mpirun,
                   args.force)
    report = report or runs / "report"
    report_cmd = None
    if not args.no_analyze:
        report_cmd = ["dm2", "campaign", "--report-only", "--velocities",
                      *[f"{v:g}" for v in args.velocities], "--seeds", str(args.seeds),
                      "--seed0", str(args.seed0), "--runs", str(runs), "--out", str(report),
                      "--deck", str(deck.path), "--quiet"]
        report_cmd += ["--reuse-analysis"] if args.reuse_analysis else []
        report_cmd += ["--partial"] if args.partial else []
    options = slurm.SlurmOptions(
        ntasks=args.ntasks_per_run or args.np, launcher=args.launcher or "srun",
        partition=args.partition, time=args.time, account=args.account,
        extra=slurm.extra_lines(args.sbatch_extra or ""), throttle=args.jobs,
        lmp=args.lmp, mpirun=args.mpirun)
    made = slurm.write_campaign(deck, planned, Path(args.slurm), options, env_sh=root / "env.sh",
                                report_cmd=report_cmd, force=args.force,
                                command=getattr(args, "command_line", None),
                                dry_run=args.dry_run)
    if args.dry_run:
        return 0
    if args.submit:
        slurm.submit(made)
    else:
        print("[campaign] to submit (or: bash " + str(made.folder / "submit.sh") + "):")
        for line in made.submit_lines():
            print("  " + line)
    return 0


def cmd_single(args):
    from .jsonio import json_ready, write_json
    from .pipeline import Progress, analyze_run, draw_figures, partial_line

    registry = _registry()
    name = args.command
    analysis = analyze_run(args.run, [name], verbose=not args.quiet, partial=args.partial,
                           progress=Progress(enabled=not args.quiet), **_options(args, [name]))
    m = analysis.metrics
    # its own section and those computed from the run's files and the other results
    shown = [name] + [spec.name for spec in registry.derived()]
    summary = {k: m[k] for k in shown if k in m}
    if m.get("partial"):
        print(partial_line(m["problems"]))
        summary = {"partial": True, "problems": m["problems"], **summary}
    print(json.dumps(json_ready(summary), indent=2))
    out = Path(args.run) / "analysis"
    write_json(summary, out / f"{name}.json")
    own = [fig.name for fig in registry.get(name).figures]
    for path in draw_figures(analysis, out, workers=1, names=own).values():
        print(f"[dm2] figure: {path}")
    return 0


def cmd_calibrate(args, rest):
    from . import calibrate
    return calibrate.main(rest)


def positive_int(text):
    """argparse type: an integer >= 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {n}")
    return n


def jobs_value(text):
    """argparse type of ``--jobs``: a positive integer or ``auto``."""
    if text == "auto":
        return "auto"
    try:
        n = int(text)
    except ValueError:
        n = None
    if n is None or n < 1:
        raise argparse.ArgumentTypeError(
            f"must be a positive integer (runs at once) or 'auto' (the usable cores // --np), "
            f"got {text!r}")
    return n


def slurm_time(text):
    """argparse type of ``--time``: one of Slurm's time formats (minutes, MM:SS, HH:MM:SS,
    D-HH, D-HH:MM, D-HH:MM:SS)."""
    from .slurm import check_time
    try:
        return check_time(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def cmd_specimen(args):
    from .specimen import main as specimen_main
    return specimen_main(args.data)


def cmd_compare(args):
    from .compare import main as compare_main

    return compare_main(args)


def cmd_anchors(args):
    from .anchors import main as anchors_main

    return anchors_main(args)


def build_parser():
    ap = argparse.ArgumentParser(
        prog="dm2", description="Analysis of DM2 shock-impact runs (Yano & Horie, PRB 59, "
                                "13672 (1999)): the paper's Section IV from the LAMMPS dumps.",
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("--version", action="version", version=f"dm2tools {__version__}")
    sub = ap.add_subparsers(dest="command", metavar="command")

    def partial(p):
        p.add_argument("--partial", action="store_true",
                       help="analyse a run folder that is incomplete (no complete.json, ends "
                            "early, a file cut short or damaged from some point on): the whole "
                            "frames there are; the report's first line says 'PARTIAL RUN:' and "
                            "metrics.json \"partial\": true. Without it such a folder is "
                            "refused and nothing is written. A run.json that is missing, "
                            "invalid or lacks a key, or a dump inconsistent with it, is always "
                            "refused")

    registry = _registry()

    def common(p, names=None):
        p.add_argument("--quiet", action="store_true",
                       help="no progress bar and no phase lines")
        partial(p)
        for option in registry.options(names).values():
            p.add_argument(option.flag, **option.argparse)

    p = sub.add_parser("analyze", help="all analyses of one or more runs, figures, metrics.json "
                                       "and report.md",
                       description="Analyse each run directory (run.json, dump.bin, "
                                   "optional fs_grains.txt and breaks.dump): figures and "
                                   "metrics.json in <run>/analysis/ (under --out with it), "
                                   "then report.md and metrics.json of all runs (mean ± std "
                                   "per velocity). A line per phase with its seconds goes "
                                   "to stderr.")
    p.add_argument("runs", nargs="+", help="run directories, e.g. out/impact_89")
    p.add_argument("--out", help="folder of everything written: report.md, the report's "
                                 "metrics.json and figures/, and each run's metrics.json and "
                                 "figures in <out>/analysis/ (one run) or "
                                 "<out>/<run name>/analysis/ (several); nothing goes into the "
                                 "run folders (default: report in the run directory for one "
                                 "run, report/ in the common parent of several; each run's "
                                 "in <run>/analysis/)")
    p.add_argument("--only", help="comma-separated analyses (default all): "
                                  + ",".join(registry.frame_analyses()))
    p.add_argument("--no-figures", action="store_true", help="metrics only")
    common(p)
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser("report", help="report.md and metrics.json from runs already analysed",
                       description="Aggregate <run>/analysis/metrics.json of each run into "
                                   "report.md and metrics.json (no re-analysis).")
    p.add_argument("runs", nargs="+")
    p.add_argument("--out", help="folder of the report (default as for analyze)")
    p.add_argument("--no-detector-check", action="store_true",
                   help="leave out the vortex detector's check on synthetic fields")
    partial(p)
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("campaign", help="seeds x velocities with LAMMPS, then one report",
                       description="Run inputs/impact.in for every velocity and seed (from "
                                   "inputs/, on --np MPI ranks, --jobs runs at once, into "
                                   "<runs>/v<V>_s<seed>/; runs with complete.json are "
                                   "skipped, incomplete ones resumed from their checkpoints "
                                   "or run again; the runs of a seed whose specimen is missing "
                                   "wait for the first of them, which builds it), "
                                   "analyse them and write the validation report (report.md, "
                                   "metrics.json, figures/) into --out. With --slurm DIR: "
                                   "Slurm job arrays of the same runs and a report job "
                                   "instead, written into DIR (and submitted with --submit).")
    p.add_argument("--seeds", type=int, default=3, help="number of seeds (default 3)")
    p.add_argument("--seed0", type=int, default=1, help="first seed (default 1)")
    p.add_argument("--velocities", type=float, nargs="+", default=[89.0, 175.0, 250.0],
                   help="impact velocities, m/s (default 89 175 250)")
    p.add_argument("--np", type=positive_int, default=1,
                   help="MPI ranks per run (default 1)")
    p.add_argument("--jobs", type=jobs_value, default=None,
                   help="runs at once, each on --np ranks (default 1, one after the other); "
                        "'auto': the usable cores // --np. Runs at once are launched with "
                        "mpirun --bind-to none (Open MPI would put each one's ranks on the "
                        "same first cores). A failed run does not stop the "
                        "others. With --slurm: the most array tasks running at once (default "
                        "no limit)")
    p.add_argument("--out", help="folder of the validation report, e.g. docs/validation "
                                 "(default <runs>/report)")
    p.add_argument("--runs", help="folder of the LAMMPS runs (default out/campaign)")
    p.add_argument("--reuse-analysis", action="store_true",
                   help="do not analyse again a run that has analysis/metrics.json (use its "
                        "metrics and figures)")
    p.add_argument("--deck", help="impact deck (default inputs/impact.in); it must take "
                                  "-var v, -var seed and -var out")
    p.add_argument("--lmp", default="lmp", help="LAMMPS executable (default lmp on PATH)")
    p.add_argument("--mpirun", default="mpirun", help="MPI launcher (default mpirun)")
    p.add_argument("--dry-run", action="store_true", help="print the commands, run nothing "
                                                          "(with --slurm: write nothing)")
    p.add_argument("--force", action="store_true", help="run again runs already complete")
    p.add_argument("--no-analyze", action="store_true", help="only run LAMMPS")
    p.add_argument("--report-only", action="store_true",
                   help="run no LAMMPS: analyse the runs, which must be complete, and write "
                        "the report (what the Slurm report job does)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    g = p.add_argument_group("Slurm", "with --slurm DIR: DIR/builders.sh (a job array of the "
                             "first run of each seed whose specimen is missing: it builds it), "
                             "DIR/runs.sh (a job array of the other runs, after builders.sh), "
                             "DIR/report.sh (dm2 campaign --report-only, after both), their "
                             "table DIR/runs.tsv and DIR/submit.sh")
    g.add_argument("--slurm", metavar="DIR", help="write the Slurm scripts into DIR (created), "
                                                  "run nothing here")
    g.add_argument("--submit", action="store_true",
                   help="submit them (sbatch --parsable, each after the jobs it needs) and "
                        "print the job IDs; without it the sbatch commands are printed")
    g.add_argument("--partition", help="#SBATCH --partition")
    g.add_argument("--time", type=slurm_time, help="#SBATCH --time of every job, e.g. "
                                                    "01:30:00 (Slurm's formats)")
    g.add_argument("--account", help="#SBATCH --account")
    g.add_argument("--ntasks-per-run", type=positive_int, metavar="N",
                   help="MPI ranks of each run (#SBATCH --ntasks; default --np)")
    g.add_argument("--launcher", choices=("srun", "mpirun"),
                   help="how a task starts its ranks: srun -n N (default) or --mpirun -np N")
    g.add_argument("--sbatch-extra", metavar="'OPTIONS'",
                   help="more sbatch options for every script, one #SBATCH line each, e.g. "
                        "'--qos=long --mem-per-cpu=2G'")
    partial(p)
    p.set_defaults(func=cmd_campaign, check=lambda args, error=p.error:
                   campaign_arguments(args, error))

    for name in registry.frame_analyses():
        spec = registry.get(name)
        helptext, fig_names = spec.help, [fig.name for fig in spec.figures]
        p = sub.add_parser(name, help=helptext,
                           description=f"{helptext[0].upper()}{helptext[1:]}: prints its "
                                       "summary, writes <run>/analysis/" + name + ".json"
                                       + (" and " + ", ".join(f + ".png" for f in fig_names)
                                          if fig_names else "") + ".")
        p.add_argument("run", help="run directory")
        common(p, [name])
        p.set_defaults(func=cmd_single)

    from .compare import RTOL
    p = sub.add_parser("compare", help="two analyses of one run, metric by metric (another "
                                       "machine's, another version's)",
                       description="Compare two metrics.json (files, or run or report folders "
                                   "holding one): every float metric within --rtol relative, "
                                   "everything else equal, every validation verdict equal. "
                                   "Exit status 0 if so, 1 if not.")
    p.add_argument("a", help="metrics.json, or a folder with it (or with analysis/metrics.json)")
    p.add_argument("b", help="the same of the other analysis")
    p.add_argument("--rtol", type=float, default=RTOL,
                   help=f"relative tolerance of a float metric (default {RTOL:g}: the "
                        "agreement between CPUs, doc/model.md)")
    p.set_defaults(func=cmd_compare)

    from .movie import add_parser as add_movie_parser
    add_movie_parser(sub, partial)

    from .strips import add_parser as add_strips_parser
    add_strips_parser(sub)

    from .anchors import GAMMA0, VELOCITIES
    p = sub.add_parser("anchors", help="independent anchors of R1 and R2: porous copper's "
                                       "Hugoniot, the lattice's sound speeds",
                       description="Numbers that do not come from the runs (doc/model.md §8, "
                                   "'Independent anchors'): porous copper's Hugoniot at the "
                                   "density fraction rho00/rho0 (full compaction, "
                                   "Mie-Grueneisen), the solid's jump conditions, and the "
                                   "sound speeds of the calibrated hexagonal lattice, from "
                                   "inputs/copper.in.")
    p.add_argument("--density", type=float, default=None, metavar="FRACTION",
                   help="the specimen's density rho00/rho0 (default the paper's 0.95; e.g. a "
                        "specimen summary's density_unloaded)")
    p.add_argument("--gamma0", type=float, default=GAMMA0,
                   help=f"copper's Grueneisen Gamma0 (default {GAMMA0:g}, Steinberg's table)")
    p.add_argument("--velocities", type=float, nargs="+", default=list(VELOCITIES),
                   help="particle velocities u_p, m/s (default "
                        + " ".join(f"{v:g}" for v in VELOCITIES) + ")")
    p.add_argument("--json", action="store_true", help="print them as JSON")
    p.set_defaults(func=cmd_anchors)

    p = sub.add_parser("specimen", help="how far a specimen's grains are stretched: its "
                                        "same-grain pairs within 1.01 d, from the data file",
                       description="For each specimen data file (build_polycrystal.in's "
                                   "write_data, grains as molecule IDs): the same-grain pairs "
                                   "closer than 1.01 d, their mean r/d and the fractions beyond "
                                   "1.005 d and 1.009 d (dm2tools.specimen); one JSON line per "
                                   "file.")
    p.add_argument("data", nargs="+", help="specimen .data files")
    p.set_defaults(func=cmd_specimen)

    sub.add_parser("calibrate", help="Hugoniot calibration of alpha (dm2tools.calibrate; "
                                     "`dm2 calibrate --help`)", add_help=False)
    return ap


def command_line(argv):
    """The command as typed, for the report's first lines: ``dm2 <args>`` (shell-quoted)."""
    return "dm2 " + shlex.join(str(a) for a in argv)


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] == "calibrate":
        return cmd_calibrate(None, argv[1:])
    ap = build_parser()
    args = ap.parse_args(argv)
    if not getattr(args, "func", None):
        ap.print_help()
        return 2
    if getattr(args, "check", None):
        args.check(args)
    args.command_line = command_line(argv)
    try:
        return args.func(args)
    except (FileNotFoundError, ValueError, KeyError, RuntimeError, EOFError, OSError) as err:
        msg = err.args[0] if isinstance(err, KeyError) and err.args else err
        print(f"dm2 {args.command}: error: {msg}", file=sys.stderr)
        return 1
