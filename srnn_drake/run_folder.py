"""Writing a run folder: summary, scenario, model, logs and figures.

The folder is assembled under a temporary name and renamed at the end, so a
crashed run never leaves a folder that looks complete.
"""

from __future__ import annotations

import dataclasses as dc
import errno
import json
import os
import subprocess
import shutil
import tempfile
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from srnn_drake import figures
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.files import make_private_dir_public
from srnn_drake.core.model_io import save_model
from srnn_drake.backends.result import RunResult
from srnn_drake.scenario import Scenario


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def check_output_folder(out: Path, replace: bool = True) -> None:
    """Raise ConfigError unless a run folder can be written at ``out``.

    A missing or empty folder is fine. An earlier run folder (it holds a
    ``summary.json``) is replaced only with ``replace`` (the CLI's ``--force``;
    a sweep re-running an interrupted run); any other folder or file never is.
    """
    out = Path(out)
    if out.name in ("", ".", ".."):
        raise ConfigError(f"--out must name a folder to create, got {str(out)!r}")
    if out.exists():
        if not out.is_dir():
            raise ConfigError(f"--out {out} exists and is not a folder; choose another path")
        if any(out.iterdir()):
            if not (out / "summary.json").exists():
                raise ConfigError(f"--out {out} exists and is not a run folder; "
                                  "choose another path")
            if not replace:
                raise ConfigError(f"--out {out} holds an earlier run; pass --force to replace "
                                  "it, or choose another path")
    parent = out.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"--out {out} cannot be created: {parent} is not a writable folder")


def log_arrays(result: RunResult) -> dict[str, np.ndarray]:
    """Per-segment logs as arrays (``log.npz``)."""
    records = result.records
    none = -1
    return {
        "start_time": np.array([r.start_time for r in records]),
        "plan": np.array([r.plan for r in records]),
        "executed": np.array([r.executed for r in records]),
        "alpha": np.array([r.alpha for r in records]),
        "active_via": np.array([r.active_via for r in records]),
        "stop_step": np.array([none if r.stop_step is None else r.stop_step for r in records]),
        "stop_time": np.array([np.nan if r.stop_time is None else r.stop_time for r in records]),
        "collided_obstacle": np.array([none if r.collided_obstacle is None
                                       else r.collided_obstacle for r in records]),
        "plan_ms": np.array([r.plan_ms for r in records]),
        "learn_ms": np.array([r.learn_ms for r in records]),
        "weight_change_nnz": np.array([r.weight_change_nnz for r in records]),
        "weight_change_sum": np.array([r.weight_change_sum for r in records]),
        "planning_lead_s": result.planning_leads,
        **({} if result.incoming_change is None
           else {"weight_change_incoming_mean": result.incoming_change}),
    }


def what_ran(result: RunResult) -> tuple[Scenario, dict]:
    """The scenario and summary to record for ``result``.

    An interrupted run records what ran: its scenario's ``simulation_duration``
    is the duration reached (whole segments, at least one, so that it reruns),
    and the summary keeps the one asked for as ``requested_duration_s``.
    """
    scenario, summary = result.scenario, dict(result.summary)
    if summary.get("complete", True):
        return scenario, summary
    segment = scenario.planner.steps * scenario.planner.step_duration
    summary.setdefault("requested_duration_s", scenario.simulation_duration)
    reached = max(int(summary.get("segments", 0)), 1) * segment
    return dc.replace(scenario, simulation_duration=reached), summary


def _scenario_text(scenario: Scenario, summary: dict) -> str:
    """scenario.yaml: the scenario, headed by a comment when the run was interrupted."""
    text = yaml_dump_typed(scenario)
    if summary.get("complete", True):
        return text
    return (f"# Interrupted: ran {summary.get('sim_time_s', 0.0):g} s of the "
            f"{summary['requested_duration_s']:g} s asked for; simulation_duration below is "
            "what ran.\n" + text)


def write_run_folder(result: RunResult, out: Path, replace: bool = False) -> Path:
    """Write every output of ``result`` into the run folder ``out``.

    The folder is written under a temporary name, then renamed to ``out`` only
    if ``out`` is absent or empty at that moment, or holds an earlier run and
    ``replace`` is set (the CLI's ``--force``; callers check ``out`` before the
    run too, with ``check_output_folder``). So two runs started together with
    the same ``out`` cannot both win: the second gets a ConfigError, and its
    folder is kept beside ``out`` as ``<out>.N`` (named in the error). An OS
    error (disk full, permission) leaves no folder behind.
    """
    out = Path(out)
    if out.name in ("", ".", ".."):
        raise ConfigError(f"--out must name a folder to create, got {str(out)!r}")
    scenario, summary = what_ran(result)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    except OSError as exc:
        raise _write_error(out, exc) from exc
    make_private_dir_public(tmp)
    try:
        (tmp / "summary.json").write_text(
            json.dumps(summary, indent=2, default=_json_default) + "\n")
        (tmp / "scenario.yaml").write_text(_scenario_text(scenario, summary))
        if result.weights is not None:
            save_model(tmp / "model.npz", result.weights, scenario.network, result.stops,
                       result.srnn.grid.dims if result.srnn is not None else None)
        if result.occupancy is not None:
            with open(tmp / "occupancy.npz", "wb") as f:
                np.savez_compressed(f, **result.occupancy.arrays())
        with open(tmp / "log.npz", "wb") as f:
            np.savez_compressed(f, **log_arrays(result), **result.extra_logs)
        for name, content in result.extra_files.items():
            mode = "wb" if isinstance(content, bytes) else "w"
            with open(tmp / name, mode) as f:
                f.write(content)
        if "diagram.dot" in result.extra_files and shutil.which("dot"):
            subprocess.run(["dot", "-Tsvg", str(tmp / "diagram.dot"), "-o",
                            str(tmp / "diagram.svg")], check=False, capture_output=True)
        if scenario.visualization.figures:
            (tmp / "figures").mkdir()
            _write_figures(result, tmp / "figures")
        _publish(tmp, out, replace)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise _write_error(out, exc) from exc
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def _write_error(out: Path, exc: OSError) -> OSError:
    """``exc`` as one line naming the run folder."""
    reason = exc.strerror or str(exc)
    where = f" ({exc.filename})" if exc.filename else ""
    return OSError(exc.errno, f"cannot write the run folder {out}: {reason}{where}")


def _publish(tmp: Path, out: Path, replace: bool) -> None:
    """Rename the finished folder ``tmp`` to ``out``; the check of ``out`` and the
    rename are one step (rename(2) fails on a folder that is not empty)."""
    for _ in range(10):  # another writer may move ``out`` between our steps
        try:
            os.rename(tmp, out)
            return
        except OSError as exc:
            if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY, errno.ENOTDIR):
                raise
        try:
            check_output_folder(out, replace)
        except ConfigError as exc:
            kept = _keep_beside(tmp, out)
            raise ConfigError(f"{exc} (it was written while this run went on; this run "
                              f"is kept in {kept})") from None
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.replaced-", dir=out.parent))
        try:
            os.rename(out, old)
        except FileNotFoundError:
            old.rmdir()
            continue
        try:
            os.rename(tmp, out)
        except OSError:
            os.rename(old, out)
            raise
        shutil.rmtree(old, ignore_errors=True)
        return
    raise ConfigError(f"--out {out} keeps changing while this run is written; "
                      "choose another path")


def _keep_beside(tmp: Path, out: Path) -> Path:
    """Rename ``tmp`` to the first free ``<out>.N``."""
    for n in range(1, 1000):
        kept = out.with_name(f"{out.name}.{n}")
        try:
            os.rename(tmp, kept)
            return kept
        except OSError as exc:
            if exc.errno not in (errno.EEXIST, errno.ENOTEMPTY, errno.ENOTDIR):
                raise
    return tmp


def _write_figures(result: RunResult, folder: Path) -> None:
    scenario = result.scenario
    via = np.asarray(scenario.via_points, dtype=float)
    metres = scenario.station.workspace.half_size
    if scenario.method == "astar":
        label = "A* baseline"
    else:
        label = "learning on" if scenario.learner.enabled else "learning off"
    figures.plot_paths(folder / "paths.png", result.records, via, scenario.obstacles,
                       f"{result.summary['backend']} backend, seed {scenario.random_seed}, "
                       f"{label}", metres)
    squared = scenario.learner.resolved().metric == "squared_l2"
    figures.plot_dissonance(folder / "dissonance.png", result.records,
                            scenario.learner.threshold, scenario.planner.step_duration,
                            "cognitive dissonance",
                            "units², squared L2" if squared else "units, L2",
                            cap=scenario.learner.resolved().alpha_max)
    if result.incoming_change is not None:
        figures.plot_weight_change(folder / "weight_change.png", result.incoming_change,
                                   scenario.network.grid_size, scenario.obstacles,
                                   "mean change of incoming weights", via, metres)
        if result.srnn is not None and result.srnn.grid.dim == 3:
            figures.plot_weight_change_projections(
                folder / "weight_change_projections.png", result.incoming_change,
                result.srnn.grid.dims, scenario.obstacles,
                "mean change of incoming weights, seen along each axis", via, metres)
    if result.occupancy is not None:
        figures.plot_occupancy(folder / "occupancy.png", result.occupancy.arrays(), via,
                               scenario.obstacles, "A* baseline: cells blocked by contacts",
                               metres)
