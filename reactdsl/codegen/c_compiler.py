"""The C compiler: locating it, its version, and compiling one C file to a shared library."""

from __future__ import annotations

import functools
import os
import shlex
import shutil
import subprocess
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .errors import CodegenError

DEFAULT_FLAGS: tuple[str, ...] = ("-O1",)
"""Default optimisation flags (-O2/-O3 are much slower to compile for big functions)."""

REQUIRED_FLAGS: tuple[str, ...] = ("-fPIC", "-shared")
"""Flags always added: the output is a position-independent shared library."""

STDERR_TAIL = 4000
"""How many characters of the compiler's stderr a :class:`CodegenError` quotes."""


@dataclass(frozen=True)
class Compiler:
    """A C compiler command and the flags to compile with.

    ``command`` is the compiler as a shell-style string (``"gcc"``, ``"ccache gcc"``);
    ``None`` means ``$CC`` or else ``gcc``. ``flags`` are the optimisation and other flags
    (default :data:`DEFAULT_FLAGS`); :data:`REQUIRED_FLAGS` and ``-lm`` are always added.
    """

    command: str | None = None
    flags: tuple[str, ...] = DEFAULT_FLAGS
    timeout_s: float | None = None
    argv: tuple[str, ...] = field(init=False)

    def __post_init__(self) -> None:
        cmd = self.command if self.command is not None else os.environ.get("CC") or "gcc"
        argv = tuple(shlex.split(cmd))
        if not argv:
            raise CodegenError("no C compiler given (CC is empty)")
        object.__setattr__(self, "argv", argv)
        object.__setattr__(self, "flags", tuple(self.flags))

    @property
    def executable(self) -> str:
        """Absolute path of the compiler executable; :class:`CodegenError` if missing."""
        found = shutil.which(self.argv[0])
        if found is None:
            raise CodegenError(
                f"C compiler {self.argv[0]!r} not found"
                " (install gcc, or set the CC environment variable to a C compiler)")
        return found

    def version(self) -> str:
        """``CC --version`` output (cached per executable and modification time)."""
        exe = self.executable
        return _version(exe, os.stat(exe).st_mtime_ns, self.argv[1:])

    def compile_command(self, source: Path, output: Path) -> list[str]:
        """The argument vector compiling ``source`` into the shared library ``output``."""
        return [self.executable, *self.argv[1:], *REQUIRED_FLAGS, *self.flags,
                "-o", str(output), str(source), "-lm"]

    def compile(self, source: Path, output: Path) -> float:
        """Compile ``source`` to ``output``; returns the wall time in seconds.

        Raises :class:`CodegenError` (with the command and the stderr tail) when the
        compiler is missing, cannot be run, times out or exits non-zero.
        """
        cmd = self.compile_command(source, output)
        t0 = time.perf_counter()
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, errors="replace",
                                  timeout=self.timeout_s, check=False)
        except subprocess.TimeoutExpired as exc:
            raise CodegenError(f"C compiler timed out after {self.timeout_s} s: "
                               f"{shlex.join(cmd)}") from exc
        except OSError as exc:
            raise CodegenError(f"cannot run the C compiler: {shlex.join(cmd)}: {exc}") from exc
        if proc.returncode != 0 or not output.is_file():
            tail = (proc.stderr or proc.stdout or "").strip()[-STDERR_TAIL:]
            raise CodegenError(f"C compilation failed (exit status {proc.returncode}): "
                               f"{shlex.join(cmd)}\n{tail}")
        return time.perf_counter() - t0


@functools.lru_cache(maxsize=16)
def _version(exe: str, mtime_ns: int, extra: Sequence[str]) -> str:
    try:
        proc = subprocess.run([exe, *extra, "--version"], capture_output=True, text=True,
                              errors="replace", timeout=30, check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise CodegenError(f"cannot run the C compiler {exe!r}: {exc}") from exc
    if proc.returncode != 0:
        raise CodegenError(f"{exe} --version failed (exit status {proc.returncode}): "
                           f"{(proc.stderr or '').strip()[-STDERR_TAIL:]}")
    return proc.stdout.strip()
