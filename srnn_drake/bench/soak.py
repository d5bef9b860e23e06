"""``srnn-drake bench soak``: a long kinematic run that checks numerical health.

Runs the kinematic online loop (plan, execute, update the task, learn, as in
``srnn_drake/backends/kinematic.py``) for many segments with learning on and
obstacles present, without keeping per-segment records, and reports every
``every`` segments: the largest absolute weight, the process's resident
memory, and what happened in the window. Every plan, executed path,
dissonance, weight change and the weights themselves are checked for NaN/inf
after every segment; the soak stops at the first non-finite value.
"""

from __future__ import annotations

import os
import resource
import sys
import time
from collections.abc import Callable

import numpy as np

from srnn_drake.bench.core import format_columns
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.task import TaskState, update_task
from srnn_drake.backends.network_setup import make_rngs
from srnn_drake.backends.point_tool import execute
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


def _nonfinite(*arrays: np.ndarray) -> bool:
    return not all(np.all(np.isfinite(a)) for a in arrays)


def soak(segments: int = 20_000, every: int = 1000, scenario: Scenario | None = None,
         progress: Callable[[dict], None] | None = None) -> dict:
    """Run ``segments`` segments; a report row every ``every`` segments.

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
    scenario = scenario if scenario is not None else soak_scenario()
    scenario.validate()
    rngs = make_rngs(scenario.random_seed)
    srnn = Srnn(scenario.network, scenario.planner, scenario.learner, scenario.via_points,
                rngs["context"])
    weights = srnn.initial_weights()
    initial_max = float(np.abs(weights).max())
    retract, retract_speed = scenario.retract()
    step = scenario.planner.step_duration
    times = step * np.arange(scenario.planner.steps + 1)
    segment_duration = scenario.planner.steps * step
    task = TaskState()
    position = scenario.start()
    plan, _, _ = srnn.plan(weights, position, task.active, rngs["planner"])
    windows: list[dict] = []
    window = dict(collisions=0, learning_segments=0, weight_changes=0)
    before = TaskState()
    nonfinite_segment = None
    tic = window_tic = time.perf_counter()
    for index in range(segments):
        start_time = index * segment_duration
        execution = execute(plan.positions, position, step, scenario.obstacles,
                            scenario.tool_radius, scenario.kinematic.lag,
                            scenario.kinematic.noise, rngs["noise"], retract,
                            retract_speed)
        task = update_task(task, execution.executed, srnn.via_points, scenario.via_tolerance,
                           times=start_time + times, timeout=scenario.via_timeout).state
        position = execution.executed[-1]
        next_plan, _, _ = srnn.plan(weights, position, task.active, rngs["planner"],
                                    start_time + segment_duration)
        result = srnn.learn(plan.positions, execution.executed, rngs["learner"],
                            execution.stop_step)
        result.change.apply(weights)
        window["collisions"] += execution.stop_step is not None
        window["learning_segments"] += result.learned
        window["weight_changes"] += result.change.nnz
        if _nonfinite(plan.positions, execution.executed, result.alpha, result.change.delta,
                      weights):
            nonfinite_segment = index
        plan = next_plan
        done = index + 1
        if done % every == 0 or done == segments or nonfinite_segment is not None:
            now = time.perf_counter()
            row = dict(segments=done, sim_time_s=done * segment_duration,
                       max_abs_weight=float(np.abs(weights).max()),
                       min_weight=float(weights.min()), rss_mb=rss_mb(), **window,
                       via_points_reached=task.reached - before.reached,
                       via_points_skipped=task.skipped - before.skipped,
                       ms_per_segment=1e3 * (now - window_tic) / (done - _last(windows)))
            windows.append(row)
            if progress is not None:
                progress(row)
            window = dict(collisions=0, learning_segments=0, weight_changes=0)
            before, window_tic = task, now
        if nonfinite_segment is not None:
            break
    rss = [w["rss_mb"] for w in windows]
    growth = rss[-1] - rss[0]
    return {
        "scenario": name,
        "grid_size": scenario.network.grid_size,
        "segments": windows[-1]["segments"],
        "sim_time_s": windows[-1]["sim_time_s"],
        "wall_time_s": time.perf_counter() - tic,
        "nonfinite_segment": nonfinite_segment,
        "initial_max_abs_weight": initial_max,
        "max_abs_weight": max(w["max_abs_weight"] for w in windows),
        "collisions": sum(w["collisions"] for w in windows),
        "learning_segments": sum(w["learning_segments"] for w in windows),
        "via_points_reached": task.reached,
        "via_points_skipped": task.skipped,
        "rss_first_window_mb": rss[0],
        "rss_last_mb": rss[-1],
        "rss_growth_after_first_window_mb": growth,
        "memory_bounded": growth < GROWTH_LIMIT_MB,
        "windows": windows,
    }


def _last(windows: list[dict]) -> int:
    return windows[-1]["segments"] if windows else 0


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
