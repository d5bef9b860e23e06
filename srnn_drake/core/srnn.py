"""The network as both backends use it: plan a segment, learn from an experience.

Holds what does not change during a run (grid, parameters, the context
neurons of every via point); the recurrent weights are passed in and out, so
callers keep them where their framework wants state (a Drake Context, a
loop variable).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from srnn_drake.core.grid import StateGrid, context_positions, context_weights, initial_weights
from srnn_drake.core.learning import LearningResult, learn
from srnn_drake.core.network import (ContextTables, SegmentSamples, plan_from_samples,
                                     sample_segment)
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.plan import MentalPlan
from srnn_drake.core.weights import BandedWeights


class Srnn:
    """A stochastic recurrent network of spiking neurons for one via-point task."""

    def __init__(self, network: NetworkParams, planner: PlannerParams,
                 learner: LearnerParams, via_points: Sequence[Sequence[float]],
                 rng: np.random.Generator) -> None:
        """Validates the parameters and places each via point's context neurons.

        Args:
            rng: draws the context-neuron positions (used only here).
        """
        network.validate()
        planner.validate()
        learner.validate()
        self.network, self.planner, self.learner = network, planner, learner.resolved()
        self.grid = StateGrid(network.grid_size)
        self.via_points = np.asarray(via_points, dtype=float).reshape(-1, 2)
        self.context_positions = [context_positions(v, network, rng) for v in self.via_points]
        self.context_weights = [context_weights(c, self.grid, network)
                                for c in self.context_positions]
        self._tables: dict[int, ContextTables] = {}

    def initial_weights(self) -> np.ndarray | BandedWeights:
        """Recurrent weights of the untrained network (``network.weight_storage``)."""
        return initial_weights(self.grid, self.network)

    def relaxation_prior(self) -> np.ndarray | BandedWeights | None:
        """The untrained prior that forgetting and the outcome restoration relax the
        weights toward (also in a run from a saved model); None when both are off."""
        if self.learner.forget_rate > 0 or self.learner.outcome_rate > 0:
            return self.initial_weights()
        return None

    def context_tables(self, via_index: int) -> ContextTables:
        """The (cached) context tables of one via point, for the WTA samplers."""
        if via_index not in self._tables:
            self._tables[via_index] = ContextTables.build(self.context_weights[via_index])
        return self._tables[via_index]

    def plan(self, weights: np.ndarray | BandedWeights, start: np.ndarray, via_index: int,
             rng: np.random.Generator, start_time: float = 0.0,
             stopped: np.ndarray | None = None
             ) -> tuple[MentalPlan, SegmentSamples, np.ndarray]:
        """Sample a segment toward via point ``via_index`` and average the kept samples.

        ``stopped``: the direction of the step a safety stop halted in the
        segment that just ended (None: no stop); see ``network.start_neurons``.

        Returns:
            The mental plan, the raw samples and the mask of kept samples.
        """
        tables = self.context_tables(via_index)
        samples = sample_segment(weights, self.grid, self.context_weights[via_index], start,
                                 self.network, self.planner, rng, tables, stopped)
        plan, keep = plan_from_samples(samples, self.planner, start_time)
        return plan, samples, keep

    def learn(self, plan: np.ndarray, executed: np.ndarray, rng: np.random.Generator,
              stop_step: int | None = None, stops: np.ndarray | None = None
              ) -> LearningResult:
        """The replayed CD update of one experience (``result.change.apply(w)``);
        ``stops``: the stop positions experienced before it (``learner.evidence_radius``)."""
        return learn(plan, executed, self.grid, self.network, self.learner, rng, stop_step,
                     stops)
