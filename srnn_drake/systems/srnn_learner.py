"""SrnnLearner: owns the recurrent weights and learns from every executed segment."""

from __future__ import annotations

import time
import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, LeafSystem, State

from srnn_drake.core.experience import Experience
from srnn_drake.core.learning import WeightChange
from srnn_drake.core.lifelong import relax_while_stalled, stall_retention, tracking_reopening
from srnn_drake.core.plan import MentalPlan, plan_from_vector, plan_to_vector
from srnn_drake.core.rng import segment_seed
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.task import last_reach
from srnn_drake.core.timing import SegmentClock
from srnn_drake.core.weights import BandedWeights


class _Shared:
    """A state value the learner never changes in place (it stores a changed copy
    instead), so Drake's copy of the state before every unrestricted update can
    share it: the 225 x 225 weights were copied 20 times per second otherwise."""

    __slots__ = ("value",)

    def __init__(self, value) -> None:
        self.value = value

    def __deepcopy__(self, memo: dict) -> "_Shared":
        return self


class SrnnLearner(LeafSystem):
    """Samples the executed tool path at the plan's steps and applies the CD update.

    .. pydrake_system::

        name: SrnnLearner
        input_ports:
        - mental_plan
        - tool_position
        - stop_time
        - task (optional)
        - tracking_stop_time (with tracking_stops=True only)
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
    and logged. ``experience`` is the last closed segment; :meth:`Stops` the
    stop positions experienced (the saved model's first).

    Lifelong forgetting (``learner.forget_rate`` > 0, core/lifelong.py) and the
    task-outcome restoration (``learner.outcome_rate`` > 0)
    follows the CD update of each closed segment, as on the kinematic
    backend: the stall is the time since the ``task`` ([active, reached,
    activated at, skipped]) last counted a reached via point, the stop memory
    (``stops``: the saved model's, then every stop position experienced) is
    abstract state, and the active via point is the goal. Off, the task is
    not read and the run is the default's bit for bit.

    With ``tracking_stops`` (a station with a TrackingStop, docs/faults.md) a
    segment whose stop was a tracking stop (its ``stop_time`` equals the
    ``tracking_stop_time`` input) learns with ``learner.tracking_model_reach``
    in place of ``model_reach``; with ``reopen_tracking`` too, its change is
    also summed apart, as abstract state, and undone while the task stalls
    (``core/lifelong.tracking_reopening``); with ``learner.tracking_reopen_clock:
    tracking_stop`` the stall counts from the later of the last reached via point
    and the last tracking stop.

    With ``learn_before`` (``learner.learn_stopped: before_plan``, the default in
    a 3-D box) a segment that has stopped by ``learn_before`` + 1 ms before its
    end is learned then, so that the planner's next plan, made ``learn_before``
    before the end, reads weights that know the stop.
    """

    _LATCH_DELAY = 0.001

    def __init__(self, srnn: Srnn, initial_weights: np.ndarray | BandedWeights,
                 seed: np.random.SeedSequence, clock: SegmentClock,
                 stops: np.ndarray | None = None, tracking_stops: bool = False,
                 reopen_tracking: bool = False, learn_before: float | None = None) -> None:
        """Args:
            stops: (M, D) stop positions experienced before this run (a saved model's);
                D = 2, or 3 in a 3-D box (the grid's ``dim``).
            tracking_stops: the station has a tracking stop: read ``tracking_stop_time``
                and learn a segment that ended in one with ``learner.tracking_model_reach``.
            reopen_tracking: keep what tracking stops taught apart and undo it while
                the task stalls (needs ``tracking_stops`` and the outcome restoration,
                ``outcome_rate`` > 0).
            learn_before: learn a stopped segment this long (s) before it ends, just
                before the planner's lead (``learner.learn_stopped: before_plan``); its
                rows after that are the held tool's. None: every segment at its end.
        """
        super().__init__()
        self._srnn = srnn
        self._prior = srnn.relaxation_prior()
        self._seed = seed
        self._clock = clock
        self._steps = clock.steps
        d = self._dim = srnn.grid.dim
        self._plan_in = self.DeclareAbstractInputPort(
            "mental_plan", AbstractValue.Make(MentalPlan(np.zeros((2, 2)))))
        self._tool = self.DeclareVectorInputPort("tool_position", d)
        self._stop_time = self.DeclareVectorInputPort("stop_time", 1)
        self._task = self.DeclareVectorInputPort("task", 4)
        self._weights = self.DeclareAbstractState(
            AbstractValue.Make(_Shared(initial_weights.copy())))
        # The executing plan as discrete state: abstract state is copied at every step.
        self._current = self.DeclareDiscreteState(
            plan_to_vector(MentalPlan(np.zeros((self._steps + 1, d)))))
        self._experience = self.DeclareAbstractState(AbstractValue.Make(Experience()))
        self._rows = self.DeclareDiscreteState(np.zeros(d * (self._steps + 1)))
        self._stops = self.DeclareAbstractState(AbstractValue.Make(_Shared(
            np.zeros((0, d)) if stops is None else np.asarray(stops, float).reshape(-1, d))))
        # [via points reached so far, time of the last one (s)]
        self._progress = self.DeclareDiscreteState([0.0, 0.0])
        self._tracking_time = self._tracking = self._tracked_at = None
        if reopen_tracking and not tracking_stops:
            raise ValueError("reopen_tracking needs tracking_stops")
        if tracking_stops:
            self._tracking_time = self.DeclareVectorInputPort("tracking_stop_time", 1)
        if reopen_tracking:
            self._tracking = self.DeclareAbstractState(AbstractValue.Make(_Shared(
                WeightChange.empty(srnn.grid.size))))
            # [time of the last tracking stop (s)]
            self._tracked_at = self.DeclareDiscreteState([0.0])
        self.DeclarePeriodicUnrestrictedUpdateEvent(clock.step_duration, 0.0, self._Step)
        if learn_before is not None:
            self.DeclarePeriodicUnrestrictedUpdateEvent(
                clock.segment_duration,
                clock.segment_duration - learn_before - self._LATCH_DELAY, self._LearnStopped)
        # The planner makes plan i before segment i starts; it is latched just
        # after the start, when the planner's output is certainly plan i.
        self.DeclarePeriodicUnrestrictedUpdateEvent(clock.segment_duration, self._LATCH_DELAY,
                                                    self._Latch)
        self.DeclareAbstractOutputPort(
            "weights", lambda: AbstractValue.Make(initial_weights.copy()), self._CalcWeights,
            prerequisites_of_calc={self.abstract_state_ticket(self._weights)})
        self.DeclareStateOutputPort("experience", self._experience)

    def SetWeights(self, context: Context, weights: np.ndarray | BandedWeights) -> None:
        """Between ``AdvanceTo`` calls (live mode's reset): the recurrent weights in the
        root ``context`` become a copy of ``weights`` (e.g. ``Srnn.initial_weights()``)."""
        mine = self.GetMyMutableContextFromRoot(context)
        mine.get_mutable_abstract_state(self._weights).set_value(_Shared(weights.copy()))

    def TrackingEvidence(self, context: Context) -> WeightChange | None:
        """What tracking stops taught and is not undone yet (None without
        ``reopen_tracking``)."""
        if self._tracking is None:
            return None
        return context.get_abstract_state(self._tracking).get_value().value

    def Stops(self, context: Context) -> np.ndarray:
        """(M, D) stop positions experienced (the saved model's first), in ``context``."""
        return context.get_abstract_state(self._stops).get_value().value.copy()

    def _CalcWeights(self, context: Context, output: AbstractValue) -> None:
        output.set_value(context.get_abstract_state(self._weights).get_value().value)

    def _Latch(self, context: Context, state: State) -> None:
        state.get_mutable_discrete_state(self._current).set_value(
            plan_to_vector(self._plan_in.Eval(context)))

    def _Step(self, context: Context, state: State) -> None:
        segment, row = divmod(self._clock.step_at(context.get_time()), self._steps)
        d = self._dim
        tool = self._tool.Eval(context)
        rows = context.get_discrete_state(self._rows).get_value().copy()
        if row == 0 and segment > 0:
            rows[-d:] = tool
            # A stopped segment may have been learned already (``learn_before``).
            if context.get_abstract_state(self._experience).get_value().segment != segment - 1:
                self._Learn(context, state, segment - 1, rows.reshape(-1, d).copy())
        rows[d * row:d * (row + 1)] = tool
        state.get_mutable_discrete_state(self._rows).set_value(rows)
        if self._prior is not None and self._task.HasValue(context):
            seen, last = context.get_discrete_state(self._progress).get_value()
            progress = last_reach(seen, last, self._task.Eval(context))
            if progress != (seen, last):
                state.get_mutable_discrete_state(self._progress).set_value(progress)

    def _LearnStopped(self, context: Context, state: State) -> None:
        """Just before the next plan: a segment already stopped is learned now, its rows
        not yet recorded being the held tool's position (``learn_before``)."""
        t = context.get_time()
        segment = self._clock.segment_at(t)
        if self._clock.stop_step(float(self._stop_time.Eval(context)[0]), segment) is None:
            return
        d = self._dim
        row = int(np.floor((t - self._clock.segment_start(segment))
                           / self._clock.step_duration + 1e-9))
        rows = context.get_discrete_state(self._rows).get_value().copy()
        rows[d * (row + 1):] = np.tile(self._tool.Eval(context), self._steps - row)
        self._Learn(context, state, segment, rows.reshape(-1, d))

    def _Learn(self, context: Context, state: State, segment: int,
               executed: np.ndarray) -> None:
        plan = plan_from_vector(context.get_discrete_state(self._current).get_value(),
                                self._dim)
        stop = float(self._stop_time.Eval(context)[0])
        stop_step = self._clock.stop_step(stop, segment)
        rng = np.random.default_rng(segment_seed(self._seed, segment))
        tic = time.perf_counter()
        stops = context.get_abstract_state(self._stops).get_value().value
        tracked = (stop_step is not None and self._tracking_time is not None
                   and float(self._tracking_time.Eval(context)[0]) == stop)
        result = self._srnn.learn(plan.positions, executed, rng, stop_step, stops, tracked)
        weights = context.get_abstract_state(self._weights).get_value().value
        if result.change.nnz:
            weights = weights.copy()
            result.change.apply(weights)
            state.get_mutable_abstract_state(self._weights).set_value(_Shared(weights))
        if stop_step is not None:  # kept with forgetting off too: model.npz carries it
            stops = np.vstack([stops, executed[stop_step]])
            state.get_mutable_abstract_state(self._stops).set_value(_Shared(stops))
        if self._tracking is not None:
            weights = self._Reopen(context, state, weights, result.change, tracked, stop,
                                   stops)
        if self._prior is not None:
            self._Forget(context, state, weights, stops)
        seconds = time.perf_counter() - tic
        state.get_mutable_abstract_state(self._experience).set_value(Experience(
            segment=segment, plan=plan.positions, executed=executed,
            alpha=result.alpha, stop_step=stop_step,
            stop_time=None if stop_step is None else stop,
            weight_change_nnz=result.change.nnz,
            weight_change_sum=float(result.change.delta.sum()), learn_seconds=seconds))

    def _Stall(self, context: Context) -> tuple[float, np.ndarray]:
        """(seconds since a via point was last reached, the active via point)."""
        reached_at = context.get_discrete_state(self._progress).GetAtIndex(1)
        via = int(self._task.Eval(context)[0]) if self._task.HasValue(context) else 0
        return context.get_time() - reached_at, self._srnn.via_points[via]

    def _Reopen(self, context: Context, state: State, weights: np.ndarray | BandedWeights,
                change: WeightChange, tracked: bool, stop: float,
                stops: np.ndarray) -> np.ndarray | BandedWeights:
        """Adds this segment's ``change`` to the tracking evidence if its stop was a
        tracking stop (``tracked``, at ``stop``), then undoes this segment's share of the evidence (while the task
        stalls) and scales what is left as ``_Forget`` will relax the weights.  Returns
        the weights after the reopening."""
        evidence = context.get_abstract_state(self._tracking).get_value().value
        tracked_at = context.get_discrete_state(self._tracked_at).GetAtIndex(0)
        if tracked:
            tracked_at = stop
            state.get_mutable_discrete_state(self._tracked_at).SetAtIndex(0, stop)
            if change.nnz:
                evidence = WeightChange.from_pairs(
                    np.concatenate([evidence.pre, change.pre]),
                    np.concatenate([evidence.post, change.post]),
                    np.concatenate([evidence.delta, change.delta]), evidence.size)
        stalled_for, goal = self._Stall(context)
        quiet_for = stalled_for
        if self._srnn.learner.tracking_reopen_clock == "tracking_stop":
            quiet_for = min(stalled_for, context.get_time() - tracked_at)
        reopen, evidence = tracking_reopening(evidence, self._srnn.learner, quiet_for)
        if reopen.nnz:
            weights = weights.copy()
            reopen.apply(weights)
            state.get_mutable_abstract_state(self._weights).set_value(_Shared(weights))
        if self._prior is not None and evidence.nnz:
            retained = stall_retention(self._srnn.grid, self._srnn.learner, stops,
                                       stalled_for, goal)[evidence.post]
            if np.any(retained < 1.0):
                evidence = WeightChange(evidence.pre, evidence.post,
                                        retained * evidence.delta, evidence.size)
        state.get_mutable_abstract_state(self._tracking).set_value(_Shared(evidence))
        return weights

    def _Forget(self, context: Context, state: State, weights: np.ndarray | BandedWeights,
                stops: np.ndarray) -> None:
        """This segment's progress-gated forgetting and outcome restoration, after its CD
        update (``weights``), sparing the neurons near ``stops``."""
        stalled_for, goal = self._Stall(context)
        relaxed = relax_while_stalled(weights, self._prior, self._srnn.grid,
                                      self._srnn.learner, stops, stalled_for, goal)
        if relaxed is not weights:
            state.get_mutable_abstract_state(self._weights).set_value(_Shared(relaxed))
