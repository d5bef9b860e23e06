"""Where the learned inhibition of one e1_3d run lies, per code (docs/threed.md, "Factorized code").

    PYTHONPATH=$PWD python docs/threed/inhibited_shape.py [SEED]

For the full grid and the plane x depth code: the inhibited neurons of both fields of
``study.threed.learned_fields`` (``metrics.inhibited_mask``: at or below half the most
negative change), how many of the neurons inside the sphere and inside the volume the tool's
centre cannot enter (grown by the tool radius) they cover, and how many lie in each depth layer.
"""

import sys

import numpy as np

from srnn_drake.core.geometry import inside_any
from srnn_drake.core.metrics import inhibited_mask
from srnn_drake.study.threed import learned_fields, run_row


def main() -> None:
    seed = int(sys.argv[1]) if len(sys.argv) > 1 else 0
    for coding in ("full", "plane_depth"):
        _, result = run_row("e1_3d", seed, 400.0, f"{{network: {{coding: {coding}}}}}")
        grid, scenario = result.srnn.grid, result.scenario
        inside = inside_any(grid.positions, scenario.obstacles)
        blocked = inside_any(grid.positions, scenario.obstacles, scenario.tool_radius)
        for name, field in zip(("all pre", "local"), learned_fields(result)):
            mask = inhibited_mask(field)
            layers = np.bincount(np.flatnonzero(mask) // (grid.n * grid.n), minlength=grid.layers)
            print(f"{coding:12s} {name:8s} inhibited {mask.sum():4d}  inside the sphere "
                  f"{(mask & inside).sum()}/{inside.sum()}  inside the blocked volume "
                  f"{(mask & blocked).sum()}/{blocked.sum()}  per layer {layers.tolist()}")


if __name__ == "__main__":
    main()
