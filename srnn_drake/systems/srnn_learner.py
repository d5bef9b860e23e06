"""SrnnLearner: owns the recurrent weights and learns from every executed segment."""

from __future__ import annotations

import time
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem, State

from srnn_drake.core.experience import Experience
from srnn_drake.core.plan import MentalPlan, plan_from_vector, plan_to_vector
from srnn_drake.core.rng import segment_seed
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.timing import SegmentClock
from srnn_drake.core.weights import BandedWeights


class SrnnLearner(LeafSystem):
    """Samples the executed tool path at the plan's steps and applies the CD update.

    .. pydrake_system::

        name: SrnnLearner
        input_ports:
        - mental_plan
        - tool_position
        - stop_time
        output_ports:
        - weights
        - experience

    One unrestricted update at every plan step (the segment clock's grid)
    records the tool position into the row of the running segment; at a
    segment boundary the same update first closes the segment that ends:
    row T is the tool now (also row 0 of the next segment, one sample), and
    the plan (latched just after the segment started) is compared with the
    executed rows (the stop step comes from the safety stop's ``stop_time``)
    to update the weights (abstract state, on the ``weights`` port for the
    planner: a dense array or ``BandedWeights``, as
    ``network.weight_storage`` selects; each update replaces the value by an
    updated copy). With learning disabled the dissonance is still computed
    and logged. ``experience`` is the last closed segment.
    """

    _LATCH_DELAY = 0.001

    def __init__(self, srnn: Srnn, initial_weights: np.ndarray | BandedWeights,
                 seed: np.random.SeedSequence, clock: SegmentClock) -> None:
        super().__init__()
        self._srnn = srnn
        self._seed = seed
        self._clock = clock
        self._steps = clock.steps
        self._plan_in = self.DeclareAbstractInputPort(
            "mental_plan", AbstractValue.Make(MentalPlan(np.zeros((2, 2)))))
        self._tool = self.DeclareVectorInputPort("tool_position", 2)
        self._stop_time = self.DeclareVectorInputPort("stop_time", 1)
        self._weights = self.DeclareAbstractState(AbstractValue.Make(initial_weights.copy()))
        # The executing plan as discrete state: abstract state is copied at every step.
        self._current = self.DeclareDiscreteState(
            plan_to_vector(MentalPlan(np.zeros((self._steps + 1, 2)))))
        self._experience = self.DeclareAbstractState(AbstractValue.Make(Experience()))
        self._rows = self.DeclareDiscreteState(np.zeros(2 * (self._steps + 1)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(clock.step_duration, 0.0, self._Step)
        # The planner makes plan i before segment i starts; it is latched just
        # after the start, when the planner's output is certainly plan i.
        self.DeclarePeriodicUnrestrictedUpdateEvent(clock.segment_duration, self._LATCH_DELAY,
                                                    self._Latch)
        self.DeclareStateOutputPort("weights", self._weights)
        self.DeclareStateOutputPort("experience", self._experience)

    def SetWeights(self, context: Context, weights: np.ndarray | BandedWeights) -> None:
        """Between ``AdvanceTo`` calls (live mode's reset): the recurrent weights in the
        root ``context`` become a copy of ``weights`` (e.g. ``Srnn.initial_weights()``)."""
        mine = self.GetMyMutableContextFromRoot(context)
        mine.get_mutable_abstract_state(self._weights).set_value(weights.copy())

    def _Latch(self, context: Context, state: State) -> None:
        state.get_mutable_discrete_state(self._current).set_value(
            plan_to_vector(self._plan_in.Eval(context)))

    def _Step(self, context: Context, state: State) -> None:
        segment, row = divmod(self._clock.step_at(context.get_time()), self._steps)
        tool = self._tool.Eval(context)
        rows = context.get_discrete_state(self._rows).get_value().copy()
        if row == 0 and segment > 0:
            rows[-2:] = tool
            self._Learn(context, state, segment - 1, rows.reshape(-1, 2).copy())
        rows[2 * row:2 * row + 2] = tool
        state.get_mutable_discrete_state(self._rows).set_value(rows)

    def _Learn(self, context: Context, state: State, segment: int,
               executed: np.ndarray) -> None:
        plan = plan_from_vector(context.get_discrete_state(self._current).get_value())
        stop = float(self._stop_time.Eval(context)[0])
        stop_step = self._clock.stop_step(stop, segment)
        rng = np.random.default_rng(segment_seed(self._seed, segment))
        tic = time.perf_counter()
        result = self._srnn.learn(plan.positions, executed, rng, stop_step)
        weights = context.get_abstract_state(self._weights).get_value()
        if result.change.nnz:
            weights = weights.copy()
            result.change.apply(weights)
            state.get_mutable_abstract_state(self._weights).set_value(weights)
        seconds = time.perf_counter() - tic
        state.get_mutable_abstract_state(self._experience).set_value(Experience(
            segment=segment, plan=plan.positions, executed=executed,
            alpha=result.alpha, stop_step=stop_step,
            stop_time=None if stop_step is None else stop,
            weight_change_nnz=result.change.nnz,
            weight_change_sum=float(result.change.delta.sum()), learn_seconds=seconds))
