"""Spheres and boxes (issue 25): surface distance, containment, first entry."""

import numpy as np
import pytest

from srnn_drake.core.geometry import (Obstacle, box_entry, inside_any, obstacle_entry,
                                      surface_distance)


def test_a_circle_stays_a_circle_and_a_sphere_is_its_3d_counterpart():
    circle = Obstacle(center=[0.6, 0.0], radius=0.2)
    assert not circle.is_box and circle.bounding_radius() == 0.2
    sphere = Obstacle(center=[0.6, 0.0, 0.3], radius=0.2)
    points = np.array([[0.6, 0.0, 0.3], [0.6, 0.0, 0.55], [0.85, 0.0, 0.3]])
    assert np.allclose(surface_distance(points, sphere), [-0.2, 0.05, 0.05])
    assert inside_any(points, [sphere]).tolist() == [True, False, False]
    assert inside_any(points, [sphere], inflate=0.06).tolist() == [True, True, True]


def test_the_box_distance_is_exact_outside_inside_and_at_edges():
    box = Obstacle(center=[0.0, 0.0, 0.0], size=[0.4, 0.2, 0.2])
    points = np.array([[0.0, 0.0, 0.0],    # centre: -(smallest half-extent)
                       [0.3, 0.0, 0.0],    # beyond a face
                       [0.3, 0.2, 0.0],    # beyond an edge
                       [0.3, 0.2, 0.2]])   # beyond a corner
    expected = [-0.1, 0.1, np.hypot(0.1, 0.1), np.sqrt(3) * 0.1]
    assert np.allclose(surface_distance(points, box), expected)
    assert box.bounding_radius() == pytest.approx(0.5 * np.sqrt(0.24))


@pytest.mark.parametrize("obstacle", [
    Obstacle(center=[0.1, 0.05, -0.02], radius=0.15),
    Obstacle(center=[0.1, 0.05, -0.02], size=[0.2, 0.3, 0.1]),
    Obstacle(center=[0.1, 0.05], size=[0.2, 0.3]),
])
def test_first_entry_matches_a_fine_scan_of_the_segment(obstacle):
    dim = len(obstacle.center)
    rng = np.random.default_rng(0)
    s = np.linspace(0.0, 1.0, 20001)
    checked = 0
    for _ in range(20):  # segments aimed near the obstacle: most enter it
        a = rng.uniform(-0.6, 0.6, dim)
        b = 2 * np.asarray(obstacle.center) - a + rng.normal(0.0, 0.15, dim)
        if surface_distance(a, obstacle) <= 0.02:
            continue
        entry = obstacle_entry(a, b, obstacle, 0.02)
        inside = surface_distance(a + s[:, None] * (b - a), obstacle) < 0.02
        if not inside.any():
            assert entry is None
            continue
        checked += 1
        assert entry == pytest.approx(s[np.argmax(inside)], abs=1e-4)
    assert checked >= 5


def test_box_entry_from_the_surface_moving_away_is_free():
    box = Obstacle(center=[0.0, 0.0, 0.0], size=[0.2, 0.2, 0.2])
    a = np.array([0.12, 0.0, 0.0])  # 0.02 from the face: on the grown surface
    assert box_entry(a, np.array([0.3, 0.0, 0.0]), box, 0.02) is None
    assert box_entry(a, np.array([0.0, 0.0, 0.0]), box, 0.02) == 0.0
