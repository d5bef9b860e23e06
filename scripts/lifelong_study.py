"""The lifelong-learning study of docs/learning.md (kinematic backend, issue 12).

For every condition and seed: E1 is trained (400 s) and saved; E2, e3_removed,
e3_via_at_old and e3_moved start from it; a persistent E1 runs 1200 s; the
crowded layouts, e3_removed from scratch (the fresh reference) and held-out
random layouts (generated with a fixed seed, not packaged) run from scratch.
Writes one CSV row per run and a markdown table of medians [IQR].

    PYTHONPATH=$PWD python scripts/lifelong_study.py --seeds 0-19 --workers 2 \
        --out docs/learning/lifelong_seeds_0-19
"""

from __future__ import annotations

import argparse
import csv
import sys
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

CONDITIONS = {
    "default": "{}",
    "lifelong": "{learner: {preset: lifelong}}",
    "lifelong_shrink": "{learner: {preset: lifelong, forget_spare_for: 10.0}}",
    "lifelong_goal": "{learner: {preset: lifelong, forget_goal: 1.5}}",
    "lifelong_retract": "{learner: {preset: lifelong}, station: {safety: {post_stop: retract}}}",
    "lifelong_5s": "{learner: {preset: lifelong, forget_after: 5.0, forget_rate: 0.16}}",
    "forget_global": "{learner: {preset: lifelong, forget_spare: 0.0}}",
    "forget_always": "{learner: {preset: lifelong, forget_after: 0.0, forget_rate: 0.01}}",
    "astar": "{method: astar}",
    "astar_clear": "{method: astar, astar: {clear_after: 10.0}}",
}
CROWDED = ("crowd_corner", "crowd_apex", "crowd_gap", "crowd_via_near", "crowd_centre")
FROM_E1 = ("e2", "e3_removed", "e3_via_at_old", "e3_moved")
HELD_OUT = 4
HELD_OUT_SEED = 20261216
DURATION = 400.0


def held_out_layouts(count: int = HELD_OUT, seed: int = HELD_OUT_SEED) -> list[dict]:
    """Random crowded layouts: a polygon of via points, obstacles on both legs of one.

    Each has 3-5 via points on a jittered circle and two obstacles of radius
    0.12-0.18 on the two legs next to a random via point, 0.25-0.4 from it.
    """
    from srnn_drake.core.errors import ConfigError
    from srnn_drake.scenario import load_scenario

    rng = np.random.default_rng(seed)
    layouts = []
    while len(layouts) < count:
        n = int(rng.integers(3, 6))
        angles = rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(n) / n
        angles += rng.uniform(-0.3, 0.3, n)
        via = 0.68 * np.column_stack([np.cos(angles), np.sin(angles)])
        j = int(rng.integers(n))
        obstacles = []
        for other in (via[(j + 1) % n], via[j - 1]):
            leg = other - via[j]
            unit = leg / np.linalg.norm(leg)
            centre = (via[j] + rng.uniform(0.25, 0.4) * unit
                      + rng.uniform(-0.05, 0.05) * np.array([-unit[1], unit[0]]))
            obstacles.append({"center": centre.round(3).tolist(),
                              "radius": round(float(rng.uniform(0.12, 0.18)), 3)})
        text = {"via_points": via.round(3).tolist(), "obstacles": obstacles}
        try:
            load_scenario(scenario_name="e1", scenario_text=str(text)).validate()
        except ConfigError:
            continue
        layouts.append(text)
    return layouts


def _scenario(name: str, condition: str, seed: int, duration: float, extra: str = "{}"):
    from srnn_drake.scenario import load_scenario

    s = load_scenario(scenario_name=name, scenario_text=_merge(CONDITIONS[condition], extra))
    s.random_seed = seed
    s.simulation_duration = duration
    s.visualization.figures = False
    return s


def _merge(a: str, b: str) -> str:
    import yaml

    left, right = yaml.safe_load(a) or {}, yaml.safe_load(b) or {}
    for key, value in right.items():
        if isinstance(value, dict) and isinstance(left.get(key), dict):
            left[key] = {**left[key], **value}
        else:
            left[key] = value
    return yaml.safe_dump(left, default_flow_style=True)


def row_metrics(result, layout: str) -> dict:
    """The issue's acceptance metrics of one run."""
    from srnn_drake.core.metrics import record_via_at
    from srnn_drake.study.evaluation import acceptance_metrics

    s = result.summary
    row = acceptance_metrics(s)
    end = s["sim_time_s"]
    via = np.asarray(result.scenario.via_points, dtype=float)
    stops = [r.stop_time for r in result.records if r.stop_time is not None]
    row["late_per_100s"] = 100.0 * sum(t > 60.0 for t in stops) / (end - 60.0)
    reach_times, first_old = [], None
    for r in result.records:
        for row_index in r.reached_rows:
            t = r.start_time + result.scenario.planner.step_duration * row_index
            reach_times.append(t)
            if layout == "e3_via_at_old" and first_old is None \
                    and record_via_at(r, row_index, via) == 2:
                first_old = t
    row["throughput_last100"] = sum(t >= end - 100.0 for t in reach_times) * 0.6
    row["first_old_via_s"] = first_old
    first = s["per_obstacle"][0] if s["per_obstacle"] else {}
    row["obstacle0_collisions"] = first.get("collisions")
    row["obstacle0_adaptation_s"] = first.get("adaptation_time_s")
    return row


def _run_seed(job: tuple[str, int]) -> list[dict]:
    """Every run of one (condition, seed)."""
    from srnn_drake.backends.kinematic import run_kinematic
    from srnn_drake.core.model_io import save_model

    condition, seed = job
    rows = []

    def add(layout, result):
        rows.append({"layout": layout, "condition": condition, "seed": seed,
                     **row_metrics(result, layout)})

    with tempfile.TemporaryDirectory() as tmp:
        e1 = run_kinematic(_scenario("e1", condition, seed, DURATION))
        add("e1", e1)
        if e1.occupancy is not None:
            start = str(Path(tmp) / "occupancy.npz")
            np.savez(start, **e1.occupancy.arrays())
            extra = "{astar: {initial_occupancy: %s}}" % start
        else:
            start = str(save_model(Path(tmp) / "model.npz", e1.weights,
                                   e1.scenario.network, e1.stops))
            extra = "{initial_model: %s}" % start
        for layout in FROM_E1:
            add(layout, run_kinematic(_scenario(layout, condition, seed, DURATION, extra)))
    add("e1_1200s", run_kinematic(_scenario("e1", condition, seed, 1200.0)))
    add("e3_removed_fresh", run_kinematic(_scenario("e3_removed", condition, seed, DURATION)))
    for layout in CROWDED:
        add(layout, run_kinematic(_scenario(layout, condition, seed, DURATION)))
    for i, text in enumerate(held_out_layouts()):
        add(f"heldout_{i}", run_kinematic(_scenario("e1", condition, seed, DURATION,
                                                    str(text))))
    return rows


def _quartiles(values) -> str:
    values = [v for v in values if v is not None]
    if not values:
        return "-"
    q1, q2, q3 = np.percentile(values, [25, 50, 75])
    return f"{q2:.3g} [{q1:.3g}, {q3:.3g}]"


def table(rows: list[dict]) -> str:
    """Markdown: one line per (layout, condition), medians [IQR] over seeds."""
    head = ("| layout | condition | colliding segments | collisions / 100 s after 60 s "
            "| collision-free last 300 s | stuck | via points / min | last 100 s / min "
            "| first reach of old spot (s) | obstacle 0: collisions, first → last (s) |")
    lines = [head, "|" + "---|" * 10]
    keys = sorted({(r["layout"], r["condition"]) for r in rows},
                  key=lambda k: (k[0], list(CONDITIONS).index(k[1])))
    for layout, condition in keys:
        group = [r for r in rows if r["layout"] == layout and r["condition"] == condition]
        n = len(group)
        old = [r["first_old_via_s"] for r in group]
        old_text = "-" if layout != "e3_via_at_old" else (
            f"{_quartiles(old)}; ≤ 30 s in {sum(v is not None and v <= 30 for v in old)}/{n}")
        lines.append(
            f"| {layout} | {condition} | {_quartiles([r['collisions'] for r in group])} "
            f"| {_quartiles([r['late_per_100s'] for r in group])} "
            f"| {sum(r['stopped_for_good'] for r in group)}/{n} "
            f"| {sum(r['stuck'] for r in group)} "
            f"| {_quartiles([r['throughput_per_min'] for r in group])} "
            f"| {_quartiles([r['throughput_last100'] for r in group])} | {old_text} "
            f"| {_quartiles([r['obstacle0_collisions'] for r in group])}, "
            f"{_quartiles([r['obstacle0_adaptation_s'] for r in group])} |")
    return "\n".join(lines) + "\n"


def _median(rows, key):
    values = [r[key] for r in rows if r[key] is not None]
    return float(np.median(values)) if values else None


def bars(rows: list[dict], baseline: str = "astar") -> str:
    """Markdown: each acceptance bar of issue 12 (kinematic) per condition, measured value.

    "LAYOUT vs astar" cells: median throughput as a multiple of the baseline's,
    median colliding segments minus the baseline's, median collisions per
    100 s after the first 60 s, stuck runs; ✓ when all four bars hold
    (≥ 0.85, ≤ +2, ≤ 1, 0).
    """
    conditions = [c for c in CONDITIONS if any(r["condition"] == c for r in rows)]
    by: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        by.setdefault((r["layout"], r["condition"]), []).append(r)
    held = sorted({r["layout"] for r in rows if r["layout"].startswith("heldout")})
    lines = ["| bar | " + " | ".join(conditions) + " |", "|---|" + "---|" * len(conditions)]

    def line(name, cell):
        values = []
        for c in conditions:
            try:
                values.append(cell(c))
            except (KeyError, TypeError, ZeroDivisionError):
                values.append("-")
        lines.append(f"| {name} | " + " | ".join(values) + " |")

    def versus_baseline(c, layout):
        mine, base = by[layout, c], by[layout, baseline]
        ratio = _median(mine, "throughput_per_min") / _median(base, "throughput_per_min")
        extra = _median(mine, "collisions") - _median(base, "collisions")
        late = _median(mine, "late_per_100s")
        stuck = sum(r["stuck"] for r in mine)
        ok = ratio >= 0.85 and extra <= 2 and late <= 1 and not stuck
        return f"{ratio:.2f}×, {extra:+g}, {late:.2g}, {stuck} {'✓' if ok else '✗'}"

    def within_30s(c):
        group = by["e3_via_at_old", c]
        times = [r["first_old_via_s"] for r in group]
        return f"{sum(t is not None and t <= 30.0 for t in times)}/{len(group)}"

    def removed_ratio(c):
        after = _median(by["e3_removed", c], "throughput_last100")
        return f"{after / _median(by['e3_removed_fresh', c], 'throughput_last100'):.2f}×"

    for layout in ("e1", "e2"):
        line(f"{layout}: median colliding segments ≤ 2; collision-free last 300 s ≥ 19/20",
             lambda c, name=layout: f"{_median(by[name, c], 'collisions'):g}; "
             f"{sum(r['stopped_for_good'] for r in by[name, c])}/{len(by[name, c])}")
    line("e1 1200 s: median collisions after 60 s ≤ 1",
         lambda c: f"{_median(by['e1_1200s', c], 'late_per_100s') * 11.4:.3g}")
    for group, layouts in (("packaged", ("e1", "e2") + CROWDED), ("held-out", held)):
        line(f"{group}: stuck runs (0 on every layout)",
             lambda c, names=layouts: str(sum(r["stuck"] for n in names for r in by[n, c])))
        for layout in layouts:
            line(f"{layout} vs {baseline}", lambda c, name=layout: versus_baseline(c, name))
    line("e3_via_at_old: reached within 30 s in ≥ 19/20", within_30s)
    line("e3_removed: last 100 s ≥ 0.90 × fresh network", removed_ratio)
    line("e3_moved: median colliding segments on it ≤ 3, first → last ≤ 2 s",
         lambda c: f"{_median(by['e3_moved', c], 'obstacle0_collisions'):g}, "
         f"{_median(by['e3_moved', c], 'obstacle0_adaptation_s'):.3g} s")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-19", help="first-last")
    parser.add_argument("--conditions", default=",".join(CONDITIONS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", required=True,
                        help="path prefix: rows are appended to OUT.csv as runs finish; "
                             "OUT.md gets the table of every row in OUT.csv")
    parser.add_argument("--table-only", action="store_true",
                        help="only rewrite OUT.md from OUT.csv")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    csv_path = out.with_suffix(".csv")
    if not args.table_only:
        first, last = (int(x) for x in args.seeds.split("-"))
        jobs = [(c, s) for c in args.conditions.split(",") for s in range(first, last + 1)]
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            for part in pool.map(_run_seed, jobs):
                new = not csv_path.exists()
                with open(csv_path, "a", newline="") as f:
                    writer = csv.DictWriter(f, fieldnames=list(part[0]))
                    if new:
                        writer.writeheader()
                    writer.writerows(part)
    with open(csv_path, newline="") as f:
        rows = [_parse(row) for row in csv.DictReader(f)]
    text = (table(rows) + "\n" + bars(rows) + "\nLAYOUT vs astar: median throughput × "
            "the baseline's, median colliding segments − the baseline's, median collisions "
            "per 100 s after 60 s, stuck runs; ✓ when all hold (≥ 0.85, ≤ +2, ≤ 1, 0).\n")
    out.with_suffix(".md").write_text(
        "Command: `PYTHONPATH=$PWD python scripts/lifelong_study.py --seeds S-S --workers 2 "
        f"--conditions ... --out {args.out}` (rows of every invocation appended)\n\n{text}")
    print(text)
    return 0


def _parse(row: dict) -> dict:
    """A CSV row back into numbers, booleans and None."""
    parsed = {}
    for key, value in row.items():
        if value == "":
            parsed[key] = None
        elif value in ("True", "False"):
            parsed[key] = value == "True"
        else:
            try:
                parsed[key] = float(value)
            except ValueError:
                parsed[key] = value
    return parsed


if __name__ == "__main__":
    sys.exit(main())
