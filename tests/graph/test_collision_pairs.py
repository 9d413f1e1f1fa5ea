"""Which body pairs each mode checks: contacts of grasps and placements are dropped."""

from __future__ import annotations

from reactdsl.graph.collision_pairs import collision_plan


def _pairs(b, states: dict[str, str]) -> set[tuple[str, str]]:
    def has(m, obj, s):
        st = m.state(obj)
        return st == s if isinstance(st, str) else s in st
    mode = next(m for m in b.graph.modes if all(has(m, o, s) for o, s in states.items()))
    return set(collision_plan(b.world).pairs(b.world, mode))


def test_support_and_free_grippers_may_touch_placed_objects(built) -> None:
    b = built("dual")
    on_left = _pairs(b, {"cube": "on_left"})
    assert ("cube", "left_table") not in on_left  # its support
    assert ("cube", "right_table") in on_left
    assert ("cube", "left/panda_leftfinger") not in on_left  # a free gripper's fingers
    assert ("cube", "left/panda_link4") in on_left  # the rest of the arm is checked


def test_busy_gripper_is_checked_against_other_objects(built) -> None:
    b = built("pr2")
    cplan = collision_plan(b.world)
    door = next(g for g in b.task.grasps if g.object == "door")
    other = next(g for g in b.task.grasps if g.object != "door" and g.gripper == door.gripper)
    hand = cplan.touching(b.world, door)
    assert hand
    free = _pairs(b, {"door": "closed", "lever": "closed", "valve": "closed"})
    busy = _pairs(b, {"door": "closed", other.object: other.label})
    assert not any(("door" in p and set(p) & hand) for p in free)
    assert any(("door" in p and set(p) & hand) for p in busy)


def test_a_named_part_as_support_keeps_the_rest_of_the_obstacle_checked() -> None:
    """Only the bin's floor is exempt: the walls are checked while the cube is carried (the
    whole-body support let a carried cube pass through them) and while it rests inside."""
    from pathlib import Path

    from reactdsl.graph.modes import expand
    from reactdsl.spec import load_task, load_text
    from reactdsl.world.assemble import assemble

    path = Path(__file__).resolve().parents[1] / "fixtures" / "good" / "bin_support.yaml"

    def pairs(text: str) -> dict[str, set[tuple[str, str]]]:
        task = load_text(text, "t.yaml", path.parent)
        world = assemble(task, path.parent)
        cplan = collision_plan(world)
        return {m.label: set(cplan.pairs(world, m)) for m in expand(task).modes}

    text = path.read_text()
    assert load_task(path).obstacles[0].geometry[0].name == "floor"
    parts = pairs(text)
    for label in ("cube=top", "cube=in_bin"):
        assert ("bin", "cube") in parts[label], label       # the walls
        assert ("bin/floor", "cube") not in parts[label], label
    assert ("bin/floor", "cube") in parts["cube=on_table"]
    assert ("arm/wrist_3_link", "bin/floor") in parts["cube=on_table"]
    # the whole bin as support (walls exempt while carried) is refused at validation
    # (tests/fixtures/bad/support_whole_body.yaml)


def test_obstacle_parts_are_checked_references() -> None:
    from pathlib import Path

    import pytest

    from reactdsl.spec import SpecError, load_text

    path = Path(__file__).resolve().parents[1] / "fixtures" / "good" / "bin_support.yaml"
    with pytest.raises(SpecError, match="obstacle 'bin' has no part named 'flor'; did you mean "
                                        "'floor'"):
        load_text(path.read_text().replace("[bin/floor]", "[bin/flor]"), "t.yaml", path.parent)
    with pytest.raises(SpecError, match="obstacle 'stand' has no part named 'top'; name one of"):
        load_text(path.read_text().replace("[stand]", "[stand/top]"), "t.yaml", path.parent)
