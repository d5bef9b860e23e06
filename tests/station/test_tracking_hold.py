"""tracking_stop.hold = last_good: a tracking stop holds the arm at the pose it last
tracked well (error <= good_fraction * bound), not where it stands when the bound trips."""

import numpy as np

from srnn_drake.core.timeline import JointFault
from srnn_drake.station.faults import JointFaults
from srnn_drake.station.station import StationConfig


def _run(step_station, hold: str):
    """A bare station; joint_2 limited to q0 +- 0.03 rad, then a step that needs more.
    Between the TrackingStop's 5 ms checks (midway, so each check has run), records
    (measured q, tracking error, last good q) until the stop latches; then
    the held reference (20 ms after the latch) and the measured q (250 ms after)."""
    run, simulator, plant = step_station(tracking=True, hold=hold)
    station = run.station
    stops = station.GetSubsystemByName("tracking_stop")
    root = simulator.get_mutable_context()
    q0 = plant.GetPositions(plant.GetMyContextFromRoot(root))
    JointFaults(station).Apply(root, {"joint_2": JointFault("joint_2", "limit", q0[1] - 0.03,
                                                           q0[1] + 0.03)})
    seen, k = [], 160
    while not stops.LatchTimes(stops.GetMyContextFromRoot(root)) and k < 500:
        k += 1
        simulator.AdvanceTo(0.005 * k + 0.0025)
        context = stops.GetMyContextFromRoot(root)
        seen.append((plant.GetPositions(plant.GetMyContextFromRoot(root)).copy(),
                     stops.GetOutputPort("tracking_error").Eval(context)[0], stops.LastGoodPosition(context)))
    latch = stops.LatchTimes(stops.GetMyContextFromRoot(root))[0]
    simulator.AdvanceTo(latch + 0.02)
    station_context = station.GetMyContextFromRoot(root)
    held = station.GetOutputPort("desired_state").Eval(station_context)[:7].copy()
    simulator.AdvanceTo(latch + 0.25)  # still the same stop (the segment has not ended)
    station_context = station.GetMyContextFromRoot(root)
    assert station.GetOutputPort("stop").Eval(station_context)[0] == 1.0
    assert station.GetOutputPort("tracking_stops").Eval(station_context)[0] == 1
    assert np.array_equal(station.GetOutputPort("desired_state").Eval(station_context)[:7], held)
    settled = plant.GetPositions(plant.GetMyContextFromRoot(root)).copy()
    return seen, held, settled, StationConfig().tracking_stop  # bound, good_fraction


def test_last_good_holds_the_pose_before_the_error_grew(step_station):
    seen, held, settled, tracking = _run(step_station, "last_good")
    good_bound = tracking.good_fraction * tracking.bound
    q_stop, error_stop, good = seen[-1]
    assert error_stop > tracking.bound
    assert np.array_equal(held, good)  # the tracker holds the TrackingStop's last good q
    # It was taken at the last check with error <= good_fraction * bound ...
    last = max(k for k, (_, e, _) in enumerate(seen) if e <= good_bound)
    assert np.array_equal(seen[last][2], good)
    assert all(e > good_bound for _, e, _ in seen[last + 1:])
    assert np.max(np.abs(seen[last][0] - good)) < 5e-3  # (q 2.5 ms after that check)
    # ... before the error grew: the arm had moved on when the bound tripped,
    assert np.max(np.abs(q_stop - held)) > 5e-3
    # and it goes back (closer to the held pose than to where the stop tripped).
    assert np.max(np.abs(settled - held)) < 0.5 * np.max(np.abs(q_stop - held))


def test_where_holds_the_measured_pose_at_the_stop(step_station):
    seen, held, _, tracking = _run(step_station, "where")
    q_stop, error_stop, good = seen[-1]
    assert good is None and error_stop > tracking.bound
    assert np.max(np.abs(held - q_stop)) < 5e-3  # within a check period of the latch
