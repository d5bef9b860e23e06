"""ToolPosition: the tool tip in the workspace plane, from the arm's state."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame
from pydrake.systems.framework import BasicVector, Context, LeafSystem

from srnn_drake.core.workspace import Workspace


class ToolPosition(LeafSystem):
    """Forward kinematics of the tool tip, in metres and in normalized units.

    .. pydrake_system::

        name: ToolPosition
        input_ports:
        - arm_state
        output_ports:
        - tool_position
        - tool_position_W

    ``tool_position`` (2) is the tip projected into the workspace plane in
    normalized units (what the learner and the task see), or in a 3-D box
    (``workspace.depth`` > 0) the tip's (u, v, w), w along the normal
    (``Workspace.to_normalized(p, dim=3)``); ``tool_position_W``
    (3) is the tip in the world frame (m).  Both are computed only when
    pulled (loggers, the learner), never per step unless someone asks.
    """

    def __init__(self, plant: MultibodyPlant, tool_frame: Frame,
                 workspace: Workspace) -> None:
        super().__init__()
        self._plant = plant
        # Scratch context for kinematics: overwritten before every use.
        self._plant_context = plant.CreateDefaultContext()
        self._frame = tool_frame
        self._workspace = workspace
        # Workspace.to_normalized, with its constants computed once (the
        # same operations in the same order: bit-identical, ~3x cheaper).
        self._center = np.asarray(workspace.center, float)
        dim = self._dim = 3 if workspace.depth > 0 else 2
        self._basis = workspace.basis3() if dim == 3 else workspace.basis()
        self._half_size = workspace.half_size
        n = plant.num_positions()
        self._n = n
        self._arm_state = self.DeclareVectorInputPort("arm_state", 2 * n)
        prereqs = {self._arm_state.ticket()}
        self.DeclareVectorOutputPort("tool_position", dim, self.CalcToolPosition,
                                     prerequisites_of_calc=prereqs)
        self.DeclareVectorOutputPort("tool_position_W", 3, self.CalcToolPositionW,
                                     prerequisites_of_calc=prereqs)

    def _TipAt(self, q: np.ndarray) -> np.ndarray:
        self._plant.SetPositions(self._plant_context, q)
        return self._frame.CalcPoseInWorld(self._plant_context).translation()

    def _TipW(self, context: Context) -> np.ndarray:
        return self._TipAt(self._arm_state.Eval(context)[:self._n])

    def _Normalized(self, p_W: np.ndarray) -> np.ndarray:
        return (p_W - self._center) @ self._basis / self._half_size

    def CalcToolPosition(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._Normalized(self._TipW(context)))

    def Positions(self, arm_states: np.ndarray) -> np.ndarray:
        """``tool_position`` for each row of ``arm_states`` ((N, 2n) -> (N, 2 or 3)), the
        same numbers the port gives; for logs of the arm state read after a run
        (cheaper than pulling the port at every sample during it)."""
        states = np.asarray(arm_states, dtype=float).reshape(-1, 2 * self._n)
        return np.array([self._Normalized(self._TipAt(x[:self._n])) for x in states]
                        ).reshape(-1, self._dim)

    def CalcToolPositionW(self, context: Context, output: BasicVector) -> None:
        output.SetFromVector(self._TipW(context))
