"""Pickle-free files of named arrays plus JSON: what policies and checkpoints are made of.

A file is a zip archive (stored, not compressed) holding

- ``<name>.json`` entries: JSON documents, each a mapping;
- ``arrays/<key>.npy`` entries: one array each in NumPy's ``.npy`` format, written and read
  with ``allow_pickle=False`` — numeric dtypes only, no object arrays.

Reading never runs code from the file: JSON is parsed by ``json``, arrays by
``numpy.lib.format.read_array(allow_pickle=False)``, and any other entry, an unknown JSON
name, an odd array key, a non-numeric dtype or a file larger than ``MAX_BYTES`` unpacked is
refused with ``ArrayZipError``. This replaces Stable-Baselines3's ``save``/``load``, whose
``data`` entry is unpickled with cloudpickle (a crafted file runs arbitrary code on load).
"""

from __future__ import annotations

import io
import json
import re
import zipfile
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import ReactdslError
from ...files import atomic_write_path

ARRAY_DIR = "arrays/"
MAX_BYTES = 1 << 30
"""Largest total unpacked size read (1 GiB): a policy of the paper's size is ~0.5 MiB."""
_KEY = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,199}")
_NUMERIC = "biuf"  # bool, signed, unsigned, float dtype kinds


class ArrayZipError(ReactdslError, ValueError):
    """The file is not a well-formed array zip (or holds something it must not)."""


def write_array_zip(path: str | Path, documents: Mapping[str, Any],
                    arrays: Mapping[str, np.ndarray]) -> Path:
    """Atomically write ``documents`` (name → JSON-able mapping) and ``arrays`` to ``path``."""
    for key in arrays:
        if not _KEY.fullmatch(key):
            raise ValueError(f"array key {key!r} is not [A-Za-z0-9_.-]+")

    def write(tmp: str) -> None:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_STORED) as z:
            for name, doc in documents.items():
                z.writestr(f"{name}.json", json.dumps(doc, indent=1))
            for key, arr in arrays.items():
                a = np.ascontiguousarray(arr)
                if a.dtype.kind not in _NUMERIC:
                    raise ValueError(f"array {key!r} has dtype {a.dtype}, not numeric")
                buf = io.BytesIO()
                np.lib.format.write_array(buf, a, allow_pickle=False)
                z.writestr(f"{ARRAY_DIR}{key}.npy", buf.getvalue())

    return atomic_write_path(path, write)


def read_array_zip(path: str | Path, documents: Iterable[str]
                   ) -> tuple[dict[str, dict[str, Any]], dict[str, np.ndarray]]:
    """The JSON documents (each of ``documents`` must be there) and arrays of ``path``.

    Raises ``ArrayZipError`` (with the path and what is wrong) for anything else."""
    path = Path(path)
    wanted = {f"{d}.json": d for d in documents}
    docs: dict[str, dict[str, Any]] = {}
    arrays: dict[str, np.ndarray] = {}
    try:
        with zipfile.ZipFile(path) as z:
            infos = z.infolist()
            if sum(i.file_size for i in infos) > MAX_BYTES:
                raise ArrayZipError(f"{path}: unpacks to more than {MAX_BYTES >> 20} MiB")
            for info in infos:
                name = info.filename
                if name in wanted:
                    doc = json.loads(z.read(info).decode("utf-8"))
                    if not isinstance(doc, dict):
                        raise ArrayZipError(f"{path}: {name}: expected a JSON object, got "
                                            f"{type(doc).__name__}")
                    docs[wanted[name]] = doc
                elif name.startswith(ARRAY_DIR) and name.endswith(".npy"):
                    key = name[len(ARRAY_DIR):-4]
                    if not _KEY.fullmatch(key) or key in arrays:
                        raise ArrayZipError(f"{path}: odd array entry {name!r}")
                    arrays[key] = _read_npy(path, name, z.read(info))
                else:
                    raise ArrayZipError(f"{path}: unexpected entry {name!r} (a file of this "
                                        f"kind holds only {', '.join(sorted(wanted))} and "
                                        f"{ARRAY_DIR}*.npy)")
    except ArrayZipError:
        raise
    except Exception as exc:  # noqa: BLE001 - zipfile/json/numpy on a damaged file: any error
        # (BadZipFile, NotImplementedError for odd versions, struct.error, EOFError, ...)
        raise ArrayZipError(f"{path}: unreadable ({type(exc).__name__}: {exc})") from None
    missing = sorted(set(wanted.values()) - set(docs))
    if missing:
        raise ArrayZipError(f"{path}: no {', '.join(m + '.json' for m in missing)} entry")
    return docs, arrays


def _read_npy(path: Path, name: str, data: bytes) -> np.ndarray:
    try:
        arr = np.lib.format.read_array(io.BytesIO(data), allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise ArrayZipError(f"{path}: {name}: not a plain .npy array ({exc})") from None
    if arr.dtype.kind not in _NUMERIC:
        raise ArrayZipError(f"{path}: {name}: dtype {arr.dtype} is not numeric")
    return arr
