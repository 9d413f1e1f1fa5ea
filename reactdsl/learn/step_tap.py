"""Probes that run after every control step of an episode: disturbances and measurements.

``TaskEnv`` appends (t, q, q̇, mode) to ``env.recorder`` after every control step; a
``StepTap`` is that list, and its ``append`` also calls each probe's ``after_step(env)``, which
may read the simulator or change it (drop a part, add an obstacle, push a joint) through its
public API. The tap keeps the rows only when the episode is recorded.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from ..env.task_env import TaskEnv


class Probe(Protocol):
    name: str

    def start(self, env: TaskEnv) -> None:
        """After the reset, before the first step."""

    def after_step(self, env: TaskEnv) -> None:
        """After each control step."""

    def report(self) -> dict[str, Any]:
        """What it measured or did (JSON-serialisable)."""


class StepTap(list):
    def __init__(self, env: TaskEnv, probes: Sequence[Probe], keep: bool):
        super().__init__()
        self.env = env
        self.probes = list(probes)
        self.keep = keep

    def append(self, row) -> None:  # called by TaskEnv.step after every control step
        if self.keep:
            super().append(row)
        for p in self.probes:
            p.after_step(self.env)
