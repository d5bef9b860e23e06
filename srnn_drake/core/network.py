"""Sampling motion segments from the stochastic recurrent spiking network.

u_t = w^T v_{t-1} + theta^T y_t. Under winner-take-all spiking exactly one
state neuron spikes per step, drawn from softmax(u_t); under Bernoulli
spiking each neuron spikes with sigmoid(u_t). Everything is vectorized over
the S samples; randomness comes only from the given Generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srnn_drake.core.decoding import causal_kernel, decode
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.params import NetworkParams, PlannerParams
from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.rejection import average_plan, select_samples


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


def _gumbel_argmax(u: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One categorical draw per row from softmax(u) (Gumbel-max trick)."""
    return np.argmax(u - np.log(-np.log(rng.random(u.shape))), axis=1)


def _context_drive(theta: np.ndarray, rate: float, samples: int,
                   rng: np.random.Generator) -> np.ndarray:
    """theta^T y_t for independent context spikes y ~ Bernoulli(rate), (S, K)."""
    y = rng.random((samples, theta.shape[0])) < rate
    return y.astype(float) @ theta


def sample_segment(weights: np.ndarray, grid: StateGrid, theta: np.ndarray,
                   start: np.ndarray, network: NetworkParams, planner: PlannerParams,
                   rng: np.random.Generator) -> SegmentSamples:
    """Forward-sample S segments of T steps from ``start`` under context ``theta``.

    Args:
        weights: (K, K) recurrent weights w[pre, post].
        grid: the state-neuron grid.
        theta: (N, K) weights of the active via point's context neurons.
        start: actual tool position (2,); the decoder history starts there too.
    """
    start = np.asarray(start, dtype=float).reshape(2)
    samples, steps = int(planner.samples), int(planner.steps)
    history = len(causal_kernel(network.decode_width)) - 1
    if planner.start == "nearest":
        first = np.full(samples, grid.nearest(start))
    else:
        r = grid.responsibilities(start[None], network.recurrent_width * grid.spacing)[0]
        first = rng.choice(grid.size, size=samples, p=r)

    length = history + 1 + steps
    sums = np.zeros((samples, length, 2))
    counts = np.zeros((samples, length))
    sums[:, :history + 1] = start
    counts[:, :history + 1] = 1.0

    if network.spiking == "wta":
        spikes = np.empty((samples, steps + 1), dtype=np.intp)
        spikes[:, 0] = first
        for t in range(1, steps + 1):
            u = weights[spikes[:, t - 1]] + _context_drive(
                theta, network.context_rate, samples, rng)
            spikes[:, t] = _gumbel_argmax(u, rng)
        sums[:, history + 1:] = grid.positions[spikes[:, 1:]]
        counts[:, history + 1:] = 1.0
    else:
        spikes = None
        v = np.zeros((samples, grid.size))
        v[np.arange(samples), first] = 1.0
        for t in range(1, steps + 1):
            u = v @ weights + _context_drive(theta, network.context_rate, samples, rng)
            v = (rng.random(u.shape) < 1.0 / (1.0 + np.exp(-u))).astype(float)
            sums[:, history + t] = v @ grid.positions
            counts[:, history + t] = v.sum(axis=1)

    decoded = decode(sums, counts, network.decode_width)[:, history:]
    decoded[:, 0] = start
    return SegmentSamples(decoded=decoded, spikes=spikes)


def plan_from_samples(samples: SegmentSamples, planner: PlannerParams,
                      start_time: float = 0.0) -> tuple[MentalPlan, np.ndarray]:
    """Reject the other modes and average the rest; returns the plan and the kept mask."""
    _, keep = select_samples(samples.decoded, planner.rejection_angle_deg,
                             planner.rejection_fraction)
    positions = average_plan(samples.decoded, keep)
    positions[0] = samples.decoded[0, 0]  # every sample starts there; avoid rounding
    plan = MentalPlan(positions=positions,
                      start_time=start_time, step_duration=planner.step_duration)
    return plan, keep
