"""Shared field types of the task DSL: names, vectors, ranges and poses.

Units everywhere are SI and radians: metres, seconds, radians, m/s, rad/s, m/s², rad/s².
Orientations are roll-pitch-yaw (fixed axes X, then Y, then Z, i.e. R = Rz(yaw) Ry(pitch)
Rx(roll), as in URDF) or a unit quaternion ``[x, y, z, w]``.
"""

from __future__ import annotations

import math
from typing import Annotated

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

NAME_PATTERN = r"^[A-Za-z][A-Za-z0-9_\-]{0,63}$"

Name = Annotated[
    str,
    Field(
        pattern=NAME_PATTERN,
        description="A name: a letter, then letters, digits, '_' or '-' (at most 64 chars). "
        "Names are referenced as 'robot/gripper', 'object/handle' or plain.",
    ),
]

Ref = Annotated[
    str,
    Field(
        pattern=r"^[A-Za-z][A-Za-z0-9_\-]*(/[A-Za-z0-9_\-.]+)?$",
        description="A reference: 'world', a frame, object or obstacle name, 'robot/link', "
        "'robot/gripper' or 'object/handle'.",
    ),
]


def _finite(v: list[float]) -> list[float]:
    if not all(math.isfinite(x) for x in v):
        raise ValueError("values must be finite numbers")
    return v


def _nonzero(v: list[float]) -> list[float]:
    if math.sqrt(sum(x * x for x in v)) < 1e-9:
        raise ValueError("axis must not be the zero vector")
    return v


def _ordered(v: list[float]) -> list[float]:
    if not all(math.isfinite(x) for x in v):
        raise ValueError("bounds must be finite numbers")
    if v[0] > v[1]:
        raise ValueError(f"lower bound {v[0]} is above upper bound {v[1]}; write [{v[1]}, {v[0]}]")
    return v


Vec3 = Annotated[list[float], Field(min_length=3, max_length=3), AfterValidator(_finite)]
Axis = Annotated[
    list[float],
    Field(min_length=3, max_length=3, description="A direction; normalised when compiled."),
    AfterValidator(_finite),
    AfterValidator(_nonzero),
]
Quat = Annotated[
    list[float],
    Field(min_length=4, max_length=4, description="Unit quaternion [x, y, z, w]."),
    AfterValidator(_finite),
]
Range = Annotated[
    list[float],
    Field(min_length=2, max_length=2, description="[lower, upper], lower ≤ upper."),
    AfterValidator(_ordered),
]
PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Float = Annotated[float, Field(allow_inf_nan=False)]


class Strict(BaseModel):
    """Base of every DSL model: unknown keys are errors, never silently ignored."""

    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True, strict=True)


class PoseFields(Strict):
    """A rigid transform written inline: ``xyz`` (m) and at most one of ``rpy`` (rad) or
    ``quat`` ([x, y, z, w], unit norm). Missing parts are the identity."""

    xyz: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0], description="Translation (m).")
    rpy: Vec3 | None = Field(default=None, description="Roll, pitch, yaw (rad).")
    quat: Quat | None = Field(default=None, description="Unit quaternion [x, y, z, w].")

    @model_validator(mode="after")
    def _one_rotation(self) -> PoseFields:
        if self.rpy is not None and self.quat is not None:
            raise ValueError("give the orientation as either 'rpy' or 'quat', not both")
        if self.quat is not None:
            norm = math.sqrt(sum(x * x for x in self.quat))
            if abs(norm - 1.0) > 1e-3:
                raise ValueError(
                    f"quaternion [x, y, z, w] must have unit norm (has {norm:.4g}); "
                    "did you mean 'rpy'?"
                )
        return self

    def rotation_rpy(self) -> tuple[float, float, float]:
        """The orientation as roll, pitch, yaw (rad)."""
        if self.quat is None:
            r = self.rpy or [0.0, 0.0, 0.0]
            return (r[0], r[1], r[2])
        x, y, z, w = (c / math.sqrt(sum(c * c for c in self.quat)) for c in self.quat)
        roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
        yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        return (roll, pitch, yaw)
