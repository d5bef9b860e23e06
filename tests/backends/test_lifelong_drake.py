"""Lifelong switches on the Drake backend: off is inhibit_only bit for bit; on, they act."""

import numpy as np

from srnn_drake.backends.drake import run_drake
from srnn_drake.scenario import apply_overrides, load_scenario
from srnn_drake.study.lifelong import INHIBIT_ONLY

# The default with each of its lifelong switches at its off value.
DEFAULT_OFF = ("{learner: {preset: default, model_reach: 0.0, outcome_rate: 0.0, "
               "outcome_radius: 1.5, stop_alpha: 0.0}, planner: {start_after_stop: same}}")


def run(text="{}", duration=16.0):
    s = apply_overrides(load_scenario(scenario_name="crowd_corner", scenario_text=INHIBIT_ONLY),
                        [text])
    s.simulation_duration = duration
    s.visualization.figures = False
    return run_drake(s)


def test_lifelong_switches_off_on_drake_are_inhibit_only_and_forgetting_relaxes(untimed):
    default = run()
    off = run("{learner: {preset: lifelong, forget_rate: 0.0}}")
    on = run("{learner: {preset: lifelong}}")
    default_off = run(DEFAULT_OFF)
    for other in (off, default_off):
        np.testing.assert_array_equal(other.weights, default.weights)
        assert untimed(other) == untimed(default)
    # The stop memory is every stop position the learner experienced, forgetting on or off
    # (model.npz carries it into a later run, as on the kinematic backend).
    for result in (on, default):
        stopped = [r.executed[r.stop_step] for r in result.records if r.stop_step is not None]
        assert stopped
        np.testing.assert_allclose(result.stops, np.reshape(stopped, (-1, 2)))
    # Same run until the first stall of 10 s; after it the weights differ.
    assert not np.array_equal(on.weights, default.weights)
    assert on.records[0].plan.tolist() == default.records[0].plan.tolist()
