"""The A* baseline on tiny grids: paths around blocked cells, contacts, the unreachable case."""

import numpy as np
import pytest

from srnn_drake.core.astar import AstarParams, OccupancyGrid, walk
from srnn_drake.core.errors import ConfigError


def tiny(cell_size: float = 0.5, **kwargs) -> OccupancyGrid:
    """A 4 x 4 grid (cells 0.5 wide, centres at +-0.25, +-0.75)."""
    return OccupancyGrid(AstarParams(cell_size=cell_size, **kwargs), tool_radius=0.0)


def test_straight_path_in_free_space_walks_at_the_speed():
    grid = tiny(smoothing=True, speed=0.1)
    plan, path = grid.plan([-0.75, -0.75], [0.75, -0.75], steps=20, step_duration=0.05)
    assert not path.blocked
    np.testing.assert_allclose(path.points, [[-0.75, -0.75], [0.75, -0.75]])
    steps = np.linalg.norm(np.diff(plan.positions, axis=0), axis=1)
    np.testing.assert_allclose(steps[:15], 0.1)       # 1.5 units at 0.1 per step
    np.testing.assert_allclose(steps[15:], 0.0, atol=1e-12)  # then holds at the goal
    np.testing.assert_allclose(plan.positions[0], [-0.75, -0.75])
    np.testing.assert_allclose(plan.positions[-1], [0.75, -0.75])
    assert plan.steps == 20 and plan.step_duration == 0.05


def test_path_goes_around_a_blocked_cell():
    grid = tiny(smoothing=False)
    blocked = grid.cell_of([-0.25, -0.75])  # between start and goal on the bottom row
    grid.depth[blocked] = 1.0
    path = grid.plan_path([-0.75, -0.75], [0.25, -0.75])
    assert blocked not in path.cells and not path.blocked
    assert path.cells[0] == grid.cell_of([-0.75, -0.75])
    assert path.cells[-1] == grid.cell_of([0.25, -0.75])
    # No corner cutting past the blocked cell: the detour is 4 moves, not 2 diagonals.
    assert len(path.cells) == 5
    # Every planned point stays out of the blocked cell, smoothed or not.
    for smoothing in (False, True):
        grid.params.smoothing = smoothing
        plan, _ = grid.plan([-0.75, -0.75], [0.25, -0.75], steps=40, step_duration=0.05)
        assert blocked not in {grid.cell_of(p) for p in plan.positions}


def test_contact_blocks_the_cells_beyond_the_touched_point():
    grid = OccupancyGrid(AstarParams(cell_size=0.1, block_radius=0.1), tool_radius=0.05)
    touched = grid.mark_contact([0.0, -0.05], direction=[0.0, 2.0])
    np.testing.assert_allclose(touched, [0.0, 0.0])  # tool radius along the motion
    # Disc centre q = (0, 0.1), reach = block + tool + cell = 0.25.
    distance = np.linalg.norm(grid.centers - [0.0, 0.1], axis=1)
    np.testing.assert_array_equal(grid.blocked, distance <= 0.25)
    assert grid.blocked[grid.cell_of([0.0, -0.05])]   # the tool's own cell (clearance)
    assert not grid.blocked[grid.cell_of([0.0, -0.3])]  # where it came from stays free
    assert grid.depth[grid.cell_of([0.0, 0.1])] > grid.depth[grid.cell_of([0.0, -0.05])]
    np.testing.assert_allclose(grid.arrays()["contacts"], [[0.0, 0.0]])


def test_contact_without_direction_blocks_around_the_tool():
    grid = OccupancyGrid(AstarParams(cell_size=0.1, block_radius=0.1), tool_radius=0.05)
    grid.mark_contact([0.5, 0.5], direction=[0.0, 0.0])
    distance = np.linalg.norm(grid.centers - [0.5, 0.5], axis=1)
    np.testing.assert_array_equal(grid.blocked, distance <= 0.25)


def test_after_a_contact_the_plan_backs_off_and_goes_around():
    # The tool hit something moving right, on the way from (-0.8, 0) to (0.8, 0).
    grid = OccupancyGrid(AstarParams(cell_size=0.05, block_radius=0.2), tool_radius=0.03)
    grid.mark_contact([0.0, 0.0], direction=[1.0, 0.0])
    plan, path = grid.plan([0.0, 0.0], [0.8, 0.0], steps=200, step_duration=0.05)
    assert not path.blocked
    assert plan.positions[1, 0] < 0.0  # first step: away from the obstacle
    # It leaves the blocked disc within a few steps, never re-enters it, and arrives.
    inside = grid.blocked[grid.cells_of(plan.positions)]
    first_free = int(np.argmin(inside))
    assert 0 < first_free <= 3 and not inside[first_free:].any()
    np.testing.assert_allclose(plan.positions[-1], [0.8, 0.0])
    assert np.abs(plan.positions[:, 1]).max() > 0.2  # a real detour


def test_unreachable_goal_takes_the_least_blocked_path():
    grid = tiny(smoothing=False)
    goal = [0.75, 0.75]
    for p in ([0.25, 0.75], [0.25, 0.25], [0.75, 0.25]):  # wall around the goal corner
        grid.depth[grid.cell_of(p)] = 0.5
    path = grid.plan_path([-0.75, -0.75], goal)
    assert path.blocked  # reported
    assert path.cells[-1] == grid.cell_of(goal)
    crossed = [c for c in path.cells if grid.blocked[c]]
    assert len(crossed) == 1  # through the wall once, not along it


def test_walk_of_a_polyline_and_validation():
    rows = walk(np.array([[0.0, 0.0], [0.0, 0.0], [0.3, 0.0], [0.3, 0.4]]), 0.1, 8)
    np.testing.assert_allclose(rows[:, 0], [0, 0.1, 0.2, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3])
    np.testing.assert_allclose(rows[-1], [0.3, 0.4])
    for field, value in (("cell_size", 0.0), ("block_radius", -0.1), ("speed", 0.0)):
        with pytest.raises(ConfigError, match=f"astar.{field}"):
            AstarParams(**{field: value}).validate()
