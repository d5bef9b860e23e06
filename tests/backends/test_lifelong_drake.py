"""Lifelong forgetting on the Drake backend: off is the default bit for bit; on, it forgets."""

import numpy as np

from srnn_drake.backends.drake import run_drake
from srnn_drake.scenario import load_scenario


def run(text="{}", duration=16.0):
    s = load_scenario(scenario_name="crowd_corner", scenario_text=text)
    s.simulation_duration = duration
    s.visualization.figures = False
    return run_drake(s)


def test_forgetting_on_drake_off_is_the_default_and_on_relaxes_the_weights(untimed):
    default = run()
    off = run("{learner: {preset: lifelong, forget_rate: 0.0}}")
    on = run("{learner: {preset: lifelong}}")
    np.testing.assert_array_equal(off.weights, default.weights)
    assert untimed(off) == untimed(default)
    # The stop memory is every stop position the learner experienced, forgetting on or off
    # (model.npz carries it into a later run, as on the kinematic backend).
    for result in (on, default):
        stopped = [r.executed[r.stop_step] for r in result.records if r.stop_step is not None]
        assert stopped
        np.testing.assert_allclose(result.stops, np.reshape(stopped, (-1, 2)))
    # Same run until the first stall of 10 s; after it the weights differ.
    assert not np.array_equal(on.weights, default.weights)
    assert on.records[0].plan.tolist() == default.records[0].plan.tolist()
