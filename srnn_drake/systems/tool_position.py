"""ToolPosition: the tool tip in the workspace plane, from the plant's body poses."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from srnn_drake.core.workspace import Workspace


class ToolPosition(LeafSystem):
    """The tool tip, in metres and in normalized units, from the body poses.

    .. pydrake_system::

        name: ToolPosition
        input_ports:
        - body_poses
        output_ports:
        - tool_position
        - tool_position_W

    ``body_poses`` is the simulation plant's ``body_poses`` output: the plant
    computes its kinematics once per step in C++, so the tip costs one pose
    product here instead of a second forward kinematics in Python.
    ``tool_position`` (2) is the tip projected into the workspace plane in
    normalized units (what the learner and the task see); ``tool_position_W``
    (3) is the tip in the world frame (m).  Both are computed only when
    pulled (loggers, the learner), never per step unless someone asks.
    """

    def __init__(self, tool_frame: Frame, workspace: Workspace) -> None:
        super().__init__()
        # The tip as a fixed offset on its body (tool_frame belongs to the
        # plant whose body poses arrive on the input).
        self._body = int(tool_frame.body().index())
        self._p_BT = tool_frame.GetFixedPoseInBodyFrame().translation().copy()
        # Workspace.to_normalized, with its constants computed once (the
        # same operations in the same order: bit-identical, ~3x cheaper).
        self._center = np.asarray(workspace.center, float)
        self._basis = workspace.basis()
        self._half_size = workspace.half_size
        self._poses = self.DeclareAbstractInputPort(
            "body_poses", AbstractValue.Make([RigidTransform()]))
        prereqs = {self._poses.ticket()}
        self.DeclareVectorOutputPort("tool_position", 2, self.CalcToolPosition,
                                     prerequisites_of_calc=prereqs)
        self.DeclareVectorOutputPort("tool_position_W", 3, self.CalcToolPositionW,
                                     prerequisites_of_calc=prereqs)

    def _TipW(self, context: Context) -> np.ndarray:
        return self._poses.Eval(context)[self._body] @ self._p_BT

    def CalcToolPosition(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector((self._TipW(context) - self._center) @ self._basis
                             / self._half_size)

    def CalcToolPositionW(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._TipW(context))
