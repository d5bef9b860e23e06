"""A shortened E4 run on Drake: the elbow limit of e4_limit from 4 s, 40 s of E1's loop.

Asserts what the mechanism must give (tracking stops after the fault only, counted apart
from contacts; no penetration, nothing non-finite; the arm held outside the region the fault
removed) and, as strict xfails, the issue's bars this run does not meet: the learned
inhibition inside the unreachable set (70 %) and the recovery (measured with today's E4
planning and learning, docs/faults.md "Fifth round": 0.58, 31.2 s and 5 dissonant segments;
with a tracking stop's lesson local 0.76, 34.4 s, 6; with E1's planning 0.47, 24.0 s, 11)."""

import numpy as np
import pytest

from srnn_drake.backends.drake import run_drake
from srnn_drake.core.grid import StateGrid
from srnn_drake.scenario import load_scenario
from srnn_drake.station.reachability import inhibited_inside
from srnn_drake.study.e4 import _map

FAULT = ("{events: [{time: 4.0, joint_fault: {joint: joint_4, kind: limit, lower: 0.0, "
         "upper: 1.92}}]}")


@pytest.fixture(scope="module")
def run():
    scenario = load_scenario(scenario_name="e4_limit", scenario_text=FAULT)
    scenario.simulation_duration = 40.0
    return run_drake(scenario)


def test_the_fault_shows_as_tracking_stops_counted_apart_from_contacts(run):
    summary = run.summary
    assert summary["fault_time_s"] == pytest.approx(4.0)
    assert summary["tracking_stops"] >= 1
    assert summary["tracking_stops_after_fault"] == summary["tracking_stops"]
    stopped = sum(1 for r in run.records if r.collided)
    assert summary["collisions"] + summary["tracking_stops"] == stopped
    assert summary["joint_faults"][0]["joint"] == "joint_4"
    assert summary["max_penetration_mm"] < 3.0
    for record in run.records:
        assert np.isfinite(record.executed).all() and np.isfinite(record.plan).all()


def _inside_share(result) -> float:
    """The share of the segments after the fault that start in the unreachable set."""
    fault_map = _map("joint_4", "limit", 0.0, 1.92, None)
    starts = np.array([r.executed[0] for r in result.records if r.start_time >= 4.0])
    assert len(starts) > 40
    return float((~fault_map.reachable_at(starts)).mean())


def test_after_the_fault_the_arm_is_held_outside_the_region_it_lost(run):
    """The last-good hold (the default) starts the segments after the fault outside the
    region the limit removed far more often than holding where the arm is."""
    scenario = load_scenario(scenario_name="e4_limit", scenario_text=FAULT)
    scenario.simulation_duration = 40.0
    scenario.station.tracking_stop.hold = "where"
    where = _inside_share(run_drake(scenario))
    assert _inside_share(run) < 0.5 * where


@pytest.mark.xfail(strict=True, reason="issue 24 bar not met: a tracking stop teaches the "
                   "whole rest of its plan, part of which lies outside the unreachable set "
                   "(measured 0.58 here; docs/faults.md, fifth round)")
def test_the_inhibition_learned_after_the_fault_lies_in_the_unreachable_set(run):
    maps = run.extra_logs["phase_weight_change"]  # before the fault, then the final map
    change = maps[-1] - maps[0]
    positions = StateGrid(run.scenario.network.grid_size).positions
    fault_map = _map("joint_4", "limit", 0.0, 1.92, None)
    share = inhibited_inside(change, positions, ~fault_map.reachable_at(positions))
    assert share["inhibited_neurons"] >= 3
    assert share["inhibited_inside_share"] >= 0.7


@pytest.mark.xfail(strict=True, reason="issue 24 bars not met: dissonant segments come in "
                   "bursts after the fault and now and then later (docs/faults.md)")
def test_recovery_meets_the_issue_bars(run):
    assert run.summary["fault_recovery_s"] <= 10.0
    assert run.summary["dissonant_segments_after_fault"] <= 5
