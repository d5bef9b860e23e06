"""Where the packaged data folders are: ``diagrams/`` (scenarios) and ``models/`` (the arm).

Installed, they are the data packages ``srnn_drake.diagrams`` and
``srnn_drake.models`` (pyproject maps the repository's top-level folders to
them). When ``srnn_drake`` is imported from a checkout instead (``python -m
srnn_drake`` at the repository root, where the local ``srnn_drake/`` comes
first on ``sys.path``), those subpackages do not exist, and the checkout's
top-level folders are used.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

#: The data packages and the file each must hold.
DATA_FOLDERS = {"diagrams": "online_adaptation.yaml", "models": "package.xml"}


def packaged_folder(name: str) -> Path:
    """The folder of the data package ``srnn_drake.<name>`` (``diagrams`` or ``models``)."""
    if name not in DATA_FOLDERS:
        raise ValueError(f"unknown data folder {name!r}; allowed: {sorted(DATA_FOLDERS)}")
    # The folder beside the imported code wins: an editable install maps the
    # data packages to its own checkout, which need not be the one imported
    # (another worktree first on PYTHONPATH).
    beside = Path(__file__).resolve().parent.parent / name
    if (beside / DATA_FOLDERS[name]).is_file():
        return beside
    try:
        folder = Path(str(importlib.resources.files(f"srnn_drake.{name}")))
        if (folder / DATA_FOLDERS[name]).is_file():
            return folder
    except ModuleNotFoundError:
        pass
    checkout = Path(__file__).resolve().parent.parent / name
    if (checkout / DATA_FOLDERS[name]).is_file():
        return checkout
    raise FileNotFoundError(
        f"srnn_drake's {name}/ folder is missing: neither the package srnn_drake.{name} nor "
        f"{checkout} holds {DATA_FOLDERS[name]}; reinstall with pip install .")
