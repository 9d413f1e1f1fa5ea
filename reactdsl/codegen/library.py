"""A loaded, checked library of compiled functions.

:meth:`Library.open` refuses (with :class:`StaleLibrary`) anything it cannot trust: no or
malformed manifest, another cache key, a library file whose sha256 differs from the
manifest's (truncated, corrupted, replaced), a file the dynamic loader rejects, missing
symbols, or signatures that differ from the manifest. The builder then rebuilds.
"""

from __future__ import annotations

import ctypes
from collections.abc import Iterator
from pathlib import Path

from .cache_key import file_sha256
from .compiled_function import CompiledFunction
from .errors import CodegenError
from .manifest import Manifest


class StaleLibrary(CodegenError):
    """A cached library that is missing, incomplete, corrupted or for another key."""


class Library:
    """Compiled functions by original name (``lib["mode 3"]``); C names work too.

    ``from_cache`` tells whether the build was served from the cache; ``timings_s`` holds
    the wall times of this build's steps (``key``, ``codegen``, ``compile``, ``load``).
    """

    def __init__(self, folder: Path, manifest: Manifest, handle: ctypes.CDLL,
                 functions: dict[str, CompiledFunction]) -> None:
        self.folder = folder
        self.manifest = manifest
        self._handle = handle
        self.functions = functions
        self._by_c_name = {f.c_name: f for f in functions.values()}
        self.from_cache = False
        self.timings_s: dict[str, float] = {}

    @property
    def library_path(self) -> Path:
        """The shared library file."""
        return self.folder / self.manifest.library

    @property
    def key(self) -> str:
        """The cache key this library was built for."""
        return self.manifest.key

    @classmethod
    def open(cls, folder: str | Path, key: str | None = None) -> Library:
        """Load the library described by ``folder/manifest.json``, checking it first.

        With ``key`` the manifest must be for that cache key. Raises :class:`StaleLibrary`
        when anything does not check out.
        """
        folder = Path(folder).resolve()
        try:
            manifest = Manifest.read(folder)
        except FileNotFoundError:
            raise StaleLibrary(f"no manifest in {folder}") from None
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise StaleLibrary(f"unreadable manifest in {folder}: {exc}") from None
        if key is not None and manifest.key != key:
            raise StaleLibrary(f"{folder} holds key {manifest.key[:12]}, not {key[:12]}")
        so = folder / manifest.library
        try:
            digest = file_sha256(so)
        except OSError as exc:
            raise StaleLibrary(f"cannot read {so}: {exc}") from None
        if digest != manifest.library_sha256:
            raise StaleLibrary(f"{so} is corrupted (sha256 {digest[:12]}, "
                               f"manifest says {manifest.library_sha256[:12]})")
        try:
            handle = ctypes.CDLL(str(so))
        except OSError as exc:
            raise StaleLibrary(f"cannot load {so}: {exc}") from None
        functions: dict[str, CompiledFunction] = {}
        try:
            for entry in manifest.functions:
                f = CompiledFunction(handle, entry.c_name, entry.name)
                sig = f.signature()
                if sig["inputs"] != entry.inputs or sig["outputs"] != entry.outputs:
                    raise StaleLibrary(f"{so}: signature of {entry.c_name} differs "
                                       "from the manifest")
                functions[entry.name] = f
        except CodegenError as exc:
            for f in functions.values():
                f.close()
            _dlclose(handle)
            raise StaleLibrary(str(exc)) from None
        return cls(folder, manifest, handle, functions)

    def __getitem__(self, name: str) -> CompiledFunction:
        if name in self.functions:
            return self.functions[name]
        if name in self._by_c_name:
            return self._by_c_name[name]
        raise KeyError(f"no function {name!r} in {self.library_path.name} "
                       f"(has {sorted(self.functions)})")

    def __contains__(self, name: object) -> bool:
        return name in self.functions or name in self._by_c_name

    def __iter__(self) -> Iterator[str]:
        return iter(self.functions)

    def __len__(self) -> int:
        return len(self.functions)

    def close(self) -> None:
        """Release every function and unload the library (``dlclose``). Functions of a
        closed library raise :class:`CodegenError` when called."""
        if self._handle is None:
            return
        for f in self.functions.values():
            f.close()
        _dlclose(self._handle)
        self._handle = None

    def __enter__(self) -> Library:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return (f"Library({self.manifest.name!r}, {len(self)} functions, "
                f"{self.library_path}, from_cache={self.from_cache})")


def _dlclose(handle: ctypes.CDLL) -> None:
    import _ctypes

    closer = getattr(_ctypes, "dlclose", None)
    if closer is not None:
        closer(handle._handle)
