"""The timeline picture and the mode graph with the path taken."""

from __future__ import annotations

from pathlib import Path

from reactdsl.viz import modegraph as mg
from reactdsl.viz.timeline import plot_timeline

PNG = b"\x89PNG\r\n\x1a\n"


def test_timeline_png(lever_run, tmp_path: Path) -> None:
    compiled, _a, _res, record = lever_run
    assert record.min_distance is not None and len(record.min_distance) == len(record.t)
    out = plot_timeline(tmp_path / "t.png", record, compiled.task.collision.margin)
    data = out.read_bytes()
    assert data[:8] == PNG and len(data) > 20_000


def test_band_labels_are_cut_to_their_band() -> None:
    from reactdsl.viz.timeline import _fit

    label = "box1=on_belt, box2=suck2, box3=on_belt"
    assert _fit(label, 80) == label
    assert _fit(label, 10) == "box1=on_b…" and len(_fit(label, 10)) == 10
    assert _fit(label, 2) == ""


def test_path_edges_number_the_steps() -> None:
    assert mg.path_edges([0, 2, 1, 2, 0]) == {(0, 2): [1, 4], (1, 2): [2, 3]}
    assert mg.path_edges([3]) == {} and mg.path_edges([0, 0, 2]) == {(0, 2): [1]}


def test_mode_graph_highlights_the_path(lever_run, tmp_path: Path) -> None:
    compiled, _a, _res, record = lever_run
    path = record.mode_path()
    assert len(path) >= 2
    dot = mg.to_dot(compiled.graph, "t", path)
    a, b = path[0], path[1]
    edge = next(line for line in dot.splitlines()
                if line.strip().startswith((f"m{a} -- m{b}", f"m{b} -- m{a}")))
    assert 'penwidth=3' in edge and 'label="1"' in edge
    plain = mg.to_dot(compiled.graph, "t")
    assert "penwidth=3, label" not in plain
    svg = tmp_path / "g.svg"
    mg.render(compiled.graph, svg, "t", path)
    text = svg.read_text()
    assert f"path-{min(a, b)}-{max(a, b)}" in text or f"path-{a}-{b}" in text
    assert f"visited-{a}" in text
