"""Same scenario and seed -> bit-identical run folders (Drake backend, issue 8).

A short smoke run twice, then twice more from the model the first one
saved: summary.json (without wall-clock measurements) and every array of
log.npz and model.npz must match bit for bit.
"""

import numpy as np

from srnn_drake.cli import main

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


def test_drake_runs_and_continued_runs_are_bit_identical(tmp_path, contents, assert_same_run):
    first = [run(tmp_path / f"a{i}") for i in (1, 2)]
    assert_same_run(*first)
    metrics, arrays = contents(first[0])
    assert metrics["backend"] == "drake" and metrics["segments"] == 4
    # It collided and learned, so the saved model is not the initial one.
    assert metrics["collisions"] >= 1 and metrics["learning_segments"] >= 1
    assert {"log.npz:plan", "log.npz:executed", "log.npz:alpha", "log.npz:tool_position",
            "log.npz:obstacle_distance", "model.npz:weights"} <= set(arrays)
    second = [run(tmp_path / f"b{i}", "--model", str(a / "model.npz"))
              for i, a in zip((1, 2), first)]
    assert_same_run(*second)
    # The loaded model mattered: same seed and duration, other plans.
    _, second_arrays = contents(second[0])
    assert not np.array_equal(arrays["log.npz:plan"], second_arrays["log.npz:plan"])


def test_skipped_safety_checks_change_nothing(tmp_path, contents, assert_same_run):
    """station.safety.max_tool_speed only skips checks that could not have seen
    the tool within the query distance: with it (the default) and without it
    (0, a query every period) the run is bit-identical, stops included."""
    skipping = run(tmp_path / "skipping")
    every = run(tmp_path / "every", "--scenario-text",
                SCENARIO[:-1] + ", station: {safety: {max_tool_speed: 0.0}}}")
    assert_same_run(skipping, every)
    metrics, _ = contents(skipping)
    assert metrics["collisions"] >= 1 and metrics["safety_speed_violations"] == 0
