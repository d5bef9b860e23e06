"""Decoding spikes into positions with a causal Gaussian window in time."""

from __future__ import annotations

import numpy as np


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
