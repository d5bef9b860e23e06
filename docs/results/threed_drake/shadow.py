"""Which part of the arm stopped it: the tool at the margin, or the arm behind the tip.

    PYTHONPATH=$PWD python docs/results/threed_drake/shadow.py MODELS FIRST-LAST \
        [OUT.json] [CODING]

Runs e1_3d and e2_3d (from MODELS/e1_3d-seedS.npz, the folder of a `study.threed --backend
drake` batch of the same CODING, default full) on the Drake station, and classes every
safety stop by the tool's distance from the surface of the obstacle it stopped at: "tool"
when it is within the stop distance (tool radius + margin) + TOLERANCE, "shadow" beyond
(another arm geometry was within the margin), in all and among the stops after the first
SETTLE seconds (the late ones, after the first contacts). The safety stop watches every arm
geometry (docs/threed.md, "The Drake station").
"""

import json
import sys
from pathlib import Path

import numpy as np

from srnn_drake.core.geometry import surface_distance
from srnn_drake.study.threed import run_row, srnn_text

#: The tool's overshoot past the latch, at most (normalized units; 0.6 cm).
TOLERANCE = 0.02
#: Stops after this time (s) are counted apart as late.
SETTLE = 20.0


def classify(result) -> dict:
    """Stops per class and obstacle for one run."""
    scenario = result.scenario
    obstacles = scenario.timeline().every_obstacle()
    limit = scenario.stop_distance + TOLERANCE
    counts = {kind: [0] * len(obstacles)
              for kind in ("tool", "shadow", "late_tool", "late_shadow")}
    for record in result.records:
        if record.stop_step is None or record.collided_obstacle is None:
            continue
        j = int(record.collided_obstacle)
        tool = record.executed[record.stop_step][None]
        near = float(surface_distance(tool, obstacles[j])[0]) <= limit
        kind = "tool" if near else "shadow"
        counts[kind][j] += 1
        if record.start_time >= SETTLE:
            counts["late_" + kind][j] += 1
    return counts


def main() -> None:
    models = Path(sys.argv[1])
    first, last = (int(v) for v in sys.argv[2].split("-"))
    coding = sys.argv[4] if len(sys.argv) > 4 else "full"
    rows = []
    for seed in range(first, last + 1):
        for name, text in (("e1_3d", srnn_text(coding)),
                           ("e2_3d", srnn_text(coding, model=models / f"e1_3d-seed{seed}.npz"))):
            row, result = run_row(name, seed, 400.0, text, None, "drake")
            rows.append({"scenario": name, "seed": seed, "collisions": row["collisions"],
                         **classify(result)})
            print(json.dumps(rows[-1]), flush=True)
    for name in ("e1_3d", "e2_3d"):
        mine = [r for r in rows if r["scenario"] == name]
        tool = np.array([r["tool"] for r in mine])
        shadow = np.array([r["shadow"] for r in mine])
        print(f"{name}: stops per obstacle, median over seeds: tool {np.median(tool, 0)}, "
              f"shadow {np.median(shadow, 0)}; all seeds: tool {tool.sum(0)}, "
              f"shadow {shadow.sum(0)}; after {SETTLE:g} s, all seeds: tool "
              f"{np.array([r['late_tool'] for r in mine]).sum(0)}, shadow "
              f"{np.array([r['late_shadow'] for r in mine]).sum(0)}")
    if len(sys.argv) > 3 and sys.argv[3]:
        Path(sys.argv[3]).write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
