"""The spread of the learned inhibition per kinematic run (docs/learning.md 6.8).

    PYTHONPATH=$PWD python docs/learning/inhibited_area.py LAYOUT FIRST-LAST "OVERRIDE" [DURATION]

Prints, per seed, the inhibited area (docs/scale.md's definition: neurons whose mean incoming
weight change is at or below half its most negative value, one grid cell each) over the
obstacles' area, and the mean incoming change of the neuron nearest to the most inhibited via
point (nats; the gap a via point needs). LAYOUT is a packaged scenario or heldout_0..3.
"""

import math
import sys

import numpy as np

from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.study.lifelong import layout_scenarios
from srnn_drake.study.resolution import inhibited_area


def main() -> None:
    layout, seeds, override = sys.argv[1], sys.argv[2], sys.argv[3]
    duration = float(sys.argv[4]) if len(sys.argv) > 4 else 400.0
    for seed, scenario in layout_scenarios(layout, seeds, override, duration):
        result = run_kinematic(scenario)
        n = scenario.network.grid_size
        change = np.asarray(result.incoming_change, dtype=float)
        obstacles = sum(math.pi * o.radius ** 2 for o in scenario.obstacles)
        grid = result.srnn.grid
        via = np.asarray(scenario.via_points, dtype=float)
        nearest = np.argmin(np.linalg.norm(grid.positions[None] - via[:, None], axis=2), axis=1)
        reached = result.summary["via_points_reached"]
        print(f"{layout} seed {seed}: inhibited/obstacles "
              f"{inhibited_area(change, n) / obstacles:.2f} "
              f"via_point_change_min {change[nearest].min():.2f} "
              f"collisions {result.summary['collisions']} "
              f"via_per_min {reached / duration * 60:.1f}")


if __name__ == "__main__":
    main()
