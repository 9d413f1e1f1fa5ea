"""Dueling double DQN learning core: head, targets, architecture, determinism, resume, learning."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.type_aliases import ReplayBufferSamples
from torch import nn

from reactdsl.learn.common import SpacesOnlyEnv, Transitions
from reactdsl.learn.dqn import (
    DoubleDQN,
    DuelingDQNPolicy,
    DuelingHead,
    OfflineConfig,
    double_q_target,
    dueling_aggregate,
    load_checkpoint,
    make_model,
    read_state,
    train_offline,
)
from reactdsl.spec.learning import LearningSpec

SMALL = dict(width=16, blocks=2, batch_size=64, learning_rate=1e-3, num_threads=1)


def random_data(n: int = 512, obs_dim: int = 6, n_actions: int = 4, seed: int = 0) -> Transitions:
    rng = np.random.default_rng(seed)
    return Transitions(
        observations=rng.normal(size=(n, obs_dim)),
        actions=rng.integers(0, n_actions, n),
        rewards=-np.ones(n),
        next_observations=rng.normal(size=(n, obs_dim)),
        dones=rng.random(n) < 0.1,
    )


def state_dict(model: DoubleDQN) -> dict[str, torch.Tensor]:
    """Online and target networks."""
    return {k: v.detach().clone() for k, v in model.policy.state_dict().items()}


def same_weights(a: DoubleDQN, b: DoubleDQN) -> bool:
    sa, sb = state_dict(a), state_dict(b)
    return sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


# --- dueling head -------------------------------------------------------------------------


def test_dueling_aggregate_hand_computed() -> None:
    value = torch.tensor([[1.0], [-2.0]])
    advantage = torch.tensor([[1.0, 2.0, 3.0], [0.0, 0.0, 3.0]])  # means 2 and 1
    expected = torch.tensor([[0.0, 1.0, 2.0], [-3.0, -3.0, 0.0]])
    assert torch.equal(dueling_aggregate(value, advantage), expected)


def test_dueling_head_with_hand_set_weights() -> None:
    head = DuelingHead(width=2, n_actions=3)
    with torch.no_grad():
        head.value.weight.copy_(torch.tensor([[1.0, 0.0]]))
        head.value.bias.copy_(torch.tensor([0.5]))
        head.advantage.weight.copy_(torch.tensor([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]))
        head.advantage.bias.zero_()
    # h = (2, 4): V = 2.5, A = (2, 4, 6), mean A = 4 → Q = 2.5 + (−2, 0, 2)
    q = head(torch.tensor([[2.0, 4.0]]))
    assert torch.allclose(q, torch.tensor([[0.5, 2.5, 4.5]]))


# --- double-Q target ----------------------------------------------------------------------

REWARDS = torch.tensor([[-1.0], [-1.0], [-1.0]])
DONES = torch.tensor([[0.0], [1.0], [0.0]])
NEXT_Q_ONLINE = torch.tensor([[1.0, 5.0, 2.0], [3.0, 0.0, 0.0], [0.0, 0.0, 7.0]])
NEXT_Q_TARGET = torch.tensor([[4.0, 0.5, 3.0], [9.0, 9.0, 9.0], [1.0, 2.0, -2.0]])
GAMMA = 0.9
# Online argmax: 1, 0, 2 → target values 0.5, (terminal), −2.
DOUBLE_Y = torch.tensor([[-1 + 0.9 * 0.5], [-1.0], [-1 + 0.9 * -2.0]])
PLAIN_Y = torch.tensor([[-1 + 0.9 * 4.0], [-1.0], [-1 + 0.9 * 2.0]])  # max over the target


def test_double_q_target_hand_computed() -> None:
    y = double_q_target(REWARDS, DONES, NEXT_Q_ONLINE, NEXT_Q_TARGET, GAMMA)
    assert torch.allclose(y, DOUBLE_Y)
    assert not torch.allclose(y, PLAIN_Y)  # plain DQN differs on rows 0 and 2
    discounts = torch.tensor([[0.5], [0.5], [1.0]])  # n-step buffers pass per-sample γⁿ
    y = double_q_target(REWARDS, DONES, NEXT_Q_ONLINE, NEXT_Q_TARGET, discounts)
    assert torch.allclose(y, torch.tensor([[-0.75], [-1.0], [-3.0]]))


class Fixed(nn.Module):
    def __init__(self, q: torch.Tensor) -> None:
        super().__init__()
        self.q = q

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.q


def test_double_dqn_td_target_uses_online_argmax_and_target_value() -> None:
    model = make_model(OfflineConfig(gamma=GAMMA, **SMALL), *spaces(obs_dim=2, n_actions=3))
    model.q_net, model.q_net_target = Fixed(NEXT_Q_ONLINE), Fixed(NEXT_Q_TARGET)
    batch = ReplayBufferSamples(
        observations=torch.zeros(3, 2), actions=torch.zeros(3, 1, dtype=torch.long),
        next_observations=torch.zeros(3, 2), dones=DONES, rewards=REWARDS,
    )
    assert torch.allclose(model.td_target(batch), DOUBLE_Y)


def test_masked_double_q_target_picks_the_best_allowed_action() -> None:
    allowed = torch.tensor([[True, False, True], [True, True, True], [True, True, False]])
    # online argmax among the allowed: 2, (terminal), 0 or 1 (tie: the first) → 3.0, −, 1.0
    y = double_q_target(REWARDS, DONES, NEXT_Q_ONLINE, NEXT_Q_TARGET, GAMMA, allowed)
    assert torch.allclose(y, torch.tensor([[-1 + 0.9 * 3.0], [-1.0], [-1 + 0.9 * 1.0]]))


def test_double_dqn_masks_by_the_mode_of_the_next_observation() -> None:
    model = make_model(OfflineConfig(gamma=GAMMA, **SMALL), *spaces(obs_dim=3, n_actions=3))
    model.q_net, model.q_net_target = Fixed(NEXT_Q_ONLINE), Fixed(NEXT_Q_TARGET)
    # two modes, the one-hot tail is the observation's last two entries
    model.set_action_mask(np.array([[True, True, True], [True, False, True]]))
    nxt = torch.tensor([[0.0, 0, 1], [0.0, 1, 0], [0.0, 1, 0]])
    batch = ReplayBufferSamples(
        observations=torch.zeros(3, 3), actions=torch.zeros(3, 1, dtype=torch.long),
        next_observations=nxt, dones=DONES, rewards=REWARDS,
    )
    # row 0 (mode 1) loses action 1: online argmax 2 → 3.0; row 2 (mode 0): unchanged
    assert torch.allclose(model.td_target(batch),
                          torch.tensor([[-1 + 0.9 * 3.0], [-1.0], [-1 + 0.9 * -2.0]]))


def spaces(obs_dim: int, n_actions: int):
    env = SpacesOnlyEnv.from_dims(obs_dim, n_actions)
    return env.observation_space, env.action_space


# --- architecture -------------------------------------------------------------------------


def test_default_network_has_13_hidden_dense_layers_and_dueling_heads() -> None:
    config = OfflineConfig.from_spec(LearningSpec())
    assert (config.width, config.blocks, config.gamma, config.batch_size) == (64, 6, 0.95, 320)
    model = make_model(config, *spaces(obs_dim=50, n_actions=40))
    assert isinstance(model.policy, DuelingDQNPolicy)
    for qnet in (model.q_net, model.q_net_target):
        net = qnet.q_net
        hidden = net.hidden_dense_layers()
        assert len(hidden) == 13
        assert [(m.in_features, m.out_features) for m in hidden] == [(50, 64)] + [(64, 64)] * 12
        assert sum(isinstance(m, nn.ELU) for m in net.trunk.modules()) == 13
        assert (net.head.value.in_features, net.head.value.out_features) == (64, 1)
        assert (net.head.advantage.in_features, net.head.advantage.out_features) == (64, 40)
        assert sum(isinstance(m, nn.Linear) for m in qnet.modules()) == 15  # 13 + 2 heads
    assert all(torch.equal(a, b) for a, b in zip(  # the target starts as a copy
        model.q_net.parameters(), model.q_net_target.parameters(), strict=True))
    q = model.q_net(torch.zeros(7, 50))
    assert q.shape == (7, 40)


def test_sb3_train_path_with_replay_buffer_runs() -> None:
    """The overridden ``train()`` (used by ``learn()``) samples SB3's buffer and shares the step."""
    obs_space, act_space = spaces(obs_dim=3, n_actions=2)
    model = DoubleDQN(DuelingDQNPolicy, SpacesOnlyEnv(obs_space, act_space), buffer_size=50,
                      policy_kwargs=dict(width=8, blocks=1), seed=0, device="cpu")
    rng = np.random.default_rng(0)
    for _ in range(20):
        model.replay_buffer.add(rng.normal(size=(1, 3)), rng.normal(size=(1, 3)),
                                np.array([[rng.integers(2)]]), np.array([-1.0]),
                                np.array([False]), [{}])
    model.set_logger(Logger(folder=None, output_formats=[]))
    before = state_dict(model)
    model.train(gradient_steps=3, batch_size=8)
    assert model._n_updates == 3
    assert np.isfinite(model.logger.name_to_value["train/loss"])
    assert any(not torch.equal(before[k], v) for k, v in state_dict(model).items())


def test_spaces_only_env_refuses_to_run() -> None:
    env = SpacesOnlyEnv.from_dims(4, 3)
    with pytest.raises(RuntimeError, match="offline"):
        env.reset()
    with pytest.raises(RuntimeError, match="offline"):
        env.step(0)


def test_transitions_validation() -> None:
    d = random_data(10)
    with pytest.raises(ValueError, match="actions"):
        Transitions(d.observations, d.actions[:5], d.rewards, d.next_observations, d.dones)
    with pytest.raises(ValueError, match="next_observations"):
        Transitions(d.observations, d.actions, d.rewards, d.next_observations[:, :2], d.dones)
    with pytest.raises(ValueError, match="n_actions"):
        train_offline(d, OfflineConfig(epochs=1, **SMALL), n_actions=2)


# --- determinism and resume ---------------------------------------------------------------


def test_same_seed_same_weights_different_seed_different_weights() -> None:
    data = random_data()
    a = train_offline(data, OfflineConfig(epochs=3, seed=1, **SMALL), n_actions=4)
    b = train_offline(data, OfflineConfig(epochs=3, seed=1, **SMALL), n_actions=4)
    c = train_offline(data, OfflineConfig(epochs=3, seed=2, **SMALL), n_actions=4)
    assert same_weights(a.model, b.model)
    assert [h.loss for h in a.history] == [h.loss for h in b.history]
    assert not same_weights(a.model, c.model)
    assert a.history[-1].n_updates == 3 * 8  # ⌈512 / 64⌉ steps per epoch
    # The target network is a hard copy of the online one after every epoch.
    assert all(torch.equal(p, q) for p, q in zip(
        a.model.q_net.parameters(), a.model.q_net_target.parameters(), strict=True))


def test_a_mask_changes_training_and_a_masked_run_does_not_resume_unmasked(tmp_path) -> None:
    from reactdsl.env.action_mask import ActionMask

    data = random_data(n=256, obs_dim=6)   # modes read off the last 2 entries
    mask = ActionMask.reachable([[], []], 2)   # each mode allows itself and the 2 targets
    plain = train_offline(data, OfflineConfig(epochs=2, **SMALL), n_actions=4)
    ckpt = tmp_path / "ckpt"
    masked = train_offline(data, OfflineConfig(epochs=2, **SMALL), n_actions=4,
                           action_mask=mask, checkpoint_dir=ckpt)
    assert not same_weights(plain.model, masked.model)
    with pytest.raises(ValueError, match="data set or spaces differ"):
        train_offline(data, OfflineConfig(epochs=3, **SMALL), n_actions=4,
                      checkpoint_dir=ckpt, resume=True)
    with pytest.raises(ValueError, match="does not fit"):
        train_offline(data, OfflineConfig(epochs=1, **SMALL), n_actions=4,
                      action_mask=ActionMask.reachable([[], []], 3))


def test_resume_equals_uninterrupted_run(tmp_path) -> None:
    data = random_data(n=300)  # last batch of each epoch is partial (300 = 4·64 + 44)
    full = train_offline(data, OfflineConfig(epochs=4, **SMALL), n_actions=4)

    ckpt = tmp_path / "ckpt"
    first = train_offline(data, OfflineConfig(epochs=2, **SMALL), n_actions=4,
                          checkpoint_dir=ckpt, log_dir=tmp_path / "log")
    assert read_state(ckpt)["epoch"] == 2
    assert sorted(p.name for p in ckpt.iterdir()) == ["epoch-0002.zip", "state.json"]
    assert not same_weights(first.model, full.model)

    resumed = train_offline(data, OfflineConfig(epochs=4, **SMALL), n_actions=4,
                            checkpoint_dir=ckpt, resume=True, log_dir=tmp_path / "log")
    assert resumed.start_epoch == 2
    assert same_weights(resumed.model, full.model)
    assert [h.loss for h in resumed.history] == [h.loss for h in full.history]
    assert resumed.model._n_updates == full.model._n_updates
    state = json.loads((ckpt / "state.json").read_text())
    assert state["epoch"] == 4 and len(state["history"]) == 4
    assert sorted(p.name for p in (tmp_path / "log").iterdir()) == [
        "progress.csv", "progress_from_epoch2.csv"]

    # The saved zip rebuilds the model without SB3's pickle-based load.
    loaded = load_checkpoint(ckpt)
    obs = torch.as_tensor(data.observations[:5])
    assert torch.equal(loaded.q_net(obs), resumed.model.q_net(obs))

    # Resuming a finished run trains nothing; resuming with other settings is refused.
    again = train_offline(data, OfflineConfig(epochs=4, **SMALL), n_actions=4,
                          checkpoint_dir=ckpt, resume=True)
    assert same_weights(again.model, full.model) and again.start_epoch == 4
    with pytest.raises(ValueError, match="gamma"):
        train_offline(data, OfflineConfig(epochs=5, gamma=0.5, **SMALL), n_actions=4,
                      checkpoint_dir=ckpt, resume=True)
    with pytest.raises(ValueError, match="data set"):
        train_offline(random_data(n=300, seed=9), OfflineConfig(epochs=5, **SMALL),
                      n_actions=4, checkpoint_dir=ckpt, resume=True)


def test_callback_can_stop_and_run_resumes(tmp_path) -> None:
    data = random_data(n=256)
    full = train_offline(data, OfflineConfig(epochs=3, **SMALL), n_actions=4)
    seen: list[int] = []

    def stop_after_one(stats) -> bool:
        seen.append(stats.epoch)
        return stats.epoch < 1

    part = train_offline(data, OfflineConfig(epochs=3, **SMALL), n_actions=4,
                         checkpoint_dir=tmp_path, callback=stop_after_one)
    assert seen == [1] and part.stopped_early
    rest = train_offline(data, OfflineConfig(epochs=3, **SMALL), n_actions=4,
                         checkpoint_dir=tmp_path, resume=True,
                         callback=lambda stats: seen.append(stats.epoch))
    assert seen == [1, 2, 3]
    assert same_weights(rest.model, full.model)


# --- it learns ----------------------------------------------------------------------------


def chain_mdp_data(n_states: int = 5, n: int = 1000, seed: int = 0) -> Transitions:
    """States 0…n−1 in a line (one-hot), actions 0 = left, 1 = right, reward −1 per step,
    episode terminates on reaching the last state; random actions from every non-goal state."""
    rng = np.random.default_rng(seed)
    s = rng.integers(0, n_states - 1, n)
    a = rng.integers(0, 2, n)
    s2 = np.clip(s + np.where(a == 1, 1, -1), 0, n_states - 1)
    eye = np.eye(n_states, dtype=np.float32)
    return Transitions(eye[s], a, -np.ones(n), eye[s2], s2 == n_states - 1)


def test_offline_training_learns_optimal_chain_policy() -> None:
    n_states, gamma = 5, 0.95
    config = OfflineConfig(epochs=25, gamma=gamma, width=32, blocks=1, batch_size=50,
                           learning_rate=3e-3, num_threads=1)
    result = train_offline(chain_mdp_data(n_states), config, n_actions=2)
    obs = np.eye(n_states, dtype=np.float32)[: n_states - 1]
    actions, _ = result.model.predict(obs, deterministic=True)
    assert actions.tolist() == [1] * (n_states - 1)  # always right: optimal from every state
    # Q*(s, right) = −(1 − γ^d) / (1 − γ), d = steps to the goal.
    with torch.no_grad():
        q_right = result.model.q_net(torch.as_tensor(obs))[:, 1].numpy()
    d = n_states - 1 - np.arange(n_states - 1)
    np.testing.assert_allclose(q_right, -(1 - gamma**d) / (1 - gamma), atol=0.25)
