"""The lookahead planner's constants, each from a rule stated before measuring.

The cutoff, speed, horizon, step cap and temperature of ``core/lookahead.py``
(``lookahead_rules``): the network's free-space crossing of a via-point edge
measured with the forward sampler and matched by the lookahead, so the two
planners move at the same free-space speed. ``cached_rules`` computes them once
per process for each distinct network and task.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from srnn_drake.core.grid import StateGrid, context_weights, initial_weights
from srnn_drake.core.lookahead import (backward_messages, cap_steps, goal_neurons,
                                       sample_lookahead, task_log_factor, transition_cutoff,
                                       transitions)
from srnn_drake.core.decoding import SegmentSamples, plan_from_samples
from srnn_drake.core.network import sample_segment
from srnn_drake.core.params import NetworkParams, PlannerParams


def edge_steps(sample: Callable[[np.ndarray, np.random.Generator], SegmentSamples],
               planner: PlannerParams, start: np.ndarray, via: np.ndarray,
               tolerance: float, cap: float | None = None) -> tuple[float, float]:
    """Mean network steps to cross a free edge from ``start`` to within ``tolerance``
    of ``via``, and the longest plan step taken (units), segment by segment, each
    plan (its steps capped at ``cap``) executed exactly and the next made from its
    end (the receding horizon without physics): ``_SPEED_TRIPS`` trips from
    ``sample(position, rng)``, one fixed seed (a property of the network)."""
    rng = np.random.default_rng(0)
    limit = _TRIP_SEGMENTS * planner.steps
    total, longest = 0, 0.0
    for _ in range(_SPEED_TRIPS):
        position, taken = np.asarray(start, dtype=float), 0
        while taken < limit:
            plan, _ = plan_from_samples(sample(position, rng), planner)
            if cap is not None:
                cap_steps(plan.positions, cap)
            longest = max(longest, float(np.linalg.norm(np.diff(plan.positions, axis=0),
                                                        axis=1).max()))
            near = np.linalg.norm(plan.positions[1:] - via, axis=1) < tolerance
            if near.any():
                taken += int(np.argmax(near)) + 1
                break
            taken += planner.steps
            position = plan.positions[-1]
        total += min(taken, limit)
    return total / _SPEED_TRIPS, longest


@dataclass(frozen=True)
class LookaheadRules:
    """The lookahead's constants, each from its rule (see ``lookahead_rules``).

    Attributes:
        cutoff: transition radius, grid spacings.
        horizon: lookahead steps H.
        temperature: a of phi^a.
        speed: the forward sampler's free-space plan speed (units / step),
            which both the horizon and the temperature are set from.
        edge: the longest via-point edge (units) the horizon covers.
        max_step: the longest step of the forward sampler's free-space plans
            (units): no lookahead plan steps farther (``cap_steps``).
    """

    cutoff: float
    horizon: int
    temperature: float
    speed: float
    edge: float
    max_step: float


#: Half the perimeter of the board's [-1, 1] square (normalized units), the
#: detour of ``horizon_rule: board``.
BOARD_HALF_PERIMETER = 4.0
# The temperature's bisection bracket (log10 a) and iterations.
_TEMPER_RANGE = (-3.0, 0.0)
_TEMPER_ITERATIONS = 10
# Free-edge trips per speed measurement, and the segments a trip may take.
_SPEED_TRIPS = 8
_TRIP_SEGMENTS = 40


def longest_edge(via_points: np.ndarray) -> float:
    """The longest edge of the via-point loop (units); 2 (the square's side) for one point."""
    via = np.asarray(via_points, dtype=float)
    via = via.reshape(-1, via.shape[-1])
    if len(via) < 2:
        return 2.0
    return float(np.linalg.norm(via - np.roll(via, -1, axis=0), axis=1).max())


def calibration_edge(grid: StateGrid, edge: float) -> tuple[np.ndarray, np.ndarray]:
    """Start and via point of the free-space calibration: ``edge`` apart (at most
    0.95 of the square's side) along the x axis through the centre."""
    half = 0.5 * min(edge, 0.95 * 2.0)
    start, via = np.zeros(grid.dim), np.zeros(grid.dim)
    start[0], via[0] = -half, half
    return start, via


@dataclass
class FreeEdge:
    """The free-space calibration: the untrained network crossing one straight edge."""

    network: NetworkParams
    planner: PlannerParams
    edge: float
    tolerance: float
    cutoff: float
    grid: StateGrid | None = None  # None: the network's 2-D grid

    def __post_init__(self) -> None:
        self.grid = self.grid or StateGrid(self.network.grid_size)
        self.start, self.via = calibration_edge(self.grid, self.edge)
        cloud = np.repeat(self.via[None], self.network.context_neurons, axis=0)
        self.theta = context_weights(cloud, self.grid, self.network)
        self.prior = initial_weights(self.grid, self.network)
        self.goal = goal_neurons(self.grid, self.via, self.tolerance)
        self.table = transitions(self.prior, self.grid, self.cutoff, goal=self.goal)
        self.log_phi = task_log_factor(self.theta, self.network.context_rate)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.via - self.start))

    def forward_steps(self) -> tuple[float, float]:
        """``edge_steps`` of the forward sampler (with the paper's rejection)."""
        forward = replace(self.planner, method="forward", route="average")
        return edge_steps(lambda at, rng: sample_segment(self.prior, self.grid, self.theta, at,
                                                         self.network, forward, rng),
                          forward, self.start, self.via, self.tolerance)

    def lookahead_steps(self, horizon: int, temperature: float, cap: float) -> float:
        """``edge_steps`` of the lookahead planner at ``horizon`` and ``temperature``."""
        beta = backward_messages(self.table, self.log_phi, horizon, self.planner.steps,
                                 temperature, horizon, self.goal)
        return edge_steps(lambda at, rng: sample_lookahead(self.table, beta, self.grid, at,
                                                           self.network, self.planner, rng),
                          self.planner, self.start, self.via, self.tolerance, cap)[0]


def lookahead_rules(network: NetworkParams, planner: PlannerParams,
                    via_points: np.ndarray, tolerance: float,
                    grid: StateGrid | None = None) -> LookaheadRules:
    """The rules, applied in order; a value set in ``planner`` overrides its rule.

    1. cutoff: ``transition_cutoff`` (the prior's -10-nat radius);
    2. speed: the forward sampler's free-space speed on the untrained network,
       the longest via-point edge over the steps it takes to cross it
       (``FreeEdge``, ``edge_steps``: mental plans as the arm gets them,
       executed exactly);
    3. horizon: a half circle over that edge at that speed, H = ceil(pi edge /
       (2 speed)), at least T: a detour that stays inside the circle whose
       diameter is the edge fits in the horizon (``horizon_rule: board``: half
       the board's perimeter, H = ceil(BOARD_HALF_PERIMETER / speed), a detour
       along the board's edge); the last state is held for another H steps
       (``backward_messages``' ``hold``), a stand-in for the task beyond the
       horizon;
    4. max_step: the longest step of those forward plans; no lookahead plan
       step is longer (``cap_steps``: no plan moves faster than the network
       plans in free space, also where it escapes inhibited neurons);
    5. temperature: the a at which the lookahead crosses the same edge in the
       same number of steps (bisection on log a; the crossing shortens as a grows).
    """
    cutoff = planner.cutoff or transition_cutoff(network)
    free = FreeEdge(network, planner, longest_edge(via_points), tolerance, cutoff, grid)
    crossing, max_step = free.forward_steps()
    speed = free.length / crossing
    detour = (BOARD_HALF_PERIMETER if planner.horizon_rule == "board"
              else 0.5 * math.pi * free.edge)
    horizon = int(planner.horizon) or max(int(planner.steps), math.ceil(detour / speed))
    temperature = float(planner.temperature)
    if not temperature:
        lo, hi = _TEMPER_RANGE
        for _ in range(_TEMPER_ITERATIONS):
            mid = 0.5 * (lo + hi)
            faster = free.lookahead_steps(horizon, 10.0 ** mid, max_step) < crossing
            lo, hi = (lo, mid) if faster else (mid, hi)
        temperature = 10.0 ** (0.5 * (lo + hi))
    return LookaheadRules(cutoff, horizon, temperature, speed, free.edge, max_step)


_RULES: dict[str, LookaheadRules] = {}


def cached_rules(network: NetworkParams, planner: PlannerParams, via_points: np.ndarray,
                 tolerance: float, grid: StateGrid | None = None) -> LookaheadRules:
    """``lookahead_rules``, computed once per process for each distinct input (the
    grid's dims with it: a 3-D grid)."""
    key = repr((network, planner, longest_edge(via_points), tolerance))
    if grid is not None and grid.dim != 2:
        key += repr(grid.dims)
    if key not in _RULES:
        _RULES[key] = lookahead_rules(network, planner, via_points, tolerance, grid)
    return _RULES[key]
