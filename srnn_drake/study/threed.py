"""The 3-D measurements of issue 25 on the kinematic or the Drake backend (docs/threed.md).

``python -m srnn_drake.study.threed --seeds 0-19 --out runs/threed`` runs
``e1_3d`` with the default planner for every seed (saving each model), the
3-D A* baseline once (it draws nothing at random), ``e2_3d`` from every
``e1_3d`` model (and the A* from its ``e1_3d`` occupancy grid), with
``--crowd-seeds`` ``crowd_corner_3d`` (and its A*), and writes ``rows.csv``,
``summary.json`` and ``table.md`` into ``--out``. Runs are serial, in this
process (one heavy process). ``--backend drake`` runs the network's rows on the
Drake station (the rows gain the max penetration and the real-time factor); the
A* rows stay kinematic there (the baseline the issue's throughput bar names).

Per run: colliding segments, first -> last collision (s), collision-free in
the last 300 s (no stop after ``duration - 300`` s), stuck (no via point
reached in the last 60 s) and throughput relative to the 3-D A*'s; for
e2_3d the new obstacle's (index 1) collisions and adaptation as well; the
inhibited volume over the obstacle volume (``volume_metrics``).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from srnn_drake.backends.drake import run_drake
from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.core import lookahead
from srnn_drake.core.metrics import inhibited_volume, obstacle_volume
from srnn_drake.core.model_io import save_model
from srnn_drake.core.weights import incoming_mean_change
from srnn_drake.packaged import packaged_folder
from srnn_drake.scenario import load_scenario
from srnn_drake.study.tables import count, format_seeds, markdown_table, median_iqr, write_csv

# The stretch at the end of a run that must be collision-free (s), and the one in
# which a run that reaches no via point is stuck (DESIGN.md section 5).
LATE_WINDOW = 300.0
STUCK_WINDOW = 60.0


def parse_seeds(text: str) -> list[int]:
    """``0-19`` or ``1,4,7`` -> seeds."""
    if "-" in text:
        first, last = text.split("-")
        return list(range(int(first), int(last) + 1))
    return [int(v) for v in text.split(",") if v]


def learned_fields(result) -> tuple[np.ndarray, np.ndarray]:
    """(K,) each: the mean change of every neuron's incoming weights over all pre
    neurons (the weight-change map's field, docs/scale.md), and over the pre neurons
    of its kept transition stencil (``lookahead.learned_change``: the transitions a
    plan can take into it), both against the untrained prior (for a run from a saved
    model too: what the network has learned in all)."""
    srnn = result.srnn
    prior = srnn.initial_weights()
    cutoff = lookahead.transition_cutoff(srnn.network)
    post, now = lookahead.kept_stencil(result.weights, srnn.grid, cutoff)
    _, before = lookahead.kept_stencil(prior, srnn.grid, cutoff)
    return (incoming_mean_change(result.weights, prior),
            lookahead.learned_change(now, before, post, srnn.grid.size))


def volume_metrics(result) -> dict:
    """Inhibited volume (``metrics.inhibited_volume``: the neurons at or below half the
    most negative change, spacing^3 each) of both ``learned_fields``, the obstacle
    volume (every obstacle placement of the run, clipped to the box) and the volume
    the tool's centre cannot enter (grown by the tool radius), and their ratios."""
    scenario, grid = result.scenario, result.srnn.grid
    obstacles = scenario.timeline().every_obstacle()
    half = scenario.bounds() if scenario.bounds() is not None else np.ones(2)
    volume = obstacle_volume(obstacles, half)
    blocked = obstacle_volume(obstacles, half, scenario.tool_radius)
    mean, local = learned_fields(result)
    out = {"obstacle_volume": volume, "blocked_volume": blocked,
           "min_mean_change": float(mean.min()), "min_local_change": float(local.min())}
    for name, field in (("", mean), ("_local", local)):
        inhibited = inhibited_volume(field, grid.spacing, grid.dim)
        out[f"inhibited_volume{name}"] = inhibited
        out[f"inhibited_over_obstacle{name}"] = inhibited / volume if volume else None
        out[f"inhibited_over_blocked{name}"] = inhibited / blocked if blocked else None
    return out


def run_row(name: str, seed: int, duration: float, text: str = "{}",
            scenarios: Path | None = None, backend: str = "kinematic") -> tuple[dict, object]:
    """One run's row of metrics on ``backend`` ("kinematic" or "drake"), and its result."""
    scenario = load_scenario(filename=str(scenarios) if scenarios else None, scenario_name=name,
                             scenario_text=text)
    scenario.simulation_duration = duration
    scenario.random_seed = seed
    result = run_drake(scenario) if backend == "drake" else run_kinematic(scenario)
    s = result.summary
    last = s["last_collision_time_s"]
    reached = s["last_via_point_time_s"]
    row = {"scenario": name, "seed": seed, "method": scenario.method,
           "coding": scenario.network.coding, "planner": scenario.planner.method,
           "collisions": s["collisions"],
           "first_to_last_s": s["adaptation_time_s"] or 0.0,
           "free_late": last is None or last < duration - LATE_WINDOW,
           "stuck": reached is None or reached < duration - STUCK_WINDOW,
           "throughput_per_min": s["throughput_per_min"],
           "planned_hits": s["planned_hits"],
           "plan_ms_median": s["plan_ms_median"],
           "learn_ms_median_learning_segments": s["learn_ms_median_learning_segments"],
           "wall_time_s": s["wall_time_s"]}
    if backend == "drake":
        row.update(backend="drake", max_penetration_mm=s["max_penetration_mm"],
                   realtime_factor=s["realtime_factor"])
    if result.srnn is not None:
        row.update(volume_metrics(result))
    if len(s["per_obstacle"]) > 1:
        new = s["per_obstacle"][1]
        row["new_collisions"] = new["collisions"]
        row["new_first_to_last_s"] = new["adaptation_time_s"] or 0.0
        row["old_collisions"] = s["per_obstacle"][0]["collisions"]
    return row, result


def loop_cost(duration: float, repeats: int, scenarios: Path | None = None) -> list[dict]:
    """The Drake loop's cost in 2-D (``e1``) and 3-D (``e1_3d``), seed 0, ``duration`` s
    each, the two alternating ``repeats`` times in this process (a load change then lands
    on both): simulated seconds per wall second and per CPU second of this process (with
    other jobs on the machine the CPU figure is the steadier estimate of an idle one)."""
    rows = []
    for repeat in range(repeats):
        for name in ("e1", "e1_3d"):
            scenario = load_scenario(filename=str(scenarios) if scenarios else None,
                                     scenario_name=name)
            scenario.simulation_duration = duration
            s = run_drake(scenario).summary
            rows.append({"scenario": name, "repeat": repeat, "sim_s": s["sim_time_s"],
                         "realtime_factor": s["realtime_factor"],
                         "sim_per_cpu_s": s["sim_time_s"] / s["cpu_time_s"],
                         "plan_ms_median": s["plan_ms_median"]})
            print(rows[-1], flush=True)
    return rows


def srnn_text(coding: str = "full", method: str = "", model: Path | None = None) -> str:
    """The YAML override of an SRNN run: ``network.coding``, the planner's method (empty:
    the default) and the model to start from."""
    parts = [f"network: {{coding: {coding}}}"]
    if method:
        parts.append(f"planner: {{method: {method}}}")
    if model is not None:
        parts.append(f"initial_model: {model}")
    return "{" + ", ".join(parts) + "}"


def table(rows: list[dict], astars: dict[str, dict]) -> str:
    """Markdown: median [IQR] of each metric per scenario, beside the 3-D A* of the same
    scenario (``astars``: scenario -> its A* row)."""
    header = ["scenario", "seeds", "colliding segments", "first → last (s)",
              "collision-free last 300 s", "stuck", "throughput (/min)", "× 3-D A*",
              "plan ms", "learn ms (learning segments)", "inhibited / obstacle volume",
              "(local)", "inhibited / blocked volume", "(local)"]
    drake = any(r.get("backend") == "drake" for r in rows)
    if drake:
        header += ["max penetration (mm)", "real-time factor"]
    lines = []
    for name in dict.fromkeys(r["scenario"] for r in rows):
        group = [r for r in rows if r["scenario"] == name]
        astar = astars[name]
        lines.append([name, format_seeds([r["seed"] for r in group]),
                      median_iqr([r["collisions"] for r in group]),
                      median_iqr([r["first_to_last_s"] for r in group], 2),
                      count([r["free_late"] for r in group]),
                      count([r["stuck"] for r in group]),
                      median_iqr([r["throughput_per_min"] for r in group], 2),
                      median_iqr([r["throughput_per_min"] / astar["throughput_per_min"]
                                  for r in group], 2),
                      median_iqr([r["plan_ms_median"] for r in group], 1),
                      median_iqr([r["learn_ms_median_learning_segments"] for r in group], 1),
                      *(median_iqr([r.get(key) for r in group], 2) for key in (
                          "inhibited_over_obstacle", "inhibited_over_obstacle_local",
                          "inhibited_over_blocked", "inhibited_over_blocked_local"))])
        if drake:
            lines[-1] += [f"{max(r['max_penetration_mm'] for r in group):.2f} (max)",
                          median_iqr([r["realtime_factor"] for r in group], 2)]
    for name, astar in astars.items():
        lines.append([f"A* {name}" + (" (kinematic)" if drake else ""), "any",
                      astar["collisions"],
                      f"{astar['first_to_last_s']:.2f}", str(astar["free_late"]),
                      str(astar["stuck"]), f"{astar['throughput_per_min']:.2f}", "1.00",
                      f"{astar['plan_ms_median']:.1f}", *[""] * 5] + ["", ""] * drake)
    out = markdown_table(header, lines)
    e2 = [r for r in rows if r["scenario"] == "e2_3d"]
    if e2:
        out += "\n\ne2_3d, the new obstacle: colliding segments " + median_iqr(
            [r["new_collisions"] for r in e2]) + ", first → last (s) " + median_iqr(
            [r["new_first_to_last_s"] for r in e2], 2) + "; the e1_3d obstacle: " + \
            median_iqr([r["old_collisions"] for r in e2]) + " colliding segments"
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-19")
    parser.add_argument("--duration", type=float, default=400.0)
    parser.add_argument("--out", type=Path, default=Path("runs/threed"))
    parser.add_argument("--no-e2", action="store_true", help="skip e2_3d")
    parser.add_argument("--crowd-seeds", default="", help="crowd_corner_3d seeds (default none)")
    parser.add_argument("--scenario-file", type=Path, default=None,
                        help="scenario file (default: the packaged one)")
    parser.add_argument("--backend", choices=["kinematic", "drake"], default="kinematic",
                        help="the network's runs (the A* runs stay kinematic)")
    parser.add_argument("--loop-cost", type=int, default=0, metavar="REPEATS",
                        help="only time the Drake loop, e1 against e1_3d (--duration s, "
                             "alternating REPEATS times); print the best of each")
    parser.add_argument("--coding", default="full", choices=("full", "plane_depth"),
                        help="network.coding of every SRNN run")
    parser.add_argument("--planner-method", default="", choices=("", "forward", "lookahead"),
                        help="planner.method of every SRNN run (default: the scenario's)")
    args = parser.parse_args(argv)
    backend = args.backend
    scenarios = args.scenario_file or packaged_folder("diagrams") / "online_adaptation.yaml"
    if args.loop_cost:
        rows = loop_cost(args.duration, args.loop_cost, scenarios)
        for name in ("e1", "e1_3d"):
            mine = [r for r in rows if r["scenario"] == name]
            print(f"{name}: real-time factor best {max(r['realtime_factor'] for r in mine):.2f}"
                  f", simulated s per CPU s best {max(r['sim_per_cpu_s'] for r in mine):.2f}")
        return 0
    args.out.mkdir(parents=True, exist_ok=True)
    rows = []
    tic = time.perf_counter()
    astar, result = run_row("e1_3d", 0, args.duration, "{method: astar}", scenarios)
    occupancy = args.out / "astar-e1_3d-occupancy.npz"
    with open(occupancy, "wb") as f:
        np.savez_compressed(f, **result.occupancy.arrays())
    astars = {"e1_3d": astar}
    print("astar", astar, flush=True)
    for seed in parse_seeds(args.seeds):
        row, result = run_row("e1_3d", seed, args.duration,
                              srnn_text(args.coding, args.planner_method), scenarios, backend)
        model = args.out / f"e1_3d-seed{seed}.npz"
        save_model(model, result.weights, result.scenario.network, result.stops,
                   result.srnn.grid.dims)
        rows.append(row)
        print(row, flush=True)
    if not args.no_e2:
        astars["e2_3d"], _ = run_row(
            "e2_3d", 0, args.duration,
            f"{{method: astar, astar: {{initial_occupancy: {occupancy}}}}}", scenarios)
        print("astar", astars["e2_3d"], flush=True)
        for seed in parse_seeds(args.seeds):
            model = args.out / f"e1_3d-seed{seed}.npz"
            row, _ = run_row("e2_3d", seed, args.duration,
                             srnn_text(args.coding, args.planner_method, model), scenarios,
                             backend)
            rows.append(row)
            print(row, flush=True)
    if args.crowd_seeds:
        astars["crowd_corner_3d"], _ = run_row("crowd_corner_3d", 0, args.duration,
                                               "{method: astar}", scenarios)
        for seed in parse_seeds(args.crowd_seeds):
            row, _ = run_row("crowd_corner_3d", seed, args.duration,
                             srnn_text(args.coding, args.planner_method), scenarios, backend)
            rows.append(row)
            print(row, flush=True)
    write_csv(args.out / "rows.csv", rows + list(astars.values()))
    text = table(rows, astars)
    (args.out / "table.md").write_text(text + "\n")
    (args.out / "summary.json").write_text(json.dumps(
        {"seeds": args.seeds, "duration": args.duration, "backend": backend,
         "astar": astars, "rows": rows,
         "wall_s": time.perf_counter() - tic}, indent=2) + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
