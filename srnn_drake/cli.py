"""The ``srnn-drake`` command line."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import NoReturn

from srnn_drake.bench.command import add_bench_parser, bench_command
from srnn_drake.core.errors import ConfigError, UsageError




class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one ``srnn-drake: error:`` line, exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"srnn-drake: error: {' '.join(message.split())}\n")


def _debug_flag(parser: argparse.ArgumentParser, default: object) -> None:
    # Subcommands default to SUPPRESS so that they keep a --debug given before them.
    parser.add_argument("--debug", action="store_true", default=default,
                        help="show full tracebacks on errors (accepted anywhere)")


def _scenario_list() -> str:
    """The packaged scenarios, one line each, for ``run --help``."""
    from srnn_drake.scenario import default_scenario_file, scenario_descriptions

    descriptions = scenario_descriptions(default_scenario_file())
    width = max(map(len, descriptions))
    return "\n".join(f"  {name:<{width}}  {text}" for name, text in descriptions.items())


def _add_scenario_args(p: argparse.ArgumentParser) -> None:
    """--scenario-file and --scenario, shared by run and live."""
    p.add_argument("--scenario-file", default=None,
                   help="YAML file of named scenarios, or of one scenario such as a run "
                        "folder's scenario.yaml (default: the packaged "
                        "diagrams/online_adaptation.yaml)")
    p.add_argument("--scenario", default=None,
                   help="scenario name in the file (default: e1; leave out for a "
                        "one-scenario file)")


def _add_out_args(p: argparse.ArgumentParser) -> None:
    """--out and --force, shared by run and live."""
    p.add_argument("--out", default=None,
                   help="run folder to write (default: runs/<scenario>-seed<N>-<time>); an "
                        "existing run folder there is an error unless --force")
    p.add_argument("--force", action="store_true",
                   help="replace an earlier run folder at --out (never any other folder)")


def _add_run_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "run",
        help="run the online-adaptation loop on a scenario",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Run the online-adaptation loop and write a run folder (summary.json, "
            "scenario.yaml,\nmodel.npz, log.npz, figures/). The 'drake' backend simulates the "
            "KUKA LWR station;\n'kinematic' is a 2-D point tool that follows the mental plan "
            "and stops at obstacles\n(no physics, so it runs faster)."),
        epilog=("packaged scenarios (--scenario NAME):\n" + _scenario_list() + "\n\n"
                "A run folder's scenario.yaml reloads with --scenario-file alone and reruns "
                "the run\nbit-identically. An existing --out folder is never replaced "
                "without --force."),
    )
    p.add_argument("--backend", choices=["drake", "kinematic"], default="drake",
                   help="execution backend (default: drake)")
    p.add_argument("--html", action="store_true",
                   help="record a Meshcat replay into replay.html (drake backend; needs "
                        "DRAKE_ALLOW_NETWORK unset or including 'meshcat')")
    _add_scenario_args(p)
    p.add_argument("--scenario-text", default=None,
                   help="YAML overrides applied on top of the scenario, e.g. "
                        "'{learner: {replays: 5}}'")
    p.add_argument("--seed", type=int, default=None, help="override random_seed (>= 0)")
    p.add_argument("--duration", type=float, default=None,
                   help="override simulation_duration (s)")
    p.add_argument("--no-learning", action="store_true", help="disable the learner")
    p.add_argument("--model", default=None, help="initial model .npz (overrides initial_model)")
    _add_out_args(p)
    p.add_argument("--quiet", action="store_true", help="print only the summary path")


def _add_live_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "live", help="run the loop live in Meshcat at real time, obstacles changed by hand",
        description="Run the online-adaptation loop (drake backend) paced at real time in a "
                    "Meshcat viewer on localhost; its URL is printed. The Meshcat panel holds "
                    "sliders for each obstacle's x, y and radius and the buttons 'add "
                    "obstacle', 'remove obstacle', 'reset network', 'pause' and 'stop'. "
                    "The stop button, Ctrl-C or SIGTERM end it (exit 0, 130, 130) and the "
                    "run folder of what ran is written; the changes made are its "
                    "scenario.yaml's events. Needs DRAKE_ALLOW_NETWORK unset or including "
                    "'meshcat'.")
    _add_scenario_args(p)
    p.add_argument("--port", type=int, default=None,
                   help="Meshcat port on localhost (default: a free one)")
    p.add_argument("--duration", type=float, default=None,
                   help="override simulation_duration (s): the run ends there by itself")
    _add_out_args(p)
    p.set_defaults(scenario_text=None, seed=None, no_learning=False, model=None)


def _add_ablate_parser(subparsers: argparse._SubParsersAction) -> None:
    from srnn_drake.study.evaluation import CONDITIONS, LAYOUTS

    p = subparsers.add_parser(
        "ablate", help="seeded comparison of learner variants (docs/learning.md tables)",
        description="Run layouts x conditions x seeds and print the acceptance table "
                    "(median [IQR] per cell). Conditions: " + ", ".join(CONDITIONS))
    p.add_argument("--backend", choices=["kinematic"], default="kinematic")
    p.add_argument("--layouts", default=",".join(LAYOUTS),
                   help="comma-separated scenario names (default: all study layouts)")
    p.add_argument("--conditions", default="default,no_learning,paper",
                   help="comma-separated conditions (default: default,no_learning,paper)")
    p.add_argument("--seeds", default="0-9", help="seed range A-B (inclusive) or list 1,2,3")
    p.add_argument("--duration", type=float, default=400.0, help="simulated seconds per run")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--out", default=None, help="also write the table to this Markdown file")
    p.add_argument("--csv", default=None, help="write one row per run to this CSV file")


def _add_experiment_parser(subparsers: argparse._SubParsersAction) -> None:
    from srnn_drake.study.lifelong import CONDITIONS

    p = subparsers.add_parser(
        "experiment", help="the experiments E1 / E2 / E3 and the lifelong study over seeds",
        description="e1: E1 with and without learning per seed, and the Fig. 3 comparison; "
                    "e2: train E1, save the model, run E2 (second unknown obstacle) from it; "
                    "e3: lifelong adaptation - e3_removed, e3_via_at_old and e3_moved from "
                    "each seed's E1 model and from a fresh network, and the 1200 s "
                    "e3_timeline, judged against the lifelong bars (a new via point "
                    "reached within 30 s, a moved obstacle learned as fast as in E1) "
                    "(--duration applies to E1 and the single changes); "
                    "lifelong: the lifelong-learning study of docs/learning.md (kinematic; "
                    "E1, the runs from its model, a persistent E1 of 3 x --duration, the "
                    "crowded and held-out layouts; rows merged into OUT.csv, tables in "
                    "OUT.md); "
                    "e4: joint faults (Drake) - e4_limit, e4_lock, e4_repair, the faults from "
                    "t = 0 and the A* baseline, judged against issue 24's bars "
                    "(docs/faults.md; --conditions picks some). Lifelong conditions: "
                    + ", ".join(CONDITIONS))
    p.add_argument("name", choices=["e1", "e2", "e3", "e4", "lifelong"])
    p.add_argument("--seeds", default="0-4", help="seed range A-B or list (default 0-4)")
    p.add_argument("--backend", choices=["drake", "kinematic"], default=None,
                   help="execution backend (default: drake; lifelong: kinematic only)")
    p.add_argument("--duration", type=float, default=None,
                   help="override simulation_duration (lifelong: default 400)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--conditions", default=None,
                   help="lifelong, e4: comma-separated conditions (default: all)")
    p.add_argument("--out", default=None,
                   help="folder for all runs and tables (default runs/experiments); "
                        "lifelong: path prefix of OUT.csv and OUT.md, or OUT.md "
                        "(default runs/experiments/lifelong)")


def _add_sweep_parser(subparsers: argparse._SubParsersAction) -> None:
    from srnn_drake.study.evaluation import CONDITIONS

    p = subparsers.add_parser(
        "sweep", help="conditions x settings x seeds as independent runs on Dask",
        description="Run the cross product of --conditions, every --vary and --seeds, one "
                    "run folder each under OUT/runs/, on a Dask LocalCluster (or an existing "
                    "cluster with --scheduler). Finished runs are skipped on a re-run; a failed "
                    "run is recorded and the sweep goes on. Writes OUT/results.csv and "
                    "OUT/table.md. Needs pip install '.[sweep]'. Conditions: "
                    + ", ".join(CONDITIONS))
    p.add_argument("--scenario-file", default=None,
                   help="YAML file of named scenarios (default: the packaged one)")
    p.add_argument("--scenario", default="e1", help="scenario name (default: e1)")
    p.add_argument("--seeds", required=True, help="seed range A-B (inclusive) or list 1,2,3")
    p.add_argument("--conditions", default="full",
                   help="comma-separated named conditions (default: full)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=V1,V2",
                   help="dotted scenario key and its values, e.g. learner.replays=1,5,20 "
                        "(repeatable; scalar values)")
    p.add_argument("--backend", choices=["drake", "kinematic"], default="kinematic",
                   help="execution backend (default: kinematic)")
    p.add_argument("--duration", type=float, default=None,
                   help="override simulation_duration (s)")
    p.add_argument("--model-from", default=None, metavar="DIR",
                   help="start each run from the model of the same run in the sweep DIR "
                        "(E2 from E1)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://host:8786 (default: a "
                        "LocalCluster on this machine)")
    p.add_argument("--workers", type=int, default=2,
                   help="LocalCluster (or process pool) worker processes (default 2)")
    p.add_argument("--execution", choices=["dask", "process", "serial"], default="dask",
                   help="where runs execute: Dask (default), a local process pool, or this "
                        "process")
    p.add_argument("--out", required=True, help="sweep folder")


def _add_report_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "report", help="turn sweeps into report.md with tables and figures",
        description="Aggregate one or more sweep folders into a Markdown report with the "
                    "median [IQR] tables, box plots, learning curves and the paper's numbers.")
    p.add_argument("sweeps", nargs="*", help="sweep folders (from srnn-drake sweep)")
    p.add_argument("--out", default=None,
                   help="report folder (default: the first sweep folder)")
    p.add_argument("--title", default="Evaluation report", help="report title")
    p.add_argument("--lifelong", default=None, metavar="CSV",
                   help="also report this `srnn-drake experiment lifelong` CSV: the crowded, "
                        "held-out and E3 layouts, each SRNN condition beside the A* baseline")
    p.add_argument("--e3", default=None, metavar="MD",
                   help="also include this `srnn-drake experiment e3` result (its .md)")


def parse_seeds(text: str) -> list[int]:
    """'0-9' or '1,4,7' into a list of seeds."""
    try:
        if "-" in text:
            low, high = (int(v) for v in text.split("-"))
            seeds = list(range(low, high + 1))
        else:
            seeds = [int(v) for v in text.split(",")]
    except ValueError:
        raise UsageError(f"--seeds must look like 0-9 or 1,2,3, got {text!r}") from None
    if not seeds or min(seeds) < 0:
        raise UsageError(f"--seeds must name at least one seed >= 0, got {text!r}")
    return seeds


def make_parser() -> argparse.ArgumentParser:
    """The ``srnn-drake`` parser: usage errors are one line (exit 2), ``--debug`` anywhere."""
    parser = _Parser(
        prog="srnn-drake",
        description="Online obstacle learning with a stochastic recurrent spiking network.")
    _debug_flag(parser, False)
    subparsers = parser.add_subparsers(dest="command", required=True)
    for add in (_add_run_parser, _add_live_parser, add_bench_parser, _add_ablate_parser,
                _add_experiment_parser, _add_sweep_parser, _add_report_parser):
        add(subparsers)
    for sub in subparsers.choices.values():
        _debug_flag(sub, argparse.SUPPRESS)
    return parser


def _cmd_run(args: argparse.Namespace) -> int:
    from srnn_drake.run import run_command

    return run_command(args)


def _cmd_live(args: argparse.Namespace) -> int:
    from srnn_drake.backends.live import live_command

    if args.port is not None and not 1 <= args.port <= 65535:
        raise UsageError(f"--port must be in [1, 65535], got {args.port}")
    return live_command(args)


def _cmd_ablate(args: argparse.Namespace) -> int:
    from srnn_drake.study.evaluation import ablate_command

    if args.duration <= 0:
        raise UsageError(f"--duration must be > 0, got {args.duration}")
    if args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    return ablate_command(layouts=args.layouts.split(","), conditions=args.conditions.split(","),
                          seeds=parse_seeds(args.seeds), duration=args.duration,
                          workers=args.workers, out=args.out, csv_path=args.csv)


def _cmd_experiment(args: argparse.Namespace) -> int:
    from pathlib import Path

    if args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    if args.name == "lifelong":
        return _experiment_lifelong(args)
    if args.name == "e4":
        return _experiment_e4(args)
    if args.conditions is not None:
        raise UsageError(f"--conditions is for experiment lifelong and e4, not {args.name}")
    from srnn_drake.study.experiments import experiment_e1, experiment_e2, experiment_e3

    run = {"e1": experiment_e1, "e2": experiment_e2, "e3": experiment_e3}[args.name]
    out = Path(args.out or "runs/experiments")
    medians = run(out, parse_seeds(args.seeds), args.backend or "drake", args.workers,
                  args.duration)
    print(json.dumps(medians, indent=2))
    print(out / f"{args.name}.md")
    return 0


def _experiment_e4(args: argparse.Namespace) -> int:
    from pathlib import Path

    from srnn_drake.study.e4 import CONDITIONS, experiment_e4

    conditions = None
    if args.conditions is not None:
        conditions = [c.strip() for c in args.conditions.split(",") if c.strip()]
        unknown = [c for c in conditions if c not in CONDITIONS]
        if unknown or not conditions:
            raise UsageError(f"--conditions: unknown {', '.join(unknown) or '(none given)'}; "
                             f"allowed: {', '.join(CONDITIONS)}")
    out = Path(args.out or "runs/experiments/e4")
    verdicts = experiment_e4(out, parse_seeds(args.seeds), args.backend or "drake",
                             args.workers, args.duration, conditions)
    print(json.dumps(verdicts, indent=2))
    print(out / "e4.md")
    return 0


def _experiment_lifelong(args: argparse.Namespace) -> int:
    from pathlib import Path

    from srnn_drake.study.lifelong import CONDITIONS, experiment_lifelong

    if args.backend not in (None, "kinematic"):
        raise UsageError(f"--backend: experiment lifelong runs on kinematic only, "
                         f"got {args.backend!r}")
    seeds = parse_seeds(args.seeds)
    conditions = args.conditions.split(",") if args.conditions else list(CONDITIONS)
    print(experiment_lifelong(Path(args.out or "runs/experiments/lifelong"), seeds,
                              args.workers, args.duration, conditions))
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from pathlib import Path

    from srnn_drake.study.sweep import SweepSettings, sweep_command

    if args.duration is not None and args.duration <= 0:
        raise UsageError(f"--duration must be > 0, got {args.duration}")
    if args.workers < 1:
        raise UsageError(f"--workers must be >= 1, got {args.workers}")
    settings = SweepSettings(scenario=args.scenario, scenario_file=args.scenario_file,
                             backend=args.backend, duration=args.duration,
                             model_from=args.model_from)
    return sweep_command(settings=settings, conditions=args.conditions.split(","),
                         vary_items=args.vary, seeds=parse_seeds(args.seeds),
                         out=Path(args.out), scheduler=args.scheduler, workers=args.workers,
                         execution=args.execution)


def _cmd_report(args: argparse.Namespace) -> int:
    from pathlib import Path

    from srnn_drake.study.report import report_command

    if not (args.sweeps or args.lifelong or args.e3):
        raise UsageError("report needs sweep folders, --lifelong or --e3")
    if not (args.sweeps or args.out):
        raise UsageError("--out is required when no sweep folder is given")
    return report_command([Path(s) for s in args.sweeps],
                          Path(args.out) if args.out else None, args.title,
                          lifelong=Path(args.lifelong) if args.lifelong else None,
                          e3=Path(args.e3) if args.e3 else None)


#: Exit code of a command ended by Ctrl-C or SIGTERM (128 + SIGINT, as shells report it).
INTERRUPTED = 130


def _error(exc: BaseException, code: int) -> int:
    message = " ".join(str(exc).split())  # always one line
    print(f"srnn-drake: error: {message}", file=sys.stderr)
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Run one ``srnn-drake`` command.

    Bad input is one ``srnn-drake: error:`` line, exit 2; an OS error (disk full,
    permission) one such line, exit 1; Ctrl-C before a run has started one
    line, exit 130 (a run that has started writes what it did, see ``run.py``).
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        return _dispatch(argv)
    except (KeyboardInterrupt, ImportError) as error:
        # Ctrl-C while a C extension (pydrake's) initializes surfaces as its ImportError.
        if "--debug" in argv or not _interrupted(error):
            raise
        command = next((word for word in argv if not word.startswith("-")), "")
        when = (" during start-up; nothing was written" if command in ("run", "live")
                else "")
        print(f"srnn-drake: interrupted{when}", file=sys.stderr)
        return INTERRUPTED


def _interrupted(error: BaseException | None) -> bool:
    """Whether ``error`` is a KeyboardInterrupt or was caused by one."""
    while error is not None:
        if isinstance(error, KeyboardInterrupt):
            return True
        error = error.__cause__ or error.__context__
    return False


def _dispatch(argv: list[str]) -> int:
    args = make_parser().parse_args(argv)
    handlers = {"run": _cmd_run, "live": _cmd_live, "bench": bench_command, "ablate": _cmd_ablate,
                "experiment": _cmd_experiment, "sweep": _cmd_sweep, "report": _cmd_report}
    try:
        return handlers[args.command](args)
    except (ConfigError, FileNotFoundError) as exc:
        if args.debug:
            raise
        return _error(exc, 2)
    except OSError as exc:
        if args.debug:
            raise
        return _error(exc, 1)

if __name__ == "__main__":
    sys.exit(main())
