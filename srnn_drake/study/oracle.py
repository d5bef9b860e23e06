"""Ceilings: the network given a true map instead of a learned one (docs/threed.md, docs/faults.md).

A map is a set of vetoed neurons: their incoming weights are lowered by ``VETO_NATS``
below the untrained prior (exp(-10) = 5e-5), and the scenario runs with learning off.
What such a map cannot do, no learned inhibition can.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from srnn_drake.core.geometry import surface_distance
from srnn_drake.core.model_io import save_model
from srnn_drake.study.tables import median_iqr
from srnn_drake.study.threed import run_row

VETO_NATS = 10.0


def obstacle_map(scenario, srnn, inflate: float) -> np.ndarray:
    """(K,) bool: the neurons within the tool radius + ``inflate`` grid spacings of any
    obstacle of the scenario's timeline (inside included; circles, spheres and boxes)."""
    blocked = np.zeros(srnn.grid.size, dtype=bool)
    for obstacle in scenario.timeline().every_obstacle():
        blocked |= (surface_distance(srnn.grid.positions, obstacle)
                    <= scenario.tool_radius + inflate * srnn.grid.spacing)
    return blocked


def vetoed_model(path: Path, scenario, srnn, weights, blocked: np.ndarray) -> Path:
    """Writes the model file of ``weights`` with the ``blocked`` neurons vetoed."""
    weights = np.array(weights, dtype=float)
    weights[:, blocked] -= VETO_NATS
    return save_model(path, weights, scenario.network, None, srnn.grid.dims)


def learning_off_rows(name: str, seeds: Sequence[int], model: Path, override: str = "{}",
                      backend: str = "kinematic") -> list[dict]:
    """``study.threed.run_row`` of each seed (400 s) from ``model`` with learning off,
    ``override`` (a YAML mapping) applied too; each row printed as a JSON line."""
    inner = override.strip()[1:-1].strip()
    text = "{" + (inner + ", " if inner else "") + \
        f"initial_model: {model}, learner: {{enabled: false}}" + "}"
    rows = []
    for seed in seeds:
        row, _ = run_row(name, seed, 400.0, text, backend=backend)
        rows.append({k: v for k, v in row.items() if not isinstance(v, np.ndarray)})
        print(json.dumps(rows[-1], default=float), flush=True)
    return rows


def summary_line(label: str, rows: list[dict]) -> str:
    """Throughput and colliding segments (medians [IQR], per seed), runs collision-free
    late and stuck."""
    collisions = [r["collisions"] for r in rows]
    return (f"{label}: via points/min median "
            f"{median_iqr([r['throughput_per_min'] for r in rows], 2)}; colliding segments "
            f"median {median_iqr(collisions, 1)} {collisions}; collision-free last 300 s "
            f"{sum(r['free_late'] for r in rows)}/{len(rows)}; stuck "
            f"{sum(r['stuck'] for r in rows)}/{len(rows)}")
