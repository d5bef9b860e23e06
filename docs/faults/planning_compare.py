"""A fault scenario under the E4 scenarios' planning and learning, and under earlier ones.

    PYTHONPATH=$PWD python docs/faults/planning_compare.py SCENARIO FIRST-LAST OUT.json [ARMS]

SCENARIO is a packaged scenario; one without a joint fault (the held-out layouts) gets
e4_limit's fault at 100 s. Each seed runs on the Drake station once per arm (ARMS, comma
separated; default all three): "e4", today's E4 scenarios (docs/faults.md, "Fifth round":
horizon_rule board, veto_scope region, close_after_stop 1.5, learn_stopped before_plan, and
the default tracking_model_reach 0); "e4_local", the same with a tracking stop's model term
local as a contact's (tracking_model_reach 1.5 = model_reach); "e1", E1's planning with that
local term (the fourth round's runs). Rows already in OUT.json for other arms are kept. Two
processes. Prints per run the summary's fault measures and the dissonant segments after
the fault as START + t (tracking stop) / c (contact stop) / d (no stop), then the medians.
"""

import json
import sys
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from srnn_drake.backends.drake import run_drake
from srnn_drake.scenario import load_scenario

FAULT = "events: [{time: 100.0, joint_fault: {joint: joint_4, kind: limit, lower: 0.0, upper: 1.92}}]"
E4_PLANNER = "planner: {horizon_rule: board, veto_scope: region, close_after_stop: 1.5}"
PLANNING = {
    "e4": E4_PLANNER + ", learner: {learn_stopped: before_plan, tracking_model_reach: 0.0}",
    "e4_local": E4_PLANNER + ", learner: {learn_stopped: before_plan, tracking_model_reach: 1.5}",
    "e1": "planner: {horizon_rule: edge, veto_scope: global, close_after_stop: 0.0}, "
          "learner: {learn_stopped: at_end, tracking_model_reach: 1.5}",
}
KEYS = ("dissonant_segments_after_fault", "fault_recovery_s", "tracking_stops_after_fault",
        "collisions", "throughput_before_repair_per_min", "throughput_per_min",
        "max_penetration_mm")
#: A stop with the arm nearer an obstacle than this (m) is a contact stop.
CONTACT_M = 0.0105


def stop_kind(result, record) -> str:
    """The record's start time and how it ended: t, c or d."""
    if record.stop_step is None:
        return f"{record.start_time:.1f}d"
    times = result.extra_logs["time"]
    distance = result.extra_logs["obstacle_distance"][:, 0]
    k = min(int(np.searchsorted(times, record.stop_time)), len(times) - 1)
    return f"{record.start_time:.1f}{'c' if distance[k] < CONTACT_M else 't'}"


def run(job: tuple[str, str, int]) -> dict:
    name, planning, seed = job
    scenario = load_scenario(scenario_name=name)
    extra = PLANNING[planning] + ("" if scenario.timeline().has_faults else ", " + FAULT)
    scenario = load_scenario(scenario_name=name, scenario_text="{" + extra + "}")
    scenario.random_seed = seed
    result = run_drake(scenario)
    fault = result.summary["fault_time_s"]
    return {"scenario": name, "planning": planning, "seed": seed,
            **{key: result.summary.get(key) for key in KEYS},
            "dissonant": [stop_kind(result, r) for r in result.records
                          if r.start_time >= fault and np.any(r.alpha > 0)]}


def main() -> None:
    name, seeds, out = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    arms = sys.argv[4].split(",") if len(sys.argv) > 4 else list(PLANNING)
    first, last = (int(v) for v in seeds.split("-"))
    jobs = [(name, planning, seed) for planning in arms for seed in range(first, last + 1)]
    with Pool(2) as pool:
        rows = pool.map(run, jobs)
    for row in rows:
        print(json.dumps({k: v for k, v in row.items() if k != "dissonant"}, default=float),
              " ".join(row["dissonant"]))
    kept = [r for r in (json.loads(out.read_text()) if out.exists() else [])
            if r["planning"] not in arms]
    rows = kept + rows
    out.write_text(json.dumps(rows, indent=1, default=float) + "\n")
    for planning in PLANNING:
        mine = [r for r in rows if r["planning"] == planning]
        if not mine:
            continue
        cells = []
        for key in KEYS:
            v = np.array([r[key] for r in mine], dtype=float)
            cells.append(f"{key} {np.median(v):.2f} [{np.percentile(v, 25):.2f}, "
                         f"{np.percentile(v, 75):.2f}]")
        print(f"{name}, {planning} planning, seeds {seeds}: " + "; ".join(cells))


if __name__ == "__main__":
    main()
