"""Joint faults on a bare station: a locked joint stays, a limited one stays in range,
a repaired one moves again; the tracking stop holds the arm when the tool lags."""


import numpy as np
import pytest

from srnn_drake.core.timeline import JointFault
from srnn_drake.station.faults import JointFaults
from srnn_drake.station.joints import lwr_joint_limits
from srnn_drake.station.station import MakeStation, StationConfig

TARGET = np.array([0.5, 0.5])


def _q(run, simulator, plant):
    return plant.GetPositions(plant.GetMyContextFromRoot(simulator.get_context())).copy()


def _tool(run, simulator):
    station = run.station
    return station.GetOutputPort("tool_position").Eval(
        station.GetMyContextFromRoot(simulator.get_context()))


def test_model_limits_match_the_plant():
    plant = MakeStation().GetSubsystemByName("plant")
    limits = lwr_joint_limits()
    for name, (low, high) in limits.items():
        joint = plant.GetJointByName(name)
        assert joint.position_lower_limits()[0] == pytest.approx(low)
        assert joint.position_upper_limits()[0] == pytest.approx(high)


def test_healthy_station_follows_the_step(step_station):
    run, simulator, plant = step_station()
    q0 = _q(run, simulator, plant)
    simulator.AdvanceTo(4.0)
    assert np.linalg.norm(_tool(run, simulator) - TARGET) < 1e-3
    assert abs(_q(run, simulator, plant)[1] - q0[1]) > 0.05  # joint_2 moves on this step


def test_locked_joint_does_not_move_and_repaired_moves_again(step_station):
    run, simulator, plant = step_station()
    faults = JointFaults(run.station)
    context = simulator.get_mutable_context()
    q0 = _q(run, simulator, plant)
    faults.Apply(context, {"joint_2": JointFault("joint_2", "lock")})
    simulator.AdvanceTo(4.0)
    q1 = _q(run, simulator, plant)
    assert abs(q1[1] - q0[1]) < 1e-9
    assert np.max(np.abs(q1 - q0)) > 0.05  # the other joints follow their references
    assert np.linalg.norm(_tool(run, simulator) - TARGET) > 0.02  # so the tool stops short
    faults.Apply(context, {})
    simulator.AdvanceTo(6.0)
    assert abs(_q(run, simulator, plant)[1] - q0[1]) > 0.05
    assert np.linalg.norm(_tool(run, simulator) - TARGET) < 1e-3


def test_limited_joint_stays_within_its_new_range_and_repaired_moves_again(step_station):
    run, simulator, plant = step_station()
    faults = JointFaults(run.station)
    context = simulator.get_mutable_context()
    q0 = _q(run, simulator, plant)
    lower, upper = q0[1] - 0.03, q0[1] + 0.03  # joint_2 must move > 0.05 rad for the step
    faults.Apply(context, {"joint_2": JointFault("joint_2", "limit", lower, upper)})
    seen = []
    for k in range(1, 33):
        simulator.AdvanceTo(0.8 + 0.1 * k)
        seen.append(_q(run, simulator, plant)[1])
    assert min(seen) >= lower - 1e-4 and max(seen) <= upper + 1e-4
    assert max(seen) - min(seen) > 0.02  # it moves inside the range
    assert np.linalg.norm(_tool(run, simulator) - TARGET) > 0.02
    faults.Apply(context, {})
    assert plant.GetJointByName("joint_2").position_lower_limits()[0] == \
        pytest.approx(lwr_joint_limits()["joint_2"][0])
    simulator.AdvanceTo(6.0)
    assert np.linalg.norm(_tool(run, simulator) - TARGET) < 1e-3


def test_a_joint_beyond_the_new_range_is_not_thrown_back_the_bound_follows_it(step_station):
    run, simulator, plant = step_station()
    faults = JointFaults(run.station)
    context = simulator.get_mutable_context()
    q0 = _q(run, simulator, plant)[1]
    faults.Apply(context, {"joint_2": JointFault("joint_2", "limit", q0 + 0.1, q0 + 0.3)})
    assert faults.LimitsInForce()["joint_2"] == (pytest.approx(q0), pytest.approx(q0 + 0.3))
    simulator.AdvanceTo(1.6)
    velocity = plant.GetVelocities(plant.GetMyContextFromRoot(simulator.get_context()))[1]
    assert abs(velocity) < 0.5
    q_now = _q(run, simulator, plant)[1]
    widened = faults.Tighten(context)
    expected = max(q0, min(q0 + 0.1, q_now))  # follows the joint inward, never outward
    low, high = faults.LimitsInForce()["joint_2"]
    assert low == pytest.approx(expected) and high == pytest.approx(q0 + 0.3)
    assert widened == (expected < q0 + 0.1)
    assert plant.GetJointByName("joint_2").position_lower_limits()[0] == pytest.approx(low)


def test_tracking_stop_holds_the_arm_when_a_locked_joint_leaves_the_tool_behind(step_station):
    run, simulator, plant = step_station(tracking=True)
    station = run.station
    faults = JointFaults(station)
    context = simulator.get_mutable_context()
    faults.Apply(context, {"joint_2": JointFault("joint_2", "lock")})
    simulator.AdvanceTo(1.55)  # the plan of segment 1 is running
    station_context = station.GetMyContextFromRoot(simulator.get_context())
    assert station.GetOutputPort("tracking_stops").Eval(station_context)[0] >= 1
    assert station.GetOutputPort("stop").Eval(station_context)[0] == 1.0
    stop_time = station.GetOutputPort("stop_time").Eval(station_context)[0]
    assert 0.8 < stop_time < 1.55
    error = station.GetOutputPort("tracking_error").Eval(station_context)[0]
    assert error < StationConfig().tracking_stop.bound  # held: the reference is the arm


def test_tracking_stop_never_fires_on_a_healthy_station(step_station):
    run, simulator, plant = step_station(tracking=True)
    simulator.AdvanceTo(4.0)
    station = run.station
    station_context = station.GetMyContextFromRoot(simulator.get_context())
    assert station.GetOutputPort("tracking_stops").Eval(station_context)[0] == 0
    assert np.linalg.norm(_tool(run, simulator) - TARGET) < 1e-3
