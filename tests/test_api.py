"""The public Python API (reactdsl.api): load, compile, inspect, run controllers by name."""

from __future__ import annotations

from pathlib import Path

import pytest

import reactdsl.api as rd

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def lever(tmp_path_factory: pytest.TempPathFactory) -> rd.CompiledTask:
    return rd.compile(ROOT / "tasks" / "lever.yaml", tmp_path_factory.mktemp("api") / "lever")


def test_inspect_the_graph(lever: rd.CompiledTask) -> None:
    assert rd.load(ROOT / "tasks" / "lever.yaml").name == "lever"
    assert rd.modes(lever) == ["lever=closed", "lever=open", "lever=arm_hand-lever_grip"]
    assert set(rd.transitions(lever)) == {("lever=closed", "lever=arm_hand-lever_grip"),
                                          ("lever=open", "lever=arm_hand-lever_grip")}
    assert rd.joints(lever)[-1] == "lever" and len(rd.joints(lever)) == lever.world.nq
    assert rd.mode(lever, {"lever": "open"}) == 1
    assert rd.mode(lever, "lever=arm_hand-lever_grip") == 2
    assert rd.action(lever, {"lever": "held"}) == 2
    with pytest.raises(KeyError, match="no mode match 'lever=shut'; modes: 'lever=closed'"):
        rd.mode(lever, "lever=shut")
    with pytest.raises(KeyError, match="no mode 7; there are 3"):
        rd.mode(lever, 7)


def test_errors_are_exported(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\n")
    with pytest.raises(rd.SpecError) as info:
        rd.load(bad)
    assert all(isinstance(p, rd.Problem) for p in info.value.problems)


def test_drive_controllers_by_mode_name(lever: rd.CompiledTask) -> None:
    sim = rd.simulator(lever)
    assert sim.state.mode == rd.mode(lever, "lever=closed")
    assert rd.drive(sim, {"lever": "held"})
    assert rd.drive(sim, "lever=open")
    assert sim.state.mode in lever.graph.goal
    assert rd.stall(sim, "lever=open") is None  # reached: nothing holds it
    s = rd.random_state(lever, "lever=open", seed=1)
    assert s.mode == 1 and s.q.shape == (lever.world.nq,)
