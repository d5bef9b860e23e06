"""Progress-gated forgetting: undoing learned inhibition when the task stalls.

The contrastive-divergence rule only inhibits, and what it inhibits stays
inhibited; inhibition that spread past an obstacle, or outlived it, can trap
the arm. Here the network relaxes the learned part of its weights, w - w0,
back toward the untrained prior w0 while it makes no task progress:

    w[:, k] += rate * (w0[:, k] - w[:, k])    for every forgotten neuron k,

once per segment, while no via point has been reached for ``forget_after``
seconds. Neurons within ``forget_spare`` grid spacings of a position where
the safety stop halted the tool keep their incoming weights: inhibition that
the network's own experience confirmed is consolidated, the spread around it
fades. With ``forget_spare_for`` the spared radius shrinks to zero as the
stall goes on: a long stall outweighs the evidence of the stops; with
``forget_goal`` the neurons around the active via point (the network's own
target, free by definition of the task) are never spared. Everything used
is intrinsic: the task progress, the via points and the stop positions the
network experienced; no obstacle geometry.

A second dissonance compares the intended task outcome (reaching the active
via point, which the network's free-space experience does within a few
seconds) with the achieved one: ``outcome_dissonance`` grows from 0 to 1 as
the stall goes from ``outcome_after`` to twice that, and
``outcome_restoration`` relaxes only the incoming weights of the neurons
around the active via point, by ``outcome_rate`` times that dissonance per
segment. The via point is free space by the task's definition, so inhibition
that spread onto it is the network's own mistake.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from srnn_drake.core.factorized import FactorChange, FactorWeights, factor_relaxation
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.learning import WeightChange
from srnn_drake.core.params import LearnerParams
from srnn_drake.core.weights import BandedWeights


@dataclass
class StopMemory:
    """The stop positions the network has experienced (normalized units)."""

    positions: list[np.ndarray] = field(default_factory=list)
    # Coordinates per position: 2, or 3 in a 3-D workspace.
    dim: int = 2

    def add(self, position: np.ndarray) -> None:
        self.positions.append(np.asarray(position, dtype=float).reshape(self.dim).copy())

    def as_array(self) -> np.ndarray:
        """(M, D), M >= 0."""
        return np.asarray(self.positions, dtype=float).reshape(-1, self.dim)


def forgotten_neurons(grid: StateGrid, stops: np.ndarray, spare: float) -> np.ndarray:
    """(K,) bool: the neurons farther than ``spare`` (normalized units) from every stop."""
    stops = np.asarray(stops, dtype=float).reshape(-1, grid.dim)
    if spare <= 0.0 or not len(stops):
        return np.ones(grid.size, dtype=bool)
    distance = np.linalg.norm(grid.positions[:, None, :] - stops[None, :, :], axis=2)
    return distance.min(axis=1) > spare


def _within(grid: StateGrid, point: np.ndarray, spacings: float) -> np.ndarray:
    """(K,) bool: the neurons within ``spacings`` grid spacings of ``point``."""
    distance = np.linalg.norm(grid.positions - np.asarray(point, dtype=float), axis=1)
    return distance <= spacings * grid.spacing


def relaxation(weights: np.ndarray | BandedWeights, initial: np.ndarray | BandedWeights,
               targets: np.ndarray, rate: float) -> WeightChange | FactorChange:
    """The change ``rate * (w0 - w)`` of the incoming weights of ``targets`` (K,) bool
    (``factorized.factor_relaxation`` for the four blocks of the factorized code)."""
    if isinstance(weights, FactorWeights):
        return factor_relaxation(weights, initial, targets, rate)
    if isinstance(weights, BandedWeights):
        return _banded_relaxation(weights, initial, targets, rate)
    size = weights.shape[0]
    post = np.nonzero(targets)[0]
    diff = np.asarray(initial)[:, post] - weights[:, post]
    pre, col = np.nonzero(diff)
    return WeightChange(pre.astype(np.intp), post[col], rate * diff[pre, col], size)


def _banded_relaxation(weights: BandedWeights, initial: BandedWeights, targets: np.ndarray,
                       rate: float) -> WeightChange:
    stencil = weights.stencil
    valid = stencil.valid & np.append(targets, False)[stencil.post]
    rows, slots = np.nonzero(valid)
    diff = initial.values[rows, slots] - weights.values[rows, slots]
    extras = [(w.extra_pre, w.extra_post, sign * w.extra_delta)
              for w, sign in ((weights, -1.0), (initial, 1.0))]
    pre = np.concatenate([rows] + [e[0] for e in extras])
    post = np.concatenate([stencil.post[rows, slots]] + [e[1] for e in extras])
    values = np.concatenate([diff] + [e[2] for e in extras])
    keep = targets[post]
    return WeightChange.from_pairs(pre[keep], post[keep], rate * values[keep], weights.size)


def _forget_targets(grid: StateGrid, params: LearnerParams, stops: np.ndarray,
                    stalled_for: float, goal: np.ndarray | None) -> np.ndarray | None:
    """(K,) bool: the neurons this segment's forgetting relaxes; None when it is off or
    the task has not stalled long enough (``params`` resolved)."""
    if params.forget_rate <= 0.0 or stalled_for < params.forget_after:
        return None
    spare = params.forget_spare * grid.spacing
    if params.forget_spare_for > 0.0:
        spare *= max(0.0, 1.0 - (stalled_for - params.forget_after) / params.forget_spare_for)
    targets = forgotten_neurons(grid, stops, spare)
    if params.forget_goal > 0.0 and goal is not None:
        targets |= _within(grid, goal, params.forget_goal)
    return targets


def forgetting(weights: np.ndarray | BandedWeights, initial: np.ndarray | BandedWeights,
               grid: StateGrid, params: LearnerParams, stops: np.ndarray,
               stalled_for: float, goal: np.ndarray | None = None) -> WeightChange:
    """This segment's forgetting (not applied): empty unless the task has stalled.

    Args:
        stalled_for: seconds since a via point was last reached (or since the
            run started), at the end of the segment.
        stops: (M, 2) stop positions experienced so far.
        goal: the active via point (needed with ``forget_goal``).
    """
    params = params.resolved()
    targets = _forget_targets(grid, params, stops, stalled_for, goal)
    if targets is None:
        return WeightChange.empty(grid.size)
    return relaxation(weights, initial, targets, params.forget_rate)


def outcome_dissonance(stalled_for: float, after: float) -> float:
    """The task-outcome dissonance in [0, 1]: 0 up to ``after`` s without a reached
    via point, rising linearly to 1 at twice that."""
    return float(np.clip(stalled_for / after - 1.0, 0.0, 1.0))


def _outcome_rate(params: LearnerParams, stalled_for: float) -> float:
    """This segment's restoration fraction, ``outcome_rate`` x the outcome dissonance
    (``params`` resolved)."""
    if params.outcome_rate <= 0.0:
        return 0.0
    return params.outcome_rate * outcome_dissonance(stalled_for, params.outcome_after)


def outcome_restoration(weights: np.ndarray | BandedWeights,
                        initial: np.ndarray | BandedWeights, grid: StateGrid,
                        params: LearnerParams, stalled_for: float,
                        goal: np.ndarray | None) -> WeightChange:
    """This segment's restoration around the active via point ``goal`` (not applied):
    empty while the task-outcome dissonance is zero or with ``outcome_rate`` 0."""
    params = params.resolved()
    rate = _outcome_rate(params, stalled_for)
    if rate <= 0.0 or goal is None:
        return WeightChange.empty(grid.size)
    return relaxation(weights, initial, _within(grid, goal, params.outcome_radius), rate)


def relax_while_stalled(weights: np.ndarray | BandedWeights,
                        initial: np.ndarray | BandedWeights, grid: StateGrid,
                        params: LearnerParams, stops: np.ndarray, stalled_for: float,
                        goal: np.ndarray | None) -> np.ndarray | BandedWeights:
    """One segment's ``forgetting``, then its ``outcome_restoration`` (on the weights
    forgetting left): ``weights`` itself when neither changes anything, else an updated
    copy (``weights`` is not modified, so a Drake Context's value can be passed)."""
    out = weights
    for change_of in (lambda w: forgetting(w, initial, grid, params, stops, stalled_for, goal),
                      lambda w: outcome_restoration(w, initial, grid, params, stalled_for,
                                                    goal)):
        change = change_of(out)
        if change.nnz:
            out = out.copy() if out is weights else out
            change.apply(out)
    return out


def stall_retention(grid: StateGrid, params: LearnerParams, stops: np.ndarray,
                    stalled_for: float, goal: np.ndarray | None) -> np.ndarray:
    """(K,): the factor by which ``relax_while_stalled`` scales each neuron's learned
    incoming change w - w0 this segment (1 where it relaxes nothing)."""
    params = params.resolved()
    retained = np.ones(grid.size)
    targets = _forget_targets(grid, params, stops, stalled_for, goal)
    if targets is not None:
        retained[targets] *= 1.0 - params.forget_rate
    rate = _outcome_rate(params, stalled_for)
    if rate > 0.0 and goal is not None:
        retained[_within(grid, goal, params.outcome_radius)] *= 1.0 - rate
    return retained


def tracking_reopening(evidence: WeightChange, params: LearnerParams,
                       stalled_for: float) -> tuple[WeightChange, WeightChange]:
    """This segment's reopening of what tracking stops taught: (the change to add to the
    weights, the evidence left).

    ``evidence`` is the summed weight change the network learned from segments that
    ended in a tracking stop (docs/faults.md), kept apart from what contacts taught.
    A tracking stop is evidence about the arm, which a repair can change without
    the network being told, as a removed obstacle changes the world: while the
    task-outcome dissonance is up (``outcome_dissonance``), the fraction
    ``outcome_rate`` x dissonance of it is undone per segment, everywhere it was
    learned, at the restoration's own rate and ramp.  What contacts taught is not
    touched.  A joint still at fault stops the arm again and is learned again.
    """
    rate = _outcome_rate(params.resolved(), stalled_for)
    if rate <= 0.0 or not evidence.nnz:
        return WeightChange.empty(evidence.size), evidence
    change = WeightChange(evidence.pre, evidence.post, -rate * evidence.delta, evidence.size)
    left = WeightChange(evidence.pre, evidence.post, (1.0 - rate) * evidence.delta,
                        evidence.size)
    return change, left
