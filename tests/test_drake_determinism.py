"""Same scenario and seed -> bit-identical run folders (Drake backend, issue 8).

A short smoke run twice, then twice more from the model the first one
saved: summary.json (without wall-clock measurements) and every array of
log.npz and model.npz must match bit for bit.
"""

import json
import re

import numpy as np

from srnn_drake.cli import main

# Wall-clock measurements: the only outputs allowed to differ between runs.
TIMING = re.compile(r"wall|_ms(_|$)|lead|realtime_factor")
# The smoke scenario (E1) with its obstacle moved onto the first edge, so the
# 3.2 s run collides and learns (the E1 obstacle is not reached that soon).
SCENARIO = ("{visualization: {figures: false}, "
            "obstacles: [{center: [-0.6, 0.0], radius: 0.2}]}")


def run(out, *args):
    code = main(["run", "--backend", "drake", "--scenario", "smoke", "--quiet",
                 "--seed", "2", "--duration", "3.2", "--scenario-text", SCENARIO,
                 "--out", str(out), *args])
    assert code == 0
    return out


def contents(folder):
    """summary.json without timings, and every array of log.npz and model.npz."""
    summary = json.loads((folder / "summary.json").read_text())
    metrics = {k: v for k, v in summary.items() if not TIMING.search(k)}
    arrays = {}
    for name in ("log.npz", "model.npz"):
        with np.load(folder / name) as data:
            arrays.update({f"{name}:{k}": data[k] for k in data.files
                           if not TIMING.search(k)})
    return metrics, arrays


def assert_identical(a, b):
    (metrics_a, arrays_a), (metrics_b, arrays_b) = contents(a), contents(b)
    assert json.dumps(metrics_a, sort_keys=True) == json.dumps(metrics_b, sort_keys=True)
    assert arrays_a.keys() == arrays_b.keys()
    for key in arrays_a:
        # Bit-identical: equal shapes, dtypes and bytes (NaN == NaN here).
        assert arrays_a[key].dtype == arrays_b[key].dtype, key
        assert arrays_a[key].shape == arrays_b[key].shape, key
        assert arrays_a[key].tobytes() == arrays_b[key].tobytes(), key


def test_drake_runs_and_continued_runs_are_bit_identical(tmp_path):
    first = [run(tmp_path / f"a{i}") for i in (1, 2)]
    assert_identical(*first)
    metrics, arrays = contents(first[0])
    assert metrics["backend"] == "drake" and metrics["segments"] == 4
    # It collided and learned, so the saved model is not the initial one.
    assert metrics["collisions"] >= 1 and metrics["learning_segments"] >= 1
    assert {"log.npz:plan", "log.npz:executed", "log.npz:alpha", "log.npz:tool_position",
            "log.npz:obstacle_distance", "model.npz:weights"} <= set(arrays)
    second = [run(tmp_path / f"b{i}", "--model", str(a / "model.npz"))
              for i, a in zip((1, 2), first)]
    assert_identical(*second)
    # The loaded model mattered: same seed and duration, other plans.
    _, second_arrays = contents(second[0])
    assert not np.array_equal(arrays["log.npz:plan"], second_arrays["log.npz:plan"])
