"""``srnn-drake bench core``: planning and learning cost of the numpy core.

Timings are medians over repetitions on this machine; they are reports,
not tests.
"""

from __future__ import annotations

import platform
import time
import tracemalloc
from collections.abc import Callable

import numpy as np

from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.srnn import Srnn

GRID_SIZES = (15, 30, 60)


def _median_ms(fn: Callable[[], object], repetitions: int) -> float:
    times = np.empty(repetitions)
    for i in range(repetitions):
        tic = time.perf_counter()
        fn()
        times[i] = time.perf_counter() - tic
    return float(1e3 * np.median(times))


def collision_experience(steps: int) -> tuple[np.ndarray, np.ndarray, int]:
    """A mental plan moving 0.6 units straight up, executed until a stop at step 4."""
    plan = np.column_stack([np.full(steps + 1, 0.3), np.linspace(-0.5, 0.1, steps + 1)])
    stop = 4
    executed = plan.copy()
    executed[stop:] = plan[stop - 1] + 0.5 * (plan[stop] - plan[stop - 1])
    return plan, executed, stop


def bench_grid(n: int, repetitions: int, seed: int = 0) -> dict:
    """Plan and learn timings and memory for one grid size.

    ``learn_ms`` is the paper's learner (R = 20 sampled replays);
    ``learn_default_ms`` the default preset (expected update).
    """
    rng = np.random.default_rng(seed)
    planner = PlannerParams()
    network = NetworkParams(grid_size=n)
    srnn = Srnn(network, planner, LearnerParams(preset="paper"), [[0.6, 0.6]], rng)
    default = Srnn(network, planner, LearnerParams(preset="default"), [[0.6, 0.6]], rng)
    weights = srnn.initial_weights()
    start = np.array([-0.6, -0.6])
    plan, executed, stop = collision_experience(planner.steps)

    plan_ms = _median_ms(lambda: srnn.plan(weights, start, 0, rng), repetitions)
    learn_ms = _median_ms(lambda: srnn.learn(plan, executed, rng, stop), repetitions)
    learn_default_ms = _median_ms(lambda: default.learn(plan, executed, rng, stop), repetitions)
    result = srnn.learn(plan, executed, rng, stop)
    tracemalloc.start()
    srnn.plan(weights, start, 0, rng)
    srnn.learn(plan, executed, rng, stop)
    default.learn(plan, executed, rng, stop)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return {
        "grid_size": n,
        "neurons": n * n,
        "plan_ms": plan_ms,
        "learn_ms": learn_ms,
        "learn_default_ms": learn_default_ms,
        "learn_active_steps": int(np.count_nonzero(result.alpha)),
        "weight_change_nnz": result.change.nnz,
        "weight_change_nnz_default": default.learn(plan, executed, rng, stop).change.nnz,
        "weights_mb": weights.nbytes / 2 ** 20,
        "plan_learn_peak_mb": peak / 2 ** 20,
    }


def bench_core(repetitions: int = 200, grid_sizes: tuple[int, ...] = GRID_SIZES) -> dict:
    """Benchmark every grid size."""
    planner = PlannerParams()
    return {
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
        "repetitions": repetitions,
        "samples": planner.samples,
        "steps": planner.steps,
        "replays": LearnerParams().replays,
        "grids": [bench_grid(n, repetitions) for n in grid_sizes],
    }


def format_columns(columns: list[tuple[str, str, int, str]], rows: list[dict]) -> list[str]:
    """Right-aligned text columns: a header line, then one line per row.

    Args:
        columns: (title, key in the row, width, format such as ".3f") per column.
    """
    lines = [" ".join(f"{title:>{width}}" for title, _, width, _ in columns)]
    lines += [" ".join(f"{row[key]:>{width}{fmt}}" for _, key, width, fmt in columns)
              for row in rows]
    return lines


def format_core_table(result: dict) -> str:
    """A plain-text table of :func:`bench_core`'s result."""
    head = ("learn_ms: paper learner (sampled replays); learn_default_ms: default preset "
            "(expected update)\n"
            f"core benchmark: S={result['samples']} samples, T={result['steps']} steps, "
            f"R={result['replays']} replays, "
            f"median of {result['repetitions']}")
    columns = [("n", "grid_size", 4, ""), ("K", "neurons", 6, ""),
               ("plan_ms", "plan_ms", 9, ".3f"), ("learn_ms", "learn_ms", 9, ".3f"),
               ("learn_default_ms", "learn_default_ms", 17, ".3f"),
               ("weights_MB", "weights_mb", 11, ".2f"),
               ("peak_MB", "plan_learn_peak_mb", 8, ".2f")]
    return "\n".join([head, *format_columns(columns, result["grids"])])
