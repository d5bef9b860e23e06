"""Writing files atomically: a temporary name in the same folder, then a rename.

A crash or Ctrl-C never leaves a half-written file under the final name.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | os.PathLike, write: Callable[[BinaryIO], None]) -> Path:
    """Call ``write(file)`` on a temporary file, then rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda f: f.write(text.encode()))


def make_private_dir_public(path: Path) -> None:
    """Give a ``tempfile.mkdtemp`` folder the permissions a normal mkdir would."""
    path.chmod(0o777 & ~_umask())


def portable_path(path: str | os.PathLike, start: str | os.PathLike | None = None) -> str:
    """``path`` as a command line should record it: relative to ``start`` (the
    current folder by default) when it lies inside it, so that the command reruns
    as written from there on another machine; unchanged otherwise."""
    start = Path(start) if start is not None else Path.cwd()
    absolute = Path(os.path.abspath(path))
    try:
        return absolute.relative_to(os.path.abspath(start)).as_posix() or "."
    except ValueError:
        return str(path)
