"""Extra constraints, active in the modes that ``when`` selects.

Frames are references (see ``common.Ref``). Every kind yields rows ``f(q, t) ≤ 0``:

- ``position``: ``lower ≤ p ≤ upper`` for the origin p of ``frame`` in ``relative_to``
  (m); a ``null`` bound is free; lower = upper is an equality.
- ``orientation``: the angle between ``frame``'s rotation and the target rotation (``rpy`` or
  ``quat`` in ``relative_to``) is ≤ ``max_angle`` (rad); 0 is an equality.
- ``relative_pose``: ``frame`` is at the inline pose in ``relative_to`` (six equalities).
- ``distance``: ``min ≤ ‖p_a − p_b‖ ≤ max`` between two frame origins (m).
- ``pointing``: the angle between ``frame``'s ``axis`` and the ray to ``target`` is
  ≤ ``max_angle`` (rad) — a camera looking at an object.
- ``joint_range``: ``min ≤ q_j ≤ max`` for one joint 'robot/joint' or object 'object'.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, model_validator

from .common import Axis, Float, Name, NonNegFloat, PoseFields, Quat, Ref, Strict, Vec3
from .rules import Condition

OptVec3 = Annotated[list[Float | None], Field(min_length=3, max_length=3)]


class PositionConstraint(Strict):
    frame: Ref
    relative_to: Ref = "world"
    lower: OptVec3 | None = None
    upper: OptVec3 | None = None

    @model_validator(mode="after")
    def _bounds(self) -> PositionConstraint:
        if self.lower is None and self.upper is None:
            raise ValueError("give 'lower', 'upper' or both")
        if self.lower and self.upper:
            for i, (lo, hi) in enumerate(zip(self.lower, self.upper, strict=True)):
                if lo is not None and hi is not None and lo > hi:
                    raise ValueError(f"lower[{i}] = {lo} is above upper[{i}] = {hi}")
        return self


class OrientationConstraint(Strict):
    frame: Ref
    relative_to: Ref = "world"
    rpy: Vec3 | None = None
    quat: Quat | None = None
    max_angle: NonNegFloat = 0.0

    @model_validator(mode="after")
    def _one(self) -> OrientationConstraint:
        if (self.rpy is None) == (self.quat is None):
            raise ValueError("give the target orientation as exactly one of 'rpy' or 'quat'")
        return self


class RelativePoseConstraint(PoseFields):
    frame: Ref
    relative_to: Ref


class DistanceConstraint(Strict):
    a: Ref
    b: Ref
    min: NonNegFloat | None = None
    max: NonNegFloat | None = None

    @model_validator(mode="after")
    def _bounds(self) -> DistanceConstraint:
        if self.min is None and self.max is None:
            raise ValueError("give 'min', 'max' or both (m)")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"min {self.min} is above max {self.max}")
        return self


class PointingConstraint(Strict):
    frame: Ref
    axis: Literal["x", "y", "z", "-x", "-y", "-z"] | Axis = "z"
    target: Ref
    max_angle: NonNegFloat = 0.1


class JointRangeConstraint(Strict):
    joint: Ref = Field(description="'robot/joint' or an object name (its single joint).")
    min: Float | None = None
    max: Float | None = None

    @model_validator(mode="after")
    def _bounds(self) -> JointRangeConstraint:
        if self.min is None and self.max is None:
            raise ValueError("give 'min', 'max' or both")
        if self.min is not None and self.max is not None and self.min > self.max:
            raise ValueError(f"min {self.min} is above max {self.max}")
        return self


KINDS = ("position", "orientation", "relative_pose", "distance", "pointing", "joint_range")


class When(Strict):
    """Selects modes; all given conditions must hold. Without ``when`` a constraint is active
    in every mode.

    - ``holding``: these objects are grasped (by any gripper);
    - ``not_holding``: these objects are not grasped;
    - ``mode``: a state condition (``rules.Condition``): object -> a placement, a grasp label,
      ``held``, ``a+b`` (exactly that grasp set), or a list of these (any of them).

    A list of selectors selects the modes that any one of them selects."""

    holding: list[Name] = Field(default_factory=list)
    not_holding: list[Name] = Field(default_factory=list)
    mode: Condition = Field(default_factory=dict)


class ConstraintBody(Strict):
    """Exactly one constraint kind."""

    position: PositionConstraint | None = None
    orientation: OrientationConstraint | None = None
    relative_pose: RelativePoseConstraint | None = None
    distance: DistanceConstraint | None = None
    pointing: PointingConstraint | None = None
    joint_range: JointRangeConstraint | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> ConstraintBody:
        given = [k for k in KINDS if getattr(self, k) is not None]
        if len(given) != 1:
            what = "none" if not given else ", ".join(given)
            raise ValueError(f"needs exactly one of {', '.join(KINDS)} (got {what})")
        return self

    @property
    def kind(self) -> str:
        return next(k for k in KINDS if getattr(self, k) is not None)

    @property
    def body(self) -> Strict:
        return getattr(self, self.kind)


class ConstraintSpec(ConstraintBody):
    """A named extra constraint with its mode selector."""

    name: Name
    when: When | list[When] | None = Field(default=None, description=(
        "Selects the modes the constraint is active in; a list selects the modes any entry "
        "selects; null: every mode."))
