import numpy as np

from srnn_drake.core.rejection import average_plan, pairwise_angles, select_samples


def two_mode_samples(rng, per_mode=20, steps=16):
    """Samples from (-0.5, 0) turning 60 degrees left or right of the +x axis."""
    samples = []
    for sign in (1.0, -1.0):
        for _ in range(per_mode):
            heading = sign * np.deg2rad(60) + 0.1 * rng.standard_normal()
            speed = 0.03 * (1 + 0.1 * rng.standard_normal())
            t = np.arange(steps + 1)[:, None]
            samples.append(np.array([-0.5, 0.0]) + speed * t * [np.cos(heading), np.sin(heading)])
    return np.array(samples)


def test_plan_follows_one_mode_and_stays_clear_of_the_point():
    point = np.array([-0.3, 0.0])  # on the naive average's path
    for seed in range(10):
        rng = np.random.default_rng(seed)
        decoded = two_mode_samples(rng)
        reference, keep = select_samples(decoded)
        ref_side = np.sign(decoded[reference, -1, 1])
        sides = np.sign(decoded[:, -1, 1])
        assert np.all(sides[keep] == ref_side)
        assert keep.sum() == 20
        plan = average_plan(decoded, keep)
        clearance = np.linalg.norm(plan - point, axis=1).min()
        naive = np.linalg.norm(decoded.mean(axis=0) - point, axis=1).min()
        assert naive < 0.03 and clearance > 0.15


def test_angles_and_zero_directions():
    a = pairwise_angles(np.array([[1.0, 0.0], [0.0, 2.0], [-1.0, 0.0], [0.0, 0.0]]))
    np.testing.assert_allclose(a[0, 1], np.pi / 2)
    np.testing.assert_allclose(a[0, 2], np.pi)
    np.testing.assert_allclose(a[3, :3], np.pi / 2)


def test_single_sample_is_kept():
    decoded = np.zeros((1, 5, 2))
    reference, keep = select_samples(decoded)
    assert reference == 0 and keep.tolist() == [True]
