"""Damped least-squares inverse kinematics of the tool tip, tool axis held.

Used by the CartesianTracker (once per mental plan, never per millisecond) and
by the station to find its start pose.  Each solve iterates a damped
least-squares (Levenberg-style) step on the 5-D error (tip position, tool
axis direction) of the tool frame
to convergence, with a null-space pull towards a nominal configuration.  The
null-space term makes the solution a function of the target alone (not of the
seed history), so repeated laps produce the same joint paths.
"""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame, JacobianWrtVariable


#: The tolerances of the tracker's solves (one per plan row) and of the benchmark's
#: joint paths: the tip to a micrometre, the tool axis to 1e-5 rad, and the
#: null-space step to 1e-3 rad.  The null-space residual moves no point of the tool
#: (to first order), only where the elbow sits; 1e-3 instead of 1e-4 rad takes 3.1
#: instead of 4.5 iterations per row (60 s E1, 1218 solves) and repeated laps still
#: give the same joint path to about a milliradian.
TRACKING_TOLERANCES = {"position_tolerance": 1e-6, "orientation_tolerance": 1e-5,
                       "nullspace_tolerance": 1e-3}


def _max_abs(x: np.ndarray) -> float:
    """max |x| (the ufunc reduce: a third of ``np.abs(x).max()``'s call overhead)."""
    return np.maximum.reduce(np.abs(x))


@dataclass
class IkResult:
    """Outcome of one IK solve."""

    q: np.ndarray
    position_error: float  # |p_target - p_tool| (m)
    orientation_error: float  # angle between tool axis and target axis (rad)
    iterations: int
    converged: bool


class ToolIk:
    """Damped least-squares IK for a frame of a (control) plant.

    The object owns a scratch plant Context used only inside ``solve`` (a
    work buffer, not state: every solve starts by writing the positions).
    """

    def __init__(self, plant: MultibodyPlant, tool_frame: Frame,
                 R_WT: np.ndarray, q_nominal: np.ndarray, *,
                 damping: float = 1e-4, nullspace_gain: float = 0.8,
                 orientation_weight: float = 0.3, limit_margin: float = 0.0,
                 max_step: float = 0.2,
                 nullspace_weights: np.ndarray | None = None,
                 elbow_frame: Frame | None = None,
                 elbow_direction: np.ndarray | None = None,
                 elbow_gain: float = 1.0, limit_zone: float = 0.26,
                 limit_gain: float = 1.0) -> None:
        self._plant = plant
        self._context = plant.CreateDefaultContext()
        self._frame = tool_frame
        self._world = plant.world_frame()
        self._R_WT = RotationMatrix(np.asarray(R_WT, dtype=float))
        self._q_nominal = np.asarray(q_nominal, dtype=float).copy()
        self._damping2 = damping * damping
        self._k_null = nullspace_gain * (np.ones(plant.num_positions())
                                         if nullspace_weights is None
                                         else np.asarray(nullspace_weights, float))
        self._w_rot = orientation_weight
        self._lower = plant.GetPositionLowerLimits() + limit_margin
        self._upper = plant.GetPositionUpperLimits() - limit_margin
        self._max_step = max_step
        self._elbow = elbow_frame
        self._elbow_dir = (None if elbow_direction is None
                           else np.asarray(elbow_direction, float))
        self._k_elbow = elbow_gain
        # Inside limit_zone (rad) of a joint limit the null space pushes back
        # with limit_gain per radian of intrusion.
        self._zone_lo = self._lower + limit_zone
        self._zone_hi = self._upper - limit_zone
        self._k_limit = limit_gain
        self._eye5 = np.eye(5)
        self._z_goal = self._R_WT.matrix()[:, 2].copy()
        self._origin = np.zeros(3)

    @property
    def q_nominal(self) -> np.ndarray:
        """The configuration the null-space term pulls towards."""
        return self._q_nominal.copy()

    def position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) joint limits the solver clamps to."""
        return self._lower.copy(), self._upper.copy()

    def set_nominal(self, q_nominal: np.ndarray) -> None:
        """Changes the null-space target (used once, after finding it)."""
        self._q_nominal = np.asarray(q_nominal, dtype=float).copy()

    def tool_pose(self, q: np.ndarray) -> RigidTransform:
        """X_WT of the tool frame at positions q."""
        self._plant.SetPositions(self._context, q)
        return self._frame.CalcPoseInWorld(self._context)

    def solve(self, p_W: np.ndarray, q_seed: np.ndarray, *,
              position_tolerance: float = 1e-7,
              orientation_tolerance: float = 1e-6,
              nullspace_tolerance: float = 1e-5,
              max_iterations: int = 100) -> IkResult:
        """Joint positions putting the tool tip at ``p_W``, tool axis held.

        The task is 5-D: the tip position (3) and the direction of the tool
        z axis (2).  Roll about the tool's own axis is left free (the stick
        is rotationally symmetric) and goes to the null space with the rest
        of the redundancy; without that freedom the wrist has to wind q5/q7
        far round to keep the roll and the solution branch-hops.
        """
        p_W = np.asarray(p_W, dtype=float)
        q = np.clip(np.asarray(q_seed, dtype=float), self._lower, self._upper)
        z_goal = self._z_goal
        e = np.zeros(5)
        J = np.zeros((5, q.shape[0]))
        rhs = np.zeros((5, 2))
        plant, ctx, frame, world = self._plant, self._context, self._frame, self._world
        origin, kqdot = self._origin, JacobianWrtVariable.kQDot
        lower, upper, k_null, w_rot = self._lower, self._upper, self._k_null, self._w_rot
        reg = self._damping2 * self._eye5
        it = 0
        pos_err = rot_err = np.inf
        for it in range(1, max_iterations + 1):
            plant.SetPositions(ctx, q)
            X = frame.CalcPoseInWorld(ctx)
            R = X.rotation().matrix()
            e[2:] = p_W - X.translation()
            # z x z_goal: the rotation taking the tool axis to the goal axis
            # (written out: np.cross costs ~40 us per call in numpy 2).
            z = R[:, 2]
            axis_err = np.array([z[1] * z_goal[2] - z[2] * z_goal[1],
                                 z[2] * z_goal[0] - z[0] * z_goal[2],
                                 z[0] * z_goal[1] - z[1] * z_goal[0]])
            pos_err = math.sqrt(e[2] * e[2] + e[3] * e[3] + e[4] * e[4])
            rot_err = math.asin(min(1.0, math.sqrt(axis_err @ axis_err)))
            if z @ z_goal < 0:
                rot_err = math.pi - rot_err
                axis_err = R[:, 0]  # pointing backwards: turn about any normal
            Js = plant.CalcJacobianSpatialVelocity(ctx, kqdot, frame, origin, world, world)
            # Angular rows perpendicular to the tool axis (2), weighted.
            J[:2] = w_rot * (R[:, :2].T @ Js[:3])
            e[:2] = w_rot * (R[:, :2].T @ axis_err)
            J[2:] = Js[3:]
            dq_null = k_null * (self._q_nominal - q)
            if self._elbow is not None:
                # Swivel the elbow towards elbow_direction (gradient of e . r).
                Je = plant.CalcJacobianTranslationalVelocity(
                    ctx, kqdot, self._elbow, origin, world, world)
                dq_null += self._k_elbow * (Je.T @ self._elbow_dir)
            # = max(zone_lo - q, 0) - max(q - zone_hi, 0), exactly.
            dq_null += self._k_limit * (np.clip(q, self._zone_lo, self._zone_hi) - q)
            # One solve for the task step and the null-space projection.  The
            # damping is tiny (default 1e-4): the elbow objective's gradient
            # never vanishes, and a damped projector leaks damping^2 /
            # sigma^2 of it into the task.
            rhs[:, 0] = e
            rhs[:, 1] = J @ dq_null
            sol = np.linalg.solve(J @ J.T + reg, rhs)
            dq_null -= J.T @ sol[:, 1]
            if (pos_err < position_tolerance and rot_err < orientation_tolerance
                    and _max_abs(dq_null) < nullspace_tolerance):
                break
            dq = J.T @ sol[:, 0] + dq_null
            step = _max_abs(dq)
            if step > self._max_step:
                dq *= self._max_step / step
            q = np.minimum(np.maximum(q + dq, lower), upper)
        converged = pos_err < max(position_tolerance, 1e-6) and rot_err < 1e-4
        return IkResult(q=q, position_error=pos_err, orientation_error=rot_err,
                        iterations=it, converged=bool(converged))
