"""The manifest (``manifest.json``) written next to every compiled library.

It is written last, so its presence marks a complete build, and it records what is needed
to check the library on load: the cache key, the library file and its sha256, and each
function's original name, C name and signature (input/output names, shapes, nonzeros).
It also records the tools (reactdsl, CasADi, compiler version, command, flags) and timings.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..files import atomic_write_text
from .cache_key import FORMAT

MANIFEST_NAME = "manifest.json"


@dataclass
class FunctionEntry:
    """One function: original name, exported C name, and signature."""

    name: str
    c_name: str
    inputs: list[dict[str, Any]]
    outputs: list[dict[str, Any]]


@dataclass
class Manifest:
    """Everything recorded about one build (see the module docstring)."""

    key: str
    key_mode: str                      # "parts" (caller's key parts) or "source" (C text)
    name: str                          # original library name
    library: str                       # file name of the .so, in the same folder
    library_sha256: str
    source: str                        # file name of the .c, in the same folder
    source_sha256: str
    functions: list[FunctionEntry]
    environment: dict[str, Any]        # versions, compiler, flags (see cache_key.environment)
    compile_command: list[str]
    timings_s: dict[str, float] = field(default_factory=dict)
    format: int = FORMAT

    @property
    def c_names(self) -> dict[str, str]:
        """Original function name → C identifier."""
        return {f.name: f.c_name for f in self.functions}

    def to_json(self) -> str:
        """Pretty JSON text."""
        return json.dumps(asdict(self), indent=2, sort_keys=True, ensure_ascii=False) + "\n"

    @classmethod
    def from_json(cls, text: str) -> Manifest:
        """Parse; ``ValueError`` (or ``KeyError``/``TypeError``) on anything malformed."""
        raw = json.loads(text)
        if not isinstance(raw, dict) or raw.get("format") != FORMAT:
            found = raw.get("format") if isinstance(raw, dict) else raw
            raise ValueError(f"manifest format {found!r} is not {FORMAT}")
        raw["functions"] = [FunctionEntry(**f) for f in raw["functions"]]
        m = cls(**raw)
        for fname in (m.library, m.source):
            if Path(fname).name != fname or fname in ("", ".", ".."):
                raise ValueError(f"manifest names a file outside its folder: {fname!r}")
        return m

    @classmethod
    def read(cls, folder: Path) -> Manifest:
        """The manifest in ``folder``."""
        return cls.from_json((folder / MANIFEST_NAME).read_text(encoding="utf-8"))

    def write(self, folder: Path) -> None:
        """Write atomically (temporary file, fsync, rename)."""
        atomic_write_text(folder / MANIFEST_NAME, self.to_json())
