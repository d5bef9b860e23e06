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


def via_disc_max(config: StationConfig, joint: str, via_points: np.ndarray,
                 tolerance: float, rings: int = 6, spokes: int = 24) -> list[float]:
    """The largest position (rad) of ``joint`` the healthy IK needs inside each via
    point's tolerance disc (the rule behind e4_limit's bound)."""
    plant = MakeControlPlant(config)
    ik = MakeIk(config, plant)
    j = plant.GetJointByName(joint).position_start()
    out = []
    for via in np.asarray(via_points, float).reshape(-1, 2):
        worst = -np.inf
        for r in np.linspace(0.0, tolerance, rings):
            for a in np.linspace(0.0, 2 * np.pi, spokes, endpoint=False):
                p = via + r * np.array([np.cos(a), np.sin(a)])
                q = ik.solve(config.workspace.to_world(p), ik.q_nominal, max_iterations=300).q
                worst = max(worst, float(q[j]))
        out.append(worst)
    return out


def main(argv: list[str] | None = None) -> int:
    """``python -m srnn_drake.station.reachability``: the map of a packaged fault."""
    import argparse

    from srnn_drake.scenario import load_scenario

    parser = argparse.ArgumentParser(
        prog="python -m srnn_drake.station.reachability",
        description="The part of the board a packaged joint fault leaves reachable "
                    "(IK with the fault, tool axis held) and the part the unmodified "
                    "station still tracks; '#' unreachable, '+' reachable but not "
                    "tracked, '.' both.")
    parser.add_argument("--scenario", default="e4_limit")
    parser.add_argument("--lock-value", type=float, default=None,
                        help="a lock fault's joint position (rad; default: the nominal pose's)")
    parser.add_argument("--points", type=int, default=31, help="grid side (default 31)")
    parser.add_argument("--out", default=None, help="also save the maps to this .npz")
    args = parser.parse_args(argv)
    scenario = load_scenario(scenario_name=args.scenario)
    timeline = scenario.timeline()
    fault_time = timeline.first_fault_time()
    if fault_time is None:
        parser.error(f"scenario {args.scenario} has no joint fault")
    fault = next(iter(timeline.faults_at(fault_time).values()))
    config = scenario.station_config()
    lock = args.lock_value
    if fault.kind == "lock" and lock is None:
        plant = MakeControlPlant(config)
        lock = float(MakeIk(config, plant).q_nominal[
            plant.GetJointByName(fault.joint).position_start()])
    result = fault_map(config, fault, lock, n=args.points)
    print(f"{args.scenario}: {fault}" + ("" if lock is None else f", locked at {lock:.4f} rad"))
    print(f"unreachable share {1 - result.reachable.mean():.3f}, untracked share "
          f"{1 - result.tracked.mean():.3f}")
    print("max position of the joint needed in each via point's tolerance disc (rad):",
          [round(v, 4) for v in via_disc_max(config, fault.joint, np.array(scenario.via_points),
                                             scenario.via_tolerance)])
    for iy in range(args.points - 1, -1, -1):
        print("".join("#" if not r else "+" if not t else "."
                      for r, t in zip(result.reachable[iy], result.tracked[iy])))
    if args.out:
        np.savez(args.out, axis=result.axis, reachable=result.reachable, tracked=result.tracked)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
