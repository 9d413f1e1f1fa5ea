"""Mode expansion: counts, transitions and goal sets of the shipped tasks."""

from __future__ import annotations

from pathlib import Path

import pytest

from reactdsl.graph.modes import expand
from reactdsl.spec import load_task

TASKS = Path(__file__).resolve().parents[2] / "tasks"


@pytest.mark.parametrize(("name", "modes", "transitions"),
                         [("lever", 3, 2), ("dual", 5, 6), ("delta", 20, 24), ("pr2", 20, 24)])
def test_mode_counts(name: str, modes: int, transitions: int) -> None:
    g = expand(load_task(TASKS / f"{name}.yaml"))
    assert (len(g.modes), len(g.transitions)) == (modes, transitions)
    assert g.start >= 0 and g.goal
    reachable = g.distances_from(g.start)
    assert any(x in reachable for x in g.goal)


def test_pr2_has_the_papers_20_modes() -> None:
    g = expand(load_task(TASKS / "pr2.yaml"))
    placed = [m for m in g.modes if not m.held()]
    held = [m for m in g.modes if len(m.held()) == 1]
    assert (len(placed), len(held)) == (8, 12)
    # all open is the single goal, three picks and places away from all closed
    assert len(g.goal) == 1
    assert g.distances_from(g.start)[g.goal[0]] == 6


def test_dual_has_a_handover_mode() -> None:
    g = expand(load_task(TASKS / "dual.yaml"))
    both = [m for m in g.modes if len(m.grasps()) == 2]
    assert len(both) == 1
    # a handover: left alone -> both -> right alone, never left -> right directly
    single = [m.index for m in g.modes if len(m.grasps()) == 1]
    assert set(g.neighbours(both[0].index)) == set(single)
    assert (min(single), max(single)) not in g.transitions
    # in the graph the right hand could pick from the left table directly; only the wall and
    # the arms' reach make the handover necessary, which the controllers, not the graph, see
    assert g.distances_from(g.start)[g.goal[0]] == 2


def test_lever_modes_and_labels() -> None:
    g = expand(load_task(TASKS / "lever.yaml"))
    assert [m.label for m in g.modes] == [
        "lever=closed", "lever=open", "lever=arm_hand-lever_grip"]
    assert g.transitions == [(0, 2), (1, 2)]
    assert g.modes[2].matches({"lever": "held"}) and not g.modes[0].matches({"lever": "held"})
