"""The planner's ceiling: the network given the true obstacle map, learning off (learning.md 6.9).

    PYTHONPATH=$PWD python docs/learning/oracle_map.py LAYOUT FIRST-LAST INFLATE ["OVERRIDE"]

The incoming weights of every neuron within radius + tool radius + INFLATE grid spacings of an
obstacle centre (the obstacle in the tool's configuration space, widened) are lowered by 10 nats
(a veto: exp(-10) = 5e-5), every other weight is the untrained prior; the layout then runs with
learning disabled. What this map cannot do, no learned inhibition can: the network never learns
more than where the obstacles are. LAYOUT is a packaged scenario or heldout_0..3; OVERRIDE a
scenario YAML mapping (e.g. "{network: {grid_size: 30, recurrent_width: 4.14286}}").
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.core.grid import StateGrid, initial_weights
from srnn_drake.core.model_io import save_model
from srnn_drake.study.lifelong import layout_scenarios

VETO_NATS = 10.0
STUCK_S = 60.0


def oracle_weights(scenario, inflate: float) -> np.ndarray:
    """The untrained prior with the obstacles' (widened) configuration space vetoed."""
    grid = StateGrid(scenario.network.grid_size)
    weights = np.array(initial_weights(grid, scenario.network), dtype=float)
    blocked = np.zeros(grid.size, dtype=bool)
    for obstacle in scenario.obstacles:
        distance = np.linalg.norm(grid.positions - np.asarray(obstacle.center), axis=1)
        blocked |= distance <= obstacle.radius + scenario.tool_radius + inflate * grid.spacing
    weights[:, blocked] -= VETO_NATS
    return weights


def main() -> None:
    layout, seeds, inflate = sys.argv[1], sys.argv[2], float(sys.argv[3])
    override = sys.argv[4] if len(sys.argv) > 4 else "{}"
    folder = Path(tempfile.mkdtemp(prefix="oracle_"))
    rows = []
    for seed, scenario in layout_scenarios(layout, seeds, override):
        model = folder / "model.npz"
        if not model.exists():
            save_model(model, oracle_weights(scenario, inflate), scenario.network)
        scenario.initial_model, scenario.learner.enabled = str(model), False
        summary = run_kinematic(scenario).summary
        last = summary["last_via_point_time_s"] or 0.0
        rows.append((summary["throughput_per_min"], summary["collisions"],
                     last < summary["sim_time_s"] - STUCK_S))
    throughput, collisions, stuck = (np.array(column) for column in zip(*rows))
    print(f"{layout} inflate {inflate:g} {override}: via points/min median "
          f"{np.median(throughput):.2f} {np.round(throughput, 1).tolist()}; collisions median "
          f"{np.median(collisions):g} {collisions.tolist()}; stuck {int(stuck.sum())}/{len(rows)}")


if __name__ == "__main__":
    main()
