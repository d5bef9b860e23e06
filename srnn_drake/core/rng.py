"""Seeds for random draws that live in simulation time."""

from __future__ import annotations

import numpy as np


def segment_seed(seed: np.random.SeedSequence, segment: int) -> np.random.SeedSequence:
    """The seed of segment ``segment``'s draws: a child of ``seed``.

    Deriving each segment's generator from (seed, segment) keeps runs
    deterministic without a generator in the Drake Context, whose state
    would be copied before every event.
    """
    return np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, 1_000_000 + segment))
