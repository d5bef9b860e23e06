"""The closed loop on the Drake station: short, seeded runs."""

import os
import signal

import numpy as np
import pytest

from srnn_drake.backends.drake import run_drake
from srnn_drake.scenario import load_scenario


def smoke(duration=3.2, text="{}"):
    scenario = load_scenario(scenario_name="smoke", scenario_text=text)
    scenario.simulation_duration = duration
    return scenario


def test_same_seed_same_run():
    a, b = run_drake(smoke()), run_drake(smoke())
    assert len(a.records) == 4
    for ra, rb in zip(a.records, b.records):
        np.testing.assert_array_equal(ra.plan, rb.plan)
        np.testing.assert_array_equal(ra.executed, rb.executed)
        np.testing.assert_array_equal(ra.alpha, rb.alpha)
    np.testing.assert_array_equal(a.weights, b.weights)
    np.testing.assert_array_equal(a.extra_logs["tool_position"], b.extra_logs["tool_position"])


def test_tool_follows_the_plan_in_free_space():
    result = run_drake(smoke(text="{obstacles: []}"))
    for record in result.records:
        error = np.linalg.norm(record.plan[1:] - record.executed[1:], axis=1)
        assert error.max() < 0.01  # 3 mm: far below the 9 mm learning threshold
        assert not record.alpha.any()
    s = result.summary
    assert s["collisions"] == 0 and s["learning_segments"] == 0
    assert s["via_points_reached"] == s["via_points_reached_live"]
    assert s["via_points_skipped"] == s["via_points_skipped_live"]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_ends_the_run_between_steps_keeping_the_finished_segments(sig):
    def progress(done, total):
        if done == 2:
            os.kill(os.getpid(), sig)  # as Ctrl-C or a kill; the monitor stops the run

    handler = signal.getsignal(sig)
    result = run_drake(smoke(duration=8.0), progress=progress)
    assert result.summary["complete"] is False
    assert result.summary["segments"] == len(result.records) == 2
    assert result.summary["sim_time_s"] == pytest.approx(1.6)
    assert signal.getsignal(sig) is handler  # restored


def test_a_duration_whose_last_event_rounds_late_still_gets_its_last_segment():
    # 3 segments end at 48 * 0.05 = 2.4000000000000004 s, after 2.4.
    result = run_drake(smoke(duration=2.4))
    assert [r.index for r in result.records] == [0, 1, 2]
    assert result.summary["segments"] == 3
