"""CartesianTracker: a mental plan (normalized tool path) -> desired joint state.

When a new plan arrives, an event solves damped least-squares IK for every
plan row (tool position in the workspace plane, tool orientation held) and
stores a C2 cubic joint trajectory in the Context.  The 1 kHz output ports
only evaluate that stored polynomial: no IK runs per millisecond.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem, State
from pydrake.trajectories import PiecewisePolynomial

from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.workspace import Workspace
from srnn_drake.station.ik import TRACKING_TOLERANCES, ToolIk


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


@dataclass(frozen=True)
class JointSegment:
    """A joint trajectory q(t) valid on [start, end]; held at q(end) after.

    ``breaks`` (m + 1,) and ``coefficients`` (m, 4, n) hold the same cubics
    as ``trajectory`` in numpy form (q = c0 + c1 tau + c2 tau^2 + c3 tau^3),
    so that the 200 Hz sampling costs a few numpy operations instead of
    three PiecewisePolynomial calls.
    """

    trajectory: PiecewisePolynomial
    start: float
    end: float
    breaks: tuple[float, ...]
    coefficients: np.ndarray

    @staticmethod
    def FromTrajectory(trajectory: PiecewisePolynomial) -> "JointSegment":
        """Wraps a piecewise cubic; the coefficients come from its Hermite data."""
        breaks = list(map(float, trajectory.get_segment_times()))
        q = np.column_stack([trajectory.value(t)[:, 0] for t in breaks])
        v = np.column_stack([trajectory.EvalDerivative(t, 1)[:, 0] for t in breaks])
        h = np.diff(breaks)[:, None]
        breaks = tuple(breaks)
        q0, q1, v0, v1 = q[:, :-1].T, q[:, 1:].T, v[:, :-1].T, v[:, 1:].T
        c2 = (3 * (q1 - q0) / h - 2 * v0 - v1) / h
        c3 = (2 * (q0 - q1) / h + v0 + v1) / h ** 2
        coefficients = np.stack([q0, v0, c2, c3], axis=1)
        coefficients.flags.writeable = False
        return JointSegment(trajectory, float(breaks[0]), float(breaks[-1]), breaks,
                            coefficients)

    def Sample(self, t: float) -> np.ndarray:
        """(3, n) rows q, v, a at t in [start, end]."""
        breaks = self.breaks
        k = min(max(bisect.bisect_right(breaks, t) - 1, 0), len(self.coefficients) - 1)
        tau = t - breaks[k]
        tau2 = tau * tau
        basis = np.array([[1.0, tau, tau2, tau2 * tau],
                          [0.0, 1.0, 2.0 * tau, 3.0 * tau2],
                          [0.0, 0.0, 2.0, 6.0 * tau]])
        return basis @ self.coefficients[k]


@dataclass(frozen=True)
class TrackerMemory:
    """The tracker's abstract state.  Immutable: events build a new one.

    Because nothing ever mutates it, copying is sharing (``__deepcopy__``
    returns self); this keeps the per-update State copy of the periodic event
    cheap.  Exactly one of ``hold_q`` and ``segments`` is in use: holding
    (after a stop, or before the first plan) or following segments.
    """

    hold_q: np.ndarray | None
    segments: tuple[JointSegment, ...]
    stopped: bool
    plan_key: tuple | None
    ik_max_error: float = 0.0  # largest IK position error of the last plan (m)

    def __deepcopy__(self, memo: dict) -> TrackerMemory:
        return self

    def __copy__(self) -> TrackerMemory:
        return self


def plan_key(plan: MentalPlan) -> tuple:
    """Content key of a plan, used to notice that a new one has arrived."""
    return (float(plan.start_time), float(plan.step_duration),
            plan.positions.tobytes())


class CartesianTracker(LeafSystem):
    """Follows mental plans in the workspace plane with the tool tip.

    .. pydrake_system::

        name: CartesianTracker
        input_ports:
        - mental_plan
        - stop
        - measured_state
        - hold_position (with hold_input=True only)
        output_ports:
        - desired_state
        - desired_acceleration

    - ``mental_plan`` (abstract, MentalPlan): rows in normalized units, row k
      due at ``start_time + k * step_duration``.  A plan is taken up by the
      periodic update after it appears (within ``update_period``); execution
      starts at ``max(now, start_time)`` from the current desired state, so a
      plan should arrive at least one period before its start time.
    - ``stop`` (1): > 0.5 means stop.  The first reference sample that sees
      it holds the measured position with zero velocity and marks it (and the
      time); later samples keep that position; the next slower update latches
      it, and it is held until a *new* plan arrives after the stop has cleared
      (a plan taken up before the stop began but due after it counts as new).
    - ``measured_state`` (2n): the arm's [q; v].
    - ``hold_position`` (n, only with ``hold_input=True``): where to hold when
      a stop is first seen, if finite (the TrackingStop's last well-tracked
      pose after a tracking stop); NaN: the measured position, as without it.
    - ``desired_state`` (2n): [q_d; v_d] for the InverseDynamicsController.
    - ``desired_acceleration`` (n): the feed-forward acceleration.

    ``ik_seed``: "reference" starts each plan's IK from the reference at the
    plan's start; "measured" from ``measured_state`` when the plan is taken up.

    Both outputs are discrete state sampled by a ``reference_period``
    (1 kHz) discrete update: at time t they hold the reference for t.

    The joint trajectory of a plan is a cubic spline with continuous second
    derivatives through the IK solutions of the rows, starting from the
    current desired position and velocity (C1 across plans), ending with the
    velocity of its last interval; after its end it holds the last position.
    """

    def __init__(self, ik: ToolIk, workspace: Workspace, num_positions: int, *,
                 update_period: float = 0.002, reference_period: float = 0.001,
                 plant_time_step: float = 0.001, hold_input: bool = False,
                 ik_seed: str = "reference") -> None:
        super().__init__()
        if ik_seed not in ("reference", "measured"):
            raise ValueError(f"ik_seed must be 'reference' or 'measured', got {ik_seed!r}")
        self._seed_measured = ik_seed == "measured"
        n = num_positions
        self._n = n
        self._workspace = workspace
        self._ik = ik
        q_nominal = ik.q_nominal
        self._lower, self._upper = ik.position_limits()
        self._zeros = np.zeros(n)
        self._mental_plan = self.DeclareAbstractInputPort(
            "mental_plan", AbstractValue.Make(MentalPlan(np.zeros((2, 2)))))
        self._stop = self.DeclareVectorInputPort("stop", 1)
        self._measured = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._hold_position = (self.DeclareVectorInputPort("hold_position", n)
                               if hold_input else None)
        initial = TrackerMemory(hold_q=_frozen(q_nominal), segments=(),
                                stopped=False, plan_key=None)
        self._memory = self.DeclareAbstractState(AbstractValue.Make(initial))
        # A sample taken at t is used by the plant steps at t + dt ... t +
        # reference_period; sampling the middle of that window halves the
        # hold error (exact when reference_period == plant_time_step).
        self._sample_ahead = 0.5 * (reference_period + plant_time_step)
        self._state_ref = self.DeclareDiscreteState(
            np.concatenate([q_nominal, np.zeros(n)]))
        self._accel_ref = self.DeclareDiscreteState(n)
        # [1 while a stop holds before the slower event latched it, else 0;
        #  the time of the first reference sample that saw it; the position
        # held]: that sample fixes where the arm holds (a target that followed
        # the arm would let it coast on) and when the stop began.
        self._stop_hold = self.DeclareDiscreteState(n + 2)
        self.DeclareInitializationUnrestrictedUpdateEvent(self._Initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(update_period, 0.0, self._Update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._Update)
        # The 1 kHz path: a discrete update samples the stored trajectory one
        # period ahead into discrete state, and the outputs expose that state
        # directly (no Python per evaluation; ports are pulled several times
        # per step).  At time t the outputs hold the reference for t.
        self.DeclarePeriodicDiscreteUpdateEvent(reference_period, 0.0,
                                                self._UpdateReference)
        self.DeclareForcedDiscreteUpdateEvent(self._UpdateReference)
        self._desired_state = self.DeclareStateOutputPort("desired_state", self._state_ref)
        self._desired_acceleration = self.DeclareStateOutputPort(
            "desired_acceleration", self._accel_ref)

    # ------------------------------------------------------------ accessors
    @property
    def ik(self) -> ToolIk:
        """The IK solver (shared with callers that need a start pose)."""
        return self._ik

    def get_memory(self, context: Context) -> TrackerMemory:
        """The tracker's abstract state in ``context`` (read-only)."""
        return context.get_abstract_state(self._memory).get_value()

    # --------------------------------------------------------------- events
    def _Initialize(self, context: Context, state: State) -> None:
        q = self._measured.Eval(context)[:self._n]
        state.get_mutable_abstract_state(self._memory).set_value(
            TrackerMemory(hold_q=_frozen(q), segments=(), stopped=False, plan_key=None))
        state.get_mutable_discrete_state(self._state_ref).set_value(
            np.concatenate([q, np.zeros(self._n)]))
        state.get_mutable_discrete_state(self._accel_ref).set_value(np.zeros(self._n))

    def _Update(self, context: Context, state: State) -> None:
        memory = context.get_abstract_state(self._memory).get_value()
        t = context.get_time()
        stop = self._stop.Eval(context)[0] > 0.5
        if stop:
            if not memory.stopped:
                stop_hold = context.get_discrete_state(self._stop_hold).value()
                if stop_hold[0] > 0.5:
                    since, q = stop_hold[1], stop_hold[2:]
                else:
                    since, q = t, self._HoldPosition(context)
                # A plan taken up for a later segment (the next one, planned
                # ahead) that had not started when the stop began has not run:
                # forget it, so that it runs once the stop clears instead of
                # the arm holding through it (this event may come after that
                # segment's start).
                key = memory.plan_key
                if key is not None and key[0] > since + 1e-9:
                    key = None
                self._Set(state, TrackerMemory(hold_q=_frozen(q), segments=(),
                                               stopped=True, plan_key=key,
                                               ik_max_error=memory.ik_max_error))
            return
        if memory.stopped:
            memory = TrackerMemory(hold_q=memory.hold_q, segments=(), stopped=False,
                                   plan_key=memory.plan_key,
                                   ik_max_error=memory.ik_max_error)
            self._Set(state, memory)
        if not self._mental_plan.HasValue(context):
            return
        plan = self._mental_plan.Eval(context)
        key = plan_key(plan)
        if key == memory.plan_key:
            return
        seed = self._measured.Eval(context)[:self._n] if self._seed_measured else None
        self._Set(state, self._StartPlan(memory, plan, key, t, seed))

    def _HoldPosition(self, context: Context) -> np.ndarray:
        """Where a stop first seen now holds: ``hold_position`` if given and finite,
        else the measured position."""
        if self._hold_position is not None:
            q = self._hold_position.Eval(context)
            if np.all(np.isfinite(q)):
                return np.array(q)
        return self._measured.Eval(context)[:self._n]

    def _Set(self, state: State, memory: TrackerMemory) -> None:
        state.get_mutable_abstract_state(self._memory).set_value(memory)

    def _StartPlan(self, memory: TrackerMemory, plan: MentalPlan, key: tuple,
                   t: float, seed: np.ndarray | None = None) -> TrackerMemory:
        """The joint trajectory of ``plan`` from the reference at its start; the first
        row's IK starts from ``seed`` (the measured q with ``ik_seed="measured"``),
        else from that reference."""
        dt = plan.step_duration
        t0 = max(t, plan.start_time)
        if memory.hold_q is not None:
            q0, v0 = np.array(memory.hold_q), np.zeros(self._n)
        else:
            q0, v0, _ = self._Evaluate(memory.segments, t0, continuing=True)
        times = plan.times()
        rows = [k for k in range(1, len(times)) if times[k] > t0 + 0.2 * dt]
        if not rows:
            # The whole plan lies in the past: go to its last row in one step.
            rows, times = [len(times) - 1], times.copy()
            times[-1] = t0 + dt
        points_W = self._workspace.to_world(plan.positions[rows])
        knots = [q0]
        worst = 0.0
        seed = q0 if seed is None else seed
        for p_W in points_W:
            result = self._ik.solve(p_W, seed, **TRACKING_TOLERANCES)
            worst = max(worst, result.position_error)
            # Seed the next row by linear extrapolation (fewer iterations).
            seed = np.clip(2 * result.q - knots[-1], self._lower, self._upper)
            knots.append(result.q)
        t_knots = np.concatenate([[t0], times[rows]])
        Q = np.column_stack(knots)
        if Q.shape[1] >= 3:
            v_end = (Q[:, -1] - Q[:, -2]) / (t_knots[-1] - t_knots[-2])
        else:
            v_end = np.zeros(self._n)
        trajectory = PiecewisePolynomial.CubicWithContinuousSecondDerivatives(
            t_knots, Q, v0, v_end)
        segment = JointSegment.FromTrajectory(trajectory)
        # Keep the segment still running until t0 (a plan that starts later).
        earlier = tuple(s for s in memory.segments if s.start < t0)[-1:]
        return TrackerMemory(hold_q=None, segments=earlier + (segment,), stopped=False,
                             plan_key=key, ik_max_error=worst)

    # ------------------------------------------------------------- outputs
    def _Evaluate(self, segments: tuple[JointSegment, ...], t: float,
                  continuing: bool = False):
        """(q, v, a) at t; after a segment's end it holds still.

        ``continuing``: a plan that starts exactly at the end of the current
        one continues with its end velocity (not the hold's zero).
        """
        seg = segments[0]
        for s in segments[1:]:
            if t >= s.start:
                seg = s
        traj = seg.trajectory
        if continuing and seg.end <= t <= seg.end + 1e-9:
            return (traj.value(seg.end)[:, 0], traj.EvalDerivative(seg.end, 1)[:, 0],
                    traj.EvalDerivative(seg.end, 2)[:, 0])
        if t >= seg.end:
            return traj.value(seg.end)[:, 0], self._zeros, self._zeros
        qva = seg.Sample(max(t, seg.start))
        return qva[0], qva[1], qva[2]

    def _UpdateReference(self, context: Context, discrete_state: DiscreteValues) -> None:
        """Samples the reference used until the next update."""
        memory = context.get_abstract_state(self._memory).get_value()
        hold = memory.hold_q
        stop_hold = context.get_discrete_state(self._stop_hold).value()
        if self._stop.Eval(context)[0] > 0.5:
            if hold is None:
                # Stop seen before the slower event latched it: hold where the
                # arm is at the first sample that sees it (the mark is cleared
                # by the first sample without a stop, so it is never stale).
                if stop_hold[0] > 0.5:
                    hold = stop_hold[2:]
                else:
                    hold = self._HoldPosition(context)
                    discrete_state.set_value(self._stop_hold,
                                             np.concatenate([[1.0, context.get_time()], hold]))
        elif stop_hold[0] > 0.5:
            discrete_state.set_value(self._stop_hold, np.zeros(self._n + 2))
        if hold is not None:
            discrete_state.set_value(self._state_ref, np.concatenate([hold, self._zeros]))
            discrete_state.set_value(self._accel_ref, self._zeros)
            return
        t = context.get_time() + self._sample_ahead
        seg = memory.segments[0]
        for s in memory.segments[1:]:
            if t >= s.start:
                seg = s
        if t >= seg.end:
            q, v, a = self._Evaluate(memory.segments, t)
            discrete_state.set_value(self._state_ref, np.concatenate([q, v]))
            discrete_state.set_value(self._accel_ref, a)
            return
        qva = seg.Sample(max(t, seg.start))  # rows q, v, a
        discrete_state.set_value(self._state_ref, qva[:2].ravel())
        discrete_state.set_value(self._accel_ref, qva[2])
