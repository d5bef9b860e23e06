"""The workspace mapping: normalized units <-> metres on the plane."""

import subprocess
import sys

import numpy as np
import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.workspace import Workspace


def test_default_is_the_vertical_square_in_front_of_the_robot():
    ws = Workspace()
    corners = ws.to_world(np.array([[-1, -1], [1, 1]]))
    np.testing.assert_allclose(corners[:, 0], 0.55)  # plane x = 0.55 m
    np.testing.assert_allclose(corners[:, 1], [-0.30, 0.30])  # 60 cm wide
    np.testing.assert_allclose(corners[:, 2], [0.25, 0.85])  # z in [0.25, 0.85]
    np.testing.assert_allclose(ws.normal, [1.0, 0.0, 0.0])  # tool points +x


def test_round_trip_and_projection():
    ws = Workspace()
    rng = np.random.default_rng(0)
    p = rng.uniform(-1, 1, size=(50, 2))
    np.testing.assert_allclose(ws.to_normalized(ws.to_world(p)), p, atol=1e-12)
    # Points off the plane project onto it; the offset is along the normal.
    off = ws.to_world(p) + 0.02 * ws.normal
    np.testing.assert_allclose(ws.to_normalized(off), p, atol=1e-12)
    np.testing.assert_allclose(ws.offset_from_plane(off), 0.02)
    assert ws.to_metres(1.0) == pytest.approx(0.30)
    assert ws.to_units(0.30) == pytest.approx(1.0)


def test_box_points_carry_the_depth_along_the_normal():
    ws = Workspace(center=[0.65, 0.0, 0.45], half_size=0.20, depth=1.0)
    rng = np.random.default_rng(1)
    p = rng.uniform(-1, 1, size=(50, 3)) * [1.0, 1.0, 0.5]
    world = ws.to_world(p)
    np.testing.assert_allclose(ws.to_normalized(world, dim=3), p, atol=1e-12)
    np.testing.assert_allclose(ws.to_normalized(world), p[:, :2], atol=1e-12)
    np.testing.assert_allclose(ws.offset_from_plane(world), 0.20 * p[:, 2], atol=1e-12)
    # The box's far face, w = +0.5, lies 10 cm beyond the plane away from the robot (+x).
    np.testing.assert_allclose(ws.to_world([0.0, 0.0, 0.5]), [0.75, 0.0, 0.45])


def test_tool_rotation_is_a_rotation_with_z_along_the_normal():
    ws = Workspace(center=[0.5, 0.1, 0.4], x_axis=[0.0, 0.0, 1.0],
                   y_axis=[-1.0, 0.0, 0.0], half_size=0.2)
    ws.validate()
    R = ws.tool_rotation()
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0)
    np.testing.assert_allclose(R[:, 2], ws.normal)


def test_grid_and_corners():
    ws = Workspace()
    g = ws.grid(21)
    assert g.shape == (441, 2)
    assert g.min() == -1.0 and g.max() == 1.0
    loop = ws.square_corners_world()
    np.testing.assert_allclose(loop[0], loop[-1])


@pytest.mark.parametrize("changes", [
    {"x_axis": [0.0, 2.0, 0.0]},
    {"y_axis": [0.0, 1.0, 0.0]},  # parallel to x_axis
    {"half_size": 0.0},
    {"center": [0.5, 0.0]},
])
def test_validate_rejects_bad_planes(changes):
    ws = Workspace(**changes)
    with pytest.raises(ConfigError):
        ws.validate()


def test_fields_are_lists_for_yaml():
    ws = Workspace()
    assert all(isinstance(getattr(ws, f), list) for f in ("center", "x_axis", "y_axis"))


def test_workspace_module_imports_no_pydrake():
    code = ("import sys, srnn_drake.core.workspace; "
            "sys.exit(1 if any(m.startswith('pydrake') for m in sys.modules) else 0)")
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0
