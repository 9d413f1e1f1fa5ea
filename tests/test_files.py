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


def test_writers_by_path_keep_the_suffix_and_the_mode_of_the_file_they_replace(
        tmp_path: Path) -> None:
    import json
    import zipfile

    from reactdsl.files import atomic_write_json, atomic_write_path

    path = tmp_path / "p.zip"
    seen: list[str] = []

    def fill(tmp: str) -> None:
        seen.append(tmp)
        with zipfile.ZipFile(tmp, "w") as z:
            z.writestr("a.json", "{}")
    atomic_write_path(path, fill)
    assert seen[0].endswith(".zip") and Path(seen[0]).name.startswith(".p.zip.")
    assert zipfile.ZipFile(path).namelist() == ["a.json"]
    path.chmod(0o600)
    atomic_write_path(path, fill)
    assert stat.S_IMODE(path.stat().st_mode) == 0o600  # a private file stays private
    with pytest.raises(ValueError, match="no"):
        atomic_write_path(path, lambda tmp: (_ for _ in ()).throw(ValueError("no")))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.zip"]
    atomic_write_json(tmp_path / "s.json", {"b": 1, "a": [2]})
    assert json.loads((tmp_path / "s.json").read_text()) == {"a": [2], "b": 1}
