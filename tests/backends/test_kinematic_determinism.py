"""Same scenario and seed -> bit-identical run folders (kinematic backend).

Everything but wall-clock measurements must match exactly, including a run
that starts from a model saved by an earlier run.
"""

import numpy as np

from srnn_drake.cli import main

NO_FIGURES = "{visualization: {figures: false}}"


def run(out, *args):
    code = main(["run", "--backend", "kinematic", "--quiet", "--seed", "3",
                 "--scenario-text", NO_FIGURES, "--out", str(out), *args])
    assert code == 0
    return out


def test_runs_and_continued_runs_are_bit_identical(tmp_path, contents, assert_same_run):
    first = [run(tmp_path / f"a{i}", "--duration", "40") for i in (1, 2)]
    assert_same_run(*first)
    metrics, arrays = contents(first[0])
    assert metrics["collisions"] >= 1 and metrics["segments"] == 50
    assert {"log.npz:plan", "log.npz:executed", "log.npz:alpha",
            "model.npz:weights"} <= set(arrays)
    # Continue from each saved model: the continued runs match each other too.
    second = [run(tmp_path / f"b{i}", "--duration", "24", "--model", str(a / "model.npz"))
              for i, a in zip((1, 2), first)]
    assert_same_run(*second)
    # The saved model did matter: a fresh run of the same seed collides more
    # (the continued one has learned the obstacle already) and plans otherwise.
    fresh_metrics, fresh_arrays = contents(run(tmp_path / "fresh", "--duration", "24"))
    second_metrics, second_arrays = contents(second[0])
    assert second_metrics["collisions"] < fresh_metrics["collisions"]
    assert not np.array_equal(fresh_arrays["log.npz:plan"], second_arrays["log.npz:plan"])
