"""The workspace plane: normalized units [-1, 1]^2 <-> metres in the world.

Everything the network, the task and the learner see is in normalized units;
only the Drake station works in metres.  This small object is the one place
where the two meet, so the mapping is never re-derived elsewhere.
"""

from dataclasses import dataclass, field

import numpy as np

from srnn_drake.core.errors import ConfigError


@dataclass
class Workspace:
    """A square in a plane of the world frame, addressed in normalized units.

    A normalized point (u, v) in [-1, 1]^2 maps to
    ``center + half_size * (u * x_axis + v * y_axis)`` (world frame, metres).
    The default is the vertical 60 x 60 cm square at x = 0.55 m, z in
    [0.25, 0.85], in front of the robot: a horizontal 60 x 60 cm square is not
    reachable by the LWR with a fixed tool orientation (docs/station.md).

    The tool points along ``normal = x_axis x y_axis`` (+x by default, away
    from the robot), and its tip moves in the plane.  A plain mutable dataclass
    with list fields, so it can be a field of a YAML scenario read by
    ``pydrake.common.yaml.yaml_load_typed``.
    """

    # Centre of the square in the world frame (m).
    center: list[float] = field(default_factory=lambda: [0.55, 0.0, 0.55])
    # World direction of normalized +x (unit vector; default world +y).
    x_axis: list[float] = field(default_factory=lambda: [0.0, 1.0, 0.0])
    # World direction of normalized +y (unit vector; default world +z, up).
    y_axis: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    # Metres per normalized unit: half the side of the square (0.30 -> 60 cm).
    half_size: float = 0.30
    # Depth of a 3-D workspace box along the normal, normalized units, centred on
    # the plane: z in [-depth / 2, depth / 2]. 0 (the default): the plane alone,
    # a 2-D workspace. The packaged 3-D scenarios use 1.0 at half_size 0.20 (20 cm,
    # the 15 x 15 x 8 grid the arm reaches, docs/threed_reachability.md); both
    # backends (docs/threed.md).
    depth: float = 0.0

    def validate(self) -> None:
        """Raises ConfigError unless the axes are orthonormal and sizes valid."""
        for name in ("center", "x_axis", "y_axis"):
            value = getattr(self, name)
            if len(value) != 3 or not np.all(np.isfinite(value)):
                raise ConfigError(f"workspace.{name} must be 3 finite numbers, got {value}")
        ex, ey = np.asarray(self.x_axis, float), np.asarray(self.y_axis, float)
        if abs(np.linalg.norm(ex) - 1) > 1e-6 or abs(np.linalg.norm(ey) - 1) > 1e-6:
            raise ConfigError("workspace.x_axis and workspace.y_axis must be unit vectors")
        if abs(ex @ ey) > 1e-6:
            raise ConfigError("workspace.x_axis and workspace.y_axis must be orthogonal")
        if not self.half_size > 0:
            raise ConfigError(f"workspace.half_size must be > 0, got {self.half_size}")
        if not 0 <= self.depth <= 2.0:
            raise ConfigError(f"workspace.depth must be in [0, 2] normalized units "
                              f"(0: the plane), got {self.depth}")

    @property
    def normal(self) -> np.ndarray:
        """Unit normal of the plane, x_axis x y_axis: the tool direction."""
        return np.cross(np.asarray(self.x_axis, float), np.asarray(self.y_axis, float))

    def basis3(self) -> np.ndarray:
        """(3, 3) matrix whose columns are x_axis, y_axis and the normal (world frame)."""
        return np.array([self.x_axis, self.y_axis, self.normal], dtype=float).T

    def basis(self) -> np.ndarray:
        """(3, 2) matrix whose columns are x_axis and y_axis (world frame)."""
        # np.array of the two lists, transposed: cheaper than column_stack,
        # and this runs in the tool-position output.
        return np.array([self.x_axis, self.y_axis], dtype=float).T

    def to_world(self, points: np.ndarray) -> np.ndarray:
        """Normalized points (..., 2) in the plane or (..., 3) in the box -> world (..., 3), m.

        A third coordinate w is the offset along the normal: ``center + half_size * (u x_axis
        + v y_axis + w normal)``.
        """
        points = np.asarray(points, dtype=float)
        if points.shape[-1] == 3:
            return (np.asarray(self.center, float)
                    + self.half_size * points @ self.basis3().T)
        return (np.asarray(self.center, float)
                + self.half_size * points @ self.basis().T)

    def to_normalized(self, points_W: np.ndarray, dim: int = 2) -> np.ndarray:
        """World points (..., 3) -> normalized (..., dim): projected onto the plane (dim 2),
        or with the offset along the normal as the third coordinate (dim 3, the box)."""
        points_W = np.asarray(points_W, dtype=float)
        basis = self.basis3() if dim == 3 else self.basis()
        return (points_W - np.asarray(self.center, float)) @ basis / self.half_size

    def offset_from_plane(self, points_W: np.ndarray) -> np.ndarray:
        """Signed distance (m) of world points (..., 3) along the normal."""
        points_W = np.asarray(points_W, dtype=float)
        return (points_W - np.asarray(self.center, float)) @ self.normal

    def to_metres(self, length: float | np.ndarray) -> float | np.ndarray:
        """A length in normalized units -> metres."""
        return length * self.half_size

    def to_units(self, length: float | np.ndarray) -> float | np.ndarray:
        """A length in metres -> normalized units."""
        return length / self.half_size

    def tool_rotation(self) -> np.ndarray:
        """(3, 3) rotation R_WT of the tool frame held in the plane.

        The tool z axis is the plane normal; its x axis is -y_axis.  For the
        default plane this is a +90 deg rotation about world y, the
        orientation the arm reaches with q1 = q3 = q5 = q7 = 0.
        """
        ex, ey = np.asarray(self.x_axis, float), np.asarray(self.y_axis, float)
        return np.column_stack([-ey, ex, self.normal])

    def grid(self, n: int) -> np.ndarray:
        """An n x n grid over the square, normalized units, shape (n * n, 2)."""
        s = np.linspace(-1.0, 1.0, n)
        u, v = np.meshgrid(s, s, indexing="ij")
        return np.column_stack([u.ravel(), v.ravel()])

    def square_corners_world(self) -> np.ndarray:
        """The square's boundary as a closed loop of 5 world points (5, 3)."""
        c = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float)
        return self.to_world(c)
