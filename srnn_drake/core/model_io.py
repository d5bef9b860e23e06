"""Saving and loading a trained network to one ``.npz`` file.

The file holds the recurrent weights, the grid size, the network parameters
(as JSON) and a format version. Loading checks all of them and says what is
wrong and what was expected.

Format 2 adds ``storage``: "dense" files hold the (K, K) matrix in
``weights``; "banded" files hold the (K, M) stencil values in ``weights``
plus ``band_radius``, ``band_far``, ``band_dropped`` and the extra pairs
``band_extra_pre``, ``band_extra_post``, ``band_extra_delta`` (see
``core/weights.py``); "plane_depth" files (a 3-D grid's factorized code) hold
the plane block in ``weights`` and ``factor_dd``, ``factor_dp``, ``factor_pd``
(``core/factorized.py``). Format 1 files (always dense) still load.

Optional in either format: ``stop_positions`` (M, 2), the safety-stop
positions the network experienced, which lifelong forgetting spares
(``core/lifelong.py``); files without it load with none.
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
from srnn_drake.core.factorized import FactorWeights
from srnn_drake.core.files import atomic_write
from srnn_drake.core.params import NetworkParams
from srnn_drake.core.weights import BandedWeights, stencil

FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
_MAGIC = "srnn_drake.model"
# Every .npz file is a zip archive and starts with these bytes.
_ZIP_MAGIC = b"PK\x03\x04"


@dataclass
class SavedModel:
    """A model read back from disk (weights in the file's representation)."""

    weights: np.ndarray | BandedWeights | FactorWeights
    network: NetworkParams
    format_version: int
    stops: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 2)))


def save_model(path: str | os.PathLike, weights: np.ndarray | BandedWeights,
               network: NetworkParams, stops: np.ndarray | None = None,
               dims: tuple[int, ...] | None = None) -> Path:
    """Write the model atomically (temporary file, then rename); returns the path.

    Args:
        stops: (M, D) stop positions the network experienced, if any.
        dims: the grid's neurons per axis (``StateGrid.dims``); None: n x n.
            A 3-D grid is saved with ``grid_dims``.
    """
    dims = tuple(int(v) for v in (dims or (network.grid_size, network.grid_size)))
    k = int(np.prod(dims))
    if weights.shape != (k, k):
        grid = (f"grid_size {network.grid_size}" if len(dims) == 2
                else f"the grid {' x '.join(map(str, dims))}")
        raise ValueError(f"weights shape {weights.shape} does not match {grid} "
                         f"(expected {(k, k)})")
    if isinstance(weights, FactorWeights):
        fields = {"storage": np.array("plane_depth"), "weights": weights.pp,
                  "factor_dd": weights.dd, "factor_dp": weights.dp, "factor_pd": weights.pd}
    elif isinstance(weights, BandedWeights):
        fields = {"storage": np.array("banded"), "weights": weights.values,
                  "band_radius": np.array(weights.radius), "band_far": np.array(weights.far),
                  "band_dropped": np.array(weights.dropped),
                  "band_extra_pre": weights.extra_pre, "band_extra_post": weights.extra_post,
                  "band_extra_delta": weights.extra_delta}
    else:
        fields = {"storage": np.array("dense"), "weights": np.asarray(weights)}
    if stops is not None:
        fields["stop_positions"] = np.asarray(stops, dtype=float).reshape(-1, len(dims))
    if len(dims) != 2:
        fields["grid_dims"] = np.array(dims)

    def write(f) -> None:
        np.savez(f, magic=np.array(_MAGIC), format_version=np.array(FORMAT_VERSION),
                 grid_size=np.array(network.grid_size),
                 network=np.array(json.dumps(dataclasses.asdict(network))), **fields)

    return atomic_write(path, write)


def _read_factor(path: Path, fields: dict, dims: tuple[int, ...]) -> FactorWeights:
    """The four blocks of a ``plane_depth`` model of an n x n x L grid."""
    plane, layers = dims[0] * dims[1], dims[2]
    shapes = {"weights": (plane, plane), "factor_dd": (layers, layers),
              "factor_dp": (layers, plane), "factor_pd": (plane, layers)}
    for name, shape in shapes.items():
        block = fields.get(name)
        if block is None or block.shape != shape or not np.all(np.isfinite(block)):
            raise ModelFileError(f"model file {path} has a damaged plane_depth block {name} "
                                 f"(expected shape {shape}, all finite)")
    return FactorWeights(*(np.array(fields[name], dtype=float) for name in shapes))


def _read_weights(path: Path, fields: dict, version: int,
                  grid_size: int) -> np.ndarray | BandedWeights:
    storage = "dense" if version == 1 else str(fields.get("storage", ""))
    weights = fields["weights"]
    k = grid_size ** 2
    if storage == "dense":
        if weights.shape != (k, k) or not np.all(np.isfinite(weights)):
            raise ModelFileError(f"model file {path} has weights of shape {weights.shape} "
                                 f"(expected {(k, k)}, all finite)")
        return weights
    band_fields = {"band_radius", "band_far", "band_dropped", "band_extra_pre",
                   "band_extra_post", "band_extra_delta"}
    if storage != "banded" or not band_fields <= fields.keys():
        raise ModelFileError(f"model file {path} has unknown weight storage {storage!r} "
                             "(expected 'dense' or 'banded' with band_radius/band_far)")
    radius = int(fields["band_radius"])
    expected = stencil(grid_size, radius).post.shape if radius >= 1 else None
    valid = stencil(grid_size, radius).valid if radius >= 1 else None
    if (expected is None or weights.shape != expected
            or not np.all(np.isfinite(weights[valid]))
            or not np.isfinite(float(fields["band_far"]))):
        raise ModelFileError(f"model file {path} has banded weights of shape {weights.shape} "
                             f"(expected {expected}, finite on the grid)")
    pre, post = fields["band_extra_pre"], fields["band_extra_post"]
    delta = fields["band_extra_delta"]
    if (not pre.shape == post.shape == delta.shape or pre.ndim != 1
            or (pre.size and (min(pre.min(), post.min()) < 0 or max(pre.max(), post.max()) >= k))
            or not np.all(np.isfinite(delta))):
        raise ModelFileError(f"model file {path} has damaged extra pairs of banded weights")
    return BandedWeights(grid_size, radius, float(fields["band_far"]), weights.copy(),
                         float(fields["band_dropped"]), pre, post, delta)


def load_model(path: str | os.PathLike, expected_grid_size: int | None = None,
               expected_dims: tuple[int, ...] | None = None) -> SavedModel:
    """Read a model written by :func:`save_model` (format 1 or 2).

    Raises:
        ModelFileError: missing or damaged file, wrong format version, or a
            grid size other than ``expected_grid_size`` (or grid dims other
            than ``expected_dims``: a 2-D model in a 3-D scenario or back).
    """
    path = Path(path)
    if not path.exists():
        raise ModelFileError(f"model file {path} does not exist")
    if not path.is_file():
        raise ModelFileError(f"model file {path} is not a file")
    with open(path, "rb") as f:
        if f.read(4) != _ZIP_MAGIC:
            raise ModelFileError(f"{path} is not an srnn_drake model file (not an .npz archive)")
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
    if version not in READABLE_VERSIONS:
        raise ModelFileError(f"model file {path} has format version {version}; "
                             f"this srnn_drake reads versions {list(READABLE_VERSIONS)}")
    grid_size = int(fields["grid_size"])
    if expected_grid_size is not None and grid_size != expected_grid_size:
        raise ModelFileError(f"model file {path} has grid size {grid_size}; "
                             f"the scenario expects network.grid_size = {expected_grid_size}")
    dims = tuple(int(v) for v in fields.get("grid_dims", np.array([grid_size, grid_size])))
    if expected_dims is not None and dims != tuple(expected_dims):
        raise ModelFileError(f"model file {path} has a {' x '.join(map(str, dims))} grid; "
                             f"the scenario expects {' x '.join(map(str, expected_dims))}")
    if len(dims) == 3 and str(fields.get("storage", "")) == "plane_depth":
        weights = _read_factor(path, fields, dims)
    elif len(dims) != 2:
        weights = fields["weights"]
        k = int(np.prod(dims))
        if weights.shape != (k, k) or not np.all(np.isfinite(weights)):
            raise ModelFileError(f"model file {path} has weights of shape {weights.shape} "
                                 f"(expected {(k, k)}, all finite)")
    else:
        weights = _read_weights(path, fields, version, grid_size)
    try:
        network = NetworkParams(**json.loads(str(fields["network"])))
    except (TypeError, ValueError) as exc:
        raise ModelFileError(
            f"model file {path} has unreadable network parameters ({exc})") from None
    stops = np.asarray(fields.get("stop_positions", np.zeros((0, len(dims)))), dtype=float)
    if stops.ndim != 2 or stops.shape[1] != len(dims) or not np.all(np.isfinite(stops)):
        raise ModelFileError(f"model file {path} has stop_positions of shape {stops.shape} "
                             f"(expected (M, {len(dims)}), finite)")
    return SavedModel(weights=weights, network=network, format_version=version, stops=stops)
