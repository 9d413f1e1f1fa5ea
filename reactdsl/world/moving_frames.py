"""Named frames whose pose depends on time (conveyors, rotating carriers).

For a frame with parent P, rest pose (p0, R0), linear velocity v, and rotation at rate ω about
the unit axis a through centre c (all in P's coordinates), the pose in P at time t (s) is

    R(t) = Rot(a, ω t) R0
    p(t) = c + Rot(a, ω t) (p0 − c) + v t,

and the world pose is P's world pose at t composed with it. Rot is Rodrigues' formula. The
expressions are CasADi, so the compiler differentiates them in t like any other constraint;
``pose_at`` evaluates them numerically.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..spec.frame import FrameSpec
from .transforms import rotation


def rodrigues(axis: np.ndarray, angle: ca.SX) -> ca.SX:
    """Rotation by ``angle`` (rad) about the unit ``axis``: I + sin θ K + (1 − cos θ) K²."""
    k = ca.SX(np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]],
                        [-axis[1], axis[0], 0]], dtype=float))
    return ca.SX.eye(3) + ca.sin(angle) * k + (1 - ca.cos(angle)) * (k @ k)


@dataclass(frozen=True)
class FrameTree:
    """All named frames of a task; ``world_pose(name, t)`` gives (p, R) as CasADi SX."""

    specs: dict[str, FrameSpec]
    body_poses: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    """World poses (p, R) of frames that depend on q — objects and their handles, used as
    placement surfaces — at the world's neutral configuration (filled by the world assembly).
    Only a first guess for sampling: the placement constraints then hold the true pose."""

    @classmethod
    def from_specs(cls, frames: list[FrameSpec]) -> FrameTree:
        return cls({f.name: f for f in frames})

    def moves(self, name: str) -> bool:
        """Whether the frame (or any ancestor) has a motion."""
        while name in self.specs:
            f = self.specs[name]
            if f.motion is not None and (f.motion.linear or f.motion.angular):
                return True
            name = f.parent
        return False

    def moving(self) -> list[str]:
        """Names of the frames that move (by their own motion or an ancestor's)."""
        return [n for n in self.specs if self.moves(n)]

    def pose_function(self, names: list[str]) -> ca.Function:
        """t (s) ↦ the world poses of ``names`` stacked, 12 entries each: p (m), then R
        column by column (CasADi's ``vec``)."""
        t = ca.SX.sym("t")
        parts = []
        for name in names:
            p, r = self.world_pose(name, t)
            parts += [p, ca.vec(r)]
        return ca.Function("frame_poses", [t], [ca.vertcat(*parts)])

    def carrier(self, name: str) -> str | None:
        """The robot link or gripper ('robot/link') a frame is fixed on, through its parents;
        None for frames in the world (static or moving)."""
        seen: set[str] = set()
        while name in self.specs and name not in seen:
            seen.add(name)
            name = self.specs[name].parent
        return name if "/" in name else None

    def local_pose(self, f: FrameSpec, t: ca.SX) -> tuple[ca.SX, ca.SX]:
        p0 = ca.SX(np.asarray(f.xyz, dtype=float))
        r0 = ca.SX(rotation(f.rotation_rpy()))
        p, r = p0, r0
        m = f.motion
        if m is not None and m.angular is not None:
            axis = np.asarray(m.angular.axis, dtype=float)
            axis = axis / np.linalg.norm(axis)
            rot = rodrigues(axis, m.angular.rate * t)
            c = ca.SX(np.asarray(m.angular.center, dtype=float)) if m.angular.center else p0
            r = rot @ r0
            p = c + rot @ (p0 - c)
        if m is not None and m.linear is not None:
            p = p + ca.SX(np.asarray(m.linear.velocity, dtype=float)) * t
        return p, r

    def world_pose(self, name: str, t: ca.SX) -> tuple[ca.SX, ca.SX]:
        """Position (3x1, m) and rotation (3x3) of frame ``name`` in the world at time t."""
        if name == "world":
            return ca.SX.zeros(3), ca.SX.eye(3)
        f = self.specs[name]
        p, r = self.local_pose(f, t)
        pp, rp = self.world_pose(f.parent, t)
        return pp + rp @ p, rp @ r

    def pose_at(self, name: str, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Numeric world pose at time t (s); for an object or handle its pose at the neutral
        configuration (``body_poses``)."""
        if name not in self.specs and name in self.body_poses:
            p, r = self.body_poses[name]
            return p.copy(), r.copy()
        ts = ca.SX.sym("t")
        p, r = self.world_pose(name, ts)
        fn = ca.Function("pose", [ts], [p, r])
        pv, rv = fn(t)
        return np.asarray(pv).reshape(3), np.asarray(rv)
