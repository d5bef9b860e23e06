"""``srnn-drake experiment e1|e2``: the paper's experiments over seeds, with figures.

E1 runs each seed with and without learning and draws the comparison (the
paper's Fig. 3: paths without learning, paths with learning, weight change).
E2 trains E1, saves the model and runs E2 (a second, unknown obstacle) from
it (the paper's Fig. 4).
"""

from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from srnn_drake.core.files import atomic_write_text

E1_KEYS = ("collisions", "adaptation_time_s", "last_collision_time_s", "via_points_reached",
           "throughput_per_min", "planned_hits_after_adaptation", "learning_segments",
           "realtime_factor", "wall_time_s", "max_penetration_mm")


def _run(job: tuple) -> dict:
    """One run in a worker process: (scenario name, seed, overrides, model, out, backend)."""
    from srnn_drake.run import run_backend
    from srnn_drake.run_folder import write_run_folder
    from srnn_drake.scenario import load_scenario

    name, seed, text, model, out, backend, duration = job
    scenario = load_scenario(scenario_name=name, scenario_text=text)
    scenario.random_seed = seed
    if duration is not None:
        scenario.simulation_duration = duration
    if model is not None:
        scenario.initial_model = str(model)
    result = run_backend(scenario, backend)
    write_run_folder(result, Path(out))
    return result.summary


def run_jobs(jobs: list[tuple], workers: int) -> list[dict]:
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(_run, jobs))


def experiment_e1(out: Path, seeds: list[int], backend: str, workers: int,
                  duration: float | None = None) -> dict:
    jobs = [("e1", s, text, None, out / f"e1-seed{s}-{label}", backend, duration)
            for s in seeds for label, text in (("learning", "{}"),
                                               ("no_learning", "{learner: {enabled: false}}"))]
    summaries = run_jobs(jobs, workers)
    rows = {(job[1], job[4].name.rsplit("-", 1)[-1]): s for job, s in zip(jobs, summaries)}
    _figure_e1(out, seeds)
    return _write_table(out, "e1", rows)


def experiment_e2(out: Path, seeds: list[int], backend: str, workers: int,
                  duration: float | None = None) -> dict:
    trained = [out / f"e1-seed{s}-learning" for s in seeds]
    missing = [s for s, folder in zip(seeds, trained) if not (folder / "model.npz").exists()]
    if missing:
        run_jobs([("e1", s, "{}", None, out / f"e1-seed{s}-learning", backend, duration)
                  for s in missing], workers)
    jobs = [("e2", s, "{}", folder / "model.npz", out / f"e2-seed{s}-learning", backend,
             duration) for s, folder in zip(seeds, trained)]
    summaries = run_jobs(jobs, workers)
    rows = {(job[1], "learning"): s for job, s in zip(jobs, summaries)}
    _figure_e2(out, seeds)
    return _write_table(out, "e2", rows)


def _write_table(out: Path, name: str, rows: dict) -> dict:
    conditions = sorted({c for _, c in rows})
    lines = [f"# {name}: per seed and condition", "",
             "| seed | condition | " + " | ".join(E1_KEYS) + " | per-obstacle collisions | "
             "per-obstacle adaptation (s) |",
             "|" + "---|" * (len(E1_KEYS) + 4)]
    for (seed, condition), s in sorted(rows.items()):
        cells = [_cell(s.get(k)) for k in E1_KEYS]
        per = s["per_obstacle"]
        lines.append(f"| {seed} | {condition} | " + " | ".join(cells) + " | "
                     + ", ".join(str(o["collisions"]) for o in per) + " | "
                     + ", ".join(_cell(o["adaptation_time_s"]) for o in per) + " |")
    lines += ["", "Medians:", ""]
    medians = {}
    for condition in conditions:
        group = [s for (_, c), s in rows.items() if c == condition]
        medians[condition] = {k: _median([g.get(k) for g in group]) for k in E1_KEYS}
        medians[condition]["collision_free_last_300s"] = sum(
            1 for g in group if g["last_collision_time_s"] is None
            or g["last_collision_time_s"] < g["sim_time_s"] - 300)
        lines.append(f"- {condition}: " + ", ".join(
            f"{k} {_cell(v)}" for k, v in medians[condition].items()))
    atomic_write_text(out / f"{name}.md", "\n".join(lines) + "\n")
    atomic_write_text(out / f"{name}.json", json.dumps(
        {"runs": {f"{seed}-{c}": s for (seed, c), s in rows.items()}, "medians": medians},
        indent=2, default=float))
    return medians


def _median(values):
    values = [v for v in values if v is not None]
    return float(np.median(values)) if values else None


def _cell(value) -> str:
    if value is None:
        return "-"
    return f"{value:.2f}" if isinstance(value, float) else str(value)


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
