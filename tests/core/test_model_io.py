import numpy as np
import pytest

from srnn_drake.core.errors import ModelFileError
from srnn_drake.core.grid import StateGrid, recurrent_weights
from srnn_drake.core import model_io
from srnn_drake.core.model_io import load_model, save_model
from srnn_drake.core.params import NetworkParams


@pytest.fixture
def saved(tmp_path):
    network = NetworkParams(grid_size=5, recurrent_gain=12.0)
    weights = recurrent_weights(StateGrid(5), network)
    weights[3, 4] = -7.25
    return save_model(tmp_path / "m.npz", weights, network), weights, network


def test_round_trip(saved):
    path, weights, network = saved
    model = load_model(path, expected_grid_size=5)
    np.testing.assert_array_equal(model.weights, weights)
    assert model.network == network
    assert model.format_version == model_io.FORMAT_VERSION
    assert not list(path.parent.glob(".*tmp"))


def test_wrong_grid_size(saved):
    with pytest.raises(ModelFileError, match="grid size 5.*grid_size = 15"):
        load_model(saved[0], expected_grid_size=15)


def test_wrong_version(saved, monkeypatch):
    path, weights, network = saved
    monkeypatch.setattr(model_io, "FORMAT_VERSION", 99)
    save_model(path, weights, network)
    monkeypatch.undo()
    with pytest.raises(ModelFileError, match="format version 99.*reads versions"):
        load_model(path)


def test_missing_truncated_and_foreign_files(saved, tmp_path):
    with pytest.raises(ModelFileError, match="does not exist"):
        load_model(tmp_path / "nope.npz")
    data = saved[0].read_bytes()
    truncated = tmp_path / "t.npz"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(ModelFileError, match="damaged"):
        load_model(truncated)
    foreign = tmp_path / "f.npz"
    np.savez(foreign, weights=np.zeros((4, 4)))
    with pytest.raises(ModelFileError, match="not an srnn_drake model"):
        load_model(foreign)


@pytest.mark.parametrize("content", [b"# README\n\nsome text\n", b"", b"\x93NUMPY\x01\x00"])
def test_files_that_are_not_ours_say_so(tmp_path, content):
    """Text, empty or .npy files: not numpy's allow_pickle advice, but what they are."""
    path = tmp_path / "README.md"
    path.write_bytes(content)
    with pytest.raises(ModelFileError, match="^.*README.md is not an srnn_drake model file") as info:
        load_model(path)
    assert "pickle" not in str(info.value)
    with pytest.raises(ModelFileError, match="is not a file"):
        load_model(tmp_path)


def test_save_checks_shape(tmp_path):
    with pytest.raises(ValueError, match="does not match grid_size"):
        save_model(tmp_path / "x.npz", np.zeros((4, 4)), NetworkParams(grid_size=5))


def test_stop_positions_round_trip_and_default_to_none(tmp_path):
    network = NetworkParams(grid_size=5)
    weights = np.zeros((25, 25))
    stops = np.array([[0.1, 0.2], [-0.3, 0.4]])
    with_stops = load_model(save_model(tmp_path / "s.npz", weights, network, stops))
    np.testing.assert_array_equal(with_stops.stops, stops)
    assert load_model(save_model(tmp_path / "n.npz", weights, network)).stops.shape == (0, 2)
