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
    """Angles (S, S) in radians between direction vectors (S, D).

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
        decoded: (S, T + 1, D) decoded sample trajectories.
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
    """Step-wise mean (T + 1, D) of the kept samples."""
    return decoded[keep].mean(axis=0)


def regions(mask: np.ndarray, shape: int | tuple[int, ...]) -> list[np.ndarray]:
    """The connected regions of ``mask`` (K,) on a grid, as index arrays.

    ``shape``: the grid's side n (an n x n grid) or its array shape, (n, n)
    or (layers, n, n); neighbours are the 8 (2-D) or 26 (3-D) surrounding cells.
    """
    shape = (shape, shape) if isinstance(shape, (int, np.integer)) else tuple(shape)
    size = int(np.prod(shape))
    grid = mask.reshape(shape)
    label = np.where(grid, np.arange(size).reshape(shape), size)
    offsets = list(np.ndindex(*(3,) * len(shape)))
    while True:  # every cell takes the smallest label among its masked neighbours
        padded = np.pad(label, 1, constant_values=size)
        lowest = label.copy()
        for offset in offsets:
            window = tuple(slice(o, o + n) for o, n in zip(offset, shape))
            lowest = np.minimum(lowest, padded[window])
        lowest = np.where(grid, lowest, size)
        if np.array_equal(lowest, label):
            break
        label = lowest
    flat = label.ravel()
    return [np.flatnonzero(flat == value) for value in np.unique(flat[mask])]


def swept_angles(decoded: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Signed angle (S,) each sample's path sweeps around ``centre`` (counter-clockwise > 0)."""
    rel = decoded - np.asarray(centre, dtype=float)
    angle = np.arctan2(rel[..., 1], rel[..., 0])
    step = np.diff(angle, axis=1)
    return ((step + np.pi) % (2.0 * np.pi) - np.pi).sum(axis=1)


def pass_directions(decoded: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Unit direction (S, D) in which each sample passes ``centre``: the offset of its
    closest point from the centre, across the sample's own travel direction (start
    to end); zero where it has no such offset."""
    travel = decoded[:, -1] - decoded[:, 0]
    norms = np.linalg.norm(travel, axis=1, keepdims=True)
    travel = np.divide(travel, norms, out=np.zeros_like(travel), where=norms > 1e-12)
    rel = decoded - np.asarray(centre, dtype=float)
    closest = rel[np.arange(len(rel)), np.argmin(np.linalg.norm(rel, axis=2), axis=1)]
    across = closest - (closest * travel).sum(axis=1, keepdims=True) * travel
    lengths = np.linalg.norm(across, axis=1, keepdims=True)
    return np.divide(across, lengths, out=np.zeros_like(across), where=lengths > 1e-12)


def same_side(decoded: np.ndarray, blobs: list[np.ndarray], reach: float) -> np.ndarray:
    """Mask of the largest group of samples that pass every nearby region on one side.

    ``blobs``: (B_i, D) neuron positions of each strongly inhibited region. A
    region is nearby when some sample comes within ``reach`` of one of its
    neurons. In 2-D a sample's side of it is the sign of the angle its path
    sweeps around the region's centre (left and right of it sweep opposite
    ways); samples with the same signs form a group; ties go to the first
    group seen. In 3-D a side is a direction around the region
    (``pass_directions``): the group is the samples that pass every nearby
    region within 90 degrees of one reference sample, the one whose
    directions agree most with all others (largest summed cosine; the first
    on ties), so opposite passes, whose average would cut through, split.
    """
    signs = []
    points = decoded.reshape(-1, decoded.shape[-1])
    nearby = [blob for blob in blobs
              if np.linalg.norm(points[:, None, :] - blob[None, :, :], axis=-1).min() <= reach]
    if not nearby:
        return np.ones(decoded.shape[0], dtype=bool)
    if decoded.shape[-1] != 2:
        agreement = np.zeros((decoded.shape[0],) * 2)
        together = np.ones((decoded.shape[0],) * 2, dtype=bool)
        for blob in nearby:
            way = pass_directions(decoded, blob.mean(axis=0))
            cosine = way @ way.T
            agreement += cosine
            together &= cosine >= -1e-12
        return together[int(np.argmax(agreement.sum(axis=1)))]
    for blob in nearby:
        signs.append(np.sign(swept_angles(decoded, blob.mean(axis=0))))
    keys = np.stack(signs, axis=1)
    unique, inverse, counts = np.unique(keys, axis=0, return_inverse=True,
                                        return_counts=True)
    return inverse.ravel() == int(np.argmax(counts))
