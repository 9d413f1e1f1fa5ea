"""Rollout decisions: the best n-step return among the top-k actions, not the argmax."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reactdsl.env import ActionSet, TaskEnv
from reactdsl.graph.checks import nominal_start
from reactdsl.learn.episode import back_and_forth
from reactdsl.learn.policy import Decider, RolloutConfig
from reactdsl.sim.state import State

ROOT = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def held_env(lever_task, grasp_lever):
    """The lever env in the grasped mode, reached from the nominal start by the grasp."""
    env, held = grasp_lever(lever_task, 4)
    return env, held, lever_task.graph.goal[0]


def test_rollout_overrules_a_wrong_argmax(held_env, fixed_q) -> None:
    env, held, goal = held_env
    start = env.clone_state()
    q = np.full(len(env.actions), -8.0)
    q[held] = -5.0     # greedy: stay in the grasp (never reaches the goal)
    q[goal] = -6.0     # second best: open the lever (reaches the goal in ~3 s)
    policy = fixed_q(q, env.actions)
    greedy = Decider(policy, env, RolloutConfig(enabled=False)).decide(env.observe())
    assert greedy.action == held and greedy.scores == {}
    dec = Decider(policy, env, RolloutConfig(actions=2, steps=4)).decide(env.observe())
    assert dec.action == goal
    assert dec.scores[goal] > dec.scores[held]
    assert -4.0 <= dec.scores[goal] < 0.0   # reached within the rollout: no bootstrap
    np.testing.assert_array_equal(env.state.q, start.q)  # the real state is untouched


def test_back_and_forth_counts_a_b_a() -> None:
    assert back_and_forth([1, 2, 1, 2, 2, 3]) == 2
    assert back_and_forth([1, 1, 1]) == 0
    assert back_and_forth([]) == 0


def test_rollout_config_overrides_the_tasks_size_only_where_given(held_env) -> None:
    env, _, _ = held_env
    learning = env.compiled.task.learning
    task = RolloutConfig.from_spec(learning)
    assert (task.actions, task.steps) == (learning.rollout.actions, learning.rollout.steps)
    cfg = RolloutConfig.from_spec(learning, actions=8)
    assert (cfg.actions, cfg.steps, cfg.gamma) == (8, learning.rollout.steps, learning.gamma)
    assert RolloutConfig.from_spec(learning, enabled=False, steps=2).describe() == "off"
    assert cfg.describe() == (f"on (top 8 x {learning.rollout.steps} decisions), "
                              "standstill 0.001, detours 1,3")


def test_a_masked_policy_never_picks_or_rolls_out_a_forbidden_action(held_env, fixed_q) -> None:
    env, held, goal = held_env
    c = env.compiled
    masked = ActionSet.from_task(c, 0, 2, mask="reachable")
    start_env = TaskEnv(c, actions=masked)
    q0 = nominal_start(c.symbols)
    obs, _ = start_env.reset(options={"state": State(q0, np.zeros_like(q0), 0.0,
                                                     c.graph.start)})
    q = np.linspace(-9.0, -3.0, len(masked))
    q[goal] = 0.0      # the best Q, but the goal is no neighbour of the start mode
    q[held] = -1.0
    greedy = Decider(fixed_q(q, masked), start_env, RolloutConfig(enabled=False)).decide(obs)
    assert greedy.action == held and greedy.q_values[goal] == -np.inf
    n_allowed = len(masked.allowed_in(c.graph.start))
    wide = Decider(fixed_q(q, masked), start_env, RolloutConfig(actions=len(masked), steps=1))
    dec = wide.decide(obs)
    assert goal not in dec.scores and len(dec.scores) == n_allowed < len(masked)
    assert np.isfinite(list(dec.scores.values())).all()
    # the same Q without the mask: the goal switch is chosen
    unmasked = ActionSet(masked.modes, masked.configs)
    assert Decider(fixed_q(q, unmasked), start_env,
                   RolloutConfig(enabled=False)).decide(obs).action == goal


def test_a_standstill_is_valued_by_the_roll_outs_that_move(held_env, fixed_q) -> None:
    env, held, _ = held_env
    saved = env.clone_state()
    try:
        _standstill(env, held, fixed_q)
    finally:   # the module's env, for the tests after this one
        env.reset(options={"state": saved})


def _standstill(env, held, fixed_q) -> None:
    for _ in range(4):   # at rest in the grasp: staying changes nothing
        env.step(held)
    target = len(env.actions) - 1
    q = np.full(len(env.actions), -9.0)
    q[held], q[target] = -5.0, -6.0
    policy = fixed_q(q, env.actions)
    # Q is the same everywhere: both roll-outs bootstrap to the same G, the tie keeps Q's order
    plain = Decider(policy, env, RolloutConfig(actions=2, steps=2, standstill=0.0,
                                               detours=())).decide(env.observe())
    assert plain.action == held
    assert plain.scores[held] == pytest.approx(plain.scores[target])
    still = Decider(policy, env, RolloutConfig(actions=2, steps=2, standstill=1e-3,
                                               detours=()))
    dec = still.decide(env.observe())
    assert dec.action == target and dec.plan == ((target, 2),)
    # staying two decisions, then the best that moves
    assert dec.scores[held] == pytest.approx(-1.95 + 0.95 ** 2 * dec.scores[target])


def test_a_detour_is_tried_where_the_best_switch_stays_in_its_mode(held_env, mode_q) -> None:
    c = held_env[0].compiled
    env = TaskEnv(c, actions=ActionSet.from_task(c, 0, 4))
    held = next(m.index for m in c.graph.modes if m.held())
    # lever start 2 of seed 0: the grasp stalls for 4 decisions; after a detour it holds
    env.reset(options={"state": env.sampler.sample(np.random.default_rng([2, 0]))})
    q = np.full(len(env.actions), -1.0)
    q[held] = 0.0                     # the switch Q ranks first
    by_mode = np.full(len(c.graph.modes), -10.0)
    by_mode[held] = -4.0              # and holding the lever is worth more than not
    policy = mode_q(q, env.actions, by_mode)
    plain = Decider(policy, env, RolloutConfig(actions=2, steps=4, detours=())).decide(
        env.observe())
    assert plain.action == held and plain.plan == ((held, 4),)
    dec = Decider(policy, env, RolloutConfig(actions=2, steps=4, detours=(1,))).decide(
        env.observe())
    assert dec.action >= env.actions.n_modes and dec.plan == ((dec.action, 1), (held, 4))
    assert set(dec.scores) >= set(range(env.actions.n_modes, len(env.actions)))
    assert dec.scores[dec.action] > plain.scores[held]
    env.step(dec.action)              # the winning plan, carried out, switches
    for _ in range(4):
        env.step(held)
    assert env.state.mode == held


def test_rollout_config_reads_and_reports_standstills_and_detours(held_env) -> None:
    env, _, _ = held_env
    cfg = RolloutConfig.from_spec(env.compiled.task.learning, standstill=1e-3, detours=(1, 3))
    assert (cfg.standstill, cfg.detours) == (1e-3, (1, 3))
    assert cfg.describe().endswith("standstill 0.001, detours 1,3")
    assert cfg.to_json()["detours"] == [1, 3]
    # on by default; off, the report's config is the one written before these existed
    assert (RolloutConfig().standstill, RolloutConfig().detours) == (1e-3, (1, 3))
    assert RolloutConfig.from_spec(env.compiled.task.learning).to_json() == \
        RolloutConfig().to_json()
    plain = RolloutConfig(standstill=0.0, detours=())
    assert set(plain.to_json()) == {"enabled", "actions", "steps", "avoid_repeats"}
    assert set(RolloutConfig(enabled=False).to_json()) == set(plain.to_json())  # greedy
