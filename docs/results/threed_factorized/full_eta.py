"""Runs of packaged scenarios with a scenario override (e.g. a larger learning rate), 400 s.

    PYTHONPATH=$PWD python docs/results/threed_factorized/full_eta.py LABEL OVERRIDE FIRST-LAST \
        SCENARIO[,SCENARIO] OUT_DIR [BACKEND]

e.g. ``full_eta.py eta280 "{learner: {eta: 280.0}}" 0-19 e1_3d docs/results/threed_factorized``
writes OUT_DIR/full_LABEL_rows.json (study.threed's rows) and prints each scenario's medians
(docs/threed.md: "Factorized against full", is the factorized code's gain its stronger
learning?, and "Learning a stop before the next plan"). BACKEND: kinematic (default) or drake.
"""

import json
import sys
from pathlib import Path

import numpy as np

from srnn_drake.study.threed import run_row


def main() -> None:
    label, text, seeds, names, out = sys.argv[1:6]
    backend = sys.argv[6] if len(sys.argv) > 6 else "kinematic"
    first, last = (int(v) for v in seeds.split("-"))
    rows = [run_row(name, seed, 400.0, text, None, backend)[0]
            for name in names.split(",") for seed in range(first, last + 1)]
    Path(out, f"full_{label}_rows.json").write_text(json.dumps(rows, default=float) + "\n")
    for name in names.split(","):
        mine = [r for r in rows if r["scenario"] == name]
        collisions = np.array([r["collisions"] for r in mine])
        print(f"{label} {name}: colliding segments {np.median(collisions):.1f} "
              f"[{np.percentile(collisions, 25):.1f}, {np.percentile(collisions, 75):.1f}], "
              f"first → last {np.median([r['first_to_last_s'] for r in mine]):.1f} s, "
              f"collision-free late {sum(r['free_late'] for r in mine)}/{len(mine)}, "
              f"stuck {sum(r['stuck'] for r in mine)}, throughput "
              f"{np.median([r['throughput_per_min'] for r in mine]):.2f} / min, inhibited / "
              f"obstacle volume {np.median([r['inhibited_over_obstacle'] for r in mine]):.2f}")


if __name__ == "__main__":
    main()
