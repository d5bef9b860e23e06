"""``srnn-drake bench core``: planning and learning cost of the numpy core.

Timings are medians over repetitions on this machine; they are reports,
not tests.
"""

from __future__ import annotations

import os
import platform
import time
import tracemalloc
from collections.abc import Callable

import numpy as np

from srnn_drake.core.learning import _expected_change, data_step_mask, dissonance
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.weights import BandedWeights, memory_bytes, storage_of

GRID_SIZES = (15, 30, 60)


# The clock of every timing: wall time, or this process's CPU time (all its
# threads) for a machine busy with other work. Set by ``bench_core``.
_CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}
_clock = time.perf_counter


def _median_ms(fn: Callable[[], object], repetitions: int) -> float:
    times = np.empty(repetitions)
    for i in range(repetitions):
        tic = _clock()
        fn()
        times[i] = _clock() - tic
    return float(1e3 * np.median(times))


def collision_experience(steps: int) -> tuple[np.ndarray, np.ndarray, int]:
    """A mental plan moving 0.6 units straight up, executed until a stop at step 4."""
    plan = np.column_stack([np.full(steps + 1, 0.3), np.linspace(-0.5, 0.1, steps + 1)])
    stop = 4
    executed = plan.copy()
    executed[stop:] = plan[stop - 1] + 0.5 * (plan[stop] - plan[stop - 1])
    return plan, executed, stop


def _network_bytes(srnn: Srnn, weights) -> dict:
    """Bytes the network holds: one copy of the weights, shared tables, context."""
    weights_bytes = memory_bytes(weights)
    shared = weights.stencil.nbytes if isinstance(weights, BandedWeights) else 0
    cached = srnn.context_tables(0)  # both samplers use them (the dense one: every_pattern)
    tables = sum(t.nbytes for _, _, t in cached.groups)
    if not isinstance(weights, BandedWeights) and cached.every_pattern is not None:
        tables += cached.every_pattern.nbytes
    context = sum(theta.nbytes for theta in srnn.context_weights)
    return {"weights_mb": weights_bytes / 2 ** 20, "stencil_mb": shared / 2 ** 20,
            "context_mb": (tables * len(srnn.context_weights) + context) / 2 ** 20,
            "network_mb": (2 * weights_bytes + shared + tables * len(srnn.context_weights)
                           + context) / 2 ** 20}


def learn_split(srnn: Srnn, plan: np.ndarray, executed: np.ndarray, stop: int,
                weights, rng: np.random.Generator, repetitions: int) -> dict:
    """Median ms of each part of one expected-update experience (the default learner).

    ``dissonance``: alpha_t; ``encoding``: the truncated responsibilities of
    both trajectories (on the neurons near them, for banded storage, as
    ``learn`` does); ``update``: the whole expected update (encoding, block
    product on the support, sparse pairs); ``apply``: adding it to the weights.
    """
    params, grid, network = srnn.learner, srnn.grid, srnn.network
    local = storage_of(network) == "banded"
    width = (params.responsibility_width or network.recurrent_width) * grid.spacing
    alpha = dissonance(plan, executed, params)
    rate = params.eta * alpha
    data_rate = rate * data_step_mask(alpha.size, stop, params.data_after_stop)
    change = _expected_change(plan, executed, data_rate, rate, grid, width, params, local)
    target = weights.copy()
    truncation = params.truncation

    def encoding() -> None:
        if local:
            near = grid.near(np.concatenate([plan, executed]), truncation * width)
            grid.local_responsibilities(plan, width, truncation, near)
            grid.local_responsibilities(executed, width, truncation, near)
        else:
            grid.responsibilities(plan, width, truncation)
            grid.responsibilities(executed, width, truncation)

    return {
        "dissonance": _median_ms(lambda: dissonance(plan, executed, params), repetitions),
        "encoding": _median_ms(encoding, repetitions),
        "update": _median_ms(lambda: _expected_change(plan, executed, data_rate, rate, grid,
                                                      width, params, local), repetitions),
        "apply": _median_ms(lambda: change.apply(target), repetitions),
    }


def bench_grid(n: int, repetitions: int, seed: int = 0, reference: bool = True,
               lookahead: bool = True) -> dict:
    """Plan and learn timings and memory for one grid size.

    ``learn_ms`` is the paper's learner (R = 20 sampled replays);
    ``learn_default_ms`` the default preset (expected update), split into
    ``learn_split_ms``. Weights use the default (automatic) storage; with
    ``reference``, ``*_dense_ms`` time the dense reference representation in
    the same run (fewer repetitions on large grids): ``plan_dense_ms`` and
    ``learn_apply_dense_ms`` (default learner + applying its change) against
    ``plan_ms`` and ``learn_apply_ms``; ``*_speedup`` are the ratios.
    """
    rng = np.random.default_rng(seed)
    # The forward sampler (its cost at the default kernel in grid spacings); the
    # lookahead beside it in ``bench_lookahead``.
    planner = PlannerParams(method="forward", route="average")
    network = NetworkParams(grid_size=n)
    srnn = Srnn(network, planner, LearnerParams(preset="paper"), [[0.6, 0.6]], rng)
    default = Srnn(network, planner, LearnerParams(preset="default"), [[0.6, 0.6]], rng)
    weights = srnn.initial_weights()
    start = np.array([-0.6, -0.6])
    plan, executed, stop = collision_experience(planner.steps)
    srnn.plan(weights, start, 0, rng)  # builds the cached context tables

    plan_ms = _median_ms(lambda: srnn.plan(weights, start, 0, rng), repetitions)
    learn_ms = _median_ms(lambda: srnn.learn(plan, executed, rng, stop), repetitions)
    learn_default_ms = _median_ms(lambda: default.learn(plan, executed, rng, stop), repetitions)
    row_lookahead = bench_lookahead(n, repetitions, seed) if lookahead else {}
    result = srnn.learn(plan, executed, rng, stop)
    default_change = default.learn(plan, executed, rng, stop).change
    row = {
        "grid_size": n,
        "neurons": n * n,
        "storage": storage_of(network),
        "band_radius": weights.radius if isinstance(weights, BandedWeights) else None,
        "plan_ms": plan_ms,
        "learn_ms": learn_ms,
        "learn_default_ms": learn_default_ms,
        "plan_learn_default_ms": plan_ms + learn_default_ms,
        "learn_split_ms": learn_split(default, plan, executed, stop, weights, rng,
                                      repetitions),
        "learn_active_steps": int(np.count_nonzero(result.alpha)),
        "weight_change_nnz": result.change.nnz,
        "weight_change_nnz_default": default_change.nnz,
        **_network_bytes(srnn, weights),
        **row_lookahead,
    }
    if isinstance(weights, BandedWeights):
        # Share of one experience's |change| outside the stencil (kept as extra pairs).
        row["band_outside_paper"] = _outside_share(weights, result.change)
        row["band_outside_default"] = _outside_share(weights, default_change)
    if reference:
        dense = NetworkParams(grid_size=n, weight_storage="dense")
        reference_net = Srnn(dense, planner, LearnerParams(preset="paper"), [[0.6, 0.6]], rng)
        dense_weights = reference_net.initial_weights()
        reps = max(2, repetitions // max(1, (n * n) // 225))
        row["plan_dense_ms"] = _median_ms(
            lambda: reference_net.plan(dense_weights, start, 0, rng), reps)
        row["dense_weights_mb"] = dense_weights.nbytes / 2 ** 20
        row["plan_speedup"] = row["plan_dense_ms"] / plan_ms
        dense_default = Srnn(dense, planner, LearnerParams(preset="default"), [[0.6, 0.6]], rng)
        target = dense_weights.copy()
        row["learn_apply_dense_ms"] = _median_ms(
            lambda: dense_default.learn(plan, executed, rng, stop).change.apply(target), reps)
        banded_target = weights.copy()
        row["learn_apply_ms"] = _median_ms(
            lambda: default.learn(plan, executed, rng, stop).change.apply(banded_target), reps)
        row["learn_speedup"] = row["learn_apply_dense_ms"] / row["learn_apply_ms"]
    tracemalloc.start()
    srnn.plan(weights, start, 0, rng)
    srnn.learn(plan, executed, rng, stop)
    default.learn(plan, executed, rng, stop)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    row["plan_learn_peak_mb"] = peak / 2 ** 20
    return row


# E1's via points: the lookahead's horizon follows the longest edge of the loop.
E1_VIA_POINTS = [[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]


def bench_lookahead(n: int, repetitions: int, seed: int = 0) -> dict:
    """The lookahead planner beside the forward sampler on one n x n network, E1's via points.

    The network keeps the 15 x 15 one's transition kernel in workspace units
    (``recurrent_width`` x (n - 1) / 14; at the default width in grid
    spacings a finer grid moves proportionally slower and the horizon grows
    with it). ``lookahead_rules_s``: seconds the rules take (once per network
    and process); ``plan_lookahead_ms``: a plan whose messages are reused (the
    weights unchanged since the last plan toward that via point: every plan in
    free space); ``plan_lookahead_cold_ms``: one that computes them;
    ``plan_forward_ms``: the forward sampler on the same network.
    """
    rng = np.random.default_rng(seed)
    network = NetworkParams(grid_size=n, recurrent_width=2.0 * (n - 1) / 14)
    tic = time.perf_counter()
    ahead = Srnn(network, PlannerParams(method="lookahead"), LearnerParams(), E1_VIA_POINTS,
                 rng)
    rules_s = time.perf_counter() - tic
    forward = Srnn(network, PlannerParams(method="forward", route="average"), LearnerParams(),
                   E1_VIA_POINTS, rng)
    weights, start = ahead.initial_weights(), np.array([-0.6, -0.6])

    def cold() -> None:
        ahead._messages.clear()
        ahead.plan(weights, start, 1, rng)

    ahead.plan(weights, start, 1, rng)
    forward.plan(weights, start, 1, rng)
    reps = max(2, repetitions // max(1, (n * n) // 225))
    return {"plan_lookahead_ms": _median_ms(lambda: ahead.plan(weights, start, 1, rng), reps),
            "plan_lookahead_cold_ms": _median_ms(cold, reps),
            "plan_forward_ms": _median_ms(lambda: forward.plan(weights, start, 1, rng), reps),
            "lookahead_rules_s": rules_s, "lookahead_horizon": ahead.rules.horizon,
            "lookahead_temperature": ahead.rules.temperature,
            "lookahead_recurrent_width": network.recurrent_width}


# The tilted E1 square of the e1_3d scenario and its depth (diagrams/online_adaptation.yaml).
E1_3D_VIA_POINTS = [[-0.6, -0.6, -0.3], [0.6, -0.6, 0.3], [0.6, 0.6, 0.3], [-0.6, 0.6, -0.3]]
E1_3D_DEPTH = 1.0


def bench_threed(repetitions: int, n: int = 15, depth: float = E1_3D_DEPTH,
                 seed: int = 0, coding: str = "full") -> dict:
    """The default planner and learner on the 3-D grid of e1_3d (15 x 15 x 8 by default),
    in the full code or (``coding``) the factorized plane x depth one.

    ``plan_ms``: a lookahead plan whose messages are reused (weights unchanged
    since the last plan toward that via point); ``plan_cold_ms``: one that
    computes them (the first plan after a learning segment);
    ``plan_forward_ms``: the forward sampler; ``learn_ms``: the default
    learner's update of one collision (``collision_experience`` lifted to the
    plane z = 0); ``learn_apply_ms``: that plus applying it to dense weights;
    ``run_weights_mb``: the weight copies a kinematic run holds (weights, their
    start for the weight-change map, the shared untrained prior).
    """
    rng = np.random.default_rng(seed)
    network = NetworkParams(grid_size=n, coding=coding)
    tic = time.perf_counter()
    ahead = Srnn(network, PlannerParams(), LearnerParams(), E1_3D_VIA_POINTS, rng, depth=depth)
    rules = ahead.rules
    rules_s = time.perf_counter() - tic
    forward = Srnn(network, PlannerParams(method="forward", route="average"), LearnerParams(),
                   E1_3D_VIA_POINTS, rng, depth=depth)
    weights, start = ahead.initial_weights(), np.array(E1_3D_VIA_POINTS[0])
    plan2, executed2, stop = collision_experience(ahead.planner.steps)
    plan = np.column_stack([plan2, np.zeros(len(plan2))])
    executed = np.column_stack([executed2, np.zeros(len(executed2))])

    def cold() -> None:
        ahead._messages.clear()
        ahead.plan(weights, start, 1, rng)

    ahead.plan(weights, start, 1, rng)
    forward.plan(weights, start, 1, rng)
    reps = max(2, repetitions // 8)
    target = weights.copy()
    row = {"dims": list(ahead.grid.dims), "neurons": ahead.grid.size,
           "storage": coding if coding != "full" else storage_of(network, 3), "depth": depth,
           "plan_ms": _median_ms(lambda: ahead.plan(weights, start, 1, rng), reps),
           "plan_cold_ms": _median_ms(cold, reps),
           "plan_forward_ms": _median_ms(lambda: forward.plan(weights, start, 1, rng), reps),
           "learn_ms": _median_ms(lambda: ahead.learn(plan, executed, rng, stop), reps),
           "learn_apply_ms": _median_ms(
               lambda: ahead.learn(plan, executed, rng, stop).change.apply(target), reps),
           "weights_mb": memory_bytes(weights) / 2 ** 20,
           "run_weights_mb": 3 * memory_bytes(weights) / 2 ** 20,
           "rules_s": rules_s, "horizon": rules.horizon, "temperature": rules.temperature}
    tracemalloc.start()
    cold()
    ahead.learn(plan, executed, rng, stop)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    row["plan_learn_peak_mb"] = peak / 2 ** 20
    return row


def format_threed_table(rows: list[dict]) -> str:
    """A plain-text table of :func:`bench_threed` rows."""
    columns = [("grid", "grid", 10, ""), ("K", "neurons", 6, ""),
               ("storage", "storage", 12, ""),
               ("plan_ms", "plan_ms", 8, ".3f"), ("cold_ms", "plan_cold_ms", 9, ".3f"),
               ("fwd_ms", "plan_forward_ms", 8, ".3f"), ("learn_ms", "learn_ms", 9, ".3f"),
               ("learn+apply", "learn_apply_ms", 12, ".3f"), ("H", "horizon", 4, ""),
               ("weights_MB", "weights_mb", 11, ".2f"), ("run_MB", "run_weights_mb", 8, ".1f"),
               ("peak_MB", "plan_learn_peak_mb", 8, ".2f")]
    rows = [dict(r, grid="x".join(map(str, r["dims"]))) for r in rows]
    return "\n".join(["3-D (the default lookahead planner and learner, e1_3d's via points):",
                      *format_columns(columns, rows)])


def _outside_share(weights: BandedWeights, change) -> float:
    """Share of a change's summed |delta| that falls outside the band."""
    total = float(np.abs(change.delta).sum())
    if total == 0.0:
        return 0.0
    outside = weights.slots(change.pre, change.post) < 0
    return float(np.abs(change.delta[outside]).sum() / total)


def bench_core(repetitions: int = 200, grid_sizes: tuple[int, ...] = GRID_SIZES,
               reference: bool = True, clock: str = "wall",
               lookahead_grids: tuple[int, ...] = GRID_SIZES, threed: bool = True) -> dict:
    """Benchmark every grid size (and the dense reference, with ``reference``), and
    with ``threed`` the 3-D grid of e1_3d (``bench_threed``).

    ``clock``: "wall" (perf_counter) or "cpu" (process CPU time, which also
    counts BLAS threads but not time spent waiting for a busy machine).
    """
    global _clock
    _clock = _CLOCKS[clock]
    planner = PlannerParams(method="forward")
    return {
        "clock": clock,
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
        "repetitions": repetitions,
        "samples": planner.samples,
        "steps": planner.steps,
        "replays": LearnerParams().replays,
        "grids": [bench_grid(n, repetitions, reference=reference, lookahead=n in lookahead_grids)
                  for n in grid_sizes],
        "threed": ([bench_threed(repetitions), bench_threed(repetitions, coding="plane_depth")]
                   if threed else []),
    }


def add_verdict(result: dict, targets: dict[str, tuple[str, float]], start: float) -> dict:
    """Adds each target and whether it was met, the environment, and the bench's wall time.

    Args:
        targets: metric -> ("<=" or ">=", bound).
        start: ``time.perf_counter()`` when the bench began.
    """
    from importlib import metadata

    result["targets"] = {k: f"{op} {v:g}" for k, (op, v) in targets.items()}
    result["met"] = {k: bool(result[k] <= v if op == "<=" else result[k] >= v)
                     for k, (op, v) in targets.items()}
    result["environment"] = {"drake": metadata.version("drake"),
                             "python": platform.python_version(), "cpus": os.cpu_count(),
                             "load_average_1min": os.getloadavg()[0]}
    result["bench_wall_s"] = time.perf_counter() - start
    return result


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
    head = ("learn_ms: paper learner (sampled replays); learn_def: default preset "
            "(expected update), split into dissonance/encoding/update (incl. "
            "encoding)/apply; "
            "network_MB: two weight copies + shared stencil + context tables\n"
            f"core benchmark: S={result['samples']} samples, T={result['steps']} steps, "
            f"R={result['replays']} replays, "
            f"median of {result['repetitions']}, {result.get('clock', 'wall')} time")
    rows = []
    for grid in result["grids"]:
        row = dict(grid)
        split = grid["learn_split_ms"]
        row["split"] = "/".join(f"{split[k]:.2f}" for k in
                                ("dissonance", "encoding", "update", "apply"))
        row.setdefault("plan_dense_ms", float("nan"))
        for key in ("plan_lookahead_ms", "plan_lookahead_cold_ms", "plan_forward_ms"):
            row.setdefault(key, float("nan"))
        row.setdefault("lookahead_horizon", "-")
        row.setdefault("plan_speedup", float("nan"))
        rows.append(row)
    columns = [("n", "grid_size", 4, ""), ("K", "neurons", 6, ""),
               ("storage", "storage", 7, ""),
               ("plan_ms", "plan_ms", 8, ".3f"), ("dense_ms", "plan_dense_ms", 9, ".3f"),
               ("ahead_ms", "plan_lookahead_ms", 9, ".3f"),
               ("cold_ms", "plan_lookahead_cold_ms", 9, ".3f"),
               ("fwd_ms", "plan_forward_ms", 8, ".3f"), ("H", "lookahead_horizon", 4, ""),
               ("speedup", "plan_speedup", 8, ".1f"),
               ("learn_ms", "learn_ms", 9, ".3f"), ("learn_def", "learn_default_ms", 10, ".3f"),
               ("split_def", "split", 24, ""),
               ("weights_MB", "weights_mb", 11, ".2f"), ("network_MB", "network_mb", 11, ".2f"),
               ("peak_MB", "plan_learn_peak_mb", 8, ".2f")]
    table = "\n".join([head, *format_columns(columns, rows)])
    if result.get("threed"):
        table += "\n" + format_threed_table(result["threed"])
    return table


def band_report(srnn: Srnn, weights, via_index: int = 0, chunk: int = 16,
                max_tv_neurons: int = 900) -> dict:
    """How much the band and a local window would change the model, for given weights.

    For every pre neuron and every context spike pattern of one via point:
    ``far_mass``, the probability of a WTA draw leaving the stencil (what a
    sampler restricted to the stencil would drop; the banded sampler keeps it
    exactly in its far bucket) - its maximum, and its maximum over pre
    neurons of the mean over patterns (weighted by their probability). With
    dense ``weights`` (up to ``max_tv_neurons`` neurons), also ``max_tv``:
    the largest total-variation distance between the dense and the banded
    model's transition distributions.
    """
    banded = weights if isinstance(weights, BandedWeights) else \
        BandedWeights.from_dense(weights, srnn.grid.n, band_radius_of(srnn))
    tables = srnn.context_tables(via_index)
    neurons = tables.theta.shape[0]
    rate = srnn.network.context_rate
    st = banded.stencil
    patterns = np.arange(2 ** neurons)
    bits = (patterns[:, None] >> np.arange(neurons)) & 1
    prob = np.prod(np.where(bits == 1, rate, 1.0 - rate), axis=1)
    size = banded.size
    worst, mean = 0.0, np.zeros(size)
    max_tv = None
    dense = None if isinstance(weights, BandedWeights) else np.asarray(weights)
    if dense is not None and size > max_tv_neurons:
        dense = None  # K x K softmaxes per pattern: too slow on big grids
    if dense is not None:
        max_tv = 0.0
        band_dense = banded.dense()
    for lo in range(0, len(patterns), chunk):
        block = patterns[lo:lo + chunk]
        for p, weight in zip(block, prob[lo:lo + chunk]):
            ectx = tables.exp_drive(np.full(size, p), st.post)
            local = (banded.exp_values * ectx).sum(axis=1)
            far_ctx = np.maximum(tables.total(np.array([p]))[0] - ectx.sum(axis=1), 0.0)
            far_ctx[st.covers] = 0.0
            if banded.extra_delta.size:
                far_ctx = far_ctx + np.bincount(
                    banded.extra_pre, minlength=size,
                    weights=banded.extra_factor * tables.exp_drive(
                        np.full(banded.extra_post.size, p), banded.extra_post[:, None])[:, 0])
            far = banded.exp_far * np.maximum(far_ctx, 0.0)
            share = far / (local + far)
            worst = max(worst, float(share.max()))
            mean += weight * share
            if dense is not None:
                drive = np.log(tables.exp_drive(np.array([p]), np.arange(size)[None])[0])
                u_dense = dense + drive
                u_band = band_dense + drive
                for u in (u_dense, u_band):
                    u -= u.max(axis=1, keepdims=True)
                pd = np.exp(u_dense)
                pd /= pd.sum(axis=1, keepdims=True)
                pb = np.exp(u_band)
                pb /= pb.sum(axis=1, keepdims=True)
                max_tv = max(max_tv, float(0.5 * np.abs(pd - pb).sum(axis=1).max()))
    return {"far_mass_max": worst, "far_mass_mean_max": float(mean.max()),
            "max_tv": max_tv, "band_dropped_abs": banded.dropped,
            "extra_pairs": int(banded.extra_delta.size)}


def band_radius_of(srnn: Srnn) -> int:
    from srnn_drake.core.weights import band_radius
    return band_radius(srnn.network)
