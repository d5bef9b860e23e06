"""Seeded multi-run evaluation of learner variants (``srnn-drake ablate``).

Runs every (layout, condition, seed) on the kinematic backend (a preset of
:mod:`srnn_drake.study.engine`), and aggregates the acceptance metrics of
docs/learning.md in the cells of :mod:`srnn_drake.study.tables`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.files import atomic_write_text
from srnn_drake.study import tables
from srnn_drake.study.engine import RunSpec, require_ok, run_specs
from srnn_drake.study.tables import median, median_iqr, number

if TYPE_CHECKING:  # the backends import pydrake; the CLI parser imports this
    from srnn_drake.backends.result import RunResult

LAYOUTS = ("e1", "layout_top_small", "layout_triangle", "layout_pentagon",
           "layout_two_obstacles")

# Each condition is a YAML override applied to the layout's scenario.
CONDITIONS: dict[str, str] = {
    "default": "{}",
    "no_learning": "{learner: {enabled: false}}",
    # The rule as the paper states it, with the paper's start after a stop.
    "paper": ("{learner: {preset: paper}, planner: {start_after_stop: same, method: forward, "
              "route: average}}"),
    # The default until issue 12's fourth round (docs/learning.md 6.9).
    "inhibit_only": ("{learner: {preset: inhibit_only}, planner: {start_after_stop: same, "
                     "method: forward, route: average}}"),
    # The forward sampler with today's learner (the default before the lookahead planner).
    "forward": "{planner: {method: forward, route: average}}",
    "eta=1": "{learner: {eta: 1.0}}",
    "alpha_max=0.3": "{learner: {alpha_max: 0.3}}",
    "data_after_stop=keep": "{learner: {data_after_stop: keep}}",
    "replay=sampled": "{learner: {replay_mode: sampled}}",
    "metric=squared_l2": "{learner: {metric: squared_l2}}",
    "responsibility_width=init": "{learner: {responsibility_width: 0.0}}",
    "gating=segment_peak": "{learner: {gating: segment_peak}}",
    "post_stop=retract": "{station: {safety: {post_stop: retract}}}",
    "noise_3mm": "{kinematic: {noise: 0.01}}",
    "no_learning_noise_3mm": "{learner: {enabled: false}, kinematic: {noise: 0.01}}",
    # The conditions of the evaluation at scale (srnn-drake sweep, docs/results/).
    "full": "{}",
    # One sampled encoding per experience instead of R replays.
    "no_replay": "{learner: {replay_mode: sampled, replays: 1}}",
    # No dissonance: every step of every segment learns at the full method's
    # mean per-step alpha (0.00043, the median over kinematic E1 seeds 0-4).
    "constant_lr": "{learner: {gating: constant, constant_alpha: 0.00043}}",
    # Keep every sample: within 180 degrees of the reference is always true.
    "no_rejection": "{planner: {rejection_angle_deg: 180.0}}",
    # 30 x 30 neurons: the default network sampled twice as finely. Widths in
    # grid spacings keep their workspace size (x 29/14) and eta grows by
    # (29/14)^4 (srnn_drake.study.resolution.scaled_network(30), docs/speed.md).
    "grid30": ("{network: {grid_size: 30, recurrent_width: 4.14286}, "
               "learner: {responsibility_width: 3.10714, eta: 1288.78}}"),
    "astar": "{method: astar}",
}
# Collisions must have stopped this long before the end of the run.
QUIET_PERIOD_S = 300.0
# A run is stuck when it has reached no via point for this long at its end.
STUCK_PERIOD_S = 60.0


def _measure(spec: RunSpec, result: RunResult) -> dict:
    """One row of the evaluation: the run's identity and acceptance metrics."""
    row = {"layout": spec.tags["layout"], "condition": spec.tags["condition"],
           "seed": spec.seed}
    row.update(acceptance_metrics(result.summary))
    return row


def acceptance_metrics(s: dict) -> dict:
    """The acceptance metrics of docs/learning.md, derived from one run's summary."""
    last = s["last_collision_time_s"]
    near = s.get("weight_change_near_obstacles") or {}
    # Adaptation is per obstacle: from its first collision to its last one,
    # and from its first collision to the last plan that hits it.
    hit_lags = [o["last_planned_hit_segment"] - o["first_collision_segment"]
                for o in s["per_obstacle"]
                if o["first_collision_segment"] is not None
                and o["last_planned_hit_segment"] is not None]
    adaptation = [o["adaptation_time_s"] for o in s["per_obstacle"]
                  if o["adaptation_time_s"] is not None]
    last_via = s["last_via_point_time_s"]
    return {
        "collisions": s["collisions"],
        "stopped_for_good": last is None or last < s["sim_time_s"] - QUIET_PERIOD_S,
        "adaptation_time_s": max(adaptation) if adaptation else None,
        "planned_hit_lag_segments": max(hit_lags) if hit_lags else None,
        "stuck": last_via is None or last_via < s["sim_time_s"] - STUCK_PERIOD_S,
        "via_points_reached": s["via_points_reached"],
        "throughput_per_min": s["throughput_per_min"],
        "left": s["detours"]["left"], "right": s["detours"]["right"],
        "near_share": near.get("share"), "near_mean": near.get("near_mean"),
        "wall_time_s": s["wall_time_s"],
    }


def run_all(specs: Sequence[RunSpec], workers: int = 2, progress=None,
            desc: str | None = None) -> list[dict]:
    """Run every spec (in ``workers`` processes); rows come back in spec order."""
    outcomes = run_specs(specs, _measure, execution="process" if workers > 1 else "serial",
                         workers=workers, progress=progress, desc=desc)
    return require_ok(outcomes)


def make_specs(layouts: Iterable[str], conditions: Iterable[str], seeds: Iterable[int],
               duration: float) -> list[RunSpec]:
    """Every (layout, condition, seed) as a kinematic run of ``duration`` seconds."""
    unknown = [c for c in conditions if c not in CONDITIONS]
    if unknown:
        raise ConfigError(f"unknown condition(s) {unknown}; choose from {list(CONDITIONS)}")
    return [RunSpec(scenario=layout, overrides=(CONDITIONS[condition],), seed=seed,
                    duration=duration, label=f"{layout},{condition}",
                    tags={"layout": layout, "condition": condition})
            for layout in layouts for condition in conditions for seed in seeds]


def aggregate(rows: Sequence[dict]) -> list[dict]:
    """One row per (layout, condition) with the acceptance metrics (median [IQR] cells)."""
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in rows:
        groups.setdefault((row["layout"], row["condition"]), []).append(row)
    baseline = {layout: median(r["throughput_per_min"] for r in group)
                for (layout, condition), group in groups.items() if condition == "no_learning"}
    return [_aggregate_group(layout, condition, group, baseline.get(layout))
            for (layout, condition), group in groups.items()]


def _aggregate_group(layout: str, condition: str, group: Sequence[dict],
                     base: float | None) -> dict:
    collided = [r for r in group if r["collisions"] > 0]
    throughput = median(r["throughput_per_min"] for r in group)
    return {
        "layout": layout, "condition": condition, "seeds": len(group),
        "stopped_for_good": sum(r["stopped_for_good"] for r in group),
        "stuck": sum(r["stuck"] for r in group),
        "collisions": median_iqr([r["collisions"] for r in group], 0),
        "adaptation_time_s": median_iqr([r["adaptation_time_s"] for r in collided]),
        "planned_hit_lag_segments": median_iqr(
            [r["planned_hit_lag_segments"] for r in collided], 0),
        "throughput_per_min": median_iqr([r["throughput_per_min"] for r in group]),
        "throughput_ratio": (None if base is None or throughput is None
                             else math.inf if base == 0 else throughput / base),
        "left_right": f"{sum(r['left'] for r in group)}/{sum(r['right'] for r in group)}",
        "both_sides": sum(1 for r in group if r["left"] > 0 and r["right"] > 0),
        "near_share": median_iqr([r["near_share"] for r in group], 2),
        "near_mean_negative": sum(1 for r in group
                                  if r["near_mean"] is not None and r["near_mean"] < 0),
    }


COLUMNS = [
    ("layout", "layout"), ("condition", "condition"), ("seeds", "seeds"),
    ("stopped_for_good", "stopped for good"), ("stuck", "stuck"),
    ("collisions", "colliding segments"),
    ("adaptation_time_s", "first→last collision (s)"),
    ("planned_hit_lag_segments", "last planned hit − first collision (segments)"),
    ("throughput_per_min", "via points / min"), ("throughput_ratio", "× no learning"),
    ("left_right", "detours L/R"), ("both_sides", "seeds with both sides"),
    ("near_share", "share of |Δw| near obstacle"), ("near_mean_negative", "near change < 0"),
]


def markdown_table(table: Sequence[dict]) -> str:
    """The aggregate as a Markdown table (median [IQR] per cell)."""
    return tables.markdown_table(
        [title for _, title in COLUMNS],
        ([number(row[key], 1) if isinstance(row[key], float) or row[key] is None
          else str(row[key]) for key, _ in COLUMNS] for row in table))


def ablate_command(*, layouts: Sequence[str], conditions: Sequence[str], seeds: Sequence[int],
                   duration: float, workers: int, out: str | None = None,
                   csv_path: str | None = None) -> int:
    """Run the evaluation, print the table, optionally write it and the per-run rows."""
    from srnn_drake.scenario import default_scenario_file, scenario_names

    known = scenario_names(default_scenario_file())
    unknown = [name for name in layouts if name not in known]
    if unknown:
        raise ConfigError(f"unknown layout(s) {unknown}; choose from {known}")
    specs = make_specs(layouts, conditions, seeds, duration)
    rows = run_all(specs, workers, desc="ablate")
    table = markdown_table(aggregate(rows))
    command = (f"srnn-drake ablate --layouts {','.join(layouts)} --conditions "
               f"{','.join(conditions)} --seeds {tables.format_seeds(seeds)} "
               f"--duration {duration:g}")
    text = (f"Kinematic backend, {duration:g} s per run. Regenerate with:\n\n"
            f"    {command}\n\n{table}\n")
    print(text)
    if out:
        atomic_write_text(out, text)
    if csv_path:
        tables.write_csv(csv_path, rows)
    return 0
