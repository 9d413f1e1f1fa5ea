"""The private parts of SB3's DQN that ``learn.dqn`` reads and writes exist in the installed
version, and that version is inside the range pyproject.toml pins (the tested minor one)."""

from __future__ import annotations

import re
from pathlib import Path

import stable_baselines3
from stable_baselines3 import DQN

ROOT = Path(__file__).resolve().parents[2]


def test_installed_sb3_is_in_the_pinned_range() -> None:
    text = (ROOT / "pyproject.toml").read_text()
    low, high = re.search(r'"stable-baselines3>=([\d.]+),<([\d.]+)"', text).groups()

    def key(v: str) -> tuple[int, ...]:
        return tuple(int(x) for x in re.match(r"[\d.]+", v).group().strip(".").split("."))
    assert key(low) <= key(stable_baselines3.__version__) < key(high)


def test_the_private_attributes_used_exist() -> None:
    model = DQN("MlpPolicy", "CartPole-v1", learning_starts=0, device="cpu")
    assert isinstance(model._n_updates, int)  # checkpoints store it, training adds to it
    assert hasattr(model, "_current_progress_remaining")  # the learning-rate schedule reads it
    from stable_baselines3.common.logger import configure

    model.set_logger(configure(None, []))  # as learn.dqn.offline does before training
    model._current_progress_remaining = 0.5
    model._update_learning_rate(model.policy.optimizer)
