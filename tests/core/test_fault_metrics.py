"""The joint-fault metrics of summary.json (core/metrics.fault_metrics)."""

import numpy as np
import pytest

from srnn_drake.core.metrics import SegmentRecord, fault_metrics
from srnn_drake.core.timeline import Event, JointFault, Timeline

SQUARE = [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]
LIMITS = {"joint_4": (-2.0, 2.0)}


def _records(dissonant: set[int], reached: dict[int, list[int]], n: int = 50):
    rows = []
    for k in range(n):
        alpha = np.zeros(16)
        if k in dissonant:
            alpha[3] = 0.1
        rows.append(SegmentRecord(index=k, start_time=0.8 * k, plan=np.zeros((17, 2)),
                                  executed=np.zeros((17, 2)), alpha=alpha, active_via=0,
                                  reached_rows=reached.get(k, [])))
    return rows


def _timeline(*events):
    return Timeline.from_events([], SQUARE, list(events), 0.8, 40.0, 0.03, joint_limits=LIMITS)


def test_recovery_counts_dissonant_segments_from_the_fault_to_the_repair():
    tl = _timeline(Event(time=8.0, joint_fault=JointFault("joint_4", "lock")),
                   Event(time=24.0, joint_fault=JointFault("joint_4", "repaired")))
    # Segment 5 (4.0 s) is before the fault, 30 (24.0 s) after the repair.
    records = _records({5, 10, 12, 20, 30}, {11: [4], 25: [2, 8], 31: [1]})
    out = fault_metrics(records, tl, 0.8, 0.05, tracking_segments=[12, 30])
    assert out["fault_time_s"] == pytest.approx(8.0)
    assert out["repair_time_s"] == pytest.approx(24.0)
    assert out["dissonant_segments_after_fault"] == 3
    assert out["fault_recovery_s"] == pytest.approx(20 * 0.8 + 0.8 - 8.0)
    assert out["tracking_stops"] == 2 and out["tracking_stops_after_fault"] == 1
    # 3 via points in [8, 24) s: 3 / (16 s / 60).
    assert out["throughput_before_repair_per_min"] == pytest.approx(3 / (16 / 60))


def test_no_fault_only_counts_tracking_stops_and_no_dissonance_is_zero_recovery():
    assert fault_metrics(_records(set(), {}), _timeline(), 0.8, 0.05) == {"tracking_stops": 0}
    tl = _timeline(Event(time=8.0, joint_fault=JointFault("joint_4", "lock")))
    out = fault_metrics(_records({2}, {}), tl, 0.8, 0.05)
    assert out["fault_recovery_s"] == 0.0 and out["dissonant_segments_after_fault"] == 0
    assert out["repair_time_s"] is None
