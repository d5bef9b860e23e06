"""The repair bar at fault and repair times other than e4_repair's (not packaged).

    PYTHONPATH=$PWD python docs/faults/repair_timing.py FAULT REPAIR FIRST-LAST OUT.json

Runs e4_repair on Drake with its events moved (the elbow limit at FAULT s, repaired at REPAIR
s, the loop with the freed via point from REPAIR s), once with today's learner and once with
``learner.tracking_reopen: false``, and prints when the freed via point is first reached after
the repair (``study.e4.measure_e4``), per seed.
"""

import json
import sys
from pathlib import Path

import numpy as np

from srnn_drake.backends.drake import run_drake
from srnn_drake.scenario import load_scenario
from srnn_drake.study.e4 import REPAIR_REACH_S, measure_e4

VIA = "[[-0.6, -0.6], [0.0, -0.7], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]]"
CONDITIONS = {"default": "", "no_reopen": ", learner: {tracking_reopen: false}"}


def main() -> None:
    fault, repair = float(sys.argv[1]), float(sys.argv[2])
    first, last = (int(v) for v in sys.argv[3].split("-"))
    events = (f"events: [{{time: {fault}, joint_fault: {{joint: joint_4, kind: limit, "
              f"lower: 0.0, upper: 1.92}}}}, {{time: {repair}, joint_fault: {{joint: joint_4, "
              f"kind: repaired}}}}, {{time: {repair}, via_points: {VIA}}}]")
    rows = []
    for name, extra in CONDITIONS.items():
        for seed in range(first, last + 1):
            scenario = load_scenario(scenario_name="e4_repair",
                                     scenario_text="{" + events + extra + "}")
            scenario.random_seed = seed
            measured = measure_e4(None, run_drake(scenario))
            rows.append({"condition": name, "seed": seed,
                         "repair_reach_s": measured["repair_reach_s"],
                         "dissonant_segments_after_fault":
                             measured["summary"]["dissonant_segments_after_fault"],
                         "throughput_per_min": measured["summary"]["throughput_per_min"]})
            print(json.dumps(rows[-1]), flush=True)
    Path(sys.argv[4]).write_text(json.dumps(rows, indent=1) + "\n")
    for name in CONDITIONS:
        mine = [r for r in rows if r["condition"] == name]
        reach = [r["repair_reach_s"] for r in mine]
        within = sum(t is not None and t <= REPAIR_REACH_S for t in reach)
        print(f"fault {fault:g} s, repair {repair:g} s, {name}: freed via point within "
              f"{REPAIR_REACH_S:g} s in {within}/{len(mine)}; reach times {reach}; dissonant "
              f"after the fault {np.median([r['dissonant_segments_after_fault'] for r in mine])}"
              f"; throughput {np.median([r['throughput_per_min'] for r in mine]):.2f} / min")


if __name__ == "__main__":
    main()
