import numpy as np
import pytest

from srnn_drake.core.timing import PlanningTimeEstimator, SegmentClock


def test_running_mean_and_std_match_numpy():
    times = np.random.default_rng(0).uniform(0.001, 0.003, size=100)
    estimator = PlanningTimeEstimator()
    for t in times:
        estimator.record(t)
    assert estimator.count == 100
    assert estimator.mean == pytest.approx(times.mean())
    assert estimator.std == pytest.approx(times.std(ddof=1))
    assert estimator.lead() == pytest.approx(times.mean() + 3 * times.std(ddof=1))
    assert estimator.planning_start(10.0) == pytest.approx(10.0 - estimator.lead())


def test_initial_lead_before_measurements_and_bad_values():
    estimator = PlanningTimeEstimator(initial_lead=0.2)
    assert estimator.lead() == 0.2
    estimator.record(0.01)
    assert estimator.lead() == pytest.approx(0.01)
    with pytest.raises(ValueError):
        estimator.record(-1.0)
    with pytest.raises(ValueError):
        PlanningTimeEstimator(initial_lead=-0.1)


def test_segment_clock_steps_segments_and_stop_rows():
    from srnn_drake.core.timing import SegmentClock

    clock = SegmentClock(step_duration=0.05, steps=16)
    assert clock.segment_duration == pytest.approx(0.8)
    # 16 * 13 * 0.05 and 0.8 + 12 * 0.8 differ in the last bit: one step, one segment.
    assert clock.step_at(16 * 13 * 0.05) == clock.step_at(0.8 + 12 * 0.8) == 208
    assert clock.segment_at(0.8 + 12 * 0.8) == 13 and clock.segment_at(10.39) == 12
    assert clock.segment_start(13) == pytest.approx(10.4)
    assert clock.stop_step(0.21, 0) == 5  # first row at or after the stop
    assert clock.stop_step(0.8, 0) == 16 and clock.stop_step(0.0, 0) == 1
    assert clock.stop_step(0.81, 0) is None and clock.stop_step(float("nan"), 0) is None


def test_grid_time_reaches_drakes_event_time_for_a_whole_number_of_segments():
    clock = SegmentClock(0.05, 16)
    # 192 steps of 0.05 s end at 9.600000000000001 s, after 9.6.
    assert clock.grid_time(9.6) == 192 * 0.05 > 9.6
    assert clock.grid_time(60.0) == 60.0
    assert clock.grid_time(9.61) == 9.61  # off the grid: unchanged
