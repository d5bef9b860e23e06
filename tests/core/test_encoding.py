import numpy as np

from srnn_drake.core.encoding import SpikeTrains, encode, transition_pairs
from srnn_drake.core.grid import StateGrid


def line(steps=16):
    return np.column_stack([np.linspace(-0.5, 0.5, steps + 1), np.zeros(steps + 1)])


def test_categorical_encoding_one_spike_per_step_near_the_trajectory():
    grid = StateGrid(15)
    trains = encode(line(), grid, 2 * grid.spacing, 50, np.random.default_rng(0))
    assert trains.neuron.size == 50 * 17
    counts = np.bincount(trains.replay * 17 + trains.step, minlength=50 * 17)
    assert np.all(counts == 1)
    distance = np.linalg.norm(grid.positions[trains.neuron] - line()[trains.step], axis=1)
    assert distance.max() <= 3 * 2 * grid.spacing + 1e-9
    assert distance.mean() < 2 * 2 * grid.spacing


def test_poisson_encoding_about_one_spike_per_step():
    grid = StateGrid(15)
    trains = encode(line(), grid, 2 * grid.spacing, 400, np.random.default_rng(0),
                    mode="poisson")
    mean_count = trains.neuron.size / (400 * 17)
    assert 0.9 < mean_count < 1.1


def test_transition_pairs_join_within_replays():
    # Replay 0: step0 {1, 2}, step1 {3}; replay 1: step0 {4}, step1 {5, 6}.
    trains = SpikeTrains(replay=np.array([0, 0, 0, 1, 1, 1]), step=np.array([0, 0, 1, 0, 1, 1]),
                         neuron=np.array([1, 2, 3, 4, 5, 6]), replays=2, steps=2)
    pre, post, t = transition_pairs(trains)
    assert sorted(zip(pre.tolist(), post.tolist())) == [(1, 3), (2, 3), (4, 5), (4, 6)]
    assert np.all(t == 1)


def test_transition_pairs_categorical_are_consecutive_steps():
    grid = StateGrid(9)
    trains = encode(line(5), grid, 0.2, 3, np.random.default_rng(2))
    pre, post, t = transition_pairs(trains)
    neuron = trains.neuron.reshape(3, 6)
    expected = sorted((neuron[r, s - 1], neuron[r, s], s) for r in range(3) for s in range(1, 6))
    assert sorted(zip(pre.tolist(), post.tolist(), t.tolist())) == expected
