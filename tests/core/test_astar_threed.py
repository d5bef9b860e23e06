"""The A* baseline in a 3-D box (issue 25): 26-connected, contacts block balls."""

import numpy as np

from srnn_drake.core.astar import AstarParams, OccupancyGrid


def grid3d():
    return OccupancyGrid(AstarParams(cell_size=0.1), 0.033, workspace_depth=1.0)


def test_the_3d_grid_covers_the_box_with_cubic_cells():
    grid = grid3d()
    assert grid.layers == 10 and grid.centers.shape == (20 * 20 * 10, 3)
    corner = np.array([-0.99, -0.99, -0.49])
    assert grid.cell_of(corner) == 0
    assert np.all(np.abs(grid.centers[grid.cells_of(grid.centers)] - grid.centers) < 1e-12)


def test_a_free_path_is_straight_and_a_marked_contact_is_passed_around():
    grid = grid3d()
    start, goal = np.array([-0.6, 0.0, 0.0]), np.array([0.6, 0.0, 0.0])
    free = grid.plan_path(start, goal)
    assert not free.blocked and len(free.points) == 2  # smoothed to one line
    grid.mark_contact(np.array([-0.05, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    grid.mark_contact(np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    around = grid.plan_path(start, goal)
    assert not around.blocked
    # No sample of the path crosses a blocked cell.
    samples = np.concatenate([a + np.linspace(0, 1, 50)[:, None] * (b - a)
                              for a, b in zip(around.points[:-1], around.points[1:])])
    assert not grid.blocked[grid.cells_of(samples)].any()
    # It leaves the straight line: sideways or in depth.
    assert np.abs(samples[:, 1:]).max() > 0.1


def test_a_3d_plan_walks_at_the_baseline_speed():
    grid = grid3d()
    plan, _ = grid.plan(np.array([-0.6, 0.0, -0.3]), np.array([0.6, 0.0, 0.3]), 16, 0.05)
    steps = np.linalg.norm(np.diff(plan.positions, axis=0), axis=1)
    assert plan.positions.shape == (17, 3) and np.allclose(steps, AstarParams().speed)
