"""``srnn-drake bench``: its arguments and its dispatch to the benchmarks in this package."""

from __future__ import annotations

import argparse
import json
import sys

from srnn_drake.core.errors import ConfigError, UsageError


def add_bench_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("bench", help="benchmarks (speed, not correctness)")
    p.add_argument("target", choices=["core", "station", "soak", "loop", "plant"],
                   help="what to benchmark (soak: a long kinematic run checking NaN/inf, "
                        "weight bounds and memory; loop: the E1 closed loop against the "
                        "C++-only physics; plant: the plant-configuration study)")
    p.add_argument("--configs", default=None, metavar="A,B",
                   help="plant: which configurations of bench.plant.CONFIGS (default all)")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.add_argument("--repetitions", type=int, default=200,
                   help="repetitions per measurement (core; default 200)")
    p.add_argument("--lookahead-grids", default="15,30,60", metavar="N,M",
                   help="core: grid sizes the lookahead planner is timed on, beside the "
                        "forward sampler (default 15,30,60; the rules take about a minute "
                        "at 60 x 60)")
    p.add_argument("--threed", action=argparse.BooleanOptionalAction, default=True,
                   help="core: also time the 3-D grid of e1_3d, 15 x 15 x 8 (default on)")
    p.add_argument("--cpu-time", action="store_true",
                   help="core: time by process CPU time instead of wall time (a busy machine)")
    p.add_argument("--segments", type=int, default=20_000,
                   help="segments to run (soak; default 20000)")
    p.add_argument("--duration", type=float, default=60.0,
                   help="simulated seconds per run (loop; default 60)")
    p.add_argument("--plant", default=None, metavar="YAML",
                   help="loop, station: the plant configuration measured, as a YAML "
                        "mapping of station.plant fields, e.g. '{time_step: 0.002, "
                        "actuation: pd_in_plant}' (default: the scenario's / today's)")
    p.add_argument("--profile", action=argparse.BooleanOptionalAction, default=True,
                   help="also profile one loop run with cProfile (loop; default on)")


def _plant_option(args: argparse.Namespace):
    """``--plant`` as a validated PlantConfig, or None."""
    if args.plant is None:
        return None
    from pydrake.common.yaml import yaml_load_typed

    from srnn_drake.station.config import PlantConfig

    try:
        plant = yaml_load_typed(schema=PlantConfig, data=args.plant, defaults=PlantConfig())
    except Exception as exc:  # the YAML parser raises several types
        raise UsageError(f"--plant {args.plant!r}: {' '.join(str(exc).split())}") from None
    try:
        plant.validate()
    except ConfigError as exc:
        raise UsageError(f"--plant: {exc}") from None
    return plant


def bench_command(args: argparse.Namespace) -> int:
    if args.target == "core":
        from srnn_drake.bench.core import GRID_SIZES, bench_core, format_core_table

        if args.repetitions < 1:
            raise UsageError(f"--repetitions must be >= 1, got {args.repetitions}")
        try:
            grids = tuple(int(n) for n in args.lookahead_grids.split(",") if n)
        except ValueError:
            grids = ()
        if not set(grids) <= set(GRID_SIZES):
            raise UsageError(f"--lookahead-grids must be a comma-separated subset of "
                             f"{list(GRID_SIZES)}, got {args.lookahead_grids!r}")
        result = bench_core(repetitions=args.repetitions,
                            clock="cpu" if args.cpu_time else "wall", lookahead_grids=grids,
                            threed=args.threed)
        print(json.dumps(result, indent=2) if args.json else format_core_table(result))
        return 0
    if args.target == "soak":
        from srnn_drake.bench.soak import soak_command

        from srnn_drake.scenario import MAX_DURATION

        longest = int(MAX_DURATION / 0.8)  # the soak's segments are the default 0.8 s
        if not 1 <= args.segments <= longest:
            raise UsageError(f"--segments must be in [1, {longest}], got {args.segments}")
        return soak_command(args.segments, args.json)
    if args.target == "loop":
        from srnn_drake.bench.loop import bench_loop, format_loop_table

        if not args.duration > 0:
            raise UsageError(f"--duration must be > 0, got {args.duration}")
        result = bench_loop(args.duration, profile=args.profile, plant=_plant_option(args))
        print(json.dumps(result, indent=2) if args.json else format_loop_table(result))
        return 0
    if args.target == "plant":
        from srnn_drake.bench.plant import CONFIGS, bench_plant, format_plant_table

        names = args.configs.split(",") if args.configs else list(CONFIGS)
        unknown = [n for n in names if n not in CONFIGS]
        if unknown:
            raise UsageError(f"--configs: unknown {unknown}; choose from {list(CONFIGS)}")
        if not args.duration > 0:
            raise UsageError(f"--duration must be > 0, got {args.duration}")
        result = bench_plant(names, duration=args.duration, progress=None if args.json else (
            lambda row: print(f"  {row['name']} done", file=sys.stderr, flush=True)))
        print(json.dumps(result, indent=2) if args.json else format_plant_table(result))
        return 0
    from srnn_drake.bench.station import bench_station, format_station_table
    from srnn_drake.station.config import StationConfig

    plant = _plant_option(args)
    result = bench_station(config=None if plant is None else StationConfig(plant=plant))
    print(json.dumps(result, indent=2) if args.json else format_station_table(result))
    return 0
