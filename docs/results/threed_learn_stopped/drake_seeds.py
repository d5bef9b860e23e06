"""A scenario on Drake (e1_3d unless SCENARIO is given, e.g. e1) with either learning order
(docs/threed.md, "Learning a stop before the next plan").

    PYTHONPATH=$PWD python docs/results/threed_learn_stopped/drake_seeds.py ORDER FIRST-LAST \
        OUT.json [SCENARIO]

ORDER is ``learner.learn_stopped`` (at_end or before_plan); prints the medians.
"""

import json
import sys
from pathlib import Path

import numpy as np

from srnn_drake.study.threed import run_row


def main() -> None:
    order, seeds, out = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    name = sys.argv[4] if len(sys.argv) > 4 else "e1_3d"
    first, last = (int(v) for v in seeds.split("-"))
    rows = [run_row(name, seed, 400.0, f"{{learner: {{learn_stopped: {order}}}}}", None,
                    "drake")[0] for seed in range(first, last + 1)]
    out.write_text(json.dumps(rows, default=float) + "\n")
    collisions = [r["collisions"] for r in rows]
    print(f"{name}, {order}, seeds {seeds}: colliding segments {np.median(collisions):.1f} "
          f"[{np.percentile(collisions, 25):.1f}, {np.percentile(collisions, 75):.1f}], "
          f"collision-free late {sum(r['free_late'] for r in rows)}/{len(rows)}, stuck "
          f"{sum(r['stuck'] for r in rows)}, throughput "
          f"{np.median([r['throughput_per_min'] for r in rows]):.2f} / min")


if __name__ == "__main__":
    main()
