"""Writing a run folder: summary, scenario, model, logs and figures.

The folder is assembled under a temporary name and renamed at the end, so a
crashed run never leaves a folder that looks complete.
"""

from __future__ import annotations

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


def write_run_folder(result: RunResult, out: Path) -> Path:
    """Write every output of ``result`` into ``out`` (replacing a previous run)."""
    out = Path(out)
    check_output_folder(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    make_private_dir_public(tmp)
    try:
        scenario: Scenario = result.scenario
        (tmp / "summary.json").write_text(
            json.dumps(result.summary, indent=2, default=_json_default) + "\n")
        (tmp / "scenario.yaml").write_text(yaml_dump_typed(scenario))
        if result.weights is not None:
            save_model(tmp / "model.npz", result.weights, scenario.network, result.stops)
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
        if out.exists():
            shutil.rmtree(out)
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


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
    if result.occupancy is not None:
        figures.plot_occupancy(folder / "occupancy.png", result.occupancy.arrays(), via,
                               scenario.obstacles, "A* baseline: cells blocked by contacts",
                               metres)
