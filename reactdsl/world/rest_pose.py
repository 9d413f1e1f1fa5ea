"""Coordinates of a free object resting on a surface placement.

For surface S(t) (a frame; or an object or handle, then S depends on q), an in-plane point
(x, y) and yaw ψ, the object's frame is ``O = S(t) · Trans(x, y, 0) · Rz(ψ) · T_offset``;
its six coordinates (x, y, z, yaw, pitch, roll) are that pose in the object's joint frame
(parent frame · the joint's inline pose).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..spec.objects import ObjectSpec, Placement
from .moving_frames import FrameTree
from .transforms import se3


def surface_rest(frames: FrameTree, obj: ObjectSpec, pl: Placement, x: float, y: float,
                 yaw: float, t: float = 0.0, *,
                 surface_pose: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The free object's coordinates resting on ``pl.surface`` at (x, y, ψ) at time t.

    ``surface_pose`` (p, R) overrides the surface's world pose: for a surface on another
    object it depends on q, and ``frames`` only knows it at the neutral configuration."""
    if surface_pose is not None:
        ps, rs = surface_pose
    elif pl.surface == "world":
        ps, rs = np.zeros(3), np.eye(3)
    else:
        ps, rs = frames.pose_at(pl.surface, t)
    rest = pin.SE3(rs, ps) * pin.SE3(pin.rpy.rpyToMatrix(0, 0, yaw),
                                     np.array([x, y, 0.0])) * se3(pl.offset)
    joint = pin.SE3.Identity()
    if obj.joint.parent != "world":
        pp, rp = frames.pose_at(obj.joint.parent, 0.0)
        joint = pin.SE3(rp, pp)
    local = (joint * se3(obj.joint)).inverse() * rest
    roll, pitch, yw = pin.rpy.matrixToRpy(local.rotation)
    return np.array([*local.translation, yw, pitch, roll])


def region_centre(pl: Placement) -> tuple[float, float, float]:
    """(x, y, ψ) in the middle of a surface placement's region (0 where a bound is free)."""
    r = pl.region
    mid = (lambda rng: 0.5 * (rng[0] + rng[1]) if rng else 0.0)  # noqa: E731
    return mid(r.x), mid(r.y), mid(r.yaw)
