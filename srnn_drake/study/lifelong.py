"""``srnn-drake experiment lifelong``: the lifelong-learning study of docs/learning.md.

A preset of :mod:`srnn_drake.study.engine` on the kinematic backend. For every
condition and seed, E1 is trained and saved; E2, e3_removed, e3_via_at_old and
e3_moved start from it; a persistent E1 runs three times as long; the crowded
layouts, e3_removed from scratch (the fresh reference) and held-out random
layouts (generated with a fixed seed, not packaged) run from scratch. Writes
one CSV row per run and the Markdown table of medians [IQR]
(:mod:`srnn_drake.study.tables`) and issue 12's bars.
"""

from __future__ import annotations

import csv
import re
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.files import atomic_write_text
from srnn_drake.study import tables
from srnn_drake.study.engine import RunSpec, require_ok, run_specs
from srnn_drake.study.experiments import (MOVED_ADAPTATION_S, MOVED_COLLISIONS,
                                          REACH_WITHIN_S, REMOVED_RATIO, new_via_points)
from srnn_drake.study.tables import MISSING, median, median_iqr

if TYPE_CHECKING:  # the backends import pydrake; the CLI parser imports this
    from srnn_drake.backends.result import RunResult
    from srnn_drake.scenario import Scenario

# The default until issue 12's fourth round, on which every condition below
# "inhibit_only" was built: the inhibit-only learner and the paper's start.
INHIBIT_ONLY = ("{learner: {preset: inhibit_only}, planner: {start_after_stop: same, "
                "method: forward, route: average}}")
# The planner before the lookahead: the forward sampler and the end-direction rejection.
FORWARD = "{planner: {method: forward, route: average}}"
# Each condition is a list of scenario overrides, applied in order to every layout.
CONDITIONS: dict[str, tuple[str, ...]] = {
    # Today's default: the lookahead planner (docs/learning.md 7) and the learner of 6.9.
    "default": ("{}",),
    "inhibit_only": (INHIBIT_ONLY,),
    "lifelong": (INHIBIT_ONLY,
        "{learner: {preset: lifelong}}"),
    "lifelong_shrink": (INHIBIT_ONLY,
        "{learner: {preset: lifelong, forget_spare_for: 10.0}}"),
    "lifelong_goal": (INHIBIT_ONLY,
        "{learner: {preset: lifelong, forget_goal: 1.5}}"),
    "lifelong_retract": (INHIBIT_ONLY,
        "{learner: {preset: lifelong}, station: {safety: {post_stop: retract}}}"),
    "lifelong_5s": (INHIBIT_ONLY,
        "{learner: {preset: lifelong, forget_after: 5.0, forget_rate: 0.16}}"),
    "forget_global": (INHIBIT_ONLY,
        "{learner: {preset: lifelong, forget_spare: 0.0}}"),
    "forget_always": (INHIBIT_ONLY,
        "{learner: {preset: lifelong, forget_after: 0.0, forget_rate: 0.01}}"),
    # Issue 12, second round: the start after a stop (the rim trap) and a
    # model term local to the stop (the spread of the inhibition).
    "rim": (INHIBIT_ONLY,
        "{planner: {start_after_stop: not_ahead}}"),
    "rim_reach": (INHIBIT_ONLY,
        "{learner: {model_reach: 1.5}, planner: {start_after_stop: not_ahead}}"),
    "lifelong_rim": (INHIBIT_ONLY,
        "{learner: {preset: lifelong}, planner: {start_after_stop: not_ahead}}"),
    "lifelong_rim_reach_goal": (INHIBIT_ONLY,
        "{learner: {preset: lifelong, model_reach: 1.5, forget_goal: 1.5}, "
        "planner: {start_after_stop: not_ahead}}"),
    # Issue 12, third round (docs/learning.md 6.8): a learning width that
    # shrinks with the evidence of earlier stops near the same place.
    "evidence": (INHIBIT_ONLY,
        "{learner: {evidence_radius: 1.5}}"),
    "rim_reach_evidence": (INHIBIT_ONLY,
        "{learner: {model_reach: 1.5, evidence_radius: 1.5}, "
        "planner: {start_after_stop: not_ahead}}"),
    "lifelong_rim_evidence": (INHIBIT_ONLY,
        "{learner: {preset: lifelong, evidence_radius: 1.5}, "
        "planner: {start_after_stop: not_ahead}}"),
    "lifelong_rim_reach_evidence": (INHIBIT_ONLY,
        "{learner: {preset: lifelong, model_reach: 1.5, evidence_radius: 1.5}, "
        "planner: {start_after_stop: not_ahead}}"),
    # A second dissonance, intended vs achieved task outcome: the active via
    # point's neighbourhood is restored while the task stalls.
    "rim_reach_outcome": (INHIBIT_ONLY,
        "{learner: {model_reach: 1.5, outcome_rate: 0.08}, "
        "planner: {start_after_stop: not_ahead}}"),
    "rim_reach_evidence_outcome": (INHIBIT_ONLY,
        "{learner: {model_reach: 1.5, evidence_radius: 1.5, outcome_rate: 0.08}, "
        "planner: {start_after_stop: not_ahead}}"),
    "outcome": (INHIBIT_ONLY,
        "{learner: {outcome_rate: 0.08}}"),
    # The restored neighbourhood = the via point's tolerance disc (0.1 units = 0.7 spacings).
    "rim_reach_outcome_tol": (INHIBIT_ONLY,
        "{learner: {model_reach: 1.5, outcome_rate: 0.08, outcome_radius: 0.7}, "
        "planner: {start_after_stop: not_ahead}}"),
    "rim_reach_evidence_outcome_tol": (INHIBIT_ONLY,
        "{learner: {model_reach: 1.5, evidence_radius: 1.5, outcome_rate: 0.08, "
        "outcome_radius: 0.7}, planner: {start_after_stop: not_ahead}}"),
    # The forward sampler with today's learner (the default before the lookahead),
    # and the lookahead's options (docs/learning.md 7); "default" is the lookahead
    # with route: side and inhibition: clipped.
    "forward": (FORWARD,),
    "lookahead_average": ("{planner: {route: average}}",),
    "lookahead_sample": ("{planner: {route: sample}}",),
    "lookahead_graded": ("{planner: {inhibition: graded}}",),
    "lookahead_veto_only": ("{planner: {inhibition: veto_only}}",),
    "lookahead_no_veto": ("{planner: {veto_fraction: 0.0}}",),
    "lookahead_segment_arm": ("{planner: {veto_arm: segment}}",),
    # The after-stop closure with the segment-armed veto that a stall reopens
    # (docs/learning.md 7.8): fewer, later collisions than the default.
    "lookahead_reopen": ("{planner: {close_after_stop: 1.5, veto_arm: segment, "
                         "reopen_after: 10.0}}",),
    # The learner's switches ablated under the lookahead planner.
    "lookahead_inhibit_only": ("{learner: {preset: inhibit_only}}",),
    "lookahead_no_reach": ("{learner: {model_reach: 0.0}}",),
    "lookahead_no_outcome": ("{learner: {outcome_rate: 0.0}}",),
    "lookahead_no_stop_alpha": ("{learner: {stop_alpha: 0.0}}",),
    "astar": ("{method: astar}",),
    "astar_clear": ("{method: astar, astar: {clear_after: 10.0}}",),
}
CROWDED = ("crowd_corner", "crowd_apex", "crowd_gap", "crowd_via_near", "crowd_centre")
FROM_E1 = ("e2", "e3_removed", "e3_via_at_old", "e3_moved")
HELD_OUT = 4
HELD_OUT_SEED = 20261216
DURATION = 400.0
#: The persistent E1 runs this many times ``duration``.
LONG_FACTOR = 3
#: Collisions and throughput "late" are counted after this many seconds.
WARM_UP_S = 60.0
#: "last 100 s / min": via points reached in this final window, per minute.
LAST_WINDOW_S = 100.0
BASELINE = "astar"
#: The crowded-layout bars against the baseline on the same layout: median
#: throughput ≥ RATIO_BAR × its median, no run below FLOOR_BAR × it, median
#: colliding segments ≤ its median + EXTRA_BAR, ≤ LATE_BAR collisions per 100 s
#: after the first 60 s (median), and no stuck run.
RATIO_BAR, FLOOR_BAR, EXTRA_BAR, LATE_BAR = 0.9, 0.5, 1, 1.0
NO_FIGURES = "{visualization: {figures: false}}"
_LONG_LAYOUT = re.compile(r"e1_(\d+(?:\.\d+)?)s$")


def held_out_layouts(count: int = HELD_OUT, seed: int = HELD_OUT_SEED) -> list[dict]:
    """Random crowded layouts: a polygon of via points, obstacles on both legs of one.

    Each has 3-5 via points on a jittered circle and two obstacles of radius
    0.12-0.18 on the two legs next to a random via point, 0.25-0.4 from it.
    """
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
        layout = {"via_points": via.round(3).tolist(), "obstacles": obstacles}
        try:
            load_scenario(scenario_name="e1", scenario_text=str(layout)).validate()
        except ConfigError:
            continue
        layouts.append(layout)
    return layouts


def layout_scenarios(layout: str, seeds: str, override: str,
                     duration: float = DURATION) -> Iterator[tuple[int, Scenario]]:
    """(seed, scenario) for seeds "FIRST-LAST" of a packaged layout or ``heldout_i``,
    with a YAML ``override`` (a study condition) and no figures: the runs the
    analysis scripts in docs/learning/ repeat."""
    from srnn_drake.scenario import apply_overrides, load_scenario

    first, last = map(int, seeds.split("-"))
    if layout.startswith("heldout_"):
        base = load_scenario(scenario_name="e1",
                             scenario_text=str(held_out_layouts()[int(layout[8:])]))
    else:
        base = load_scenario(scenario_name=layout)
    for seed in range(first, last + 1):
        yield seed, apply_overrides(base, [override, NO_FIGURES,
                                           f"{{random_seed: {seed}, "
                                           f"simulation_duration: {duration}}}"])


def long_name(duration: float) -> str:
    """The layout name of the persistent E1 run of a study of ``duration`` seconds."""
    return f"e1_{LONG_FACTOR * duration:g}s"


def _spec(layout: str, condition: str, seed: int, duration: float, scenario: str = "",
          extra: str = "{}", model: str | None = None, out: str | None = None) -> RunSpec:
    return RunSpec(scenario=scenario or layout,
                   overrides=(*CONDITIONS[condition], extra, NO_FIGURES), seed=seed,
                   duration=duration, model=model, out=out, label=f"{layout},{condition}",
                   tags={"layout": layout, "condition": condition})


def first_specs(conditions: Sequence[str], seeds: Sequence[int], duration: float,
                folder: Path) -> list[RunSpec]:
    """Every run that starts from scratch; E1 writes its run folder under ``folder``."""
    held = [str(layout) for layout in held_out_layouts()]
    specs = []
    for condition in conditions:
        for seed in seeds:
            specs += [
                _spec("e1", condition, seed, duration, out=str(folder / f"{condition}-{seed}")),
                _spec(long_name(duration), condition, seed, LONG_FACTOR * duration, "e1"),
                _spec("e3_removed_fresh", condition, seed, duration, "e3_removed"),
                *(_spec(layout, condition, seed, duration) for layout in CROWDED),
                *(_spec(f"heldout_{i}", condition, seed, duration, "e1", text)
                  for i, text in enumerate(held))]
    return specs


def from_e1_specs(e1_specs: Sequence[RunSpec]) -> list[RunSpec]:
    """The runs that start from each E1 run's model (or the A* baseline's grid)."""
    specs = []
    for e1 in e1_specs:
        folder = Path(e1.out)
        start = folder / "occupancy.npz"
        start = start if start.exists() else folder / "model.npz"
        specs += [_spec(layout, e1.tags["condition"], e1.seed, e1.duration, model=str(start))
                  for layout in FROM_E1]
    return specs


def _measure(spec: RunSpec, result: RunResult) -> dict:
    """One row of the study: the run's identity and metrics (in the worker)."""
    return {"layout": spec.tags["layout"], "condition": spec.tags["condition"],
            "seed": spec.seed, **row_metrics(result, spec.tags["layout"])}


def row_metrics(result: RunResult, layout: str) -> dict:
    """The acceptance metrics of one run, and the lifelong ones of issue 12."""
    from srnn_drake.core.metrics import record_via_at
    from srnn_drake.study.evaluation import acceptance_metrics

    s = result.summary
    row = acceptance_metrics(s)
    end = s["sim_time_s"]
    via = np.asarray(result.scenario.via_points, dtype=float)
    stops = [r.stop_time for r in result.records if r.stop_time is not None]
    row["late_per_100s"] = 100.0 * sum(t > WARM_UP_S for t in stops) / (end - WARM_UP_S)
    reach_times, first_old = [], None
    for r in result.records:
        for row_index in r.reached_rows:
            t = r.start_time + result.scenario.planner.step_duration * row_index
            reach_times.append(t)
            if layout == "e3_via_at_old" and first_old is None \
                    and record_via_at(r, row_index, via) == new_via_points(layout)[0]:
                first_old = t
    row["throughput_last100"] = (sum(t >= end - LAST_WINDOW_S for t in reach_times)
                                 * (60.0 / LAST_WINDOW_S))
    row["first_old_via_s"] = first_old
    first = s["per_obstacle"][0] if s["per_obstacle"] else {}
    row["obstacle0_collisions"] = first.get("collisions")
    row["obstacle0_adaptation_s"] = first.get("adaptation_time_s")
    return row


def run_study(conditions: Sequence[str], seeds: Sequence[int], duration: float = DURATION,
              workers: int = 2) -> list[dict]:
    """Every run of the study; rows ordered by condition, seed, then layout."""
    unknown = [c for c in conditions if c not in CONDITIONS]
    if unknown:
        raise ConfigError(f"--conditions: unknown {unknown}; choose from {list(CONDITIONS)}")
    if not duration > WARM_UP_S:
        raise ConfigError(f"--duration must be > {WARM_UP_S:g} s (collisions are counted "
                          f"after the first {WARM_UP_S:g} s), got {duration:g}")
    execution = "process" if workers > 1 else "serial"
    with tempfile.TemporaryDirectory() as tmp:
        first = first_specs(conditions, seeds, duration, Path(tmp))
        rows = require_ok(run_specs(first, _measure, execution=execution, workers=workers,
                                    desc="lifelong, from scratch"))
        later = from_e1_specs([s for s in first if s.tags["layout"] == "e1"])
        rows += require_ok(run_specs(later, _measure, execution=execution, workers=workers,
                                     desc="lifelong, from E1"))
    order = ["e1", *FROM_E1, long_name(duration), "e3_removed_fresh", *CROWDED]
    return sorted(rows, key=lambda r: (list(CONDITIONS).index(r["condition"]), r["seed"],
                                       _index(order, r["layout"])))


def _index(order: list[str], layout: str) -> tuple[int, str]:
    return (order.index(layout), "") if layout in order else (len(order), layout)


def table(rows: list[dict]) -> str:
    """Markdown: one line per (layout, condition), medians [IQR] over seeds."""
    header = ["layout", "condition", "colliding segments", "collisions / 100 s after 60 s",
              "collision-free last 300 s", "stuck", "via points / min", "last 100 s / min",
              "first reach of old spot (s)", "obstacle 0: collisions, first → last (s)"]
    groups = _groups(rows)
    keys = sorted(groups, key=lambda k: (k[0], list(CONDITIONS).index(k[1])))
    lines = []
    for layout, condition in keys:
        group = groups[layout, condition]
        old = [r["first_old_via_s"] for r in group]
        old_text = MISSING if layout != "e3_via_at_old" else (
            f"{median_iqr(old)}; ≤ 30 s in {tables.count([_within(v, 30.0) for v in old])}")
        lines.append([
            layout, condition, median_iqr([r["collisions"] for r in group]),
            median_iqr([r["late_per_100s"] for r in group], 2),
            tables.count([r["stopped_for_good"] for r in group]),
            sum(bool(r["stuck"]) for r in group),
            median_iqr([r["throughput_per_min"] for r in group], 2),
            median_iqr([r["throughput_last100"] for r in group]), old_text,
            f"{median_iqr([r['obstacle0_collisions'] for r in group])}, "
            f"{median_iqr([r['obstacle0_adaptation_s'] for r in group], 2)}"])
    return tables.markdown_table(header, lines) + "\n"


def _groups(rows: list[dict]) -> dict[tuple[str, str], list[dict]]:
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["layout"], r["condition"]), []).append(r)
    return groups


def _within(value: float | None, limit: float) -> bool:
    return value is not None and value <= limit


def _of(group: list[dict], key: str) -> float | None:
    return median(r[key] for r in group)


def _ratio(after: list[dict], fresh: list[dict]) -> float:
    return _of(after, "throughput_last100") / _of(fresh, "throughput_last100")


def bars(rows: list[dict], baseline: str = BASELINE) -> str:
    """Markdown: each acceptance bar (kinematic) per condition, measured value.

    "LAYOUT vs astar" cells: median throughput as a multiple of the baseline's
    (and the lowest run's), median colliding segments minus the baseline's,
    median collisions per 100 s after the first 60 s, stuck runs; ✓ when every
    bar holds (``RATIO_BAR``, ``FLOOR_BAR``, ``EXTRA_BAR``, ``LATE_BAR``, 0).
    """
    conditions = [c for c in CONDITIONS if any(r["condition"] == c for r in rows)]
    by = _groups(rows)
    held = sorted({r["layout"] for r in rows if r["layout"].startswith("heldout")})
    matches = (_LONG_LAYOUT.match(name) for name in sorted({r["layout"] for r in rows}))
    longs = [(m.group(0), float(m.group(1))) for m in matches if m]
    lines = []

    def line(name, cell):
        values = []
        for c in conditions:
            try:
                values.append(cell(c))
            except (KeyError, TypeError, ZeroDivisionError):
                values.append(MISSING)
        lines.append([name, *values])

    def versus_baseline(c, layout):
        mine, base = by[layout, c], by[layout, baseline]
        reference = _of(base, "throughput_per_min")
        ratio = _of(mine, "throughput_per_min") / reference
        lowest = min(r["throughput_per_min"] for r in mine) / reference
        extra = _of(mine, "collisions") - _of(base, "collisions")
        late = _of(mine, "late_per_100s")
        stuck = sum(bool(r["stuck"]) for r in mine)
        ok = (ratio >= RATIO_BAR and lowest >= FLOOR_BAR and extra <= EXTRA_BAR
              and late <= LATE_BAR and not stuck)
        return (f"{ratio:.2f}× (≥ {lowest:.2f}×), {extra:+g}, {late:.2g}, {stuck} "
                f"{'✓' if ok else '✗'}")

    def speed_ratio(c, layout):
        return (_of(by[layout, c], "throughput_per_min")
                / _of(by[layout, baseline], "throughput_per_min"))

    for layout in ("e1", "e2"):
        line(f"{layout}: median colliding segments ≤ 2; collision-free last 300 s ≥ 19/20; "
             f"throughput ≥ 1.0 × {baseline}",
             lambda c, name=layout: f"{_of(by[name, c], 'collisions'):g}; "
             f"{tables.count([r['stopped_for_good'] for r in by[name, c]])}; "
             f"{speed_ratio(c, name):.2f}×")
    for name, seconds in longs:
        line(f"e1 {seconds:g} s: median collisions after 60 s ≤ 1",
             lambda c, name=name, seconds=seconds:
             f"{_of(by[name, c], 'late_per_100s') * (seconds - WARM_UP_S) / 100:.3g}")
    for group, layouts in (("packaged", ("e1", "e2") + CROWDED), ("held-out", held)):
        line(f"{group}: stuck runs (0 on every layout)",
             lambda c, names=layouts: str(sum(bool(r["stuck"]) for n in names
                                              for r in by[n, c])))
        for layout in layouts:
            line(f"{layout} vs {baseline}", lambda c, name=layout: versus_baseline(c, name))
    line(f"e3_via_at_old: reached within {REACH_WITHIN_S:g} s in ≥ 19/20",
         lambda c: tables.count([_within(r["first_old_via_s"], REACH_WITHIN_S)
                                 for r in by["e3_via_at_old", c]]))
    line(f"e3_removed: last 100 s ≥ {REMOVED_RATIO:.2f} × fresh network",
         lambda c: f"{_ratio(by['e3_removed', c], by['e3_removed_fresh', c]):.2f}×")
    line(f"e3_moved: median colliding segments on it ≤ {MOVED_COLLISIONS}, first → last "
         f"≤ {MOVED_ADAPTATION_S:g} s",
         lambda c: f"{_of(by['e3_moved', c], 'obstacle0_collisions'):g}, "
         f"{_of(by['e3_moved', c], 'obstacle0_adaptation_s'):.3g} s")
    return tables.markdown_table(["bar", *conditions], lines) + "\n"


def read_rows(path: Path) -> list[dict]:
    """The rows of a study CSV as written (strings); none if the file does not exist."""
    if not path.exists():
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def parse_row(row: dict) -> dict:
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


def experiment_lifelong(out: Path, seeds: Sequence[int], workers: int = 2,
                        duration: float | None = None,
                        conditions: Sequence[str] = tuple(CONDITIONS)) -> Path:
    """Run the study, merge its rows into OUT.csv, write OUT.md; the Markdown file.

    ``out`` is the path prefix, or either file's path. Rows already in OUT.csv
    for another (layout, condition, seed) are kept, so the study can be run in
    parts; a run done again replaces its row.
    """
    out = out.with_suffix("") if out.suffix in (".md", ".csv") else out
    duration = DURATION if duration is None else duration
    rows = run_study(conditions, seeds, duration, workers)
    csv_path, md_path = out.with_name(out.name + ".csv"), out.with_name(out.name + ".md")
    done = {(r["layout"], r["condition"], str(r["seed"])) for r in rows}
    kept = [r for r in read_rows(csv_path)
            if (r["layout"], r["condition"], str(int(float(r["seed"])))) not in done]
    out.parent.mkdir(parents=True, exist_ok=True)
    tables.write_csv(csv_path, kept + rows)
    parsed = [parse_row(r) for r in read_rows(csv_path)]
    command = (f"srnn-drake experiment lifelong --seeds {tables.format_seeds(seeds)} "
               f"--conditions {','.join(conditions)} --duration {duration:g} "
               f"--workers {workers} --out {md_path}")
    text = (table(parsed) + "\n" + bars(parsed) + "\nLAYOUT vs astar: median throughput × "
            "the baseline's, median colliding segments − the baseline's, median collisions "
            "per 100 s after 60 s, stuck runs; ✓ when all hold "
            f"(≥ {RATIO_BAR:g}, lowest run ≥ {FLOOR_BAR:g}, ≤ +{EXTRA_BAR:g}, "
            f"≤ {LATE_BAR:g}, 0).\n")
    atomic_write_text(md_path, f"Kinematic backend. Last command: `{command}` (the rows of "
                               f"earlier invocations on other seeds or conditions kept)\n\n"
                               f"{text}")
    print(text)
    return md_path
