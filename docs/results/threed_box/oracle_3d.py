"""The 3-D planner's ceiling: the full grid given the true obstacle map, learning off.

    PYTHONPATH=$PWD python docs/results/threed_box/oracle_3d.py SCENARIO FIRST-LAST INFLATE \
        [OVERRIDE] [BACKEND]

The 3-D form of docs/learning/oracle_map.py (``srnn_drake.study.oracle``): the incoming
weights of every neuron whose centre lies within the tool radius + INFLATE grid spacings of an
obstacle's surface (inside included; spheres and boxes) are lowered by 10 nats, every other
weight is the untrained
prior, and the scenario runs on BACKEND ("kinematic", the default, or "drake") with learning
disabled. What this map cannot do, no learned inhibition can. Prints the medians and one JSON
row per seed.
"""

import sys
import tempfile
from pathlib import Path

from srnn_drake.backends.network_setup import make_network
from srnn_drake.scenario import load_scenario
from srnn_drake.study.oracle import learning_off_rows, obstacle_map, summary_line, vetoed_model


def oracle_model(name: str, inflate: float, override: str, folder: Path) -> Path:
    """The model file of the prior with every obstacle's (widened) tool space vetoed."""
    scenario = load_scenario(scenario_name=name, scenario_text=override)
    srnn, weights, _ = make_network(scenario)
    return vetoed_model(folder / "oracle.npz", scenario, srnn, weights,
                        obstacle_map(scenario, srnn, inflate))


def main() -> None:
    name, seeds, inflate = sys.argv[1], sys.argv[2], float(sys.argv[3])
    override = sys.argv[4] if len(sys.argv) > 4 else "{}"
    backend = sys.argv[5] if len(sys.argv) > 5 else "kinematic"
    first, last = (int(v) for v in seeds.split("-"))
    model = oracle_model(name, inflate, override, Path(tempfile.mkdtemp(prefix="oracle3d_")))
    rows = learning_off_rows(name, range(first, last + 1), model, override, backend)
    print(summary_line(f"{name} {backend} inflate {inflate:g} {override}", rows))


if __name__ == "__main__":
    main()
