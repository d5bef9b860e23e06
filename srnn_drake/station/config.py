"""The station's configuration: tool, controller gains, safety stop, tracker and scene.

Lengths are metres except where a comment says "normalized units" (the
workspace square [-1, 1]^2 that the network sees; see ``Workspace``).

Plain dataclasses with list fields and no ``from __future__ import
annotations``, so that scenario files hold them (Drake's ``yaml_load_typed``).
"""

from dataclasses import dataclass, field
from typing import Optional

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.workspace import Workspace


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


# What the arm does after a safety stop (``SafetyConfig.post_stop``).
POST_STOP = ("hold", "retract")


@dataclass
class SafetyConfig:
    """The contact safety stop and what the arm does after it (one section for both)."""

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
    # The fastest any point of the tool can move (m/s), for skipping checks
    # while the tool is far from everything (ContactSafetyStop); 0 = query
    # at every period.  A faster approach seen by a check is counted
    # (summary safety_speed_violations) and ends skipping for the run.
    max_tool_speed: float = 2.0
    # After a reset inside the margin, a further approach by this much (m)
    # stops again (see ContactSafetyStop).
    rearm_slack: float = 0.001
    # False: the stop is still computed and reported but does not reach the
    # tracker (for measuring what would happen without it).  Drake backend
    # only: the kinematic tool always stops.
    enabled: bool = True
    # After a stop: "hold" still until the segment ends (the paper), or
    # "retract" back along the approach path (kinematic backend only).
    post_stop: str = "hold"
    # How far (m) and how fast (m/s) a retract backs off.
    retract_distance: float = 0.05
    retract_speed: float = 0.15

    def validate(self) -> None:
        """Raises ConfigError for values the safety stop cannot use."""
        if not (self.margin > 0 and self.period > 0):
            raise ConfigError("safety.margin and safety.period must be > 0, got "
                              f"{self.margin} and {self.period}")
        if not 0 <= self.max_tool_speed < float("inf"):
            raise ConfigError("safety.max_tool_speed must be >= 0 m/s (0 = no skipping), "
                              f"got {self.max_tool_speed}")
        if self.post_stop not in POST_STOP:
            raise ConfigError(f"safety.post_stop must be one of {list(POST_STOP)}, "
                              f"got {self.post_stop!r}")
        if not 0 <= self.retract_distance < float("inf"):
            raise ConfigError(
                f"safety.retract_distance must be >= 0 m, got {self.retract_distance}")
        if not 0 < self.retract_speed < float("inf"):
            raise ConfigError(f"safety.retract_speed must be > 0 m/s, got {self.retract_speed}")


@dataclass
class TrackerConfig:
    """The CartesianTracker."""

    # Period of the tracker's event (s): takes up new plans, latches stops.
    # A plan must arrive at least this long before its start time.  (The
    # reference update below already reacts to a stop and fixes the hold
    # position, so this period does not change where a stopped arm holds.)
    update_period: float = 0.02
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
    # Where each plan's IK starts: "reference" (the default), the tracker's own
    # reference at the plan's start (the held pose after a stop); "measured", the
    # measured joint positions when the plan is taken up.  The trajectory starts
    # from the reference either way (a C1 reference); only the solver's first
    # seed differs.  The solutions differ only in the null space (docs/faults.md).
    ik_seed: str = "reference"


@dataclass
class TrackingStopConfig:
    """The tracking stop: hold the arm when the tool falls behind its reference.

    A joint fault (docs/faults.md) makes the tool lag the tracker's
    reference; past ``bound`` the station holds as after a contact stop.
    """

    # True: a TrackingStop in the station; False: none; null (the default):
    # on exactly when the scenario has joint-fault events (a station built
    # from a StationConfig alone: off).  Off, the station is unchanged.
    enabled: Optional[bool] = None
    # The largest lag (rad) of any joint behind the tracker's reference before
    # it stops.  The rule: a lag that moves the tool by the contact stop's
    # margin (1 cm) at the arm's longest lever, shoulder to tool tip (0.40 +
    # 0.39 + 0.078 + 0.045 m): 0.01 / 0.913 = 0.011 rad.  Before any fault it
    # never latched in the e4 runs; after a repair it did (docs/faults.md).
    bound: float = 0.011
    # Period of the check (s): the contact stop's.
    period: float = 0.005
    # Where a tracking stop holds the arm.  "last_good" (the default): the
    # measured position at the last check whose error was at most
    # good_fraction * bound, i.e. a pose the arm last tracked well, outside the
    # region a fault removed (as a contact stop holds outside an obstacle).
    # "where": the measured position when the stop is first seen, which after a
    # limit is inside the removed region (docs/faults.md).
    hold: str = "last_good"
    good_fraction: float = 0.5

    def validate(self) -> None:
        """Raises ConfigError for values the tracking stop cannot use."""
        if self.hold not in ("where", "last_good"):
            raise ConfigError(f"tracking_stop.hold must be 'where' or 'last_good', "
                              f"got {self.hold!r}")
        if not 0 < self.good_fraction < 1:
            raise ConfigError(f"tracking_stop.good_fraction must be in (0, 1), "
                              f"got {self.good_fraction}")
        if not (0 < self.bound < float("inf") and 0 < self.period < float("inf")):
            raise ConfigError("tracking_stop.bound and tracking_stop.period must be > 0, got "
                              f"{self.bound} and {self.period}")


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


# How the arm's joint torques are made (``PlantConfig.actuation``).
ACTUATION = ("inverse_dynamics", "pd_in_plant")
# MultibodyPlant discrete contact approximations (``PlantConfig``); all but
# "tamsi" use Drake's SAP solver, which PD-controlled actuators need.
CONTACT_APPROXIMATIONS = ("lagged", "similar", "sap", "tamsi")
CONTACT_MODELS = ("point", "hydroelastic_with_fallback")
#: Largest plant time step accepted (s): the safety stop and the tracker's
#: reference run at 5 ms; a step longer than 10 ms would skip whole checks.
MAX_TIME_STEP = 0.01


@dataclass
class PlantConfig:
    """The simulated MultibodyPlant: time step, contact, and who closes the PD loop.

    ``actuation``:
      - "inverse_dynamics" (default): the C++ inverse-dynamics controller
        computes tau = M(q) (a_d + kp e + kd de) + c(q, v) from the state at
        the start of each step (explicit feedback).
      - "pd_in_plant": the PD part moves into the plant as PD-controlled
        joint actuators (JointActuator.set_controller_gains, desired state on
        the plant's desired_state input port), integrated implicitly by the
        SAP solver, as Drake recommends for stiff position control at larger
        steps; the inverse-dynamics model supplies only the feed-forward
        M(q) a_d + c(q, v).  Torque gains are the acceleration gains
        (ControllerGains) times the diagonal of the mass matrix (reflected
        rotor inertia included) at the start pose.
    """

    # MultibodyPlant time step (s), 0 < time_step <= MAX_TIME_STEP.  5 ms is
    # the period of the safety check and of the tracker's reference samples:
    # the largest step on whose ticks every such event falls, so each check
    # sees a new plant state.  It costs ~1/5 of the 1 ms plant and meets the
    # tracking and stop bars (docs/speed.md, "Plant configuration study").
    time_step: float = 0.005
    actuation: str = "inverse_dynamics"
    # Drake's default ("lagged"); "sap", "similar" and "lagged" use the SAP solver.
    discrete_contact_approximation: str = "lagged"
    # No geometry has hydroelastic properties, so "hydroelastic_with_fallback"
    # computes point contact too, only more slowly (docs/station.md).
    contact_model: str = "point"
    # Drake's MultibodyPlant::SetUseSampledOutputPorts.  True (Drake's
    # default): the step is an unrestricted update, run before every
    # discrete update at the same time, so the safety check and the tracker
    # at time t already read the state of t + time_step.  False: the step is
    # a discrete update beside theirs, so at t they read the state at t (what
    # a sensor sampled at t would give), and the Simulator no longer
    # re-collects every system's witness functions after each step (~15 %
    # of the loop's CPU, docs/speed.md).
    use_sampled_output_ports: bool = False

    def validate(self) -> None:
        """Raises ConfigError for values the plant cannot use."""
        if not 0 < self.time_step <= MAX_TIME_STEP:
            raise ConfigError(f"station.plant.time_step must be in (0, {MAX_TIME_STEP}] s, "
                              f"got {self.time_step}")
        if self.actuation not in ACTUATION:
            raise ConfigError(f"station.plant.actuation must be one of {list(ACTUATION)}, "
                              f"got {self.actuation!r}")
        if self.discrete_contact_approximation not in CONTACT_APPROXIMATIONS:
            raise ConfigError(
                "station.plant.discrete_contact_approximation must be one of "
                f"{list(CONTACT_APPROXIMATIONS)}, got {self.discrete_contact_approximation!r}")
        if self.contact_model not in CONTACT_MODELS:
            raise ConfigError(f"station.plant.contact_model must be one of "
                              f"{list(CONTACT_MODELS)}, got {self.contact_model!r}")
        if self.actuation == "pd_in_plant" and self.discrete_contact_approximation == "tamsi":
            raise ConfigError("station.plant.actuation 'pd_in_plant' needs the SAP solver: "
                              "discrete_contact_approximation must be one of "
                              "['lagged', 'similar', 'sap'], got 'tamsi'")


@dataclass
class StationConfig:
    """Everything ``MakeStation`` needs besides the obstacles.

    A plain dataclass with list fields: loadable with
    ``pydrake.common.yaml.yaml_load_typed`` as part of a scenario.
    """

    # The workspace plane and the normalized <-> metres mapping.
    workspace: Workspace = field(default_factory=Workspace)
    # The MultibodyPlant: time step, contact approximation, actuation.
    plant: PlantConfig = field(default_factory=PlantConfig)
    # The tool stick on the flange, along the flange z axis (m, kg).  Its
    # radius is the only tool radius: the kinematic backend, the metrics
    # (planned hits) and A* use it in normalized units (Scenario.tool_radius).
    tool_length: float = 0.045
    tool_radius: float = 0.01
    tool_mass: float = 0.05
    # Tool start position, normalized units.  In a scenario, null (the
    # default there) starts at the last via point of the loop.
    initial_position: Optional[list[float]] = field(default_factory=lambda: [0.0, 0.0])
    controller: ControllerGains = field(default_factory=ControllerGains)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    tracking_stop: TrackingStopConfig = field(default_factory=TrackingStopConfig)
    scene: SceneConfig = field(default_factory=SceneConfig)

    def validate(self) -> None:
        """Raises ConfigError for values the station cannot use."""
        self.workspace.validate()
        self.plant.validate()
        for name in ("kp", "ki", "kd"):
            gains = getattr(self.controller, name)
            if len(gains) != 7 or min(gains) < 0:
                raise ConfigError(f"controller.{name} must be 7 numbers >= 0, got {gains}")
        if self.plant.actuation == "inverse_dynamics":
            self._check_explicit_feedback()
        if not (self.tool_length > 0 and self.tool_radius > 0 and self.tool_mass > 0):
            raise ConfigError("tool_length, tool_radius and tool_mass must be > 0")
        self.safety.validate()
        self.tracking_stop.validate()
        if self.tracker.ik_seed not in ("reference", "measured"):
            raise ConfigError(f"tracker.ik_seed must be 'reference' or 'measured', "
                              f"got {self.tracker.ik_seed!r}")
        if not self.tracker.update_period > 0:
            raise ConfigError(
                f"tracker.update_period must be > 0, got {self.tracker.update_period}")
        coordinates = 3 if self.workspace.depth > 0 else 2  # [x, y, z] in a 3-D box
        if self.initial_position is None or len(self.initial_position) != coordinates:
            raise ConfigError(f"initial_position must be [x, y{', z' * (coordinates == 3)}] "
                              f"in normalized units, got {self.initial_position}")
        if self.scene.obstacle_front >= self.tool_length - self.safety.margin:
            raise ConfigError(
                "scene.obstacle_front must be < tool_length - safety.margin, so that "
                "only the tool stick can reach an obstacle")

    def _check_explicit_feedback(self) -> None:
        """The inverse-dynamics feedback is explicit: the plant step holds the
        torque computed at its start.  With the model exact, each joint's error
        then follows v+ = v - h (kp e + kd v), e+ = e + h v+, stable only for
        h kd < 2 and h^2 kp < 4 - 2 h kd; we ask for half of both bounds
        (h kd < 1, h^2 kp < 1; the defaults give 0.3 and 0.0225 at 5 ms)."""
        h = self.plant.time_step
        kp, kd = max(self.controller.kp), max(self.controller.kd)
        if not (h * kd < 1.0 and h * h * kp < 1.0):
            raise ConfigError(
                "station.plant.time_step is too long for controller gains with "
                "actuation 'inverse_dynamics' (explicit feedback): need time_step * kd < 1 "
                f"and time_step^2 * kp < 1, got {h * kd:.3g} and {h * h * kp:.3g} "
                f"(time_step {h}, max kd {kd}, max kp {kp}); use a shorter step or "
                "actuation 'pd_in_plant'")
