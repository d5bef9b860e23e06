"""``srnn-drake run``: load a scenario, run a backend, write the run folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tqdm import tqdm

from srnn_drake.kinematic.loop import run_kinematic
from srnn_drake.run_folder import check_output_folder, write_run_folder
from srnn_drake.scenario import Scenario, load_scenario

HEADLINE = ("segments", "collisions", "learning_segments", "first_collision_time_s",
            "adaptation_time_s", "via_points_reached", "laps", "throughput_per_min",
            "detours", "wall_time_s")


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The scenario named on the command line, with the flag overrides applied."""
    scenario = load_scenario(filename=args.scenario_file, scenario_name=args.scenario,
                             scenario_text=args.scenario_text)
    if args.seed is not None:
        scenario.random_seed = args.seed
    if args.duration is not None:
        scenario.simulation_duration = args.duration
    if args.no_learning:
        scenario.learner.enabled = False
    if args.model is not None:
        scenario.initial_model = args.model
    scenario.validate()
    return scenario


def run_command(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    out = Path(args.out) if args.out else Path("runs") / f"{args.scenario}-seed{scenario.random_seed}"
    check_output_folder(out)
    with tqdm(total=None, unit="segment", disable=args.quiet, file=sys.stderr,
              desc=f"{args.backend} {args.scenario}") as bar:
        def progress(done: int, total: int) -> None:
            bar.total = total
            bar.update(done - bar.n)

        result = run_kinematic(scenario, progress=progress)
    folder = write_run_folder(result, out)
    if not args.quiet:
        for key in HEADLINE:
            print(f"{key:>24}: {result.summary[key]}")
    print(folder / "summary.json")
    return 0
