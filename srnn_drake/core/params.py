"""Parameter dataclasses of the network, the planner and the learner.

Plain mutable dataclasses with list fields, so that scenario files can hold
them (Drake's ``yaml_load_typed`` rejects tuples and frozen dataclasses).
Defaults follow DESIGN §2; ``validate()`` raises ``ConfigError`` naming the
field and its allowed range. No ``from __future__ import annotations`` here:
the YAML loader reads the field types at run time.
"""

from dataclasses import dataclass, replace
from typing import Optional

from srnn_drake.core.errors import ConfigError

SPIKING_MODES = ("wta", "bernoulli")
ENCODING_MODES = ("categorical", "poisson")
REPLAY_MODES = ("sampled", "expected")
METRICS = ("squared_l2", "l2")
DATA_AFTER_STOP = ("keep", "drop", "first")
START_MODES = ("nearest", "responsibility", "bilinear")
START_AFTER_STOP = ("same", "not_ahead")
# Which directions the rules after a stop hold the plan back from (PlannerParams.stop_normal).
STOP_NORMALS = ("auto", "step", "learned")
WEIGHT_STORAGES = ("auto", "dense", "banded")
PLANNER_METHODS = ("forward", "lookahead")
ROUTES = ("average", "side", "sample")
VETO_SCOPES = ("global", "region")
INHIBITIONS = ("graded", "veto_only", "clipped")
VETO_ARMS = ("horizon", "segment")
CODINGS = ("full", "plane_depth")


def _check(ok: bool, message: str) -> None:
    if not ok:
        raise ConfigError(message)


def _check_choice(name: str, value: str, choices: tuple[str, ...]) -> None:
    _check(value in choices, f"{name} must be one of {list(choices)}, got {value!r}")


@dataclass
class NetworkParams:
    """The state-neuron grid, context neurons, weights and decoding."""

    # State neurons along x and along y: a 2-D grid has grid_size^2 neurons (>= 3).
    grid_size: int = 15
    # 3-D workspaces only (station.workspace.depth > 0): state neurons along the
    # depth axis (>= 2), at the plane's spacing; 0 = the rule: as many as fit
    # the workspace depth at that spacing, round(depth / spacing) + 1 (8 for
    # the provisional depth 1.0 at grid_size 15). A grid is n x n x depth_size.
    depth_size: int = 0
    # Recurrent init w_ik = A exp(-|p_i - p_k|^2 / (2 sigma^2)) + c: A.
    recurrent_gain: float = 16.0
    # sigma of the recurrent init, in grid spacings (> 0). Also the width of
    # the Gaussian responsibilities used to encode trajectories.
    recurrent_width: float = 2.0
    # c of the recurrent init (negative: far neurons inhibit). Cancels under
    # winner-take-all spiking; matters for Bernoulli spiking.
    recurrent_offset: float = -2.0
    # Context neurons per via point (>= 1), scattered around it.
    context_neurons: int = 8
    # Std of the Gaussian scatter of context neurons around their via point.
    context_spread: float = 0.05
    # Context weights theta_jk = B exp(-(|c_j - p_k| / a)^beta): B, a, beta.
    context_gain: float = 1.0
    context_scale: float = 0.7
    context_shape: float = 1.0
    # Per-step spike probability of an active context neuron, in (0, 1].
    context_rate: float = 0.8
    # "wta": one state spike per step drawn from softmax(u);
    # "bernoulli": each neuron spikes independently with sigmoid(u).
    spiking: str = "wta"
    # Std of the causal Gaussian decoding window, in network steps (> 0).
    decode_width: float = 2.0
    # How the recurrent weights are stored: "banded" keeps w on a square of
    # half-width band_radius grid spacings around each neuron and one
    # constant (the offset c) for all farther pairs, and samples exactly from
    # it; "dense" the full K x K matrix (the reference sampler). "auto" is
    # "banded" when the stencil is smaller than the grid (n >= 18 by default).
    weight_storage: str = "auto"
    # Stencil radius of the banded weights, grid spacings; 0 = automatic (the
    # initial Gaussian's tail beyond it is below 1e-3 nats).
    band_radius: float = 0.0
    # How a 3-D grid codes the state: "full", one neuron per grid point (the
    # reference); "plane_depth", a plane population (grid_size^2) and a depth
    # population (the depth neurons) with four weight blocks (core/factorized.py,
    # docs/threed.md "Factorized code"). 3-D only, with spiking: wta.
    coding: str = "full"

    def validate(self) -> None:
        _check(int(self.grid_size) == self.grid_size and self.grid_size >= 3,
               f"network.grid_size must be an integer >= 3, got {self.grid_size}")
        _check(int(self.depth_size) == self.depth_size and (self.depth_size == 0
                                                           or self.depth_size >= 2),
               f"network.depth_size must be 0 (the rule) or an integer >= 2, "
               f"got {self.depth_size}")
        _check(self.recurrent_width > 0,
               f"network.recurrent_width must be > 0, got {self.recurrent_width}")
        _check(int(self.context_neurons) == self.context_neurons and self.context_neurons >= 1,
               f"network.context_neurons must be an integer >= 1, got {self.context_neurons}")
        _check(self.context_spread >= 0,
               f"network.context_spread must be >= 0, got {self.context_spread}")
        _check(self.context_scale > 0,
               f"network.context_scale must be > 0, got {self.context_scale}")
        _check(self.context_shape > 0,
               f"network.context_shape must be > 0, got {self.context_shape}")
        _check(0 < self.context_rate <= 1,
               f"network.context_rate must be in (0, 1], got {self.context_rate}")
        _check_choice("network.spiking", self.spiking, SPIKING_MODES)
        _check(self.decode_width > 0,
               f"network.decode_width must be > 0, got {self.decode_width}")
        _check_choice("network.weight_storage", self.weight_storage, WEIGHT_STORAGES)
        _check(self.band_radius >= 0,
               f"network.band_radius must be >= 0, got {self.band_radius}")
        _check_choice("network.coding", self.coding, CODINGS)
        _check(self.coding == "full" or self.spiking == "wta",
               f"network.coding: {self.coding} draws one neuron per population and step "
               f"and needs network.spiking: wta, got {self.spiking!r}")


@dataclass
class PlannerParams:
    """Sampling a segment and turning the samples into a mental plan."""

    # Samples drawn per segment (>= 1), vectorized.  80, not the design's 40:
    # the plan is the mean of the kept samples, and at 40 (about 30 kept) its
    # standard error was ~13 mm, more than the station's 10 mm safety margin,
    # so learned plans still grazed obstacles late on Drake (E1 18/20 collision-
    # free in the last 300 s); 80 brings it to ~9 mm (E1 and E2 20/20, 0 stuck;
    # docs/station.md "Late margin stops on Drake E1").  0.24 ms more per plan.
    samples: int = 80
    # Network steps per segment (>= 2).
    steps: int = 16
    # Robot time per network step, s (> 0): segment = steps * step_duration.
    step_duration: float = 0.05
    # How the chain starts at the actual position: the "nearest" neuron, a
    # spike drawn from the position's "responsibility" per sample, or one of
    # the four neurons around it drawn with its "bilinear" weight (unbiased:
    # the mean start is the position; "nearest" is off by up to half a
    # spacing, 2.1 cm at 15 x 15 on the 60 cm square, as much as the
    # station's stop distance of 2 cm; docs/station.md, "Late margin stops").
    start: str = "nearest"
    # The first plan after a segment that ended in a safety stop: "not_ahead"
    # (the default): the start neuron is chosen only among the neurons not
    # ahead of the tool along the step the stop halted (core/network.py:
    # start_neurons), or "same" as any other (the paper).
    start_after_stop: str = "not_ahead"
    # "forward": each step drawn from the recurrent plus context drive,
    # normalised locally (the paper's sampler); "lookahead": the same plan
    # distribution sampled exactly over a receding horizon with backward
    # messages (core/lookahead.py), so a chain sees a dead end before it is in it.
    method: str = "lookahead"
    # Lookahead only. Horizon in network steps (>= steps); 0 = the rule: a half
    # circle over the longest via-point edge at the forward sampler's
    # free-space speed (core/lookahead_rules.py).
    horizon: int = 0
    # Lookahead only. Temper of the task factor, phi^a per step (> 0); 0 = the
    # rule: the a at which a free edge takes as many steps as the forward
    # sampler needs for it.
    temperature: float = 0.0
    # Lookahead only. Transitions kept within this many grid spacings (>= 1);
    # 0 = the rule: where the prior's log-odds against staying falls to -10 nats.
    cutoff: float = 0.0
    # Lookahead only. No transition enters a neuron whose learned incoming
    # change is at most veto_fraction of the most negative one (in (0, 1];
    # 0 = no veto), once that is stronger than the task pull of one transition
    # over the horizon (core/lookahead.py: veto_mask).
    veto_fraction: float = 0.5
    # Lookahead only. "global": the most negative change of the whole grid sets
    # the veto's level; "region": that of each inhibited region.
    veto_scope: str = "global"
    # Lookahead only. Over how many steps the task pull that arms the veto (and
    # clips weak inhibition) is counted: "horizon" (H steps, the messages'
    # reach) or "segment" (planner.steps, the part of the plan executed).
    veto_arm: str = "horizon"
    # Lookahead only. In the plan right after a safety stop, no transition enters
    # a neuron ahead of the stop (along the stopped step) within this many grid
    # spacings of it (0 = none).
    close_after_stop: float = 0.0
    # Lookahead only. The directions the rules after a stop (start_after_stop,
    # hold_back, close_after_stop) treat as "into the obstacle": "step" the
    # stopped step's; "learned" that and the direction into the learned
    # inhibition around the stop, without a part against the step
    # (core/srnn.py: Srnn.stop_directions); "auto" (the default) "learned" in
    # a 3-D box, "step" in the plane (where every run stays as it was).
    stop_normal: str = "auto"
    # Lookahead only. While no via point is reached, the veto gives its margin
    # back: its fraction rises from veto_fraction to 1 (only the deepest
    # inhibition stays closed) as the stall goes from reopen_after s to twice
    # that (0 = off; the learner's outcome dissonance has the same shape).
    reopen_after: float = 0.0
    # Lookahead only. "graded": the transitions are the learned weights' (the
    # network's own); "veto_only": the untrained prior's, with the vetoed
    # neurons closed (learned changes weaker than the veto's level are ignored);
    # "clipped": the learned weights with every change below the veto's arming
    # level (the task pull of one transition) clipped to it.
    inhibition: str = "clipped"
    # How the kept samples become the mental plan: "average" the samples the
    # end-direction rejection keeps (the paper); "side": first group them by
    # the side on which they pass each strongly inhibited region and keep the
    # largest group; "sample": one sample.
    route: str = "side"
    # Samples whose direction is within this angle of the reference are averaged.
    rejection_angle_deg: float = 90.0
    # The reference minimizes the mean angle to this fraction of the others.
    rejection_fraction: float = 1.0 / 3.0

    def validate(self) -> None:
        _check(int(self.samples) == self.samples and self.samples >= 1,
               f"planner.samples must be an integer >= 1, got {self.samples}")
        _check(int(self.steps) == self.steps and self.steps >= 2,
               f"planner.steps must be an integer >= 2, got {self.steps}")
        _check(self.step_duration > 0,
               f"planner.step_duration must be > 0, got {self.step_duration}")
        _check_choice("planner.start", self.start, START_MODES)
        _check_choice("planner.start_after_stop", self.start_after_stop, START_AFTER_STOP)
        _check_choice("planner.stop_normal", self.stop_normal, STOP_NORMALS)
        _check_choice("planner.method", self.method, PLANNER_METHODS)
        _check(int(self.horizon) == self.horizon and (self.horizon == 0
                                                     or self.horizon >= self.steps),
               f"planner.horizon must be 0 (the rule) or an integer >= planner.steps="
               f"{self.steps}, got {self.horizon}")
        _check(self.temperature >= 0,
               f"planner.temperature must be >= 0 (0: the rule), got {self.temperature}")
        _check(self.cutoff == 0 or self.cutoff >= 1,
               f"planner.cutoff must be 0 (the rule) or >= 1 grid spacing, got {self.cutoff}")
        _check(0 <= self.veto_fraction <= 1,
               f"planner.veto_fraction must be in [0, 1], got {self.veto_fraction}")
        _check_choice("planner.route", self.route, ROUTES)
        _check_choice("planner.veto_scope", self.veto_scope, VETO_SCOPES)
        _check_choice("planner.veto_arm", self.veto_arm, VETO_ARMS)
        _check(self.reopen_after >= 0,
               f"planner.reopen_after must be >= 0 s (0: off), got {self.reopen_after}")
        _check(self.close_after_stop >= 0,
               f"planner.close_after_stop must be >= 0 grid spacings, got {self.close_after_stop}")
        _check_choice("planner.inhibition", self.inhibition, INHIBITIONS)
        _check(0 < self.rejection_angle_deg <= 180,
               f"planner.rejection_angle_deg must be in (0, 180], got {self.rejection_angle_deg}")
        _check(0 < self.rejection_fraction <= 1,
               f"planner.rejection_fraction must be in (0, 1], got {self.rejection_fraction}")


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
        _check(int(params.replays) == params.replays and params.replays >= 1,
               f"learner.replays must be an integer >= 1, got {params.replays}")
        _check(params.alpha_max > 0, f"learner.alpha_max must be > 0, got {params.alpha_max}")
        _check(0 < params.threshold <= params.alpha_max,
               f"learner.threshold must be in (0, alpha_max={params.alpha_max}], "
               f"got {params.threshold}")
        _check(params.eta > 0, f"learner.eta must be > 0, got {params.eta}")
        _check_choice("learner.metric", params.metric, METRICS)
        _check_choice("learner.gating", params.gating, GATINGS)
        _check(0 <= params.constant_alpha <= params.alpha_max,
               f"learner.constant_alpha must be in [0, alpha_max={params.alpha_max}], "
               f"got {params.constant_alpha}")
        _check(params.divergence_floor >= 0,
               f"learner.divergence_floor must be >= 0, got {params.divergence_floor}")
        _check_choice("learner.replay_mode", params.replay_mode, REPLAY_MODES)
        _check_choice("learner.encoding", params.encoding, ENCODING_MODES)
        _check_choice("learner.data_after_stop", params.data_after_stop, DATA_AFTER_STOP)
        _check(params.responsibility_width >= 0,
               f"learner.responsibility_width must be >= 0, got {params.responsibility_width}")
        _check(params.truncation > 0,
               f"learner.truncation must be > 0, got {params.truncation}")
        _check(0 <= params.forget_rate <= 1,
               f"learner.forget_rate must be in [0, 1], got {params.forget_rate}")
        _check(params.forget_after >= 0,
               f"learner.forget_after must be >= 0 s, got {params.forget_after}")
        _check(params.forget_spare >= 0,
               f"learner.forget_spare must be >= 0 grid spacings, got {params.forget_spare}")
        _check(params.forget_spare_for >= 0,
               f"learner.forget_spare_for must be >= 0 s, got {params.forget_spare_for}")
        _check(params.forget_goal >= 0,
               f"learner.forget_goal must be >= 0 grid spacings, got {params.forget_goal}")
        _check(params.model_reach >= 0,
               f"learner.model_reach must be >= 0 grid spacings, got {params.model_reach}")
        _check(params.evidence_radius >= 0,
               f"learner.evidence_radius must be >= 0 grid spacings, got {params.evidence_radius}")
        _check(0 <= params.outcome_rate <= 1,
               f"learner.outcome_rate must be in [0, 1], got {params.outcome_rate}")
        _check(params.outcome_after > 0,
               f"learner.outcome_after must be > 0 s, got {params.outcome_after}")
        _check(params.outcome_radius > 0,
               f"learner.outcome_radius must be > 0 grid spacings, got {params.outcome_radius}")
        _check(0 <= params.stop_alpha <= params.alpha_max,
               f"learner.stop_alpha must be in [0, alpha_max={params.alpha_max}], "
               f"got {params.stop_alpha}")
        _check_choice("learner.dimension_rule", params.dimension_rule, DIMENSION_RULES)
        _check_choice("learner.tracking_reopen_clock", params.tracking_reopen_clock,
                      REOPEN_CLOCKS)
        _check_choice("learner.learn_stopped", params.learn_stopped, LEARN_STOPPED)
        _check(params.evidence_floor > 0,
               f"learner.evidence_floor must be > 0 grid spacings, got {params.evidence_floor}")
