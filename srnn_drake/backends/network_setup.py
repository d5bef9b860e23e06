"""What every backend builds first: seeds, the network and its starting weights."""

from __future__ import annotations

import numpy as np

from srnn_drake.core.errors import ModelFileError
from srnn_drake.core.factorized import FactorWeights
from srnn_drake.core.model_io import load_model
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.weights import BandedWeights, as_storage
from srnn_drake.scenario import Scenario

# One independent stream per purpose, so e.g. disabling learning leaves the
# planner's draws for the first segments unchanged.
RNG_STREAMS = ("context", "planner", "learner", "noise")


def seed_sequences(seed: int) -> dict[str, np.random.SeedSequence]:
    """The child seed of every stream of a run."""
    return dict(zip(RNG_STREAMS, np.random.SeedSequence(seed).spawn(len(RNG_STREAMS))))


def make_rngs(seed: int) -> dict[str, np.random.Generator]:
    """A generator per stream of a run."""
    return {name: np.random.default_rng(child) for name, child in seed_sequences(seed).items()}


def make_network(scenario: Scenario
                 ) -> tuple[Srnn, np.ndarray | BandedWeights, np.ndarray]:
    """The scenario's network, the weights it starts from and the stop positions it
    experienced before ((M, 2), lifelong forgetting spares them): its model file's
    (read once), or the untrained prior and none.

    Context neurons are made for the via points of every loop of the timeline.
    """
    srnn = Srnn(scenario.network, scenario.planner, scenario.learner,
                scenario.timeline().all_via_points,
                make_rngs(scenario.random_seed)["context"], scenario.via_tolerance,
                scenario.depth)
    srnn.rules  # the lookahead's rules now, before any clock runs (live mode paces from t = 0)
    if scenario.initial_model:
        saved = load_model(scenario.initial_model, scenario.network.grid_size,
                           srnn.grid.dims)
        factored = isinstance(saved.weights, FactorWeights)
        if factored != (scenario.network.coding == "plane_depth"):
            raise ModelFileError(f"model file {scenario.initial_model} holds a "
                                 f"{'plane_depth' if factored else 'full'} code; the scenario "
                                 f"expects network.coding = {scenario.network.coding}")
        return (srnn, as_storage(saved.weights, scenario.network, srnn.grid.dim).copy(),
                saved.stops)
    return srnn, srnn.initial_weights(), np.zeros((0, srnn.grid.dim))
