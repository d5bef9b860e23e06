"""Encoding trajectories into spike trains (the learner's data and the network's samples).

Each neuron's rate at a step is its Gaussian responsibility for the position
at that step. "categorical" draws exactly one spike per step (the WTA
counterpart); "poisson" lets each neuron spike independently with that rate.
Spike trains are returned sparse, as (replay, step, neuron) index triples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.grid import StateGrid


@dataclass
class SpikeTrains:
    """Sparse spike trains of R encodings of one trajectory of L steps."""

    replay: np.ndarray
    step: np.ndarray
    neuron: np.ndarray
    replays: int
    steps: int


def encode(trajectory: np.ndarray, grid: StateGrid, width: float, replays: int,
           rng: np.random.Generator, mode: str = "categorical",
           truncation: float = 3.0) -> SpikeTrains:
    """Draw ``replays`` independent spike encodings of ``trajectory`` (L, 2).

    Args:
        width: responsibility std in normalized units.
        mode: "categorical" (one spike per step) or "poisson".
        truncation: responsibilities beyond ``truncation * width`` are zero.
    """
    trajectory = np.asarray(trajectory, dtype=float)
    steps = trajectory.shape[0]
    r = grid.responsibilities(trajectory, width, truncation)
    if mode == "categorical":
        cdf = np.cumsum(r, axis=1)
        cdf[:, -1] = 1.0
        u = rng.random((replays, steps))
        neuron = np.empty((replays, steps), dtype=np.intp)
        for t in range(steps):
            neuron[:, t] = np.searchsorted(cdf[t], u[:, t], side="right")
        replay_idx, step_idx = np.indices((replays, steps))
        return SpikeTrains(replay_idx.ravel(), step_idx.ravel(), neuron.ravel(),
                           replays, steps)
    if mode == "poisson":
        active_step, active_neuron = np.nonzero(r > 0.0)
        rate = np.minimum(1.0, r[active_step, active_neuron])
        fired = rng.random((replays, active_step.size)) < rate
        replay_idx, which = np.nonzero(fired)
        return SpikeTrains(replay_idx, active_step[which], active_neuron[which],
                           replays, steps)
    raise ConfigError(f"encoding mode must be 'categorical' or 'poisson', got {mode!r}")


def transition_pairs(trains: SpikeTrains) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All spike pairs (pre at step t-1, post at step t) within each replay.

    Returns:
        (pre, post, t) index arrays, one entry per pair, t in 1..L-1.
    """
    order = np.lexsort((trains.neuron, trains.step, trains.replay))
    rep, stp, neu = trains.replay[order], trains.step[order], trains.neuron[order]
    key = rep * trains.steps + stp
    bins = trains.replays * trains.steps
    counts = np.bincount(key, minlength=bins)
    offsets = np.cumsum(counts) - counts
    # Each spike at (r, t-1) pairs with every spike at (r, t).
    has_next = stp < trains.steps - 1
    src = np.nonzero(has_next)[0]
    next_key = key[src] + 1
    reps = counts[next_key]
    pre = np.repeat(neu[src], reps)
    starts = np.repeat(offsets[next_key], reps)
    within = np.arange(reps.sum()) - np.repeat(np.cumsum(reps) - reps, reps)
    post = neu[starts + within]
    t = np.repeat(stp[src] + 1, reps)
    return pre, post, t
