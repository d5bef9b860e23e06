"""``srnn-drake run``: load a scenario, run a backend, write the run folder."""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
import time
from pathlib import Path

from tqdm import tqdm

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.model_io import load_model
from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.run_folder import check_output_folder, write_run_folder
from srnn_drake.backends.result import RunResult
from srnn_drake.scenario import Scenario, load_scenario

# Exit code of a run ended by Ctrl-C or SIGTERM (128 + SIGINT, as shells report it).
INTERRUPTED = 130

HEADLINE = ("segments", "collisions", "learning_segments", "first_collision_time_s",
            "adaptation_time_s", "via_points_reached", "laps", "throughput_per_min",
            "detours", "wall_time_s", "realtime_factor", "max_penetration_mm")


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
    if scenario.initial_model:
        load_model(scenario.initial_model, scenario.network.grid_size)  # fail before running
    return scenario


def default_out(scenario_name: str, seed: int) -> Path:
    """runs/<scenario>-seed<N>-<timestamp>"""
    return Path("runs") / f"{scenario_name}-seed{seed}-{time.strftime('%Y%m%d-%H%M%S')}"


def run_backend(scenario: Scenario, backend: str, *, html: bool = False,
                quiet: bool = True, label: str = "") -> RunResult:
    """Run ``scenario`` on a backend, with a progress bar of simulated time."""
    if html and backend != "drake":
        raise ConfigError("--html needs the drake backend (the kinematic backend has no 3-D scene)")
    scenario.check_backend(backend)
    duration = scenario.planner.steps * scenario.planner.step_duration
    with tqdm(total=round(scenario.simulation_duration, 3), unit="sim s", disable=quiet,
              file=sys.stderr, desc=f"{backend} {label}".strip(),
              bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]") as bar:
        def progress(done: int, total: int) -> None:
            bar.update(done * duration - bar.n)

        if backend == "drake":
            from srnn_drake.backends.drake import run_drake

            return run_drake(scenario, progress=progress, html=html)
        return run_kinematic(scenario, progress=progress)


@contextlib.contextmanager
def sigterm_as_interrupt():
    """While inside, SIGTERM ends the run like Ctrl-C: cleanly, keeping what is done."""
    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_command(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    out = Path(args.out) if args.out else default_out(args.scenario, scenario.random_seed)
    check_output_folder(out)
    html = args.html or (scenario.visualization.meshcat and args.backend == "drake")
    with sigterm_as_interrupt():
        result = run_backend(scenario, args.backend, html=html, quiet=args.quiet,
                             label=args.scenario)
        folder = write_run_folder(result, out)
    if not result.summary["complete"]:
        print(f"srnn-drake: interrupted after {result.summary['sim_time_s']:g} simulated s; "
              f"kept the partial run in {folder}", file=sys.stderr)
        return INTERRUPTED
    if not args.quiet:
        for key in HEADLINE:
            if key in result.summary:
                print(f"{key:>24}: {result.summary[key]}")
    print(folder / "summary.json")
    return 0
