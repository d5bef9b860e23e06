"""``srnn-drake experiment e1|e2|e3``: the experiments over seeds, with figures.

E1 runs each seed with and without learning and draws the comparison (the
paper's Fig. 3: paths without learning, paths with learning, weight change).
E2 trains E1, saves the model and runs E2 (a second, unknown obstacle) from
it (the paper's Fig. 4). E3 (lifelong adaptation) runs the three single
changes from each seed's E1 model and from a fresh network, and the 1200 s
timeline, and judges them against the lifelong bars (``REACH_WITHIN_S`` ...).
"""

from __future__ import annotations

import functools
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


def _e1_models(out: Path, seeds: list[int], backend: str, workers: int,
               duration: float | None) -> list[Path]:
    """Each seed's E1 model (``model.npz``), trained first where missing."""
    trained = [out / f"e1-seed{s}-learning" for s in seeds]
    missing = [s for s, folder in zip(seeds, trained) if not (folder / "model.npz").exists()]
    if missing:
        _run([_spec("e1", s, "learning", out, backend, duration) for s in missing], workers)
    return [folder / "model.npz" for folder in trained]


def experiment_e2(out: Path, seeds: list[int], backend: str, workers: int,
                  duration: float | None = None) -> dict:
    """E2 from each seed's E1 model (trained first where missing), Fig. 4 and the tables."""
    models = _e1_models(out, seeds, backend, workers, duration)
    rows = _run([_spec("e2", s, "learning", out, backend, duration, model)
                 for s, model in zip(seeds, models)], workers)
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


# ---------------------------------------------------------------- E3
#: The single-change runs, each from the seed's E1 model and from a fresh network.
E3_SINGLES = ("e3_removed", "e3_via_at_old", "e3_moved")
#: The lifelong bars: a new via point reached this soon (s) after
#: the change in this share of the seeds; the removed obstacle's late
#: throughput at least this share of a fresh network's; a moved (or put back)
#: obstacle learned with at most this many colliding segments (median) within
#: this many seconds from the first to the last.
REACH_WITHIN_S, REACH_SHARE = 30.0, 0.95
REMOVED_RATIO = 0.9
MOVED_COLLISIONS, MOVED_ADAPTATION_S = 3, 2.0
#: Width (s) of the bins of the throughput-over-time figure.
BIN_S = 20.0


def measure_e3(spec: RunSpec, result) -> dict:
    """The summary, the metrics of each phase, and the reach and stop times (in the worker)."""
    from srnn_drake.core.metrics import phase_metrics

    scenario = result.scenario
    step = scenario.planner.step_duration
    return {"summary": result.summary,
            "phases": phase_metrics(result.records, scenario.timeline(), scenario.tool_radius,
                                    step),
            "reached_times": [r.start_time + row * step
                              for r in result.records for row in r.reached_rows],
            "stops": [[r.stop_time, r.collided_obstacle] for r in result.records if r.collided]}


def experiment_e3(out: Path, seeds: list[int], backend: str, workers: int,
                  duration: float | None = None) -> dict:
    """E3 per seed: the single changes from its E1 model and fresh, and the timeline.

    ``duration`` applies to E1 and the single-change runs; the timeline keeps
    its 1200 s (its events are placed in it).
    """
    models = _e1_models(out, seeds, backend, workers, duration)
    specs = []
    for seed, model in zip(seeds, models):
        for name in E3_SINGLES:
            specs += [_spec(name, seed, "from_e1", out, backend, duration, model),
                      _spec(name, seed, "fresh", out, backend, duration)]
        specs.append(_spec("e3_timeline", seed, "fresh", out, backend, None))
    outcomes = run_specs(specs, measure_e3, execution="process" if workers > 1 else "serial",
                         workers=workers, desc="experiment e3")
    rows = {(spec.scenario, spec.seed, spec.tags["condition"]): row
            for spec, row in zip(specs, require_ok(outcomes))}
    verdicts = _e3_verdicts(rows, seeds)
    _write_e3(out, rows, verdicts, seeds, backend)
    _figure_e3(out, rows, seeds)
    return verdicts


@functools.cache
def new_via_points(name: str) -> tuple[int, ...]:
    """Indices of the via points of each phase's loop that E1 does not have."""
    from srnn_drake.scenario import load_scenario

    e1 = load_scenario(scenario_name="e1").via_points
    return tuple(next((k for k, v in enumerate(p.via_points.tolist()) if v not in e1), -1)
                 for p in load_scenario(scenario_name=name).timeline().phases)


def _first_reach(row: dict, phase: int, via: int) -> float | None:
    return row["phases"][phase]["first_reached_s"][via] if via >= 0 else None


def _learned(rows: list[dict], phase: int, obstacle: int) -> dict:
    """Median colliding segments and adaptation time on one obstacle in one phase."""
    own = [r["phases"][phase]["per_obstacle"][obstacle] for r in rows]
    collisions = median(o["collisions"] for o in own)
    adaptation = median(o["adaptation_time_s"] or 0.0 for o in own)
    return {"collisions_median": collisions, "adaptation_median_s": adaptation,
            "measured": f"median {number(collisions, 1)} colliding segments, "
                        f"{number(adaptation, 2)} s first to last",
            "bar": f"<= {MOVED_COLLISIONS}, <= {MOVED_ADAPTATION_S:g} s",
            "pass": collisions <= MOVED_COLLISIONS and adaptation <= MOVED_ADAPTATION_S}


def _reached_in_time(rows: list[dict], phase: int, via: int) -> dict:
    times = [_first_reach(r, phase, via) for r in rows]
    hit = sum(1 for t in times if t is not None and t <= REACH_WITHIN_S)
    return {"reached_within_30s": hit, "runs": len(rows),
            "measured": f"{hit}/{len(rows)} reached the new via point within "
                        f"{REACH_WITHIN_S:g} s",
            "bar": f">= {REACH_SHARE:.0%} of the runs",
            "pass": hit >= REACH_SHARE * len(rows)}


def _e3_verdicts(rows: dict, seeds: list[int]) -> dict:
    """Each lifelong bar: what was measured and whether it holds."""
    def runs(name: str, condition: str) -> list[dict]:
        return [rows[(name, s, condition)] for s in seeds if (name, s, condition) in rows]

    late = {c: median(r["phases"][0]["throughput_late_per_min"] for r in runs("e3_removed", c))
            for c in ("from_e1", "fresh")}
    ratio = late["from_e1"] / late["fresh"] if late["fresh"] else None
    verdicts = {
        "e3_via_at_old": _reached_in_time(runs("e3_via_at_old", "from_e1"), 0,
                                          new_via_points("e3_via_at_old")[0]),
        "e3_removed": {"late_throughput_from_e1": late["from_e1"],
                       "late_throughput_fresh": late["fresh"], "ratio": ratio,
                       "measured": f"last 100 s: median {number(late['from_e1'])} /min from "
                                   f"E1 vs {number(late['fresh'])} fresh, ratio "
                                   f"{number(ratio)}",
                       "bar": f">= {REMOVED_RATIO:g}",
                       "pass": ratio is not None and ratio >= REMOVED_RATIO},
        "e3_moved": _learned(runs("e3_moved", "from_e1"), 0, 0),
    }
    timeline = runs("e3_timeline", "fresh")
    if timeline:
        new = new_via_points("e3_timeline")
        verdicts["e3_timeline"] = {
            "e1_phase": _learned(timeline, 0, 0),
            "moved_phase": _learned(timeline, 1, 0),
            "via_at_old_phase": _reached_in_time(timeline, 2, new[2]),
            "put_back_phase": _learned(timeline, 3, 1),
        }
        verdicts["e3_timeline"]["pass"] = all(
            v["pass"] for v in verdicts["e3_timeline"].values())
    return verdicts


def _write_e3(out: Path, rows: dict, verdicts: dict, seeds: list[int], backend: str) -> None:
    """e3.md (per-run table, per-phase table of the timeline, the bars) and e3.json."""
    header = ["run", "seed", "condition", "collisions", "throughput /min",
              "last 100 s /min", "new via first reached (s)", "adaptation (s)"]
    lines = []
    for (name, seed, condition), row in sorted(rows.items()):
        if name == "e3_timeline":
            continue
        phase, s = row["phases"][0], row["summary"]
        lines.append([name, seed, condition, s["collisions"], number(s["throughput_per_min"]),
                      number(phase["throughput_late_per_min"]),
                      number(_first_reach(row, 0, new_via_points(name)[0]), 1),
                      number(s["adaptation_time_s"])])
    text = [f"# E3, lifelong adaptation ({backend} backend, seeds {tables.format_seeds(seeds)})",
            "", "Single changes, each from the seed's E1 model (`from_e1`) and from a fresh "
            "network (`fresh`):", "", tables.markdown_table(header, lines)]
    timeline = [(seed, row) for (name, seed, _), row in sorted(rows.items())
                if name == "e3_timeline"]
    if timeline:
        new = new_via_points("e3_timeline")
        header = ["seed", "phase from (s)", "collisions", "per obstacle", "adaptation (s)",
                  "throughput /min", "last 100 s /min", "new via first reached (s)"]
        lines = [[seed, number(p["start_s"], 0), p["collisions"],
                  ", ".join(str(o["collisions"]) for o in p["per_obstacle"]),
                  ", ".join(number(o["adaptation_time_s"]) for o in p["per_obstacle"]),
                  number(p["throughput_per_min"]), number(p["throughput_late_per_min"]),
                  number(_first_reach(row, k, new[k]), 1)]
                 for seed, row in timeline for k, p in enumerate(row["phases"])]
        text += ["", "The 1200 s timeline, per phase (obstacle 1 is the one put back):", "",
                 tables.markdown_table(header, lines)]
    bars = []
    for name, verdict in verdicts.items():
        parts = {k: v for k, v in verdict.items() if isinstance(v, dict)} or {"": verdict}
        bars += [[f"{name} {part}".strip(), v["measured"], v["bar"],
                  "holds" if v["pass"] else "**misses**"] for part, v in parts.items()]
    text += ["", "Lifelong bars (moved and put back: as fast as in E1):", "",
             tables.markdown_table(["run", "measured", "bar", "result"], bars)]
    atomic_write_text(out / "e3.md", "\n".join(text) + "\n")
    atomic_write_text(out / "e3.json", json.dumps(
        {"runs": {f"{n}-{seed}-{c}": row for (n, seed, c), row in rows.items()},
         "verdicts": verdicts}, indent=2, default=float))


def _figure_e3(out: Path, rows: dict, seeds: list[int]) -> None:
    """The timeline: throughput and collisions over time with the events marked (median
    over seeds, the first seed thin), and the first seed's weight change after each phase."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from srnn_drake.figures import draw_weight_change
    from srnn_drake.scenario import load_scenario

    scenario = load_scenario(scenario_name="e3_timeline")
    timeline = scenario.timeline()
    edges = np.arange(0.0, scenario.simulation_duration + BIN_S, BIN_S)
    runs = [rows[("e3_timeline", s, "fresh")] for s in seeds]
    reached = np.array([np.histogram(r["reached_times"], edges)[0] for r in runs]) * 60 / BIN_S
    stops = np.array([np.histogram([t for t, _ in r["stops"]], edges)[0] for r in runs])
    phases = timeline.phases
    fig = plt.figure(figsize=(4 * len(phases), 8), constrained_layout=True)
    grid = fig.add_gridspec(2, len(phases))
    ax = fig.add_subplot(grid[0, :])
    centres = edges[:-1] + BIN_S / 2
    ax.plot(centres, np.median(reached, axis=0), color="tab:blue",
            label=f"via points / min (median of {len(runs)} seeds)")
    ax.plot(centres, reached[0], color="tab:blue", lw=0.6, alpha=0.4,
            label=f"seed {seeds[0]}")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"via points reached per minute ({BIN_S:g} s bins)")
    twin = ax.twinx()
    twin.bar(centres, stops.sum(axis=0), width=BIN_S * 0.8, color="tab:red", alpha=0.5,
             label="colliding segments (all seeds)")
    twin.set_ylabel("colliding segments per bin (all seeds)")
    for phase in phases[1:]:
        ax.axvline(phase.start, color="k", ls="--", lw=0.8)
        what = ", ".join(_event_label(scenario.events[i]) for i in phase.events)
        ax.text(phase.start + 5, ax.get_ylim()[1] * 0.95, what, fontsize=8, va="top")
    ax.legend(loc="lower left", fontsize=8)
    twin.legend(loc="lower right", fontsize=8)
    ax.set_title("E3 timeline: throughput and collisions over time")
    maps = np.load(out / f"e3_timeline-seed{seeds[0]}-fresh" / "log.npz")["phase_weight_change"]
    for k, (phase, change) in enumerate(zip(phases, maps)):
        panel = fig.add_subplot(grid[1, k])
        draw_weight_change(panel, change, scenario.network.grid_size, phase.present())
        panel.plot(phase.via_points[:, 0], phase.via_points[:, 1], "o", color="tab:green")
        end = phases[k + 1].start if k + 1 < len(phases) else scenario.simulation_duration
        panel.set_title(f"weight change at {end:g} s (seed {seeds[0]})")
        panel.set_xlabel("x (units; 1 unit = 0.30 m)")
        panel.set_ylabel("y (units)")
    fig.savefig(out / "e3_timeline.png", dpi=100)
    plt.close(fig)


def _event_label(event) -> str:
    """A few words saying what an event does, for the figure."""
    from srnn_drake.core.timeline import ACTIONS

    action = next(key for key in ACTIONS if getattr(event, key) is not None)
    if action == "via_points":
        return f"{len(event.via_points)} via points"
    if action == "add_obstacle":
        return "obstacle added"
    return f"{action.split('_')[0]} obstacle {getattr(event, action)}"
