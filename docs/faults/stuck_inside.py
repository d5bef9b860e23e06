"""Where e4_limit's segments start after the fault:
python docs/faults/stuck_inside.py RUNS/e4 [CONDITION]  (CONDITION: e4_limit, the default, or
e4_limit_where).

Per seed: segments after the fault, how many stopped, how many at step 1, and the share
of them that start inside the unreachable set (the offline map of the elbow limit).
"""

import sys
from pathlib import Path

import numpy as np

from srnn_drake.study.e4 import _map

folder = Path(sys.argv[1] if len(sys.argv) > 1 else "runs/e4")
condition = sys.argv[2] if len(sys.argv) > 2 else "e4_limit"
fault_map = _map("joint_4", "limit", 0.0, 1.92, None)
for seed in range(10):
    log = folder / f"{condition}-seed{seed}" / "log.npz"
    if not log.exists():
        continue
    data = np.load(log)
    after = data["start_time"] >= 100.0
    stop = data["stop_step"][after]
    starts = data["executed"][after][:, 0]
    inside = ~fault_map.reachable_at(starts)
    step1 = f"{inside[stop == 1].mean():.2f}" if np.any(stop == 1) else "-"
    print(f"seed {seed}: {after.sum()} segments after the fault, {np.sum(stop >= 0)} stopped, "
          f"{np.sum(stop == 1)} at step 1, "
          f"{inside.mean():.2f} start inside the unreachable set "
          f"({step1} of those stopped at step 1)")
