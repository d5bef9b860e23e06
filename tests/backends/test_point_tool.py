import numpy as np
import pytest

from srnn_drake.core.geometry import Obstacle
from srnn_drake.backends.point_tool import execute

PLAN = np.column_stack([np.linspace(-0.6, 0.6, 13), np.zeros(13)])
OBSTACLE = Obstacle(center=[0.0, 0.0], radius=0.2)


def test_free_space_follows_the_plan_exactly():
    result = execute(PLAN, PLAN[0], 0.05, [], 0.03)
    np.testing.assert_array_equal(result.executed, PLAN)
    assert result.stop_step is None and result.obstacle is None


def test_stops_at_obstacle_surface_plus_tool_radius_and_holds():
    result = execute(PLAN, PLAN[0], 0.05, [Obstacle([0.9, 0.9], 0.05), OBSTACLE], 0.03)
    assert result.obstacle == 1
    contact = result.executed[result.stop_step]
    assert contact[0] == pytest.approx(-0.23)
    np.testing.assert_array_equal(result.executed[result.stop_step:],
                                  np.tile(contact, (13 - result.stop_step, 1)))
    # Stop between rows 3 (x = -0.3) and 4 (x = -0.2): 70% of the way.
    assert result.stop_step == 4
    assert result.stop_offset == pytest.approx((3 + 0.7) * 0.05)


def test_restart_from_contact_moving_away_is_free():
    stopped = execute(PLAN, PLAN[0], 0.05, [OBSTACLE], 0.03).executed[-1]
    back = np.linspace(stopped, [-0.6, 0.3], 5)
    result = execute(back, stopped, 0.05, [OBSTACLE], 0.03)
    assert result.stop_step is None


def test_lag_trails_the_plan_and_noise_needs_rng():
    result = execute(PLAN, PLAN[0], 0.05, [], 0.0, lag=0.05)
    assert np.all(result.executed[1:, 0] < PLAN[1:, 0])
    noisy = execute(PLAN, PLAN[0], 0.05, [], 0.0, noise=0.01, rng=np.random.default_rng(0))
    deviation = np.linalg.norm(noisy.executed - PLAN, axis=1)
    assert 0 < deviation.max() < 0.05


def test_retract_backs_off_along_the_approach_path_then_holds():
    result = execute(PLAN, PLAN[0], 0.05, [OBSTACLE], 0.03, retract_distance=0.1,
                     retract_speed=1.0)
    k = result.stop_step
    contact = result.executed[k]
    # 1 unit/s * 0.05 s = 0.05 per step back along the x axis, until 0.1 away.
    np.testing.assert_allclose(result.executed[k + 1], contact - [0.05, 0.0])
    np.testing.assert_allclose(result.executed[k + 2:], np.tile(contact - [0.1, 0.0],
                                                                (13 - k - 2, 1)))
    # A retract longer than the approach ends at the segment start.
    long = execute(PLAN, PLAN[0], 0.05, [OBSTACLE], 0.03, retract_distance=5.0,
                   retract_speed=100.0)
    np.testing.assert_allclose(long.executed[-1], PLAN[0])


def test_the_clearance_sets_where_the_tool_stops():
    """The station's stop distance (tool radius + margin) stops the tool that much earlier."""
    contact = execute(PLAN, PLAN[0], 0.05, [OBSTACLE], 0.03)
    margin = execute(PLAN, PLAN[0], 0.05, [OBSTACLE], 0.03 + 0.04)
    assert margin.executed[margin.stop_step][0] == pytest.approx(-0.27)
    assert margin.stop_offset == pytest.approx(contact.stop_offset - 0.04 / 0.1 * 0.05)
