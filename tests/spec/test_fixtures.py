"""Bad and good task files under tests/fixtures/.

Each bad fixture states its exact expected problems in leading comment lines,
``# expect: LINE:COL: field.path: message`` (the file name prefix is added here); both the
Python API and the CLI must report exactly those lines, in that order.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from reactdsl.spec import SpecError, TaskSpec, load_task, load_text
from reactdsl.spec.yaml_loader import MAX_FILE_BYTES

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures"
BAD = sorted((FIXTURES / "bad").glob("*.yaml"))
GOOD = sorted((FIXTURES / "good").glob("*.yaml"))
EXPECT_PREFIX = b"# expect: "

# Files that cannot carry their expectation in a comment.
EXPECTED_ELSEWHERE = {
    "empty.yaml": ["1:1: file is empty; a task file needs at least 'name', 'robots', 'start' "
                   "and 'goal'"],
}


def expected(path: Path) -> list[str]:
    """The ``# expect:`` lines at the top of a fixture (read as bytes: some are not text)."""
    if path.name in EXPECTED_ELSEWHERE:
        return EXPECTED_ELSEWHERE[path.name]
    lines = []
    for raw in path.read_bytes().split(b"\n"):
        if not raw.startswith(EXPECT_PREFIX):
            break
        lines.append(raw[len(EXPECT_PREFIX):].decode("utf-8"))
    assert lines, f"{path.name} has no '# expect:' lines"
    return lines


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    """Run the installed ``reactdsl`` entry point from the project root."""
    exe = Path(sys.executable).with_name("reactdsl")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "reactdsl.cli"]
    return subprocess.run([*cmd, *args], capture_output=True, text=True, cwd=ROOT, timeout=120,
                          env={**os.environ, "COLUMNS": "80"})  # narrow: lines must not wrap


def test_enough_fixtures() -> None:
    assert len(BAD) >= 35
    assert len(GOOD) >= 3


@pytest.mark.parametrize("path", BAD, ids=lambda p: p.stem)
def test_bad_fixture_api(path: Path) -> None:
    with pytest.raises(SpecError) as info:
        load_task(path)
    got = [p.format() for p in info.value.problems]
    assert got == [f"{path}:{line}" for line in expected(path)]
    assert str(info.value) == "\n".join(got)


def test_bad_fixtures_cli() -> None:
    """All bad fixtures in one run (one process start): exit 2 and exactly the lines."""
    rel = [str(p.relative_to(ROOT)) for p in BAD]
    r = cli("validate", *rel)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stdout + r.stderr
    want = [f"{name}:{line}" for name, path in zip(rel, BAD, strict=True)
            for line in expected(path)]
    want.append(f"{len(BAD)} of {len(BAD)} file(s) invalid")
    assert r.stderr.splitlines() == want
    assert r.stdout == ""


@pytest.mark.parametrize("path", BAD[:3], ids=lambda p: p.stem)
def test_one_bad_fixture_cli(path: Path) -> None:
    rel = str(path.relative_to(ROOT))
    r = cli("validate", rel)
    assert r.returncode == 2
    assert r.stderr.splitlines() == [*(f"{rel}:{line}" for line in expected(path)),
                                     "1 of 1 file(s) invalid"]


@pytest.mark.parametrize("path", GOOD, ids=lambda p: p.stem)
def test_good_fixture_loads(path: Path) -> None:
    task = load_task(path)
    assert isinstance(task, TaskSpec)
    assert task.robots


def test_good_fixtures_cli() -> None:
    rel = [str(p.relative_to(ROOT)) for p in GOOD]
    r = cli("validate", *rel)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == [f"{name}: ok" for name in rel]


def test_good_fixtures_cover_the_surface() -> None:
    """The good files together use every constraint kind, loops, moving frames, surfaces."""
    tasks = [load_task(p) for p in GOOD]
    kinds = {c.kind for t in tasks for c in t.constraints}
    assert kinds == {"position", "orientation", "relative_pose", "distance", "pointing",
                     "joint_range"}
    assert all(c.when is not None for t in tasks for c in t.constraints if c.name != "look_down")
    assert any(t.loops for t in tasks)
    motions = [f.motion for t in tasks for f in t.frames if f.motion]
    assert any(m.linear and m.angular for m in motions)
    placements = [p for t in tasks for o in t.objects for p in o.placements.values()]
    assert {p.kind for p in placements} == {"q", "pose", "surface"}
    assert any(p.kind == "surface" and p.region.x for p in placements)
    assert any(r.base.joint == "planar" for t in tasks for r in t.robots)
    assert any(r.joints.locked and r.joints.overrides for t in tasks for r in t.robots)
    assert any(t.goal.region for t in tasks)
    assert any(r.base.quat for t in tasks for r in t.robots)


def test_file_over_size_limit(tmp_path: Path) -> None:
    big = tmp_path / "big.yaml"
    big.write_bytes(b"name: lever\n" + b"# padding\n" * (MAX_FILE_BYTES // 10 + 1))
    msg = f"1:1: file is larger than {MAX_FILE_BYTES} bytes, the limit for task files"
    with pytest.raises(SpecError) as info:
        load_task(big)
    assert [p.format() for p in info.value.problems] == [f"{big}:{msg}"]
    with pytest.raises(SpecError) as info:  # text handed over directly
        load_text(big.read_bytes(), "big.yaml", tmp_path)
    assert [p.format() for p in info.value.problems] == [f"big.yaml:{msg}"]
    r = cli("validate", str(big))
    assert r.returncode == 2
    assert r.stderr.splitlines()[0] == f"{big}:{msg}"


def test_missing_file(tmp_path: Path) -> None:
    gone = tmp_path / "nope.yaml"
    with pytest.raises(SpecError) as info:
        load_task(gone)
    assert [p.format() for p in info.value.problems] == [f"{gone}:1:1: no such file"]
    r = cli("validate", str(gone))
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert r.stderr.splitlines()[0] == f"{gone}:1:1: no such file"


def test_directory(tmp_path: Path) -> None:
    with pytest.raises(SpecError) as info:
        load_task(tmp_path)
    assert [p.format() for p in info.value.problems] == [
        f"{tmp_path}:1:1: is a folder, not a task file"]
    r = cli("validate", str(tmp_path))
    assert r.returncode == 2
    assert r.stderr.splitlines()[0] == f"{tmp_path}:1:1: is a folder, not a task file"


def test_not_a_regular_file() -> None:
    with pytest.raises(SpecError) as info:
        load_task("/dev/null")
    assert [p.format() for p in info.value.problems] == ["/dev/null:1:1: is not a regular file"]


def test_utf16_file(tmp_path: Path) -> None:
    f = tmp_path / "utf16.yaml"
    f.write_bytes((ROOT / "tasks" / "lever.yaml").read_text().encode("utf-16"))
    with pytest.raises(SpecError) as info:
        load_task(f)
    assert [p.format() for p in info.value.problems] == [
        f"{f}:1:1: file is UTF-16 text; save it as UTF-8"]


def test_problems_print_on_one_line() -> None:
    """Control characters from the file are escaped, so a problem is always one line."""
    with pytest.raises(SpecError) as info:
        load_text('name: lever\n"a\\rb\\u2028c": 1\n', "t.yaml", ROOT)
    lines = [p.format() for p in info.value.problems]
    assert "t.yaml:2:1: ['a\\rb\\u2028c']: unknown field 'a\\rb\\u2028c'; expected one of " \
           "'collision', 'constraints', 'controller', 'description', 'frames', 'goal', " \
           "'grasps', 'learning', ..." in lines
    assert all(len(line.splitlines()) == 1 for line in lines)
