"""A build folder's lock and the clean-up of builds that were killed.

``build_lock(folder)`` holds an exclusive ``fcntl.flock`` on ``folder/.lock`` (a cache entry:
``<cache>/.lock-<key>``) while one process checks for, builds and publishes a library, so two
compiles of one task do the work once: the second waits, then finds the first one's library
(a cache hit). The lock is the kernel's: it is released when the holder exits, however it
exits, so a killed compile never leaves a stale lock. Where ``fcntl`` does not exist (Windows)
the lock is a no-op and concurrent builds are only as safe as the atomic publish makes them.

``clean_stale(folder)`` removes the temporary build folders (``.tmp-*``) and moved-aside
entries (``.trash-*``) a killed compile left behind: those whose owner process (the pid in
the name) is gone, those without a pid older than ``STALE_S``, and any older than
``ORPHAN_S`` (a pid that was reused).
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import time
from collections.abc import Callable, Iterator
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

STALE_S = 10 * 60.0
"""Age after which a temporary folder without an owner pid is left-over (s)."""
ORPHAN_S = 6 * 3600.0
"""Age after which any temporary folder is left-over, whatever its pid (s)."""
_PID = re.compile(r"^\.(?:tmp|trash)-[0-9a-f]+-p(\d+)-")


@contextlib.contextmanager
def build_lock(path: Path, say: Callable[[str], None] | None = None) -> Iterator[None]:
    """Hold the exclusive lock file ``path`` (created if missing) for the ``with`` body."""
    if fcntl is None:  # pragma: no cover
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if say is not None:
                say("waiting for another compile of this task to finish")
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # closing the descriptor releases the lock


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # someone else's process
    return True


def clean_stale(folder: Path, now: float | None = None) -> list[Path]:
    """Remove left-over ``.tmp-*``/``.trash-*`` folders in ``folder``; returns those removed."""
    now = time.time() if now is None else now
    removed = []
    try:
        entries = list(folder.iterdir())
    except OSError:
        return removed
    for p in entries:
        if not p.name.startswith((".tmp-", ".trash-")) or not p.is_dir():
            continue
        try:
            age = now - p.stat().st_mtime
        except OSError:
            continue
        m = _PID.match(p.name)
        if m is None:
            stale = age > STALE_S
        else:
            pid = int(m.group(1))
            stale = age > ORPHAN_S or (pid != os.getpid() and not _alive(pid))
        if stale:
            shutil.rmtree(p, ignore_errors=True)
            removed.append(p)
    return removed
