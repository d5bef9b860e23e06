"""Metric definitions shared by every backend (the numbers of summary.json).

- collision: a segment during which the safety stop triggered (per obstacle
  when the backend can tell which one).
- learning segment: a segment whose dissonance exceeded the threshold at any
  step.
- adaptation time: time from the first collision to the last one.
- planned hit: a mental plan with a point inside an obstacle, tool radius
  included.
- throughput: via points reached per minute; laps completed.
- skipped via point: one given up on after the task's timeout (not reached).
- detours: for each pass by an obstacle between two via points, the side
  (left or right, seen travelling from one via point to the next) it was
  passed on; in a 3-D workspace also "near" or "far" (a pass in front of or
  behind it along the depth axis, when that offset is the larger one).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from srnn_drake.core.geometry import Obstacle, inside_any, obstacle_arrays, surface_distance
from srnn_drake.core.timeline import Timeline


@dataclass
class SegmentRecord:
    """Everything one executed segment contributes to the metrics and logs."""

    index: int
    start_time: float
    plan: np.ndarray                 # (T + 1, 2) mental plan
    executed: np.ndarray             # (T + 1, 2) tool positions at the plan's steps
    alpha: np.ndarray                # (T,) gated dissonance
    active_via: int                  # via point the plan aimed at
    stop_step: int | None = None     # first executed row at the stop position
    stop_time: float | None = None
    collided_obstacle: int | None = None  # which obstacle, when known
    reached_rows: list[int] = field(default_factory=list)  # rows where a via point was reached
    skipped_rows: list[int] = field(default_factory=list)  # rows where one timed out
    plan_ms: float = 0.0
    learn_ms: float = 0.0
    weight_change_nnz: int = 0
    weight_change_sum: float = 0.0   # sum of the segment's weight change

    @property
    def collided(self) -> bool:
        return self.stop_step is not None


def planned_hits(plan: np.ndarray, obstacles: Sequence[Obstacle], tool_radius: float) -> bool:
    """True when any point of the plan lies inside an obstacle grown by the tool radius."""
    return bool(np.any(inside_any(plan, obstacles, tool_radius)))


def planned_stop(plan: np.ndarray, obstacle: Obstacle, clearance: float) -> bool:
    """True when a planned row (1..T) comes within ``clearance`` of the obstacle's surface
    and closer than the plan's start (row 0): the approach the station's safety stop halts
    (after a stop it re-arms at the tool's distance, so moving along or away is free)."""
    surface = surface_distance(np.asarray(plan, dtype=float), obstacle)
    return bool(np.any(surface[1:] < min(clearance, surface[0])))


def pass_side(path: np.ndarray, a: np.ndarray, b: np.ndarray, center: np.ndarray,
              radius: float) -> str | None:
    """Side ("left"/"right") on which ``path`` passes the obstacle going a -> b.

    Uses the path points whose projection on a -> b lies within the
    obstacle's extent along it; None when the path has no such points.
    """
    axis = b - a
    length = np.linalg.norm(axis)
    if length < 1e-9:
        return None
    axis = axis / length
    rel = path - center
    along = rel @ axis
    near = np.abs(along) <= radius
    if not np.any(near):
        return None
    if rel.shape[-1] == 3:  # left/right in the plane, near/far along the depth axis
        left = np.array([-axis[1], axis[0], 0.0])
        left /= max(float(np.linalg.norm(left)), 1e-12)
        offset = rel[near].mean(axis=0)
        offset = offset - (offset @ axis) * axis
        sideways, depth = float(offset @ left), float(offset[2])
        if abs(depth) > abs(sideways):
            return "far" if depth > 0.0 else "near"
        return "left" if sideways > 0.0 else "right"
    across = rel[near, 0] * -axis[1] + rel[near, 1] * axis[0]  # >0: left of the travel axis
    return "left" if across.mean() > 0.0 else "right"


def detours(records: Sequence[SegmentRecord], via_points: np.ndarray,
            obstacles: Sequence[Obstacle], tool_radius: float,
            start_position: np.ndarray, near_margin: float = 0.1) -> list[dict]:
    """Per obstacle, the sides of every completed leg that passed it.

    A leg runs from one reached via point (or the start) to the next; it
    passes an obstacle when the straight line between them comes within the
    obstacle radius + tool radius + ``near_margin``. A skipped via point ends
    the leg unscored; the next leg starts where the tool was then.
    """
    via_points = np.asarray(via_points, dtype=float)
    centers, radii = obstacle_arrays(obstacles)
    counts = [dict.fromkeys(detour_sides(len(via_points[0])), 0) for _ in obstacles]
    leg_start = np.asarray(start_position, dtype=float)
    leg_path: list[np.ndarray] = []
    for record in records:
        begin = 0
        for row in sorted(record.reached_rows + record.skipped_rows):
            if row in record.skipped_rows:
                leg_start, leg_path, begin = record.executed[row], [], row + 1
                continue
            leg_path.append(record.executed[begin:row + 1])
            target = via_points[record_via_at(record, row, via_points)]
            _score_leg(np.concatenate(leg_path), leg_start, target, centers, radii,
                       tool_radius + near_margin, counts)
            leg_start, leg_path, begin = target, [], row + 1
        leg_path.append(record.executed[begin:])
    return counts


def detour_sides(dim: int) -> tuple[str, ...]:
    """The sides a pass can take: left and right, and near and far in 3-D."""
    return ("left", "right") if dim == 2 else ("left", "right", "near", "far")


def record_via_at(record: SegmentRecord, row: int, via_points: np.ndarray) -> int:
    """Index of the via point reached (or skipped) at ``row`` of a segment."""
    order = sum(1 for r in record.reached_rows + record.skipped_rows if r < row)
    return (record.active_via + order) % len(via_points)


def _score_leg(path, a, b, centers, radii, margin, counts) -> None:
    axis = b - a
    length = np.linalg.norm(axis)
    if length < 1e-9:
        return
    for j, (center, radius) in enumerate(zip(centers, radii)):
        s = np.clip((center - a) @ axis / length ** 2, 0.0, 1.0)
        if np.linalg.norm(a + s * axis - center) >= radius + margin or s in (0.0, 1.0):
            continue
        side = pass_side(path, a, b, center, radius)
        if side is not None:
            counts[j][side] += 1


def _obstacle_metrics(records: Sequence[SegmentRecord], collisions: list[SegmentRecord],
                      hit_j, j: int) -> dict:
    """Collisions and planned hits of obstacle ``j`` (its timeline index)."""
    own = [r for r in collisions if r.collided_obstacle == j]
    own_hits = [r.index for r, hits in zip(records, hit_j) if hits]
    return {
        "collisions": len(own),
        "first_collision_time_s": own[0].stop_time if own else None,
        "last_collision_time_s": own[-1].stop_time if own else None,
        "adaptation_time_s": (own[-1].stop_time - own[0].stop_time) if own else None,
        "first_collision_segment": own[0].index if own else None,
        "planned_hits": len(own_hits),
        "last_planned_hit_segment": own_hits[-1] if own_hits else None,
    }


def summarize(records: Sequence[SegmentRecord], via_points: np.ndarray,
              obstacles: Sequence[Obstacle], tool_radius: float,
              start_position: np.ndarray, sim_time: float, wall_time: float,
              step_duration: float, timeline: Timeline | None = None,
              cpu_time: float | None = None, stop_clearance: float | None = None) -> dict:
    """The run's ``summary.json`` metrics from its segment records.

    ``wall_time`` and ``cpu_time`` (this process's CPU seconds) are the
    caller's measurements of the simulation (None: not measured).

    With a ``timeline`` (obstacles and via points that change during the run)
    ``via_points`` and ``obstacles`` are not used: each segment is measured
    against the obstacles and via points in force at its start, obstacles
    are counted by their timeline index, and ``phases`` gives the metrics of
    each stretch between changes.

    ``stop_clearance`` (normalized units, >= ``tool_radius``): the clearance at
    which the Drake station's safety stop latches (``Scenario.stop_distance``);
    given, ``planned_stops`` counts the plans that approach an obstacle that
    close (``planned_stop``: the station stops them, although ``planned_hits``,
    at the tool radius, may not count them) and
    ``planned_stops_after_adaptation`` those after the last collision.
    """
    timeline = timeline or Timeline.static(obstacles, via_points)
    groups = _by_phase(records, timeline)
    collisions = [r for r in records if r.collided]
    hit = _hit_matrix(records, groups, timeline.slots, tool_radius)
    hits = [r.index for r, row in zip(records, hit) if row.any()]
    first = collisions[0] if collisions else None
    last = collisions[-1] if collisions else None
    reached_times = [r.start_time + row * step_duration for r in records for row in r.reached_rows]
    reached = len(reached_times)
    skipped_per_via, side_counts = _skips_and_detours(groups, timeline, tool_radius,
                                                      start_position)
    per_obstacle = [_obstacle_metrics(records, collisions, hit[:, j] if len(records) else [], j)
                    for j in range(timeline.slots)]
    after_last = [i for i in hits if last is not None and i > last.index]
    summary = {
        "segments": len(records),
        "sim_time_s": sim_time,
        "wall_time_s": wall_time,
        "cpu_time_s": cpu_time,
        "collisions": len(collisions),
        "learning_segments": sum(1 for r in records if np.any(r.alpha > 0.0)),
        "first_collision_time_s": first.stop_time if first else None,
        "last_collision_time_s": last.stop_time if last else None,
        "adaptation_time_s": (last.stop_time - first.stop_time) if first else None,
        "first_collision_segment": first.index if first else None,
        "last_collision_segment": last.index if last else None,
        "planned_hits": len(hits),
        "last_planned_hit_segment": hits[-1] if hits else None,
        "planned_hits_after_adaptation": len(after_last),
        "via_points_reached": reached,
        "last_via_point_time_s": reached_times[-1] if reached_times else None,
        "laps": reached // len(timeline.phases[-1].via_points),
        "via_points_skipped": sum(skipped_per_via),
        "via_points_skipped_per_via": skipped_per_via,
        "throughput_per_min": reached / (sim_time / 60.0) if sim_time > 0 else 0.0,
        "detours": {side: sum(c[side] for c in side_counts)
                    for side in detour_sides(timeline.phases[0].via_points.shape[1])},
        "per_obstacle": [dict(p, detours=c) for p, c in zip(per_obstacle, side_counts)],
        "plan_ms_median": float(np.median([r.plan_ms for r in records])) if records else None,
        # Over all segments (most learn nothing), and over the learning segments alone.
        "learn_ms_median": float(np.median([r.learn_ms for r in records])) if records else None,
        "learn_ms_median_learning_segments": _median_or_none(
            [r.learn_ms for r in records if np.any(r.alpha > 0.0)]),
    }
    if stop_clearance is not None:
        summary.update(_planned_stops(groups, last, stop_clearance))
    if len(timeline.phases) > 1:
        summary["phases"] = phase_metrics(records, timeline, tool_radius, step_duration)
    return summary


def _skips_and_detours(groups: list[tuple], timeline: Timeline, tool_radius: float,
                       start_position: np.ndarray) -> tuple[list[int], list[dict]]:
    """Via points skipped (per via point of every loop) and detours (per obstacle slot)."""
    skipped_per_via = [0] * len(timeline.all_via_points)
    sides = detour_sides(timeline.phases[0].via_points.shape[1])
    side_counts = [dict.fromkeys(sides, 0) for _ in range(timeline.slots)]
    leg_start = np.asarray(start_position, dtype=float)
    for phase, group, _ in groups:
        for record in group:
            for row in record.skipped_rows:
                skipped_per_via[phase.via_offset
                                + record_via_at(record, row, phase.via_points)] += 1
        # A leg cut by a change of the world restarts where the tool was then.
        counts = detours(group, phase.via_points, phase.present(), tool_radius, leg_start)
        for j, count in zip(phase.present_indices(), counts):
            for side in count:
                side_counts[j][side] += count[side]
        leg_start = group[-1].executed[-1]
    return skipped_per_via, side_counts


def _planned_stops(groups: list[tuple], last: SegmentRecord | None,
                   stop_clearance: float) -> dict:
    """``planned_stops`` and ``planned_stops_after_adaptation`` (see ``summarize``)."""
    stops = [r.index for phase, group, _ in groups for r in group
             if any(planned_stop(r.plan, phase.obstacles[j], stop_clearance)
                    for j in phase.present_indices())]
    return {"planned_stops": len(stops),
            "planned_stops_after_adaptation": sum(
                1 for i in stops if last is not None and i > last.index)}


def _hit_matrix(records: Sequence[SegmentRecord], groups: list[tuple], slots: int,
                tool_radius: float) -> np.ndarray:
    """hit[i, j]: segment i's plan enters obstacle j, as it was then (tool radius included)."""
    hit = np.zeros((len(records), slots), dtype=bool)
    for phase, group, rows in groups:
        for j in phase.present_indices():
            hit[rows, j] = [planned_hits(r.plan, [phase.obstacles[j]], tool_radius)
                            for r in group]
    return hit


def _by_phase(records: Sequence[SegmentRecord], timeline: Timeline) -> list[tuple]:
    """(phase, its records, their rows) for every phase that has records."""
    index = np.array([timeline.index_at(r.start_time) for r in records], dtype=int)
    return [(phase, [records[i] for i in np.flatnonzero(index == p)], np.flatnonzero(index == p))
            for p, phase in enumerate(timeline.phases) if np.any(index == p)]


def phase_metrics(records: Sequence[SegmentRecord], timeline: Timeline, tool_radius: float,
                  step_duration: float, late_window: float = 100.0) -> list[dict]:
    """The metrics of each phase of ``timeline`` that has records.

    Times are from the phase start; ``first_reached_s`` holds, per via point
    of the phase's loop, when it was first reached (None: never);
    ``throughput_late_per_min`` counts the last ``late_window`` seconds of the
    phase; ``per_obstacle`` counts every obstacle index of the run.
    """
    groups = _by_phase(records, timeline)
    hit = _hit_matrix(records, groups, timeline.slots, tool_radius)
    result = []
    for phase, group, rows in groups:
        duration = sum(len(r.alpha) for r in group) * step_duration
        late_from = phase.start + max(0.0, duration - late_window)
        first_reached: list[float | None] = [None] * len(phase.via_points)
        reached = late = 0
        for record in group:
            for row in record.reached_rows:
                time = record.start_time + row * step_duration
                via = record_via_at(record, row, phase.via_points)
                reached += 1
                late += time >= late_from - 1e-9
                if first_reached[via] is None:
                    first_reached[via] = round(time - phase.start, 6)
        stops = [r for r in group if r.collided]
        per_obstacle = []
        for j in range(timeline.slots):
            times = [r.stop_time for r in stops if r.collided_obstacle == j]
            per_obstacle.append({
                "collisions": len(times),
                "first_collision_s": round(times[0] - phase.start, 6) if times else None,
                "adaptation_time_s": (times[-1] - times[0]) if times else None})
        result.append({
            "start_s": phase.start,
            "duration_s": duration,
            "events": list(phase.events),
            "collisions": len(stops),
            "per_obstacle": per_obstacle,
            "planned_hits": int(hit[rows].any(axis=1).sum()),
            "via_points_reached": reached,
            "throughput_per_min": reached / (duration / 60.0) if duration > 0 else 0.0,
            "throughput_late_per_min": (late / (min(duration, late_window) / 60.0)
                                        if duration > 0 else 0.0),
            "first_reached_s": first_reached,
        })
    return result


def _median_or_none(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def weight_change_near_obstacles(incoming_change: np.ndarray, positions: np.ndarray,
                                 obstacles: Sequence[Obstacle], margin: float = 0.15) -> dict:
    """How local the learned change is: evaluation only, never seen by the network.

    Args:
        incoming_change: (K,) mean change of each neuron's incoming weights.
        positions: (K, 2) preferred positions of the neurons.
        margin: neurons within radius + margin of an obstacle count as near.

    Returns:
        ``share``: fraction of the total absolute change on near neurons;
        ``near_mean``: mean change of the near neurons (negative = inhibited).
    """
    total = float(np.abs(incoming_change).sum())
    near = inside_any(positions, obstacles, margin) if obstacles else np.zeros(len(positions), bool)
    if total == 0.0 or not near.any():
        return {"share": None, "near_mean": None}
    return {"share": float(np.abs(incoming_change[near]).sum() / total),
            "near_mean": float(incoming_change[near].mean())}


def fault_metrics(records: Sequence[SegmentRecord], timeline: Timeline,
                  segment_duration: float, step_duration: float,
                  tracking_segments: Sequence[int] = (), window: float = 100.0) -> dict:
    """The joint-fault metrics of ``summary.json`` (empty without a fault).

    - ``fault_time_s``: the first boundary with a fault in force;
      ``repair_time_s``: the first without one after it (None: never).
    - ``dissonant_segments_after_fault``: learning segments (dissonance past
      the threshold) that start in [fault, repair); ``fault_recovery_s``: from
      the fault to the end of the last of them (0 when there is none).
    - ``tracking_stops`` (segments with a tracking stop, whole run) and
      ``tracking_stops_after_fault`` (in [fault, repair)).
    - ``throughput_before_repair_per_min``: via points per minute over the last
      ``window`` s before the repair (or the run's end).
    """
    fault = timeline.first_fault_time()
    tracking = set(tracking_segments)
    out: dict = {"tracking_stops": len(tracking)}
    if fault is None:
        return out
    repair = timeline.repair_time()
    end = repair if repair is not None else len(records) * segment_duration
    during = [r for r in records if fault - 1e-9 <= r.start_time < end - 1e-9]
    dissonant = [r for r in during if np.any(r.alpha > 0.0)]
    start = max(fault, end - window)
    reached = sum(1 for r in records for row in r.reached_rows
                  if start - 1e-9 <= r.start_time + row * step_duration < end - 1e-9)
    out.update({
        "fault_time_s": fault,
        "repair_time_s": repair,
        "dissonant_segments_after_fault": len(dissonant),
        "fault_recovery_s": (dissonant[-1].start_time + segment_duration - fault
                             if dissonant else 0.0),
        "tracking_stops_after_fault": sum(1 for r in during if r.index in tracking),
        "throughput_before_repair_per_min": (reached / ((end - start) / 60.0)
                                             if end > start else None),
    })
    return out


def inhibited_mask(change: np.ndarray, fraction: float = 0.5) -> np.ndarray:
    """(K,) bool: the neurons whose learned change is at or below ``fraction`` of the most
    negative one (docs/scale.md's inhibited area, the fault study's fraction); none when
    nothing was inhibited."""
    change = np.asarray(change, dtype=float)
    lowest = float(change.min(initial=0.0))
    if not lowest < 0.0:
        return np.zeros(change.shape, dtype=bool)
    return change <= fraction * lowest


def inhibited_volume(change: np.ndarray, spacing: float, dim: int,
                     fraction: float = 0.5) -> float:
    """Area (2-D) or volume (3-D) of the inhibited neurons (``inhibited_mask``), each
    counting for one grid cell, spacing^dim (normalized units^dim)."""
    return float(np.count_nonzero(inhibited_mask(change, fraction))) * spacing ** dim


# Midpoints per axis of each obstacle's bounding box in ``obstacle_volume``: the
# volume of a ball is then exact to about 1e-4 (tests/core/test_volume.py).
_VOLUME_POINTS = 96


def obstacle_volume(obstacles: Sequence[Obstacle], half_extents: np.ndarray,
                    inflate: float = 0.0, points: int = _VOLUME_POINTS) -> float:
    """Volume (area in 2-D) of the union of ``obstacles``, each grown by ``inflate``,
    clipped to the box |x_i| <= half_extents[i] (normalized units).

    Midpoint quadrature over each obstacle's bounding box (clipped to the box),
    ``points`` cells per axis; a cell inside an earlier obstacle is not counted
    again, so overlapping obstacles count once.
    """
    half = np.asarray(half_extents, dtype=float)
    total = 0.0
    for j, obstacle in enumerate(obstacles):
        center = np.asarray(obstacle.center, dtype=float)
        reach = (0.5 * np.asarray(obstacle.size, dtype=float) if obstacle.is_box
                 else np.full(center.size, float(obstacle.radius))) + inflate
        lo, hi = np.maximum(center - reach, -half), np.minimum(center + reach, half)
        if np.any(hi <= lo):
            continue
        step = (hi - lo) / points
        axes = [lo[i] + step[i] * (np.arange(points) + 0.5) for i in range(center.size)]
        inside = 0
        for first in axes[0]:  # one slice at a time: (points^(D-1), D) points
            grid = np.meshgrid(*([np.array([first])] + axes[1:]), indexing="ij")
            cells = np.stack([g.ravel() for g in grid], axis=-1)
            mine = surface_distance(cells, obstacle) < inflate
            if j:
                mine &= ~inside_any(cells, obstacles[:j], inflate)
            inside += int(np.count_nonzero(mine))
        total += inside * float(np.prod(step))
    return total
