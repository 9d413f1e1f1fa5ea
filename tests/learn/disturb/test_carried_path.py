"""Carried paths: a sphere a conveyor would carry a resting box into is refused; one behind the
box, or above the carriers, is not."""

from __future__ import annotations

from pathlib import Path

import coal
import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.env.task_env import TaskEnv
from reactdsl.learn.disturb.carried_path import CarriedPaths
from reactdsl.learn.disturb.forced_path import controller_bodies
from reactdsl.viz.replay_scene import Poser

ROOT = Path(__file__).resolve().parents[3]
R = 0.05


@pytest.fixture(scope="module")
def delta(tmp_path_factory):
    c = compile_task(ROOT / "tasks" / "delta.yaml", tmp_path_factory.mktemp("carried"))
    env = TaskEnv(c)
    return env, CarriedPaths(env, controller_bodies(env))


def _mode(env, **states) -> int:
    for m in env.compiled.graph.modes:
        if all(m.state(o) == s for o, s in states.items()):
            return m.index
    raise AssertionError(states)


def _centre(env, paths, name: str) -> np.ndarray:
    body = next(b for b, _ in paths.carried(env) if b.name == name)
    return Poser(env.compiled.world).poses([body], env.state.q, env.state.t)[0][:3, 3]


def test_boxes_on_the_carriers_are_carried_and_a_sphere_on_the_arc_is_refused(delta) -> None:
    env, paths = delta
    start = env.sampler.sample(np.random.default_rng([0, 0]))
    env.reset(options={"state": start})
    carried = paths.carried(env)
    owners = {env.compiled.world.geometry_owner[b.name] for b, _ in carried}
    assert {"box1", "box2", "box3"} <= owners
    assert {f for _, f in carried} >= {"carrier1", "carrier2", "carrier3"}
    box1 = next(b.name for b, _ in carried if env.compiled.world.geometry_owner[b.name] == "box1")
    # where the turntable takes box1 in 10 s (3 rad): on its arc, across from where it is
    frame = env.compiled.world.frames
    p0, r0 = frame.pose_at("carrier1", env.state.t)
    p1, r1 = frame.pose_at("carrier1", env.state.t + 10.0)
    now = _centre(env, paths, box1)
    later = p1 + r1 @ r0.T @ (now - p0)
    assert np.linalg.norm(later - now) > 0.09
    sphere = coal.Sphere(0.02)
    assert paths.blocked(env, sphere, later, 0.01, env.horizon) == box1
    assert paths.blocked(env, sphere, later, 0.01, env.state.t + 0.5) is None  # not yet
    above = np.array([0.0, 0.0, 0.7])                                             # off every arc
    assert paths.blocked(env, sphere, above, 0.01, env.horizon) is None


def test_the_belt_carries_a_placed_box_forwards_only(delta) -> None:
    env, paths = delta
    m = _mode(env, box1="on_belt")
    s = env.sampler.sample(np.random.default_rng([0, 1]), m)
    env.reset(options={"state": s})
    body = next(b.name for b, f in paths.carried(env) if f == "belt")
    at = _centre(env, paths, body)
    sphere = coal.Sphere(R)
    ahead = at + np.array([0.3, 0.0, 0.0])     # the belt runs along +x at 5 cm/s: 6 s away
    behind = at - np.array([0.3, 0.0, 0.0])
    assert paths.blocked(env, sphere, ahead, 0.01, env.state.t + 10.0) == body
    assert paths.blocked(env, sphere, ahead, 0.01, env.state.t + 4.0) is None
    hit = paths.blocked(env, sphere, behind, 0.01, env.state.t + 10.0)
    assert hit is None or env.compiled.world.geometry_owner[hit] != "box1"


def test_a_held_box_may_be_put_on_the_belt_anywhere_so_the_belt_strip_is_refused(delta
                                                                                ) -> None:
    env, paths = delta
    held = next(m.index for m in env.compiled.graph.modes if m.held() == ["box1"])
    env.reset(options={"state": env.sampler.sample(np.random.default_rng([0, 2]), held)})
    t, until = env.state.t, env.horizon
    belt, _ = env.compiled.world.frames.pose_at("belt", t)
    top = belt[2] + 0.03                                  # a placed box's centre height
    for x in (-0.4, 0.0, 0.5, 1.5):                       # the region leaves x free
        over = np.array([x, belt[1] + 0.05, top + 0.05])
        assert paths.placeable(env, R, over, 0.01, until) == "box1"
    assert paths.placeable(env, R, np.array([0.0, belt[1], top + 0.3]), 0.01, until) is None
    aside = np.array([0.0, belt[1] + 0.25, top])          # beyond the region's |y| ≤ 6 cm
    assert paths.placeable(env, R, aside, 0.01, until) is None
    # box1 may also go back on its turntable: the region's circle about the carrier's axis
    c1, r1 = env.compiled.world.frames.pose_at("carrier1", t + 7.0)
    on_ring = c1 + r1 @ np.array([0.055, 0.0, 0.03 + 0.06])
    assert paths.placeable(env, R, on_ring, 0.01, until) == "box1"
    # nothing held: nothing to put down
    env.reset(options={"state": env.sampler.sample(np.random.default_rng([0, 0]))})
    assert paths.placeable(env, R, np.array([0.0, belt[1], top]), 0.01, until) is None
