"""What keeps the arm out of the freed region after e4_repair's repair:
python docs/faults/repair_wall.py RUNS [CONDITION]  (CONDITION: e4_repair, the default)

Per seed, from the map learned up to the repair (``phase_weight_change`` at 250 s): the
planner's walls (``veto_mask`` as ``inhibited_inside`` counts them: at most half the most
negative mean incoming change, once that is below -0.5 nats), how many lie in the region the
fault removed (the offline unreachable set), the deepest wall neuron there and its distance
from the freed via point against the outcome restoration's radius (0.7 grid spacings); then
the via points reached after the repair and where the tool ends its segments.
"""

import json
import sys
from pathlib import Path

import numpy as np

from srnn_drake.core.grid import StateGrid
from srnn_drake.core.lookahead import veto_mask
from srnn_drake.study.e4 import FREED_VIA, _map

folder = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/e4")
condition = sys.argv[2] if len(sys.argv) > 2 else "e4_repair"
REPAIR = 250.0
fault_map = _map("joint_4", "limit", 0.0, 1.92, None)
grid = StateGrid(15)
removed = ~fault_map.reachable_at(grid.positions)
for seed in range(10):
    run = folder / f"{condition}-seed{seed}"
    if not (run / "log.npz").exists():
        continue
    data = np.load(run / "log.npz")
    change = data["phase_weight_change"][1]  # just before the repair
    walls = veto_mask(change, 0.5, 0.5)
    deepest = int(np.argmin(np.where(removed, change, np.inf)))
    distance = float(np.linalg.norm(grid.positions[deepest] - FREED_VIA))
    after = data["start_time"] >= REPAIR
    ends = data["executed"][after][:, -1]
    measured = Path(str(run) + ".e4.json")
    reached = (json.loads(measured.read_text())["reached"] if measured.exists() else None)
    reach = ("?" if reached is None else
             f"{sum(t >= REPAIR for t, _, _ in reached)} via points after the repair, "
             f"the freed one first at "
             + next((f"{t - REPAIR:.1f} s" for t, _, p in reached if t >= REPAIR and
                     np.hypot(p[0] - FREED_VIA[0], p[1] - FREED_VIA[1]) < 0.15), "never"))
    print(f"seed {seed}: deepest {change.min():.2f} nats at {grid.positions[np.argmin(change)].round(2)}; "
          f"{walls.sum()} wall neurons, {np.sum(walls & removed)} in the removed region; "
          f"deepest there {change[deepest]:.2f} at {grid.positions[deepest].round(2)}, "
          f"{distance:.2f} units from the freed via point (restoration radius "
          f"{0.7 * grid.spacing:.2f}); {reach}; segment ends after the repair: median "
          f"{np.median(ends, axis=0).round(2)}")
