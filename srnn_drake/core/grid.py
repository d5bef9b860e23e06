"""State-neuron grid, context neurons and the initial weights of the network."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.params import NetworkParams
from srnn_drake.core.weights import BandedWeights, band_radius, stencil, storage_of


@dataclass
class StateGrid:
    """n x n state neurons on a uniform grid over [-1, 1]^2.

    Neuron k = row * n + col has preferred position ``positions[k]`` =
    (x_col, y_row).
    """

    n: int

    def __post_init__(self) -> None:
        if int(self.n) != self.n or self.n < 3:
            raise ConfigError(f"grid size must be an integer >= 3, got {self.n}")
        self.n = int(self.n)
        axis = np.linspace(-1.0, 1.0, self.n)
        xs, ys = np.meshgrid(axis, axis)
        self.positions = np.column_stack([xs.ravel(), ys.ravel()])

    @property
    def size(self) -> int:
        """Number of state neurons K = n^2."""
        return self.n * self.n

    @property
    def spacing(self) -> float:
        """Distance between neighbouring preferred positions."""
        return 2.0 / (self.n - 1)

    def nearest(self, points: np.ndarray) -> np.ndarray:
        """Index of the neuron nearest to each point (..., 2)."""
        points = np.asarray(points, dtype=float)
        cols = np.clip(np.rint((points[..., 0] + 1.0) / self.spacing), 0, self.n - 1)
        rows = np.clip(np.rint((points[..., 1] + 1.0) / self.spacing), 0, self.n - 1)
        return (rows * self.n + cols).astype(np.intp)

    def bilinear(self, point: np.ndarray) -> np.ndarray:
        """(K,) bilinear-interpolation weights of ``point`` (2,) on the grid.

        At most the four neurons of the cell around the point carry weight;
        the weights sum to 1 and their weighted mean of preferred positions
        is the point itself (clipped to the grid), which no single neuron
        is: the unbiased way to encode a position by one spike.
        """
        point = np.clip(np.asarray(point, dtype=float).reshape(2), -1.0, 1.0)
        u = (point + 1.0) / self.spacing
        lower = np.minimum(np.floor(u), self.n - 2).astype(int)
        frac = u - lower
        weights = np.zeros(self.size)
        for dr, wr in ((0, 1.0 - frac[1]), (1, frac[1])):
            for dc, wc in ((0, 1.0 - frac[0]), (1, frac[0])):
                weights[(lower[1] + dr) * self.n + lower[0] + dc] += wr * wc
        return weights

    def responsibilities(self, points: np.ndarray, width: float,
                         truncation: float | None = None) -> np.ndarray:
        """Normalized Gaussian responsibilities of every neuron for each point.

        Args:
            points: (M, 2) positions.
            width: Gaussian std in normalized units.
            truncation: if given, responsibilities of neurons farther than
                ``truncation * width`` from the point are set to exactly 0
                (the nearest neuron always keeps its share).

        Returns:
            (M, K) array whose rows sum to 1.
        """
        points = np.atleast_2d(np.asarray(points, dtype=float))
        d2 = ((points[:, None, :] - self.positions[None, :, :]) ** 2).sum(-1)
        logits = -d2 / (2.0 * width * width)
        logits -= logits.max(axis=1, keepdims=True)
        r = np.exp(logits)
        if truncation is not None:
            far = d2 > (truncation * width) ** 2
            far[np.arange(len(points)), self.nearest(points)] = False
            r[far] = 0.0
        return r / r.sum(axis=1, keepdims=True)

    def near(self, points: np.ndarray, radius: float) -> np.ndarray:
        """Sorted indices of the neurons in the bounding box of ``points`` grown by ``radius``.

        Holds every neuron within ``radius`` of any point and each point's
        nearest neuron.
        """
        points = np.atleast_2d(np.asarray(points, dtype=float))
        lo = np.floor((points.min(axis=0) - radius + 1.0) / self.spacing)
        hi = np.ceil((points.max(axis=0) + radius + 1.0) / self.spacing)
        lo = np.clip(lo, 0, self.n - 1).astype(int)
        hi = np.clip(hi, 0, self.n - 1).astype(int)
        cols = np.arange(lo[0], hi[0] + 1)
        rows = np.arange(lo[1], hi[1] + 1)
        return (rows[:, None] * self.n + cols[None, :]).ravel()

    def local_responsibilities(self, points: np.ndarray, width: float, truncation: float,
                               neurons: np.ndarray) -> np.ndarray:
        """``responsibilities(points, width, truncation)[:, neurons]``, on ``neurons`` only.

        ``neurons`` must hold every neuron within ``truncation * width`` of
        the points and their nearest neurons (see :meth:`near`); the result
        then equals the full computation up to the rounding of the row sums.
        """
        points = np.atleast_2d(np.asarray(points, dtype=float))
        positions = self.positions[neurons]
        d2 = ((points[:, None, :] - positions[None, :, :]) ** 2).sum(-1)
        logits = -d2 / (2.0 * width * width)
        logits -= logits.max(axis=1, keepdims=True)
        r = np.exp(logits)
        far = d2 > (truncation * width) ** 2
        nearest = np.searchsorted(neurons, self.nearest(points))
        far[np.arange(len(points)), nearest] = False
        r[far] = 0.0
        return r / r.sum(axis=1, keepdims=True)


def recurrent_weights(grid: StateGrid, params: NetworkParams) -> np.ndarray:
    """Initial recurrent weights w[pre, post]: local excitation, far inhibition.

    w_ik = A exp(-|p_i - p_k|^2 / (2 sigma^2)) + c, self-connections included:
    a uniform random-walk prior with small steps in every direction.
    """
    sigma = params.recurrent_width * grid.spacing
    d2 = ((grid.positions[:, None, :] - grid.positions[None, :, :]) ** 2).sum(-1)
    return params.recurrent_gain * np.exp(-d2 / (2.0 * sigma * sigma)) + params.recurrent_offset


def banded_recurrent_weights(grid: StateGrid, params: NetworkParams) -> BandedWeights:
    """The same initial weights stored banded: the Gaussian on the stencil, c beyond.

    The Gaussian's tail beyond the stencil (below 1e-3 nats with the
    automatic radius, see ``weights.initial_tail``) is dropped.
    """
    radius = band_radius(params)
    offsets = stencil(grid.n, radius).offsets
    d2 = (offsets.astype(float) ** 2).sum(axis=1) * grid.spacing ** 2
    sigma = params.recurrent_width * grid.spacing
    row = params.recurrent_gain * np.exp(-d2 / (2.0 * sigma * sigma)) + params.recurrent_offset
    values = np.where(stencil(grid.n, radius).valid, row[None, :], -np.inf)
    return BandedWeights(grid.n, radius, float(params.recurrent_offset), values)


def initial_weights(grid: StateGrid, params: NetworkParams) -> np.ndarray | BandedWeights:
    """The initial recurrent weights in the representation ``params`` selects."""
    if storage_of(params) == "dense":
        return recurrent_weights(grid, params)
    return banded_recurrent_weights(grid, params)


def context_positions(via_point: np.ndarray, params: NetworkParams,
                      rng: np.random.Generator) -> np.ndarray:
    """Positions (N, 2) of one via point's context neurons, Gaussian-scattered."""
    via_point = np.asarray(via_point, dtype=float).reshape(2)
    return via_point + params.context_spread * rng.standard_normal((params.context_neurons, 2))


def context_weights(positions: np.ndarray, grid: StateGrid,
                    params: NetworkParams) -> np.ndarray:
    """Context-to-state weights theta (N, K) from a generalized error distribution.

    theta_jk = B exp(-(|c_j - p_k| / a)^beta): a gradient toward the via point.
    """
    d = np.linalg.norm(positions[:, None, :] - grid.positions[None, :, :], axis=-1)
    return params.context_gain * np.exp(-(d / params.context_scale) ** params.context_shape)
