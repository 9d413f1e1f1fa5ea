"""The symbols every constraint is written in and the frames they can refer to.

``q`` (nq, rad or m), ``qd`` = q̇ (nq), ``t`` (s). Frame poses come from the world's pinocchio
model (robot links, grippers, objects, handles, static frames, via ``SymbolicKinematics``),
from the time-variant frame tree (moving frames, obstacles on them), or are constant
(obstacles). Every pose is (p: 3x1 in m, R: 3x3) in world coordinates.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..world.assemble import World
from ..world.kinematics import SymbolicKinematics
from ..world.transforms import se3


class SymbolicWorld:
    """CasADi view of a ``World``: symbols and ``pose(ref)`` for any reference of the DSL."""

    def __init__(self, world: World):
        self.world = world
        self.kin = SymbolicKinematics(world.model)
        if self.kin.nq != world.nq:
            raise ValueError("world and kinematics disagree on the size of q")
        self.q = ca.SX.sym("q", world.nq)
        self.qd = ca.SX.sym("qd", world.nq)
        self.t = ca.SX.sym("t")
        self._obstacles = {o.name: o for o in world.task.obstacles}

    @property
    def z(self) -> ca.SX:
        """``[q; t]``: what constraints depend on."""
        return ca.vertcat(self.q, self.t)

    @property
    def zdot(self) -> ca.SX:
        """``[q̇; 1]``: the time derivative of z."""
        return ca.vertcat(self.qd, 1)

    def pose(self, ref: str) -> tuple[ca.SX, ca.SX]:
        """World pose of a reference: 'world', a frame, 'robot/link', 'robot/gripper',
        an object, 'object/handle' or an obstacle."""
        if ref == "world":
            return ca.SX.zeros(3), ca.SX.eye(3)
        frames = self.world.frames
        if ref in frames.specs and frames.moves(ref):
            return frames.world_pose(ref, self.t)
        if ref in self._obstacles:
            ob = self._obstacles[ref]
            pp, rp = self.pose(ob.parent)
            m = se3(ob)
            return pp + rp @ ca.SX(m.translation), rp @ ca.SX(m.rotation)
        return self.kin.frame_pose(ref, self.q)

    def constant(self, value: np.ndarray) -> ca.SX:
        return ca.SX(np.asarray(value, dtype=float))
