"""The lookahead planner: exact samples of the plan distribution, its rules, pockets, routes."""

import itertools

import numpy as np
import pytest

from srnn_drake.core import lookahead, lookahead_rules, network
from srnn_drake.core.grid import StateGrid
from srnn_drake.core.params import LearnerParams, NetworkParams, PlannerParams
from srnn_drake.core.rejection import regions, same_side
from srnn_drake.core.srnn import Srnn
from srnn_drake.core.weights import BandedWeights

DRAWS = 40000


def small_chain(seed=0):
    """A 3 x 3 network with random weights, all transitions kept, and a random task factor."""
    rng = np.random.default_rng(seed)
    grid = StateGrid(3)
    weights = rng.normal(0.0, 1.0, (9, 9))
    theta = rng.normal(0.0, 1.0, (2, 9))
    log_phi = lookahead.task_log_factor(theta, 0.8)
    return grid, weights, theta, log_phi, lookahead.transitions(weights, grid, cutoff=3.0)


def enumerated(table, log_phi, first, horizon, steps, temperature, hold):
    """P(k_1..k_steps) of prod_t T(k_t | k_t-1) phi(k_t)^a, the last factor to the power
    a (1 + hold), summed over every path of ``horizon`` steps."""
    size = len(log_phi)
    dense = table.matrix
    out = np.zeros((size,) * steps)
    for path in itertools.product(range(size), repeat=horizon):
        p, previous = 1.0, first
        for t, k in enumerate(path, start=1):
            power = temperature * (1 + hold if t == horizon else 1)
            p *= dense[previous, k] * np.exp(power * log_phi[k])
            previous = k
        out[path[:steps]] += p
    return out / out.sum()


def path_counts(spikes, size, steps):
    codes = np.ravel_multi_index(tuple(spikes[:, 1:steps + 1].T), (size,) * steps)
    return np.bincount(codes, minlength=size ** steps)


def test_backward_messages_sample_the_plan_distribution_exactly(chi2, chi2_upper):
    """Chains of 2 steps from 4-step messages against the enumeration of all 9^4 paths;
    the forward sampler of the same network is the control the test must reject."""
    grid, weights, theta, log_phi, table = small_chain()
    first, horizon, steps, temperature, hold = 4, 4, 2, 1.0, 2
    exact = enumerated(table, log_phi, first, horizon, steps, temperature, hold).ravel()
    beta = lookahead.backward_messages(table, log_phi, horizon, steps, temperature, hold)
    spikes = lookahead.sample_chains(table, beta, np.full(DRAWS, first),
                                     np.random.default_rng(1))
    stat, dof = chi2(path_counts(spikes, 9, steps), DRAWS * exact)
    assert stat < chi2_upper(dof), (stat, dof)
    # The exact marginals agree with the enumeration too.
    marginals = lookahead.forward_marginals(table, beta, first)
    assert np.allclose(marginals[1], exact.reshape(9, 9).sum(axis=1))
    assert np.allclose(marginals[2], exact.reshape(9, 9).sum(axis=0))
    # Control: the paper's forward sampler draws each step from the drive normalised
    # locally; it samples another distribution, and the same test rejects it.
    forward = network._dense_wta(weights, theta, np.full(DRAWS, first), steps, 0.8, 3,
                                 np.random.default_rng(2))
    stat, dof = chi2(path_counts(forward, 9, steps), DRAWS * exact)
    assert stat > chi2_upper(dof), (stat, dof)


def test_the_rescaled_messages_equal_the_unscaled_recursion():
    _, _, _, log_phi, table = small_chain(3)
    beta = lookahead.backward_messages(table, log_phi, 40, 3, 0.5)
    phi = np.exp(0.5 * log_phi)
    plain = phi.copy()
    unscaled = {}
    for t in range(39, 0, -1):
        plain = phi * (table.matrix @ plain)
        unscaled[t] = plain
    for t in (1, 2, 3):
        assert np.allclose(beta[t - 1], unscaled[t] / unscaled[t].max())


def test_banded_and_dense_weights_give_the_same_transitions():
    net = NetworkParams(grid_size=15, weight_storage="dense")
    srnn = Srnn(net, PlannerParams(), LearnerParams(), [[0.6, 0.6]], np.random.default_rng(0))
    dense = srnn.initial_weights() + np.random.default_rng(1).normal(0.0, 0.5, (225, 225))
    banded = BandedWeights.from_dense(dense, 15, 8)
    cutoff = lookahead.transition_cutoff(net)
    a = lookahead.transitions(dense, srnn.grid, cutoff)
    b = lookahead.transitions(banded, srnn.grid, cutoff)
    assert np.array_equal(a.post, b.post)
    assert np.allclose(a.prob, b.prob)
    beta = np.random.default_rng(2).random(225)
    assert np.allclose(a.apply(beta), b.apply(beta))


def test_the_cutoff_is_where_the_prior_log_odds_reach_minus_ten_nats():
    net = NetworkParams()
    d = lookahead.transition_cutoff(net)
    odds = -net.recurrent_gain * (1.0 - np.exp(-d ** 2 / (2.0 * net.recurrent_width ** 2)))
    assert odds == pytest.approx(-lookahead.CUTOFF_NATS)
    radius, keep = lookahead._offsets(d)
    assert (radius, int(keep.sum())) == (2, 21)  # offsets within 2.8 spacings


def test_the_rules_match_the_forward_samplers_free_space_crossing():
    """Horizon = a half circle over the longest edge at the forward sampler's speed; at
    the calibrated temperature the lookahead crosses the edge in as many steps (within
    one tenth), and a hotter one crosses faster: the speed is matched, not exceeded."""
    net, planner = NetworkParams(), PlannerParams(method="lookahead")
    via = np.array([[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]])
    rules = lookahead_rules.lookahead_rules(net, planner, via, 0.1)
    assert rules.edge == pytest.approx(1.2)
    assert rules.horizon == int(np.ceil(0.5 * np.pi * rules.edge / rules.speed))
    free = lookahead_rules.FreeEdge(net, planner, rules.edge, 0.1, rules.cutoff)
    forward_steps, longest = free.forward_steps()
    assert rules.speed == pytest.approx(free.length / forward_steps)
    assert rules.max_step == longest
    cap = rules.max_step
    assert free.lookahead_steps(rules.horizon, rules.temperature, cap) == pytest.approx(
        forward_steps, rel=0.1)
    assert free.lookahead_steps(rules.horizon, 2.0 * rules.temperature, cap) \
        < 0.9 * forward_steps


def test_the_board_rule_makes_room_for_half_the_boards_perimeter():
    """horizon_rule board: H = ceil(4 units / the same free-space speed); the speed and
    the step cap do not depend on the rule."""
    net = NetworkParams()
    via = np.array([[-0.6, -0.6], [0.6, -0.6], [0.6, 0.6], [-0.6, 0.6]])
    edge = lookahead_rules.lookahead_rules(net, PlannerParams(), via, 0.1)
    board = lookahead_rules.lookahead_rules(net, PlannerParams(horizon_rule="board"), via, 0.1)
    assert (board.speed, board.max_step) == (edge.speed, edge.max_step)
    assert board.horizon == int(np.ceil(lookahead_rules.BOARD_HALF_PERIMETER / board.speed))
    assert board.horizon > 2 * edge.horizon


def wall_to_via(rule, seed):
    """``run_to_via`` from (-0.6, -0.6) to (0.6, -0.6), 40 segments, past a wall five
    columns thick across the bottom of the board (y < 0.45, the way round over its top
    about 3.4 units); the wall's incoming weights lowered by 10 nats."""
    start, goal = [-0.6, -0.6], [0.6, -0.6]
    srnn = Srnn(NetworkParams(), PlannerParams(horizon_rule=rule), LearnerParams(enabled=False),
                [start, goal], np.random.default_rng(0))
    weights = np.array(srnn.initial_weights())
    positions = srnn.grid.positions
    weights[:, (np.abs(positions[:, 0]) < 0.3) & (positions[:, 1] < 0.45)] -= 10.0
    return run_to_via(srnn, weights, seed, segments=40, start=start, goal=goal)


@pytest.mark.parametrize("seed", [0, 1])
def test_the_board_rule_sees_a_way_round_that_the_edge_rule_does_not(seed):
    """A detour longer than the half circle over the edge: the edge rule's plans stay
    at the wall for 40 segments, the board rule's find the way over it."""
    assert wall_to_via("edge", seed) is None
    assert wall_to_via("board", seed) is not None


def test_capped_steps_are_no_longer_than_the_cap_and_keep_short_ones():
    positions = np.array([[0.0, 0.0], [0.1, 0.0], [0.12, 0.0], [0.12, 0.3]])
    lookahead.cap_steps(positions, 0.05)
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    assert steps.max() <= 0.05 + 1e-12
    np.testing.assert_allclose(positions[:3, 0], [0.0, 0.05, 0.1])
    # The last step heads from the capped row for the row it was planned to reach.
    assert positions[3, 1] == pytest.approx(0.3 * 0.05 / np.hypot(0.02, 0.3))


# A cup open toward the start whose way around fits inside the circle over the edge
# (the detour the horizon's rule covers).
CUP = [(x, y) for x in (0.14, 0.29) for y in np.linspace(-0.29, 0.29, 5)] + \
      [(x, y) for x in (-0.14, 0.0) for y in (-0.29, 0.29)]


def cup_network(method):
    """A network that knows a cup between start and via point, open toward the start.

    The cup's neurons have their incoming weights lowered by 10 nats (the map a
    learner would aim for); learning is not involved.
    """
    planner = PlannerParams(method=method)
    srnn = Srnn(NetworkParams(), planner, LearnerParams(enabled=False),
                [[-0.6, 0.0], [0.6, 0.0]], np.random.default_rng(0))
    weights = np.array(srnn.initial_weights())
    cup = np.unique(srnn.grid.nearest(np.array(CUP)))
    weights[:, cup] -= 10.0
    return srnn, weights, cup


def run_to_via(srnn, weights, seed, segments=25, start=(-0.6, 0.0), goal=(0.6, 0.0)):
    """Receding horizon without physics from ``start``; segments taken to reach via
    point 1 (at ``goal``), or None."""
    rng = np.random.default_rng(seed)
    position = np.array(start, dtype=float)
    for segment in range(segments):
        plan, _, _ = srnn.plan(weights, position, 1, rng)
        if (np.linalg.norm(plan.positions - np.asarray(goal), axis=1) < 0.1).any():
            return segment + 1
        position = plan.positions[-1]
    return None


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_forward_sampler_stays_in_a_pocket_the_lookahead_leaves(seed):
    forward, weights, _ = cup_network("forward")
    assert run_to_via(forward, weights, seed) is None
    ahead, weights, _ = cup_network("lookahead")
    assert run_to_via(ahead, weights, seed) is not None


def test_the_veto_closes_neurons_only_once_the_inhibition_outweighs_the_task_pull():
    change = np.array([0.0, -0.2, -1.0, -3.0, -6.0])
    assert not lookahead.veto_mask(change, 0.5, arm=7.0).any()
    assert lookahead.veto_mask(change, 0.5, arm=5.0).tolist() == [False] * 3 + [True] * 2
    assert not lookahead.veto_mask(change, 0.0, arm=0.0).any()
    srnn, weights, cup = cup_network("lookahead")
    _, blobs = srnn._look_ahead(weights, np.array([-0.6, 0.0]), 1, np.random.default_rng(0),
                                None)
    closed = set(map(tuple, np.concatenate(blobs).round(9)))
    assert closed == set(map(tuple, srnn.grid.positions[cup].round(9)))


def test_regions_are_the_eight_connected_components():
    mask = np.zeros((5, 5), dtype=bool)
    mask[0, 0] = mask[1, 1] = True  # diagonal neighbours: one region
    mask[3:, 3:] = True
    found = regions(mask.ravel(), 5)
    assert sorted(map(list, found)) == [[0, 6], [18, 19, 23, 24]]


def test_same_side_keeps_one_side_of_a_region():
    """Paths from (-1, 0) to (1, 0) around a region at the origin: above and below."""
    t = np.linspace(0.0, np.pi, 17)
    above = np.column_stack([-np.cos(t), 0.5 * np.sin(t)])
    below = above * [1.0, -1.0]
    decoded = np.stack([above] * 5 + [below] * 3)
    keep = same_side(decoded, [np.array([[0.0, 0.0], [0.1, 0.0]])], reach=0.6)
    assert keep.tolist() == [True] * 5 + [False] * 3
    # A region no sample comes near does not split them.
    assert same_side(decoded, [np.array([[5.0, 5.0]])], reach=0.6).all()


RADIUS = 0.16


def test_the_side_route_never_averages_across_an_inhibited_region():
    """A blob on the straight line: lookahead samples pass it on both sides; their
    plain average (the control) cuts through it, the side route's never does."""
    def worst(route):
        planner = PlannerParams(method="lookahead", route=route)
        srnn = Srnn(NetworkParams(), planner, LearnerParams(enabled=False),
                    [[-0.6, 0.0], [0.6, 0.0]], np.random.default_rng(0))
        weights = np.array(srnn.initial_weights())
        blob = np.flatnonzero(np.linalg.norm(srnn.grid.positions - [-0.25, 0.0], axis=1)
                              < RADIUS)
        weights[:, blob] -= 10.0
        rng = np.random.default_rng(3)
        closest = []
        for _ in range(20):
            plan, _, _ = srnn.plan(weights, np.array([-0.6, 0.0]), 1, rng)
            closest.append(np.linalg.norm(plan.positions - [-0.25, 0.0], axis=1).min())
        return min(closest)

    assert worst("average") < 0.5 * RADIUS  # through the middle of the blob
    assert worst("side") > RADIUS


@pytest.mark.parametrize("reopen_after, stalled_for, closed", [
    (0.0, 60.0, 9),    # off: the stall changes nothing
    (10.0, 5.0, 9),    # before reopen_after: the whole inhibited blob is closed
    (10.0, 20.0, 1),   # a full stall: only the deepest neuron stays closed
])
def test_a_stall_gives_the_vetos_margin_back(reopen_after, stalled_for, closed):
    """planner.reopen_after: a blob learned -X deep at its centre and -0.6 X around it
    (scripted weights, dense) is closed whole while the task progresses, and down to its
    centre once no via point has been reached for twice reopen_after."""
    planner = PlannerParams(reopen_after=reopen_after, route="side")
    srnn = Srnn(NetworkParams(weight_storage="dense"), planner, LearnerParams(),
                [[0.6, 0.0]], np.random.default_rng(0))
    weights = np.array(srnn.initial_weights(), dtype=float)
    centre = int(srnn.grid.nearest(np.array([[0.0, 0.0]]))[0])
    ring = (np.linalg.norm(srnn.grid.positions - srnn.grid.positions[centre], axis=1)
            <= 1.5 * srnn.grid.spacing)
    weights[:, ring] -= 0.6 * 200.0
    weights[:, centre] -= 0.4 * 200.0
    _, blobs = srnn._look_ahead(weights, np.array([-0.6, 0.0]), 0, np.random.default_rng(1),
                                None, stalled_for)
    assert sum(len(b) for b in blobs) == closed
