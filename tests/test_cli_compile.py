"""``reactdsl compile`` and ``reactdsl graph`` from the command line."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from typer.testing import CliRunner

from reactdsl.cli import app

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()


def test_compile_writes_library_graph_and_manifest(tmp_path: Path) -> None:
    res = runner.invoke(app, ["compile", str(ROOT / "tasks" / "lever.yaml"), "-o",
                              str(tmp_path / "lever")])
    assert res.exit_code == 0, res.output
    assert "3 modes, 2 transitions, q has 7 coordinates" in res.output
    names = {p.name for p in (tmp_path / "lever").iterdir()}
    assert {"graph.json", "manifest.json"} <= names
    assert any(n.endswith(".so") for n in names)
    again = runner.invoke(app, ["compile", str(ROOT / "tasks" / "lever.yaml"), "-o",
                                str(tmp_path / "lever")])
    assert "from the cache" in again.output


def test_compile_reports_invalid_and_uncompilable_tasks(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text((ROOT / "tasks" / "lever.yaml").read_text().replace("grasps:", "grasp:"))
    res = runner.invoke(app, ["compile", str(bad), "-o", str(tmp_path / "x")])
    assert res.exit_code == 2
    assert "unknown field 'grasp'; did you mean 'grasps'?" in res.output
    stuck = tmp_path / "stuck.yaml"
    text = (ROOT / "tasks" / "lever.yaml").read_text()
    stuck.write_text(text[:text.index("grasps:")] + text[text.index("obstacles:"):])
    res = runner.invoke(app, ["compile", str(stuck), "-o", str(tmp_path / "y")])
    assert res.exit_code == 2
    assert "no goal mode is reachable" in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "y").exists()


def test_graph_draws_pr2_modes(tmp_path: Path) -> None:
    svg = tmp_path / "pr2.svg"
    res = runner.invoke(app, ["graph", str(ROOT / "tasks" / "pr2.yaml"), "-o", str(svg)])
    assert res.exit_code == 0, res.output
    assert "20 modes, 24 transitions" in res.output
    root = ET.fromstring(svg.read_bytes())
    ids = {el.get("id") for el in root.iter() if el.get("id")}
    assert sum(1 for i in ids if i.startswith("mode-")) == 20
    assert sum(1 for i in ids if i.startswith("edge-")) == 24
    res = runner.invoke(app, ["graph", str(ROOT / "tasks" / "pr2.yaml"), "-o",
                              str(tmp_path / "g.pdf")])
    assert res.exit_code == 2 and "use one of .dot, .png, .svg" in res.output


def test_the_tests_run_outside_the_repository() -> None:
    """tests/conftest.py: a command's default outputs never land in the working tree."""
    assert not Path.cwd().resolve().is_relative_to(ROOT.resolve()), Path.cwd()


def test_compile_into_the_current_folder(tmp_path: Path, monkeypatch) -> None:
    """``-o .`` and ``-o ''`` (typer reads both as the current folder) in a folder of one's
    own files: exit 2 with a suggestion, nothing written (a fuzz run once filled the
    repository's root this way); in an empty folder they are a build folder like any other."""
    lever = str(ROOT / "tasks" / "lever.yaml")
    project = tmp_path / "project"
    project.mkdir()
    (project / "README.md").write_text("mine\n")
    monkeypatch.chdir(project)
    for out in (".", ""):
        res = runner.invoke(app, ["compile", lever, "-o", out])
        assert res.exit_code == 2, res.output
        assert "is not a reactdsl build folder" in res.output and "'README.md'" in res.output
        assert "name a new or empty folder, for example 'lever'" in res.output
        assert sorted(p.name for p in project.iterdir()) == ["README.md"]
    empty = tmp_path / "empty"
    empty.mkdir()
    monkeypatch.chdir(empty)
    res = runner.invoke(app, ["compile", lever, "-o", "."])
    assert res.exit_code == 0, res.output
    assert {"graph.json", "manifest.json", "lever.c"} <= {p.name for p in empty.iterdir()}
