"""ContactSafetyStop: latch a stop when the arm comes within a margin of an obstacle.

It knows the obstacles only as SceneGraph collision geometry (their ids); the
planner never sees them.  The check is a periodic discrete update (100-1000
Hz) on the SceneGraph query object; the results are discrete state exposed
through state output ports, so reading them costs no Python.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import GeometryId, QueryObject
from pydrake.systems.framework import Context, DiscreteValues, LeafSystem

from srnn_drake.core.workspace import Workspace


class ContactSafetyStop(LeafSystem):
    """Latches ``stop`` when any non-obstacle geometry nears an obstacle.

    .. pydrake_system::

        name: ContactSafetyStop
        input_ports:
        - query_object
        - reset
        output_ports:
        - stop
        - stop_time
        - contact_point_W
        - contact_point
        - distance
        - speed_violations

    - ``query_object``: SceneGraph's query output.
    - ``reset`` (1, optional): a segment counter.  Whenever its value differs
      from the one seen at the previous check, the latch clears (the segment
      has started).  Unconnected means never reset.
    - ``stop`` (1): 1 after the latch, else 0.
    - ``stop_time`` (1): time of the latch (NaN when not stopped).
    - ``contact_point_W`` (3) / ``contact_point`` (2, normalized units, NaN
      without a workspace; 3, (u, v, w), with a 3-D workspace box): the
      obstacle-side closest point at the latch.
    - ``distance`` (1): smallest signed distance (m) from any robot geometry
      to any obstacle at the last check, capped at ``margin + 0.002``.

    With ``watched_ids`` (the tool), those geometries are checked against
    each obstacle by pair queries, and any other contact (``HasCollisions``)
    counts as distance 0; without, one all-pairs query covers every
    geometry (general, ~10x more expensive).

    With ``max_tool_speed`` v > 0 (m/s), a check that finds every watched
    pair farther than the query distance q (``margin + 0.002``) by a gap g
    skips the queries of the next g / v seconds: the tool cannot come within
    q sooner, so the skipped checks would have reported exactly what the
    last one did (outputs unchanged; the board is a watched pair too, which
    keeps every skip short).  Contacts of the rest of the arm are seen at
    the next full check.  A full check that finds the distance shrunk faster
    than v since the previous one counts a ``speed_violations`` (1) and ends
    skipping for the rest of the run.  ``ResetSkipping`` makes the next
    check a full one (call it after moving obstacles).

    Latch rule: stop when the distance d < threshold.  The threshold is
    ``margin``, except right after a reset while the arm still lies inside
    the margin (it was stopped there): then it is ``d_reset - rearm_slack``,
    so the arm may move away from the obstacle (or along it without
    approaching) and only a further approach stops it again.  Once d exceeds
    the margin the threshold returns to the margin.
    """

    # The skip fields of the internal state when the next check is a full one.
    _NO_SKIP = (-np.inf, np.inf, np.nan)

    def __init__(self, obstacle_ids: Iterable[GeometryId], *,
                 watched_ids: Iterable[GeometryId] | None = None,
                 margin: float = 0.01, period: float = 0.004,
                 rearm_slack: float = 0.001, max_tool_speed: float = 0.0,
                 workspace: Workspace | None = None) -> None:
        super().__init__()
        self._obstacles = frozenset(obstacle_ids)
        self._pairs = (None if watched_ids is None else
                       [(w, o) for w in watched_ids for o in obstacle_ids])
        self._margin = float(margin)
        # Only pairs closer than the margin matter; a small query distance
        # lets the broad phase cull everything else (measured ~4x cheaper).
        self._query_distance = float(margin) + 0.002
        self._rearm_slack = float(rearm_slack)
        # Skipping needs the true distance of every pair: tool pairs only.
        self._max_speed = float(max_tool_speed) if self._pairs is not None else 0.0
        self._workspace = workspace
        # The normalized contact point's coordinates: (u, v), or (u, v, w) in a 3-D box.
        self._dim = 3 if workspace is not None and workspace.depth > 0 else 2
        self._nan3, self._nan2 = np.full(3, np.nan), np.full(self._dim, np.nan)
        self._query = self.DeclareAbstractInputPort(
            "query_object", AbstractValue.Make(QueryObject()))
        self._reset = self.DeclareVectorInputPort("reset", 1)
        self._stop = self.DeclareDiscreteState(1)
        self._stop_time = self.DeclareDiscreteState([np.nan])
        self._point_W = self.DeclareDiscreteState(np.full(3, np.nan))
        self._point = self.DeclareDiscreteState(np.full(self._dim, np.nan))
        self._distance = self.DeclareDiscreteState([self._query_distance])
        # [last reset value seen, current threshold, last distance written,
        #  time before which checks skip, nearest pair distance at the last
        #  full check, its time]: one group, so a skipped check reads once.
        self._internal = self.DeclareDiscreteState(
            [np.nan, self._margin, self._query_distance, *self._NO_SKIP])
        self._violations = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._Update)
        self.DeclareForcedDiscreteUpdateEvent(self._Update)
        self.DeclareStateOutputPort("stop", self._stop)
        self.DeclareStateOutputPort("stop_time", self._stop_time)
        self.DeclareStateOutputPort("contact_point_W", self._point_W)
        self.DeclareStateOutputPort("contact_point", self._point)
        self.DeclareStateOutputPort("distance", self._distance)
        self.DeclareStateOutputPort("speed_violations", self._violations)

    @property
    def margin(self) -> float:
        """Stop distance (m)."""
        return self._margin

    def ResetSkipping(self, context: Context) -> None:
        """Makes the next check a full query (e.g. after obstacles moved)."""
        internal = context.get_discrete_state(self._internal).value()
        context.SetDiscreteState(int(self._internal), [*internal[:3], *self._NO_SKIP])

    def _Closest(self, query: QueryObject) -> tuple[float, np.ndarray, float]:
        """Smallest robot-obstacle signed distance (capped at the query distance),
        the obstacle-side point, and the watched pairs' true smallest distance."""
        if self._pairs is not None:
            return self._ClosestWatched(query)
        best, point = self._query_distance, self._nan3
        obstacles = self._obstacles
        for pair in query.ComputeSignedDistancePairwiseClosestPoints(
                max_distance=self._query_distance):
            a_is, b_is = pair.id_A in obstacles, pair.id_B in obstacles
            if a_is == b_is or pair.distance >= best:
                continue
            best = pair.distance
            if a_is:
                point = query.GetPoseInWorld(pair.id_A) @ pair.p_ACa
            else:
                point = query.GetPoseInWorld(pair.id_B) @ pair.p_BCb
        return best, point, best

    def _ClosestWatched(self, query: QueryObject) -> tuple[float, np.ndarray, float]:
        """Watched geometries by pair queries, the rest by any contact at all.

        Pair queries cost ~5 us each against ~70 us for the all-pairs query
        (measured); any penetration elsewhere (the arm touching an obstacle,
        the board or itself) counts as distance 0.
        """
        best, best_pair, nearest = self._query_distance, None, np.inf
        for watched, obstacle in self._pairs:
            pair = query.ComputeSignedDistancePairClosestPoints(watched, obstacle)
            nearest = min(nearest, pair.distance)
            if pair.distance < best:
                best, best_pair = pair.distance, pair
        if best_pair is not None:
            point = query.GetPoseInWorld(best_pair.id_B) @ best_pair.p_BCb
            if best_pair.id_A in self._obstacles:
                point = query.GetPoseInWorld(best_pair.id_A) @ best_pair.p_ACa
            return best, point, nearest
        if query.HasCollisions():
            for contact in query.ComputePointPairPenetration():
                signed = -contact.depth
                return min(best, signed), 0.5 * (contact.p_WCa + contact.p_WCb), signed
        return best, self._nan3, nearest

    def _Update(self, context: Context, discrete_state: DiscreteValues) -> None:
        # Reads and writes of discrete state cost ~5 us each through pydrake:
        # a skipped check reads one group and the reset; a full one writes
        # only what changed.
        internal = context.get_discrete_state(self._internal).value()
        last_reset, threshold, last_distance, skip_until, last_nearest, last_time = internal
        reset_value = (self._reset.Eval(context)[0] if self._reset.HasValue(context)
                       else last_reset)
        reset = not (reset_value == last_reset
                     or (np.isnan(reset_value) and np.isnan(last_reset)))
        t = context.get_time()
        if t < skip_until and not reset:
            return
        distance, point, nearest = self._Closest(self._query.Eval(context))
        skip = self._PlanSkip(context, discrete_state, t, nearest, last_nearest, last_time)
        stop = context.get_discrete_state(self._stop).GetAtIndex(0) > 0.5
        old_threshold = threshold
        if reset:
            stop = False
            discrete_state.set_value(self._stop, [0.0])
            discrete_state.set_value(self._stop_time, [np.nan])
            discrete_state.set_value(self._point_W, self._nan3)
            discrete_state.set_value(self._point, self._nan2)
            threshold = min(self._margin, distance - self._rearm_slack)
        if distance >= self._margin:
            threshold = self._margin
        if not stop and distance < threshold:
            discrete_state.set_value(self._stop, [1.0])
            discrete_state.set_value(self._stop_time, [t])
            discrete_state.set_value(self._point_W, point)
            if self._workspace is not None:
                discrete_state.set_value(self._point,
                                         self._workspace.to_normalized(point, self._dim))
        if distance != last_distance:
            discrete_state.set_value(self._distance, [distance])
        updated = [reset_value, threshold, distance, *skip]
        if reset or threshold != old_threshold or distance != last_distance or \
                skip[0] != skip_until:
            discrete_state.set_value(self._internal, updated)

    def _PlanSkip(self, context: Context, discrete_state: DiscreteValues, t: float,
                  nearest: float, last_nearest: float,
                  last_time: float) -> tuple[float, float, float]:
        """After a full check, the skip fields: until when the next checks may
        skip, and this check's nearest distance and time.  Counts a distance that
        shrank faster than ``max_tool_speed`` (then never skips again)."""
        if self._max_speed <= 0:
            return self._NO_SKIP
        violations = context.get_discrete_state(self._violations).GetAtIndex(0)
        if last_nearest - nearest > self._max_speed * (t - last_time) + 1e-9:
            violations += 1
            discrete_state.set_value(self._violations, [violations])
        gap = nearest - self._query_distance
        skip_until = t + gap / self._max_speed if 0 < gap < np.inf and violations == 0 else -np.inf
        return skip_until, nearest, t
