"""Compiling the hand-written C/C++ of the controller into one shared library.

C files go through the project's C compiler (``codegen.Compiler``: ``$CC`` or gcc), C++ files
through ``$CXX`` or g++, each to an object file (C stays C: the DAQP sources are not valid
C++), then one link step (with the C++ driver when any C++ is involved, so its runtime is
linked). Objects are written in a private temporary folder beside the output; the caller
renames the library into place.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..codegen import CodegenError, Compiler

STDERR_TAIL = 4000


@dataclass(frozen=True)
class Unit:
    """One source file with the flags it needs beyond the library's (``-I``, ``-D``, ``-O``)."""

    path: Path
    flags: tuple[str, ...] = ()

    @property
    def cxx(self) -> bool:
        return self.path.suffix in (".cpp", ".cc", ".cxx")


def warning_flags() -> tuple[str, ...]:
    """-Werror in CI (``CI`` set), warnings only elsewhere (another compiler may warn where
    this one does not, and a user's first run must not fail on that)."""
    return ("-Wall", "-Wextra", "-Werror") if os.environ.get("CI") else ("-Wall",)


def cxx_command() -> list[str]:
    """The C++ compiler: ``$CXX`` or g++ (CodegenError when missing)."""
    argv = shlex.split(os.environ.get("CXX") or "g++")
    exe = shutil.which(argv[0]) if argv else None
    if exe is None:
        raise CodegenError("C++ compiler not found (install g++, or set CXX)")
    return [exe, *argv[1:]]


def cxx_version() -> str:
    """``$CXX --version`` (part of the cache key of libraries with C++ in them)."""
    cmd = [*cxx_command(), "--version"]
    proc = subprocess.run(cmd, capture_output=True, text=True, errors="replace", timeout=30,
                          check=False)
    return proc.stdout.strip()


def _run(cmd: list[str], timeout: float | None) -> None:
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, errors="replace",
                              timeout=timeout, check=False)
    except subprocess.TimeoutExpired as exc:
        raise CodegenError(f"compiler timed out after {timeout} s: {shlex.join(cmd)}") from exc
    except OSError as exc:
        raise CodegenError(f"cannot run the compiler: {shlex.join(cmd)}: {exc}") from exc
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout or "").strip()[-STDERR_TAIL:]
        raise CodegenError(f"compilation failed (exit status {proc.returncode}): "
                           f"{shlex.join(cmd)}\n{tail}")


def build_shared(units: Sequence[Unit], output: Path, compiler: Compiler, *,
                 link: Sequence[str] = (), timeout_s: float | None = 600) -> float:
    """Compile ``units`` and link them into the shared library ``output`` (written directly:
    give a temporary name and rename it). Returns the wall time in seconds."""
    t0 = time.perf_counter()
    cc = [compiler.executable, *compiler.argv[1:]]
    any_cxx = any(u.cxx for u in units)
    cxx = cxx_command() if any_cxx else []
    with tempfile.TemporaryDirectory(prefix=".obj-", dir=output.parent) as tmp:
        objects = []
        for i, u in enumerate(units):
            obj = Path(tmp) / f"{i}-{u.path.stem}.o"
            base = cxx + ["-std=c++17"] if u.cxx else cc
            _run([*base, "-fPIC", *compiler.flags, *u.flags, "-c", str(u.path), "-o", str(obj)],
                 timeout_s)
            objects.append(str(obj))
        linker = cxx if any_cxx else cc
        _run([*linker, "-shared", "-fPIC", "-o", str(output), *objects, *link, "-lm"],
             timeout_s)
    if not output.is_file():
        raise CodegenError(f"the linker wrote no {output}")
    return time.perf_counter() - t0
