"""A plan's outcome must not depend on the plans run before it (``Controller.reset`` at every
roll-out start). Dual's random targets broke it until session 14: pinocchio's appendModel
had left pairs in the world's geometry, so one pair id named many pairs, and the native
core's broad phase, dropping one of them, left another's distance uncomputed (stale from
the plan before)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from reactdsl.compiler import compile_task
from reactdsl.env import ActionSet, TaskEnv
from reactdsl.learn.policy.plans import PlanRunner

ROOT = Path(__file__).resolve().parents[3]


def test_a_random_target_plan_does_not_depend_on_the_plan_before(tmp_path) -> None:
    c = compile_task(ROOT / "tasks" / "dual.yaml", tmp_path)
    env = TaskEnv(c, actions=ActionSet.from_task(c, 2))
    env.reset(options={"state": env.sampler.sample(np.random.default_rng([0, 0]))})
    s = env.clone_state()
    n = env.actions.n_modes
    a, b = ((n + 2, 1), (2, 4)), ((n, 3), (3, 4))
    fresh = PlanRunner(env, 0.95).run(s, a)
    runner = PlanRunner(env, 0.95)
    runner.run(s, b)
    np.testing.assert_array_equal(runner.run(s, a).obs, fresh.obs)
