"""The e4 measurements of complete run folders that have none:
python docs/faults/remeasure.py RUNS CONDITION [CONDITION ...] [--check]

``srnn-drake experiment e4`` writes each run's ``<condition>-seed<N>.e4.json`` only when
every run of the command has finished; a command stopped earlier leaves complete run
folders without them, and its resume then refuses them.  This computes them from the folder
(``summary.json``, ``log.npz``, ``scenario.yaml``) with ``study/e4.measure_e4`` itself; the
one thing the folder does not keep, the rows at which a via point was reached, is recomputed
with the task's rule (the tool within ``via_tolerance`` of the active via point at a plan
step, the next via point of the phase's loop active after it).  ``--check`` compares the
recomputed reaches with the ``.e4.json`` files that exist instead of writing any.
"""

import json
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from srnn_drake.core.files import atomic_write_text
from srnn_drake.core.grid import StateGrid
from srnn_drake.scenario import load_scenario
from srnn_drake.study.e4 import measure_e4
from srnn_drake.study.engine import is_complete


def records(scenario, data) -> list:
    """The segment records measure_e4 reads, with the reached rows recomputed (the
    active via point carried from segment to segment, the first of a new loop at a phase
    that brings one)."""
    timeline = scenario.timeline()
    out, active, phase_before = [], int(data["active_via"][0]), None
    for i, start in enumerate(data["start_time"]):
        phase = [p for p in timeline.phases if p.start <= start + 1e-9][-1]
        if phase_before is not None and phase.via_offset != phase_before.via_offset:
            active = 0
        phase_before = phase
        loop = np.asarray(phase.via_points, float)
        rows = []
        for row in range(1, data["executed"].shape[1]):
            if np.linalg.norm(data["executed"][i, row] - loop[active]) < scenario.via_tolerance:
                rows.append(row)
                active = (active + 1) % len(loop)
        out.append(SimpleNamespace(start_time=float(start), reached_rows=rows,
                                   active_via=int(data["active_via"][i]),
                                   executed=data["executed"][i], alpha=data["alpha"][i]))
    return out


def result_of(folder: Path) -> SimpleNamespace:
    scenario = load_scenario(filename=str(folder / "scenario.yaml"))
    data = np.load(folder / "log.npz")
    logs = {"phase_weight_change": data["phase_weight_change"]} \
        if "phase_weight_change" in data else {}
    return SimpleNamespace(
        scenario=scenario, summary=json.loads((folder / "summary.json").read_text()),
        records=records(scenario, data), extra_logs=logs,
        incoming_change=data["weight_change_incoming_mean"]
        if "weight_change_incoming_mean" in data else None,
        srnn=SimpleNamespace(grid=StateGrid(scenario.network.grid_size)))


args = [a for a in sys.argv[1:] if a != "--check"]
check = "--check" in sys.argv
folder = Path(args[0])
for condition in args[1:]:
    for seed in range(100):
        run = folder / f"{condition}-seed{seed}"
        measured = Path(str(run) + ".e4.json")
        if not is_complete(run):
            continue
        if check and measured.exists():
            old = json.loads(measured.read_text())
            new = measure_e4(None, result_of(run))
            times = [r[0] for r in old["reached"]], [r[0] for r in new["reached"]]
            same = len(times[0]) == len(times[1]) and np.allclose(*times)
            print(f"{run.name}: {len(old['reached'])} reaches logged, {len(new['reached'])} "
                  f"recomputed, same times: {same}; repair_reach_s {old['repair_reach_s']} / "
                  f"{new['repair_reach_s']}")
        elif not check and not measured.exists():
            atomic_write_text(measured, json.dumps(measure_e4(None, result_of(run))))
            print(f"{run.name}: measured from the folder")
