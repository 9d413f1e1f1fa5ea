"""Roll-outs in worker processes: the same outcomes and decisions as in-process."""

from __future__ import annotations

import numpy as np
import pytest

from reactdsl.env import ActionSet, TaskEnv
from reactdsl.learn.policy import Decider, RolloutConfig
from reactdsl.learn.policy.plans import PlanRunner
from reactdsl.learn.policy.pool import PlanPool

# above the lever's handle in its closed pose, where the grasp comes down onto it
SPHERE = {"name": "ball", "xyz": [0.29, 0.15, 0.42], "geometry": [{"sphere": 0.05}]}


@pytest.fixture(scope="module")
def stalled(lever_task):
    """The lever env at start 2 of seed 0, where the grasp stalls and detours are tried."""
    env = TaskEnv(lever_task, actions=ActionSet.from_task(lever_task, 0, 4))
    env.reset(options={"state": env.sampler.sample(np.random.default_rng([2, 0]))})
    held = next(m.index for m in lever_task.graph.modes if m.held())
    return env, held


@pytest.fixture(scope="module")
def pool(stalled):
    with PlanPool(stalled[0], 0.95, 1e-3, 2) as p:
        yield p


def _same(a, b) -> None:
    assert (a.reward, a.discount, a.mode, a.still) == (b.reward, b.discount, b.mode, b.still)
    np.testing.assert_array_equal(a.obs, b.obs)


def test_the_pool_runs_plans_as_the_process_does(stalled, pool) -> None:
    env, held = stalled
    start = env.clone_state()
    n = env.actions.n_modes
    plans = [((held, 4),), ((n, 1), (held, 4)), ((n + 1, 3), (held, 4)), ((0, 2),)]
    runner = PlanRunner(env, 0.95, 1e-3)
    for got, plan in zip(pool.run_many(start, plans), plans, strict=True):
        _same(got, runner.run(start, plan))


def test_run_time_obstacles_reach_the_workers(lever_task, pool) -> None:
    env = pool.env
    start = env.clone_state()
    held = next(m.index for m in lever_task.graph.modes if m.held())
    plan = ((held, 4),)
    runner = PlanRunner(env, 0.95, 1e-3)
    free = runner.run(start, plan)
    env.add_obstacle(SPHERE)
    try:
        assert env.obstacles_added is not None and len(env.obstacles_added) == 1
        blocked = runner.run(start, plan)
        # the sphere changes where the grasp gets to, so a worker without it would differ
        assert np.max(np.abs(blocked.obs - free.obs)) > 1e-3
        _same(pool.run_many(start, [plan])[0], blocked)
    finally:
        env.reset(options={"state": start})
    assert env.obstacles_added == ()
    _same(pool.run_many(start, [plan])[0], free)  # and leave with the episode


def test_a_world_given_whole_is_run_in_process(lever_task, stalled, pool) -> None:
    env = pool.env
    start = env.clone_state()
    env.reset(options={"state": start, "world": lever_task.world})
    assert env.obstacles_added == ()
    other = TaskEnv(lever_task, actions=env.actions)
    other.reset(options={"state": start})
    other.add_obstacle(SPHERE)
    env.reset(options={"state": start, "world": other.world})
    try:
        assert env.obstacles_added is None
        assert pool.run_many(start, [((0, 1),)]) is None
    finally:
        env.reset(options={"state": start})


def test_decisions_do_not_depend_on_the_roll_out_workers(stalled, mode_q) -> None:
    env, held = stalled
    c = env.compiled
    q = np.full(len(env.actions), -1.0)
    q[held] = 0.0
    by_mode = np.full(len(c.graph.modes), -10.0)
    by_mode[held] = -4.0
    policy = mode_q(q, env.actions, by_mode)
    cfg = RolloutConfig(actions=2, steps=4, detours=(1, 3))
    one = Decider(policy, env, cfg).decide(env.observe())
    two = Decider(policy, env, cfg, workers=2)
    try:
        assert two.pool is not None
        d = two.decide(env.observe())
    finally:
        two.close()
    assert len(one.scores) > 2 and one.plan[0][0] >= env.actions.n_modes  # detours ran
    assert (d.action, d.plan, d.scores) == (one.action, one.plan, one.scores)


def test_no_pool_without_a_roll_out(stalled, fixed_q) -> None:
    env, _ = stalled
    policy = fixed_q(np.zeros(len(env.actions)), env.actions)
    assert Decider(policy, env, RolloutConfig(enabled=False), workers=4).pool is None
    with pytest.raises(ValueError, match="at least 1"):
        PlanPool(env, 0.95, 0.0, 0)
