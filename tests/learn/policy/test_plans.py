"""Plans run in a copy of the state: returns, the goal set, standstills."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.env import ActionSet, TaskEnv
from reactdsl.learn.policy.plans import PlanRunner

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def lever(lever_task, grasp_lever):
    """The lever env, and its state held at rest after the grasp from the nominal start."""
    env, held = grasp_lever(lever_task, 8)
    assert np.max(np.abs(env.state.qd)) < 1e-3
    return env, held


def test_holding_at_rest_is_a_standstill_and_a_random_target_is_not(lever) -> None:
    env, held = lever
    start = env.clone_state()
    runner = PlanRunner(env, 0.95, 1e-3)
    stay = runner.run(start, ((held, 3),))
    assert stay.still and stay.mode == held
    assert stay.reward == pytest.approx(-(1 + 0.95 + 0.95 ** 2))
    assert stay.discount == pytest.approx(0.95 ** 3)
    target = len(env.actions) - 1
    assert not runner.run(start, ((target, 2),)).still
    assert not PlanRunner(env, 0.95, 0.0).run(start, ((held, 3),)).still  # 0: off
    np.testing.assert_array_equal(env.state.q, start.q)  # the real state is untouched


def test_a_plan_runs_its_parts_in_order_and_stops_in_the_goal(lever) -> None:
    env, held = lever
    start = env.clone_state()
    runner = PlanRunner(env, 0.95, 1e-3)
    goal = env.compiled.graph.goal[0]
    done = runner.run(start, ((held, 1), (goal, 10)))
    assert done.mode == goal and done.discount == 0.0 and not done.still
    assert -11.0 < done.reward < -1.0   # stopped before the 11 decisions planned


def test_no_standstill_where_a_frame_moves(tmp_path_factory) -> None:
    c = compile_task(ROOT / "tasks" / "delta.yaml", tmp_path_factory.mktemp("belt"))
    assert c.world.frames.moving()
    env = TaskEnv(c, actions=ActionSet.from_task(c, 0, 1))
    assert PlanRunner(env, 0.95, 1e-3).tolerance == 0.0
