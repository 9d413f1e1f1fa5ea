"""Atomic file writes: a reader (or a run resumed after a crash) sees the old file or the new
one, never half of one.

Every writer goes through ``_replace``: a temporary file next to ``path`` named
``.<name>.<random><suffix>`` (it keeps ``path``'s suffix: SB3 and NumPy append one to a name
without it; ``learn.data.shards`` recognises left-overs of a killed run by this pattern), filled,
fsynced, given the mode of the file it replaces (0644 for a new one, where mkstemp gives 0600),
then ``os.replace``d into place — atomic on POSIX and Windows within one file system. Missing
parent folders are created. On any failure the temporary file is removed and the old file
stays.

- ``atomic_write(path, write)``: ``write(f)`` gets the open temporary file (text or binary);
- ``atomic_write_path(path, fill)``: ``fill(tmp)`` gets the temporary *path*, for libraries
  that open the file themselves (``zipfile``, ``np.savez``);
- ``atomic_write_text``, ``atomic_write_bytes``, ``atomic_write_json``: whole contents.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

PathLike = str | os.PathLike[str]


def _replace(path: PathLike, fill: Callable[[str], object]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        fill(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, path.stat().st_mode & 0o7777 if path.exists() else 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write(path: PathLike, write: Callable[[IO[Any]], object], *,
                 binary: bool = False) -> Path:
    """Call ``write(file)`` on the open temporary file (UTF-8 text, or bytes with
    ``binary``), then move it into place."""
    def fill(tmp: str) -> None:
        with open(tmp, "wb" if binary else "w",
                  **({} if binary else {"encoding": "utf-8"})) as f:
            write(f)
    return _replace(path, fill)


def atomic_write_path(path: PathLike, fill: Callable[[str], object]) -> Path:
    """Call ``fill(tmp_path)``, which writes the temporary file itself, then move it into
    place."""
    return _replace(path, fill)


def atomic_write_text(path: PathLike, text: str) -> Path:
    return atomic_write(path, lambda f: f.write(text))


def atomic_write_bytes(path: PathLike, data: bytes) -> Path:
    return atomic_write(path, lambda f: f.write(data), binary=True)


def atomic_write_json(path: PathLike, obj: Any) -> Path:
    """``obj`` as indented JSON with sorted keys."""
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")
