"""How a mental plan is sampled and decoded (``planner``).

No ``from __future__ import annotations`` here: the YAML loader reads the
field types at run time.
"""

from dataclasses import dataclass

from srnn_drake.core.params.checks import check, check_choice

START_MODES = ("nearest", "responsibility", "bilinear")
START_AFTER_STOP = ("same", "not_ahead")
# Which directions the rules after a stop hold the plan back from (PlannerParams.stop_normal).
STOP_NORMALS = ("auto", "step", "learned")
PLANNER_METHODS = ("forward", "lookahead")
ROUTES = ("average", "side", "sample")
VETO_SCOPES = ("global", "region")
INHIBITIONS = ("graded", "veto_only", "clipped")
VETO_ARMS = ("horizon", "segment")
HORIZON_RULES = ("edge", "board")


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
    # ahead of the tool along the step the stop halted (core/start.py:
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
    # Lookahead only. What the horizon rule (horizon 0) makes room for: "edge"
    # (the default) a detour inside the half circle over the longest via-point
    # edge; "board" a detour along half the board's perimeter (4 units of the
    # [-1, 1] square), so that a way round a blocked middle of the board, e.g.
    # the region a joint fault removes, is within sight (core/lookahead_rules.py).
    horizon_rule: str = "edge"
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
        check(int(self.samples) == self.samples and self.samples >= 1,
               f"planner.samples must be an integer >= 1, got {self.samples}")
        check(int(self.steps) == self.steps and self.steps >= 2,
               f"planner.steps must be an integer >= 2, got {self.steps}")
        check(self.step_duration > 0,
               f"planner.step_duration must be > 0, got {self.step_duration}")
        check_choice("planner.start", self.start, START_MODES)
        check_choice("planner.start_after_stop", self.start_after_stop, START_AFTER_STOP)
        check_choice("planner.stop_normal", self.stop_normal, STOP_NORMALS)
        check_choice("planner.method", self.method, PLANNER_METHODS)
        check(int(self.horizon) == self.horizon and (self.horizon == 0
                                                     or self.horizon >= self.steps),
               f"planner.horizon must be 0 (the rule) or an integer >= planner.steps="
               f"{self.steps}, got {self.horizon}")
        check_choice("planner.horizon_rule", self.horizon_rule, HORIZON_RULES)
        check(self.temperature >= 0,
               f"planner.temperature must be >= 0 (0: the rule), got {self.temperature}")
        check(self.cutoff == 0 or self.cutoff >= 1,
               f"planner.cutoff must be 0 (the rule) or >= 1 grid spacing, got {self.cutoff}")
        check(0 <= self.veto_fraction <= 1,
               f"planner.veto_fraction must be in [0, 1], got {self.veto_fraction}")
        check_choice("planner.route", self.route, ROUTES)
        check_choice("planner.veto_scope", self.veto_scope, VETO_SCOPES)
        check_choice("planner.veto_arm", self.veto_arm, VETO_ARMS)
        check(self.reopen_after >= 0,
               f"planner.reopen_after must be >= 0 s (0: off), got {self.reopen_after}")
        check(self.close_after_stop >= 0,
               f"planner.close_after_stop must be >= 0 grid spacings, got {self.close_after_stop}")
        check_choice("planner.inhibition", self.inhibition, INHIBITIONS)
        check(0 < self.rejection_angle_deg <= 180,
               f"planner.rejection_angle_deg must be in (0, 180], got {self.rejection_angle_deg}")
        check(0 < self.rejection_fraction <= 1,
               f"planner.rejection_fraction must be in (0, 1], got {self.rejection_fraction}")
