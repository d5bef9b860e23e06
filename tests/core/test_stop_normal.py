"""planner.stop_normal: after a stop in 3-D the plan is also held back from the direction
into the learned inhibition around the contact, not only from the stopped step's."""

from dataclasses import replace

import numpy as np
import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.srnn import Srnn, inhibition_direction

CENTRE, RADIUS = np.array([0.1, 0.0, 0.0]), 0.35
NET = NetworkParams(grid_size=9)
VIA = [[0.75, 0.0, 0.0], [-0.75, 0.0, 0.0]]


def ball_change(grid: StateGrid, depth: float = -8.0) -> np.ndarray:
    """A learned change of ``depth`` nats on the neurons inside the ball, 0 elsewhere."""
    inside = np.linalg.norm(grid.positions - CENTRE, axis=1) < RADIUS
    return np.where(inside, depth, 0.0)


def unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


@pytest.mark.parametrize("normal", [[-1, 0, 0], [0, 1, 0], [-1, -1, 1], [0, 0, -1]])
def test_the_direction_into_the_learned_inhibition_is_the_inward_normal(normal):
    grid = StateGrid(15, 8)
    n = unit(normal)
    point = CENTRE + (RADIUS + 0.05) * n
    inward = inhibition_direction(ball_change(grid), grid.positions, point,
                                  1.5 * grid.spacing, 3.0)
    assert inward @ -n > 0.9
    assert inhibition_direction(np.zeros(grid.size), grid.positions, point,
                                1.5 * grid.spacing, 3.0) is None


@pytest.fixture(scope="module")
def inhibited():
    """A 9 x 9 x 4 network (one rules calibration for the module) whose every transition
    into the ball is learned against by 10 nats, and those weights."""
    # Horizon and temperature given: only the speed and step cap are calibrated.
    planner = PlannerParams(samples=40, horizon=40, temperature=0.01)
    srnn = Srnn(NET, planner, LearnerParams(), VIA, np.random.default_rng(0),
                depth=0.75)
    weights = srnn.initial_weights()
    weights[:, ball_change(srnn.grid) < 0] -= 10.0
    return srnn, weights


def with_mode(srnn: Srnn, mode: str) -> Srnn:
    """``srnn`` with another ``planner.stop_normal`` (the rules do not depend on it)."""
    srnn.planner = replace(srnn.planner, stop_normal=mode)
    return srnn


def grazing_stop(normal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contact point on the ball (tool radius 0.05), its outward normal and a stopped step
    that grazes it (mostly along the surface, a fifth inward)."""
    n = unit(normal)
    tangent = unit(np.cross(n, [0.0, 0.0, 1.0]) if abs(n[2]) < 0.9 else np.cross(n, [1, 0, 0]))
    return CENTRE + (RADIUS + 0.05) * n, n, 0.02 * unit(tangent - 0.2 * n)


def test_auto_adds_the_learned_direction_in_3d_only_and_only_when_it_agrees(inhibited):
    point, n, step = grazing_stop([-1.0, 0.3, 0.2])
    srnn, weights = with_mode(inhibited[0], "auto"), inhibited[1]
    both = srnn.stop_directions(weights, point, step)
    assert both.shape == (2, 3) and np.array_equal(both[0], step)
    assert unit(both[1]) @ -n > 0.9  # the grazing step alone: 0.2
    # A stopped step heading out of the inhibition: the estimate keeps only its part
    # across the step (the stop says the inward normal has a part along the step).
    away = 0.02 * n
    out = srnn.stop_directions(weights, point, away)
    assert out.shape == (2, 3) and abs(float(out[1] @ away)) < 1e-12
    # Nothing learned around the contact: the step alone.
    assert srnn.stop_directions(srnn.initial_weights(), point, step) is step
    # "step": the stopped step alone, as in 2-D.
    assert with_mode(srnn, "step").stop_directions(weights, point, step) is step
    # The plane: "auto" is the stopped step (every 2-D run as before).
    plane = Srnn(NetworkParams(), PlannerParams(), LearnerParams(), [[0.6, 0.0], [-0.6, 0.0]],
                 np.random.default_rng(0))
    step2 = np.array([0.02, 0.0])
    assert plane.stop_directions(plane.initial_weights(), np.zeros(2), step2) is step2


def test_the_plan_after_a_grazing_stop_does_not_head_into_the_ball(inhibited):
    """From a contact with the via point beyond the ball: held back along the grazing
    stopped step alone, every plan enters the ball grown by the tool radius (the
    point tool would stop again); held back along the learned direction too, no plan's
    row comes closer to the ball than the contact itself."""
    point, n, step = grazing_stop([-1.0, 0.3, 0.2])
    depth = {}
    for mode in ("step", "learned"):
        srnn, weights = with_mode(inhibited[0], mode), inhibited[1]
        plans = [srnn.plan(weights, point, 0, np.random.default_rng(seed), stopped=step)[0]
                 for seed in range(4)]
        # How far each plan gets inside the grown ball (> 0: inside).
        depth[mode] = [float((RADIUS + 0.05 - np.linalg.norm(p.positions - CENTRE, axis=1)).max())
                       for p in plans]
    assert min(depth["step"]) > 0.005
    assert max(depth["learned"]) <= 1e-9


def test_an_unknown_stop_normal_is_rejected_naming_the_field():
    with pytest.raises(ConfigError, match="planner.stop_normal"):
        PlannerParams(stop_normal="sensor").validate()
