"""State conditions (lists, two-hand grasps, several objects), ``rules.forbid``,
``rules.take`` and the report of modes whose constraints contradict each other."""

from __future__ import annotations

from pathlib import Path

import pytest

from reactdsl.graph.checks import CompileError
from reactdsl.graph.consistency import check_modes, impossible_modes
from reactdsl.graph.modes import expand
from reactdsl.graph.selector import selects
from reactdsl.graph.stack import build_constraints
from reactdsl.graph.symbols import SymbolicWorld
from reactdsl.spec import load_task, load_text
from reactdsl.world.assemble import assemble

ROOT = Path(__file__).resolve().parents[2]
FIXTURE = ROOT / "tests" / "fixtures" / "good" / "handover_rules.yaml"


def _labels(graph, indices) -> set[str]:
    return {graph.modes[i].label for i in indices}


def test_forbid_removes_the_can_in_the_closed_drawer() -> None:
    graph = expand(load_task(FIXTURE))
    labels = {m.label for m in graph.modes}
    assert "drawer=open, can=in_drawer" in labels
    assert "drawer=closed, can=in_drawer" not in labels
    assert len(graph.modes) == 14  # 3 drawer states x 5 can states, less the forbidden one


def test_take_restricts_which_hand_picks_from_which_placement() -> None:
    graph = expand(load_task(FIXTURE))
    edges = {(graph.modes[a].label, graph.modes[b].label) for a, b in graph.transitions}
    edges |= {(b, a) for a, b in edges}
    assert ("drawer=closed, can=on_carrier", "drawer=closed, can=left_side") in edges
    assert ("drawer=closed, can=on_carrier", "drawer=closed, can=right_side") not in edges
    assert ("drawer=closed, can=on_belt", "drawer=closed, can=right_side") in edges
    assert ("drawer=closed, can=on_belt", "drawer=closed, can=left_side") not in edges
    assert ("drawer=open, can=in_drawer", "drawer=open, can=right_side") in edges
    assert ("drawer=open, can=in_drawer", "drawer=open, can=left_side") not in edges
    # the handover is untouched by 'take': it is no pick from a placement
    assert ("drawer=closed, can=left_side", "drawer=closed, can=left_side+right_side") in edges


def test_conditions_select_two_hand_grasps_lists_and_several_objects() -> None:
    task = load_task(FIXTURE)
    graph = expand(task)
    when = {c.name: c.when for c in task.constraints}
    picked = {name: _labels(graph, [m.index for m in graph.modes if selects(w, m)])
              for name, w in when.items()}
    assert picked["above_table_in_handover"] == {"drawer=closed, can=left_side+right_side",
                                                 "drawer=open, can=left_side+right_side"}
    assert picked["left_waits"] == {
        "drawer=closed, can=on_belt", "drawer=open, can=on_belt", "drawer=pull, can=on_belt",
        "drawer=open, can=in_drawer", "drawer=pull, can=in_drawer",
        "drawer=open, can=right_side", "drawer=open, can=left_side+right_side"}
    assert _labels(graph, graph.goal) == {
        "drawer=closed, can=on_belt", "drawer=open, can=on_belt", "drawer=pull, can=on_belt",
        "drawer=open, can=in_drawer", "drawer=pull, can=in_drawer"}
    # a grasp label alone also matches the handover; 'held' any grasp
    assert len(graph.find({"can": "left_side"})) == 4
    assert len(graph.find({"can": "held"})) == 6


def _built(text: str):
    task = load_text(text, "t.yaml", FIXTURE.parent)
    sw = SymbolicWorld(assemble(task, FIXTURE.parent))
    graph = expand(task)
    return task, sw, graph, build_constraints(sw, graph)


def test_contradictory_modes_are_reported_and_forbid_removes_them() -> None:
    text = FIXTURE.read_text()
    task, sw, graph, lib = _built(text)
    assert impossible_modes(sw, graph, lib) == []
    check_modes(sw, graph, lib)
    without = text.replace("  forbid:\n    - {can: in_drawer, drawer: closed}\n", "")
    assert without != text
    task, sw, graph, lib = _built(without)
    found = impossible_modes(sw, graph, lib)
    assert [(m.label, c.name) for m, c, _, _ in found] == [
        ("drawer=closed, can=in_drawer", "drawer_open_for_the_can")]
    with pytest.raises(CompileError) as info:
        check_modes(sw, graph, lib)
    err = info.value.locate(task)
    line = without.splitlines().index("  - name: drawer_open_for_the_can") + 1
    assert str(err) == (
        f"t.yaml:{line}:5: constraints[2]: mode (drawer=closed, can=in_drawer) can never hold: "
        "constraint 'drawer_open_for_the_can' must be ≤ 0 but is 0.2 there whatever the robots "
        "do, because drawer: closed fixes it; remove such modes with 'rules: {forbid: [{drawer: "
        "closed}]}' or narrow the constraint's 'when'")


@pytest.mark.parametrize("name", ["lever", "dual", "delta", "pr2"])
def test_shipped_tasks_have_no_contradictory_modes(built, name: str) -> None:
    b = built(name)
    assert impossible_modes(b.sw, b.graph, b.lib) == []


def test_the_start_may_be_a_two_hand_grasp() -> None:
    text = FIXTURE.read_text().replace("start: {mode: {can: on_carrier, drawer: closed}}",
                                       "start: {mode: {can: left_side+right_side, "
                                       "drawer: closed}}")
    graph = expand(load_text(text, "t.yaml", FIXTURE.parent))
    assert graph.modes[graph.start].label == "drawer=closed, can=left_side+right_side"
