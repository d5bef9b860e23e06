"""``srnn-drake bench soak``: a long kinematic run that checks numerical health.

Runs the kinematic online loop (``srnn_drake/backends/kinematic.py``'s
``run_kinematic``, through its per-segment callback) for many segments with
learning on and obstacles present, without keeping per-segment records, and
reports every ``every`` segments: the largest absolute weight, the process's resident
memory, and what happened in the window. Every plan, executed path,
dissonance, weight change and the weights themselves are checked for NaN/inf
after every segment; the soak stops at the first non-finite value.
"""

from __future__ import annotations

import copy
import os
import resource
import sys
import time
from collections.abc import Callable

import numpy as np

from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.bench.core import format_columns
from srnn_drake.core.metrics import SegmentRecord
from srnn_drake.scenario import Scenario, load_scenario

# Two obstacles, 3 mm execution noise (so dissonance keeps occurring after
# adaptation) and the via-point timeout on, so the task never stalls.
SOAK_SCENARIO = "layout_two_obstacles"
SOAK_OVERRIDES = "{via_timeout: 30.0, kinematic: {noise: 0.01}}"
# Memory counts as bounded when it grows by less than this after the first
# window (allocator and import warm-up happen there).
GROWTH_LIMIT_MB = 5.0


def rss_mb() -> float:
    """Resident memory of this process (MB), from /proc; peak RSS where /proc is missing."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2 ** 20
    except (OSError, ValueError, IndexError):
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2 ** 10  # KB on Linux


def soak_scenario() -> Scenario:
    """The packaged scenario the soak runs by default."""
    return load_scenario(scenario_name=SOAK_SCENARIO, scenario_text=SOAK_OVERRIDES)


def _nonfinite(*arrays) -> bool:
    return not all(np.all(np.isfinite(a)) for a in arrays)


def _new_window() -> dict:
    return dict(collisions=0, learning_segments=0, weight_changes=0, via_points_reached=0,
                via_points_skipped=0)


class _Monitor:
    """The soak's per-segment callback for :func:`run_kinematic`: checks and windows.

    Checks the plan, the executed path, the dissonance, the weight change (its
    sum is non-finite when any entry is) and the weights for NaN/inf, and ends
    the run at the first non-finite value.
    """

    def __init__(self, segments: int, every: int, segment_duration: float,
                 progress: Callable[[dict], None] | None) -> None:
        self.segments, self.every, self.segment_duration = segments, every, segment_duration
        self.progress = progress
        self.windows: list[dict] = []
        self.window = _new_window()
        self.nonfinite_segment: int | None = None
        self.initial_max_abs_weight: float | None = None
        self.tic = time.perf_counter()

    def __call__(self, record: SegmentRecord, method) -> bool:
        # The A* baseline has no weights: its soak checks the paths alone.
        weights = getattr(method, "weights", np.zeros(1))
        if self.initial_max_abs_weight is None:
            initial = getattr(method, "initial_weights", weights)
            self.initial_max_abs_weight = float(np.abs(initial).max())
        self.window["collisions"] += record.collided
        self.window["learning_segments"] += bool(np.any(record.alpha > 0.0))
        self.window["weight_changes"] += record.weight_change_nnz
        self.window["via_points_reached"] += len(record.reached_rows)
        self.window["via_points_skipped"] += len(record.skipped_rows)
        if _nonfinite(record.plan, record.executed, record.alpha, record.weight_change_sum,
                      weights):
            self.nonfinite_segment = record.index
        done = record.index + 1
        if done % self.every == 0 or done == self.segments or self.nonfinite_segment is not None:
            self._close_window(done, weights)
        return self.nonfinite_segment is not None

    def _close_window(self, done: int, weights: np.ndarray) -> None:
        now = time.perf_counter()
        last = self.windows[-1]["segments"] if self.windows else 0
        row = dict(segments=done, sim_time_s=done * self.segment_duration,
                   max_abs_weight=float(np.abs(weights).max()),
                   min_weight=float(weights.min()), rss_mb=rss_mb(), **self.window,
                   ms_per_segment=1e3 * (now - self.tic) / (done - last))
        self.windows.append(row)
        if self.progress is not None:
            self.progress(row)
        self.window, self.tic = _new_window(), now


def soak(segments: int = 20_000, every: int = 1000, scenario: Scenario | None = None,
         progress: Callable[[dict], None] | None = None) -> dict:
    """Run ``segments`` segments of the kinematic loop; a report row every ``every``.

    The loop is :func:`srnn_drake.backends.kinematic.run_kinematic` itself
    (so ``initial_model`` and every other scenario field count), keeping no
    per-segment records.

    Returns:
        ``windows``: one row per window (segment count, sim time, max |w|,
        RSS, collisions, learning segments, via points reached and skipped,
        weight entries changed, ms per segment); ``nonfinite_segment``: the
        first segment with a NaN/inf (None: none); totals and the memory
        verdict.
    """
    if segments < 1 or every < 1:
        raise ValueError(f"segments and every must be >= 1, got {segments}, {every}")
    name = "custom" if scenario is not None else SOAK_SCENARIO
    scenario = copy.deepcopy(scenario) if scenario is not None else soak_scenario()
    segment_duration = scenario.planner.steps * scenario.planner.step_duration
    scenario.simulation_duration = segments * segment_duration
    monitor = _Monitor(segments, every, segment_duration, progress)
    tic = time.perf_counter()
    run_kinematic(scenario, on_segment=monitor)
    windows = monitor.windows
    rss = [w["rss_mb"] for w in windows]
    growth = rss[-1] - rss[0]
    return {
        "scenario": name,
        "grid_size": scenario.network.grid_size,
        "segments": windows[-1]["segments"],
        "sim_time_s": windows[-1]["sim_time_s"],
        "wall_time_s": time.perf_counter() - tic,
        "nonfinite_segment": monitor.nonfinite_segment,
        "initial_max_abs_weight": monitor.initial_max_abs_weight,
        "max_abs_weight": max(w["max_abs_weight"] for w in windows),
        **{key: sum(w[key] for w in windows)
           for key in ("collisions", "learning_segments", "via_points_reached",
                       "via_points_skipped")},
        "rss_first_window_mb": rss[0],
        "rss_last_mb": rss[-1],
        "rss_growth_after_first_window_mb": growth,
        "memory_bounded": growth < GROWTH_LIMIT_MB,
        "windows": windows,
    }


def format_soak_table(result: dict) -> str:
    """A plain-text table of :func:`soak`'s result."""
    bad = result["nonfinite_segment"]
    nonfinite = "none" if bad is None else f"at segment {bad}"
    head = (f"soak: {result['segments']} segments ({result['sim_time_s']:.0f} sim s) of "
            f"{result['scenario']}, grid {result['grid_size']}, "
            f"{result['wall_time_s']:.0f} s wall\n"
            f"non-finite values: {nonfinite}; max |w| {result['max_abs_weight']:.3f} "
            f"(initial {result['initial_max_abs_weight']:.3f}); "
            f"RSS {result['rss_first_window_mb']:.1f} -> {result['rss_last_mb']:.1f} MB "
            f"({'bounded' if result['memory_bounded'] else 'GROWING'})")
    columns = [("segments", "segments", 9, ""), ("max|w|", "max_abs_weight", 8, ".3f"),
               ("min w", "min_weight", 9, ".3f"), ("RSS_MB", "rss_mb", 8, ".1f"),
               ("coll", "collisions", 5, ""), ("learn", "learning_segments", 6, ""),
               ("reached", "via_points_reached", 8, ""), ("skipped", "via_points_skipped", 8, ""),
               ("ms/seg", "ms_per_segment", 7, ".2f")]
    return "\n".join([head, *format_columns(columns, result["windows"])])


def soak_command(segments: int, as_json: bool) -> int:
    """Run the soak with a progress line per window on stderr; print the report."""
    import json

    def progress(row: dict) -> None:
        print(f"soak: {row['segments']}/{segments} segments, max |w| "
              f"{row['max_abs_weight']:.3f}, RSS {row['rss_mb']:.1f} MB", file=sys.stderr)

    result = soak(segments, every=max(1, min(1000, segments // 10)), progress=progress)
    print(json.dumps(result, indent=2) if as_json else format_soak_table(result))
    return 0 if result["nonfinite_segment"] is None else 1
