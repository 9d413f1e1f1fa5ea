"""Robots: a URDF, where its base stands, which joints move, their limits and grippers."""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from .common import Float, Name, PoseFields, PositiveFloat, Range, Strict


class UrdfSource(Strict):
    """Where the URDF is. With ``package`` the path is inside that package's share folder
    (``example-robot-data`` ships PR2, Panda, UR5, ...); without, it is relative to the
    task file."""

    package: str | None = Field(default=None, description="e.g. 'example-robot-data'.")
    path: str = Field(min_length=1, description="Path of the .urdf file.")


class JointLimits(Strict):
    """Limits of one joint. Position (rad or m), velocity (rad/s or m/s) and acceleration
    (rad/s² or m/s²) bounds are symmetric except position. Missing values come from the URDF."""

    position: Range | None = None
    velocity: PositiveFloat | None = None
    acceleration: PositiveFloat | None = None


class DefaultJointLimits(JointLimits):
    """Limits applied to every joint of the robot before ``overrides``. URDFs carry no
    acceleration limit, hence the default of 4 rad/s² (or m/s²); a velocity missing here and
    in the URDF is 1 rad/s (or m/s)."""

    acceleration: PositiveFloat = 4.0


class Joints(Strict):
    """Which URDF joints are part of ``q`` and their limits.

    ``active`` (if given) keeps only those joints; every other movable joint is locked at
    ``locked[name]`` or 0. ``locked`` locks joints at a value. ``limits`` fills or overrides
    the limits of every joint; ``overrides`` does so per joint. URDFs carry no acceleration
    limit, so ``limits.acceleration`` is the default for all joints."""

    active: list[str] | None = Field(default=None, description="Joints kept in q.")
    locked: dict[str, Float] = Field(default_factory=dict, description="Joint -> fixed value.")
    limits: DefaultJointLimits = Field(default_factory=lambda: DefaultJointLimits())
    overrides: dict[str, JointLimits] = Field(default_factory=dict)


class PlanarLimits(Strict):
    """Position bounds of a planar mobile base: x, y (m) and yaw (rad) in the base pose's frame."""

    x: Range = Field(default_factory=lambda: [-5.0, 5.0])
    y: Range = Field(default_factory=lambda: [-5.0, 5.0])
    yaw: Range | None = Field(
        default=None, description="Yaw range (rad); null (the default): unbounded, the base "
        "turns freely and a target yaw is reached the short way round.")
    velocity: PositiveFloat = Field(default=0.5, description="m/s and rad/s, per axis.")
    acceleration: PositiveFloat = Field(default=1.0, description="m/s² and rad/s², per axis.")


class Base(PoseFields):
    """Pose of the robot's root link in the world. ``joint: planar`` adds a mobile base with
    three coordinates (x, y, yaw) in front of the root link, moving in the plane of this pose."""

    joint: Literal["fixed", "planar"] = "fixed"
    limits: PlanarLimits | None = None

    @model_validator(mode="after")
    def _limits_need_planar(self) -> Base:
        if self.limits is not None and self.joint != "planar":
            raise ValueError("'limits' is only allowed with 'joint: planar'")
        return self


class Gripper(PoseFields):
    """A gripper: a URDF link (``frame``) and an optional tool offset from it."""

    name: Name
    frame: str = Field(min_length=1, description="URDF link name.")


class Robot(Strict):
    """One robot from a URDF."""

    name: Name
    urdf: UrdfSource
    base: Base = Field(default_factory=Base)
    joints: Joints = Field(default_factory=Joints)
    grippers: list[Gripper] = Field(default_factory=list)
