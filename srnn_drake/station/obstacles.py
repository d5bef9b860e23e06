"""Obstacles that change while the station simulates.

Every obstacle index a run ever has (``Timeline.slots``) gets a shape fixed in
the world (collision geometry ``obstacle_i`` and its visual ``obstacle_i_visual``):
in the plane a cylinder crossing it (a circle) or a prism (a rectangle, ``size``)
on the world body, in a 3-D box a sphere or an axis-aligned box on a body welded
to the world (``station._ObstacleBody`` says why); an absent one is parked far
behind the board, where nothing can touch it. ``ObstacleSlots.apply`` moves,
resizes, parks and unparks them in a running simulation with ``SceneGraph.ChangeShape`` on the
simulation Context, so the safety stop's next check (made a full query, not a
skipped one) sees the change at once.
Call it between ``AdvanceTo`` calls (a timeline driver, a live user).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.geometry import (Box, CollisionFilterDeclaration, Cylinder, GeometryId,
                              GeometrySet, SceneGraph, Shape, Sphere)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, Diagram

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.station.config import StationConfig

#: How far (m) behind the board an absent obstacle is parked.
PARK_DISTANCE = 5.0
#: Radius and length (m) of a parked obstacle's cylinder: far below a pixel in any view.
PARKED_SIZE = 1e-5


def ObstacleGeometry(config: StationConfig,
                     obstacle: Obstacle | None) -> tuple[RigidTransform, Shape]:
    """Pose in the world and shape of an obstacle; parked when ``obstacle`` is None.

    In the plane (``workspace.depth`` 0) a circle is a cylinder whose axis is
    the plane normal; it runs from ``scene.obstacle_front`` in front of the
    plane into the board, so the tool stick hits its side (a rectangle, ``size``
    [sx, sy], is a prism over the same span). In a 3-D box a centre [x, y, z] is
    a sphere, and ``size`` [sx, sy, sz] a box with its edges along the
    workspace's x_axis, y_axis and normal, both at ``to_world(center)``.
    """
    ws, scene = config.workspace, config.scene
    three_d = ws.depth > 0
    coordinates = 3 if three_d else 2
    if obstacle is None:
        center = (np.asarray(ws.center) + ws.normal * (BoardOffset(config) + PARK_DISTANCE))
        if three_d:
            return RigidTransform(center), Sphere(PARKED_SIZE)
        return (RigidTransform(RotationMatrix(ws.tool_rotation()), center),
                Cylinder(PARKED_SIZE, PARKED_SIZE))
    if len(obstacle.center) != coordinates or not (obstacle.radius > 0 or obstacle.is_box):
        raise ConfigError(f"obstacle: need center [x, y{', z' * three_d}] and radius > 0 "
                          f"(or size), got {obstacle}")
    if three_d:
        center = ws.to_world(obstacle.center)
        if obstacle.is_box:
            edges = ws.to_metres(np.asarray(obstacle.size, dtype=float))
            return RigidTransform(RotationMatrix(ws.basis3()), center), Box(*edges)
        return RigidTransform(center), Sphere(ws.to_metres(obstacle.radius))
    length = scene.obstacle_front + scene.board_gap
    middle = ws.normal * (scene.board_gap - scene.obstacle_front) / 2
    center = ws.to_world(obstacle.center) + middle
    if obstacle.is_box:
        sx, sy = ws.to_metres(np.asarray(obstacle.size, dtype=float))
        return RigidTransform(RotationMatrix(ws.basis3()), center), Box(sx, sy, length)
    return (RigidTransform(RotationMatrix(ws.tool_rotation()), center),
            Cylinder(ws.to_metres(obstacle.radius), length))


def BoardOffset(config: StationConfig) -> float:
    """Distance (m) along the normal from the workspace centre to the board's front face.

    In the plane: ``scene.board_gap`` behind it. In a 3-D box: ``board_gap``
    beyond the box's far face (w = depth / 2), so that the tool keeps the same
    clearance from the board at its deepest point as a 2-D tool in the plane,
    and no part of the box lies inside or behind the board.
    """
    ws = config.workspace
    return config.scene.board_gap + ws.to_metres(0.5 * ws.depth)


class ObstacleSlots:
    """The obstacle cylinders of a built station, changeable in a running simulation."""

    def __init__(self, station: Diagram, config: StationConfig) -> None:
        """Finds every ``obstacle_i`` (and its visual) of ``station`` (a ``MakeStation``)."""
        self._config = config
        self._scene_graph: SceneGraph = station.GetSubsystemByName("scene_graph")
        self._safety = station.GetSubsystemByName("safety_stop")
        plant: MultibodyPlant = station.GetSubsystemByName("plant")
        self._source = plant.get_source_id()
        inspector = self._scene_graph.model_inspector()
        by_name = {inspector.GetName(g): g for g in inspector.GetAllGeometryIds()}
        self._ids: list[tuple[GeometryId, ...]] = []
        while f"obstacle_{len(self._ids)}" in by_name:
            name = f"obstacle_{len(self._ids)}"
            self._ids.append(tuple(by_name[n] for n in (name, f"{name}_visual") if n in by_name))
        # In a 3-D box the obstacles are on bodies welded to the world, and the plant
        # filters contact among them and the world's geometry. ChangeShape on a Context
        # drops a changed geometry's filters (measured, Drake 1.51), and contact between
        # two welded bodies (e.g. two parked spheres at one place) then aborts the
        # contact solver. ``apply`` declares the filter again after every change.
        self._welded: GeometrySet | None = None
        if config.workspace.depth > 0:
            self._welded = GeometrySet(
                list(plant.GetCollisionGeometriesForBody(plant.world_body()))
                + [ids[0] for ids in self._ids])

    @property
    def count(self) -> int:
        """How many obstacles the station can hold."""
        return len(self._ids)

    def apply(self, context: Context, obstacles: Sequence[Obstacle | None]) -> None:
        """Puts every slot where ``obstacles`` says (None: parked), in the root ``context``."""
        if len(obstacles) != self.count:
            raise ConfigError(f"obstacles: the station has {self.count} obstacle slots, "
                              f"got {len(obstacles)} obstacles")
        scene_context = self._scene_graph.GetMyMutableContextFromRoot(context)
        for ids, obstacle in zip(self._ids, obstacles):
            pose, shape = ObstacleGeometry(self._config, obstacle)
            for geometry in ids:
                self._scene_graph.ChangeShape(scene_context, self._source, geometry, shape, pose)
        if self._welded is not None:
            self._scene_graph.collision_filter_manager(scene_context).Apply(
                CollisionFilterDeclaration().ExcludeWithin(self._welded))
        self._safety.ResetSkipping(self._safety.GetMyMutableContextFromRoot(context))
