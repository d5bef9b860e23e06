"""TrackingStop: hold the arm when the tool falls too far behind its reference.

A joint that locks or loses range (docs/faults.md) lags the tracker's
reference; nobody tells the tracker.  This system compares the desired and the
measured joint positions at a fixed period and latches a *tracking stop* when
any joint lags by more than ``bound`` (rad): the station then holds exactly as
after a contact stop.  Joint space, not the tool tip: a joint held at a limit
while the others follow their references lets the tool slide off the plane
and tilt, and its tip error grows several times slower than the reference
moves (measured: 3 cm into the region a limit removes before a 1 cm tip
bound fired), so the arm was held where no healthy IK solution is.  It also
merges the contact stop into the station's ``stop`` and ``stop_time``, so the
tracker, the learner and the A* baseline see one stop of either cause.

Where the arm is held (``hold``): ``"where"`` (the default) lets the tracker
hold the measured position at the first sample that sees the stop, as after a
contact stop; by then a limited joint has let the arm slide into the region
the fault removed.  ``"last_good"`` keeps, as discrete state, the measured
joint positions at the last check whose error was at most ``good_fraction *
bound`` (and the stop not latched), and outputs them on ``hold_position``
while a tracking stop is latched: the tracker then holds that pose, which it
last tracked well, so the arm stops outside the removed region.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, Context, LeafSystem, State


class TrackingStop(LeafSystem):
    """Latches ``tracking_stop`` when max_i |q_desired,i - q_measured,i| > ``bound`` (rad).

    .. pydrake_system::

        name: TrackingStop
        input_ports:
        - desired_state
        - measured_state
        - reset
        - contact_stop
        - contact_stop_time
        output_ports:
        - stop
        - stop_time
        - tracking_stop
        - tracking_stop_time
        - tracking_error
        - tracking_stops
        - tracking_error_max
        - hold_position (with hold="last_good" only)

    - ``desired_state``, ``measured_state`` (2n): the tracker's reference and the arm's [q; v].
    - ``reset`` (1): the segment counter; a change clears the latch (as the contact stop's).
    - ``contact_stop``, ``contact_stop_time`` (1): the ContactSafetyStop's outputs.
    - ``stop`` (1): 1 when either stop is latched; ``stop_time`` (1): the earlier latch
      time (NaN when neither).  Computed from the inputs and this system's state.
    - ``tracking_stop_time`` (1): the tracking latch's time, NaN when not latched
      (state): the learner tells a tracking stop by it (``stop_time`` equal to it).
    - ``tracking_stop`` (1), ``tracking_error`` (1, rad, at the last check) and
      ``tracking_stops`` (1, how many latched so far), ``tracking_error_max`` (1,
      rad, the largest error seen while not stopped): state.
    - ``hold_position`` (n, only with ``hold="last_good"``): while a tracking
      stop is latched, the measured q at the last check with error <=
      ``good_fraction * bound``; NaN otherwise (the tracker then holds the
      measured q).  State, no feedthrough.

    The times of every tracking latch are abstract state (``LatchTimes``), so a
    run's records can tell tracking stops from contact stops.
    """

    def __init__(self, num_positions: int, *, bound: float = 0.011,
                 period: float = 0.005, hold: str = "where",
                 good_fraction: float = 0.5) -> None:
        super().__init__()
        if hold not in ("where", "last_good"):
            raise ValueError(f"hold must be 'where' or 'last_good', got {hold!r}")
        self._bound = float(bound)
        self._hold = hold
        self._good_bound = float(good_fraction) * self._bound
        n = num_positions
        self._n = n
        self._desired = self.DeclareVectorInputPort("desired_state", 2 * n)
        self._measured = self.DeclareVectorInputPort("measured_state", 2 * n)
        self._reset = self.DeclareVectorInputPort("reset", 1)
        self._contact = self.DeclareVectorInputPort("contact_stop", 1)
        self._contact_time = self.DeclareVectorInputPort("contact_stop_time", 1)
        # [latched (0/1), latch time (NaN when not), last reset value seen]
        self._latch = self.DeclareDiscreteState([0.0, np.nan, np.nan])
        self._error = self.DeclareDiscreteState(1)
        self._count = self.DeclareDiscreteState(1)
        self._max = self.DeclareDiscreteState(1)
        self._times = self.DeclareAbstractState(AbstractValue.Make(()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._Update)
        self.DeclareForcedUnrestrictedUpdateEvent(self._Update)
        latch = {self.discrete_state_ticket(self._latch)}
        self.DeclareVectorOutputPort(
            "stop", 1, self._CalcStop,
            prerequisites_of_calc=latch | {self._contact.ticket()})
        self.DeclareVectorOutputPort(
            "stop_time", 1, self._CalcStopTime,
            prerequisites_of_calc=latch | {self._contact_time.ticket()})
        self.DeclareVectorOutputPort("tracking_stop", 1, self._CalcTrackingStop,
                                     prerequisites_of_calc=latch)
        self.DeclareVectorOutputPort("tracking_stop_time", 1, self._CalcTrackingStopTime,
                                     prerequisites_of_calc=latch)
        self.DeclareStateOutputPort("tracking_error", self._error)
        self.DeclareStateOutputPort("tracking_stops", self._count)
        self.DeclareStateOutputPort("tracking_error_max", self._max)
        if hold == "last_good":
            # The measured q at the last check that tracked well (NaN until the first).
            self._good = self.DeclareDiscreteState(np.full(n, np.nan))
            self.DeclareVectorOutputPort(
                "hold_position", n, self._CalcHoldPosition,
                prerequisites_of_calc=latch | {self.discrete_state_ticket(self._good)})

    @property
    def bound(self) -> float:
        """The joint tracking error (rad) beyond which the arm is held."""
        return self._bound

    @property
    def hold(self) -> str:
        """Where a tracking stop holds the arm: ``"where"`` or ``"last_good"``."""
        return self._hold

    def LastGoodPosition(self, context: Context) -> np.ndarray | None:
        """With ``hold="last_good"``: the measured q at the last check that tracked well
        (NaN before the first); else None."""
        if self._hold != "last_good":
            return None
        return context.get_discrete_state(self._good).value().copy()

    def LatchTimes(self, context: Context) -> tuple[float, ...]:
        """The time of every tracking stop so far, in order."""
        return context.get_abstract_state(self._times).get_value()

    def _Update(self, context: Context, state: State) -> None:
        latched, since, last_reset = context.get_discrete_state(self._latch).value()
        reset_value = self._reset.Eval(context)[0]
        if not (reset_value == last_reset or (np.isnan(reset_value) and np.isnan(last_reset))):
            latched, since = 0.0, np.nan
        q = self._measured.Eval(context)[:self._n]
        error = float(np.max(np.abs(self._desired.Eval(context)[:self._n] - q)))
        if self._hold == "last_good" and latched < 0.5 and error <= self._good_bound:
            state.get_mutable_discrete_state(self._good).set_value(q)
        state.get_mutable_discrete_state(self._error).set_value([error])
        contact = self._contact.Eval(context)[0] > 0.5
        if latched < 0.5 and not contact:
            worst = context.get_discrete_state(self._max).GetAtIndex(0)
            state.get_mutable_discrete_state(self._max).set_value([max(worst, error)])
        if latched < 0.5 and not contact and error > self._bound:
            t = context.get_time()
            latched, since = 1.0, t
            count = context.get_discrete_state(self._count).GetAtIndex(0)
            state.get_mutable_discrete_state(self._count).set_value([count + 1.0])
            times = context.get_abstract_state(self._times).get_value()
            state.get_mutable_abstract_state(self._times).set_value(times + (t,))
        state.get_mutable_discrete_state(self._latch).set_value([latched, since, reset_value])

    def _CalcStop(self, context: Context, output: BasicVector) -> None:
        latched = context.get_discrete_state(self._latch).GetAtIndex(0) > 0.5
        output.SetAtIndex(0, 1.0 if latched or self._contact.Eval(context)[0] > 0.5 else 0.0)

    def _CalcStopTime(self, context: Context, output: BasicVector) -> None:
        since = context.get_discrete_state(self._latch).GetAtIndex(1)
        contact = self._contact_time.Eval(context)[0]
        times = [t for t in (since, contact) if not np.isnan(t)]
        output.SetAtIndex(0, min(times) if times else np.nan)

    def _CalcTrackingStop(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._latch).GetAtIndex(0))

    def _CalcTrackingStopTime(self, context: Context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._latch).GetAtIndex(1))

    def _CalcHoldPosition(self, context: Context, output: BasicVector) -> None:
        if context.get_discrete_state(self._latch).GetAtIndex(0) > 0.5:
            output.SetFromVector(context.get_discrete_state(self._good).value())
        else:
            output.SetFromVector(np.full(self._n, np.nan))
