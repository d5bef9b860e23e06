"""The ``srnn-drake`` command line."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence

from srnn_drake.core.errors import ConfigError


class UsageError(ConfigError):
    """Bad input from the user: reported on one line, exit code 2."""


def _add_run_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "run",
        help="run the online-adaptation loop on a scenario",
        description=(
            "Run the online-adaptation loop and write a run folder (summary.json, "
            "model.npz, log.npz, figures). Until the Drake closed loop lands, the "
            "only backend is 'kinematic': a 2-D point tool that follows the mental "
            "plan and stops at obstacles."),
    )
    p.add_argument("--backend", choices=["kinematic"], default="kinematic",
                   help="execution backend (default: kinematic)")
    p.add_argument("--scenario-file", default=None,
                   help="YAML file of named scenarios (default: the packaged "
                        "diagrams/online_adaptation.yaml)")
    p.add_argument("--scenario", default="e1", help="scenario name in the file (default: e1)")
    p.add_argument("--scenario-text", default=None,
                   help="YAML overrides applied on top of the scenario, e.g. "
                        "'{learner: {replays: 5}}'")
    p.add_argument("--seed", type=int, default=None, help="override random_seed")
    p.add_argument("--duration", type=float, default=None,
                   help="override simulation_duration (s)")
    p.add_argument("--no-learning", action="store_true", help="disable the learner")
    p.add_argument("--model", default=None, help="initial model .npz (overrides initial_model)")
    p.add_argument("--out", default=None,
                   help="run folder to write (default: runs/<scenario>-seed<N>)")
    p.add_argument("--quiet", action="store_true", help="print only the summary path")


def _add_bench_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("bench", help="benchmarks (speed, not correctness)")
    p.add_argument("target", choices=["core", "station"], help="what to benchmark")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument("--repetitions", type=int, default=200,
                   help="repetitions per measurement (core; default 200)")


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="srnn-drake",
        description="Online obstacle learning with a stochastic recurrent spiking network.")
    parser.add_argument("--debug", action="store_true",
                        help="show full tracebacks on errors")
    subparsers = parser.add_subparsers(dest="command", required=True)
    _add_run_parser(subparsers)
    _add_bench_parser(subparsers)
    return parser


def _cmd_run(args: argparse.Namespace) -> int:
    from srnn_drake.run import run_command

    return run_command(args)


def _cmd_bench(args: argparse.Namespace) -> int:
    if args.target == "core":
        from srnn_drake.bench import bench_core, format_core_table

        if args.repetitions < 1:
            raise UsageError(f"--repetitions must be >= 1, got {args.repetitions}")
        result = bench_core(repetitions=args.repetitions)
        print(json.dumps(result, indent=2) if args.json else format_core_table(result))
        return 0
    from srnn_drake.bench_station import bench_station, format_station_table

    result = bench_station()
    print(json.dumps(result, indent=2) if args.json else format_station_table(result))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = make_parser()
    args = parser.parse_args(argv)
    handlers = {"run": _cmd_run, "bench": _cmd_bench}
    try:
        return handlers[args.command](args)
    except (ConfigError, FileNotFoundError) as exc:
        if args.debug:
            raise
        print(f"srnn-drake: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
