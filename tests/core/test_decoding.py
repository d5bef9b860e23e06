import numpy as np

from srnn_drake.core.decoding import causal_kernel, decode


def test_kernel_is_causal_half_gaussian():
    g = causal_kernel(2.0)
    assert g[0] == 1.0 and len(g) == 7
    assert np.all(np.diff(g) < 0)


def test_constant_spikes_decode_to_their_position():
    sums = np.tile([0.3, -0.2], (2, 10, 1))
    counts = np.ones((2, 10))
    np.testing.assert_allclose(decode(sums, counts, 2.0), sums)


def test_decoding_does_not_see_the_future():
    sums = np.zeros((1, 12, 2))
    counts = np.ones((1, 12))
    sums[0, 8:] = [1.0, 1.0]
    out = decode(sums, counts, 2.0)
    np.testing.assert_allclose(out[0, :8], 0.0)
    assert np.all(np.diff(out[0, 8:, 0]) > 0) and out[0, -1, 0] < 1.0


def test_steps_without_spikes_keep_the_previous_position():
    sums = np.zeros((1, 20, 2))
    counts = np.zeros((1, 20))
    sums[0, 0], counts[0, 0] = [0.5, 0.5], 1.0
    out = decode(sums, counts, 1.0)
    np.testing.assert_allclose(out[0], np.tile([0.5, 0.5], (20, 1)))
