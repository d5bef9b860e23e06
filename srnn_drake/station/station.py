"""The Drake station: KUKA LWR 4+, inverse-dynamics control, tracker, safety stop.

``MakeStation(config, obstacles)`` returns a named Diagram in the style of
Drake's hardware_sim / manipulation ``MakeHardwareStation``: a discrete
MultibodyPlant + SceneGraph (``station.plant``; 5 ms step by default) with
the arm welded to the world, a board behind the workspace plane and
cylinders crossing it (the obstacles; in a 3-D box spheres and boxes inside it,
the board beyond its far face); a C++ InverseDynamicsController on a
control-only plant with acceleration feed-forward (or PD-controlled
actuators in the plant plus that feed-forward, ``AddArmControl``); the
CartesianTracker, the ContactSafetyStop and the ToolPosition systems; and
exported ports (see ``MakeStation``). The configuration is in
``station.config``, the controller in ``station.controller``.
"""

import contextlib
import os
from collections.abc import Iterator, Sequence

import numpy as np
from pydrake.geometry import (AddContactMaterial, Box, CollisionFilterDeclaration,
                              Cylinder, GeometryId, ProximityProperties, SceneGraph)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (AddMultibodyPlantSceneGraph, ContactModel,
                                     CoulombFriction, DiscreteContactApproximation,
                                     MultibodyPlant)
from pydrake.multibody.tree import (FixedOffsetFrame, ModelInstanceIndex, PdControllerGains,
                                    RigidBody, SpatialInertia, default_model_instance)
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import ConstantVectorSource

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.packaged import packaged_folder
from srnn_drake.station.controller import MakeController, MakeFeedForward
from srnn_drake.station.obstacles import BoardOffset, ObstacleGeometry
from srnn_drake.station.config import ControllerGains, SceneConfig, StationConfig
from srnn_drake.systems.cartesian_tracker import CartesianTracker
from srnn_drake.systems.contact_safety_stop import ContactSafetyStop
from srnn_drake.systems.tracking_stop import TrackingStop
from srnn_drake.station.ik import ToolIk
from srnn_drake.systems.tool_position import ToolPosition

#: URL of the arm model inside the installed package (models/package.xml).
LWR_URL = "package://srnn_drake/lwr/lwr4plus.urdf"
#: Names of the frames the station relies on.
BASE_FRAME = "link_0"
FLANGE_BODY = "link_7"
TOOL_BODY = "tool"
TOOL_TIP_FRAME = "tool_tip"
WRIST_BODIES = ("link_5", "link_6", "link_7", TOOL_BODY)
ELBOW_FRAME = "link_4"


# ------------------------------------------------------------------ models
def package_xml() -> str:
    """Path of models/package.xml (package ``srnn_drake``), installed or in the checkout."""
    return str(packaged_folder("models") / "package.xml")


@contextlib.contextmanager
def _package_map_network_allowed() -> Iterator[None]:
    """Lets a Parser be constructed while DRAKE_ALLOW_NETWORK denies package_map.

    Drake 1.51.1's default PackageMap registers the remote ``drake_models``
    package in its constructor and throws when DRAKE_ALLOW_NETWORK denies
    package_map and the package is not cached -- so ``Parser(plant)`` fails
    outright under ``DRAKE_ALLOW_NETWORK=none``.  Registration downloads
    nothing (fetching is lazy), so we allow it for the constructor only;
    ``MakeParser`` then removes ``drake_models`` altogether.
    """
    key = "DRAKE_ALLOW_NETWORK"
    old = os.environ.get(key)
    denied = old is not None and old != "" and (
        "none" in old.split(":") or "package_map" not in old.split(":"))
    if not denied:
        yield
        return
    os.environ[key] = "package_map"
    try:
        yield
    finally:
        os.environ[key] = old


def MakeParser(plant: MultibodyPlant) -> Parser:
    """A Parser that knows ``package://srnn_drake`` and nothing remote."""
    with _package_map_network_allowed():
        parser = Parser(plant)
    package_map = parser.package_map()
    if package_map.Contains("drake_models"):
        package_map.Remove("drake_models")
    package_map.AddPackageXml(package_xml())
    return parser


def AddLwr(plant: MultibodyPlant, config: StationConfig) -> ModelInstanceIndex:
    """Adds the LWR welded to the world and the tool stick on its flange.

    The tool is a body welded to ``link_7`` with a ``tool_tip`` frame at
    ``tool_length`` along the flange z axis; its collision and visual
    geometry are registered only when the plant has a SceneGraph.
    """
    (arm,) = MakeParser(plant).AddModels(url=LWR_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(BASE_FRAME, arm))
    L, r = config.tool_length, config.tool_radius
    tool = plant.AddRigidBody(
        TOOL_BODY, arm,
        SpatialInertia.SolidCylinderWithMassAboutEnd(config.tool_mass, r, L, [0, 0, 1]))
    plant.WeldFrames(plant.GetFrameByName(FLANGE_BODY, arm), tool.body_frame(),
                     RigidTransform())
    plant.AddFrame(FixedOffsetFrame(TOOL_TIP_FRAME, tool.body_frame(),
                                    RigidTransform([0.0, 0.0, L])))
    if plant.geometry_source_is_registered():
        X = RigidTransform([0.0, 0.0, L / 2])
        plant.RegisterCollisionGeometry(tool, X, Cylinder(r, L), "tool_collision",
                                        _Proximity(config.scene))
        plant.RegisterVisualGeometry(tool, X, Cylinder(r, L), "tool_visual",
                                     [0.2, 0.2, 0.25, 1.0])
    return arm


def _Proximity(scene: SceneConfig) -> ProximityProperties:
    props = ProximityProperties()
    AddContactMaterial(dissipation=scene.dissipation, point_stiffness=scene.point_stiffness,
                       friction=CoulombFriction(scene.friction, scene.friction),
                       properties=props)
    return props


#: The board's colour: see-through, so that a camera behind it (the replay's) sees the arm.
BOARD_RGBA = (0.85, 0.8, 0.7, 0.25)


def AddScene(plant: MultibodyPlant, config: StationConfig,
             obstacles: Sequence[Obstacle | None]) -> tuple[GeometryId, list[GeometryId]]:
    """Adds the board behind the plane (a 3-D box: beyond its far face, ``BoardOffset``)
    and one shape per obstacle (``ObstacleGeometry``).

    Returns (board id, obstacle ids). A None obstacle is a slot parked far
    behind the board, for an obstacle that appears later (station/obstacles.py).
    """
    ws, scene = config.workspace, config.scene
    R = RotationMatrix(ws.tool_rotation())  # z axis = plane normal
    normal = ws.normal
    props = _Proximity(scene)
    world = plant.world_body()
    side = 2 * ws.half_size + 2 * scene.board_border
    X_board = RigidTransform(
        R, np.asarray(ws.center) + normal * (BoardOffset(config) + scene.board_thickness / 2))
    board_shape = Box(side, side, scene.board_thickness)
    board = plant.RegisterCollisionGeometry(world, X_board, board_shape, "board", props)
    plant.RegisterVisualGeometry(world, X_board, board_shape, "board_visual",
                                 list(BOARD_RGBA))
    ids = []
    for i, obstacle in enumerate(obstacles):
        X, shape = ObstacleGeometry(config, obstacle)
        body = world if ws.depth == 0 else _ObstacleBody(plant, i)
        ids.append(plant.RegisterCollisionGeometry(body, X, shape, f"obstacle_{i}", props))
        plant.RegisterVisualGeometry(body, X, shape, f"obstacle_{i}_visual",
                                     [0.8, 0.15, 0.1, 0.9])
    return board, ids


def _ObstacleBody(plant: MultibodyPlant, i: int) -> RigidBody:
    """A body welded to the world at the origin that carries a 3-D obstacle slot.

    Why not the world body, as in the plane: SceneGraph keeps the world pose of
    anchored geometry from its registration, and ``ChangeShape`` (a timeline's
    move) updates only the copy the FCL narrow phase reads, so every pair query with
    a sphere (a sphere obstacle, link_6's sphere), which Drake solves analytically
    from the kept poses, measured the old place (Drake 1.51; the plane's cylinders
    never meet a sphere there). A welded body's geometry is dynamic: its world pose
    is recomputed from its pose in the body at every pose update.
    """
    body = plant.AddRigidBody(f"obstacle_{i}_body", default_model_instance(),
                              SpatialInertia.SolidSphereWithMass(1.0, 0.01))
    plant.WeldFrames(plant.world_frame(), body.body_frame(), RigidTransform())
    return body


def FilterWristCollisions(plant: MultibodyPlant, scene_graph: SceneGraph,
                          arm: ModelInstanceIndex, *, whole_arm: bool = False) -> None:
    """Ignores contact among the wrist links and the tool (they overlap at rest).

    ``whole_arm``: among all arm bodies instead (SceneConfig.arm_self_collision).
    """
    if whole_arm:
        bodies = [plant.get_body(i) for i in plant.GetBodyIndices(arm)]
    else:
        bodies = [plant.GetBodyByName(name, arm) for name in WRIST_BODIES]
    ids = plant.CollectRegisteredGeometries(bodies)
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(ids))


_CONTACT_MODELS = {"point": ContactModel.kPoint,
                   "hydroelastic_with_fallback": ContactModel.kHydroelasticWithFallback}


def AddSimulationPlant(builder: DiagramBuilder,
                       config: StationConfig) -> tuple[MultibodyPlant, SceneGraph]:
    """The discrete plant + SceneGraph as ``config.plant`` says (default: 5 ms, point contact).

    No geometry has hydroelastic properties, so the default
    hydroelastic-with-fallback model computes point contact anyway; asking
    for point contact directly skips the attempt (~12 % of a step, measured).
    """
    plant_config = config.plant
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=plant_config.time_step)
    plant.set_contact_model(_CONTACT_MODELS[plant_config.contact_model])
    plant.SetUseSampledOutputPorts(plant_config.use_sampled_output_ports)
    plant.set_discrete_contact_approximation(
        getattr(DiscreteContactApproximation,
                "k" + plant_config.discrete_contact_approximation.capitalize()))
    return plant, scene_graph


def PlantPdGains(control_plant: MultibodyPlant, q: np.ndarray,
                 gains: ControllerGains) -> tuple[np.ndarray, np.ndarray]:
    """Joint-torque PD gains (N m/rad, N m s/rad) for PD-controlled actuators.

    The acceleration gains of ``gains`` times the diagonal of the mass
    matrix (reflected rotor inertia included) at the pose ``q``: the same
    stiffness per joint as the inverse-dynamics law at that pose, without
    the off-diagonal coupling of M(q).
    """
    context = control_plant.CreateDefaultContext()
    control_plant.SetPositions(context, q)
    m = np.diag(control_plant.CalcMassMatrix(context))
    return np.asarray(gains.kp, float) * m, np.asarray(gains.kd, float) * m


def AddArmControl(builder: DiagramBuilder, plant: MultibodyPlant, arm: ModelInstanceIndex,
                  control_plant: MultibodyPlant, config: StationConfig,
                  desired_state: OutputPort, desired_acceleration: OutputPort,
                  q_gains: np.ndarray) -> tuple[Diagram, OutputPort]:
    """Closes the joint loop as ``config.plant.actuation`` says; returns
    (controller, commanded torque port).

    "inverse_dynamics": ``MakeController`` (feedback and feed-forward) into
    the plant's actuation input.  "pd_in_plant": PD-controlled actuators
    (gains ``PlantPdGains`` at the pose ``q_gains``), the desired state on
    the plant's desired-state input, and ``MakeFeedForward`` on its actuation
    input; the torque port is the plant's net actuation (PD + feed-forward,
    effort-limited).  Call after ``plant.Finalize()``.
    """
    state = plant.get_state_output_port(arm)
    if config.plant.actuation == "pd_in_plant":
        kp, kd = PlantPdGains(control_plant, q_gains, config.controller)
        for i, index in enumerate(plant.GetJointActuatorIndices(arm)):
            plant.get_joint_actuator(index).set_controller_gains(PdControllerGains(
                p=float(kp[i]), d=float(kd[i])))
        controller = builder.AddSystem(MakeFeedForward(control_plant))
        builder.Connect(desired_state, plant.get_desired_state_input_port(arm))
        torque = plant.get_net_actuation_output_port(arm)
    else:
        controller = builder.AddSystem(MakeController(control_plant, config.controller))
        builder.Connect(desired_state, controller.GetInputPort("desired_state"))
        torque = controller.GetOutputPort("actuation")
    builder.Connect(state, controller.GetInputPort("estimated_state"))
    builder.Connect(desired_acceleration, controller.GetInputPort("desired_acceleration"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port(arm))
    return controller, torque


def MakeControlPlant(config: StationConfig) -> MultibodyPlant:
    """The arm and tool alone (no scene, no SceneGraph), for control and IK."""
    plant = MultibodyPlant(time_step=0.0)
    AddLwr(plant, config)
    plant.Finalize()
    return plant


# --------------------------------------------------------------- start pose
#: A seed for the start-pose search (elbow-up, tool along +x for the default
#: plane); the elbow-swivel objective then moves it to the nominal family.
_SEED = np.array([0.0, -0.35, 0.0, 1.75, 0.0, 0.53, 0.0])


def MakeIk(config: StationConfig, plant: MultibodyPlant | None = None) -> ToolIk:
    """The station's tool IK, its nominal pose the solution at the workspace centre."""
    plant = plant or MakeControlPlant(config)
    ws, tracker = config.workspace, config.tracker
    ik = ToolIk(plant, plant.GetFrameByName(TOOL_TIP_FRAME), ws.tool_rotation(), _SEED,
                damping=tracker.ik_damping, nullspace_gain=tracker.centring_gain,
                elbow_frame=plant.GetFrameByName(ELBOW_FRAME),
                elbow_direction=np.asarray(tracker.elbow_direction, float),
                elbow_gain=tracker.elbow_gain)
    centre = ik.solve(ws.to_world([0.0, 0.0]), _SEED, max_iterations=1000)
    if not centre.converged:
        raise ConfigError(
            f"the workspace centre {ws.center} is not reachable with the tool along "
            f"{ws.normal} (IK error {centre.position_error:.4f} m)")
    ik.set_nominal(centre.q)
    return ik


# ----------------------------------------------------------------- station
def MakeStation(config: StationConfig | None = None,
                obstacles: Sequence[Obstacle | None] = (), *,
                name: str = "station") -> Diagram:
    """Builds the station Diagram; a None obstacle is a parked slot (``ObstacleSlots``).

    Exported input ports:
      - ``mental_plan`` (abstract MentalPlan): the plan to follow.
      - ``reset`` (1): segment counter; a change clears the safety latch.

    Exported output ports:
      - ``tool_position`` (2, normalized; 3, (u, v, w), in a 3-D box) and
        ``tool_position_W`` (3, m).
      - ``stop`` (1), ``stop_time`` (1), ``contact_point`` (2 or 3, normalized),
        ``contact_point_W`` (3), ``obstacle_distance`` (1, m),
        ``safety_speed_violations`` (1, see ``SafetyConfig.max_tool_speed``).
      - ``arm_state`` (14: q, v), ``arm_torque`` (7, commanded),
        ``desired_state`` (14), ``desired_acceleration`` (7).
      - ``query_object`` (for visualizers), ``contact_results``.
      - with ``config.tracking_stop.enabled``: ``tracking_stop`` (1),
        ``tracking_stop_time`` (1), ``tracking_error`` (1, rad), ``tracking_stops``
        (1); ``stop`` and ``stop_time`` are then either stop's (``TrackingStop``).
    """
    config = config or StationConfig()
    config.validate()
    ws = config.workspace
    builder = DiagramBuilder()
    plant, scene_graph = AddSimulationPlant(builder, config)
    arm = AddLwr(plant, config)
    board, obstacle_ids = AddScene(plant, config, obstacles)
    plant.Finalize()
    FilterWristCollisions(plant, scene_graph, arm,
                          whole_arm=not config.scene.arm_self_collision)
    # Everything the world body carries (board and obstacles; 3-D obstacles are on
    # bodies welded to it, ``_ObstacleBody``) stops the arm.
    scene_ids = plant.GetCollisionGeometriesForBody(plant.world_body())
    if ws.depth > 0:
        scene_ids = [board, *obstacle_ids]

    control_plant = MakeControlPlant(config)
    ik = MakeIk(config, control_plant)
    start = ik.solve(ws.to_world(config.initial_position), ik.q_nominal,
                     max_iterations=300)
    if not start.converged:
        raise ConfigError(f"initial_position {config.initial_position} is not reachable")
    plant.SetDefaultPositions(arm, start.q)

    tool_frame = control_plant.GetFrameByName(TOOL_TIP_FRAME)
    tracker = builder.AddNamedSystem("tracker", CartesianTracker(
        ik, ws, control_plant.num_positions(),
        update_period=config.tracker.update_period,
        reference_period=config.tracker.reference_period,
        plant_time_step=config.plant.time_step, ik_seed=config.tracker.ik_seed,
        hold_input=bool(config.tracking_stop.enabled)
        and config.tracking_stop.hold == "last_good"))
    watched = _WatchedGeometries(plant, arm, three_d=ws.depth > 0)
    safety = builder.AddNamedSystem("safety_stop", ContactSafetyStop(
        scene_ids, watched_ids=watched if config.safety.watch_tool_only else None,
        margin=config.safety.margin, period=config.safety.period,
        rearm_slack=config.safety.rearm_slack, max_tool_speed=config.safety.max_tool_speed,
        workspace=ws))
    tool = builder.AddNamedSystem("tool_position", ToolPosition(control_plant, tool_frame, ws))

    state = plant.get_state_output_port(arm)
    _, torque = AddArmControl(builder, plant, arm, control_plant, config,
                              tracker.GetOutputPort("desired_state"),
                              tracker.GetOutputPort("desired_acceleration"), start.q)
    builder.Connect(state, tracker.GetInputPort("measured_state"))
    builder.Connect(state, tool.GetInputPort("arm_state"))
    builder.Connect(scene_graph.get_query_output_port(), safety.GetInputPort("query_object"))
    stops = _AddStops(builder, config, control_plant.num_positions(), tracker, safety, state)

    _ExportPorts(builder, plant, scene_graph, tracker, safety, tool, torque, state, stops)
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram


def _WatchedGeometries(plant: MultibodyPlant, arm: ModelInstanceIndex,
                       three_d: bool) -> list[GeometryId]:
    """The arm geometries the safety stop holds to its margin by pair queries.

    In the plane the tool alone: the obstacles stand out only
    ``scene.obstacle_front`` in front of the plane, less than the tool's length,
    so nothing else can reach them. In a 3-D box the obstacles float inside
    it, and with the tip beyond an obstacle's centre the flange and wrist pass
    beside it (measured: link_7 touched e1_3d's sphere with the tip 6.7 cm from
    it), so every arm geometry is watched.
    """
    if not three_d:
        return plant.GetCollisionGeometriesForBody(plant.GetBodyByName(TOOL_BODY, arm))
    return [g for i in plant.GetBodyIndices(arm)
            for g in plant.GetCollisionGeometriesForBody(plant.get_body(i))]


def _AddStops(builder: DiagramBuilder, config: StationConfig, num_positions: int,
              tracker: CartesianTracker, safety: ContactSafetyStop, state: OutputPort
              ) -> ContactSafetyStop | TrackingStop:
    """Wires what stops the tracker: the contact safety stop, and with
    ``config.tracking_stop.enabled`` a TrackingStop that merges it with its own.
    Returns the system whose ``stop`` the tracker reads."""
    tracking = config.tracking_stop
    if config.safety.enabled:
        contact_stop = safety.GetOutputPort("stop")
    else:
        contact_stop = builder.AddNamedSystem(
            "no_contact_stop", ConstantVectorSource([0.0])).get_output_port()
    if not tracking.enabled:
        builder.Connect(contact_stop, tracker.GetInputPort("stop"))
        return safety
    stops = builder.AddNamedSystem("tracking_stop", TrackingStop(
        num_positions, bound=tracking.bound, period=tracking.period, hold=tracking.hold,
        good_fraction=tracking.good_fraction))
    if tracking.hold == "last_good":
        builder.Connect(stops.GetOutputPort("hold_position"),
                        tracker.GetInputPort("hold_position"))
    builder.Connect(tracker.GetOutputPort("desired_state"), stops.GetInputPort("desired_state"))
    builder.Connect(state, stops.GetInputPort("measured_state"))
    builder.Connect(contact_stop, stops.GetInputPort("contact_stop"))
    builder.Connect(safety.GetOutputPort("stop_time"), stops.GetInputPort("contact_stop_time"))
    builder.Connect(stops.GetOutputPort("stop"), tracker.GetInputPort("stop"))
    return stops


def _ExportPorts(builder: DiagramBuilder, plant: MultibodyPlant, scene_graph: SceneGraph,
                 tracker: CartesianTracker, safety: ContactSafetyStop, tool: ToolPosition,
                 torque: OutputPort, state: OutputPort,
                 stops: ContactSafetyStop | TrackingStop) -> None:
    """The station's exported ports (listed in ``MakeStation``'s docstring)."""
    builder.ExportInput(tracker.GetInputPort("mental_plan"), "mental_plan")
    builder.ExportInput(safety.GetInputPort("reset"), "reset")
    builder.ExportOutput(tool.GetOutputPort("tool_position"), "tool_position")
    builder.ExportOutput(tool.GetOutputPort("tool_position_W"), "tool_position_W")
    for port in ("stop", "stop_time"):
        builder.ExportOutput(stops.GetOutputPort(port), port)
    if stops is not safety:
        builder.ConnectInput("reset", stops.GetInputPort("reset"))
        for port in ("tracking_stop", "tracking_stop_time", "tracking_error",
                     "tracking_stops", "tracking_error_max"):
            builder.ExportOutput(stops.GetOutputPort(port), port)
    for port in ("contact_point", "contact_point_W"):
        builder.ExportOutput(safety.GetOutputPort(port), port)
    builder.ExportOutput(safety.GetOutputPort("distance"), "obstacle_distance")
    builder.ExportOutput(safety.GetOutputPort("speed_violations"), "safety_speed_violations")
    builder.ExportOutput(state, "arm_state")
    builder.ExportOutput(torque, "arm_torque")
    builder.ExportOutput(tracker.GetOutputPort("desired_state"), "desired_state")
    builder.ExportOutput(tracker.GetOutputPort("desired_acceleration"),
                         "desired_acceleration")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
