"""Joint-fault events of the timeline: phases and validation (one-line ConfigErrors)."""

import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.timeline import Event, JointFault, Timeline

SQUARE = [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]
LIMITS = {f"joint_{i}": (-2.0, 2.0) for i in range(1, 8)}


def timeline(*events: Event, limits=LIMITS) -> Timeline:
    return Timeline.from_events([], SQUARE, list(events), 0.8, 100.0, 0.03, joint_limits=limits)


def fault(time: float, joint: str = "joint_2", kind: str = "lock", **bounds) -> Event:
    return Event(time=time, joint_fault=JointFault(joint=joint, kind=kind, **bounds))


def test_faults_are_in_force_from_their_boundary_until_repaired():
    tl = timeline(fault(10.1, kind="limit", lower=-0.5, upper=0.5),
                  fault(20.0, joint="joint_4"), fault(30.0, kind="repaired"))
    assert tl.faults_at(10.0) == {}
    assert tl.faults_at(10.4)["joint_2"] == JointFault("joint_2", "limit", -0.5, 0.5)
    assert set(tl.faults_at(25.0)) == {"joint_2", "joint_4"}
    assert set(tl.faults_at(99.0)) == {"joint_4"}
    assert tl.has_faults and tl.first_fault_time() == pytest.approx(10.4)
    assert tl.repair_time() is None  # joint_4 is never repaired
    assert timeline().has_faults is False


def test_repair_time_is_the_first_fault_free_phase():
    tl = timeline(fault(10.0), fault(50.0, kind="repaired"))
    assert tl.first_fault_time() == pytest.approx(10.4)
    assert tl.repair_time() == pytest.approx(50.4)


@pytest.mark.parametrize("event, message", [
    (fault(1.0, joint="joint_8"), r"events\[0\].joint_fault.joint = 'joint_8': no such joint; "
                                  "allowed: joint_1"),
    (fault(1.0, kind="broken"), r"events\[0\].joint_fault.kind = 'broken'; allowed: lock, "
                                "limit, repaired"),
    (fault(1.0, kind="limit", lower=-0.5), r"events\[0\].joint_fault.lower and .upper \(rad\) "
                                           "are needed"),
    (fault(1.0, kind="limit", lower=-2.5, upper=0.5),
     r"events\[0\].joint_fault.lower = -2.5 rad must be within the joint's limits \[-2, 2\]"),
    (fault(1.0, kind="limit", lower=-0.5, upper=float("nan")),
     r"events\[0\].joint_fault.upper = nan rad must be within"),
    (fault(1.0, kind="limit", lower=0.5, upper=0.5),
     r"events\[0\].joint_fault.lower = 0.5 must be < upper = 0.5"),
    (fault(1.0, kind="lock", upper=0.5), r"events\[0\].joint_fault.lower and .upper go only "
                                         "with kind: limit"),
    (fault(1.0, kind="repaired"), r"events\[0\].joint_fault: kind repaired for joint_2, which "
                                  r"has no fault at t = 1.6 s \(faulted: none\)"),
    (fault(100.0), r"events\[0\].time must be in \[0, simulation_duration = 100\) s"),
    (Event(time=1.0, remove_obstacle=0, joint_fault=JointFault("joint_2")),
     r"events\[0\] must hold exactly one of .*; got remove_obstacle, joint_fault"),
])
def test_bad_fault_events_name_the_field_and_range(event, message):
    with pytest.raises(ConfigError, match=message):
        timeline(event)


def test_faults_need_the_model_limits():
    with pytest.raises(ConfigError, match="joint faults need the arm model's joint limits"):
        timeline(fault(1.0), limits=None)


def test_scenario_validates_fault_events_against_the_lwr_and_rejects_the_kinematic_backend():
    from srnn_drake.scenario import apply_overrides, load_scenario

    scenario = load_scenario(scenario_name="smoke")
    bad = apply_overrides(scenario, [
        "{events: [{time: 1, joint_fault: {joint: joint_2, kind: limit, lower: -3, upper: 0}}]}"])
    with pytest.raises(ConfigError, match=r"lower = -3.0 rad must be within the joint's "
                                          r"limits \[-2.0944, 2.0944\] rad"):
        bad.timeline()
    good = apply_overrides(scenario, ["{events: [{time: 1, joint_fault: {joint: joint_2}}]}"])
    assert good.timeline().has_faults
    with pytest.raises(ConfigError, match=r"events\[0\].joint_fault needs the drake backend"):
        good.check_backend("kinematic")
    good.check_backend("drake")
