"""Offline training of the dueling double DQN over a fixed data set (paper Section V-A).

The data set is used "as one large replay buffer without running new episodes during
training": each epoch is one pass over all N transitions in shuffled mini-batches of
``batch_size`` (⌈N / batch_size⌉ gradient steps, the last batch possibly smaller), Adam with the
given learning rate, and after every epoch the target network is replaced by a hard copy of the
online network (θ⁻ ← θ), so epoch e regresses onto targets computed with the weights at the end
of epoch e − 1 (fitted Q-iteration with a warm-started regressor). SB3's replay buffer is
bypassed: batches go straight into ``DoubleDQN.train_on_batch``, the same gradient step that
``DoubleDQN.train()`` uses.

Determinism: ``DQN(seed=...)`` seeds Python/numpy/torch before the networks are built (same
initial weights), the shuffling uses its own ``numpy.random.Generator(PCG64(seed))``, and the
loop runs under ``torch.use_deterministic_algorithms(True)``. Same seed + same data + same torch
build and thread count ⇒ bitwise identical weights.

Checkpoints (``checkpoint_dir``), written after every epoch, both atomically:

- ``epoch-NNNN.zip``: the online and target networks and Adam's state as pickle-free arrays
  plus JSON (``model_state``, ``common.array_zip``): a checkpoint is data, loading it runs
  no code (SB3's own ``save``/``load`` unpickle; they are not used);
- ``state.json``: the commit point — epoch number, the zip's name, the shuffling Generator's
  state, torch's RNG state, the training configuration, the data fingerprint, the per-epoch
  history. It is replaced after the zip, so a crash in between leaves the previous, consistent
  pair; older zips are removed once it is in place.

``resume=True`` restores that state and continues with the next epoch; the result is bitwise
the same as an uninterrupted run with the same seed (the schedule of the learning rate, if any,
is indexed by epoch / ``epochs``; the paper's is constant).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from gymnasium import spaces

from ...env.action_mask import ActionMask
from ...files import atomic_write_json
from ..common.array_zip import read_array_zip, write_array_zip
from ..common.callbacks import EpochCallback, EpochStats
from ..common.dataset import Transitions
from ..common.determinism import (
    deterministic_torch,
    generator_state,
    restore_generator,
    restore_torch_rng,
    torch_rng_state,
)
from ..common.logging import make_logger
from ..common.spaces_env import SpacesOnlyEnv
from .double_dqn import DoubleDQN
from .model_state import build_model, model_arrays, network_json
from .network import DuelingDQNPolicy

if TYPE_CHECKING:
    from ...spec.learning import LearningSpec

STATE_FILE = "state.json"
CHECKPOINT_FORMAT = 2
"""2: pickle-free ``epoch-NNNN.zip`` (1 was an SB3 ``save``, refused: it would unpickle)."""


@dataclass(frozen=True)
class OfflineConfig:
    """Training parameters; defaults are the paper's (Section V-A) and ``LearningSpec``'s.

    ``max_grad_norm`` is SB3's DQN default (the paper does not state one). Adam uses torch's
    defaults β₁ = 0.9, β₂ = 0.999 (the paper's values), ε = 1e-8.

    ``num_threads``: torch intra-op threads while training (restored afterwards); ``None``
    keeps torch's setting. Default 1: for this 64-wide network at batch 320, 1 thread was as
    fast as 2 on the 2-core machine when idle (~2.2 vs ~2.5 s per epoch per 10^5 transitions)
    and ~10× faster when other processes competed for the cores (OpenMP threads then wait on
    each other); see ``benchmarks/learning_train.py``. Bitwise reproducibility assumes the same
    thread count.
    """

    gamma: float = 0.95
    batch_size: int = 320
    learning_rate: float = 1e-4
    epochs: int = 100
    width: int = 64
    blocks: int = 6
    seed: int = 0
    max_grad_norm: float = 10.0
    device: str = "cpu"
    deterministic: bool = True
    num_threads: int | None = 1

    def __post_init__(self) -> None:
        if not 0 < self.gamma <= 1:
            raise ValueError(f"gamma must be in (0, 1], got {self.gamma}")
        if self.batch_size < 1 or self.epochs < 1 or self.width < 1 or self.blocks < 0:
            raise ValueError(f"invalid configuration {self}")
        if self.learning_rate <= 0 or self.max_grad_norm <= 0:
            raise ValueError(f"learning_rate and max_grad_norm must be > 0 ({self})")

    @classmethod
    def from_spec(cls, spec: LearningSpec, **overrides: Any) -> OfflineConfig:
        """From a task's ``learning:`` section; ``overrides`` (e.g. ``epochs=2``) win."""
        values: dict[str, Any] = dict(
            gamma=spec.gamma,
            batch_size=spec.batch_size,
            learning_rate=spec.learning_rate,
            epochs=spec.epochs,
            width=spec.network.width,
            blocks=spec.network.blocks,
            seed=spec.seed,
        )
        values.update(overrides)
        return cls(**values)

    def resume_key(self) -> dict[str, Any]:
        """Everything that must match to resume (not ``epochs``: a run may be extended)."""
        key = asdict(self)
        for name in ("epochs", "device", "deterministic", "num_threads"):
            key.pop(name)
        return key


@dataclass
class OfflineResult:
    """The trained model, the history of all epochs (including resumed ones) and where it began."""

    model: DoubleDQN
    history: list[EpochStats] = field(default_factory=list)
    start_epoch: int = 0
    stopped_early: bool = False


def make_model(
    config: OfflineConfig, observation_space: spaces.Box, action_space: spaces.Discrete
) -> DoubleDQN:
    """A ``DoubleDQN`` with the ``DuelingDQNPolicy``, built on a ``SpacesOnlyEnv``.

    The replay buffer is allocated with size 1 (SB3 always allocates one; offline training does
    not use it). For online ``learn()`` build ``DoubleDQN`` yourself with a real env.
    """
    env = SpacesOnlyEnv(observation_space, action_space)
    return DoubleDQN(
        DuelingDQNPolicy,
        env,
        learning_rate=config.learning_rate,
        buffer_size=1,
        learning_starts=0,
        batch_size=config.batch_size,
        tau=1.0,
        gamma=config.gamma,
        target_update_interval=1,
        max_grad_norm=config.max_grad_norm,
        policy_kwargs=dict(width=config.width, blocks=config.blocks),
        seed=config.seed,
        device=config.device,
        verbose=0,
    )


def update_target(model: DoubleDQN) -> None:
    """Hard target update θ⁻ ← θ (parameters and buffers, bitwise)."""
    model.q_net_target.load_state_dict(model.q_net.state_dict())


def read_state(checkpoint_dir: str | Path) -> dict[str, Any] | None:
    """The committed checkpoint state of ``checkpoint_dir``, or ``None`` if there is none."""
    path = Path(checkpoint_dir) / STATE_FILE
    if not path.exists():
        return None
    try:
        state = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"{path}: unreadable checkpoint state ({exc}); remove "
                         f"{path.parent} to train from scratch") from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        fmt = state.get("format") if isinstance(state, dict) else None
        raise ValueError(f"{path}: checkpoint format {fmt!r}, this reactdsl reads format "
                         f"{CHECKPOINT_FORMAT} (older checkpoints are SB3 pickles and are "
                         f"not loaded); remove {path.parent} to train from scratch")
    return state


def load_checkpoint(checkpoint_dir: str | Path, device: str = "cpu") -> DoubleDQN:
    """The latest checkpointed model of ``checkpoint_dir`` (weights and Adam state)."""
    state = read_state(checkpoint_dir)
    if state is None:
        raise FileNotFoundError(f"no {STATE_FILE} in {checkpoint_dir}")
    return _read_checkpoint(Path(checkpoint_dir), state)


def _read_checkpoint(checkpoint_dir: Path, state: dict[str, Any]) -> DoubleDQN:
    name = state.get("model")
    if not isinstance(name, str) or Path(name).name != name:
        raise ValueError(f"{checkpoint_dir / STATE_FILE}: model: expected a file name")
    docs, arrays = read_array_zip(checkpoint_dir / name, ("checkpoint",))
    meta = docs["checkpoint"]
    return build_model(meta.get("network"), arrays, meta.get("optimizer"))


def _save_checkpoint(
    checkpoint_dir: Path,
    model: DoubleDQN,
    epoch: int,
    rng: np.random.Generator,
    config: OfflineConfig,
    data_info: dict[str, Any],
    history: list[EpochStats],
) -> None:
    name = f"epoch-{epoch:04d}.zip"
    arrays, optimizer = model_arrays(model, optimizer=True)
    write_array_zip(checkpoint_dir / name, {"checkpoint": {
        "format": CHECKPOINT_FORMAT, "network": network_json(model), "optimizer": optimizer}},
        arrays)
    atomic_write_json(
        checkpoint_dir / STATE_FILE,
        {
            "format": CHECKPOINT_FORMAT,
            "epoch": epoch,
            "model": name,
            "n_updates": int(model._n_updates),
            "rng": {"numpy": generator_state(rng), "torch": torch_rng_state()},
            "config": config.resume_key(),
            "epochs": config.epochs,
            "data": data_info,
            "history": [h.to_dict() for h in history],
        },
    )
    for old in checkpoint_dir.glob("epoch-*.zip"):
        if old.name != name:
            old.unlink(missing_ok=True)


def _check_resumable(state: dict[str, Any], config: OfflineConfig, data_info: dict[str, Any],
                     checkpoint_dir: Path) -> None:
    if state["config"] != config.resume_key():
        diff = {k: (state["config"].get(k), v) for k, v in config.resume_key().items()
                if state["config"].get(k) != v}
        raise ValueError(
            f"cannot resume from {checkpoint_dir}: training configuration differs "
            f"(checkpoint, now): {diff}"
        )
    if state["data"] != data_info:
        raise ValueError(
            f"cannot resume from {checkpoint_dir}: the data set or spaces differ "
            f"(checkpoint {state['data']}, now {data_info})"
        )


def train_offline(
    data: Transitions,
    config: OfflineConfig,
    *,
    n_actions: int | None = None,
    observation_space: spaces.Box | None = None,
    action_space: spaces.Discrete | None = None,
    checkpoint_dir: str | Path | None = None,
    resume: bool = False,
    log_dir: str | Path | None = None,
    tensorboard: bool | None = None,
    callback: EpochCallback | None = None,
    action_mask: ActionMask | None = None,
) -> OfflineResult:
    """Train a dueling double DQN on ``data`` for ``config.epochs`` epochs.

    :param data: the fixed data set.
    :param config: training parameters (``OfflineConfig.from_spec(task.learning)``).
    :param n_actions: number of discrete actions (or give ``action_space``); not inferred
        from the data, which may lack the highest actions.
    :param observation_space: defaults to an unbounded float32 Box of the data's width.
    :param checkpoint_dir: write a checkpoint after every epoch (module docstring).
    :param resume: continue from ``checkpoint_dir``'s last checkpoint if there is one (else
        start fresh). Without it an existing checkpoint there is overwritten.
    :param log_dir: SB3 logger folder: ``progress.csv`` (``progress_from_epochN.csv`` when
        resumed at epoch N), TensorBoard events if ``tensorboard`` is installed (or ``True``).
    :param callback: called with ``EpochStats`` after every epoch; ``False`` stops training.
    :param action_mask: restrict the double-Q argmax to the actions s''s mode allows
        (``env.action_mask``); part of what a resumed run must match.
    """
    if action_space is None:
        if n_actions is None:
            raise TypeError("give n_actions or action_space")
        action_space = spaces.Discrete(n_actions)
    if observation_space is None:
        observation_space = SpacesOnlyEnv.from_dims(data.obs_dim, 1).observation_space
    if observation_space.shape != (data.obs_dim,):
        raise ValueError(f"observation space {observation_space.shape} ≠ data ({data.obs_dim},)")
    if int(data.actions.max()) >= int(action_space.n):
        raise ValueError(f"data has action {int(data.actions.max())} ≥ n_actions {action_space.n}")
    ckpt = Path(checkpoint_dir) if checkpoint_dir is not None else None
    if resume and ckpt is None:
        raise ValueError("resume=True needs a checkpoint_dir")
    data_info = {
        "fingerprint": data.fingerprint(),
        "transitions": len(data),
        "obs_dim": data.obs_dim,
        "n_actions": int(action_space.n),
    }
    if action_mask is not None:
        if action_mask.n_actions != int(action_space.n) or action_mask.n_modes > data.obs_dim:
            raise ValueError(f"action mask {action_mask.allowed.shape} does not fit "
                             f"{action_space.n} actions and observations of {data.obs_dim}")
        # only when set: checkpoints of unmasked runs resume as before
        data_info["action_mask"] = action_mask.to_json()

    previous_threads = torch.get_num_threads()
    if config.num_threads is not None:
        torch.set_num_threads(config.num_threads)
    try:
        with deterministic_torch(config.deterministic):
            return _train(data, config, observation_space, action_space, ckpt, resume,
                          data_info, log_dir, tensorboard, callback, action_mask)
    finally:
        torch.set_num_threads(previous_threads)


def _train(
    data: Transitions,
    config: OfflineConfig,
    observation_space: spaces.Box,
    action_space: spaces.Discrete,
    ckpt: Path | None,
    resume: bool,
    data_info: dict[str, Any],
    log_dir: str | Path | None,
    tensorboard: bool | None,
    callback: EpochCallback | None,
    action_mask: ActionMask | None,
) -> OfflineResult:
    model = make_model(config, observation_space, action_space)
    model.set_action_mask(None if action_mask is None else action_mask.allowed)
    rng = np.random.Generator(np.random.PCG64(config.seed))
    start = 0
    history: list[EpochStats] = []
    state = read_state(ckpt) if resume and ckpt is not None else None
    if state is not None and ckpt is not None:
        try:
            _check_resumable(state, config, data_info, ckpt)
            saved = _read_checkpoint(ckpt, state)
            model.policy.load_state_dict(saved.policy.state_dict())
            model.policy.optimizer.load_state_dict(saved.policy.optimizer.state_dict())
            model._n_updates = int(state["n_updates"])
            rng = restore_generator(state["rng"]["numpy"])
            restore_torch_rng(state["rng"]["torch"])
            start = int(state["epoch"])
            history = [EpochStats(**h) for h in state["history"]]
        except (KeyError, TypeError, AttributeError, RuntimeError) as exc:
            raise ValueError(f"{ckpt / STATE_FILE}: malformed checkpoint ({type(exc).__name__}"
                             f": {exc}); remove {ckpt} to train from scratch") from None

    # SB3's train() path and _update_learning_rate() need a logger
    model.set_logger(make_logger(log_dir, tensorboard=tensorboard,
                                 suffix=f"_from_epoch{start}" if start else ""))
    tensors = data.to_torch(model.device)
    result = OfflineResult(model=model, history=history, start_epoch=start)

    for epoch in range(start, config.epochs):
        t0 = time.perf_counter()
        model._current_progress_remaining = 1.0 - epoch / config.epochs
        model.policy.set_training_mode(True)
        model._update_learning_rate(model.policy.optimizer)
        loss_sum = q_sum = 0.0
        steps = 0
        for batch in tensors.minibatches(config.batch_size, rng):
            step = model.train_on_batch(batch)
            size = int(batch.observations.shape[0])
            loss_sum += step.loss * size
            q_sum += step.mean_q * size
            steps += 1
        model._n_updates += steps
        update_target(model)
        stats = EpochStats(
            epoch=epoch + 1,
            epochs=config.epochs,
            loss=loss_sum / len(tensors),
            mean_q=q_sum / len(tensors),
            n_updates=int(model._n_updates),
            seconds=time.perf_counter() - t0,
            transitions=len(tensors),
        )
        history.append(stats)
        logger = model.logger
        logger.record("train/epoch", stats.epoch)
        logger.record("train/n_updates", stats.n_updates, exclude="tensorboard")
        logger.record("train/loss", stats.loss)
        logger.record("train/mean_q", stats.mean_q)
        logger.record("time/epoch_seconds", stats.seconds)
        logger.dump(step=stats.epoch)
        if ckpt is not None:
            _save_checkpoint(ckpt, model, stats.epoch, rng, config, data_info, history)
        if callback is not None and callback(stats) is False:
            result.stopped_early = stats.epoch < config.epochs
            break
    model.policy.set_training_mode(False)
    return result
