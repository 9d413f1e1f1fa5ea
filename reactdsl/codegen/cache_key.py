"""The cache key: a sha256 over everything that affects the compiled library.

The key is the sha256 of a canonical JSON document holding

* the caller's *key parts* (spec JSON, URDF and mesh file contents, ...: whatever
  determines the CasADi functions), or, when the caller gives none, the generated C source;
* the library name and the sanitised function names (when known up front);
* the reactdsl and CasADi versions, the codegen options and the C types;
* the compiler's ``--version`` output, its command line and the flags;
* :data:`FORMAT` (bumped whenever this package changes what it writes).

With key parts the key is known **without generating C** (which is slow for big
functions), so a cache hit never touches CasADi's code generator. The caller is then
responsible for the key parts determining the functions completely.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import casadi as ca

from .. import __version__
from .c_compiler import Compiler
from .source import CODEGEN_OPTIONS

FORMAT = 1
"""Version of the on-disk layout and of the key recipe."""

KeyParts = Mapping[str, Any]


def canonical(value: Any) -> Any:
    """A JSON-able, deterministic form of one key part.

    ``bytes`` → ``{"sha256": ...}``; a :class:`~pathlib.Path` → the sha256 of the file's
    content (``{"file_sha256": ...}``; the path itself is not part of the key); mappings
    (keys as strings, sorted on output), lists/tuples, str, int, float, bool and None as
    themselves. Anything else raises ``TypeError`` (a ``repr`` could hold memory addresses
    and make the key change from run to run).
    """
    if isinstance(value, bytes | bytearray | memoryview):
        return {"sha256": hashlib.sha256(bytes(value)).hexdigest()}
    if isinstance(value, Path):
        return {"file_sha256": file_sha256(value)}
    if isinstance(value, Mapping):
        return {str(k): canonical(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [canonical(v) for v in value]
    if value is None or isinstance(value, str | int | float | bool):
        return value
    raise TypeError(f"cache key part of type {type(value).__name__} is not hashable "
                    "deterministically; pass str, bytes, Path, numbers, lists or dicts")


def file_sha256(path: Path | str) -> str:
    """Hex sha256 of a file's content, read in 1 MiB blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def environment(compiler: Compiler) -> dict[str, Any]:
    """The tool part of the key: versions, codegen options, compiler and flags."""
    return {
        "format": FORMAT,
        "reactdsl": __version__,
        "casadi": ca.__version__,
        "codegen_options": CODEGEN_OPTIONS,
        "compiler": list(compiler.argv),
        "compiler_version": compiler.version(),
        "flags": list(compiler.flags),
    }


def cache_key(compiler: Compiler, *, key_parts: KeyParts | None = None,
              source: str | None = None, extra: Mapping[str, Any] | None = None) -> str:
    """Hex sha256 of ``key_parts`` (or the C ``source``), ``extra`` and :func:`environment`.

    Exactly one of ``key_parts`` and ``source`` is used: ``key_parts`` when given.
    """
    if key_parts is None and source is None:
        raise ValueError("cache_key needs key_parts or the generated source")
    doc = {
        "env": environment(compiler),
        "extra": canonical(dict(extra or {})),
        "parts": canonical(dict(key_parts)) if key_parts is not None else None,
        "source_sha256": (hashlib.sha256(source.encode()).hexdigest()
                          if key_parts is None and source is not None else None),
    }
    blob = json.dumps(doc, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
                      allow_nan=True)
    return hashlib.sha256(blob.encode()).hexdigest()
