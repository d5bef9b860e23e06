"""The safety stop under stress (issue 8): straight runs into random obstacles.

Fifty seeded placements (centre, radius, approach direction, run-up) per
speed; a straight-line plan drives the tool through the obstacle and the
stop must latch with at most 3 mm penetration, the penetration being the
deepest SceneGraph signed distance (robot vs obstacle) over every plant step
(station.plant.time_step, 5 ms by default).

Speeds: 0.25 m/s (issue 4), the fastest mental plans (99.9th percentile of
the per-step length of sampled SRNN plans, see PLAN_STEP_P999_* in
srnn_drake.bench.station; 0.0719 units / 50 ms = 0.43 m/s), and one grid
spacing per step (0.86 m/s, how far a single decoded chain can move; the
averaged plan almost never does).  Run with ``-s`` for the table.
"""

import numpy as np
import pytest

from srnn_drake.bench.station import (PLAN_STEP_P999_TRAINED, PLAN_STEP_P999_UNTRAINED,
                                      STEP, format_stress_table, measure_stop_stress)
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.workspace import Workspace
from srnn_drake.scenario import load_scenario
from srnn_drake.station.config import StationConfig

HALF_SIZE = Workspace().half_size
TIME_STEP = StationConfig().plant.time_step
PLACEMENTS = 50
MAX_PENETRATION_MM = 3.0
SPEEDS = {
    "issue 4": 0.25,
    "plan p99.9": PLAN_STEP_P999_TRAINED * HALF_SIZE / STEP,
    "grid spacing / step": StateGrid(15).spacing * HALF_SIZE / STEP,
}


@pytest.fixture(scope="module")
def stress():
    result = measure_stop_stress(PLACEMENTS, tuple(SPEEDS.values()), seed=0)
    print()
    print(format_stress_table(result))
    return result


def test_untrained_plans_are_no_faster_than_the_tested_speed():
    """Re-measures the plan speed the test relies on (1000 plans, ~16 000 steps)."""
    scenario = load_scenario(scenario_name="e1")
    rng = np.random.default_rng(1)
    srnn = Srnn(scenario.network, scenario.planner, scenario.learner,
                scenario.via_points, rng)
    weights = srnn.initial_weights()
    steps = []
    for _ in range(1000):
        plan, _, _ = srnn.plan(weights, rng.uniform(-0.9, 0.9, 2),
                               int(rng.integers(len(srnn.via_points))), rng)
        steps.append(np.linalg.norm(np.diff(plan.positions, axis=0), axis=1))
    p999 = np.percentile(np.concatenate(steps), 99.9)
    print(f"\nuntrained plan step p99.9 {p999:.4f} units "
          f"({p999 * HALF_SIZE / STEP:.3f} m/s)")
    assert scenario.planner.step_duration == STEP
    assert p999 <= 1.25 * PLAN_STEP_P999_UNTRAINED
    assert PLAN_STEP_P999_UNTRAINED <= PLAN_STEP_P999_TRAINED


@pytest.mark.parametrize("speed", list(SPEEDS.values()), ids=list(SPEEDS))
def test_stop_latches_and_penetration_is_small(stress, speed):
    rows = stress["speeds"][f"{speed:g}"]["rows"]
    assert len(rows) == PLACEMENTS
    for row in rows:
        assert row["stopped"], row
        # Checked at every plant step (the state changes only there).
        assert row["checks"] >= 0.95 * row["end_time"] / TIME_STEP, row
        # The deepest point came well before the end: the tool had come to rest.
        assert row["min_time"] < row["end_time"] - 0.05, row
        # The tool reached (close to) the commanded speed before the stop.
        assert row["tool_speed_m_s"] > 0.8 * speed, row
    worst = max(row["penetration_mm"] for row in rows)
    assert worst <= MAX_PENETRATION_MM, f"{worst:.3f} mm at {speed:.3f} m/s"
