"""``srnn-drake experiment e1|e2``: the paper's experiments over seeds, with figures.

E1 runs each seed with and without learning and draws the comparison (the
paper's Fig. 3: paths without learning, paths with learning, weight change).
E2 trains E1, saves the model and runs E2 (a second, unknown obstacle) from
it (the paper's Fig. 4).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from srnn_drake.core.files import atomic_write_text
from srnn_drake.study import tables
from srnn_drake.study.engine import RunSpec, require_ok, run_specs
from srnn_drake.study.tables import median, number

E1_KEYS = ("collisions", "adaptation_time_s", "last_collision_time_s", "via_points_reached",
           "throughput_per_min", "planned_hits_after_adaptation", "learning_segments",
           "realtime_factor", "wall_time_s", "max_penetration_mm")


NO_LEARNING = "{learner: {enabled: false}}"


def _spec(name: str, seed: int, condition: str, out: Path, backend: str,
          duration: float | None, model: Path | None = None) -> RunSpec:
    overrides = (NO_LEARNING,) if condition == "no_learning" else ()
    return RunSpec(scenario=name, overrides=overrides, backend=backend, seed=seed,
                   duration=duration, model=None if model is None else str(model),
                   out=str(out / f"{name}-seed{seed}-{condition}"), label=f"{name} {condition}",
                   tags={"condition": condition})


def _run(specs: list[RunSpec], workers: int) -> dict:
    """Run the specs; (seed, condition) -> summary."""
    outcomes = run_specs(specs, execution="process" if workers > 1 else "serial",
                         workers=workers, desc="experiment")
    return {(spec.seed, spec.tags["condition"]): summary
            for spec, summary in zip(specs, require_ok(outcomes))}


def experiment_e1(out: Path, seeds: list[int], backend: str, workers: int,
                  duration: float | None = None) -> dict:
    """E1 with and without learning per seed, the Fig. 3 comparison and the tables."""
    rows = _run([_spec("e1", s, condition, out, backend, duration)
                 for s in seeds for condition in ("learning", "no_learning")], workers)
    _figure_e1(out, seeds)
    return _write_table(out, "e1", rows)


def experiment_e2(out: Path, seeds: list[int], backend: str, workers: int,
                  duration: float | None = None) -> dict:
    """E2 from each seed's E1 model (trained first where missing), Fig. 4 and the tables."""
    trained = [out / f"e1-seed{s}-learning" for s in seeds]
    missing = [s for s, folder in zip(seeds, trained) if not (folder / "model.npz").exists()]
    if missing:
        _run([_spec("e1", s, "learning", out, backend, duration) for s in missing], workers)
    rows = _run([_spec("e2", s, "learning", out, backend, duration, folder / "model.npz")
                 for s, folder in zip(seeds, trained)], workers)
    _figure_e2(out, seeds)
    return _write_table(out, "e2", rows)


def _write_table(out: Path, name: str, rows: dict) -> dict:
    header = (["seed", "condition", *E1_KEYS, "per-obstacle collisions",
               "per-obstacle adaptation (s)"])
    lines = []
    for (seed, condition), s in sorted(rows.items()):
        per = s["per_obstacle"]
        lines.append([seed, condition, *(number(s.get(k)) for k in E1_KEYS),
                      ", ".join(str(o["collisions"]) for o in per),
                      ", ".join(number(o["adaptation_time_s"]) for o in per)])
    text = [f"# {name}: per seed and condition", "", tables.markdown_table(header, lines),
            "", "Medians:", ""]
    medians = {}
    for condition in sorted({c for _, c in rows}):
        group = [s for (_, c), s in rows.items() if c == condition]
        medians[condition] = {k: median(g.get(k) for g in group) for k in E1_KEYS}
        medians[condition]["collision_free_last_300s"] = sum(
            1 for g in group if g["last_collision_time_s"] is None
            or g["last_collision_time_s"] < g["sim_time_s"] - 300)
        text.append(f"- {condition}: " + ", ".join(
            f"{k} {number(v)}" for k, v in medians[condition].items()))
    atomic_write_text(out / f"{name}.md", "\n".join(text) + "\n")
    atomic_write_text(out / f"{name}.json", json.dumps(
        {"runs": {f"{seed}-{c}": s for (seed, c), s in rows.items()}, "medians": medians},
        indent=2, default=float))
    return medians


def _figure_e1(out: Path, seeds: list[int]) -> None:
    """Fig. 3 A/B/C for the first seed: paths without and with learning, weight change."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from srnn_drake.figures import EARLY_SEGMENTS, draw_plans, draw_weight_change, draw_workspace
    from srnn_drake.scenario import load_scenario

    scenario = load_scenario(scenario_name="e1")
    via = np.asarray(scenario.via_points)
    seed = seeds[0]
    fig, axes = plt.subplots(1, 3, figsize=(15, 5), constrained_layout=True)
    for ax, label, title in ((axes[0], "no_learning", "A: without learning"),
                             (axes[1], "learning", "B: with learning")):
        log = np.load(out / f"e1-seed{seed}-{label}" / "log.npz")
        draw_workspace(ax, via, scenario.obstacles)
        draw_plans(ax, log["plan"])
        ax.set_title(title)
    log = np.load(out / f"e1-seed{seed}-learning" / "log.npz")
    draw_weight_change(axes[2], log["weight_change_incoming_mean"],
                       scenario.network.grid_size, scenario.obstacles)
    axes[2].set_title("C: weight change")
    fig.suptitle(f"E1, seed {seed}: mental plans (blue: first {EARLY_SEGMENTS} segments, "
                 "orange: the rest) and the learned change")
    fig.savefig(out / "e1_fig3.png", dpi=110)
    plt.close(fig)


def _figure_e2(out: Path, seeds: list[int]) -> None:
    """Fig. 4 for the first seed: plans, dissonance over time, weight change in E2."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from srnn_drake.figures import draw_plans, draw_weight_change, draw_workspace
    from srnn_drake.scenario import load_scenario

    scenario = load_scenario(scenario_name="e2")
    seed = seeds[0]
    log = np.load(out / f"e2-seed{seed}-learning" / "log.npz")
    fig, axes = plt.subplots(1, 3, figsize=(15, 5), constrained_layout=True)
    draw_workspace(axes[0], np.asarray(scenario.via_points), scenario.obstacles)
    draw_plans(axes[0], log["plan"])
    axes[0].set_title("A: mental plans (started from the E1 model)")
    step = scenario.planner.step_duration
    times = (log["start_time"][:, None] + step * np.arange(1, log["alpha"].shape[1] + 1)).ravel()
    axes[1].plot(times, log["alpha"].ravel(), lw=0.8)
    axes[1].axhline(scenario.learner.threshold, color="k", ls="--", lw=0.8, label="threshold")
    axes[1].set_xlim(0, min(60.0, times.max()))
    axes[1].set_xlabel("time (s)")
    axes[1].set_title("B: cognitive dissonance, first minute")
    axes[1].legend()
    draw_weight_change(axes[2], log["weight_change_incoming_mean"],
                       scenario.network.grid_size, scenario.obstacles,
                       label="mean incoming weight change in E2")
    axes[2].set_title("C: what E2 changed")
    fig.suptitle(f"E2, seed {seed}: the first obstacle is known, the second learned online")
    fig.savefig(out / "e2_fig4.png", dpi=110)
    plt.close(fig)
