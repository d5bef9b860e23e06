"""Sampling motion segments from the stochastic recurrent spiking network.

u_t = w^T v_{t-1} + theta^T y_t. Under winner-take-all spiking exactly one
state neuron spikes per step, drawn from softmax(u_t); under Bernoulli
spiking each neuron spikes with sigmoid(u_t). Everything is vectorized over
the S samples; randomness comes only from the given Generator.

Dense (K, K) weights: v @ W is the row gather W[z_prev], and each draw is
the inverse CDF of exp(W[z_prev]) exp(ctx) in two levels (grid row, then
neuron), from tables exponentiated once per segment (``_dense_wta``); the
Gumbel-max over all K neurons (``_gumbel_wta``) is the reference it is
tested against and the fallback for extreme weight ranges. Banded weights
(``core/weights.py``) draw from the same distribution by the inverse CDF on
the stencil around z_prev plus one exact "far" bucket for every other
neuron, so a draw costs O(stencil) instead of O(K).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from srnn_drake.core.decoding import SegmentSamples, causal_kernel, decode, decode_wta
from srnn_drake.core.factorized import FactorWeights, sample_factor_chains
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.params import NetworkParams, PlannerParams
from srnn_drake.core.start import start_neurons
from srnn_drake.core.weights import BandedWeights

# Context clouds up to this size get a table of the partition function of
# every spike pattern (2^N values); larger ones compute it per draw.
MAX_PATTERN_BITS = 12


def _gumbel_argmax(u: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One categorical draw per row from softmax(u) (Gumbel-max trick).

    Computes argmax(u - log(-log(U))) in place (``u`` is overwritten);
    bit-identical to the expression.
    """
    g = rng.random(u.shape)
    np.log(g, out=g)
    np.negative(g, out=g)
    np.log(g, out=g)
    np.subtract(u, g, out=u)
    return np.argmax(u, axis=1)


# The dense sampler's tables stay in the normal floating-point range (no zero
# probabilities) while max(w) - min(w) plus the context drive's range is at
# most this many nats; beyond it, draws fall back to the Gumbel-max reference.
DENSE_TABLE_SPREAD = 700.0


def _dense_wta(weights: np.ndarray, theta: np.ndarray, first: np.ndarray, steps: int,
               rate: float, block: int, rng: np.random.Generator,
               tables: ContextTables | None = None, cumsum: bool = False) -> np.ndarray:
    """WTA chains on dense weights, exactly: the inverse CDF in two levels.

    P(post = k | pre = z, y) is proportional to exp(w[z, k]) exp(ctx_k(y)),
    the product of two tables: exp(w - max w) (once per call) and exp(ctx) of
    the context spike patterns (``tables``, or computed here for the distinct
    patterns drawn), so a draw needs no exp or log. A draw takes two
    uniforms: the first picks a block of ``block`` consecutive neurons (a
    grid row) by the inverse CDF of the block sums, the second the neuron
    within that block by the inverse CDF of its entries, so P(k) = (block
    mass / total) (q_k / block mass). The context spikes and the uniforms of
    all steps are drawn up front. ``cumsum``: the block sums' cumulative sum
    by ``np.cumsum`` instead of a triangular matmul (3-D grids: 120 blocks,
    where the matmul was measured 30 ms per step on this machine). Weights
    and drives spanning more than ``DENSE_TABLE_SPREAD`` nats (or not finite)
    use the Gumbel-max reference.
    """
    samples, neurons = first.size, theta.shape[0]
    size = weights.shape[1]
    blocks = size // block
    if blocks * block != size:
        raise ValueError(f"dense weights of {size} columns do not split into rows of {block}")
    spiking = rng.random((steps, samples, neurons)) < rate
    uniform = rng.random((2, steps, samples))[..., None]
    if tables is not None and tables.every_pattern is not None:
        pattern = _pattern_codes(spiking)
        ectx = tables.every_pattern
        span = tables.drive_span
    else:
        pattern, ectx = _distinct_drive(spiking.reshape(-1, neurons), theta)
        pattern = pattern.reshape(steps, samples)
        span = ectx.max() - ectx.min()
        ectx -= ectx.max()
        np.exp(ectx, out=ectx)  # (distinct patterns, K) in (0, 1]
    w_max = weights.max()
    if not w_max - weights.min() + span <= DENSE_TABLE_SPREAD:  # also NaN
        return _gumbel_wta(weights, theta, first, steps, rate, rng)
    # exp(w - max w) of the whole matrix when that is no more exps than the
    # draws' rows (K <= S * T); else of the gathered rows, step by step (the
    # same values either way).
    whole = size <= samples * steps
    if whole:
        ew = weights - w_max
        np.exp(ew, out=ew)  # (K, K) in (0, 1]
    ones, in_block, of_blocks = _block_sums(block, blocks)
    base = np.arange(samples) * blocks  # each sample's first row in the (S * blocks) axis
    spikes = np.empty((steps + 1, samples), dtype=np.intp)
    spikes[0] = first
    for t in range(steps):
        if whole:
            q = ew.take(spikes[t], axis=0)
        else:
            q = weights.take(spikes[t], axis=0)
            q -= w_max
            np.exp(q, out=q)
        q *= ectx.take(pattern[t], axis=0)
        q = q.reshape(samples * blocks, block)
        sums = (q @ ones).reshape(samples, blocks)
        cdf = np.cumsum(sums, axis=1) if cumsum else sums @ of_blocks
        b = (cdf > uniform[0, t] * cdf[:, -1:]).argmax(axis=1)
        b += base
        cdf = q.take(b, axis=0) @ in_block
        c = (cdf > uniform[1, t] * cdf[:, -1:]).argmax(axis=1)
        b *= block
        b += c  # the flat index into q: sample * K + neuron
        np.subtract(b, base * block, out=spikes[t + 1])
    return spikes.T.copy()


@lru_cache(maxsize=8)
def _block_sums(block: int, blocks: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ones, upper-triangular ones of block, of blocks): sums and cumulative sums by matmul."""
    out = (np.ones(block), np.triu(np.ones((block, block))), np.triu(np.ones((blocks, blocks))))
    for array in out:
        array.flags.writeable = False
    return out


def _pattern_codes(spiking: np.ndarray) -> np.ndarray:
    """Pattern index sum_j y_j 2^j of each spike pattern (last axis: context neurons)."""
    return (spiking @ (2.0 ** np.arange(spiking.shape[-1]))).astype(np.intp)


def _gumbel_wta(weights: np.ndarray, theta: np.ndarray, first: np.ndarray, steps: int,
                rate: float, rng: np.random.Generator) -> np.ndarray:
    """WTA chains on dense weights by Gumbel-max over all K neurons (the reference)."""
    samples = first.size
    spikes = np.empty((samples, steps + 1), dtype=np.intp)
    spikes[:, 0] = first
    for t in range(1, steps + 1):
        u = weights[spikes[:, t - 1]]
        u += _context_drive(theta, rate, samples, rng)
        spikes[:, t] = _gumbel_argmax(u, rng)
    return spikes


def _distinct_drive(spiking: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of each row's spike pattern among the distinct ones, and their drives theta^T y."""
    neurons = theta.shape[0]
    if neurons > MAX_PATTERN_BITS:
        distinct, index = np.unique(spiking, axis=0, return_inverse=True)
        return index.ravel(), distinct.astype(float) @ theta
    code = _pattern_codes(spiking)
    present = np.zeros(2 ** neurons, dtype=bool)
    present[code] = True
    distinct = np.flatnonzero(present)
    lookup = np.empty(2 ** neurons, dtype=np.intp)
    lookup[distinct] = np.arange(distinct.size)
    y = (distinct[:, None] >> np.arange(neurons)) & 1
    return lookup[code], y.astype(float) @ theta


def _context_drive(theta: np.ndarray, rate: float, samples: int,
                   rng: np.random.Generator) -> np.ndarray:
    """theta^T y_t for independent context spikes y ~ Bernoulli(rate), (S, K)."""
    y = rng.random((samples, theta.shape[0])) < rate
    return y.astype(float) @ theta


# Context tables hold exp(drive) of every spike pattern of a group of
# context neurons: all of them at once when that table stays this small.
FULL_TABLE_BYTES = 2 ** 21
CHUNK_BITS = 4


@dataclass
class ContextTables:
    """exp(theta^T y) for every context spike pattern y, factored by groups of neurons.

    The N context neurons are split into groups (all N at once when the
    table stays below ``FULL_TABLE_BYTES``, else ``CHUNK_BITS`` each); a
    group's table holds exp of the drive of each of its 2^b spike patterns
    on every state neuron (plus a column K of zeros, for off-grid stencil
    slots), so exp(ctx) of any pattern is the product of one row per group,
    gathered only where needed. ``partition[p]`` = sum_k exp(ctx_k) for the
    pattern index p = sum_j y_j 2^j (None for N > ``MAX_PATTERN_BITS``).
    """

    theta: np.ndarray
    groups: list[tuple[int, int, np.ndarray]]  # (first neuron, bits, flat table)
    partition: np.ndarray | None
    drive_span: float = 0.0  # max - min of theta^T y over all patterns and neurons

    @classmethod
    def build(cls, theta: np.ndarray) -> ContextTables:
        neurons, size = theta.shape
        full = neurons <= MAX_PATTERN_BITS and 2 ** neurons * (size + 1) * 8 <= FULL_TABLE_BYTES
        group_bits = neurons if full else CHUNK_BITS
        groups = []
        for lo in range(0, neurons, group_bits):
            bits = min(group_bits, neurons - lo)
            patterns = (np.arange(2 ** bits)[:, None] >> np.arange(bits)) & 1
            table = np.zeros((2 ** bits, size + 1))
            for a in range(0, 2 ** bits, 64):  # (64, K) temporaries
                table[a:a + 64, :size] = np.exp(patterns[a:a + 64].astype(float)
                                                @ theta[lo:lo + bits])
            groups.append((lo, bits, table.ravel()))
        span = float(np.maximum(theta, 0.0).sum(axis=0).max()
                     - np.minimum(theta, 0.0).sum(axis=0).min())
        tables = cls(theta, groups, None, span)
        if neurons <= MAX_PATTERN_BITS:
            every = np.arange(size)[None, :]
            indices = np.arange(2 ** neurons)
            tables.partition = np.concatenate([
                tables.exp_drive(indices[a:a + 64], every).sum(axis=1)
                for a in range(0, len(indices), 64)])
        return tables

    @cached_property
    def every_pattern(self) -> np.ndarray | None:
        """(2^N, K) exp(ctx) of every pattern, contiguous (one group only; else None)."""
        if len(self.groups) != 1:
            return None
        return self.groups[0][2].reshape(-1, self.theta.shape[1] + 1)[:, :-1].copy()

    def exp_drive(self, pattern: np.ndarray, posts: np.ndarray) -> np.ndarray:
        """exp(ctx) of pattern[s] at neurons posts[s, ...] (0 at post = K)."""
        width = self.theta.shape[1] + 1
        if len(self.groups) == 1:
            shape = pattern.shape + (1,) * (posts.ndim - 1)
            return self.groups[0][2].take(posts + (pattern * width).reshape(shape))
        out = None
        for lo, bits, table in self.groups:
            key = (pattern >> lo) & ((1 << bits) - 1)
            part = table.take(posts + (key * width).reshape(key.shape + (1,) * (posts.ndim - 1)))
            out = part if out is None else out * part
        return out

    def total(self, pattern: np.ndarray) -> np.ndarray:
        """sum_k exp(ctx_k) of each pattern."""
        if self.partition is not None:
            return self.partition[pattern]
        every = np.arange(self.theta.shape[1])[None, :]
        return np.array([self.exp_drive(p[None], every)[0].sum() for p in pattern])


def _banded_wta(weights: BandedWeights, tables: ContextTables, first: np.ndarray,
                steps: int, rate: float, rng: np.random.Generator) -> np.ndarray:
    """WTA chains on banded weights, exactly: the stencil plus one "far" bucket.

    Per draw, P(post = k) is proportional to exp(w[z, k] + ctx_k). On the
    stencil both factors are gathered from tables (no exp per draw); every
    other neuron has w = ``far`` (plus the row's few extra pairs), so their
    total is exp(far) * (Z(y) - sum over the stencil of exp(ctx) + sum over
    the extra pairs of (exp(delta) - 1) exp(ctx)), with Z(y) =
    sum_k exp(ctx_k) from the pattern table. One uniform per draw picks by
    the inverse CDF, first the stencil row, then the column within it; a
    draw that lands in the far bucket picks its neuron from exp(ctx) off the
    stencil (one more uniform). The context spikes and uniforms of all
    steps are drawn up front.
    """
    st = weights.stencil
    samples, neurons = first.size, tables.theta.shape[0]
    side = 2 * weights.radius + 1
    size = weights.size
    pattern = (rng.random((steps, samples, neurons)) < rate).astype(np.intp) @ (
        1 << np.arange(neurons))
    uniform = rng.random((steps, samples))
    totals = tables.total(pattern.ravel()).reshape(steps, samples)
    every = np.arange(size)[None]
    spikes = np.empty((samples, steps + 1), dtype=np.intp)
    spikes[:, 0] = first
    rows = np.arange(samples)
    block = np.kron(np.eye(side), np.ones((side, 1)))  # (M, side): sums of stencil rows
    for t in range(1, steps + 1):
        z = spikes[:, t - 1]
        posts = st.post[z]
        ectx = tables.exp_drive(pattern[t - 1], posts)  # 0 at off-grid slots (post = K)
        q = weights.exp_values[z]
        q *= ectx
        row_cdf = np.cumsum(q @ block, axis=1)
        q = q.reshape(samples, side, side)
        local = row_cdf[:, -1]
        far = np.maximum(totals[t - 1] - ectx.sum(axis=1), 0.0)
        far[st.covers[z]] = 0.0
        if weights.extra_delta.size:  # off-stencil pairs with w != far
            owner, index = weights.extra_rows(z)
            if owner.size:
                e = tables.exp_drive(pattern[t - 1][owner], weights.extra_post[index][:, None])
                far += np.bincount(owner, weights=weights.extra_factor[index] * e[:, 0],
                                   minlength=samples)
                far = np.maximum(far, 0.0)
        far *= weights.exp_far
        u = uniform[t - 1] * (local + far)
        row = np.minimum((row_cdf <= u[:, None]).sum(axis=1), side - 1)
        in_row = q[rows, row]
        col_cdf = np.cumsum(in_row, axis=1)
        rest = u - (row_cdf[rows, row] - col_cdf[:, -1])
        col = np.minimum((col_cdf <= rest[:, None]).sum(axis=1), side - 1)
        # Rounding can put ``col`` on a dead (zero) slot: take the row's last live one.
        dead = in_row[rows, col] == 0.0
        if dead.any():
            col[dead] = side - 1 - np.argmax(in_row[dead, ::-1] > 0, axis=1)
        spikes[:, t] = posts[rows, row * side + col]
        for s in np.nonzero(u >= local)[0]:
            p = tables.exp_drive(pattern[t - 1, s:s + 1], every)[0]
            p[posts[s][st.valid[z[s]]]] = 0.0
            extra = slice(weights.extra_offsets[z[s]], weights.extra_offsets[z[s] + 1])
            p[weights.extra_post[extra]] *= np.exp(weights.extra_delta[extra])
            c = np.cumsum(p)
            spikes[s, t] = min(int(np.searchsorted(c, rng.random() * c[-1], side="right")),
                               size - 1)
    return spikes


def _banded_input(weights: BandedWeights, v: np.ndarray) -> np.ndarray:
    """v @ W for multi-hot spike vectors v (S, K) on banded weights."""
    st = weights.stencil
    u = np.zeros((v.shape[0], weights.size + 1))  # column K collects off-grid slots
    sample, pre = np.nonzero(v)
    contribution = np.where(st.valid[pre], weights.values[pre] - weights.far, 0.0)
    np.add.at(u, (np.broadcast_to(sample[:, None], contribution.shape), st.post[pre]),
              contribution)
    owner, index = weights.extra_rows(pre)
    np.add.at(u, (sample[owner], weights.extra_post[index]), weights.extra_delta[index])
    return u[:, :-1] + v.sum(axis=1, keepdims=True) * weights.far


def sample_segment(weights: np.ndarray | BandedWeights, grid: StateGrid, theta: np.ndarray,
                   start: np.ndarray, network: NetworkParams, planner: PlannerParams,
                   rng: np.random.Generator,
                   tables: ContextTables | None = None,
                   stopped: np.ndarray | None = None) -> SegmentSamples:
    """Forward-sample S segments of T steps from ``start`` under context ``theta``.

    Args:
        weights: recurrent weights w[pre, post]: a dense (K, K) array
            (two-level inverse CDF over all K per draw) or ``BandedWeights``
            (the same distribution, drawn from the stencil plus a far bucket).
            ``FactorWeights`` (``network.coding: plane_depth``): the plane and
            the depth neuron of each step drawn independently given the last
            state and the context spikes (``factorized.sample_factor_chains``).
        grid: the state-neuron grid.
        theta: (N, K) weights of the active via point's context neurons.
        start: actual tool position (2,); the decoder history starts there too.
        tables: ``ContextTables.build(theta)``, if the caller caches it
            (banded weights build it here when missing; the dense sampler
            then computes exp(ctx) of the patterns it draws).
        stopped: the direction of the step the safety stop halted, when the
            last segment ended in a stop (None otherwise); used only with
            ``planner.start_after_stop: not_ahead`` (``start_neurons``).
    """
    banded = isinstance(weights, BandedWeights)
    start = np.asarray(start, dtype=float).reshape(grid.dim)
    samples, steps = int(planner.samples), int(planner.steps)
    history = len(causal_kernel(network.decode_width)) - 1
    first = start_neurons(grid, start, network, planner, rng, stopped)

    if network.spiking == "wta":
        if isinstance(weights, FactorWeights):
            spikes = sample_factor_chains(weights, theta, first, steps, network.context_rate,
                                          rng)
        elif banded:
            tables = tables if tables is not None else ContextTables.build(theta)
            spikes = _banded_wta(weights, tables, first, steps, network.context_rate, rng)
        else:
            spikes = _dense_wta(np.asarray(weights, dtype=float), theta, first, steps,
                                network.context_rate, grid.n, rng, tables, grid.dim != 2)
        decoded = decode_wta(start, grid.positions[spikes[:, 1:]], network.decode_width)
        return SegmentSamples(decoded=decoded, spikes=spikes)

    length = history + 1 + steps
    sums = np.zeros((samples, length, grid.dim))
    counts = np.zeros((samples, length))
    sums[:, :history + 1] = start
    counts[:, :history + 1] = 1.0
    v = np.zeros((samples, grid.size))
    v[np.arange(samples), first] = 1.0
    for t in range(1, steps + 1):
        recurrent = _banded_input(weights, v) if banded else v @ weights
        u = recurrent + _context_drive(theta, network.context_rate, samples, rng)
        v = (rng.random(u.shape) < 1.0 / (1.0 + np.exp(-u))).astype(float)
        sums[:, history + t] = v @ grid.positions
        counts[:, history + t] = v.sum(axis=1)

    decoded = decode(sums, counts, network.decode_width)[:, history:]
    decoded[:, 0] = start
    return SegmentSamples(decoded=decoded, spikes=None)
