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
from srnn_drake.scenario import Scenario, load_scenario, pick_scenario

# Exit code of a run ended by Ctrl-C or SIGTERM (128 + SIGINT, as shells report it).
INTERRUPTED = 130

HEADLINE = ("segments", "collisions", "learning_segments", "first_collision_time_s",
            "adaptation_time_s", "via_points_reached", "laps", "throughput_per_min",
            "detours", "wall_time_s", "cpu_time_s", "realtime_factor", "max_penetration_mm",
            "plan_ms_median", "learn_ms_median_learning_segments")


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    """The scenario named on the command line, with the flag overrides applied."""
    scenario = load_scenario(filename=args.scenario_file,
                             scenario_name=pick_scenario(args.scenario_file, args.scenario),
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


def default_out(args: argparse.Namespace, seed: int) -> Path:
    """runs/<scenario>-seed<N>-<timestamp>; <scenario> is the file's stem for a
    one-scenario file."""
    name = pick_scenario(args.scenario_file, args.scenario) or Path(args.scenario_file).stem
    return Path("runs") / f"{name}-seed{seed}-{time.strftime('%Y%m%d-%H%M%S')}"


def rounded(value: object) -> object:
    """``value`` with every float rounded to 3 decimals, for printing."""
    if isinstance(value, float):
        return round(value, 3)
    if isinstance(value, dict):
        return {k: rounded(v) for k, v in value.items()}
    return value


def run_backend(scenario: Scenario, backend: str, *, html: bool = False,
                quiet: bool = True, label: str = "") -> RunResult:
    """Run ``scenario`` on a backend, with a progress bar of simulated time."""
    scenario.check_backend(backend)
    if html and backend != "drake":
        raise ConfigError("--html needs the drake backend (the kinematic backend has no 3-D scene)")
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
    """``srnn-drake run``: every input is checked before the run starts."""
    scenario = scenario_from_args(args)
    out = Path(args.out) if args.out is not None else default_out(args, scenario.random_seed)
    check_output_folder(out, replace=args.force)
    html = args.html or scenario.visualization.meshcat
    with sigterm_as_interrupt():
        result = run_backend(scenario, args.backend, html=html, quiet=args.quiet,
                             label=args.scenario or "")
        folder = write_run_folder(result, out)
    if not result.summary["complete"]:
        print(f"srnn-drake: interrupted after {result.summary['sim_time_s']:g} simulated s; "
              f"kept the partial run in {folder}", file=sys.stderr)
        return INTERRUPTED
    if not args.quiet:
        for key in HEADLINE:
            if key in result.summary:
                print(f"{key:>33}: {rounded(result.summary[key])}")
    print(folder / "summary.json")
    return 0
