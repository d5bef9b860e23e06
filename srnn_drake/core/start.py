"""Where a segment's chains start: the first spike of each sample, near the tool, and
not ahead of a stopped step."""

from __future__ import annotations

import numpy as np

from srnn_drake.core.grid import StateGrid
from srnn_drake.core.params import NetworkParams, PlannerParams


def not_ahead(grid: StateGrid, position: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """(K,) bool: the neurons not ahead of ``position`` along ``direction``.

    A neuron p is ahead when (p - position) . direction > 0: the side the
    stopped step was heading into. With a zero direction no neuron is ahead.
    ``direction`` (m, D), several directions: not ahead along any of them.
    """
    direction = np.asarray(direction, dtype=float)
    offsets = grid.positions - np.asarray(position, dtype=float).reshape(grid.dim)
    if direction.ndim == 2:
        return np.all(offsets @ direction.T <= 0.0, axis=1)
    return offsets @ direction.reshape(grid.dim) <= 0.0


def _nearest_eligible(grid: StateGrid, position: np.ndarray, eligible: np.ndarray) -> int:
    """The ``eligible`` (K,) bool neuron nearest to ``position``."""
    candidates = np.nonzero(eligible)[0]
    distance = np.linalg.norm(grid.positions[candidates] - position, axis=1)
    return int(candidates[np.argmin(distance)])


def start_neurons(grid: StateGrid, start: np.ndarray, network: NetworkParams,
                  planner: PlannerParams, rng: np.random.Generator,
                  stopped: np.ndarray | None = None) -> np.ndarray:
    """The first spike of each of the S chains, (S,).

    ``planner.start``: the neuron nearest to ``start`` ("nearest"), one
    drawn per sample from the position's responsibilities ("responsibility"),
    or one of the four neurons around it drawn with its bilinear weight
    ("bilinear": the mean start spike is the position itself, where the
    nearest neuron is off by up to half a spacing).
    With ``planner.start_after_stop: not_ahead`` and a stopped step's
    direction ``stopped``, only neurons not ahead of the tool along that
    direction are eligible (the nearest of them, or the responsibilities
    renormalized over them): the chain does not start on the side the tool
    was just stopped from entering. ``same`` (the default) ignores ``stopped``.
    ``stopped`` (m, D), several directions, the stopped step's first
    (``planner.stop_normal``): not ahead along any of them, or, when no neuron
    is, along the first alone.
    """
    samples = int(planner.samples)
    eligible = None
    if planner.start_after_stop == "not_ahead" and stopped is not None:
        eligible = not_ahead(grid, start, stopped)
        if not eligible.any() and np.ndim(stopped) == 2:  # behind the stopped step alone
            eligible = not_ahead(grid, start, stopped[0])
        if not eligible.any():
            eligible = None
    if planner.start == "nearest":
        if eligible is None:
            return np.full(samples, grid.nearest(start))
        return np.full(samples, _nearest_eligible(grid, start, eligible))
    if planner.start == "bilinear":
        r = grid.bilinear(start)
        if eligible is not None and r[eligible].sum() <= 0.0:  # the cell is all ahead
            return np.full(samples, _nearest_eligible(grid, start, eligible))
    else:
        r = grid.responsibilities(start[None], network.recurrent_width * grid.spacing)[0]
    if eligible is not None and r[eligible].sum() > 0.0:
        r = np.where(eligible, r, 0.0)
        r = r / r.sum()
    return rng.choice(grid.size, size=samples, p=r)
