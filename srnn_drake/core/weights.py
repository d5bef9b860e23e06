"""Recurrent weights stored as a band of local transitions (docs/scale.md).

The initial weights are a Gaussian of distance plus an offset c, and every
learned change pairs neurons a few grid spacings apart, so w[pre, post]
equals c for every pair farther apart than a few spacings. ``BandedWeights``
stores w only on a square stencil of half-width ``radius`` grid spacings
around each pre-synaptic neuron (a (K, M) array), the constant ``far``
(= c) for all other pairs, and, sparsely, the few learned changes that land
outside the stencil (``extra_*``: e.g. the model's far jumps being
unlearned). Nothing is truncated in the sampler: the far pairs are one exact
"far" bucket (see ``network.py``). The only approximation is the initial
Gaussian's tail beyond the radius (``initial_tail``, <= 1e-3 nats by
default); converting a dense matrix reports what it drops (``dropped``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.factorized import FactorWeights
from srnn_drake.core.params import WEIGHT_STORAGES, NetworkParams

# The auto radius keeps the initial Gaussian's tail beyond the band below this (nats).
TAIL_TOLERANCE = 1e-3


def band_radius(params: NetworkParams) -> int:
    """The stencil's half-width in grid spacings: ``band_radius`` or the automatic one.

    Automatic: the smallest integer R with A exp(-(R + 1)^2 / (2 sigma^2))
    <= 1e-3, sigma = ``recurrent_width`` (spacings), A = ``recurrent_gain``:
    every pair outside the (2R + 1)^2 square is at least R + 1 spacings apart.
    """
    if params.band_radius > 0:
        return math.ceil(params.band_radius)
    gain = abs(params.recurrent_gain)
    if gain <= TAIL_TOLERANCE:
        return 1
    reach = params.recurrent_width * math.sqrt(2.0 * math.log(gain / TAIL_TOLERANCE))
    return max(1, math.ceil(reach) - 1)


def storage_of(params: NetworkParams, dim: int = 2) -> str:
    """"dense" or "banded": the representation ``params.weight_storage`` selects.

    "auto" is "banded" when the stencil ((2R + 1)^2 slots per neuron) is
    smaller than the grid (K neurons), else "dense" (on small grids the
    dense sampler is as fast and the dense matrix as small). In 3-D
    (``dim`` 3) "auto" is always "dense": the stencil of today's kernel,
    (2R + 1)^3 = 17^3 = 4913 slots, exceeds every 3-D grid up to 17^3 neurons,
    and banded weights are 2-D only in this version (docs/threed.md).
    """
    if params.weight_storage not in WEIGHT_STORAGES:
        raise ConfigError(f"network.weight_storage must be one of {list(WEIGHT_STORAGES)}, "
                          f"got {params.weight_storage!r}")
    if dim != 2:
        if params.weight_storage == "banded":
            raise ConfigError("network.weight_storage: banded is 2-D only in this version; "
                              "a 3-D workspace needs 'auto' or 'dense'")
        return "dense"
    if params.weight_storage != "auto":
        return params.weight_storage
    side = 2 * band_radius(params) + 1
    return "banded" if side * side < params.grid_size ** 2 else "dense"


def as_storage(weights: np.ndarray | BandedWeights, params: NetworkParams,
               dim: int = 2) -> np.ndarray | BandedWeights:
    """``weights`` in the representation ``params`` selects (a copy when converted)."""
    want = storage_of(params, dim)
    if want == "dense":
        return weights.dense() if isinstance(weights, BandedWeights) else weights
    if isinstance(weights, BandedWeights):
        radius = band_radius(params)
        if weights.radius == radius:
            return weights
        return BandedWeights.from_dense(weights.dense(), weights.n, radius)
    return BandedWeights.from_dense(np.asarray(weights), params.grid_size, band_radius(params))


@dataclass(frozen=True)
class Stencil:
    """Index tables shared by every ``BandedWeights`` of one (n, radius).

    Attributes:
        offsets: (M, 2) (d_row, d_col) of the stencil: the square
            |d_row|, |d_col| <= radius in row-major order, M = (2R + 1)^2.
        post: (K, M) post-synaptic neuron of each slot; K (one past the last
            neuron) where the slot is off the grid.
        valid: (K, M) True where the slot's post neuron is on the grid.
        slot: (2R+1, 2R+1) slot of an offset (d_row + R, d_col + R), -1 outside.
        covers: (K,) True where the stencil holds every neuron of the grid.
    """

    n: int
    radius: int
    offsets: np.ndarray
    post: np.ndarray
    valid: np.ndarray
    slot: np.ndarray
    covers: np.ndarray

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in (self.offsets, self.post, self.valid, self.slot,
                                      self.covers))


@lru_cache(maxsize=8)
def stencil(n: int, radius: int) -> Stencil:
    """The (cached, read-only) stencil of an n x n grid."""
    r = np.arange(-radius, radius + 1)
    dr, dc = np.meshgrid(r, r, indexing="ij")
    offsets = np.column_stack([dr.ravel(), dc.ravel()])
    slot = np.arange(len(offsets)).reshape(dr.shape)
    rows, cols = np.divmod(np.arange(n * n), n)
    post_rows = rows[:, None] + offsets[None, :, 0]
    post_cols = cols[:, None] + offsets[None, :, 1]
    valid = (post_rows >= 0) & (post_rows < n) & (post_cols >= 0) & (post_cols < n)
    post = np.where(valid, post_rows * n + post_cols, n * n).astype(np.intp)
    covers = valid.sum(axis=1) == n * n
    for array in (offsets, post, valid, slot, covers):
        array.flags.writeable = False
    return Stencil(n, radius, offsets, post, valid, slot, covers)


# exp_values are exp(values - reference); the reference moves when a weight
# would come within this many nats of overflowing.
_EXP_HEADROOM = 600.0


@dataclass
class BandedWeights:
    """w[pre, post] on a square stencil around each pre neuron; ``far`` elsewhere.

    Attributes:
        values: (K, M) weights of the stencil's slots; -inf where off-grid
            (those pairs do not exist), so a row is directly a log-weight.
        far: the weight of every on-grid pair outside the stencil, except...
        extra_pre, extra_post, extra_delta: ...the unique pairs outside the
            stencil whose weight is far + extra_delta (sorted by pre, post).
        dropped: summed |w - far| that ``from_dense`` left out (below 1e-3 each).
        exp_values: exp(values - reference), kept in step with ``values``
            for the sampler (0 off-grid); ``exp_far`` = exp(far - reference).
    """

    n: int
    radius: int
    far: float
    values: np.ndarray
    dropped: float = 0.0
    extra_pre: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    extra_post: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.intp))
    extra_delta: np.ndarray = field(default_factory=lambda: np.zeros(0))
    _stencil: Stencil = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._stencil = stencil(self.n, self.radius)
        if self.values.shape != self._stencil.post.shape:
            raise ValueError(f"banded values of shape {self.values.shape}, expected "
                             f"{self._stencil.post.shape} for n={self.n}, radius={self.radius}")
        self.extra_pre = np.asarray(self.extra_pre, dtype=np.intp)
        self.extra_post = np.asarray(self.extra_post, dtype=np.intp)
        self.extra_delta = np.asarray(self.extra_delta, dtype=float)
        self._refresh_exp()
        self._index_extras()

    def _refresh_exp(self) -> None:
        finite = self.values[self._stencil.valid]
        self.reference = float(max(finite.max(initial=self.far), self.far))
        self.exp_values = np.exp(self.values - self.reference)
        self.exp_far = float(np.exp(self.far - self.reference))

    def _index_extras(self) -> None:
        """Row offsets of the extra pairs: row k holds entries offsets[k]:offsets[k + 1]."""
        counts = np.bincount(self.extra_pre, minlength=self.size)
        self.extra_offsets = np.concatenate([[0], np.cumsum(counts)])
        self.extra_factor = np.expm1(self.extra_delta)  # exp(w - far) - 1

    @property
    def stencil(self) -> Stencil:
        return self._stencil

    @property
    def size(self) -> int:
        return self.n * self.n

    @property
    def shape(self) -> tuple[int, int]:
        """The shape of the dense matrix this represents."""
        return (self.size, self.size)

    @property
    def nbytes(self) -> int:
        """Bytes of this copy (the shared stencil is counted in ``stencil.nbytes``)."""
        return (self.values.nbytes + self.exp_values.nbytes + self.extra_pre.nbytes
                + self.extra_post.nbytes + 2 * self.extra_delta.nbytes
                + self.extra_offsets.nbytes)

    def copy(self) -> BandedWeights:
        return BandedWeights(self.n, self.radius, self.far, self.values.copy(), self.dropped,
                             self.extra_pre.copy(), self.extra_post.copy(),
                             self.extra_delta.copy())

    def __copy__(self) -> BandedWeights:
        return self.copy()

    def __deepcopy__(self, memo: dict) -> BandedWeights:
        return self.copy()

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, BandedWeights) and self.n == other.n
                and self.radius == other.radius and self.far == other.far
                and np.array_equal(self.values, other.values)
                and np.array_equal(self.extra_pre, other.extra_pre)
                and np.array_equal(self.extra_post, other.extra_post)
                and np.array_equal(self.extra_delta, other.extra_delta))

    @classmethod
    def from_dense(cls, dense: np.ndarray, n: int, radius: int,
                   tolerance: float = TAIL_TOLERANCE) -> BandedWeights:
        """The band of a dense (K, K) matrix; ``far`` is the median outside the band.

        Pairs outside the band with |w - far| > ``tolerance`` become extra
        pairs; ``dropped`` is the summed |w - far| of the rest.
        """
        s = stencil(n, radius)
        rows = np.broadcast_to(np.arange(n * n)[:, None], s.post.shape)
        values = np.full(s.post.shape, -np.inf)
        values[s.valid] = dense[rows[s.valid], s.post[s.valid]]
        outside = np.ones(dense.shape, dtype=bool)
        outside[rows[s.valid], s.post[s.valid]] = False
        rest = dense[outside]
        far = float(np.median(rest)) if rest.size else 0.0
        big = outside & (np.abs(dense - far) > tolerance)
        dropped = float(np.abs(rest - far).sum() - np.abs(dense[big] - far).sum())
        pre, post = np.nonzero(big)
        return cls(n, radius, far, values, max(dropped, 0.0), pre, post, dense[pre, post] - far)

    def dense(self) -> np.ndarray:
        """The (K, K) matrix (for tests and small grids)."""
        out = np.full(self.shape, self.far)
        rows = np.broadcast_to(np.arange(self.size)[:, None], self.values.shape)
        valid = self._stencil.valid
        out[rows[valid], self._stencil.post[valid]] = self.values[valid]
        out[self.extra_pre, self.extra_post] += self.extra_delta
        return out

    def slots(self, pre: np.ndarray, post: np.ndarray) -> np.ndarray:
        """Stencil slot of each (pre, post) pair; -1 where it lies outside the band."""
        n, radius = self.n, self.radius
        d_row = post // n - pre // n
        d_col = post % n - pre % n
        inside = (np.abs(d_row) <= radius) & (np.abs(d_col) <= radius)
        out = np.full(pre.shape, -1, dtype=np.intp)
        out[inside] = self._stencil.slot[d_row[inside] + radius, d_col[inside] + radius]
        return out

    def add(self, pre: np.ndarray, post: np.ndarray, delta: np.ndarray) -> float:
        """Add unique (pre, post) deltas in place; returns the |delta| stored as extra pairs."""
        slot = self.slots(pre, post)
        inside = slot >= 0
        rows, cols = pre[inside], slot[inside]
        self.values[rows, cols] += delta[inside]
        if rows.size and self.values[rows, cols].max() > self.reference + _EXP_HEADROOM:
            self._refresh_exp()
        else:
            self.exp_values[rows, cols] = np.exp(self.values[rows, cols] - self.reference)
        if inside.all():
            return 0.0
        outside = ~inside
        keys = np.concatenate([self.extra_pre * self.size + self.extra_post,
                               pre[outside].astype(np.intp) * self.size + post[outside]])
        unique, inverse = np.unique(keys, return_inverse=True)
        sums = np.bincount(inverse, weights=np.concatenate([self.extra_delta, delta[outside]]))
        self.extra_pre, self.extra_post = np.divmod(unique, self.size)
        self.extra_delta = sums
        self._index_extras()
        return float(np.abs(delta[outside]).sum())

    def extra_rows(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(which entry of ``z``, index into the extra arrays) of every extra pair of rows z."""
        starts, ends = self.extra_offsets[z], self.extra_offsets[z + 1]
        counts = ends - starts
        owner = np.repeat(np.arange(z.size), counts)
        index = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts) \
            + np.repeat(starts, counts)
        return owner, index

    def incoming_sum(self) -> np.ndarray:
        """Sum over pre of w[pre, k] - far for each post neuron k, (K,)."""
        valid = self._stencil.valid
        return (np.bincount(self._stencil.post[valid], weights=self.values[valid] - self.far,
                            minlength=self.size)
                + np.bincount(self.extra_post, weights=self.extra_delta, minlength=self.size))

    def finite(self) -> bool:
        """True when every on-grid weight (and ``far``) is finite."""
        return bool(np.isfinite(self.far) and np.all(np.isfinite(self.values[self._stencil.valid]))
                    and np.all(np.isfinite(self.extra_delta)))


def initial_tail(params: NetworkParams, radius: int) -> float:
    """Largest initial weight minus c outside the band, A exp(-(R + 1)^2 / (2 sigma^2)), nats."""
    return float(abs(params.recurrent_gain)
                 * math.exp(-(radius + 1) ** 2 / (2.0 * params.recurrent_width ** 2)))


def incoming_mean_change(final, initial) -> np.ndarray:
    """Mean change of each neuron's incoming weights, (K,), for any representation."""
    if isinstance(final, FactorWeights):
        return final.incoming_mean_change(initial)
    if isinstance(final, BandedWeights):
        if not isinstance(initial, BandedWeights):
            raise TypeError("final and initial weights must have the same representation")
        k = final.size
        return (final.incoming_sum() - initial.incoming_sum()
                + k * (final.far - initial.far)) / k
    return (np.asarray(final) - np.asarray(initial)).mean(axis=0)


def memory_bytes(weights) -> int:
    """Bytes of one copy of the weights (a banded copy excludes its shared stencil)."""
    return int(weights.nbytes)
