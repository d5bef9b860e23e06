"""Saving and loading a trained network to one ``.npz`` file.

The file holds the recurrent weights, the grid size, the network parameters
(as JSON) and a format version. Loading checks all of them and says what is
wrong and what was expected.
"""

from __future__ import annotations

import dataclasses
import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from srnn_drake.core.errors import ModelFileError
from srnn_drake.core.files import atomic_write
from srnn_drake.core.params import NetworkParams

FORMAT_VERSION = 1
_MAGIC = "srnn_drake.model"


@dataclass
class SavedModel:
    """A model read back from disk."""

    weights: np.ndarray
    network: NetworkParams
    format_version: int


def save_model(path: str | os.PathLike, weights: np.ndarray, network: NetworkParams) -> Path:
    """Write the model atomically (temporary file, then rename); returns the path."""
    k = network.grid_size ** 2
    if weights.shape != (k, k):
        raise ValueError(f"weights shape {weights.shape} does not match grid_size "
                         f"{network.grid_size} (expected {(k, k)})")

    def write(f) -> None:
        np.savez(f, magic=np.array(_MAGIC), format_version=np.array(FORMAT_VERSION),
                 grid_size=np.array(network.grid_size), weights=weights,
                 network=np.array(json.dumps(dataclasses.asdict(network))))

    return atomic_write(path, write)


def load_model(path: str | os.PathLike, expected_grid_size: int | None = None) -> SavedModel:
    """Read a model written by :func:`save_model`.

    Raises:
        ModelFileError: missing or damaged file, wrong format version, or a
            grid size other than ``expected_grid_size``.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file {path} does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            fields = {key: data[key] for key in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ModelFileError(f"model file {path} is damaged or not an .npz file ({exc})") from None
    missing = {"magic", "format_version", "grid_size", "weights", "network"} - fields.keys()
    if missing or str(fields["magic"]) != _MAGIC:
        raise ModelFileError(f"{path} is not an srnn_drake model file "
                             f"(missing fields: {sorted(missing) or 'magic'})")
    version = int(fields["format_version"])
    if version != FORMAT_VERSION:
        raise ModelFileError(f"model file {path} has format version {version}; "
                             f"this srnn_drake reads version {FORMAT_VERSION}")
    grid_size = int(fields["grid_size"])
    if expected_grid_size is not None and grid_size != expected_grid_size:
        raise ModelFileError(f"model file {path} has grid size {grid_size}; "
                             f"the scenario expects network.grid_size = {expected_grid_size}")
    weights = fields["weights"]
    if weights.shape != (grid_size ** 2, grid_size ** 2) or not np.all(np.isfinite(weights)):
        raise ModelFileError(f"model file {path} has weights of shape {weights.shape} "
                             f"(expected {(grid_size ** 2,) * 2}, all finite)")
    try:
        network = NetworkParams(**json.loads(str(fields["network"])))
    except (TypeError, ValueError) as exc:
        raise ModelFileError(
            f"model file {path} has unreadable network parameters ({exc})") from None
    return SavedModel(weights=weights, network=network, format_version=version)
