"""Decoding spikes into positions with a causal Gaussian window in time, and the samples of
a segment into its mental plan (end-direction rejection, then the average)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srnn_drake.core.params import PlannerParams
from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.rejection import average_plan, same_side, select_samples


@dataclass
class SegmentSamples:
    """Samples of one segment.

    Attributes:
        decoded: (S, T + 1, 2) decoded positions; row 0 is the start.
        spikes: (S, T + 1) index of the spiking neuron per step (WTA), or
            None under Bernoulli spiking. Column 0 is the start neuron.
    """

    decoded: np.ndarray
    spikes: np.ndarray | None


def causal_kernel(width_steps: float) -> np.ndarray:
    """Weights g[0..H] of the window: g[tau] = exp(-tau^2 / (2 width^2)), H = ceil(3 width)."""
    taus = np.arange(int(np.ceil(3.0 * width_steps)) + 1)
    return np.exp(-taus ** 2 / (2.0 * width_steps ** 2))


def decode(position_sums: np.ndarray, counts: np.ndarray, width_steps: float) -> np.ndarray:
    """Decode filtered spike activity into positions.

    x_t = sum_k vbar_tk p_k / sum_k vbar_tk, where vbar is the spike train
    filtered by the causal window. The inputs carry the per-step sums over
    spiking neurons so that one code path serves WTA and Bernoulli spiking.

    Args:
        position_sums: (S, L, 2) sum of preferred positions of the neurons
            that spiked at each step (history steps first).
        counts: (S, L) number of spikes at each step.
        width_steps: std of the window in steps.

    Returns:
        (S, L, 2) decoded positions. A step with no spikes in its window keeps
        the previous decoded position.
    """
    g = causal_kernel(width_steps)
    num = np.zeros_like(position_sums)
    den = np.zeros_like(counts, dtype=float)
    length = counts.shape[1]
    for tau, weight in enumerate(g[:length]):
        num[:, tau:] += weight * position_sums[:, :length - tau]
        den[:, tau:] += weight * counts[:, :length - tau]
    out = np.empty_like(num)
    empty = den <= 0.0
    safe = np.where(empty, 1.0, den)
    out[:] = num / safe[..., None]
    if empty.any():
        for t in range(length):
            if t > 0:
                out[empty[:, t], t] = out[empty[:, t], t - 1]
            else:
                out[empty[:, 0], 0] = 0.0
    return out


def decode_wta(start: np.ndarray, positions: np.ndarray, width: float) -> np.ndarray:
    """``decode`` of one spike per step, bit for bit: (S, T + 1, 2), row 0 the start.

    With every count 1 the window's normalizer is the kernel's sum, so only
    the T + 1 output steps are filtered (same products, same order of sums).
    """
    g = causal_kernel(width)
    history = len(g) - 1
    samples, steps = positions.shape[:2]
    xy = np.empty((samples, history + 1 + steps, positions.shape[-1]))
    xy[:, :history + 1] = start
    xy[:, history + 1:] = positions
    out = g[0] * xy[:, history:]
    norm = g[0]
    for tau in range(1, history + 1):
        out += g[tau] * xy[:, history - tau:xy.shape[1] - tau]
        norm += g[tau]
    out /= norm
    out[:, 0] = start
    return out


def plan_from_samples(samples: SegmentSamples, planner: PlannerParams,
                      start_time: float = 0.0, blobs: list[np.ndarray] | None = None,
                      reach: float = 0.0) -> tuple[MentalPlan, np.ndarray]:
    """The mental plan from the samples (``planner.route``); returns it and the kept mask.

    "average": reject the other modes by end direction and average the rest;
    "side": first keep the largest group that passes every strongly inhibited
    region in ``blobs`` (neuron positions) within ``reach`` on the same side
    (``rejection.same_side``), then reject and average within it; "sample":
    the reference sample of the rejection alone.
    """
    decoded = samples.decoded
    group = np.ones(decoded.shape[0], dtype=bool)
    if planner.route == "side" and blobs:
        group = same_side(decoded, blobs, reach)
    index = np.flatnonzero(group)
    reference, kept = select_samples(decoded[index], planner.rejection_angle_deg,
                                     planner.rejection_fraction)
    keep = np.zeros(decoded.shape[0], dtype=bool)
    if planner.route == "sample":
        keep[index[reference]] = True
    else:
        keep[index[kept]] = True
    positions = average_plan(decoded, keep)
    positions[0] = decoded[0, 0]  # every sample starts there; avoid rounding
    plan = MentalPlan(positions=positions,
                      start_time=start_time, step_duration=planner.step_duration)
    return plan, keep
