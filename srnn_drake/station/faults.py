"""Joint faults applied to a running station: a joint that locks or loses range.

Only the simulated plant changes; the tracker's IK, the controller (both on the
control-only plant) and the network are not told (docs/faults.md).

- ``lock``: ``Joint::Lock`` on the simulation Context.  The discrete plant
  (SAP, the station's ``lagged`` approximation) then holds the joint's
  velocity at zero as a constraint; its actuator torque has no effect.
  ``Unlock`` ends it.  A Context parameter: nothing else changes.
- ``limit``: the SAP joint-limit constraint with the new range,
  ``Joint::set_position_limits`` on the simulation plant.  Limits are model
  data, not Context: the station of one run keeps them until the repair, which
  puts the model's own limits back.  A joint that is beyond the new range
  when the fault comes would be thrown back into it by the constraint (8.9
  rad/s measured for 0.1 rad); instead the bound starts where the joint is and
  follows it inward at every segment boundary until it reaches the stated
  bound (``Tighten``), so the fault never kicks the arm.

Call ``Apply`` and ``Tighten`` between ``AdvanceTo`` calls (the Drake backend
does so at segment boundaries).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, Diagram

from srnn_drake.core.timeline import JointFault


class JointFaults:
    """The arm joints of a built station, faultable in a running simulation."""

    def __init__(self, station: Diagram) -> None:
        """Finds the plant of ``station`` (a ``MakeStation``) and its revolute joints."""
        self._plant: MultibodyPlant = station.GetSubsystemByName("plant")
        plant = self._plant
        self._joints = {}
        for index in plant.GetJointIndices():
            joint = plant.get_joint(index)
            if joint.num_positions() == 1:
                self._joints[joint.name()] = joint
        self._model_limits = {name: (float(j.position_lower_limits()[0]),
                                     float(j.position_upper_limits()[0]))
                              for name, j in self._joints.items()}
        #: joint name -> (stated lower, stated upper, lower in force, upper in force).
        self._limits: dict[str, tuple[float, float, float, float]] = {}
        #: Every change made: time, joint, kind, the joint's position then (rad).
        self.log: list[dict] = []

    @property
    def model_limits(self) -> dict[str, tuple[float, float]]:
        """Joint name -> the model's own (lower, upper) limits (rad)."""
        return dict(self._model_limits)

    def Apply(self, context: Context, faults: Mapping[str, JointFault]) -> None:
        """Puts every joint as ``faults`` says (a joint not named is healthy), in the root
        ``context``."""
        plant_context = self._plant.GetMyMutableContextFromRoot(context)
        q = self._plant.GetPositions(plant_context)
        for name, joint in self._joints.items():
            fault = faults.get(name)
            kind = None if fault is None else fault.kind
            was = ("lock" if joint.is_locked(plant_context) else
                   "limit" if name in self._limits else None)
            if kind != was or (kind == "limit" and self._limits[name][:2]
                               != (float(fault.lower), float(fault.upper))):
                self.log.append({"time": float(context.get_time()), "joint": name,
                                 "kind": kind or "repaired",
                                 "position": float(q[joint.position_start()])})
            if kind == "lock":
                if not joint.is_locked(plant_context):
                    joint.Lock(plant_context)
            elif joint.is_locked(plant_context):
                joint.Unlock(plant_context)
            if kind == "limit":
                position = float(q[joint.position_start()])
                lower, upper = float(fault.lower), float(fault.upper)
                old = self._limits.get(name)
                if old is not None and old[:2] == (lower, upper):
                    continue  # the same fault, already in force
                self._limits[name] = (lower, upper, min(lower, position), max(upper, position))
                self._Set(name)
            elif name in self._limits:
                del self._limits[name]
                self._Set(name)

    def Tighten(self, context: Context) -> bool:
        """Moves each widened bound to the joint's position or the stated bound, whichever
        is tighter; True while a bound is still wider than stated."""
        plant_context = self._plant.GetMyContextFromRoot(context)
        q = self._plant.GetPositions(plant_context)
        widened = False
        for name, (lower, upper, low_now, high_now) in list(self._limits.items()):
            position = float(q[self._joints[name].position_start()])
            low = max(low_now, min(lower, position))
            high = min(high_now, max(upper, position))
            if (low, high) != (low_now, high_now):
                self._limits[name] = (lower, upper, low, high)
                self._Set(name)
            widened |= low < lower or high > upper
        return widened

    def LimitsInForce(self) -> dict[str, tuple[float, float]]:
        """Joint name -> the (lower, upper) range in force, for the joints with a limit fault."""
        return {name: (v[2], v[3]) for name, v in self._limits.items()}

    def _Set(self, name: str) -> None:
        low, high = (self._limits[name][2:] if name in self._limits
                     else self._model_limits[name])
        self._joints[name].set_position_limits(np.array([low]), np.array([high]))
