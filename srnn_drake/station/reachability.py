"""Ground truth for joint faults: which part of the board the faulty arm can still reach.

Computed offline, never seen by the network.  For a grid over the workspace
square, each point is

- *reachable* when an IK with the fault (the joint held at its locked value, or
  bounded by its new range) puts the tool tip within 0.5 mm of the point with
  the tool axis within 1 mrad of the plane normal (Drake's
  ``InverseKinematics``, solved from several seeds); the rest is the
  *unreachable set*;
- *tracked* when the station, which is not told, follows it anyway: the
  tracker's own (healthy) IK solution keeps the faulty joint inside its range
  (for a lock: within the tracking stop's bound of the locked value).

``inhibited_inside`` compares a learned map with it: the share of inhibited
neurons (the planner's own wall rule, ``veto_mask``) that lie in the
unreachable set.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve

from srnn_drake.core.lookahead import veto_mask
from srnn_drake.core.timeline import JointFault
from srnn_drake.station.config import StationConfig
from srnn_drake.station.station import TOOL_TIP_FRAME, MakeControlPlant, MakeIk

#: IK tolerances of the ground truth: tip position (m, per axis) and tool axis (rad).
POSITION_TOLERANCE = 5e-4
AXIS_TOLERANCE = 1e-3


@dataclass
class FaultMap:
    """Reachability of a grid of workspace points under one fault (rows y, columns x)."""

    fault: JointFault
    lock_value: float | None
    axis: np.ndarray         # (n,) grid coordinates, normalized units
    reachable: np.ndarray    # (n, n) bool: IK with the fault reaches it
    tracked: np.ndarray      # (n, n) bool: the station's healthy IK follows it anyway
    joint_range: tuple[float, float]  # the faulty joint's range (rad)

    def points(self) -> np.ndarray:
        """(n * n, 2) the grid points [x, y], row-major as ``reachable.ravel()``."""
        x, y = np.meshgrid(self.axis, self.axis)
        return np.column_stack([x.ravel(), y.ravel()])

    def reachable_at(self, positions: np.ndarray) -> np.ndarray:
        """(M,) bool: the nearest grid point of each position is reachable."""
        return self._lookup(self.reachable, positions)

    def tracked_at(self, positions: np.ndarray) -> np.ndarray:
        """(M,) bool: the nearest grid point of each position is tracked."""
        return self._lookup(self.tracked, positions)

    def _lookup(self, grid: np.ndarray, positions: np.ndarray) -> np.ndarray:
        positions = np.asarray(positions, float).reshape(-1, 2)
        ix = np.abs(positions[:, :1] - self.axis[None]).argmin(axis=1)
        iy = np.abs(positions[:, 1:] - self.axis[None]).argmin(axis=1)
        return grid[iy, ix]


def fault_map(config: StationConfig, fault: JointFault, lock_value: float | None = None,
              n: int = 31, seeds: int = 3) -> FaultMap:
    """The reachable and tracked parts of the board under ``fault`` (lock needs
    ``lock_value``, rad); ``seeds`` random starts (a fixed generator) beside the
    healthy IK solution and the nominal pose."""
    plant = MakeControlPlant(config)
    healthy = MakeIk(config, plant)
    joint = plant.GetJointByName(fault.joint)
    j = joint.position_start()
    if fault.kind == "lock":
        if lock_value is None:
            raise ValueError("a lock fault needs lock_value")
        low = high = float(lock_value)
    elif fault.kind == "limit":
        low, high = float(fault.lower), float(fault.upper)
    else:
        raise ValueError(f"no map for a fault of kind {fault.kind!r}")
    ws = config.workspace
    tip = plant.GetFrameByName(TOOL_TIP_FRAME)
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    rng = np.random.default_rng(0)
    extra = [rng.uniform(lower, upper) for _ in range(seeds)]
    axis = np.linspace(-1.0, 1.0, n)
    reachable = np.zeros((n, n), bool)
    tracked = np.zeros((n, n), bool)
    bound = config.tracking_stop.bound
    previous = None
    for iy, y in enumerate(axis):
        for ix, x in enumerate(axis):
            p_W = ws.to_world([x, y])
            q_healthy = healthy.solve(p_W, healthy.q_nominal, max_iterations=300).q
            slack = bound if fault.kind == "lock" else 0.0
            tracked[iy, ix] = low - slack <= q_healthy[j] <= high + slack
            starts = [q_healthy, healthy.q_nominal] + ([previous] if previous is not None
                                                       else []) + extra
            solution = _faulty_ik(plant, tip, ws.normal, p_W, j, low, high, starts)
            reachable[iy, ix] = solution is not None
            if solution is not None:
                previous = solution
    return FaultMap(fault, lock_value, axis, reachable, tracked, (low, high))


def _faulty_ik(plant, tip, normal, p_W, j, low, high, starts):
    """An IK solution with q_j in [low, high] from the first start that succeeds, or None."""
    for start in starts:
        ik = InverseKinematics(plant)
        q = ik.q()
        ik.AddPositionConstraint(tip, [0, 0, 0], plant.world_frame(),
                                 p_W - POSITION_TOLERANCE, p_W + POSITION_TOLERANCE)
        ik.AddAngleBetweenVectorsConstraint(tip, [0, 0, 1], plant.world_frame(),
                                            np.asarray(normal, float), 0.0, AXIS_TOLERANCE)
        ik.prog().AddBoundingBoxConstraint(low, high, q[j])
        seed = np.array(start, float)
        seed[j] = np.clip(seed[j], low, high)
        result = Solve(ik.prog(), seed)
        if result.is_success():
            return result.GetSolution(q)
    return None


def inhibited_inside(change: np.ndarray, positions: np.ndarray, unreachable: np.ndarray,
                     fraction: float = 0.5, arm: float = 0.5) -> dict:
    """How much of the learned inhibition lies in the unreachable set.

    ``change`` (K,): each neuron's mean incoming-weight change; ``positions``
    (K, 2); ``unreachable`` (K,) bool at those positions.  Inhibited neurons
    are the planner's walls (``veto_mask``: at most ``fraction`` of the most
    negative change, once that is below ``-arm`` nats).
    """
    inhibited = veto_mask(np.asarray(change, float), fraction, arm)
    count = int(inhibited.sum())
    inside = int((inhibited & np.asarray(unreachable, bool)).sum())
    return {"inhibited_neurons": count, "inhibited_inside": inside,
            "inhibited_inside_share": inside / count if count else None,
            "unreachable_neurons": int(np.sum(unreachable))}
