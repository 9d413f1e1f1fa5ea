"""A plan's outcome must not depend on the plans run before it (``Controller.reset`` at every
roll-out start). Known to fail on dual's random targets with the native core (session 13,
docs/results.md): strict xfail, so that the fix shows up as a failure to remove the mark."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.env import ActionSet, TaskEnv
from reactdsl.learn.policy.plans import PlanRunner

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.xfail(strict=True, raises=AssertionError, reason="the native core keeps state "
                   "across reset on the ConfigTarget path (session 13)")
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
