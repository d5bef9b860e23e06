"""Test configuration: no network for Drake, no display for matplotlib; shared fixtures."""

import json
import os
import re

import numpy as np
import pytest

os.environ.setdefault("DRAKE_ALLOW_NETWORK", "none")
os.environ.setdefault("MPLBACKEND", "Agg")

# Wall-clock measurements: the only run-folder outputs allowed to differ between runs.
TIMING = re.compile(r"wall|cpu_time|_ms(_|$)|lead|realtime_factor")


def run_folder_contents(folder):
    """summary.json without timings, and every array of log.npz and model.npz."""
    summary = json.loads((folder / "summary.json").read_text())
    metrics = {k: v for k, v in summary.items() if not TIMING.search(k)}
    arrays = {}
    for name in ("log.npz", "model.npz"):
        with np.load(folder / name) as data:
            arrays.update({f"{name}:{k}": data[k] for k in data.files if not TIMING.search(k)})
    return metrics, arrays


def _assert_same_run(a, b):
    (metrics_a, arrays_a), (metrics_b, arrays_b) = run_folder_contents(a), run_folder_contents(b)
    assert json.dumps(metrics_a, sort_keys=True) == json.dumps(metrics_b, sort_keys=True)
    assert arrays_a.keys() == arrays_b.keys()
    for key in arrays_a:
        # Bit-identical: equal shapes, dtypes and bytes (NaN == NaN here).
        assert arrays_a[key].dtype == arrays_b[key].dtype, key
        assert arrays_a[key].shape == arrays_b[key].shape, key
        assert arrays_a[key].tobytes() == arrays_b[key].tobytes(), key


def untimed_summary(result) -> str:
    """A RunResult's summary without its timing keys (TIMING), as JSON text to compare."""
    return json.dumps({k: v for k, v in result.summary.items() if not TIMING.search(k)})


@pytest.fixture
def untimed():
    return untimed_summary


@pytest.fixture
def contents():
    """contents(folder) -> (metrics without timings, {file:array: array})."""
    return run_folder_contents


@pytest.fixture
def assert_same_run():
    """assert_same_run(a, b): two run folders are bit-identical apart from timings."""
    return _assert_same_run


def _fake_run(out, run, collisions, adaptation, throughput, obstacles=1):
    """A sweep run folder with a hand-made summary and log (for aggregation tests)."""
    folder = run.folder(out)
    folder.mkdir(parents=True)
    first = None if adaptation is None else 10.0
    per_obstacle = [{"adaptation_time_s": adaptation, "collisions": collisions,
                     "first_collision_time_s": first, "first_collision_segment": 1,
                     "last_planned_hit_segment": 3} for _ in range(obstacles)]
    summary = {
        "sim_time_s": 400.0, "wall_time_s": 10.0, "collisions": collisions,
        "last_collision_time_s": None if adaptation is None else 10.0 + adaptation,
        "first_collision_time_s": first, "last_via_point_time_s": 399.0,
        "via_points_reached": 90, "throughput_per_min": throughput,
        "detours": {"left": 3, "right": 4}, "last_planned_hit_segment": 3,
        "per_obstacle": per_obstacle, "complete": True,
    }
    (folder / "summary.json").write_text(json.dumps(summary))
    (folder / "sweep_run.json").write_text(json.dumps(
        {"condition": run.condition, "varied": dict(run.varied), "seed": run.seed,
         "label": run.label}))
    stop_step = np.full(500, -1)
    stop_step[10:10 + collisions] = 5
    np.savez(folder / "log.npz", start_time=0.8 * np.arange(500), stop_step=stop_step)
    return folder


@pytest.fixture
def fake_run():
    """fake_run(out, sweep_run, collisions, adaptation_s, throughput[, obstacles])."""
    return _fake_run
