"""Named frames, possibly moving with time (conveyors, rotating carriers).

A frame F with parent P, rest pose T0 = (p0, R0) and motion has, at time t (s),

    p(t) = p0 + v t,        R(t) = Rot(a, ω t) R0,

both in P's coordinates: ``linear.velocity`` v (m/s) translates the frame, and ``angular``
rotates it at rate ω (rad/s) about the axis a through ``angular.center`` (a point in P,
default p0), which moves the origin too. Both may be given; they compose as written.

A frame whose parent is a robot link or gripper (``arm/wrist_3_link``), or a frame on such a
frame, is fixed on that link and moves with the robot's joints: a wrist camera, a tool point.
It has no ``motion`` of its own.
"""

from __future__ import annotations

from pydantic import Field

from .common import Axis, Float, Name, PoseFields, Ref, Strict, Vec3


class LinearMotion(Strict):
    """Constant translation velocity (m/s) in the parent frame."""

    velocity: Vec3


class AngularMotion(Strict):
    """Constant rotation at ``rate`` (rad/s) about ``axis`` through ``center`` (parent frame)."""

    axis: Axis
    rate: Float
    center: Vec3 | None = Field(default=None, description="Defaults to the frame origin.")


class Motion(Strict):
    """Time-variant part of a frame's pose."""

    linear: LinearMotion | None = None
    angular: AngularMotion | None = None


class FrameSpec(PoseFields):
    """A named frame. Surfaces for placements are frames whose z axis is the normal."""

    name: Name
    parent: Ref = Field(default="world", description="'world', another frame, or a robot "
                        "link or gripper ('robot/link'): the frame is then fixed on that link.")
    motion: Motion | None = None
