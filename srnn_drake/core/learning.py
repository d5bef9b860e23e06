"""Cognitive dissonance and the spiking contrastive-divergence update.

After a segment, the mental plan kappa_m and the executed trajectory kappa_e
are compared step by step; the dissonance alpha_t becomes the learning rate of

    w_ki += eta * alpha_t * (vtilde_{t-1,k} vtilde_{t,i} - vhat_{t-1,k} vhat_{t,i})

summed over t, where vtilde encodes kappa_e (data) and vhat encodes kappa_m
(model). Mental replay repeats this with R fresh encodings ("sampled"), or
takes its R -> infinity limit with the responsibilities ("expected"). The
update is built from sparse spike pairs, never a dense K x K product.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srnn_drake.core.encoding import encode, transition_pairs
from srnn_drake.core.factorized import (FactorChange, block_factors,
                                        depth_responsibilities, expected_factor_change)
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.params import LearnerParams, NetworkParams
from srnn_drake.core.weights import BandedWeights, storage_of


@dataclass
class WeightChange:
    """A sparse weight change: ``delta[j]`` is added to ``w[pre[j], post[j]]``.

    Entries are unique (pre, post) pairs with non-zero delta.
    """

    pre: np.ndarray
    post: np.ndarray
    delta: np.ndarray
    size: int

    @classmethod
    def empty(cls, size: int) -> WeightChange:
        none = np.zeros(0, dtype=np.intp)
        return cls(none, none.copy(), np.zeros(0), size)

    @classmethod
    def from_pairs(cls, pre: np.ndarray, post: np.ndarray, values: np.ndarray,
                   size: int) -> WeightChange:
        """Sum values of repeated (pre, post) pairs and drop zeros."""
        if pre.size == 0:
            return cls.empty(size)
        flat = pre.astype(np.int64) * size + post
        keys, inverse = np.unique(flat, return_inverse=True)
        sums = np.bincount(inverse, weights=values)
        nonzero = sums != 0.0
        keys = keys[nonzero]
        return cls((keys // size).astype(np.intp), (keys % size).astype(np.intp),
                   sums[nonzero], size)

    def apply(self, weights: np.ndarray | BandedWeights) -> float:
        """Add the change to ``weights`` in place (the pairs are unique).

        Returns:
            The summed |delta| that banded weights store as extra pairs
            (outside their stencil; nothing is dropped); 0 for dense weights.
        """
        if isinstance(weights, BandedWeights):
            return weights.add(self.pre, self.post, self.delta)
        weights[self.pre, self.post] += self.delta
        return 0.0

    def dense(self) -> np.ndarray:
        """The change as a dense (K, K) array (for tests and small grids)."""
        out = np.zeros((self.size, self.size))
        out[self.pre, self.post] = self.delta
        return out

    def incoming_mean(self) -> np.ndarray:
        """Mean change of each neuron's incoming weights, (K,)."""
        return np.bincount(self.post, weights=self.delta, minlength=self.size) / self.size

    @property
    def nnz(self) -> int:
        return int(self.delta.size)


@dataclass
class LearningResult:
    """What one experience did: per-step dissonance (T,) and the weight change."""

    alpha: np.ndarray
    change: WeightChange | FactorChange

    @property
    def learned(self) -> bool:
        """True when the dissonance passed the threshold at some step."""
        return bool(np.any(self.alpha > 0.0))


def dissonance(mental: np.ndarray, executed: np.ndarray, params: LearnerParams) -> np.ndarray:
    """Gated dissonance alpha_t for steps t = 1..T, shape (T,).

    The distance between the plan and the execution at each step (squared
    L2 or L2, normalized units), clipped to [0, alpha_max]. Per-step gating
    zeroes every step below the threshold; segment-peak gating learns on all
    diverged steps once the segment's peak passes the threshold. Constant
    gating ignores the divergence: every step gets ``constant_alpha``.
    """
    params = params.resolved()
    if params.gating == "constant":
        return np.full(len(mental) - 1, params.constant_alpha)
    distance = np.linalg.norm(np.asarray(mental)[1:] - np.asarray(executed)[1:], axis=1)
    raw = distance ** 2 if params.metric == "squared_l2" else distance
    alpha = np.clip(raw, 0.0, params.alpha_max)
    if params.gating == "per_step":
        alpha[alpha < params.threshold] = 0.0
    elif alpha.max(initial=0.0) < params.threshold:
        alpha[:] = 0.0
    else:
        alpha[distance <= params.divergence_floor] = 0.0
    return alpha


def data_step_mask(steps: int, stop_step: int | None, mode: str) -> np.ndarray:
    """Which data (executed) transitions t = 1..T take part, shape (T,).

    ``stop_step`` is the first row of the executed trajectory at the stop
    position; transitions after it are static ("stay here") pairs.
    """
    t = np.arange(1, steps + 1)
    if stop_step is None or mode == "keep":
        return np.ones(steps, dtype=bool)
    last = stop_step if mode == "drop" else stop_step + 1
    return t <= last


def model_step_mask(mental: np.ndarray, stop: np.ndarray, stop_step: int,
                    reach: float) -> np.ndarray:
    """Which model (plan) transitions t = 1..T take part after a stop, shape (T,).

    Those up to the stop step, and later ones whose planned position lies
    within ``reach`` (normalized units) of the stop position.
    """
    t = np.arange(1, len(mental))
    near = np.linalg.norm(np.asarray(mental)[1:] - np.asarray(stop), axis=1) <= reach
    return (t <= stop_step) | near


def evidence_width(width: float, stop: np.ndarray, stops: np.ndarray | None,
                   radius: float, floor: float) -> float:
    """The learning width after a stop at ``stop``, narrowed by the evidence of earlier stops.

    With n of the earlier ``stops`` (M, 2) within ``radius`` of ``stop``, the
    width is ``width / sqrt(1 + n)`` (the standard error of the mean of n + 1
    observations of where the way is blocked), but not below ``floor`` (nor
    above ``width``). All lengths in normalized units.
    """
    if stops is None or radius <= 0.0:
        return width
    stop = np.asarray(stop, dtype=float)
    stops = np.asarray(stops, dtype=float).reshape(-1, stop.size)
    n = int(np.count_nonzero(np.linalg.norm(stops - np.asarray(stop, dtype=float), axis=1)
                             <= radius))
    return max(min(floor, width), width / np.sqrt(1.0 + n))


def dimension_factor(dim: int, width_spacings: float, rule: str = "peak") -> float:
    """The learning-rate factor of a ``dim``-dimensional grid (1 in 2-D).

    A normalized Gaussian responsibility of width w (grid spacings) peaks at
    about (2 pi w^2)^(-D/2); the expected update is a product of two, so its
    largest entry falls by 2 pi w^2 per dimension beyond 2. "peak" restores
    it: (2 pi w^2)^(D - 2). "none": 1.
    """
    if dim == 2 or rule == "none":
        return 1.0
    return float((2.0 * np.pi * width_spacings ** 2) ** (dim - 2))


def learn(mental: np.ndarray, executed: np.ndarray, grid: StateGrid,
          network: NetworkParams, params: LearnerParams, rng: np.random.Generator,
          stop_step: int | None = None, stops: np.ndarray | None = None) -> LearningResult:
    """Compute the replayed CD update of one experience (not applied).

    Args:
        mental: (T + 1, 2) mental plan, row 0 the start.
        executed: (T + 1, 2) executed tool positions at the plan's steps.
        stop_step: first executed row at the safety-stop position, if any.
        stops: (M, 2) stop positions experienced before this one (the stop
            memory), read only with ``learner.evidence_radius`` > 0.
        rng: draws the replay encodings ("sampled" mode).

    Returns:
        The per-step dissonance and the weight change; ``change.apply(w)``
        applies it.
    """
    params = params.resolved()
    mental = np.asarray(mental, dtype=float)
    executed = np.asarray(executed, dtype=float)
    if mental.shape != executed.shape:
        raise ValueError(f"mental {mental.shape} and executed {executed.shape} "
                         "trajectories must have the same shape")
    alpha = dissonance(mental, executed, params)
    if params.stop_alpha > 0.0 and stop_step is not None and params.gating != "constant":
        after = max(stop_step - 1, 0)  # alpha[t - 1] is step t's
        alpha[after:] = np.maximum(alpha[after:], params.stop_alpha)
    factored = network.coding == "plane_depth" and grid.dim == 3
    if not params.enabled or not np.any(alpha > 0.0):
        return LearningResult(alpha, FactorChange.zeros(grid.n * grid.n, grid.layers)
                              if factored else WeightChange.empty(grid.size))
    steps = alpha.size
    width = (params.responsibility_width or network.recurrent_width) * grid.spacing
    if params.evidence_radius > 0.0 and stop_step is not None:
        width = evidence_width(width, executed[stop_step], stops,
                               params.evidence_radius * grid.spacing,
                               params.evidence_floor * grid.spacing)
    rate = params.eta * alpha
    if grid.dim != 2 and not factored:  # the factorized code scales each block instead
        rate = rate * dimension_factor(grid.dim, params.responsibility_width
                                       or network.recurrent_width, params.dimension_rule)
    data_rate = rate * data_step_mask(steps, stop_step, params.data_after_stop)
    if params.model_reach > 0.0 and stop_step is not None:
        rate = rate * model_step_mask(mental, executed[stop_step], stop_step,
                                      params.model_reach * grid.spacing)
    if factored:
        change = _factor_change(mental, executed, data_rate, rate, grid, width, params,
                                params.responsibility_width or network.recurrent_width)
    elif params.replay_mode == "expected":
        change = _expected_change(mental, executed, data_rate, rate, grid, width, params,
                                  local=grid.dim != 2
                                  or storage_of(network, grid.dim) == "banded")
    else:
        pre, post, values = _sampled_pairs(mental, executed, data_rate, rate, grid,
                                           width, params, rng)
        change = WeightChange.from_pairs(pre, post, values, grid.size)
    return LearningResult(alpha, change)


def _factor_change(mental, executed, data_rate, model_rate, grid: StateGrid, width: float,
                   params: LearnerParams, width_spacings: float) -> FactorChange:
    """The factorized code's update (``factorized.expected_factor_change``): the plane
    responsibilities are the 2-D grid's of (x, y), the depth ones the 1-D Gaussian of z,
    both truncated as the full grid's (expected replay only: ``Srnn`` refuses "sampled")."""
    plane = StateGrid(grid.n)
    plane_r, depth_r, rates, signs = [], [], [], []
    for trajectory, rate, sign in ((executed, data_rate, 1.0), (mental, model_rate, -1.0)):
        if not np.any(rate):
            continue
        plane_r.append(plane.responsibilities(trajectory[:, :2], width, params.truncation))
        depth_r.append(depth_responsibilities(trajectory[:, 2], grid.depth_axis, width,
                                              params.truncation))
        rates.append(rate)
        signs.append(sign)
    if not rates:
        return FactorChange.zeros(grid.n * grid.n, grid.layers)
    return expected_factor_change(plane_r, depth_r, rates, tuple(signs),
                                  block_factors(width_spacings, params.dimension_rule),
                                  params.replays)


def _sampled_pairs(mental, executed, data_rate, model_rate, grid, width, params, rng):
    parts = []
    for trajectory, rate, sign in ((executed, data_rate, 1.0), (mental, model_rate, -1.0)):
        trains = encode(trajectory, grid, width, params.replays, rng, params.encoding,
                        params.truncation)
        pre, post, t = transition_pairs(trains)
        values = sign * rate[t - 1]
        used = values != 0.0
        parts.append((pre[used], post[used], values[used]))
    return tuple(np.concatenate(arrays) for arrays in zip(*parts))


def _expected_change(mental, executed, data_rate, model_rate, grid, width, params,
                     local: bool = False):
    """R * sum_t rate_t (r_{t-1} r_t^T) for data minus model, on the support only.

    The responsibilities are truncated, so the product only involves the
    neurons near either trajectory; it is formed there as a small dense
    matrix product and returned sparse. With ``local`` the responsibilities
    are computed on the neurons near the trajectories only (the same values
    up to the rounding of their normalization; for large grids).
    """
    if local:
        neurons = grid.near(np.concatenate([mental, executed]), params.truncation * width)
    else:
        neurons = np.arange(grid.size)
    terms = []
    for trajectory, rate, sign in ((executed, data_rate, 1.0), (mental, model_rate, -1.0)):
        active = np.nonzero(rate)[0]
        if not active.size:
            continue
        if local:
            r = grid.local_responsibilities(trajectory, width, params.truncation, neurons)
        else:
            r = grid.responsibilities(trajectory, width, params.truncation)
        terms.append((sign * params.replays * rate[active, None] * r[active], r[active + 1]))
    if not terms:
        return WeightChange.empty(grid.size)
    pre = np.unique(np.concatenate([np.nonzero(a.any(axis=0))[0] for a, _ in terms]))
    post = np.unique(np.concatenate([np.nonzero(b.any(axis=0))[0] for _, b in terms]))
    block = sum(a[:, pre].T @ b[:, post] for a, b in terms)
    rows, cols = np.nonzero(block)
    return WeightChange(neurons[pre[rows]], neurons[post[cols]], block[rows, cols], grid.size)
