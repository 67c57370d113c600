"""The ``dm2`` command: the analyses of DM2 impact runs, the report and the campaign.

    dm2 analyze out/impact_89 [out/impact_250 ...]   all analyses, figures, metrics, report
    dm2 report out/impact_89 [...]                   the report from existing metrics
    dm2 campaign --seeds 5 --seed0 12345 --velocities 89 175 250 --np 2 --out docs/validation
                                                     LAMMPS runs in out/campaign/, analyses,
                                                     the validation report in --out
    dm2 front | stress | freesurface | vortices | distributions | ejecta RUN
                                                     one analysis, its summary and figures
    dm2 movie RUN [--out FILE] [--every N] [--fps F] the velocity field over time (mp4, GIF)
    dm2 calibrate ...                                the Hugoniot calibration (issue 5)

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


def cmd_campaign(args):
    from .campaign import ImpactDeck, repo_root, run_campaign

    root = repo_root()
    deck = ImpactDeck(Path(args.deck).resolve()) if args.deck else ImpactDeck.default(root)
    runs = Path(args.runs) if args.runs else root / "out" / "campaign"
    report = Path(args.out).resolve() if args.out else None
    seeds = list(range(args.seed0, args.seed0 + args.seeds))
    run_campaign(deck, args.velocities, seeds, runs.resolve(), np=args.np, lmp=args.lmp,
                 mpirun=args.mpirun, dry_run=args.dry_run, force=args.force,
                 analyze=not args.no_analyze, verbose=not args.quiet, report_dir=report,
                 command=getattr(args, "command_line", None), reuse=args.reuse_analysis,
                 partial=args.partial)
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
                       description="Analyse each run directory (run.json, dump.lammpstrj.gz, "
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
                                   "inputs/, on --np MPI ranks, one run at a time, into "
                                   "<runs>/v<V>_s<seed>/; runs with complete.json are "
                                   "skipped, incomplete ones resumed from their checkpoints "
                                   "or run again), "
                                   "analyse them and write the validation report (report.md, "
                                   "metrics.json, figures/) into --out.")
    p.add_argument("--seeds", type=int, default=3, help="number of seeds (default 3)")
    p.add_argument("--seed0", type=int, default=1, help="first seed (default 1)")
    p.add_argument("--velocities", type=float, nargs="+", default=[89.0, 175.0, 250.0],
                   help="impact velocities, m/s (default 89 175 250)")
    p.add_argument("--np", type=int, default=1, help="MPI ranks per run (default 1)")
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
    p.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    p.add_argument("--force", action="store_true", help="run again runs already complete")
    p.add_argument("--no-analyze", action="store_true", help="only run LAMMPS")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    partial(p)
    p.set_defaults(func=cmd_campaign)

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

    from .movie import add_parser as add_movie_parser
    add_movie_parser(sub, partial)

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
    args.command_line = command_line(argv)
    try:
        return args.func(args)
    except (FileNotFoundError, ValueError, KeyError, RuntimeError, EOFError, OSError) as err:
        msg = err.args[0] if isinstance(err, KeyError) and err.args else err
        print(f"dm2 {args.command}: error: {msg}", file=sys.stderr)
        return 1
