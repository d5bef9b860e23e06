"""3-D layouts of our own (not packaged): e1_3d's via points, other obstacles, written as
scenario overrides; planner.stop_normal "step" (the rule before) against "learned".

    PYTHONPATH=$PWD python docs/results/threed_box/own_layouts.py FIRST_SEED LAST_SEED OUT_DIR

writes OUT_DIR/table.md and OUT_DIR/rows.json (docs/threed.md, Results).
"""

import json
import sys
from pathlib import Path

from srnn_drake.study.threed import run_row, table

LAYOUTS = {
    "two_spheres": "obstacles: [{center: [0.1, 0.6, 0.05], radius: 0.18}, "
                   "{center: [-0.15, -0.6, -0.07], radius: 0.15}]",
    "box_left": "obstacles: [{center: [-0.6, 0.05, -0.3], size: [0.3, 0.3, 0.3]}]",
}


def main() -> None:
    seeds = range(int(sys.argv[1]), int(sys.argv[2]) + 1)
    out = Path(sys.argv[3])
    out.mkdir(parents=True, exist_ok=True)
    scenarios = Path("diagrams/online_adaptation.yaml")
    rows, astars = [], {}
    for layout, obstacles in LAYOUTS.items():
        astar, _ = run_row("e1_3d", 0, 400.0, "{method: astar, " + obstacles + "}", scenarios)
        for mode in ("step", "learned"):
            key = f"{layout}/{mode}"
            astars[key] = astar
            for seed in seeds:
                row, _ = run_row("e1_3d", seed, 400.0,
                                 "{planner: {stop_normal: %s}, %s}" % (mode, obstacles), scenarios)
                row["scenario"] = key
                rows.append(row)
                print(json.dumps(row), flush=True)
    text = table(rows, astars)
    (out / "table.md").write_text(text + "\n")
    (out / "rows.json").write_text(json.dumps({"rows": rows, "astar": astars}, indent=1))
    print(text)


if __name__ == "__main__":
    main()
