"""The offline ground truth of joint faults (station/reachability.py)."""

import numpy as np
import pytest

from srnn_drake.core.timeline import JointFault
from srnn_drake.station.reachability import fault_map, inhibited_inside
from srnn_drake.station.station import StationConfig

VIA = np.array([[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]])


@pytest.fixture(scope="module")
def limit_map():
    return fault_map(StationConfig(), JointFault("joint_4", "limit", 0.0, 1.92), n=11)


def test_the_packaged_elbow_limit_removes_the_bottom_centre_and_keeps_the_via_points(limit_map):
    assert limit_map.reachable_at(VIA).all()
    assert not limit_map.reachable_at([[0.0, -0.8], [0.2, -0.6]]).any()
    assert limit_map.reachable_at([[0.0, 0.5], [0.0, 0.0]]).all()
    assert 0.08 < 1 - limit_map.reachable.mean() < 0.3
    # The elbow alone sets the shoulder-wrist distance: the healthy IK agrees.
    assert (limit_map.tracked == limit_map.reachable).mean() > 0.95


def test_a_healthy_range_leaves_everything_reachable():
    full = fault_map(StationConfig(), JointFault("joint_4", "limit", -2.0944, 2.0944), n=5)
    assert full.reachable.all() and full.tracked.all()


def test_inhibited_inside_uses_the_planners_wall_rule():
    change = np.array([-2.0, -1.5, -0.5, 0.0, -1.2])
    unreachable = np.array([True, False, True, True, True])
    # Walls: change <= 0.5 * -2.0 -> neurons 0, 1, 4; inside: 0 and 4.
    out = inhibited_inside(change, np.zeros((5, 2)), unreachable)
    assert out["inhibited_neurons"] == 3 and out["inhibited_inside"] == 2
    assert out["inhibited_inside_share"] == pytest.approx(2 / 3)
    none = inhibited_inside(np.array([-0.1, 0.0]), np.zeros((2, 2)), np.array([True, True]))
    assert none["inhibited_inside_share"] is None
