import numpy as np
import pytest

from srnn_drake.core.timing import PlanningTimeEstimator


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
