"""Which body pairs each mode checks: contacts of grasps and placements are dropped."""

from __future__ import annotations

from reactdsl.graph.collision_pairs import plan


def _pairs(b, states: dict[str, str]) -> set[tuple[str, str]]:
    def has(m, obj, s):
        st = m.state(obj)
        return st == s if isinstance(st, str) else s in st
    mode = next(m for m in b.graph.modes if all(has(m, o, s) for o, s in states.items()))
    return set(plan(b.world).pairs(b.world, mode))


def test_support_and_free_grippers_may_touch_placed_objects(built) -> None:
    b = built("dual")
    on_left = _pairs(b, {"cube": "on_left"})
    assert ("cube", "left_table") not in on_left  # its support
    assert ("cube", "right_table") in on_left
    assert ("cube", "left/panda_leftfinger") not in on_left  # a free gripper's fingers
    assert ("cube", "left/panda_link4") in on_left  # the rest of the arm is checked


def test_busy_gripper_is_checked_against_other_objects(built) -> None:
    b = built("pr2")
    cplan = plan(b.world)
    door = next(g for g in b.task.grasps if g.object == "door")
    other = next(g for g in b.task.grasps if g.object != "door" and g.gripper == door.gripper)
    hand = cplan.touching(b.world, door)
    assert hand
    free = _pairs(b, {"door": "closed", "lever": "closed", "valve": "closed"})
    busy = _pairs(b, {"door": "closed", other.object: other.label})
    assert not any(("door" in p and set(p) & hand) for p in free)
    assert any(("door" in p and set(p) & hand) for p in busy)
