"""``srnn-drake run``: load a scenario, run a backend, write the run folder."""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from tqdm import tqdm

from srnn_drake.cli import INTERRUPTED
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.grid import make_grid
from srnn_drake.core.model_io import load_model
from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.run_folder import check_output_folder, write_run_folder
from srnn_drake.backends.result import RunResult
from srnn_drake.scenario import Scenario, load_scenario, pick_scenario


HEADLINE = ("segments", "collisions", "learning_segments", "first_collision_time_s",
            "adaptation_time_s", "via_points_reached", "laps", "throughput_per_min",
            "detours", "wall_time_s", "cpu_time_s", "realtime_factor", "max_penetration_mm",
            "plan_ms_median", "learn_ms_median_learning_segments")


def scenario_from_args(args: argparse.Namespace) -> tuple[Scenario, str | None]:
    """The scenario named on the command line, with the flag overrides applied, and
    the notice to print when its duration was rounded to whole segments."""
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
    notice = whole_segments(scenario, "--duration" if args.duration is not None
                            else "simulation_duration")
    if notice:
        scenario.validate()
    if scenario.initial_model:
        load_model(scenario.initial_model, scenario.network.grid_size,  # fail before running
                   make_grid(scenario.network, scenario.depth).dims)
    return scenario, notice


def prepare_run(args: argparse.Namespace,
                check: Callable[[Scenario], None]) -> tuple[Scenario, Path]:
    """The scenario and run folder of ``run`` or ``live``, checked by ``check`` too;
    then the duration notice, if any, is printed (nothing is printed before an error)."""
    scenario, notice = scenario_from_args(args)
    check(scenario)
    out = Path(args.out) if args.out is not None else default_out(args, scenario.random_seed)
    check_output_folder(out, replace=args.force)
    if notice:
        print(f"srnn-drake: {notice}", file=sys.stderr)
    return scenario, out


def whole_segments(scenario: Scenario, name: str) -> str | None:
    """Round ``scenario.simulation_duration`` to a whole number of segments.

    The loop runs whole segments only; without this, 2.0 s would run 1.6 s while
    the run folder's scenario.yaml said 2.0. Returns the notice to print when
    it changed, else None.
    """
    segment = scenario.planner.steps * scenario.planner.step_duration
    asked = scenario.simulation_duration
    count = max(round(asked / segment), 1)
    if math.isclose(count * segment, asked, rel_tol=1e-9, abs_tol=1e-9):
        return None
    scenario.simulation_duration = count * segment
    return (f"{name} {asked:g} s is not a whole number of {segment:g} s segments; "
            f"running {count} segments = {count * segment:g} s")


def default_out(args: argparse.Namespace, seed: int) -> Path:
    """runs/<scenario>-seed<N>-<timestamp>; <scenario> is the file's stem for a
    one-scenario file."""
    name = pick_scenario(args.scenario_file, args.scenario) or Path(args.scenario_file).stem
    return Path("runs") / f"{name}-seed{seed}-{time.strftime('%Y%m%d-%H%M%S')}"


#: What a missing (null) value in the printed summary means.
MISSING = {"first_collision_time_s": "none (no collision)",
           "adaptation_time_s": "none (no collision)",
           "learn_ms_median_learning_segments": "none (no segment learned)"}


def rounded(value: object) -> object:
    """``value`` with every float rounded to 3 decimals, for printing."""
    if isinstance(value, float):
        return round(value, 3)
    if isinstance(value, dict):
        return {k: rounded(v) for k, v in value.items()}
    return value


def print_summary(summary: dict) -> None:
    """The headline metrics, one per line; a missing value says why instead of None."""
    for key in HEADLINE:
        if key in summary:
            value = summary[key]
            shown = MISSING.get(key, "n/a") if value is None else rounded(value)
            print(f"{key:>33}: {shown}")


def check_backend(scenario: Scenario, backend: str, html: bool = False) -> None:
    """Raise ConfigError for an option ``backend`` cannot honour (``html``: --html)."""
    scenario.check_backend(backend)
    if html and backend != "drake":
        raise ConfigError("--html needs the drake backend (the kinematic backend has no "
                          "3-D scene)")


def run_backend(scenario: Scenario, backend: str, *, html: bool = False,
                quiet: bool = True, label: str = "",
                on_interrupt: Callable[[], None] | None = None) -> RunResult:
    """Run ``scenario`` on a backend, with a progress bar of simulated time.

    Ctrl-C or SIGTERM while it simulates end it after the running segment
    (``on_interrupt`` is called at the first one).
    """
    check_backend(scenario, backend, html)
    duration = scenario.planner.steps * scenario.planner.step_duration
    with tqdm(total=round(scenario.simulation_duration, 3), unit="sim s", disable=quiet,
              file=sys.stderr, desc=f"{backend} {label}".strip(),
              bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]") as bar:
        def progress(done: int, total: int) -> None:
            bar.update(done * duration - bar.n)

        if backend == "drake":
            from srnn_drake.backends.drake import run_drake

            return run_drake(scenario, progress=progress, html=html,
                             on_interrupt=on_interrupt)
        return run_kinematic(scenario, progress=progress, on_interrupt=on_interrupt)


def say(line: str) -> None:
    """Print ``line`` to stderr at once; safe inside a signal handler (no buffered I/O),
    on a fresh line after a progress bar."""
    os.write(sys.stderr.fileno(), f"\n{line}\n".encode())


class StopHandling:
    """Ctrl-C and SIGTERM over one run, by phase.

    Start-up: they raise KeyboardInterrupt (the CLI prints one line, exit 130).
    While the backend simulates: the first stops it at the next segment and
    ``notice`` says so at once. From then on, and while the run folder is
    written: further ones are ignored (said once), so the folder is finished.
    """

    def __init__(self, out: Path, what: str = "run") -> None:
        self.out, self.what = out, what
        self.stopping = self.writing = False
        self._told = False

    def notice(self) -> None:
        """The backend's first signal: say what happens now."""
        self.stopping = True
        say(f"srnn-drake: stopping at the next segment; writing the partial {self.what} to "
            f"{self.out} (Ctrl-C again is ignored)")

    def _handler(self, signum, frame) -> None:
        if not (self.stopping or self.writing):
            raise KeyboardInterrupt
        if not self._told:
            self._told = True
            say(f"srnn-drake: still writing {self.out}; ignoring Ctrl-C until it is written")

    @contextlib.contextmanager
    def installed(self) -> Iterator["StopHandling"]:
        """While inside, SIGINT and SIGTERM go to this object."""
        sigs = (signal.SIGINT, signal.SIGTERM)
        previous = {sig: signal.signal(sig, self._handler) for sig in sigs}
        try:
            yield self
        finally:
            for sig, old in previous.items():
                signal.signal(sig, old)


def report_end(result: RunResult, folder: Path, asked: float, quiet: bool) -> int:
    """Print the summary and where it is; the exit code (130 for an interrupted run)."""
    summary = result.summary
    if not quiet:
        print_summary(summary)
    if not summary["complete"]:
        print(f"srnn-drake: interrupted after {summary['sim_time_s']:g} of {asked:g} "
              f"simulated s; kept the partial run in {folder}", file=sys.stderr)
        return INTERRUPTED
    print(folder / "summary.json")
    return 0


def run_command(args: argparse.Namespace) -> int:
    """``srnn-drake run``: every input is checked before the run starts."""
    scenario, out = prepare_run(args, lambda s: check_backend(
        s, args.backend, args.html or s.visualization.meshcat))
    html = args.html or scenario.visualization.meshcat
    stop = StopHandling(out)
    with stop.installed():
        result = run_backend(scenario, args.backend, html=html, quiet=args.quiet,
                             label=args.scenario or "", on_interrupt=stop.notice)
        stop.writing = True
        folder = write_run_folder(result, out, replace=args.force)
    return report_end(result, folder, scenario.simulation_duration, args.quiet)
