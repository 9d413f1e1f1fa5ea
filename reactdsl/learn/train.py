"""``reactdsl train``: offline data, then the dueling double DQN, then the policy file.

Pipeline (paper §V-A), all in ``out_dir``:

1. compile the task (cached) and draw the action set from ``seed`` (``env.ActionSet``);
2. generate the offline data set into ``out_dir/data`` (``learn.data.generate``: parallel
   workers, shards, resumable);
3. train over it for the configured epochs, checkpointing into ``out_dir/checkpoints`` after
   every epoch (resumable, bitwise reproducible), SB3 logs (and TensorBoard events when
   tensorboard is installed) into ``out_dir/logs``;
4. write ``out_dir/policy.zip`` (``learn.policy.Policy``) and ``out_dir/train.json``.

Running the same command again resumes wherever it stopped (finished shards and epochs are kept).

Presets (``presets.py``): ``--preset paper`` is §V-A as written, ``--preset quick`` (alias
``--quick``, ``QUICK``) a small one for the default lever task that finishes within minutes on
two cores; without a preset the task's ``learning:`` section applies (its defaults are the
paper's). Values the task file sets explicitly override a preset's (``Preset.for_task``).
What makes it work on ~10^4 transitions instead of the paper's millions, measured on the lever:

- fewer random targets (8, not 20): with 23 actions the chains "target, grasp, open" are too
  rare in uniformly random data (0 of 20 greedy episodes succeeded on 3·10^3 transitions);
- more gradient steps per target update (batch 64 and learning rate 1e-3 instead of 320 and
  1e-4, 300 epochs): with the paper's values one epoch of 10^4 transitions is ~30 Adam steps,
  and the regression onto each epoch's targets never converges;
- short data episodes (≤ 15 decisions, actions repeated 0–3 extra times).

With these, 5.8·10^3 transitions gave 18 of 20 greedy successes from random starts.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Literal

from ..compiler import CompiledTask, compile_task
from ..env.actions import ActionSet
from ..env.observation import ObservationMap, observes_time
from ..files import atomic_write_text
from .common.progress import progress_bar
from .common.task_hash import task_hash
from .data import GenerationConfig, generate, load_dataset
from .dqn.offline import OfflineConfig, train_offline
from .policy.bundle import Policy
from .presets import PAPER, PRESETS, QUICK, Preset, get_preset

__all__ = ["PAPER", "PRESETS", "QUICK", "Preset", "TrainResult", "get_preset", "train"]


@dataclass
class TrainResult:
    policy: Path
    out_dir: Path
    transitions: int
    episodes: int
    data_s: float
    train_s: float
    epochs: int
    final_loss: float
    preset: dict[str, Any] | None = None
    """The preset's values as applied (after the task's and the command line's)."""
    observe_time: bool = True
    """Whether the observation has the time entry (``env.observation``)."""

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["policy"], d["out_dir"] = str(self.policy), str(self.out_dir)
        return d


def default_out_dir(compiled: CompiledTask, seed: int, quick: bool | str) -> Path:
    """``build/<task>/policy-seed<N>[-<preset>]`` (``quick``: True for the quick preset, or
    a preset name)."""
    name = "quick" if quick is True else (quick or "")
    return compiled.folder / f"policy-seed{seed}{'-' + name if name else ''}"


def train(task: str | Path, *, out_dir: str | Path | None = None, quick: bool = False,
          seed: int | None = None, workers: int | None = None,
          executor: Literal["local", "ray"] = "local", address: str | None = None,
          preset: Preset | None = None, build_dir: str | Path | None = None,
          progress: bool = True, tensorboard: bool | None = None,
          overrides: dict[str, Any] | None = None, say=print) -> TrainResult:
    """``preset`` (or ``QUICK`` with ``quick``) yields to what the task file sets
    explicitly; ``overrides`` (Preset fields, e.g. ``{"episodes": 4}``) win over both."""
    compiled = compile_task(task, build_dir)
    learning = compiled.task.learning
    seed = learning.seed if seed is None else seed
    chosen = (preset or (QUICK if quick else Preset())).for_task(compiled.task)
    chosen = replace(chosen, **(overrides or {}))
    actions = ActionSet.from_task(compiled, seed, chosen.random_targets, chosen.action_mask)
    # a masked run is another data set and policy: it gets its own default folder
    name = "-".join(filter(None, (chosen.name, "masked" if actions.mask else "")))
    out = Path(out_dir) if out_dir is not None else default_out_dir(compiled, seed, name)
    gen = GenerationConfig.from_spec(learning, seed=seed, **chosen.data_overrides())
    observe = observes_time(compiled, chosen.observe_time)
    mask = ", reachable-action mask" if actions.mask else ""
    say(f"data: {gen.episodes} episodes of at most {gen.max_steps} decisions, "
        f"{len(actions)} actions ({actions.n_modes} modes + {len(actions.configs)} random "
        f"targets{mask}), t {'' if observe else 'not '}observed -> {out / 'data'}")
    t0 = time.perf_counter()
    generate(task, out / "data", gen, actions, workers=workers, executor=executor,
             address=address, build_dir=build_dir, progress=progress, observe_time=observe)
    data, meta = load_dataset(out / "data")
    # a resumed run reports the whole run: every generation run's wall time (data/meta.json)
    data_s = float(meta.get("wall_s") or time.perf_counter() - t0)
    cfg = OfflineConfig.from_spec(learning, seed=seed, **chosen.training_overrides())
    obs_map = ObservationMap(compiled, learning.horizon_s, observe)
    say(f"training: {len(data)} transitions, {cfg.epochs} epochs of batch {cfg.batch_size} "
        f"-> {out / 'checkpoints'}")
    t1 = time.perf_counter()
    with _epoch_bar(progress, cfg.epochs) as callback:
        result = train_offline(data, cfg, observation_space=obs_map.space,
                               n_actions=len(actions), action_mask=actions.mask,
                               checkpoint_dir=out / "checkpoints",
                               resume=True, log_dir=out / "logs", tensorboard=tensorboard,
                               callback=callback)
    # every epoch's time, those of earlier (interrupted) runs included (checkpoint history)
    train_s = sum(h.seconds for h in result.history) or time.perf_counter() - t1
    final_loss = result.history[-1].loss if result.history else float("nan")
    policy = Policy(result.model, actions, compiled.task.name, task_hash(compiled),
                    obs_map.to_json(),
                    {"seed": seed, "episodes": gen.episodes, "transitions": len(data),
                     "epochs": cfg.epochs, "data_s": data_s, "train_s": train_s,
                     "final_loss": final_loss, "config": asdict(replace(cfg)),
                     "action_mask": "reachable" if actions.mask else "none"})
    path = policy.save(out / "policy.zip")
    res = TrainResult(path, out, len(data), gen.episodes, data_s, train_s, cfg.epochs,
                      final_loss, chosen.to_json(), observe)
    atomic_write_text(out / "train.json", json.dumps(res.to_json(), indent=1) + "\n")
    return res


class _epoch_bar:
    """The epochs' progress bar with the loss; yields the training callback."""

    def __init__(self, enabled: bool, total: int):
        self.bar, self.task = progress_bar("epochs", total, enabled=enabled)

    def __enter__(self):
        self.bar.start()

        def callback(stats) -> bool:
            self.bar.update(self.task, completed=stats.epoch, note=f"loss {stats.loss:.4f}")
            return True
        return callback

    def __exit__(self, *exc):
        self.bar.stop()
        return False
