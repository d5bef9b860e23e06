"""The plane x depth factorized code (``network.coding: plane_depth``, docs/threed.md).

Two winner-take-all populations: the plane grid (P = n x n neurons, index a,
the 2-D network's) and the depth axis (L neurons, index b). The state is the
pair (a, b), the 3-D grid's neuron k = b P + a at (x_a, y_a, z_b), and a
transition's log-weight is the sum of four blocks,

    w[(a, b), (a', b')] = pp[a, a'] + dd[b, b'] + dp[b, a'] + pd[a, b'],

plus the context drive, which is additive too (a context neuron drives both
populations): theta[j, (a, b)] = theta_p[j, a] + theta_d[j, b]. Given (a, b)
and the context spikes, a' and b' are independent: the forward sampler draws
each from its own population (P + L logits per step, not P L). ``dp``
(depth now -> plane next) and ``pd`` (plane now -> depth next) carry what an
axis-per-population code cannot: "blocked where the plane position is in
the obstacle's cross-section at this depth". A vertical prism (all depths)
is exactly ``pp``; any other obstacle O is blocked on every transition
(a, b) -> (a', b') with (a', b) or (a, b') in O, i.e. up to a one-step lag
(only a step that enters O diagonally, changing both its plane and its
depth cell, from (a, b) with both (a', b) and (a, b') outside, escapes).
The weights are four small dense blocks (P^2 + L^2 + 2 P L numbers).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from srnn_drake.core.params import NetworkParams


@dataclass
class FactorWeights:
    """The four weight blocks of the factorized code.

    Attributes:
        pp: (P, P) plane -> plane; dd: (L, L) depth -> depth;
        dp: (L, P) depth now -> plane next; pd: (P, L) plane now -> depth next.
    """

    pp: np.ndarray
    dd: np.ndarray
    dp: np.ndarray
    pd: np.ndarray

    @property
    def plane(self) -> int:
        return self.pp.shape[0]

    @property
    def layers(self) -> int:
        return self.dd.shape[0]

    @property
    def size(self) -> int:
        """K = P L joint states."""
        return self.plane * self.layers

    @property
    def shape(self) -> tuple[int, int]:
        """The shape of the joint (K, K) matrix this represents."""
        return (self.size, self.size)

    @property
    def nbytes(self) -> int:
        return sum(b.nbytes for b in self.blocks())

    def blocks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.pp, self.dd, self.dp, self.pd

    def copy(self) -> FactorWeights:
        return FactorWeights(*(b.copy() for b in self.blocks()))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, FactorWeights) and all(
            np.array_equal(x, y) for x, y in zip(self.blocks(), other.blocks()))

    def finite(self) -> bool:
        return all(bool(np.all(np.isfinite(b))) for b in self.blocks())

    def split(self, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(plane index a, depth index b) of joint states k = b P + a."""
        b, a = np.divmod(np.asarray(k), self.plane)
        return a, b

    def joint(self, pre: np.ndarray, post: np.ndarray) -> np.ndarray:
        """w[pre, post] of joint states (broadcast), the sum of the four blocks."""
        a, b = self.split(pre)
        a2, b2 = self.split(post)
        return self.pp[a, a2] + self.dd[b, b2] + self.dp[b, a2] + self.pd[a, b2]

    def stencil_values(self, post: np.ndarray) -> np.ndarray:
        """w[k, post[k, m]] for every joint state k, (K, M); -inf where post is K (off
        the grid), as ``lookahead.kept_stencil`` reads them."""
        return self.gather(block_indices(self.plane, post))

    def gather(self, indices: tuple[np.ndarray, ...]) -> np.ndarray:
        """``stencil_values`` from ``block_indices`` (computed once per stencil)."""
        *flat, dead = indices
        values = sum(block.ravel().take(i) for block, i in zip(self.blocks(), flat))
        values[dead] = -np.inf
        return values

    def dense(self) -> np.ndarray:
        """The joint (K, K) matrix (tests and tiny grids)."""
        k = np.arange(self.size)
        return self.joint(k[:, None], k[None, :])

    def incoming_mean_change(self, initial: FactorWeights) -> np.ndarray:
        """Mean change of each joint state's incoming weights over all K pre states, (K,):
        g(a') + h(b'), additive by construction (docs/threed.md)."""
        d = [x - y for x, y in zip(self.blocks(), initial.blocks())]
        plane = d[0].mean(axis=0) + d[2].mean(axis=0)
        depth = d[1].mean(axis=0) + d[3].mean(axis=0)
        return (depth[:, None] + plane[None, :]).ravel()


def block_indices(plane: int, post: np.ndarray) -> tuple[np.ndarray, ...]:
    """Flat indices into pp, dd, dp, pd of every (k, post[k, m]) pair, and the mask of
    the off-grid slots (post = K), for ``FactorWeights.gather``."""
    size = post.shape[0]
    dead = post >= size
    b, a = np.divmod(np.arange(size)[:, None], plane)
    b2, a2 = np.divmod(np.where(dead, 0, post), plane)
    layers = size // plane
    return a * plane + a2, b * layers + b2, b * plane + a2, a * layers + b2, dead


@dataclass
class FactorChange:
    """A change of the four blocks (dense deltas, added by ``apply``)."""

    pp: np.ndarray
    dd: np.ndarray
    dp: np.ndarray
    pd: np.ndarray

    @classmethod
    def zeros(cls, plane: int, layers: int) -> FactorChange:
        return cls(np.zeros((plane, plane)), np.zeros((layers, layers)),
                   np.zeros((layers, plane)), np.zeros((plane, layers)))

    def blocks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.pp, self.dd, self.dp, self.pd

    def apply(self, weights: FactorWeights) -> float:
        """Add the change to ``weights`` in place; 0 (nothing stored elsewhere)."""
        for target, delta in zip(weights.blocks(), self.blocks()):
            target += delta
        return 0.0

    @property
    def delta(self) -> np.ndarray:
        """The non-zero entries of the four blocks."""
        return np.concatenate([b[b != 0.0] for b in self.blocks()])

    @property
    def nnz(self) -> int:
        return int(sum(np.count_nonzero(b) for b in self.blocks()))


def initial_factor_weights(n: int, layers: int, params: NetworkParams) -> FactorWeights:
    """The untrained blocks: the 2-D prior A exp(-d^2 / (2 sigma^2)) + c on the plane,
    its 1-D form on the depth axis, no cross terms.

    Near a step of zero the sum has the full grid's curvature, -A d^2 / (2 sigma^2)
    for d^2 = d_plane^2 + d_depth^2 (a constant apart, which cancels in each
    population's softmax); the kept transitions of the lookahead are the same
    ball at the default A and sigma (tests/core/test_factorized.py).
    """
    spacing = 2.0 / (n - 1)
    sigma = params.recurrent_width * spacing
    axis = np.linspace(-1.0, 1.0, n)
    xs, ys = np.meshgrid(axis, axis)
    plane = np.column_stack([xs.ravel(), ys.ravel()])
    depth = (np.arange(layers) - 0.5 * (layers - 1)) * spacing

    def prior(d2: np.ndarray) -> np.ndarray:
        return params.recurrent_gain * np.exp(-d2 / (2.0 * sigma * sigma)) \
            + params.recurrent_offset

    pp = prior(((plane[:, None, :] - plane[None, :, :]) ** 2).sum(-1))
    dd = prior((depth[:, None] - depth[None, :]) ** 2)
    return FactorWeights(pp, dd, np.zeros((layers, n * n)), np.zeros((n * n, layers)))


def factor_context(positions: np.ndarray, plane: np.ndarray, depth: np.ndarray,
                   params: NetworkParams) -> np.ndarray:
    """Joint context weights (N, K): theta_p[j, a] + theta_d[j, b] at k = b P + a.

    Each population gets the full grid's kernel B exp(-(d / a)^beta) on its own
    coordinates (the plane distance of the context neuron's (x, y) to a's
    position, its depth distance to b's): the drive's slope along each axis is
    the full grid's.
    """
    positions = np.asarray(positions, dtype=float)

    def kernel(d: np.ndarray) -> np.ndarray:
        return params.context_gain * np.exp(-(d / params.context_scale) ** params.context_shape)

    theta_p = kernel(np.linalg.norm(positions[:, None, :2] - plane[None, :, :], axis=-1))
    theta_d = kernel(np.abs(positions[:, None, 2] - depth[None, :]))
    return (theta_d[:, :, None] + theta_p[:, None, :]).reshape(len(positions), -1)


def population_drives(theta: np.ndarray, plane: int) -> tuple[np.ndarray, np.ndarray]:
    """(theta_p (N, P), theta_d (N, L)) of an additive joint context ``theta`` (N, K).

    theta[:, b P + a] = theta_p[a] + theta_d[b] gives theta_p up to the constant
    theta_d[0] (layer 0) and theta_d up to theta_p[0] (plane neuron 0) per context
    neuron; a constant per context neuron shifts every logit of a population by
    the same amount when it spikes, which its softmax cancels.
    """
    return theta[:, :plane], theta[:, ::plane]


def _draw(logits: np.ndarray, uniform: np.ndarray) -> np.ndarray:
    """One index per row of ``logits`` (S, M) by the inverse CDF of its softmax."""
    p = np.exp(logits - logits.max(axis=1, keepdims=True))
    cdf = np.cumsum(p, axis=1)
    pick = (cdf <= (uniform * cdf[:, -1])[:, None]).sum(axis=1)
    return np.minimum(pick, logits.shape[1] - 1)


def sample_factor_chains(weights: FactorWeights, theta: np.ndarray, first: np.ndarray,
                         steps: int, rate: float, rng: np.random.Generator) -> np.ndarray:
    """WTA chains (S, steps + 1) of joint states from ``first``: per step the context
    spikes y ~ Bernoulli(rate), then a' ~ softmax(pp[a] + dp[b] + y theta_p) and
    b' ~ softmax(dd[b] + pd[a] + y theta_d), independently given (a, b) and y."""
    theta_p, theta_d = population_drives(theta, weights.plane)
    samples = first.size
    spikes = np.empty((samples, steps + 1), dtype=np.intp)
    spikes[:, 0] = first
    context = (rng.random((steps, samples, theta.shape[0])) < rate).astype(float)
    uniform = rng.random((steps, 2, samples))
    for t in range(steps):
        a, b = weights.split(spikes[:, t])
        a2 = _draw(weights.pp[a] + weights.dp[b] + context[t] @ theta_p, uniform[t, 0])
        b2 = _draw(weights.dd[b] + weights.pd[a] + context[t] @ theta_d, uniform[t, 1])
        spikes[:, t + 1] = b2 * weights.plane + a2
    return spikes


def next_state_distribution(weights: FactorWeights, theta: np.ndarray, pre: int,
                            pattern: np.ndarray) -> np.ndarray:
    """P(k' | k = pre, context spikes ``pattern``) (K,) as the sampler draws it: the
    product of the two populations' softmaxes (tests compare it with the joint
    softmax of ``weights.dense()`` plus ``pattern @ theta``)."""
    theta_p, theta_d = population_drives(theta, weights.plane)
    a, b = weights.split(pre)
    y = np.asarray(pattern, dtype=float)
    lp = weights.pp[a] + weights.dp[b] + y @ theta_p
    ld = weights.dd[b] + weights.pd[a] + y @ theta_d
    p = np.exp(lp - lp.max())
    d = np.exp(ld - ld.max())
    return (d[:, None] / d.sum() * (p / p.sum())[None, :]).ravel()


def depth_responsibilities(z: np.ndarray, depth: np.ndarray, width: float,
                           truncation: float) -> np.ndarray:
    """Normalized 1-D Gaussian responsibilities (M, L) of the depth neurons for depths z
    (M,), zero beyond ``truncation * width`` (the nearest neuron always kept): the depth
    factor of the full grid's 3-D Gaussian."""
    d2 = (np.asarray(z, dtype=float)[:, None] - depth[None, :]) ** 2
    r = np.exp(-(d2 - d2.min(axis=1, keepdims=True)) / (2.0 * width * width))
    far = d2 > (truncation * width) ** 2
    far[np.arange(len(d2)), np.argmin(d2, axis=1)] = False
    r[far] = 0.0
    return r / r.sum(axis=1, keepdims=True)


def block_factors(width_spacings: float, rule: str) -> tuple[float, float, float, float]:
    """Learning-rate factors of the blocks (pp, dd, dp, pd).

    "peak": a block whose pre and post responsibilities span d1 + d2 dimensions
    (2 for the plane, 1 for the depth) gets (2 pi w^2)^((d1 + d2) / 2 - 2), so
    the largest entry of each block's update of one experience is the 2-D
    network's (the full grid's ``learning.dimension_factor`` applied per block).
    "none": 1 each (the plain contrastive gradient of the four blocks).
    """
    if rule == "none":
        return 1.0, 1.0, 1.0, 1.0
    p = 2.0 * math.pi * width_spacings ** 2
    return 1.0, 1.0 / p, p ** -0.5, p ** -0.5


def expected_factor_change(plane_r: list[np.ndarray], depth_r: list[np.ndarray],
                           rates: list[np.ndarray], signs: tuple[float, ...],
                           factors: tuple[float, ...], replays: int) -> FactorChange:
    """R sum_t rate_t (r_t-1 r_t^T) for each block, data minus model.

    ``plane_r[i]`` (T + 1, P), ``depth_r[i]`` (T + 1, L): trajectory i's
    responsibilities; ``rates[i]`` (T,), ``signs[i]`` +1 (data) or -1 (model).
    With the 3-D Gaussian r(a, b) = r_p(a) r_d(b), each block is the full
    grid's expected update summed over the other population's pre and post
    (tests/core/test_factorized.py), scaled by its factor.
    """
    out = FactorChange.zeros(plane_r[0].shape[1], depth_r[0].shape[1])
    for p, d, rate, sign in zip(plane_r, depth_r, rates, signs):
        w = sign * replays * rate[:, None]
        for block, pre, post, factor in ((out.pp, p, p, factors[0]), (out.dd, d, d, factors[1]),
                                         (out.dp, d, p, factors[2]), (out.pd, p, d, factors[3])):
            block += factor * ((w * pre[:-1]).T @ post[1:])
    return out


def factor_relaxation(weights: FactorWeights, initial: FactorWeights, targets: np.ndarray,
                      rate: float) -> FactorChange:
    """``rate * (w0 - w)`` on every block entry that feeds a ``targets`` (K,) joint
    state: the plane columns a' and depth columns b' of any target. Each target's
    incoming weights relax exactly as the full grid's would; the other states that
    share those entries relax with them (the code cannot relax one state alone)."""
    target = np.asarray(targets, dtype=bool).reshape(weights.layers, weights.plane)
    plane, depth = target.any(axis=0), target.any(axis=1)
    masks = (plane[None, :], depth[None, :], plane[None, :], depth[None, :])
    return FactorChange(*(rate * np.where(m, w0 - w, 0.0)
                          for w, w0, m in zip(weights.blocks(), initial.blocks(), masks)))
