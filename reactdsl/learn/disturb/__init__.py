"""Reactivity protocols: episodes disturbed by a dropped part, an appearing obstacle or pushes.

``DisturbSpec`` says which disturbance and its settings (picklable: it travels to the
evaluation workers); ``probes_for`` makes the probes of one trial (``learn.step_tap``): the
disturbance, then the measurement (``measure.Measure``), seeded by (seed, trial, kind) so the
same trial gets the same disturbance on any worker count. ``protocol.run_protocol`` runs the
undisturbed evaluation and each disturbance from the same starts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..step_tap import Probe
from .drop import Drop
from .measure import Measure
from .obstacle import PLACEMENTS, AppearingObstacle
from .push import Push

KINDS = ("drop", "obstacle", "push")
_SALT = {"none": 0, "drop": 1, "obstacle": 2, "push": 3}


@dataclass(frozen=True)
class DisturbSpec:
    kind: str = "none"
    """'none', 'drop', 'obstacle' or 'push'."""
    drop_after_s: float = 2.0
    """drop: seconds from the first grasp to the drop."""
    obstacle_radius: float = 0.05
    """obstacle: sphere radius (m)."""
    pushes: int = 3
    """push: impulses per episode."""
    obstacle_placement: str = "clear_path"
    """obstacle: 'clear_path' (no sphere on a forced path to the goal, see ``forced_path``)
    or 'ahead' (the earlier rule: anywhere ahead of the gripper that touches nothing)."""

    def __post_init__(self) -> None:
        if self.kind not in ("none", *KINDS):
            raise ValueError(f"unknown disturbance {self.kind!r}; choose from {', '.join(KINDS)}")
        if self.drop_after_s < 0 or self.obstacle_radius <= 0 or self.pushes < 1:
            raise ValueError("disturbance settings: drop time ≥ 0 s, obstacle radius > 0 m, "
                             "at least one push")
        if self.obstacle_placement not in PLACEMENTS:
            raise ValueError(f"obstacle placement {self.obstacle_placement!r}: choose from "
                             f"{', '.join(PLACEMENTS)}")


def probes_for(spec: DisturbSpec, seed: int, trial: int, reference_s: float,
               series: bool = False) -> list[Probe]:
    """The probes of trial ``trial``; ``reference_s``: its undisturbed duration (s)."""
    rng = np.random.default_rng([seed, trial, 0xD157, _SALT[spec.kind]])
    ref = max(float(reference_s), 1.0)
    out: list[Probe] = []
    if spec.kind == "drop":
        out.append(Drop(rng, spec.drop_after_s))
    elif spec.kind == "obstacle":
        out.append(AppearingObstacle(rng, ref, spec.obstacle_radius,
                                     spec.obstacle_placement))
    elif spec.kind == "push":
        out.append(Push(rng, ref, spec.pushes))
    out.append(Measure(series=series))
    return out


__all__ = ["KINDS", "DisturbSpec", "Measure", "probes_for"]
