"""Objects: unactuated bodies that only constraints move (placements and grasps).

An object's degrees of freedom in ``q``: ``revolute`` and ``prismatic`` one (rad or m along
``axis``), ``free`` six (x, y, z in m, then yaw, pitch, roll in rad, of the object in the
joint frame — the parent frame moved by the inline pose — with R = Rz(yaw) Ry(pitch)
Rx(roll)), ``fixed`` none. The parent must be a static frame: objects ride moving frames
through surface placements.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from .common import Axis, Float, Name, PoseFields, PositiveFloat, Range, Ref, Strict
from .geometry import Geometry

DOF = {"free": 6, "revolute": 1, "prismatic": 1, "fixed": 0}

FREE_COORDINATES = ("x", "y", "z", "yaw", "pitch", "roll")
"""The six coordinates of a free object in q, in this order (m, m, m, rad, rad, rad)."""


class ObjectJoint(PoseFields):
    """How the object is attached to its parent frame, at the inline pose."""

    type: Literal["free", "revolute", "prismatic", "fixed"]
    parent: str = Field(default="world", description="'world' or a frame name.")
    axis: Axis | None = Field(default=None, description="Revolute/prismatic axis (joint frame).")
    limits: Range | None = Field(default=None, description="Position limits (rad or m).")
    velocity: PositiveFloat = Field(default=2.0, description="Velocity bound (rad/s or m/s).")
    acceleration: PositiveFloat = Field(default=10.0,
                                        description="Acceleration bound (rad/s² or m/s²).")

    @model_validator(mode="after")
    def _axis_matches_type(self) -> ObjectJoint:
        one_dof = self.type in ("revolute", "prismatic")
        if one_dof and self.axis is None:
            raise ValueError(f"a {self.type} joint needs an 'axis'")
        if not one_dof and self.axis is not None:
            raise ValueError(f"a {self.type} joint has no 'axis'")
        if self.type == "prismatic" and self.limits is None:
            raise ValueError("a prismatic joint needs 'limits' [lower, upper] (m)")
        if self.type in ("free", "fixed") and self.limits is not None:
            raise ValueError(f"a {self.type} joint has no 'limits'")
        if self.limits is not None and self.limits[0] == self.limits[1]:
            raise ValueError("joint limits must span a non-empty range")
        return self

    @property
    def dof(self) -> int:
        return DOF[self.type]


class Handle(PoseFields):
    """A frame on the object where grippers grasp it."""

    name: Name


class SurfaceRegion(Strict):
    """Where on the surface the object may rest: x, y (m) in the surface frame, and yaw (rad)
    about the surface normal; an absent bound is free."""

    x: Range | None = None
    y: Range | None = None
    yaw: Range | None = None


class Placement(Strict):
    """A rest state. Exactly one of:

    - ``q``: a discrete configuration of a revolute/prismatic object (``q_o = q``, ``q̇_o = 0``);
    - ``pose``: a fixed pose of a free object in its parent frame;
    - ``surface``: a free object rests on a frame's x-y plane with its own frame at ``offset``
      from the surface, anywhere in ``region``, and does not move relative to the surface
      (time-variant when the surface frame moves; q-variant on another object or handle,
      which then carries it)."""

    q: list[Float] | None = Field(default=None, description="Object joint values.")
    pose: PoseFields | None = None
    surface: str | None = Field(default=None, description=(
        "'world', a frame name, or another object or 'object/handle' (the placed object then "
        "rides along with it)."))
    region: SurfaceRegion = Field(default_factory=SurfaceRegion)
    offset: PoseFields = Field(default_factory=PoseFields, description="Object in surface frame.")
    support: list[Ref] = Field(default_factory=list, description=(
        "Bodies the object touches while placed (obstacles, 'robot/link', objects): no "
        "collision rows between them and the object in modes with this placement."))

    @model_validator(mode="after")
    def _exactly_one(self) -> Placement:
        given = [k for k in ("q", "pose", "surface") if getattr(self, k) is not None]
        if len(given) != 1:
            what = "none" if not given else ", ".join(given)
            raise ValueError(f"a placement needs exactly one of q, pose, surface (got {what})")
        if self.surface is None and ("region" in self.model_fields_set
                                     or "offset" in self.model_fields_set):
            raise ValueError("'region' and 'offset' belong to a 'surface' placement")
        return self

    @property
    def kind(self) -> Literal["q", "pose", "surface"]:
        return "q" if self.q is not None else "pose" if self.pose is not None else "surface"


class ObjectSpec(Strict):
    """An object: its joint, geometry, handles, rest states and how many grippers may hold it."""

    name: Name
    joint: ObjectJoint
    geometry: list[Geometry] = Field(default_factory=list)
    handles: list[Handle] = Field(default_factory=list)
    placements: dict[Name, Placement] = Field(default_factory=dict)
    max_grasps: int = Field(default=1, ge=1, le=4, description="Grippers holding it at once.")
