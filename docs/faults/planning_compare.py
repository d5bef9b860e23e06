"""A fault scenario under the E4 scenarios' planning and under E1's, seed by seed.

    PYTHONPATH=$PWD python docs/faults/planning_compare.py SCENARIO FIRST-LAST OUT.json

SCENARIO is a packaged scenario; one without a joint fault (the held-out layouts) gets
e4_limit's fault at 100 s. Each seed runs on the Drake station twice: with the planning the
E4 scenarios set (docs/faults.md, "Fifth round": horizon_rule board, veto_scope region,
close_after_stop 1.5, learn_stopped before_plan) and with E1's (the defaults). Two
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
PLANNING = {
    "e4": "planner: {horizon_rule: board, veto_scope: region, close_after_stop: 1.5}, "
          "learner: {learn_stopped: before_plan}",
    "e1": "planner: {horizon_rule: edge, veto_scope: global, close_after_stop: 0.0}, "
          "learner: {learn_stopped: at_end}",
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
    first, last = (int(v) for v in seeds.split("-"))
    jobs = [(name, planning, seed) for planning in PLANNING for seed in range(first, last + 1)]
    with Pool(2) as pool:
        rows = pool.map(run, jobs)
    out.write_text(json.dumps(rows, indent=1, default=float) + "\n")
    for row in rows:
        print(json.dumps({k: v for k, v in row.items() if k != "dissonant"}, default=float),
              " ".join(row["dissonant"]))
    for planning in PLANNING:
        mine = [r for r in rows if r["planning"] == planning]
        cells = []
        for key in KEYS:
            v = np.array([r[key] for r in mine], dtype=float)
            cells.append(f"{key} {np.median(v):.2f} [{np.percentile(v, 25):.2f}, "
                         f"{np.percentile(v, 75):.2f}]")
        print(f"{name}, {planning} planning, seeds {seeds}: " + "; ".join(cells))


if __name__ == "__main__":
    main()
