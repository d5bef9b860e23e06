"""State-neuron grid, context neurons and the initial weights of the network."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.factorized import FactorWeights, factor_context, initial_factor_weights
from srnn_drake.core.params import NetworkParams
from srnn_drake.core.weights import BandedWeights, band_radius, stencil, storage_of


@dataclass
class StateGrid:
    """State neurons on a uniform grid: n x n over [-1, 1]^2, or n x n x layers in 3-D.

    2-D: neuron k = row * n + col has preferred position ``positions[k]`` =
    (x_col, y_row). 3-D (``layers`` >= 2): neuron k = (layer * n + row) * n +
    col at (x_col, y_row, z_layer), the depth axis at the plane's spacing,
    centred on the plane: z in [-h, h], h = (layers - 1) * spacing / 2.
    """

    n: int
    layers: int = 0

    def __post_init__(self) -> None:
        if int(self.n) != self.n or self.n < 3:
            raise ConfigError(f"grid size must be an integer >= 3, got {self.n}")
        if int(self.layers) != self.layers or self.layers == 1 or self.layers < 0:
            raise ConfigError(f"grid depth layers must be 0 (2-D) or an integer >= 2, "
                              f"got {self.layers}")
        self.n, self.layers = int(self.n), int(self.layers)
        axis = np.linspace(-1.0, 1.0, self.n)
        if self.layers:
            zs, ys, xs = np.meshgrid(self.depth_axis, axis, axis, indexing="ij")
            self.positions = np.column_stack([xs.ravel(), ys.ravel(), zs.ravel()])
        else:
            xs, ys = np.meshgrid(axis, axis)
            self.positions = np.column_stack([xs.ravel(), ys.ravel()])

    @property
    def dim(self) -> int:
        """2 or 3: the number of coordinates of a position."""
        return 3 if self.layers else 2

    @property
    def dims(self) -> tuple[int, ...]:
        """Neurons along each axis, (x, y) or (x, y, depth)."""
        return (self.n, self.n, self.layers) if self.layers else (self.n, self.n)

    @property
    def shape(self) -> tuple[int, ...]:
        """The grid as an array, slowest axis first: (n, n) or (layers, n, n)."""
        return tuple(reversed(self.dims))

    @property
    def depth_axis(self) -> np.ndarray:
        """Preferred depths of the layers (3-D), centred on 0 at the plane's spacing."""
        return (np.arange(self.layers) - 0.5 * (self.layers - 1)) * self.spacing

    @property
    def lower(self) -> np.ndarray:
        """The smallest preferred coordinate along each axis."""
        return self.positions.min(axis=0)

    @property
    def size(self) -> int:
        """Number of state neurons K = n^2 (2-D) or n^2 * layers (3-D)."""
        return self.n * self.n * (self.layers or 1)

    @property
    def spacing(self) -> float:
        """Distance between neighbouring preferred positions."""
        return 2.0 / (self.n - 1)

    def _indices(self, points: np.ndarray) -> np.ndarray:
        """Per-axis index (..., D) of the nearest neuron of each point (3-D)."""
        counts = np.array(self.dims)
        return np.clip(np.rint((points - self.lower) / self.spacing), 0, counts - 1)

    def flat(self, indices: np.ndarray) -> np.ndarray:
        """Flat neuron index of per-axis indices (..., D) in (x, y[, depth]) order."""
        indices = np.asarray(indices)
        out = indices[..., 1] * self.n + indices[..., 0]
        if self.layers:
            out = out + indices[..., 2] * (self.n * self.n)
        return out.astype(np.intp)

    def nearest(self, points: np.ndarray) -> np.ndarray:
        """Index of the neuron nearest to each point (..., D)."""
        points = np.asarray(points, dtype=float)
        if self.layers:
            return self.flat(self._indices(points))
        cols = np.clip(np.rint((points[..., 0] + 1.0) / self.spacing), 0, self.n - 1)
        rows = np.clip(np.rint((points[..., 1] + 1.0) / self.spacing), 0, self.n - 1)
        return (rows * self.n + cols).astype(np.intp)

    def bilinear(self, point: np.ndarray) -> np.ndarray:
        """(K,) bilinear (trilinear in 3-D) interpolation weights of ``point`` on the grid.

        At most the 2^D neurons of the cell around the point carry weight;
        the weights sum to 1 and their weighted mean of preferred positions
        is the point itself (clipped to the grid), which no single neuron
        is: the unbiased way to encode a position by one spike.
        """
        if self.layers:
            return self._trilinear(point)
        point = np.clip(np.asarray(point, dtype=float).reshape(2), -1.0, 1.0)
        u = (point + 1.0) / self.spacing
        lower = np.minimum(np.floor(u), self.n - 2).astype(int)
        frac = u - lower
        weights = np.zeros(self.size)
        for dr, wr in ((0, 1.0 - frac[1]), (1, frac[1])):
            for dc, wc in ((0, 1.0 - frac[0]), (1, frac[0])):
                weights[(lower[1] + dr) * self.n + lower[0] + dc] += wr * wc
        return weights

    def _trilinear(self, point: np.ndarray) -> np.ndarray:
        counts = np.array(self.dims)
        low, high = self.lower, self.positions.max(axis=0)
        point = np.clip(np.asarray(point, dtype=float).reshape(3), low, high)
        u = (point - low) / self.spacing
        corner = np.minimum(np.floor(u), counts - 2).astype(int)
        frac = u - corner
        weights = np.zeros(self.size)
        for offset in np.ndindex(2, 2, 2):
            share = np.prod([f if o else 1.0 - f for o, f in zip(offset, frac)])
            weights[self.flat(corner + np.array(offset))] += share
        return weights

    def responsibilities(self, points: np.ndarray, width: float,
                         truncation: float | None = None) -> np.ndarray:
        """Normalized Gaussian responsibilities of every neuron for each point.

        Args:
            points: (M, D) positions.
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
        if self.layers:
            counts = np.array(self.dims)
            lo = np.floor((points.min(axis=0) - radius - self.lower) / self.spacing)
            hi = np.ceil((points.max(axis=0) + radius - self.lower) / self.spacing)
            lo = np.clip(lo, 0, counts - 1).astype(int)
            hi = np.clip(hi, 0, counts - 1).astype(int)
            ranges = [np.arange(a, b + 1) for a, b in zip(lo, hi)]
            cols, rows, layers = np.meshgrid(*ranges, indexing="ij")
            cube = np.stack([cols, rows, layers], axis=-1).reshape(-1, 3)
            return np.sort(self.flat(cube))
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


def depth_layers(network: NetworkParams, depth: float) -> int:
    """Neurons along the depth axis: 0 for a 2-D workspace (``depth`` 0), else
    ``network.depth_size`` or the rule round(depth / spacing) + 1 (at least 2)."""
    if depth <= 0.0:
        return 0
    if network.depth_size:
        return int(network.depth_size)
    spacing = 2.0 / (int(network.grid_size) - 1)
    return max(2, int(round(depth / spacing)) + 1)


def make_grid(network: NetworkParams, depth: float = 0.0) -> StateGrid:
    """The state grid of ``network`` in a workspace of ``depth`` (normalized units;
    0: the plane [-1, 1]^2)."""
    return StateGrid(network.grid_size, depth_layers(network, depth))


def recurrent_weights(grid: StateGrid, params: NetworkParams) -> np.ndarray:
    """Initial recurrent weights w[pre, post]: local excitation, far inhibition.

    w_ik = A exp(-|p_i - p_k|^2 / (2 sigma^2)) + c, self-connections included:
    a uniform random-walk prior with small steps in every direction.
    """
    sigma = params.recurrent_width * grid.spacing
    if grid.dim != 2:  # axis by axis: no (K, K, 3) temporary
        d2 = np.zeros((grid.size, grid.size))
        for axis in grid.positions.T:
            d2 += (axis[:, None] - axis[None, :]) ** 2
        d2 *= -1.0 / (2.0 * sigma * sigma)
        np.exp(d2, out=d2)
        d2 *= params.recurrent_gain
        d2 += params.recurrent_offset
        return d2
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


def initial_weights(grid: StateGrid, params: NetworkParams
                    ) -> np.ndarray | BandedWeights | FactorWeights:
    """The initial recurrent weights in the representation ``params`` selects (the
    four blocks of ``network.coding: plane_depth`` on a 3-D grid)."""
    if params.coding == "plane_depth" and grid.dim == 3:
        return initial_factor_weights(grid.n, grid.layers, params)
    if storage_of(params, grid.dim) == "dense":
        return recurrent_weights(grid, params)
    return banded_recurrent_weights(grid, params)


def context_positions(via_point: np.ndarray, params: NetworkParams,
                      rng: np.random.Generator) -> np.ndarray:
    """Positions (N, D) of one via point's context neurons, Gaussian-scattered."""
    via_point = np.asarray(via_point, dtype=float).reshape(-1)
    return via_point + params.context_spread * rng.standard_normal(
        (params.context_neurons, via_point.size))


def context_weights(positions: np.ndarray, grid: StateGrid,
                    params: NetworkParams) -> np.ndarray:
    """Context-to-state weights theta (N, K) from a generalized error distribution.

    theta_jk = B exp(-(|c_j - p_k| / a)^beta): a gradient toward the via point.
    With ``network.coding: plane_depth`` (3-D) the sum of that kernel on each
    population's coordinates (``factorized.factor_context``).
    """
    if params.coding == "plane_depth" and grid.dim == 3:
        return factor_context(positions, grid.positions[:grid.n * grid.n, :2],
                              grid.depth_axis, params)
    d = np.linalg.norm(positions[:, None, :] - grid.positions[None, :, :], axis=-1)
    return params.context_gain * np.exp(-(d / params.context_scale) ** params.context_shape)
