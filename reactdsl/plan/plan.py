"""A plan of the constraint planner: a controller sequence with switching conditions, and its
closed-loop execution.

Step i runs one controller: ``mode`` (k_σ' to mode ``target``) or ``config`` (k_q' to the
configuration ``q``). Its switching condition is ``until``:

- ``"switch"``: until the tracked mode becomes the step's target mode, at most ``timeout_s``
  (planned duration + ``SWITCH_SLACK_S``; a disturbed start may need longer than planned);
- ``"duration"``: for ``duration_s`` seconds (a random-target step, or a mode-switch step
  whose planned run ended before the switch happened).

Executed from a (disturbed) state, the steps run in order at the controller rate; the
execution succeeds as soon as the goal set holds, and fails when the steps run out or the
horizon passes. A plan is data (JSON), never code.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..control.targets import ConfigTarget, ModeTarget, Target
from ..env.goal import GoalSet
from ..sim.simulator import Simulator

SWITCH_SLACK_S = 5.0
"""Extra time (s) a mode-switch step may take beyond its planned duration before the plan
moves on."""


@dataclass
class Step:
    kind: Literal["mode", "config"]
    duration_s: float
    """Planned duration (s)."""
    until: Literal["switch", "duration"]
    target: int = -1
    """Target mode index (``kind == "mode"``)."""
    label: str = ""
    """Target mode label (``kind == "mode"``), for people."""
    q: list[float] = field(default_factory=list)
    """Target configuration (``kind == "config"``; rad or m)."""

    def controller(self) -> Target:
        return ModeTarget(self.target) if self.kind == "mode" else ConfigTarget(
            np.asarray(self.q, dtype=float))

    @property
    def timeout_s(self) -> float:
        return self.duration_s + SWITCH_SLACK_S if self.until == "switch" else self.duration_s

    def describe(self) -> str:
        if self.kind == "mode":
            cond = "until the mode switches" if self.until == "switch" else \
                f"for {self.duration_s:.2f} s"
            return f"k_σ' → {self.label}, {cond} (planned {self.duration_s:.2f} s)"
        return f"k_q' → random target, for {self.duration_s:.2f} s"

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {"kind": self.kind, "duration_s": self.duration_s,
                             "until": self.until}
        if self.kind == "mode":
            d.update(target=self.target, label=self.label)
        else:
            d["q"] = list(self.q)
        return d

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Step:
        kind, until = d["kind"], d["until"]
        if kind not in ("mode", "config") or until not in ("switch", "duration"):
            raise ValueError(f"bad plan step {d!r}")
        return cls(kind, float(d["duration_s"]), until, int(d.get("target", -1)),
                   str(d.get("label", "")), [float(x) for x in d.get("q", [])])


@dataclass
class Plan:
    steps: list[Step]
    start_mode: int
    planned_time_s: float
    """Simulated time of the plan from its start state (s)."""

    def to_json(self) -> dict[str, Any]:
        return {"start_mode": self.start_mode, "planned_time_s": self.planned_time_s,
                "steps": [s.to_json() for s in self.steps]}

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> Plan:
        return cls([Step.from_json(s) for s in d["steps"]], int(d["start_mode"]),
                   float(d["planned_time_s"]))


@dataclass
class Execution:
    success: bool
    time_s: float
    """Simulated time at the end (s): the execution time when successful."""
    steps_run: int
    modes: list[str]
    braked: int


def execute(plan: Plan, sim: Simulator, goal: GoalSet, horizon_s: float) -> Execution:
    """Run ``plan`` closed-loop from ``sim``'s state (each step until its condition holds)."""
    labels = [m.label for m in sim.compiled.graph.modes]
    modes = [labels[sim.state.mode]]
    t0 = sim.state.t
    done = goal.reached(sim.state)
    ran = 0
    for step in plan.steps:
        if done or sim.state.t - t0 >= horizon_s:
            break
        ran += 1
        target = step.controller()
        n = max(1, round(step.timeout_s / sim.dt))
        for _ in range(n):
            if step.until == "switch" and sim.state.mode == step.target:
                break
            sim.step(target)
            if labels[sim.state.mode] != modes[-1]:
                modes.append(labels[sim.state.mode])
            done = goal.reached(sim.state)
            if done or sim.state.t - t0 >= horizon_s:
                break
    return Execution(bool(done), float(sim.state.t - t0), ran, modes, sim.events.braked)
