"""The one multi-run engine: run specs executed serially, in processes or on Dask.

Every study (``sweep``, ``ablate``, ``experiment``, the resolution study) is a
preset that makes a list of :class:`RunSpec` and a ``measure`` function, and
hands them to :func:`run_specs`. A run that raises is recorded as failed (in
its :class:`Outcome`, and in ``<out>.error.json`` when it has a run folder);
the other runs go on. With ``resume``, a run whose folder is complete is
skipped, so an interrupted study picks up where it stopped.
"""

from __future__ import annotations

import json
import sys
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.files import atomic_write_text

if TYPE_CHECKING:
    from srnn_drake.backends.result import RunResult
    from srnn_drake.scenario import Scenario

EXECUTIONS = ("serial", "process", "dask")


@dataclass(frozen=True)
class RunSpec:
    """One run: which scenario, changed how, on which backend, written where.

    ``overrides`` are YAML mappings applied in order on top of the named
    scenario; ``model`` is a ``model.npz`` (the network's weights) or an
    ``occupancy.npz`` (the A* baseline's grid) to start from; ``out`` is the
    run folder to write (None: nothing written); ``extra_files`` go into that
    folder too; ``tags`` say what the run is in its study (layout, condition...).
    """

    scenario: str = "e1"
    scenario_file: str | None = None
    overrides: tuple[str, ...] = ()
    backend: str = "kinematic"
    seed: int = 0
    duration: float | None = None
    model: str | None = None
    out: str | None = None
    label: str = ""
    tags: dict = field(default_factory=dict, hash=False, compare=False)
    extra_files: dict = field(default_factory=dict, hash=False, compare=False)

    @property
    def error_file(self) -> Path | None:
        """Where a failure of this run is recorded (next to its folder)."""
        if self.out is None:
            return None
        folder = Path(self.out)
        return folder.with_name(folder.name + ".error.json")

    def scenario_object(self) -> Scenario:
        """The validated scenario this spec describes."""
        from srnn_drake.scenario import apply_overrides, load_scenario

        scenario = load_scenario(filename=self.scenario_file, scenario_name=self.scenario)
        scenario = apply_overrides(scenario, list(self.overrides))
        scenario.random_seed = self.seed
        if self.duration is not None:
            scenario.simulation_duration = self.duration
        if self.model is not None and Path(self.model).name == "occupancy.npz":
            scenario.astar.initial_occupancy = str(self.model)
        elif self.model is not None:
            scenario.initial_model = str(self.model)
        scenario.validate()
        return scenario


@dataclass
class Outcome:
    """What became of one spec: ``ok`` (with ``row``), ``failed`` (with ``error``) or
    ``skipped`` (its folder was complete)."""

    spec: RunSpec
    status: str
    row: dict | None = None
    error: str | None = None


def summary_of(spec: RunSpec, result: RunResult) -> dict:
    """The default measure: the run's summary."""
    return result.summary


def execute(spec: RunSpec, measure: Callable = summary_of) -> Outcome:
    """Run one spec, write its folder, measure it; never raises (errors are recorded)."""
    try:
        from srnn_drake.run import run_backend
        from srnn_drake.run_folder import write_run_folder

        result = run_backend(spec.scenario_object(), spec.backend)
        if spec.out is not None:
            result.extra_files.update(spec.extra_files)
            write_run_folder(result, Path(spec.out), replace=True)  # resume re-runs
            spec.error_file.unlink(missing_ok=True)
        return Outcome(spec, "ok", row=measure(spec, result))
    except Exception as exc:  # recorded, so that one failed run does not end the study
        message = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        return _failed(spec, message, traceback.format_exc())


def _failed(spec: RunSpec, message: str, trace: str = "") -> Outcome:
    if spec.error_file is not None:
        atomic_write_text(spec.error_file, json.dumps(
            {"label": spec.label, "seed": spec.seed, "error": message, "traceback": trace},
            indent=2) + "\n")
    return Outcome(spec, "failed", error=message)


def is_complete(folder: Path | str | None) -> bool:
    """A run folder whose summary says the run finished (not interrupted)."""
    if folder is None:
        return False
    try:
        summary = json.loads((Path(folder) / "summary.json").read_text())
    except (OSError, ValueError):
        return False
    return bool(summary.get("complete", True))


def run_specs(specs: Sequence[RunSpec], measure: Callable = summary_of, *,
              execution: str = "process", workers: int = 2, scheduler: str | None = None,
              resume: bool = False, progress: Callable[[int, int], None] | None = None,
              desc: str | None = None) -> list[Outcome]:
    """Run every spec; outcomes come back in spec order.

    Args:
        measure: ``measure(spec, result) -> dict``, run in the worker
            (module-level, so that it pickles).
        execution: ``serial`` (this process), ``process`` (a pool of
            ``workers`` processes) or ``dask`` (a LocalCluster of ``workers``,
            or the cluster at ``scheduler``).
        resume: skip the specs whose run folder is complete.
        progress: called with (done, total) as runs finish.
        desc: also show a progress bar with this name on stderr.
    """
    check_execution(execution, workers, scheduler)
    outcomes: list[Outcome | None] = [
        Outcome(s, "skipped") if resume and is_complete(s.out) else None for s in specs]
    todo = [i for i, o in enumerate(outcomes) if o is None]
    report = _Progress(len(specs), progress, desc)
    report(len(specs) - len(todo))
    runner = {"serial": _run_serial, "process": _run_processes, "dask": _run_dask}[execution]
    try:
        if todo:
            for i, outcome in runner([specs[i] for i in todo], measure, workers, scheduler,
                                     todo):
                outcomes[i] = outcome
                report(1)
    finally:
        report.close()
    return outcomes


def check_execution(execution: str, workers: int, scheduler: str | None = None) -> None:
    """ConfigError unless the execution settings make sense together."""
    if execution not in EXECUTIONS:
        raise ConfigError(f"--execution must be one of {', '.join(EXECUTIONS)}, "
                          f"got {execution!r}")
    if workers < 1:
        raise ConfigError(f"--workers must be >= 1, got {workers}")
    if scheduler and execution != "dask":
        raise ConfigError(f"--scheduler needs --execution dask, not {execution!r}")


class _Progress:
    """Counts finished runs into a callback and an optional tqdm bar."""

    def __init__(self, total: int, callback, desc: str | None) -> None:
        self._total, self._done, self._callback = total, 0, callback
        self._bar = None
        if desc is not None:
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit="run", file=sys.stderr, desc=desc)

    def __call__(self, finished: int) -> None:
        self._done += finished
        if self._bar is not None:
            self._bar.update(finished)
        if self._callback is not None:
            self._callback(self._done, self._total)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _run_serial(specs, measure, workers, scheduler, indices):
    for i, spec in zip(indices, specs):
        yield i, execute(spec, measure)


def _run_processes(specs, measure, workers, scheduler, indices):
    with ProcessPoolExecutor(max_workers=workers) as pool:
        pending = {pool.submit(execute, spec, measure): (i, spec)
                   for i, spec in zip(indices, specs)}
        while pending:
            finished, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                i, spec = pending.pop(future)
                yield i, _collect(future, spec)


def _run_dask(specs, measure, workers, scheduler, indices):
    from dask.distributed import as_completed

    client = make_client(scheduler, workers)
    try:
        futures = {client.submit(execute, spec, measure, pure=False): (i, spec)
                   for i, spec in zip(indices, specs)}
        for future in as_completed(futures):
            i, spec = futures[future]
            yield i, _collect(future, spec)
    finally:
        cluster = getattr(client, "cluster", None)
        client.close()
        if cluster is not None and scheduler is None:
            cluster.close()


def _collect(future, spec: RunSpec) -> Outcome:
    try:
        return future.result()
    except Exception as exc:  # the worker itself died (e.g. killed)
        return _failed(spec, f"worker lost: {' '.join(str(exc).split())}")


def make_client(scheduler: str | None, workers: int):
    """A Dask client: on an existing scheduler, or on a LocalCluster of ``workers``."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError("Dask execution needs Dask: pip install 'srnn_drake[sweep]' "
                          "(or pip install 'dask[distributed]')") from None
    if scheduler:
        try:
            return Client(scheduler, timeout="10s")
        except OSError as exc:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    import logging

    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster)


def require_ok(outcomes: Sequence[Outcome]) -> list[dict]:
    """The rows of the runs, or RuntimeError naming every run that failed."""
    failed = [o for o in outcomes if o.status == "failed"]
    if failed:
        names = "; ".join(f"{o.spec.label or o.spec.scenario} seed {o.spec.seed}: {o.error}"
                          for o in failed)
        raise RuntimeError(f"{len(failed)} of {len(outcomes)} runs failed: {names}")
    return [o.row for o in outcomes]
