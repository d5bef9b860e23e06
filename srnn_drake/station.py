"""The Drake station: KUKA LWR 4+, inverse-dynamics control, tracker, safety stop.

``MakeStation(config, obstacles)`` returns a named Diagram in the style of
Drake's hardware_sim / manipulation ``MakeHardwareStation``: a discrete
(1 ms) MultibodyPlant + SceneGraph with the arm welded to the world, a board
behind the workspace plane and cylinders crossing it (the obstacles); a C++
InverseDynamicsController on a control-only plant with acceleration
feed-forward; the CartesianTracker, the ContactSafetyStop and the
ToolPosition systems; and exported ports (see ``MakeStation``).
"""

import contextlib
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from importlib import resources

import numpy as np
from pydrake.geometry import (AddContactMaterial, Box, CollisionFilterDeclaration,
                              Cylinder, GeometryId, ProximityProperties, SceneGraph)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import (AddMultibodyPlantSceneGraph, ContactModel,
                                     CoulombFriction, MultibodyPlant)
from pydrake.multibody.tree import (FixedOffsetFrame, ModelInstanceIndex,
                                    SpatialInertia)
from pydrake.systems.controllers import InverseDynamics, InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, Gain, MatrixGain

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.geometry import Obstacle
from srnn_drake.core.workspace import Workspace
from srnn_drake.systems.cartesian_tracker import CartesianTracker
from srnn_drake.systems.contact_safety_stop import ContactSafetyStop
from srnn_drake.systems.ik import ToolIk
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


# ------------------------------------------------------------------ config
@dataclass
class ControllerGains:
    """Gains of the InverseDynamicsController (per joint, acceleration units).

    The controller computes tau = M (a_d + kp e + kd de + ki int e) + c, so
    these are 1/s^2, 1/s and 1/s^3.  kp = 900 (kd = 2 sqrt(kp) = 60, critical
    damping) keeps free-space tracking well under a millimetre and the
    overshoot after a stop at v / (e sqrt(kp)) = 3 mm at 0.25 m/s.
    """

    kp: list[float] = field(default_factory=lambda: [900.0] * 7)
    ki: list[float] = field(default_factory=lambda: [0.0] * 7)
    kd: list[float] = field(default_factory=lambda: [60.0] * 7)


@dataclass
class SafetyConfig:
    """The contact safety stop."""

    # Stop when any robot geometry is closer than this to an obstacle (m).
    # Must cover v_max * (period + 1 / (e sqrt(kp))): 1 cm is enough at 0.25 m/s.
    margin: float = 0.01
    # Period of the SceneGraph distance check (s); 0.005 s = 200 Hz.  Covers
    # 0.25 m/s with the 1 cm margin: 1.25 mm travel per period + up to one
    # reference period of reaction + ~3 mm overshoot at kp = 900 (measured:
    # the tool stops 5.3 mm short of the surface).
    period: float = 0.005
    # True: the tool is checked against the margin by cheap pair queries and
    # the rest of the arm stops on actual contact (it cannot reach the
    # obstacles by construction, see SceneConfig.obstacle_front).  False: one
    # all-pairs signed-distance query applies the margin to every geometry
    # (~70 us per check instead of ~15 us).
    watch_tool_only: bool = True
    # After a reset inside the margin, a further approach by this much (m)
    # stops again (see ContactSafetyStop).
    rearm_slack: float = 0.001
    # False: the stop is still computed and reported but does not reach the
    # tracker (for measuring what would happen without it).
    enabled: bool = True


@dataclass
class TrackerConfig:
    """The CartesianTracker."""

    # Period of the tracker's event (s): takes up new plans, latches stops.
    # A plan must arrive at least this long before its start time.  (The
    # reference update below already reacts to a stop.)
    update_period: float = 0.01
    # Period at which the reference [q; v; a] is sampled from the stored
    # joint trajectory into discrete state (s).  Equal to the plant step is
    # exact; 5 ms holds each sample for five steps (error +-2 ms * speed,
    # 0.3 mm at 0.144 m/s between samples) and cuts the Python cost of this
    # path ~5x.
    reference_period: float = 0.005
    # Damping of the damped least-squares IK step.
    ik_damping: float = 1e-4
    # Null-space objective: swivel the elbow (link_4 origin) towards this
    # world direction.  Down and to the robot's left keeps the wrist (q6) at
    # least ~27 deg from its singularity over the whole default square; the
    # elbow-up posture crosses q6 = 0 inside it and then q5 must spin through
    # ~90 deg within millimetres of tool motion (docs/station.md).
    elbow_direction: list[float] = field(default_factory=lambda: [0.0, 0.866, -0.5])
    elbow_gain: float = 2.0
    # Weak pull of every joint towards the nominal pose (roll and regularity).
    centring_gain: float = 0.05


@dataclass
class SceneConfig:
    """Board and obstacle cylinders around the workspace plane (m)."""

    # Gap between the workspace plane (tool tip) and the board's front face.
    board_gap: float = 0.05
    board_thickness: float = 0.02
    # Extra board size beyond the square on each side.
    board_border: float = 0.10
    # How far obstacle cylinders stand out in front of the plane (towards the
    # robot).  Less than the tool length minus the margin, so only the tool
    # stick (never the flange) can touch an obstacle.
    obstacle_front: float = 0.02
    # False: ignore contact between any two arm links (not only the wrist
    # group).  Saves ~13 % of a plant step (measured); the arm then passes
    # through itself and the safety stop no longer sees self-contact.
    arm_self_collision: bool = True
    # Point-contact material of the scene and the arm.
    point_stiffness: float = 1e5
    dissipation: float = 1.0
    friction: float = 0.5


@dataclass
class StationConfig:
    """Everything ``MakeStation`` needs besides the obstacles.

    A plain dataclass with list fields: loadable with
    ``pydrake.common.yaml.yaml_load_typed`` as part of a scenario.
    """

    # The workspace plane and the normalized <-> metres mapping.
    workspace: Workspace = field(default_factory=Workspace)
    # MultibodyPlant time step (s).
    time_step: float = 0.001
    # The tool stick on the flange, along the flange z axis (m, kg).
    tool_length: float = 0.045
    tool_radius: float = 0.01
    tool_mass: float = 0.05
    # Tool start position, normalized units.
    initial_position: list[float] = field(default_factory=lambda: [0.0, 0.0])
    controller: ControllerGains = field(default_factory=ControllerGains)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)

    def validate(self) -> None:
        """Raises ConfigError for values the station cannot use."""
        self.workspace.validate()
        if not self.time_step > 0:
            raise ConfigError(f"time_step must be > 0, got {self.time_step}")
        for name in ("kp", "ki", "kd"):
            gains = getattr(self.controller, name)
            if len(gains) != 7 or min(gains) < 0:
                raise ConfigError(f"controller.{name} must be 7 numbers >= 0, got {gains}")
        if not (self.tool_length > 0 and self.tool_radius > 0 and self.tool_mass > 0):
            raise ConfigError("tool_length, tool_radius and tool_mass must be > 0")
        if not (self.safety.margin > 0 and self.safety.period > 0
                and self.tracker.update_period > 0):
            raise ConfigError("safety.margin, safety.period and tracker.update_period "
                              "must be > 0")
        if len(self.initial_position) != 2:
            raise ConfigError("initial_position must be [x, y] in normalized units")
        if self.scene.obstacle_front >= self.tool_length - self.safety.margin:
            raise ConfigError(
                "scene.obstacle_front must be < tool_length - safety.margin, so that "
                "only the tool stick can reach an obstacle")


# ------------------------------------------------------------------ models
def package_xml() -> str:
    """Path of the installed models/package.xml (package ``srnn_drake``)."""
    return str(resources.files("srnn_drake.models").joinpath("package.xml"))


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


def AddScene(plant: MultibodyPlant, config: StationConfig,
             obstacles: Sequence[Obstacle]) -> tuple[GeometryId, list[GeometryId]]:
    """Adds the board behind the plane and one cylinder per obstacle.

    Returns (board id, obstacle ids).  Each cylinder's axis is the plane
    normal; it runs from ``scene.obstacle_front`` in front of the plane into
    the board, so the tool stick hits its side.
    """
    ws, scene = config.workspace, config.scene
    R = RotationMatrix(ws.tool_rotation())  # z axis = plane normal
    normal = ws.normal
    props = _Proximity(scene)
    world = plant.world_body()
    side = 2 * ws.half_size + 2 * scene.board_border
    X_board = RigidTransform(
        R, np.asarray(ws.center) + normal * (scene.board_gap + scene.board_thickness / 2))
    board_shape = Box(side, side, scene.board_thickness)
    board = plant.RegisterCollisionGeometry(world, X_board, board_shape, "board", props)
    plant.RegisterVisualGeometry(world, X_board, board_shape, "board_visual",
                                 [0.85, 0.8, 0.7, 1.0])
    ids = []
    length = scene.obstacle_front + scene.board_gap
    for i, obstacle in enumerate(obstacles):
        if len(obstacle.center) != 2 or not obstacle.radius > 0:
            raise ConfigError(f"obstacle {i}: need center [x, y] and radius > 0, "
                              f"got {obstacle}")
        center = (ws.to_world(obstacle.center)
                  + normal * (scene.board_gap - scene.obstacle_front) / 2)
        shape = Cylinder(ws.to_metres(obstacle.radius), length)
        X = RigidTransform(R, center)
        ids.append(plant.RegisterCollisionGeometry(world, X, shape, f"obstacle_{i}", props))
        plant.RegisterVisualGeometry(world, X, shape, f"obstacle_{i}_visual",
                                     [0.8, 0.15, 0.1, 0.9])
    return board, ids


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


def AddSimulationPlant(builder: DiagramBuilder,
                       config: StationConfig) -> tuple[MultibodyPlant, SceneGraph]:
    """The discrete plant + SceneGraph, point contact.

    No geometry has hydroelastic properties, so the default
    hydroelastic-with-fallback model computes point contact anyway; asking
    for point contact directly skips the attempt (~12 % of a step, measured).
    """
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=config.time_step)
    plant.set_contact_model(ContactModel.kPoint)
    return plant, scene_graph


def MakeControlPlant(config: StationConfig) -> MultibodyPlant:
    """The arm and tool alone (no scene, no SceneGraph), for control and IK."""
    plant = MultibodyPlant(time_step=0.0)
    AddLwr(plant, config)
    plant.Finalize()
    return plant


class PdInverseDynamicsController(Diagram):
    """Drake's InverseDynamicsController without its PID integrator (ki = 0).

    tau = ID(q, v, a_d + kp (q_d - q) + kd (v_d - v)), from C++ primitives
    (Gain, Adder, MatrixGain, InverseDynamics): no continuous state.  Ports
    as the InverseDynamicsController's: ``estimated_state``,
    ``desired_state``, ``desired_acceleration`` in, ``actuation`` out (for
    a plant whose actuation matrix is the identity).  Holds the control
    plant, which InverseDynamics only points to.
    """

    def __init__(self, control_plant: MultibodyPlant, kp, kd) -> None:
        super().__init__()
        self._control_plant = control_plant  # keeps the plant alive
        n = control_plant.num_positions()
        kp, kd = np.asarray(kp, float), np.asarray(kd, float)
        builder = DiagramBuilder()
        negate = builder.AddNamedSystem("negate_state", Gain(-1.0, 2 * n))
        error = builder.AddNamedSystem("state_error", Adder(2, 2 * n))
        pd = builder.AddNamedSystem("pd", MatrixGain(np.hstack([np.diag(kp), np.diag(kd)])))
        command = builder.AddNamedSystem("commanded_acceleration", Adder(2, n))
        dynamics = builder.AddNamedSystem("inverse_dynamics", InverseDynamics(control_plant))
        builder.Connect(negate.get_output_port(), error.get_input_port(1))
        builder.Connect(error.get_output_port(), pd.get_input_port())
        builder.Connect(pd.get_output_port(), command.get_input_port(0))
        builder.Connect(command.get_output_port(),
                        dynamics.get_input_port_desired_acceleration())
        builder.ExportInput(negate.get_input_port(), "estimated_state")
        builder.ConnectToSame(negate.get_input_port(),
                              dynamics.get_input_port_estimated_state())
        builder.ExportInput(error.get_input_port(0), "desired_state")
        builder.ExportInput(command.get_input_port(1), "desired_acceleration")
        builder.ExportOutput(dynamics.get_output_port_generalized_force(), "actuation")
        builder.BuildInto(self)


def MakeController(control_plant: MultibodyPlant, gains: ControllerGains) -> Diagram:
    """The station's inverse-dynamics controller, named ``controller``.

    With ki = 0 (the default) a ``PdInverseDynamicsController``: the same
    torques as Drake's InverseDynamicsController (bit-identical runs,
    measured), but no continuous state.  The PID integrator's state is
    multiplied by ki = 0 and never changes the torque, yet integrating it
    made the Simulator run its error-controlled RK3 between the 1 ms plant
    steps, evaluating every subsystem's time derivatives -- through pybind
    for each Python LeafSystem -- several times per step (docs/speed.md).
    With any ki != 0, Drake's InverseDynamicsController itself.
    """
    kp, ki, kd = (np.asarray(g, float) for g in (gains.kp, gains.ki, gains.kd))
    n = control_plant.num_positions()
    if np.any(ki != 0.0) or not np.array_equal(control_plant.MakeActuationMatrix(), np.eye(n)):
        controller = InverseDynamicsController(control_plant, kp, ki, kd,
                                               has_reference_acceleration=True)
    else:
        controller = PdInverseDynamicsController(control_plant, kp, kd)
    controller.set_name("controller")
    return controller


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
                obstacles: Sequence[Obstacle] = (), *,
                name: str = "station") -> Diagram:
    """Builds the station Diagram.

    Exported input ports:
      - ``mental_plan`` (abstract MentalPlan): the plan to follow.
      - ``reset`` (1): segment counter; a change clears the safety latch.

    Exported output ports:
      - ``tool_position`` (2, normalized) and ``tool_position_W`` (3, m).
      - ``stop`` (1), ``stop_time`` (1), ``contact_point`` (2, normalized),
        ``contact_point_W`` (3), ``obstacle_distance`` (1, m).
      - ``arm_state`` (14: q, v), ``arm_torque`` (7, commanded),
        ``desired_state`` (14), ``desired_acceleration`` (7).
      - ``query_object`` (for visualizers), ``contact_results``.
    """
    config = config or StationConfig()
    config.validate()
    ws = config.workspace
    builder = DiagramBuilder()
    plant, scene_graph = AddSimulationPlant(builder, config)
    arm = AddLwr(plant, config)
    AddScene(plant, config, obstacles)
    plant.Finalize()
    FilterWristCollisions(plant, scene_graph, arm,
                          whole_arm=not config.scene.arm_self_collision)
    # Everything the world body carries (board and obstacles) stops the arm.
    scene_ids = plant.GetCollisionGeometriesForBody(plant.world_body())

    control_plant = MakeControlPlant(config)
    ik = MakeIk(config, control_plant)
    start = ik.solve(ws.to_world(config.initial_position), ik.q_nominal,
                     max_iterations=300)
    if not start.converged:
        raise ConfigError(f"initial_position {config.initial_position} is not reachable")
    plant.SetDefaultPositions(arm, start.q)

    controller = builder.AddSystem(MakeController(control_plant, config.controller))
    tool_frame = control_plant.GetFrameByName(TOOL_TIP_FRAME)
    tracker = builder.AddNamedSystem("tracker", CartesianTracker(
        ik, ws, control_plant.num_positions(),
        update_period=config.tracker.update_period,
        reference_period=config.tracker.reference_period,
        plant_time_step=config.time_step))
    watched = plant.GetCollisionGeometriesForBody(plant.GetBodyByName(TOOL_BODY, arm))
    safety = builder.AddNamedSystem("safety_stop", ContactSafetyStop(
        scene_ids, watched_ids=watched if config.safety.watch_tool_only else None,
        margin=config.safety.margin, period=config.safety.period,
        rearm_slack=config.safety.rearm_slack, workspace=ws))
    tool = builder.AddNamedSystem("tool_position", ToolPosition(control_plant, tool_frame, ws))

    state = plant.get_state_output_port(arm)
    builder.Connect(state, controller.GetInputPort("estimated_state"))
    builder.Connect(state, tracker.GetInputPort("measured_state"))
    builder.Connect(state, tool.GetInputPort("arm_state"))
    builder.Connect(tracker.GetOutputPort("desired_state"),
                    controller.GetInputPort("desired_state"))
    builder.Connect(tracker.GetOutputPort("desired_acceleration"),
                    controller.GetInputPort("desired_acceleration"))
    builder.Connect(controller.GetOutputPort("actuation"), plant.get_actuation_input_port(arm))
    builder.Connect(scene_graph.get_query_output_port(), safety.GetInputPort("query_object"))
    if config.safety.enabled:
        builder.Connect(safety.GetOutputPort("stop"), tracker.GetInputPort("stop"))
    else:
        never = builder.AddNamedSystem("no_stop", ConstantVectorSource([0.0]))
        builder.Connect(never.get_output_port(), tracker.GetInputPort("stop"))

    builder.ExportInput(tracker.GetInputPort("mental_plan"), "mental_plan")
    builder.ExportInput(safety.GetInputPort("reset"), "reset")
    builder.ExportOutput(tool.GetOutputPort("tool_position"), "tool_position")
    builder.ExportOutput(tool.GetOutputPort("tool_position_W"), "tool_position_W")
    for port in ("stop", "stop_time", "contact_point", "contact_point_W"):
        builder.ExportOutput(safety.GetOutputPort(port), port)
    builder.ExportOutput(safety.GetOutputPort("distance"), "obstacle_distance")
    builder.ExportOutput(state, "arm_state")
    builder.ExportOutput(controller.GetOutputPort("actuation"), "arm_torque")
    builder.ExportOutput(tracker.GetOutputPort("desired_state"), "desired_state")
    builder.ExportOutput(tracker.GetOutputPort("desired_acceleration"),
                         "desired_acceleration")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram
