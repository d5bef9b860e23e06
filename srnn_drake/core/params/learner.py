"""Cognitive dissonance and the replayed contrastive-divergence update (``learner``), and
its presets.

No ``from __future__ import annotations`` here: the YAML loader reads the
field types at run time.
"""

from dataclasses import dataclass, replace
from typing import Optional

from srnn_drake.core.errors import ConfigError
from srnn_drake.core.params.checks import check, check_choice

ENCODING_MODES = ("categorical", "poisson")
REPLAY_MODES = ("sampled", "expected")
METRICS = ("squared_l2", "l2")
DATA_AFTER_STOP = ("keep", "drop", "first")

# The learner switches of each preset. "paper" is the rule as the paper
# states it; "inhibit_only" is the variant that adapts and only ever inhibits
# (the default until issue 12's fourth round); "default" adds a model term
# local to the stop, the task-outcome dissonance and a dissonant stop
# (docs/learning.md 3, 6.9).
PRESETS: dict[str, dict] = {
    "paper": dict(eta=1.0, alpha_max=0.3, metric="squared_l2", gating="per_step",
                  replay_mode="sampled", data_after_stop="keep", responsibility_width=0.0),
    "inhibit_only": dict(eta=70.0, alpha_max=0.2, metric="l2", gating="per_step",
                         replay_mode="expected", data_after_stop="drop",
                         responsibility_width=1.5),
}
# Lifelong learning (docs/learning.md, "Lifelong learning"): "off" values of
# the lifelong switches, shared by "paper" and "inhibit_only"; "lifelong" is
# "inhibit_only" plus progress-gated forgetting away from experienced stops.
FORGETTING_OFF = dict(forget_rate=0.0, forget_after=0.0, forget_spare=0.0,
                      forget_spare_for=0.0, forget_goal=0.0, model_reach=0.0,
                      evidence_radius=0.0, evidence_floor=0.5,
                      outcome_rate=0.0, outcome_after=10.0, outcome_radius=1.5, stop_alpha=0.0)
PRESETS["paper"].update(FORGETTING_OFF)
PRESETS["inhibit_only"].update(FORGETTING_OFF)
PRESETS["lifelong"] = dict(PRESETS["inhibit_only"], forget_rate=0.08, forget_after=10.0,
                           forget_spare=1.5)
# The default: model_reach = the learning width (one experience's update
# stays where it mainly lands); the outcome dissonance restores the active
# via point's tolerance disc (0.1 units = 0.7 spacings: free by the task's
# definition) after 10 s without a reached via point (about three free-space
# via-point times), at forget_rate's rule (segment / stall window); a safety
# stop learns with at least the threshold's dissonance (stop_alpha).
PRESETS["default"] = dict(PRESETS["inhibit_only"], model_reach=1.5, outcome_rate=0.08,
                          outcome_after=10.0, outcome_radius=0.7, stop_alpha=0.03)
GATINGS = ("per_step", "segment_peak", "constant")
DIMENSION_RULES = ("peak", "none")
REOPEN_CLOCKS = ("reach", "tracking_stop")
# When a stopped segment is learned (LearnerParams.learn_stopped).
LEARN_STOPPED = ("auto", "at_end", "before_plan")


@dataclass
class LearnerParams:
    """Cognitive dissonance and the replayed contrastive-divergence update.

    ``preset`` fills every switch left unset (null): "paper" is the rule as
    the paper states it (per-step squared-L2 dissonance, thresholded, R
    sampled replays, all data pairs, eta = 1), "inhibit_only" the variant
    that adapts, "default" that plus the model term local to the stop, the
    task-outcome dissonance and a dissonant stop. Any switch set explicitly
    overrides the preset.
    """

    # "paper", "inhibit_only", "default" or "lifelong": where unset switches
    # take their values from.
    preset: str = "default"
    # False: no weight changes at all (the "without learning" condition).
    enabled: bool = True
    # Mental replays R per experience (>= 1).
    replays: int = 20
    # Dissonance below this is set to zero; in (0, alpha_max].
    threshold: float = 0.03
    # Dissonance is clipped to [0, alpha_max] (> 0; the paper: 0.3).
    alpha_max: Optional[float] = None
    # Learning-rate scale: w += eta * alpha_t * dw (> 0; 1 = the paper).
    eta: Optional[float] = None
    # Dissonance metric: "squared_l2" (the paper) or "l2".
    metric: Optional[str] = None
    # "per_step": alpha_t is zero wherever it is below the threshold (the
    # paper); "segment_peak": once the segment's peak passes the threshold,
    # every step diverged by more than divergence_floor learns; "constant":
    # no dissonance at all, every step of every segment learns with
    # alpha_t = constant_alpha (the ablation "constant learning rate").
    gating: Optional[str] = None
    # alpha_t of every step under constant gating, in [0, alpha_max].
    constant_alpha: float = 0.0
    # Divergence (normalized units) a step needs under segment_peak gating.
    divergence_floor: float = 0.01
    # "sampled": R fresh spike encodings per experience (the paper);
    # "expected": the R -> infinity limit, R * sum of responsibility products.
    replay_mode: Optional[str] = None
    # Spike encoding of trajectories: one "categorical" draw per step (WTA) or
    # independent "poisson" spikes with the responsibilities as rates.
    encoding: str = "categorical"
    # Data (executed) pairs after the safety stop: "keep" all (the paper),
    # "drop" all, or keep only the "first" static pair.
    data_after_stop: Optional[str] = None
    # Width of the learning responsibilities in grid spacings; 0 means the
    # weight-init width (network.recurrent_width, the paper).
    responsibility_width: Optional[float] = None
    # Responsibilities below exp(-truncation^2 / 2) of the peak are dropped
    # (truncation in units of the width), which keeps the update sparse.
    truncation: float = 3.0
    # Progress-gated forgetting (srnn_drake/core/lifelong.py): while no via
    # point has been reached for forget_after seconds (>= 0), every segment
    # moves the incoming weights of the forgotten neurons a fraction
    # forget_rate (in [0, 1]; 0 = off) back toward the untrained prior.
    # Neurons within forget_spare grid spacings (>= 0; 0 = none) of a stop
    # position the network experienced are spared; with forget_spare_for > 0
    # (s) the spared radius shrinks linearly to zero over that much further
    # stall (0 = it never shrinks).
    forget_rate: Optional[float] = None
    forget_after: Optional[float] = None
    forget_spare: Optional[float] = None
    forget_spare_for: Optional[float] = None
    # Neurons within forget_goal grid spacings (>= 0; 0 = none) of the active
    # via point are never spared: the network's own target is free space.
    forget_goal: Optional[float] = None
    # Locality of the model term after a safety stop (core/learning.py): the
    # planned steps after the stop step take part only while the plan stays
    # within model_reach grid spacings (> 0; 0 = every step, the paper and
    # inhibit_only) of the stop position.
    model_reach: Optional[float] = None
    # A learning width that shrinks with evidence (core/learning.py:
    # evidence_width): after a safety stop, the n earlier stops the network
    # experienced within evidence_radius grid spacings (> 0; 0 = off, the
    # paper and default) of this one narrow this experience's learning
    # responsibilities to width / sqrt(1 + n), but not below evidence_floor
    # grid spacings (> 0). Repeated stops near one place teach an ever more
    # precise inhibition there instead of a wider one.
    evidence_radius: Optional[float] = None
    evidence_floor: Optional[float] = None
    # A second dissonance, between the intended and the achieved task outcome
    # (core/lifelong.py: outcome_dissonance, outcome_restoration): it grows
    # from 0 to 1 as the time without a reached via point goes from
    # outcome_after (> 0 s) to twice that. Every segment, the incoming weights
    # of the neurons within outcome_radius grid spacings (> 0) of the active
    # via point (free space by the task's definition) move a fraction
    # outcome_rate * dissonance (outcome_rate in [0, 1]; 0 = off, the paper
    # and inhibit_only) back toward the untrained prior.
    outcome_rate: Optional[float] = None
    outcome_after: Optional[float] = None
    outcome_radius: Optional[float] = None
    # A safety stop is dissonant: the steps from the stop step on learn with
    # at least this dissonance (in [0, alpha_max]; 0 = off, the paper and
    # inhibit_only; default 0.03 = the threshold, the least the rule learns
    # from). Without it a plan that runs only millimetres into the safety
    # margin is stopped every segment and never learned from.
    stop_alpha: Optional[float] = None
    # The learning rate in a 3-D workspace (core/learning.py: dimension_factor):
    # "peak" multiplies eta by 2 pi w^2 (w = the learning width in grid
    # spacings; 14.1 at w = 1.5), so that one experience changes its most
    # changed transition as much as in 2-D (each normalized responsibility's
    # peak is 1 / sqrt(2 pi w^2) lower per extra dimension, and the update is a
    # product of two); "none": eta as given. No effect in 2-D.
    dimension_rule: str = "peak"
    # Drake with a tracking stop only (docs/faults.md): the change learned from
    # segments that ended in a tracking stop is kept apart and undone while the
    # task stalls, at outcome_rate x the outcome dissonance per segment (the
    # restoration's rate and ramp; core/lifelong.tracking_reopening), so a
    # repaired joint's region can be used again.  No effect without one (every
    # scenario without joint faults).
    tracking_reopen: bool = True
    # With tracking_reopen: where the stall that drives the reopening starts.
    # "tracking_stop" (the default): at the later of the last reached via point
    # and the last tracking stop, so a joint still at fault, which keeps stopping
    # the arm, keeps its wall, and a repaired one, which stops it no more, loses
    # it once the task has stalled that long; "reach": at the last reached via
    # point only (the first form, which reopens a fault that is still there).
    tracking_reopen_clock: str = "tracking_stop"
    # Drake with a tracking stop only: the model term's locality (model_reach,
    # grid spacings) for a segment that ended in a tracking stop; 0 (the
    # default) = none, the whole rest of the plan learns.  A joint that cannot
    # follow stops the plan from the stop on, where an obstacle blocks one place
    # (docs/faults.md, "Fifth round").  No effect without a tracking stop.
    tracking_model_reach: float = 0.0
    # When a segment that ended in a stop is learned from. "at_end": when the
    # segment ends, after the next segment has been planned (the plan after a
    # stop does not know it yet); "before_plan": as soon as the next plan is
    # due, before it is made (a stopped segment's experience is complete at
    # the stop: the arm is held there). "auto" (the default): "before_plan" in
    # a 3-D box, "at_end" in the plane (where every run stays as it was).
    learn_stopped: str = "auto"

    def learns_stops_before_plan(self, dim: int) -> bool:
        """Whether a stopped segment is learned before the next plan (``learn_stopped``;
        ``dim``: the workspace's dimension, which ``auto`` goes by)."""
        if self.learn_stopped == "auto":
            return dim == 3
        return self.learn_stopped == "before_plan"

    def resolved(self) -> "LearnerParams":
        """A copy with every unset switch filled from the preset."""
        if self.preset not in PRESETS:
            raise ConfigError(f"learner.preset must be one of {list(PRESETS)}, "
                              f"got {self.preset!r}")
        preset = PRESETS[self.preset]
        values = {name: preset[name] for name in preset
                  if hasattr(self, name) and getattr(self, name) is None}
        return replace(self, **values)

    def validate(self) -> None:
        params = self.resolved()
        check(int(params.replays) == params.replays and params.replays >= 1,
               f"learner.replays must be an integer >= 1, got {params.replays}")
        check(params.alpha_max > 0, f"learner.alpha_max must be > 0, got {params.alpha_max}")
        check(0 < params.threshold <= params.alpha_max,
               f"learner.threshold must be in (0, alpha_max={params.alpha_max}], "
               f"got {params.threshold}")
        check(params.eta > 0, f"learner.eta must be > 0, got {params.eta}")
        check_choice("learner.metric", params.metric, METRICS)
        check_choice("learner.gating", params.gating, GATINGS)
        check(0 <= params.constant_alpha <= params.alpha_max,
               f"learner.constant_alpha must be in [0, alpha_max={params.alpha_max}], "
               f"got {params.constant_alpha}")
        check(params.divergence_floor >= 0,
               f"learner.divergence_floor must be >= 0, got {params.divergence_floor}")
        check_choice("learner.replay_mode", params.replay_mode, REPLAY_MODES)
        check_choice("learner.encoding", params.encoding, ENCODING_MODES)
        check_choice("learner.data_after_stop", params.data_after_stop, DATA_AFTER_STOP)
        check(params.responsibility_width >= 0,
               f"learner.responsibility_width must be >= 0, got {params.responsibility_width}")
        check(params.truncation > 0,
               f"learner.truncation must be > 0, got {params.truncation}")
        check(0 <= params.forget_rate <= 1,
               f"learner.forget_rate must be in [0, 1], got {params.forget_rate}")
        check(params.tracking_model_reach >= 0,
               f"learner.tracking_model_reach must be >= 0 grid spacings (0: the whole plan), "
               f"got {params.tracking_model_reach}")
        check(params.forget_after >= 0,
               f"learner.forget_after must be >= 0 s, got {params.forget_after}")
        check(params.forget_spare >= 0,
               f"learner.forget_spare must be >= 0 grid spacings, got {params.forget_spare}")
        check(params.forget_spare_for >= 0,
               f"learner.forget_spare_for must be >= 0 s, got {params.forget_spare_for}")
        check(params.forget_goal >= 0,
               f"learner.forget_goal must be >= 0 grid spacings, got {params.forget_goal}")
        check(params.model_reach >= 0,
               f"learner.model_reach must be >= 0 grid spacings, got {params.model_reach}")
        check(params.evidence_radius >= 0,
               f"learner.evidence_radius must be >= 0 grid spacings, got {params.evidence_radius}")
        check(0 <= params.outcome_rate <= 1,
               f"learner.outcome_rate must be in [0, 1], got {params.outcome_rate}")
        check(params.outcome_after > 0,
               f"learner.outcome_after must be > 0 s, got {params.outcome_after}")
        check(params.outcome_radius > 0,
               f"learner.outcome_radius must be > 0 grid spacings, got {params.outcome_radius}")
        check(0 <= params.stop_alpha <= params.alpha_max,
               f"learner.stop_alpha must be in [0, alpha_max={params.alpha_max}], "
               f"got {params.stop_alpha}")
        check_choice("learner.dimension_rule", params.dimension_rule, DIMENSION_RULES)
        check_choice("learner.tracking_reopen_clock", params.tracking_reopen_clock,
                      REOPEN_CLOCKS)
        check_choice("learner.learn_stopped", params.learn_stopped, LEARN_STOPPED)
        check(params.evidence_floor > 0,
               f"learner.evidence_floor must be > 0 grid spacings, got {params.evidence_floor}")
