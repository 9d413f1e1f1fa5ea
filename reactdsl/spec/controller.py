"""Low-level controller parameters (paper Section IV-A; defaults are the paper's values).

Desired constraint dynamics are critically damped with time constant τ:
``f̈ + Kd ḟ + Kp f ≤ 0`` with ``Kp = 1/τ²`` and ``Kd = 2/τ``. The QP minimises
``w_a ‖q̈‖² + w_s ‖ε‖² + w_0 ‖q̈ + q̇/τ‖²`` over accelerations q̈ (rad/s², m/s²) and target
slacks ε; the last term damps velocities to zero with time constant τ.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import PositiveFloat, Strict


class Weights(Strict):
    acceleration: PositiveFloat = Field(default=1e-3, description="Weight on ‖q̈‖².")
    slack: PositiveFloat = Field(default=1.0, description="Weight on target slacks ‖ε‖².")


class Tolerance(Strict):
    """When the target mode counts as reached: ``|f| ≤ position`` and ``|ḟ| ≤ velocity``."""

    position: PositiveFloat = 1e-3
    velocity: PositiveFloat = 1e-2


class ControllerSpec(Strict):
    rate_hz: PositiveFloat = Field(default=200.0, description="Control and integration rate (Hz).")
    time_constant_s: PositiveFloat = Field(default=0.2, description="τ (s).")
    weights: Weights = Field(default_factory=Weights)
    zero_velocity_weight: PositiveFloat = Field(default=1e-3, description="w_0, on ‖q̈ + q̇/τ‖².")
    random_targets: int = Field(default=20, ge=0, le=1000, description="N_r random q' targets.")
    tolerance: Tolerance = Field(default_factory=Tolerance)
    solver: Literal["auto", "piqp", "daqp"] = Field(
        default="auto", description="QP backend; 'auto' picks the fastest that agrees with PIQP."
    )
