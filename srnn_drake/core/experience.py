"""One executed segment and what the learner made of it: what the loggers record."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Experience:
    """The last executed segment and what the learner made of it (for loggers).

    Never changed once made (its arrays are read-only), so Drake's copies of
    the state that holds it, before every unrestricted update, are the
    object itself.
    """

    segment: int = -1
    plan: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    executed: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    alpha: np.ndarray = field(default_factory=lambda: np.zeros(0))
    stop_step: int | None = None
    stop_time: float | None = None
    weight_change_nnz: int = 0
    weight_change_sum: float = 0.0
    learn_seconds: float = 0.0

    def __post_init__(self) -> None:
        for name in ("plan", "executed", "alpha"):
            array = np.array(getattr(self, name), dtype=float)
            array.flags.writeable = False
            object.__setattr__(self, name, array)

    def __deepcopy__(self, memo: dict) -> "Experience":
        return self
