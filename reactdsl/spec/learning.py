"""High-level policy and training parameters (paper Sections IV-B, V-A; paper defaults)."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from .common import PositiveFloat, Strict


class Rollout(Strict):
    """At run time, roll out the ``actions`` best actions for ``steps`` decisions each."""

    enabled: bool = True
    actions: int = Field(default=4, ge=1)
    steps: int = Field(default=4, ge=1)
    avoid_repeats: bool = Field(
        default=False, description="Leave out the actions already taken in the episode from "
        "a matching earlier state (breaks cycles of controllers taking turns).")
    standstill: float = Field(
        default=1e-3, ge=0.0, le=1.0, description="A roll-out whose end state is its start "
        "again (same mode, every observed entry but t within this, in the observation's "
        "normalised units; no moving frame) is valued by the best roll-out that moves, not "
        "by Q there (0: off).")
    detours: list[Annotated[int, Field(ge=1)]] = Field(
        default_factory=lambda: [1, 3], max_length=4, description="Where the switch Q ranks first "
        "does not leave the mode in its roll-out, also roll out each random target for R "
        "decisions, then that switch, for each R listed (empty: no detours).")


class Network(Strict):
    """Dense(width), then ``blocks`` residual blocks of two Dense(width) with ELU."""

    width: int = Field(default=64, ge=1)
    blocks: int = Field(default=6, ge=0)


class LearningSpec(Strict):
    decision_hz: PositiveFloat = Field(default=1.0, description="Policy decisions per second.")
    horizon_s: PositiveFloat = Field(default=60.0, description="Episode time limit (s).")
    episodes: int = Field(default=10000, ge=1, description="Offline data episodes.")
    max_steps: int = Field(default=1000, ge=1, description="Decisions per data episode.")
    repeat: list[int] = Field(default_factory=lambda: [0, 10], min_length=2, max_length=2,
                              description="Extra repetitions of a random action: [min, max].")
    gamma: float = Field(default=0.95, gt=0, le=1)
    batch_size: int = Field(default=320, ge=1)
    learning_rate: PositiveFloat = 1e-4
    epochs: int = Field(default=100, ge=1)
    network: Network = Field(default_factory=Network)
    rollout: Rollout = Field(default_factory=Rollout)
    action_mask: Literal["none", "reachable"] = Field(
        default="none",
        description="'none': every controller in every mode (the paper); 'reachable': in "
                    "mode σ only k_σ, switches to σ's neighbours and the random targets "
                    "(env/action_mask.py).")
    observe_time: Literal["auto", "always", "never"] = Field(
        default="always",
        description="Whether the observation has the time entry 2 t / T − 1: 'always': the "
                    "paper's observation (the default); 'auto': only when a frame moves "
                    "(elsewhere nothing depends on t); 'never': nowhere. Leaving t out did "
                    "not help where measured (pr2, docs/results.md).")
    seed: int = Field(default=0, ge=0)

    @model_validator(mode="after")
    def _repeat(self) -> LearningSpec:
        lo, hi = self.repeat
        if lo < 0 or lo > hi:
            raise ValueError(f"'repeat' must be [min, max] with 0 ≤ min ≤ max (got {self.repeat})")
        return self
