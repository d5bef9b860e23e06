"""A screen of planner variants with learning on (learning.md 7.4): crowded, held-out and E1.

    PYTHONPATH=$PWD python docs/learning/planner_screen.py TAG "OVERRIDE" [FIRST-LAST]

Runs every layout below from scratch (kinematic, 400 s, two processes) with the scenario
override, and prints per layout the median throughput as a multiple of the A* baseline's median
on the same seeds (read from lifelong80_seeds_0-19.csv; A* does not depend on the planner), the
lowest run's multiple, median colliding segments beside A*'s, stuck runs and the median
collisions per 100 s after the first 60 s. Writes the rows to runs/planner_screen_TAG.json.
"""

import csv
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

LAYOUTS = ("e1", "crowd_corner", "crowd_apex", "crowd_gap", "crowd_via_near", "crowd_centre",
           "heldout_0", "heldout_1", "heldout_2", "heldout_3")
BASELINE = Path(__file__).with_name("lifelong80_seeds_0-19.csv")


def one(job: tuple[str, int, str]) -> tuple:
    from srnn_drake.backends.kinematic import run_kinematic
    from srnn_drake.study.lifelong import layout_scenarios, row_metrics

    layout, seed, override = job
    (_, scenario), = layout_scenarios(layout, f"{seed}-{seed}", override)
    m = row_metrics(run_kinematic(scenario), layout)
    return layout, seed, m["throughput_per_min"], m["collisions"], bool(m["stuck"]), \
        m["late_per_100s"]


def main() -> None:
    tag, override = sys.argv[1], sys.argv[2]
    first, last = map(int, (sys.argv[3] if len(sys.argv) > 3 else "0-4").split("-"))
    jobs = [(layout, seed, override) for layout in LAYOUTS for seed in range(first, last + 1)]
    with ProcessPoolExecutor(2) as pool:
        rows = list(pool.map(one, jobs))
    astar: dict[str, list[tuple[float, float]]] = {}
    for r in csv.DictReader(open(BASELINE)):
        if r["condition"] == "astar" and first <= int(float(r["seed"])) <= last:
            astar.setdefault(r["layout"], []).append((float(r["throughput_per_min"]),
                                                      float(r["collisions"])))
    print(f"{tag} {override}")
    for layout in LAYOUTS:
        mine = [r for r in rows if r[0] == layout]
        throughput = np.array([r[2] for r in mine])
        reference = np.median([a[0] for a in astar[layout]])
        astar_collisions = np.median([a[1] for a in astar[layout]])
        print(f"  {layout:15s} {np.median(throughput) / reference:5.2f}x "
              f"(lowest {throughput.min() / reference:4.2f}) colliding "
              f"{np.median([r[3] for r in mine]):4.1f} (A* {astar_collisions:g})"
              f" stuck {sum(r[4] for r in mine)} late {np.median([r[5] for r in mine]):.2f}")
    out = Path("runs") / f"planner_screen_{tag}.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(rows))


if __name__ == "__main__":
    main()
