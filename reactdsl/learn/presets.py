"""Training presets: named sets of data and training settings for ``reactdsl train --preset``.

A preset fills in what the task file leaves open. Precedence, highest first:

1. command-line overrides (``--episodes``, ``--epochs``);
2. what the task file sets explicitly: every field written in its ``learning:`` block, and
   ``controller.random_targets`` (so a task can adapt a preset, e.g. longer data episodes);
3. the preset;
4. the defaults of ``LearningSpec`` (which are the paper's values).

``paper`` is §V-A as written: N_r = 20 random targets, 10^4 data episodes of at most 1000
decisions, actions repeated 0–10 extra times, γ = 0.95, Adam at 10^-4, batch 320, 100 epochs,
t in the observation on every task (dueling + double Q and the target update after every
epoch are not settings: the network and the trainer always do that; the 1 Hz decision rate is
the task's ``learning.decision_hz``, 1 Hz by default). ``quick`` finishes in minutes on two
cores on the lever (``learn.train`` says why each value differs from the paper's, measured).
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..spec.task import TaskSpec


@dataclass(frozen=True)
class Preset:
    """Overrides of the task's ``learning:`` values (None: keep the task's)."""

    episodes: int | None = None
    max_steps: int | None = None
    repeat: tuple[int, int] | None = None
    epochs: int | None = None
    random_targets: int | None = None
    batch_size: int | None = None
    learning_rate: float | None = None
    gamma: float | None = None
    action_mask: str | None = None
    """``none`` or ``reachable`` (``env.action_mask``)."""
    observe_time: str | None = None
    """``auto``, ``always`` or ``never`` (``env.observation``)."""
    name: str = ""
    """Names the run folder (``policy-seed<N>-<name>``); empty: no suffix."""

    def training_overrides(self) -> dict[str, Any]:
        pairs = (("epochs", self.epochs), ("batch_size", self.batch_size),
                 ("learning_rate", self.learning_rate), ("gamma", self.gamma))
        return {k: v for k, v in pairs if v is not None}

    def data_overrides(self) -> dict[str, Any]:
        pairs = (("episodes", self.episodes), ("max_steps", self.max_steps),
                 ("repeat", self.repeat))
        return {k: v for k, v in pairs if v is not None}

    def to_json(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def for_task(self, task: TaskSpec) -> Preset:
        """This preset without the values the task file sets explicitly (precedence 2)."""
        learning = task.learning
        drop = {f.name: None for f in fields(self)
                if f.name in learning.model_fields_set and f.name != "name"}
        if "random_targets" in task.controller.model_fields_set:
            drop["random_targets"] = None
        return replace(self, **drop)


PAPER = Preset(episodes=10_000, max_steps=1000, repeat=(0, 10), epochs=100, random_targets=20,
               batch_size=320, learning_rate=1e-4, gamma=0.95, observe_time="always",
               name="paper")
QUICK = Preset(episodes=800, max_steps=15, repeat=(0, 3), epochs=300, random_targets=8,
               batch_size=64, learning_rate=1e-3, name="quick")
BENCH = Preset(episodes=1000, max_steps=30, repeat=(0, 5), epochs=150, random_targets=8,
               batch_size=64, learning_rate=1e-3, name="bench")
"""``quick`` with data episodes made for chains of 4–6 switches (dual, pr2), measured on
dual (docs/results.md, issue 11): a mode switch from a valid random state of its source mode
takes 3–5 decisions (or stalls), so runs of 1–4 decisions (repeat 0–3) rarely complete one;
``quick``'s 800 × 15-decision episodes held only 12 terminal transitions in 11 904 and 19 / 13 /
12 forward switches on the first / second / last edge. Runs of 1–6 decisions in episodes of
30; 150 epochs keep the number of Adam steps near ``quick``'s on twice the data."""

PRESETS: dict[str, Preset] = {"paper": PAPER, "quick": QUICK, "bench": BENCH}


def get_preset(name: str) -> Preset:
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; expected one of "
                         f"{', '.join(sorted(PRESETS))}") from None
