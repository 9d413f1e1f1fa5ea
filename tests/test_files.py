"""Atomic writes keep the old file when writing fails and leave no temporary behind."""

from __future__ import annotations

import stat
from pathlib import Path

import pytest

from reactdsl.files import atomic_write, atomic_write_text


def test_failed_write_keeps_the_old_file(tmp_path: Path) -> None:
    path = tmp_path / "graph.json"
    path.write_text("old")

    def boom(f: object) -> None:
        f.write("half")  # type: ignore[attr-defined]
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(path, boom)
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["graph.json"]


def test_new_file_is_readable_and_parents_are_created(tmp_path: Path) -> None:
    path = tmp_path / "a" / "b" / "out.txt"
    atomic_write_text(path, "hello")
    assert path.read_text() == "hello"
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    atomic_write(path, lambda f: f.write(b"\x89PNG"), binary=True)
    assert path.read_bytes() == b"\x89PNG"
