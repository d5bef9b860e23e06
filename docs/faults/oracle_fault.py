"""The fault's ceiling: the network given the true map of a joint fault, learning off.

    PYTHONPATH=$PWD python docs/faults/oracle_fault.py SCENARIO FIRST-LAST INFLATE [OUT.json]

SCENARIO is a fault scenario whose fault is present from the start (e4_limit_from_start).
The map vetoes (incoming weights lowered by 10 nats) every neuron that lies within INFLATE
grid spacings of a point the unmodified station cannot track with the fault (the ground truth
of docs/faults.md, ``fault_map``'s ``tracked`` on its 31 x 31 grid; the neuron's own point
included) or within the tool radius + INFLATE spacings of an obstacle (the 2-D ceiling's rule,
docs/learning/oracle_map.py); the scenario then runs on the Drake station with learning
disabled. What this map cannot do, no learned inhibition can: it prints, per seed and as
medians, the issue's recovery measures counted from the fault (t = 0 here).
"""

import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from srnn_drake.backends.drake import run_drake
from srnn_drake.backends.network_setup import make_network
from srnn_drake.scenario import load_scenario
from srnn_drake.study.e4 import MAP_POINTS
from srnn_drake.study.oracle import obstacle_map, vetoed_model
from srnn_drake.station.reachability import fault_map

KEYS = ("dissonant_segments_after_fault", "fault_recovery_s", "tracking_stops", "collisions",
        "throughput_per_min", "max_penetration_mm")


def fault_model(name: str, inflate: float, folder: Path) -> tuple[Path, dict]:
    """The prior with the fault's untracked region and the obstacles vetoed; the counts."""
    scenario = load_scenario(scenario_name=name)
    timeline = scenario.timeline()
    fault = next(iter(timeline.faults_at(timeline.first_fault_time()).values()))
    truth = fault_map(scenario.station_config(), fault, n=MAP_POINTS)
    srnn, weights, _ = make_network(scenario)
    positions, spacing = srnn.grid.positions, srnn.grid.spacing
    axis = truth.axis
    points = np.stack(np.meshgrid(axis, axis), axis=-1).reshape(-1, 2)  # (iy, ix) -> [x, y]
    untracked = points[~truth.tracked.reshape(-1)]
    gap = np.linalg.norm(positions[:, None, :] - untracked[None, :, :], axis=2).min(axis=1)
    fault_veto = (gap <= inflate * spacing) | ~truth.tracked_at(positions)
    obstacle_veto = obstacle_map(scenario, srnn, inflate)
    counts = {"neurons": int(srnn.grid.size), "fault_vetoed": int(fault_veto.sum()),
              "obstacle_vetoed": int(obstacle_veto.sum()),
              "vetoed": int((fault_veto | obstacle_veto).sum())}
    return vetoed_model(folder / "fault_oracle.npz", scenario, srnn, weights,
                        fault_veto | obstacle_veto), counts


def main() -> None:
    name, seeds, inflate = sys.argv[1], sys.argv[2], float(sys.argv[3])
    out = Path(sys.argv[4]) if len(sys.argv) > 4 else None
    first, last = (int(v) for v in seeds.split("-"))
    model, counts = fault_model(name, inflate, Path(tempfile.mkdtemp(prefix="fault_oracle_")))
    print(json.dumps({"scenario": name, "inflate": inflate, **counts}), flush=True)
    rows = []
    for seed in range(first, last + 1):
        scenario = load_scenario(scenario_name=name)
        scenario.random_seed, scenario.initial_model = seed, str(model)
        scenario.learner.enabled = False
        summary = run_drake(scenario).summary
        rows.append({"seed": seed, **{key: summary.get(key) for key in KEYS}})
        print(json.dumps(rows[-1], default=float), flush=True)
    if out is not None:
        out.write_text(json.dumps({"map": counts, "rows": rows}, default=float, indent=1))
    for key in KEYS:
        values = np.array([np.nan if r[key] is None else r[key] for r in rows], dtype=float)
        print(f"{key}: median {np.nanmedian(values):.2f} "
              f"[{np.nanpercentile(values, 25):.2f}, {np.nanpercentile(values, 75):.2f}]")


if __name__ == "__main__":
    main()
