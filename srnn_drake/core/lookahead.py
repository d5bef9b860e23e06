"""Plans that look ahead: the network's plan distribution sampled with backward messages.

The paper writes the distribution of a plan as p(k_1:H) ∝ prod_t T(k_t | k_t-1) phi(k_t)
(its Eq. 1): T the recurrent transitions, phi the task factor of the active via
point's context neurons. The forward sampler draws each step from T phi
normalised locally, so a chain cannot see that a pocket is a dead end. Under
winner-take-all spiking the state is one neuron per step, and the same
distribution is sampled exactly with backward messages:

    beta_H = phi_H,   beta_t = phi_t * (T beta_t+1),   k_t ~ T(. | k_t-1) beta_t(.)

over a horizon of H steps, of which the first T are the segment (a receding
horizon). Taken literally the task factor wins over every transition cost
(reaching the via point early earns far more nats than a long jump costs), so
T keeps only transitions within ``cutoff`` grid spacings, phi is tempered
(phi^a per step, the last state counted for another horizon), the via point's
goal neurons absorb (every step short of the goal costs), and no plan step is
longer than the forward sampler's longest in free space. Obstacles enter only
through the learned weights: strongly inhibited neurons are closed (the veto),
weaker learned changes are clipped at the task pull of one transition. Every
constant has a rule (``core/lookahead_rules.py``); nothing here reads obstacle geometry.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np

from srnn_drake.core.factorized import FactorWeights, block_indices
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.decoding import SegmentSamples, decode_wta
from srnn_drake.core.start import start_neurons
from srnn_drake.core.params import NetworkParams, PlannerParams
from srnn_drake.core.rejection import regions
from srnn_drake.core.weights import BandedWeights, stencil

# Transitions whose prior log-probability relative to staying put is below
# this are cut (nats; exp(-10) = 5e-5 per neuron): ``transition_cutoff``.
CUTOFF_NATS = 10.0
# Grids up to this many neurons pass messages through a dense matrix (measured
# faster than the stencil at 15 x 15, ten times slower at 30 x 30).
DENSE_MESSAGES = 400
# Backward messages are rescaled at least this often (steps).
_RESCALE = 16


def transition_cutoff(network: NetworkParams) -> float:
    """Radius (grid spacings) of the transitions the lookahead keeps.

    The prior's log-odds of a jump of d spacings against staying put is
    -A (1 - exp(-d^2 / (2 sigma^2))); the cutoff is the d where it reaches
    -``CUTOFF_NATS`` (at A = 16, sigma = 2: 2.8 spacings), at least one spacing.
    A gain too small to reach it keeps the whole kernel out to 3 sigma.
    """
    gain, sigma = float(network.recurrent_gain), float(network.recurrent_width)
    if gain <= CUTOFF_NATS:
        return max(1.0, 3.0 * sigma)
    return max(1.0, sigma * math.sqrt(-2.0 * math.log(1.0 - CUTOFF_NATS / gain)))


def task_log_factor(theta: np.ndarray, rate: float) -> np.ndarray:
    """log E[exp(theta^T y)] per state neuron, y_j ~ Bernoulli(rate) independently, (K,).

    = sum_j log(1 - r + r exp(theta_jk)): the context drive's expected factor.
    """
    return np.log1p(rate * np.expm1(theta)).sum(axis=0)


@dataclass
class Transitions:
    """The truncated recurrent transitions, one stencil row per pre-synaptic neuron.

    Attributes:
        post: (K, M) post neuron of each slot; K (one past the last) where the
            slot is off the grid or vetoed.
        prob: (K, M) T(post | pre), rows summing to 1, 0 on dead slots.
    """

    post: np.ndarray
    prob: np.ndarray

    @cached_property
    def matrix(self) -> np.ndarray | None:
        """The dense (K, K) T on grids up to ``DENSE_MESSAGES`` neurons (a BLAS
        mat-vec per message step beats the gather there), else None."""
        size = self.post.shape[0]
        if size > DENSE_MESSAGES:
            return None
        out = np.zeros((size, size + 1))
        np.put_along_axis(out, self.post, self.prob, axis=1)
        return np.ascontiguousarray(out[:, :size])

    @cached_property
    def last_live(self) -> np.ndarray:
        """(K,) the last slot of each row with a positive probability."""
        return self.prob.shape[1] - 1 - np.argmax(self.prob[:, ::-1] > 0, axis=1)

    def apply(self, beta: np.ndarray) -> np.ndarray:
        """(T beta)(k) = sum_k' T(k' | k) beta(k') for beta (K,)."""
        if self.matrix is not None:
            return self.matrix @ beta
        return np.einsum("ij,ij->i", self.prob, np.append(beta, 0.0).take(self.post))


def _offsets(cutoff: float, dim: int = 2) -> tuple[int, np.ndarray]:
    """Stencil radius and the mask of its offsets within ``cutoff`` spacings."""
    radius = max(1, int(math.floor(cutoff + 1e-9)))
    r = np.arange(-radius, radius + 1)
    if dim != 2:
        axes = np.meshgrid(*(r,) * dim, indexing="ij")
        return radius, (sum(a ** 2 for a in axes)).ravel() <= cutoff * cutoff + 1e-9
    d_row, d_col = np.meshgrid(r, r, indexing="ij")
    return radius, (d_row ** 2 + d_col ** 2).ravel() <= cutoff * cutoff + 1e-9


def grid_stencil(grid: StateGrid, radius: int) -> tuple[np.ndarray, np.ndarray]:
    """(post, valid), each (K, M): the cube of half-width ``radius`` around every neuron
    of ``grid`` in row-major (d_layer, d_row, d_col) order; post is K off the grid.
    2-D: ``weights.stencil``'s tables. Cached, read-only."""
    if grid.dim == 2:
        st = stencil(grid.n, radius)
        return st.post, st.valid
    return _cube_stencil(grid.n, grid.layers, radius)


@lru_cache(maxsize=8)
def _cube_stencil(n: int, layers: int, radius: int) -> tuple[np.ndarray, np.ndarray]:
    grid = StateGrid(n, layers)
    r = np.arange(-radius, radius + 1)
    axes = np.meshgrid(*(r,) * 3, indexing="ij")  # d_layer, d_row, d_col
    offsets = np.column_stack([a.ravel() for a in axes[::-1]])  # (d_col, d_row, d_layer)
    index = np.column_stack(np.unravel_index(np.arange(grid.size), grid.shape)[::-1])
    target = index[:, None, :] + offsets[None, :, :]
    valid = np.all((target >= 0) & (target < np.array(grid.dims)), axis=2)
    post = np.where(valid, grid.flat(np.where(valid[..., None], target, 0)), grid.size)
    post = post.astype(np.intp)
    for array in (post, valid):
        array.flags.writeable = False
    return post, valid


@lru_cache(maxsize=8)
def _kept_flat(n: int, layers: int, radius: int, cutoff: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices pre * K + post of a 3-D grid's kept stencil slots (off-grid slots
    point at pre * K + K - 1) and the mask of the off-grid ones, (K, M') each."""
    grid = StateGrid(n, layers)
    _, keep = _offsets(cutoff, 3)
    post = grid_stencil(grid, radius)[0][:, keep]
    size = grid.size
    flat = np.arange(size)[:, None] * size + np.minimum(post, size - 1)
    dead = post >= size
    for array in (flat, dead):
        array.flags.writeable = False
    return flat, dead


@lru_cache(maxsize=8)
def _factor_flat(n: int, layers: int, radius: int, cutoff: float) -> tuple[np.ndarray, ...]:
    """``factorized.block_indices`` of a 3-D grid's kept stencil (read-only)."""
    _, keep = _offsets(cutoff, 3)
    indices = block_indices(n * n, grid_stencil(StateGrid(n, layers), radius)[0][:, keep])
    for array in indices:
        array.flags.writeable = False
    return indices


def stencil_values(weights: np.ndarray | BandedWeights, grid: StateGrid,
                   radius: int) -> np.ndarray:
    """w[pre, post] on the square stencil of ``radius`` around every pre neuron, (K, M).

    Off-grid slots hold -inf. Banded weights with a band at least as wide are
    read from their own slots; narrower ones through their dense matrix.
    """
    n = grid.n
    if grid.dim != 2:
        post, valid = grid_stencil(grid, radius)
        pre = np.broadcast_to(np.arange(grid.size)[:, None], post.shape)
        values = np.asarray(weights)[pre, np.minimum(post, grid.size - 1)]
        return np.where(valid, values, -np.inf)
    st = stencil(n, radius)
    pre = np.broadcast_to(np.arange(n * n)[:, None], st.post.shape)
    if isinstance(weights, BandedWeights) and weights.radius >= radius:
        # Extra pairs lie outside the band, so outside this stencil too.
        r = weights.radius
        inner = weights.stencil.slot[r - radius:r + radius + 1, r - radius:r + radius + 1]
        values = weights.values[:, inner.ravel()]
    else:
        dense = weights.dense() if isinstance(weights, BandedWeights) else np.asarray(weights)
        values = dense[pre, np.minimum(st.post, n * n - 1)]
    return np.where(st.valid, values, -np.inf)


def kept_stencil(weights: np.ndarray | BandedWeights | FactorWeights, grid: StateGrid,
                 cutoff: float) -> tuple[np.ndarray, np.ndarray]:
    """(post, w) of the transitions within ``cutoff`` spacings, each (K, M'); post is K
    and w -inf on off-grid slots; the centre (staying put) is slot M' // 2.
    ``FactorWeights``: w of the joint state (a, b) -> (a', b'), the sum of the four
    blocks, so the messages run on the joint state exactly as on the full grid."""
    radius, keep = _offsets(cutoff, grid.dim)
    post = grid_stencil(grid, radius)[0][:, keep]
    if isinstance(weights, FactorWeights):  # the joint state's transitions, from the blocks
        return post, weights.gather(_factor_flat(grid.n, grid.layers, radius, cutoff))
    if grid.dim != 2:  # dense weights: gather the kept slots only, by flat index
        flat, dead = _kept_flat(grid.n, grid.layers, radius, cutoff)
        values = np.ravel(np.asarray(weights)).take(flat)
        values[dead] = -np.inf
        return post, values
    return post, stencil_values(weights, grid, radius)[:, keep]


def normalised(post: np.ndarray, values: np.ndarray, vetoed: np.ndarray | None = None,
               goal: np.ndarray | None = None) -> Transitions:
    """T(k' | k) = softmax over the kept k' of w[k, k'] (the recurrent part only).

    ``vetoed`` (K,) bool: neurons no transition may enter (a neuron whose
    every kept neighbour is vetoed may still stay where it is). ``goal`` (K,)
    bool: absorbing neurons, which only stay where they are (a reached via
    point stays reached).
    """
    size, centre = post.shape[0], post.shape[1] // 2
    closed = np.zeros(post.shape, dtype=bool)
    if vetoed is not None and vetoed.any():
        closed = np.append(vetoed, True)[post]
        closed[closed.all(axis=1), centre] = False
    if goal is not None and goal.any():
        closed[goal] = True
        closed[goal, centre] = False
    values = np.where(closed, -np.inf, values)
    values = values - values.max(axis=1, keepdims=True)
    prob = np.exp(values)
    prob /= prob.sum(axis=1, keepdims=True)
    return Transitions(np.where(prob > 0.0, post, size), prob)


def goal_neurons(grid: StateGrid, via_point: np.ndarray, tolerance: float) -> np.ndarray:
    """(K,) bool: the neurons within ``tolerance`` of the via point, or its nearest one."""
    goal = np.linalg.norm(grid.positions - np.asarray(via_point, dtype=float), axis=1) \
        < tolerance
    goal[grid.nearest(np.asarray(via_point, dtype=float))] = True
    return goal


def transitions(weights: np.ndarray | BandedWeights, grid: StateGrid, cutoff: float,
                vetoed: np.ndarray | None = None,
                goal: np.ndarray | None = None) -> Transitions:
    """The truncated, normalised transitions of ``weights`` (``normalised``)."""
    return normalised(*kept_stencil(weights, grid, cutoff), vetoed, goal)


def backward_messages(table: Transitions, log_phi: np.ndarray, horizon: int, steps: int,
                      temperature: float, hold: int = 0,
                      goal: np.ndarray | None = None) -> np.ndarray:
    """beta_1..beta_steps of the tempered chain over ``horizon`` steps, (steps, K).

    beta_H = phi^(a (1 + hold)) (the last state counted ``hold`` more steps),
    beta_t = phi^a * (T beta_t+1), rescaled to a maximum of 1 every
    ``_RESCALE`` steps and at the end (the scale cancels in every draw).
    phi is taken relative to its maximum, and ``goal`` neurons (absorbing in
    ``table``) earn that maximum: every step spent short of the goal costs.
    """
    centred = log_phi - log_phi.max()
    if goal is not None:
        centred[goal] = 0.0
    phi = np.exp(temperature * centred)
    beta = np.exp(temperature * (1 + hold) * centred)
    kept = np.empty((steps, phi.size))
    if horizon <= steps:
        kept[horizon - 1] = beta
    for t in range(horizon - 1, 0, -1):  # beta_t from beta_t+1, t = H-1 .. 1
        beta = phi * table.apply(beta)
        if t % _RESCALE == 0 or t <= steps:
            beta /= beta.max()
        if t <= steps:
            kept[t - 1] = beta
    return kept


def sample_chains(table: Transitions, beta: np.ndarray, first: np.ndarray,
                  rng: np.random.Generator) -> np.ndarray:
    """Spike chains (S, steps + 1) from ``first``: k_t ~ T(. | k_t-1) beta_t(.).

    One uniform per draw, by the inverse CDF over the pre neuron's stencil row.
    """
    steps = beta.shape[0]
    padded = np.pad(beta, ((0, 0), (0, 1)))  # beta of the dead slot (index K) is 0
    uniform = rng.random((steps, first.size))
    spikes = np.empty((first.size, steps + 1), dtype=np.intp)
    spikes[:, 0] = first
    rows = np.arange(first.size)
    for t in range(steps):
        z = spikes[:, t]
        posts = table.post.take(z, axis=0)
        cdf = (table.prob.take(z, axis=0) * padded[t].take(posts)).cumsum(axis=1)
        pick = (cdf <= (uniform[t] * cdf[:, -1])[:, None]).sum(axis=1)
        np.minimum(pick, table.last_live.take(z), out=pick)  # u * total rounded up to total
        spikes[:, t + 1] = posts[rows, pick]
    return spikes


def forward_marginals(table: Transitions, beta: np.ndarray, first: int) -> np.ndarray:
    """P(k_t = k) for t = 0..steps of the chains ``sample_chains`` draws, (steps + 1, K)."""
    steps, size = beta.shape
    out = np.zeros((steps + 1, size))
    out[0, first] = 1.0
    for t in range(steps):
        q = table.prob * np.append(beta[t], 0.0)[table.post]
        q /= q.sum(axis=1, keepdims=True)
        flow = np.zeros(size + 1)
        np.add.at(flow, table.post, out[t][:, None] * q)
        out[t + 1] = flow[:size]
    return out


def learned_change(values: np.ndarray, prior: np.ndarray, post: np.ndarray,
                   size: int) -> np.ndarray:
    """Mean learned change of each neuron's incoming transitions, (K,) nats.

    ``values``, ``prior``: (K, M) stencil weights now and untrained; the mean
    runs over the pre neurons whose kept stencil holds the neuron.
    """
    live = post < size
    total = np.bincount(post[live], weights=values[live] - prior[live], minlength=size)
    count = np.bincount(post[live], minlength=size)
    return total / np.maximum(count, 1)


def veto_mask(change: np.ndarray, fraction: float, arm: float,
              n: int | tuple[int, ...] | None = None) -> np.ndarray:
    """(K,) bool: neurons whose learned change is at most ``fraction`` of the most
    negative one, once that is below ``-arm`` nats; none otherwise.

    With ``n`` (the grid's side, or its array shape ``StateGrid.shape``) the
    most negative change is taken per region: each 8- (26- in 3-D) connected
    region of neurons below ``-arm`` is closed down to ``fraction`` of its own
    deepest change, so a second obstacle learned less
    deeply than the first is closed too.
    """
    lowest = float(change.min())
    if fraction <= 0 or not lowest < -arm:
        return np.zeros(change.size, dtype=bool)
    if n is None:
        return change <= fraction * lowest
    out = np.zeros(change.size, dtype=bool)
    for region in regions(change < -arm, n):
        out[region] = change[region] <= fraction * change[region].min()
    return out


def task_pull(log_phi: np.ndarray, post: np.ndarray, temperature: float,
              horizon: int) -> float:
    """The most the tempered task factor pays for one kept transition over the
    horizon: a H max(log phi(k') - log phi(k)), nats (the veto's arming level)."""
    padded = np.append(log_phi, -np.inf)[post]
    return float(temperature * horizon * (padded.max(axis=1) - log_phi).max())


def sample_lookahead(table: Transitions, beta: np.ndarray, grid: StateGrid,
                     start: np.ndarray, network: NetworkParams, planner: PlannerParams,
                     rng: np.random.Generator,
                     stopped: np.ndarray | None = None) -> SegmentSamples:
    """S samples of one segment from the messages ``beta``: start neurons as the
    forward sampler picks them (``start.start_neurons``), chains, decoding."""
    start = np.asarray(start, dtype=float).reshape(grid.dim)
    first = start_neurons(grid, start, network, planner, rng, stopped)
    spikes = sample_chains(table, beta, first, rng)
    decoded = decode_wta(start, grid.positions[spikes[:, 1:]], network.decode_width)
    return SegmentSamples(decoded=decoded, spikes=spikes)


def cap_steps(positions: np.ndarray, cap: float, ramp: int = 0) -> None:
    """Shorten every step of a plan (T + 1, 2) to at most ``cap`` (in place): a capped
    row starts the next step, which then heads for the row it was planned to reach.
    With ``ramp`` > 0 the cap of step t grows linearly, cap min(1, t / ramp): a plan
    that starts from rest."""
    for t in range(1, len(positions)):
        limit = cap * min(1.0, t / ramp) if ramp > 0 else cap
        step = positions[t] - positions[t - 1]
        length = float(np.hypot(*step)) if step.size == 2 else float(np.linalg.norm(step))
        if length > limit:
            positions[t] = positions[t - 1] + step * (limit / length)
