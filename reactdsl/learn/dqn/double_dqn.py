"""Double DQN on Stable-Baselines3 (SB3's ``DQN`` bootstraps with max_a Q_target: plain DQN).

Double Q-learning (van Hasselt et al.; used with the dueling network as in the paper's [28])
decouples action *selection* from action *evaluation*:

    a* = argmax_a Q_online(s', a)
    y  = r + γ · (1 − done) · Q_target(s', a*)

whereas plain DQN uses y = r + γ (1 − done) max_a Q_target(s', a), which over-estimates when
the target network's errors pick the maximum. The loss is SB3's: Huber (``smooth_l1_loss``,
δ = 1) between Q_online(s, a) and y, mean over the batch, then the gradient norm is clipped
to ``max_grad_norm`` and the optimizer steps.

With an action mask (``env.action_mask``, set as ``DoubleDQN.allowed``) the argmax ranges
over the actions that s''s tracked mode allows: a* = argmax_{a ∈ A(σ(s'))} Q_online(s', a).

``train_on_batch`` is the single gradient step; SB3's ``train()`` (replay-buffer sampling, used
by ``learn()``) and the offline loop (``offline.py``, batches from a fixed data set) both call
it, so they share the loss code.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch
import torch.nn.functional as F
from stable_baselines3 import DQN
from stable_baselines3.common.type_aliases import ReplayBufferSamples


def double_q_target(
    rewards: torch.Tensor,
    dones: torch.Tensor,
    next_q_online: torch.Tensor,
    next_q_target: torch.Tensor,
    discounts: torch.Tensor | float,
    allowed: torch.Tensor | None = None,
) -> torch.Tensor:
    """y = r + γ (1 − done) Q_target(s', argmax_a Q_online(s', a)).

    :param rewards: (B, 1).
    :param dones: (B, 1), 1 for terminal s'.
    :param next_q_online: (B, |A|) Q_online(s', ·), used only to pick a*.
    :param next_q_target: (B, |A|) Q_target(s', ·), evaluated at a*.
    :param discounts: γ, or (B, 1) per-sample discounts (SB3's n-step buffer gives γⁿ).
    :param allowed: (B, |A|) bool, the actions s' allows (None: all).
    :return: (B, 1) TD targets (no gradient).
    """
    if allowed is not None:
        next_q_online = next_q_online.masked_fill(~allowed, -torch.inf)
    best = next_q_online.argmax(dim=1, keepdim=True)
    next_q = torch.gather(next_q_target, dim=1, index=best)
    return rewards + (1 - dones) * discounts * next_q


class GradientStep(NamedTuple):
    """One gradient step: the batch's Huber loss and mean Q_online(s, a) (before the step)."""

    loss: float
    mean_q: float


class DoubleDQN(DQN):
    """SB3 ``DQN`` with double-Q targets; otherwise SB3's DQN (loss, clipping, logging, save/load).

    Use with ``DuelingDQNPolicy`` for the paper's dueling double DQN.
    """

    allowed: torch.Tensor | None = None
    """(|Σ|, |A|) bool action mask by tracked mode (the observation's one-hot tail), or None."""

    def set_action_mask(self, allowed: np.ndarray | None) -> None:
        """Mask the double-Q argmax with ``allowed[σ, a]`` (``ActionMask.allowed``)."""
        # a copy: the mask's own array is read-only, torch wants a writable one
        self.allowed = None if allowed is None else torch.tensor(
            np.array(allowed, dtype=bool), device=self.device)

    @torch.no_grad()
    def td_target(self, replay_data: ReplayBufferSamples) -> torch.Tensor:
        """Double-Q target y for a batch (see ``double_q_target``)."""
        discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma
        nxt = replay_data.next_observations
        allowed = None
        if self.allowed is not None:
            allowed = self.allowed[nxt[:, -self.allowed.shape[0]:].argmax(dim=1)]
        return double_q_target(
            replay_data.rewards,
            replay_data.dones,
            self.q_net(nxt),
            self.q_net_target(nxt),
            discounts,
            allowed,
        )

    def train_on_batch(self, replay_data: ReplayBufferSamples) -> GradientStep:
        """One gradient step on ``replay_data``: Huber(Q_online(s, a), y), clip, optimizer step.

        Does not touch ``_n_updates``, the learning rate or the logger (callers do, as SB3's
        ``train()`` does once per call).
        """
        target_q_values = self.td_target(replay_data)
        current_q_values = self.q_net(replay_data.observations)
        current_q_values = torch.gather(current_q_values, dim=1, index=replay_data.actions.long())
        # Huber loss (less sensitive to outliers), as SB3
        loss = F.smooth_l1_loss(current_q_values, target_q_values)

        self.policy.optimizer.zero_grad()
        loss.backward()
        # Clip gradient norm, as SB3
        torch.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
        self.policy.optimizer.step()
        return GradientStep(loss.item(), current_q_values.detach().mean().item())

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        """SB3's ``DQN.train`` with the double-Q target (same logger keys)."""
        # Switch to train mode (this affects batch norm / dropout)
        self.policy.set_training_mode(True)
        # Update learning rate according to schedule
        self._update_learning_rate(self.policy.optimizer)

        losses = []
        for _ in range(gradient_steps):
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            losses.append(self.train_on_batch(replay_data).loss)

        # Increase update counter
        self._n_updates += gradient_steps

        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", np.mean(losses))
