"""Every 2-D default run stays bit-identical through the N-dimensional change (issue 25).

The digests were computed on main before the change (commit e315370) from
short kinematic runs: each segment's plan, executed path, dissonance, stop
and reached rows, and the final weights. A change that moves any float of a
2-D run changes its digest.
"""

import hashlib

import numpy as np
import pytest

from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.core.weights import BandedWeights
from srnn_drake.scenario import load_scenario

# name: (scenario, overrides, duration s, digest on main e315370)
CASES = {
    "e1_lookahead": ("e1", "{}", 40.0, "26471e6429aa1120ee0334a0934214bc"),
    "e1_forward": ("e1", "{planner: {method: forward}}", 40.0,
                   "2febfefdd1769e15b4116b512ed964ab"),
    "e1_banded20": ("e1", "{network: {grid_size: 20}}", 24.0,
                    "059e551c672252aaf81762f522ae776e"),
    "e1_astar": ("e1", "{method: astar}", 40.0, "b7a5d9f7f04b6dd1178d4ce852dd141e"),
    "e2_lookahead": ("e2", "{}", 24.0, "7944f5445f80b87eee9f327b73e6f0dd"),
}


def digest(result) -> str:
    """sha256 (first 32 hex digits) of every record's arrays and events and the weights."""
    h = hashlib.sha256()
    for r in result.records:
        for a in (r.plan, r.executed, r.alpha):
            h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        h.update(repr((r.stop_step, r.stop_time, r.collided_obstacle, r.reached_rows,
                       r.skipped_rows)).encode())
    w = result.weights
    if w is not None:
        if isinstance(w, BandedWeights):
            w = w.dense()
        h.update(np.ascontiguousarray(w).tobytes())
    return h.hexdigest()[:32]


@pytest.mark.parametrize("name", list(CASES))
def test_two_d_run_is_bit_identical_to_main(name):
    scenario_name, text, duration, expected = CASES[name]
    scenario = load_scenario(scenario_name=scenario_name, scenario_text=text)
    scenario.simulation_duration = duration
    result = run_kinematic(scenario)
    if name == "e1_lookahead":
        assert result.summary["collisions"] >= 1  # the run learns something
    assert digest(result) == expected
