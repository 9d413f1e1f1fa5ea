"""Mode-graph pictures: DOT text, SVG and PNG (matplotlib, no Graphviz), layered layout."""

from __future__ import annotations

import os
import re
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from reactdsl.graph.modes import Mode, ModeGraph, expand
from reactdsl.spec import load_task
from reactdsl.viz import modegraph as mg

ROOT = Path(__file__).resolve().parents[2]
TASKS = ("pr2", "dual")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SVG_NS = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module", params=TASKS)
def task(request: pytest.FixtureRequest) -> tuple[str, ModeGraph]:
    return request.param, expand(load_task(ROOT / "tasks" / f"{request.param}.yaml"))


@pytest.fixture(scope="module")
def pictures(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, bytes]]:
    """Every task rendered to SVG and PNG twice (into two folders), as bytes."""
    out: dict[str, dict[str, bytes]] = {}
    for name in TASKS:
        graph = expand(load_task(ROOT / "tasks" / f"{name}.yaml"))
        for run in ("a", "b"):
            folder = tmp_path_factory.mktemp(f"{name}-{run}")
            for suffix in ("svg", "png"):
                path = folder / f"{name}.{suffix}"
                mg.render(graph, path, f"{name} mode graph")
                out.setdefault(name, {})[f"{suffix}-{run}"] = path.read_bytes()
            assert sorted(p.name for p in folder.iterdir()) == [f"{name}.png", f"{name}.svg"]
    return out


# --------------------------------------------------------------------------- DOT


def _nodes(dot: str) -> dict[int, str]:
    return {int(m[1]): m[2] for m in re.finditer(r"^  m(\d+) \[(.*)\];$", dot, re.M)}


def _unquote(s: str) -> str:
    assert s[0] == s[-1] == '"'
    return re.sub(r"\\(.)", lambda m: "\n" if m[1] == "n" else m[1], s[1:-1])


def test_dot_nodes_edges_marks(task: tuple[str, ModeGraph]) -> None:
    name, graph = task
    dot = mg.to_dot(graph, name)
    assert dot.startswith("// mode graph:") and f'graph "{name}" {{' in dot
    assert dot.rstrip().endswith("}") and "->" not in dot and "digraph" not in dot
    nodes = _nodes(dot)
    assert sorted(nodes) == [m.index for m in graph.modes]
    for mode in graph.modes:
        label = _unquote(re.match(r'label=("(?:[^"\\]|\\.)*")', nodes[mode.index])[1])
        lines = label.split("\n")
        assert lines[0].startswith(f"mode {mode.index}")
        assert lines[1:] == mg.object_lines(mode)
        assert ("start" in lines[0]) == (mode.index == graph.start)
        assert ("goal" in lines[0]) == (mode.index in graph.goal)
        assert ("penwidth=3" in nodes[mode.index]) == (mode.index == graph.start)
        assert ("peripheries=2" in nodes[mode.index]) == (mode.index in graph.goal)
    edges = re.findall(r"^  m(\d+) -- m(\d+)\b", dot, re.M)
    assert [(int(a), int(b)) for a, b in edges] == graph.transitions
    ranks = re.findall(r"\{ rank=same; ([^}]*)\}", dot)
    assert sorted(int(i) for r in ranks for i in re.findall(r"m(\d+);", r)) == \
        [m.index for m in graph.modes]


def test_dot_handover_edges_dashed() -> None:
    graph = expand(load_task(ROOT / "tasks" / "dual.yaml"))
    dot = mg.to_dot(graph, "dual")
    dashed = re.findall(r"^  m(\d+) -- m(\d+) \[style=dashed", dot, re.M)
    assert sorted((int(a), int(b)) for a, b in dashed) == [(2, 4), (3, 4)]
    assert "2 grasps (handover)" in dot


def test_dot_escapes_labels() -> None:
    mode_a = Mode(0, (('door "A"', "clo\\sed"), ("x", frozenset({"g{1}", "h<2>"}))))
    mode_b = Mode(1, (('door "A"', "open\nnow"), ("x", "on_table")))
    graph = ModeGraph([mode_a, mode_b], [(0, 1)], 0, [1], ['door "A"', "x"])
    title = 'say "hi"\\ there\nsecond line'
    dot = mg.to_dot(graph, title)
    strings = re.findall(r'"(?:[^"\\]|\\.)*"', dot)
    assert _unquote(strings[0]) == title
    joined = [_unquote(s) for s in strings]
    assert 'mode 0 — start\ndoor "A": clo\\sed\nx: held (g{1} + h<2>)' in joined
    assert 'mode 1 — goal\ndoor "A": open\nnow\nx: on_table' in joined
    # no raw line break or unbalanced quote inside any string
    for line in dot.splitlines():
        assert len(re.sub(r'"(?:[^"\\]|\\.)*"', "", line).split('"')) == 1, line


def test_dot_deterministic(task: tuple[str, ModeGraph]) -> None:
    name, graph = task
    assert mg.to_dot(graph, name) == mg.to_dot(expand(load_task(ROOT / "tasks" /
                                                                f"{name}.yaml")), name)


# --------------------------------------------------------------------------- layout


def test_layers(task: tuple[str, ModeGraph]) -> None:
    _, graph = task
    order = mg.layers(graph)
    assert sorted(i for layer in order for i in layer) == [m.index for m in graph.modes]
    counts = [{len(graph.modes[i].grasps()) for i in layer} for layer in order]
    assert all(len(c) == 1 for c in counts)
    assert [c.pop() for c in counts] == list(range(len(order)))  # 0 placed, 1 held, ...
    where = {i: k for k, layer in enumerate(order) for i in layer}
    assert all(abs(where[a] - where[b]) == 1 for a, b in graph.transitions)
    by_index = [sorted(layer) for layer in order]
    assert mg.crossings(graph, order) <= mg.crossings(graph, by_index)
    assert mg.layers(graph) == order


def test_layers_reduce_crossings_pr2() -> None:
    graph = expand(load_task(ROOT / "tasks" / "pr2.yaml"))
    order = mg.layers(graph)
    assert [len(layer) for layer in order] == [8, 12]
    assert mg.crossings(graph, order) < mg.crossings(graph, [sorted(x) for x in order]) / 2


# --------------------------------------------------------------------------- SVG / PNG


def _svg_texts(root: ET.Element) -> list[str]:
    return ["".join(t.itertext()) for t in root.iter(f"{SVG_NS}text")]


@pytest.mark.parametrize("name", TASKS)
def test_svg(name: str, pictures: dict[str, dict[str, bytes]]) -> None:
    graph = expand(load_task(ROOT / "tasks" / f"{name}.yaml"))
    root = ET.fromstring(pictures[name]["svg-a"])
    assert root.tag == f"{SVG_NS}svg"
    groups = [g.get("id") for g in root.iter(f"{SVG_NS}g")
              if re.fullmatch(r"mode-\d+", g.get("id") or "")]
    assert sorted(groups) == sorted(f"mode-{m.index}" for m in graph.modes)
    texts = _svg_texts(root)
    assert f"{name} mode graph" in texts
    for mode in graph.modes:
        header = f"mode {mode.index}"
        assert sum(t.startswith(header) and t[len(header):len(header) + 1] in ("", " ")
                   for t in texts) == 1
        for line in mg.object_lines(mode):
            assert line in texts
    assert any(t.startswith("start mode") for t in texts)
    assert any(t.startswith("goal mode") for t in texts)
    assert f"mode {graph.start} — start" in texts
    for g in graph.goal:
        assert f"mode {g} — goal" in texts
    edges = [g.get("id") for g in root.iter(f"{SVG_NS}g")
             if (g.get("id") or "").startswith("edge-")]
    assert sorted(edges) == sorted(f"edge-{a}-{b}" for a, b in graph.transitions)


@pytest.mark.parametrize("name", TASKS)
def test_png(name: str, pictures: dict[str, dict[str, bytes]]) -> None:
    data = pictures[name]["png-a"]
    assert data[:8] == PNG_SIGNATURE and data[12:16] == b"IHDR"
    width, height = struct.unpack(">II", data[16:24])
    assert 300 <= width <= 4000 and 200 <= height <= 4000, (width, height)
    if name == "pr2":  # 12 modes in the tallest layer, stacked
        assert height > width


@pytest.mark.parametrize("name", TASKS)
def test_render_deterministic(name: str, pictures: dict[str, dict[str, bytes]]) -> None:
    assert pictures[name]["svg-a"] == pictures[name]["svg-b"]
    assert pictures[name]["png-a"] == pictures[name]["png-b"]


def test_render_dot(tmp_path: Path) -> None:
    graph = expand(load_task(ROOT / "tasks" / "dual.yaml"))
    path = tmp_path / "sub" / "dual.DOT"
    mg.render(graph, path, "dual")
    assert path.read_text(encoding="utf-8") == mg.to_dot(graph, "dual")
    assert [p.name for p in path.parent.iterdir()] == ["dual.DOT"]


@pytest.mark.parametrize("bad", ["graph.pdf", "graph", "graph.svg.gz"])
def test_render_unknown_suffix(tmp_path: Path, bad: str) -> None:
    graph = expand(load_task(ROOT / "tasks" / "dual.yaml"))
    with pytest.raises(ValueError, match=r"supported: \.dot, \.png, \.svg"):
        mg.render(graph, tmp_path / bad, "dual")
    assert list(tmp_path.iterdir()) == []


def test_render_edge_cases(tmp_path: Path) -> None:
    empty = ModeGraph([Mode(0, ())], [], 0, [0], [])
    assert "(no objects)" in mg.to_dot(empty, "empty")
    mg.render(empty, tmp_path / "empty.svg", "empty")
    texts = _svg_texts(ET.fromstring((tmp_path / "empty.svg").read_bytes()))
    assert "(no objects)" in texts and "mode 0 — start, goal" in texts


def test_no_pyplot_no_import_time_matplotlib(tmp_path: Path) -> None:
    code = (
        "import sys\n"
        "from pathlib import Path\n"
        "import reactdsl.viz.modegraph as mg\n"
        "from reactdsl.graph.modes import Mode, ModeGraph\n"
        "assert 'matplotlib' not in sys.modules\n"
        "g = ModeGraph([Mode(0, (('a', 'x'),)), Mode(1, (('a', frozenset({'g'})),))],"
        " [(0, 1)], 0, [1], ['a'])\n"
        f"mg.render(g, Path({str(tmp_path / 'g.png')!r}), 't')\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
        "print('ok')\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=ROOT, timeout=120,
                       env={k: v for k, v in os.environ.items() if k != "DISPLAY"})
    assert r.returncode == 0 and r.stdout == "ok\n", r.stderr
