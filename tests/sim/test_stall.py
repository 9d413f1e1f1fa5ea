"""What blocks a stalled controller, by name (``reactdsl.sim.stall``), on a lever behind a
tall wall (tests/fixtures/good/stall_wall.yaml)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import reactdsl.api as rd
from reactdsl.control.targets import ConfigTarget
from reactdsl.sim.stall import SPEED, StallDiagnosis, episode_stall, stalled_since

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "good" / "stall_wall.yaml"
GRASP = "lever=arm_hand-lever_grip"


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    return rd.compile(FIXTURE, tmp_path_factory.mktemp("stall") / "build")


def test_a_controller_stopped_by_the_wall_names_the_pair(compiled) -> None:
    sim = rd.simulator(compiled)
    assert not rd.drive(sim, GRASP, timeout_s=5.0)
    stall = StallDiagnosis(compiled).diagnose(sim.state, rd.controller(compiled, GRASP),
                                              f"to {GRASP}")
    assert stall.stalled and stall.speed <= SPEED
    assert stall.unmet == ["arm_hand-lever_grip"] and stall.residual > 0.05
    pairs = [b.name for b in stall.blockers if b.kind == "collision"]
    assert pairs and all(p.startswith("arm/") and p.endswith(" x wall") for p in pairs), pairs
    margin = compiled.task.collision.margin
    assert all(abs(b.value - margin) < 1e-3 for b in stall.blockers if b.kind == "collision")
    # the placed lever is 2 mm from the margin too, but nothing in this mode can move it
    assert "lever x wall" not in pairs
    assert rd.stall(sim, GRASP).blockers == stall.blockers  # the public API's name for it
    text = stall.describe()
    assert f"controller to {GRASP}" in text and f"blocked by collision {pairs[0]}" in text


def test_a_joint_limit_that_stops_a_configuration_target_is_named(compiled) -> None:
    sim = rd.simulator(compiled)
    names = rd.joints(compiled)
    goal = sim.state.q.copy()
    goal[names.index("arm/wrist_3_joint")] = 2.0  # beyond the fixture's limit of 1 rad
    target = ConfigTarget(goal)
    for _ in range(round(3.0 / sim.dt)):
        sim.step(target)
    stall = StallDiagnosis(compiled).diagnose(sim.state, target, "to q'")
    # (the start is inside the wall's margin: the arm also backs off in the other joints)
    assert stall.stalled and "arm/wrist_3_joint" in stall.unmet
    limits = [b for b in stall.blockers if b.kind == "joint limit"]
    assert [(b.name, b.side, b.bound) for b in limits] == [("arm/wrist_3_joint", "upper", 1.0)]
    assert "joint limit arm/wrist_3_joint" in stall.describe()


def test_a_reached_target_or_a_moving_robot_is_no_stall(compiled) -> None:
    state = rd.start_state(compiled)
    here = ConfigTarget(state.q.copy())
    assert episode_stall(compiled, state, here, "to q'") is None  # target met
    moving = state.copy()
    moving.qd[0] = 0.1
    assert episode_stall(compiled, moving, rd.controller(compiled, GRASP), "x") is None


def test_stalled_since_finds_the_start_of_the_final_rest() -> None:
    t = np.arange(5.0)
    qd = np.array([[1.0], [0.5], [0.0], [0.0], [0.0]])
    assert stalled_since(t, qd) == 2.0
    assert stalled_since(t, qd[::-1]) is None
    assert stalled_since(t, np.zeros((5, 1))) == 0.0


def test_a_carried_cube_is_stopped_by_the_wall_of_the_bin_it_goes_into(tmp_path) -> None:
    """Only the bin's floor is the cube's support (tests/fixtures/good/bin_support.yaml), so
    the walls keep their rows while the cube is carried: driven straight at its placement in
    the bin from outside, the cube stops at the wall instead of passing through (with the
    whole bin as support it could; that form is now refused at validation). Here the wrist
    reaches the wall's margin too, so the cube's pair is near, not at, its margin."""
    from reactdsl.sim.safety import all_pairs

    c = rd.compile(FIXTURE.with_name("bin_support.yaml"), tmp_path / "build")
    sim = rd.simulator(c, rd.random_state(c, "cube=top", seed=3))  # the cube outside the bin
    target = rd.controller(c, "cube=in_bin")
    hulls = all_pairs(c)
    owner = c.world.geometry_owner
    closest = np.inf
    for _ in range(round(10.0 / sim.dt)):   # at rest (|q̇| ≤ 1e-3) between 8 and 10 s
        sim.step(target)
        d = hulls.rows(sim.state.q, sim.state.qd, sim.state.t, sim.state.mode)[0]
        closest = min([closest] + [dk for (a, b), dk in zip(hulls.row_names(), d, strict=True)
                                   if {owner.get(a, a), owner.get(b, b)} == {"bin", "cube"}])
    margin = c.task.collision.margin
    assert sim.state.mode == rd.mode(c, "cube=top")  # not placed: the wall is in the way
    # the cube's own shape (its box) clear of the walls, and near them: a row holds it
    assert margin - 1e-3 < closest < margin + 0.015
    stall = rd.stall(sim, "cube=in_bin")
    assert stall is not None and "bin x cube" in [b.name for b in stall.blockers]
