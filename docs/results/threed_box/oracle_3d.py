"""The 3-D planner's ceiling: the full grid given the true obstacle map, learning off.

    PYTHONPATH=$PWD python docs/results/threed_box/oracle_3d.py SCENARIO FIRST-LAST INFLATE \
        [OVERRIDE] [BACKEND]

The 3-D form of docs/learning/oracle_map.py: the incoming weights of every neuron whose
centre lies within the tool radius + INFLATE grid spacings of an obstacle's surface (inside
included; spheres and boxes) are lowered by 10 nats, every other weight is the untrained
prior, and the scenario runs on BACKEND ("kinematic", the default, or "drake") with learning
disabled. What this map cannot do, no learned inhibition can. Prints the medians and one JSON
row per seed.
"""

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from srnn_drake.backends.network_setup import make_network
from srnn_drake.core.geometry import surface_distance
from srnn_drake.core.model_io import save_model
from srnn_drake.scenario import load_scenario
from srnn_drake.study.threed import run_row

VETO_NATS = 10.0


def oracle_model(name: str, inflate: float, override: str, folder: Path) -> Path:
    """The model file of the prior with every obstacle's (widened) tool space vetoed."""
    scenario = load_scenario(scenario_name=name, scenario_text=override)
    srnn, weights, _ = make_network(scenario)
    weights = np.array(weights, dtype=float)
    blocked = np.zeros(srnn.grid.size, dtype=bool)
    for obstacle in scenario.timeline().every_obstacle():
        blocked |= (surface_distance(srnn.grid.positions, obstacle)
                    <= scenario.tool_radius + inflate * srnn.grid.spacing)
    weights[:, blocked] -= VETO_NATS
    return save_model(folder / "oracle.npz", weights, scenario.network, None, srnn.grid.dims)


def main() -> None:
    name, seeds, inflate = sys.argv[1], sys.argv[2], float(sys.argv[3])
    override = sys.argv[4] if len(sys.argv) > 4 else "{}"
    backend = sys.argv[5] if len(sys.argv) > 5 else "kinematic"
    first, last = (int(v) for v in seeds.split("-"))
    model = oracle_model(name, inflate, override, Path(tempfile.mkdtemp(prefix="oracle3d_")))
    text = override.strip()[1:-1].strip()
    text = "{" + (text + ", " if text else "") + \
        f"initial_model: {model}, learner: {{enabled: false}}" + "}"
    rows = []
    for seed in range(first, last + 1):
        row, _ = run_row(name, seed, 400.0, text, backend=backend)
        rows.append(row)
        print(json.dumps({k: v for k, v in row.items() if not isinstance(v, np.ndarray)},
                         default=float), flush=True)
    collisions = np.array([r["collisions"] for r in rows])
    throughput = np.array([r["throughput_per_min"] for r in rows])
    print(f"{name} {backend} inflate {inflate:g} {override}: via points/min median "
          f"{np.median(throughput):.2f} [{np.percentile(throughput, 25):.2f}, "
          f"{np.percentile(throughput, 75):.2f}]; colliding segments median "
          f"{np.median(collisions):g} {collisions.tolist()}; collision-free last 300 s "
          f"{sum(r['free_late'] for r in rows)}/{len(rows)}; stuck "
          f"{sum(r['stuck'] for r in rows)}/{len(rows)}")


if __name__ == "__main__":
    main()
