"""The network as both backends use it: plan a segment, learn from an experience.

Holds what does not change during a run (grid, parameters, the context
neurons of every via point); the recurrent weights are passed in and out, so
callers keep them where their framework wants state (a Drake Context, a
loop variable).
"""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from dataclasses import replace
from functools import cached_property

import numpy as np

from srnn_drake.core import lookahead, lookahead_rules
from srnn_drake.core.decoding import causal_kernel
from srnn_drake.core.errors import ConfigError
from srnn_drake.core.grid import context_positions, context_weights, initial_weights, make_grid
from srnn_drake.core.learning import LearningResult, learn
from srnn_drake.core.lifelong import outcome_dissonance
from srnn_drake.core.decoding import SegmentSamples, plan_from_samples
from srnn_drake.core.network import ContextTables, sample_segment
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.rejection import regions
from srnn_drake.core.start import not_ahead
from srnn_drake.core.weights import BandedWeights


def hold_back(positions: np.ndarray, stopped: np.ndarray) -> None:
    """Keep every row of a plan made after a stop from advancing past its start along
    the stopped step's direction (in place): the tool is held against what stopped
    it, and a plan that heads straight back at it drives into the safety margin at
    speed. Motion across that direction, and back from it, is untouched.
    ``stopped`` (m, D): held back along each direction in turn; a later one with no
    part against an earlier one only moves rows further back along it, so every row
    ends behind all of them (``Srnn.stop_directions`` makes its second so)."""
    if np.ndim(stopped) == 2:
        for direction in stopped:
            hold_back(positions, direction)
        return
    norm = float(np.linalg.norm(stopped))
    if norm <= 1e-12:
        return
    unit = np.asarray(stopped, dtype=float) / norm
    ahead = np.maximum((positions - positions[0]) @ unit, 0.0)
    positions -= ahead[:, None] * unit


def inhibition_direction(change: np.ndarray, positions: np.ndarray, point: np.ndarray,
                         width: float, truncation: float) -> np.ndarray | None:
    """The unit direction from ``point`` into the learned inhibition around it, or None
    where nothing around it is inhibited.

    The inhibition-weighted mean offset sum_k g_k max(-c_k, 0) (x_k - point) / sum,
    g_k = exp(-|x_k - point|^2 / (2 width^2)) over the neurons within
    ``truncation`` widths (``change`` (K,) the mean learned incoming change,
    ``positions`` (K, D) the neurons'): at a contact, the network's own estimate
    of the obstacle's inward normal, at the resolution it learns with.
    """
    offsets = positions - np.asarray(point, dtype=float).reshape(1, -1)
    squared = np.einsum("ij,ij->i", offsets, offsets)
    weight = np.exp(-0.5 * squared / width ** 2) * np.maximum(-change, 0.0)
    weight[squared > (truncation * width) ** 2] = 0.0
    mean = weight @ offsets
    norm = float(np.linalg.norm(mean))
    if norm <= 1e-12 * max(float(weight.sum()), 1e-300):
        return None
    return mean / norm


class Srnn:
    """A stochastic recurrent network of spiking neurons for one via-point task."""

    def __init__(self, network: NetworkParams, planner: PlannerParams,
                 learner: LearnerParams, via_points: Sequence[Sequence[float]],
                 rng: np.random.Generator, via_tolerance: float = 0.1,
                 depth: float = 0.0) -> None:
        """Validates the parameters and places each via point's context neurons.

        Args:
            rng: draws the context-neuron positions (used only here).
            via_tolerance: the task's reach distance (units), which the
                lookahead's rules measure the free-space crossing time with.
            depth: the workspace's depth (normalized units); 0 for the plane,
                > 0 for a 3-D box (``grid.make_grid``); the via points then
                have three coordinates.
        """
        network.validate()
        planner.validate()
        learner.validate()
        if planner.method == "lookahead" and network.spiking != "wta":
            raise ConfigError("planner.method: lookahead samples one spiking neuron per step "
                              "and needs network.spiking: wta (or planner.method: forward), "
                              f"got network.spiking: {network.spiking}")
        self.network, self.planner, self.learner = network, planner, learner.resolved()
        self.grid = make_grid(network, depth)
        if network.coding != "full" and self.grid.dim != 3:
            raise ConfigError(f"network.coding: {network.coding} needs a 3-D workspace "
                              "(station.workspace.depth > 0); use 'full' in the plane")
        if network.coding != "full" and self.learner.replay_mode != "expected":
            raise ConfigError(f"learner.replay_mode: {self.learner.replay_mode} is not built "
                              f"for network.coding: {network.coding}; use 'expected'")
        self.via_points = np.asarray(via_points, dtype=float).reshape(-1, self.grid.dim)
        self.context_positions = [context_positions(v, network, rng) for v in self.via_points]
        self.context_weights = [context_weights(c, self.grid, network)
                                for c in self.context_positions]
        self._tables: dict[int, ContextTables] = {}
        self._via_tolerance = float(via_tolerance)
        self._messages: dict[int, tuple[bytes, tuple]] = {}

    @cached_property
    def rules(self) -> lookahead_rules.LookaheadRules | None:
        """The lookahead planner's constants (``lookahead_rules.lookahead_rules``), computed at
        the first use (once per process for each network and task); None for the
        forward sampler."""
        if self.planner.method != "lookahead":
            return None
        return lookahead_rules.cached_rules(self.network, self.planner, self.via_points,
                                      self._via_tolerance, self.grid)

    @cached_property
    def _prior_stencil(self) -> np.ndarray:
        return lookahead.kept_stencil(self.initial_weights(), self.grid, self.rules.cutoff)[1]

    @cached_property
    def _log_phi(self) -> list[np.ndarray]:
        return [lookahead.task_log_factor(theta, self.network.context_rate)
                for theta in self.context_weights]

    @cached_property
    def _goals(self) -> list[np.ndarray]:
        return [lookahead.goal_neurons(self.grid, v, self._via_tolerance)
                for v in self.via_points]

    @cached_property
    def _initial(self) -> np.ndarray | BandedWeights:
        weights = initial_weights(self.grid, self.network)
        if isinstance(weights, np.ndarray):
            weights.flags.writeable = False
        return weights

    def initial_weights(self) -> np.ndarray | BandedWeights:
        """Recurrent weights of the untrained network (``network.weight_storage``), a
        fresh copy each call."""
        return self._initial.copy()

    def relaxation_prior(self) -> np.ndarray | BandedWeights | None:
        """The untrained prior that forgetting and the outcome restoration relax the
        weights toward (also in a run from a saved model); None when both are off."""
        if self.learner.forget_rate > 0 or self.learner.outcome_rate > 0:
            return self._initial  # shared, read only
        return None

    def context_tables(self, via_index: int) -> ContextTables:
        """The (cached) context tables of one via point, for the WTA samplers."""
        if via_index not in self._tables:
            self._tables[via_index] = ContextTables.build(self.context_weights[via_index])
        return self._tables[via_index]

    def plan(self, weights: np.ndarray | BandedWeights, start: np.ndarray, via_index: int,
             rng: np.random.Generator, start_time: float = 0.0,
             stopped: np.ndarray | None = None, stalled_for: float = 0.0
             ) -> tuple[MentalPlan, SegmentSamples, np.ndarray]:
        """Sample a segment toward via point ``via_index`` and average the kept samples.

        ``stopped``: the direction of the step a safety stop halted in the
        segment that just ended (None: no stop); see ``start.start_neurons``.
        ``stalled_for``: seconds since a via point was last reached
        (``planner.reopen_after``).

        Returns:
            The mental plan, the raw samples and the mask of kept samples.
        """
        blobs: list[np.ndarray] = []
        if stopped is not None:
            stopped = self.stop_directions(weights, start, stopped)
        if self.planner.method == "lookahead":
            samples, blobs = self._look_ahead(weights, start, via_index, rng, stopped,
                                              stalled_for)
        else:
            samples = sample_segment(weights, self.grid, self.context_weights[via_index], start,
                                     self.network, self.planner, rng,
                                     self.context_tables(via_index), stopped)
        plan, keep = plan_from_samples(samples, self.planner, start_time, blobs,
                                       self.rules.cutoff * self.grid.spacing if blobs else 0.0)
        if self.rules is not None:  # the lookahead's plan after a stop (docs/learning.md 7.1)
            if stopped is not None and self.planner.start_after_stop == "not_ahead":
                hold_back(plan.positions, stopped)
            # After a stop the tool is held inside the safety margin, at rest: the plan
            # starts from rest too, over the decoder's window.
            window = len(causal_kernel(self.network.decode_width)) - 1
            ramp = window if stopped is not None else 0
            lookahead.cap_steps(plan.positions, self.rules.max_step, ramp)
        return plan, samples, keep

    def stop_directions(self, weights: np.ndarray | BandedWeights, start: np.ndarray,
                        stopped: np.ndarray) -> np.ndarray:
        """The directions the rules after a stop treat as into the obstacle
        (``planner.stop_normal``): the stopped step's (D,), or (2, D) that and the
        direction into the learned inhibition around the tool (``inhibition_direction``,
        at the learner's width), made to agree with the step.

        The stopped step only says that its own direction enters: on a sphere or a box
        face every direction with an inward normal component enters too, and a
        grazing step is far from the normal. The learned inhibition around the
        contact is the network's estimate of where the obstacle is. The stop is
        certain evidence that the inward normal has a positive component along the
        step, so an estimate without one loses its component against the step (the
        nearest direction the stop allows); one opposite to the step is not used.
        """
        mode = self.planner.stop_normal
        if mode == "auto":
            mode = "learned" if self.grid.dim == 3 else "step"
        if mode == "step" or self.rules is None:
            return stopped
        post, values = lookahead.kept_stencil(weights, self.grid, self.rules.cutoff)
        change = lookahead.learned_change(values, self._prior_stencil, post, self.grid.size)
        width = (self.learner.responsibility_width or self.network.recurrent_width) \
            * self.grid.spacing
        inward = inhibition_direction(change, self.grid.positions, start, width,
                                      self.learner.truncation)
        step = np.asarray(stopped, dtype=float).reshape(self.grid.dim)
        length = float(np.linalg.norm(step))
        if inward is None or length <= 1e-12:
            return stopped
        along = float(inward @ step) / length
        if along < 0.0:
            inward = inward - along * step / length
        norm = float(np.linalg.norm(inward))
        if norm <= 1e-9:
            return stopped
        return np.vstack([step, inward * (length / norm)])

    def _look_ahead(self, weights: np.ndarray | BandedWeights, start: np.ndarray,
                    via_index: int, rng: np.random.Generator, stopped: np.ndarray | None,
                    stalled_for: float = 0.0) -> tuple[SegmentSamples, list[np.ndarray]]:
        """Samples of the lookahead planner, and the positions of each region its veto
        closed (for ``route: side``; none for the other routes).

        The messages depend on the weights and the via point only, so they are
        kept per via point and reused while the weights stay the same (in free
        space nothing is learned, and most plans reuse them).
        """
        post, values = lookahead.kept_stencil(weights, self.grid, self.rules.cutoff)
        fraction = self.planner.veto_fraction
        if self.planner.reopen_after > 0 and fraction > 0:
            stall = outcome_dissonance(stalled_for, self.planner.reopen_after)
            fraction += (1.0 - fraction) * stall
        if stopped is not None and self.planner.close_after_stop > 0:
            # The neurons just ahead of the stop are closed for this plan only.
            ahead = ~not_ahead(self.grid, start, stopped)
            near = (np.linalg.norm(self.grid.positions - np.reshape(start, (1, -1)), axis=1)
                    <= self.planner.close_after_stop * self.grid.spacing)
            table, beta, blobs = self._messages_for(post, values, via_index, fraction,
                                                    ahead & near)
            return lookahead.sample_lookahead(table, beta, self.grid, start, self.network,
                                              self.planner, rng, stopped), blobs
        key = hashlib.blake2b(values.tobytes() + np.float64(fraction).tobytes(),
                              digest_size=16).digest()
        cached = self._messages.get(via_index)
        if cached is None or cached[0] != key:
            cached = (key, self._messages_for(post, values, via_index, fraction))
            self._messages[via_index] = cached
        table, beta, blobs = cached[1]
        samples = lookahead.sample_lookahead(table, beta, self.grid, start, self.network,
                                             self.planner, rng, stopped)
        return samples, blobs

    def _messages_for(self, post: np.ndarray, values: np.ndarray, via_index: int,
                      fraction: float, closed: np.ndarray | None = None
                      ) -> tuple[lookahead.Transitions, np.ndarray, list[np.ndarray]]:
        """(transitions, backward messages, vetoed regions' positions) toward one via
        point; ``closed``: (K,) bool neurons vetoed besides the learned veto."""
        rules, log_phi, goal = self.rules, self._log_phi[via_index], self._goals[via_index]
        change = lookahead.learned_change(values, self._prior_stencil, post, self.grid.size)
        reach = rules.horizon if self.planner.veto_arm == "horizon" else self.planner.steps
        arm = lookahead.task_pull(log_phi, post, rules.temperature, reach)
        # The via point's goal neurons are free space by the task's definition.
        side = self.grid.shape if self.planner.veto_scope == "region" else None
        vetoed = lookahead.veto_mask(change, fraction, arm, side)
        if closed is not None:
            vetoed |= closed
        vetoed &= ~goal
        if self.planner.inhibition == "clipped":
            seen = np.maximum(values, self._prior_stencil - arm)
        else:
            seen = values if self.planner.inhibition == "graded" else self._prior_stencil
        table = lookahead.normalised(post, seen, vetoed, goal)
        beta = lookahead.backward_messages(table, log_phi, rules.horizon, self.planner.steps,
                                           rules.temperature, rules.horizon, goal)
        blobs = ([self.grid.positions[r] for r in regions(vetoed, self.grid.shape)]
                 if self.planner.route == "side" else [])
        return table, beta, blobs

    def learn(self, plan: np.ndarray, executed: np.ndarray, rng: np.random.Generator,
              stop_step: int | None = None, stops: np.ndarray | None = None,
              tracking: bool = False) -> LearningResult:
        """The replayed CD update of one experience (``result.change.apply(w)``);
        ``stops``: the stop positions experienced before it (``learner.evidence_radius``);
        ``tracking``: the stop was a tracking stop (``learner.tracking_model_reach``)."""
        params = self.learner
        if tracking and stop_step is not None:
            params = replace(params, model_reach=params.tracking_model_reach)
        return learn(plan, executed, self.grid, self.network, params, rng, stop_step, stops)
