"""The full grid against the factorized code on 3-D layouts of our own (not packaged),
today's defaults otherwise: e1_3d's via points, the obstacles of
docs/results/threed_box/own_layouts.py, and a third layout (a box and a sphere on two edges).

    PYTHONPATH=$PWD python docs/results/threed_factorized/own_layouts_codes.py FIRST LAST OUT_DIR

writes OUT_DIR/own_layouts_codes_table.md and OUT_DIR/own_layouts_codes_rows.json.
"""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "threed_box"))

from own_layouts import LAYOUTS  # noqa: E402

from srnn_drake.study.threed import run_row, srnn_text, table  # noqa: E402

LAYOUTS = dict(LAYOUTS, box_and_sphere=(
    "obstacles: [{center: [0.0, -0.6, -0.1], size: [0.25, 0.25, 0.4]}, "
    "{center: [-0.6, 0.2, -0.2], radius: 0.17}]"))


def main() -> None:
    seeds = range(int(sys.argv[1]), int(sys.argv[2]) + 1)
    out = Path(sys.argv[3])
    out.mkdir(parents=True, exist_ok=True)
    rows, astars = [], {}
    for layout, obstacles in LAYOUTS.items():
        astar, _ = run_row("e1_3d", 0, 400.0, "{method: astar, " + obstacles + "}")
        for coding in ("full", "plane_depth"):
            key = f"{layout}/{coding}"
            astars[key] = astar
            for seed in seeds:
                text = srnn_text(coding)[:-1] + ", " + obstacles + "}"
                row, _ = run_row("e1_3d", seed, 400.0, text)
                row["scenario"] = key
                rows.append(row)
                print(json.dumps(row, default=float), flush=True)
    text = table(rows, astars)
    (out / "own_layouts_codes_table.md").write_text(text + "\n")
    (out / "own_layouts_codes_rows.json").write_text(
        json.dumps({"rows": rows, "astar": astars}, indent=1, default=float))
    print(text)


if __name__ == "__main__":
    main()
