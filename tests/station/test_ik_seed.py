"""tracker.ik_seed = measured: each plan's IK starts from the measured joints instead of
the tracker's reference; the tool follows the same path (the solutions differ only in the
arm's null space), and a bad value is a one-line ConfigError."""

import dataclasses as dc

import numpy as np
import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.station.station import StationConfig


def _follow(step_station, ik_seed: str):
    """(joint references, tool positions) every 0.1 s through the bare station's step."""
    run, simulator, _ = step_station(ik_seed=ik_seed)
    station, root = run.station, simulator.get_mutable_context()
    q, tool = [], []
    for k in range(1, 27):
        simulator.AdvanceTo(0.8 + 0.1 * k)
        context = station.GetMyContextFromRoot(root)
        q.append(station.GetOutputPort("desired_state").Eval(context)[:7].copy())
        tool.append(station.GetOutputPort("tool_position_W").Eval(context).copy())
    return np.array(q), np.array(tool)


def test_measured_seed_moves_the_tool_as_the_reference_seed_does(step_station):
    q_ref, tool_ref = _follow(step_station, "reference")
    q_meas, tool_meas = _follow(step_station, "measured")
    assert np.max(np.linalg.norm(tool_meas - tool_ref, axis=1)) < 1e-3  # m
    assert np.max(np.abs(q_meas - q_ref)) > 0.0  # the seed is used


def test_ik_seed_is_validated():
    config = StationConfig()
    bad = dc.replace(config, tracker=dc.replace(config.tracker, ik_seed="guess"))
    with pytest.raises(ConfigError, match="tracker.ik_seed must be 'reference' or 'measured'"):
        bad.validate()
