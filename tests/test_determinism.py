"""Same scenario and seed -> bit-identical run folders (kinematic backend).

Everything but wall-clock measurements must match exactly, including a run
that starts from a model saved by an earlier run.
"""

import json
import re

import numpy as np

from srnn_drake.cli import main

# Wall-clock measurements: the only outputs allowed to differ between runs.
TIMING = re.compile(r"wall|_ms(_|$)|lead")
NO_FIGURES = "{visualization: {figures: false}}"


def run(out, *args):
    code = main(["run", "--backend", "kinematic", "--quiet", "--seed", "3",
                 "--scenario-text", NO_FIGURES, "--out", str(out), *args])
    assert code == 0
    return out


def contents(folder):
    """summary.json without timings, and every array of log.npz and model.npz."""
    summary = json.loads((folder / "summary.json").read_text())
    metrics = {k: v for k, v in summary.items() if not TIMING.search(k)}
    arrays = {}
    for name in ("log.npz", "model.npz"):
        with np.load(folder / name) as data:
            arrays.update({f"{name}:{k}": data[k] for k in data.files if not TIMING.search(k)})
    return metrics, arrays


def assert_identical(a, b):
    (metrics_a, arrays_a), (metrics_b, arrays_b) = contents(a), contents(b)
    assert json.dumps(metrics_a, sort_keys=True) == json.dumps(metrics_b, sort_keys=True)
    assert arrays_a.keys() == arrays_b.keys()
    for key in arrays_a:
        # Bit-identical: equal shapes, dtypes and bytes (NaN == NaN here).
        assert arrays_a[key].dtype == arrays_b[key].dtype, key
        assert arrays_a[key].tobytes() == arrays_b[key].tobytes(), key


def test_runs_and_continued_runs_are_bit_identical(tmp_path):
    first = [run(tmp_path / f"a{i}", "--duration", "40") for i in (1, 2)]
    assert_identical(*first)
    metrics, arrays = contents(first[0])
    assert metrics["collisions"] >= 1 and metrics["segments"] == 50
    assert {"log.npz:plan", "log.npz:executed", "log.npz:alpha",
            "model.npz:weights"} <= set(arrays)
    # Continue from each saved model: the continued runs match each other too.
    second = [run(tmp_path / f"b{i}", "--duration", "24", "--model", str(a / "model.npz"))
              for i, a in zip((1, 2), first)]
    assert_identical(*second)
    # The saved model did matter: a fresh run of the same seed collides more
    # (the continued one has learned the obstacle already) and plans otherwise.
    fresh_metrics, fresh_arrays = contents(run(tmp_path / "fresh", "--duration", "24"))
    second_metrics, second_arrays = contents(second[0])
    assert second_metrics["collisions"] < fresh_metrics["collisions"]
    assert not np.array_equal(fresh_arrays["log.npz:plan"], second_arrays["log.npz:plan"])
