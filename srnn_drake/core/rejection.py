"""Rejecting samples of another mode and averaging the rest into the mental plan.

Samples may encode different solutions (left or right around an obstacle);
averaging across them would drive into it. The paper's heuristic, cheaper
than clustering: each sample's direction is its decoded end minus start; the
reference is the sample with the smallest mean angle to its closest fraction
(a third) of the others; only samples within a maximum angle (90 degrees) of
the reference are averaged, step by step.
"""

from __future__ import annotations

import numpy as np


def pairwise_angles(directions: np.ndarray) -> np.ndarray:
    """Angles (S, S) in radians between direction vectors (S, 2).

    A zero vector has no direction; its angle to anything is taken as 90
    degrees, so it neither attracts the reference nor is rejected by it.
    """
    norms = np.linalg.norm(directions, axis=1)
    units = np.divide(directions, norms[:, None], out=np.zeros_like(directions),
                      where=norms[:, None] > 1e-12)
    return np.arccos(np.clip(units @ units.T, -1.0, 1.0))


def select_samples(decoded: np.ndarray, max_angle_deg: float = 90.0,
                   fraction: float = 1.0 / 3.0) -> tuple[int, np.ndarray]:
    """Reference sample index and the mask of samples to average.

    Args:
        decoded: (S, T + 1, 2) decoded sample trajectories.
        max_angle_deg: samples within this angle of the reference are kept.
        fraction: the reference minimizes the mean angle to its closest
            ``ceil(fraction * (S - 1))`` other samples.
    """
    num = decoded.shape[0]
    if num == 1:
        return 0, np.ones(1, dtype=bool)
    angles = pairwise_angles(decoded[:, -1] - decoded[:, 0])
    np.fill_diagonal(angles, np.inf)
    closest = max(1, int(np.ceil(fraction * (num - 1))))
    nearest = np.partition(angles, closest - 1, axis=1)[:, :closest]
    reference = int(np.argmin(nearest.mean(axis=1)))
    keep = angles[reference] <= np.deg2rad(max_angle_deg) + 1e-12
    keep[reference] = True
    return reference, keep


def average_plan(decoded: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Step-wise mean (T + 1, 2) of the kept samples."""
    return decoded[keep].mean(axis=0)
