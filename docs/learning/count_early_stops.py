"""Count the safety stops at step <= 1 (the rim trap, docs/learning.md 6.7) per kinematic run.

    PYTHONPATH=$PWD python docs/learning/count_early_stops.py \
        LAYOUT FIRST-LAST "OVERRIDE" [DURATION]

LAYOUT is a packaged scenario or heldout_0..3 (study/lifelong.py's held-out layouts);
OVERRIDE a scenario YAML mapping (a study condition, e.g.
"{planner: {start_after_stop: not_ahead}}").
"""

import sys

from srnn_drake.backends.kinematic import run_kinematic
from srnn_drake.study.lifelong import layout_scenarios


def main() -> None:
    layout, seeds, override = sys.argv[1], sys.argv[2], sys.argv[3]
    duration = float(sys.argv[4]) if len(sys.argv) > 4 else 400.0
    for seed, scenario in layout_scenarios(layout, seeds, override, duration):
        records = run_kinematic(scenario).records
        stops = [r.stop_step for r in records if r.stop_step is not None]
        reached = sum(len(r.reached_rows) for r in records)
        print(f"{layout} seed {seed}: stops {len(stops)} at_step_le_1 "
              f"{sum(s <= 1 for s in stops)} via_per_min {reached / duration * 60:.1f}")


if __name__ == "__main__":
    main()
