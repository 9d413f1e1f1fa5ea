"""Repeats: a decision never takes again the action it took from a matching earlier state."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.env import ActionSet, TaskEnv
from reactdsl.graph.checks import nominal_start
from reactdsl.learn.episode import run_episode
from reactdsl.learn.policy import Decider, RolloutConfig
from reactdsl.learn.policy.revisits import Revisits
from reactdsl.sim.state import State
from reactdsl.spec.load import load_task
from reactdsl.world.moving_frames import FrameTree

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def lever(tmp_path_factory):
    c = compile_task(ROOT / "tasks" / "lever.yaml", tmp_path_factory.mktemp("revisits"))
    return c, TaskEnv(c, actions=ActionSet.from_task(c, 0, 2))


def _state(q, t=0.0, mode=0, qd=None) -> State:
    q = np.asarray(q, dtype=float)
    return State(q, np.zeros_like(q) if qd is None else np.asarray(qd, dtype=float), t, mode)


def test_states_match_within_the_tolerances_in_a_static_world(lever) -> None:
    c, _ = lever
    r = Revisits(c, tol_q=1e-2, tol_qd=5e-2)
    q = nominal_start(c.symbols)
    r.record(_state(q), 3)
    r.record(_state(q + 5e-3, t=7.0), 4)          # the same state later: one entry, two actions
    assert r.taken(_state(q, t=30.0)) == {3, 4}   # time alone does not make a static world new
    assert r.taken(_state(q + 2e-2)) == set()
    assert r.taken(_state(q, qd=np.full_like(q, 0.1))) == set()
    assert r.taken(_state(q, mode=1)) == set()
    r.clear()
    assert r.taken(_state(q)) == set()


def test_a_moving_frame_makes_the_same_robot_state_new() -> None:
    task = load_task(ROOT / "tests" / "fixtures" / "good" / "conveyor.yaml")
    compiled = SimpleNamespace(world=SimpleNamespace(frames=FrameTree.from_specs(task.frames)))
    r = Revisits(compiled)
    q = np.zeros(4)
    r.record(_state(q, t=0.0), 1)
    assert r.taken(_state(q, t=0.02)) == {1}     # belt 1 mm, carrier 0.006 rad: within
    assert r.taken(_state(q, t=1.0)) == set()    # 5 cm later: waiting was progress


def test_a_self_loop_is_left_after_one_lap(lever, fixed_q) -> None:
    """Q prefers staying in the grasp, which never reaches the goal; the second best, opening
    the lever, does. Greedy stays forever; with repeats avoided, the episode comes back to a
    state it stayed from, leaves 'stay' out, and opens the lever."""
    c, env = lever
    q0 = nominal_start(c.symbols)
    start = State(q0, np.zeros_like(q0), 0.0, c.graph.start)
    held = next(m.index for m in c.graph.modes if m.held())
    goal = c.graph.goal[0]
    q = np.full(len(env.actions), -8.0)
    q[held], q[goal] = -5.0, -6.0
    policy = fixed_q(q, env.actions)

    def episode(avoid: bool):
        cfg = RolloutConfig(enabled=False, avoid_repeats=avoid)
        return run_episode(env, Decider(policy, env, cfg), start=start)

    plain = episode(False)
    assert not plain.success and set(plain.actions) == {held}
    res = episode(True)
    assert res.success
    k = res.actions.index(goal)
    assert k >= 2 and set(res.actions[:k]) == {held}   # the grasp, then staying until at rest
    again = episode(True)                               # a new episode forgets the last one
    assert again.actions == res.actions


def test_every_action_tried_falls_back_to_the_plain_choice(lever, fixed_q) -> None:
    c, env = lever
    q0 = nominal_start(c.symbols)
    env.reset(options={"state": State(q0, np.zeros_like(q0), 0.0, c.graph.start)})
    q = -np.arange(len(env.actions), dtype=float)
    d = Decider(fixed_q(q, env.actions), env, RolloutConfig(enabled=False, avoid_repeats=True))
    for a in range(len(env.actions)):
        d.revisits.record(env.state, a)
    assert d.decide(env.observe()).action == 0


def test_the_setting_comes_from_the_task_and_is_reported(lever) -> None:
    c, _ = lever
    learning = c.task.learning
    assert RolloutConfig.from_spec(learning).avoid_repeats is learning.rollout.avoid_repeats
    cfg = RolloutConfig.from_spec(learning, avoid_repeats=True)
    assert cfg.to_json()["avoid_repeats"] is True
    assert cfg.describe().endswith(", avoiding repeats")
