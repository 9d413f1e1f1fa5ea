"""Carried paths: where the task's moving frames take bodies no controller can stop.

A time-variant frame (a conveyor, a turntable) moves on its own: an obstacle attached to it,
and an object resting on it in the current mode (a surface placement on the frame: the
placement rows hold the object still relative to the surface), go wherever the frame goes.
Their world pose at a later time t' follows from the pose now (t):

    ᵂT_body(t') = ᵂT_S(t') · ᵂT_S(t)⁻¹ · ᵂT_body(t)      (S: the moving frame)

A sphere that comes closer than the collision margin m to such a body at some t' before the
episode ends will be run into by it whatever the controllers do: they cannot move the belt,
and only a grasp taken before t' could take the object out of the way. An episode with such a
sphere measures the belt, not the controllers, so the obstacle disturbance's ``clear_path``
rule refuses it. ``CarriedPaths.blocked`` samples t' ∈ [t, T] (T: the end of the episode)
every ``COARSE_S`` and refines each interval until no carried point moves more than
``STEP_M`` between samples (bounded by the body origin's displacement plus the rotation
angle times the body's radius about its origin), so a sphere cannot hide between samples.

A *held* object that has a placement on a moving surface S may be put down there at any
t_p ∈ [t, T], anywhere in the placement's region, and is then carried until T. Its origin
then lies in the region (x, y in S, an absent bound free) lifted to the offset's height, in
S(t') for some t' ∈ [t, T], give or take the offset's horizontal length |o_xy| (the offset
turns with the yaw). ``CarriedPaths.placeable`` refuses a sphere whose centre c comes within

    r_sphere + clearance + r_object + |o_xy| + STEP_M / 2

of that set, with c written in S(t') (c_S = R_S(t')ᵀ (c − p_S(t'))) and t' sampled so that
c_S moves at most ``STEP_M`` between samples. On ``tasks/delta.yaml`` session 9 measured the
case this covers: a sphere appeared over the belt while box1 was held, box1 was placed
upstream of it, and the belt carried it in (34.7 mm penetration, seed 1, trial 13).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin

from ...viz.replay_scene import Body, Poser

if TYPE_CHECKING:
    from ...env.task_env import TaskEnv

STEP_M = 0.005
"""Largest motion (m) of a carried point between two samples of t'."""
COARSE_S = 0.25
"""First sampling step of t' (s)."""
MAX_SAMPLES = 20_000


class CarriedPaths:
    """The carried bodies of ``env``'s task and their frames' motion (built once per episode)."""

    def __init__(self, env: TaskEnv, bodies: list[Body]):
        w = env.compiled.world
        self.world = w
        self.bodies = [b for b in bodies if b.shape is not None]
        self.poser = Poser(w)
        self._fns = {name: w.frames.pose_function([name]) for name in w.frames.moving()}
        objects = {o.name: o for o in w.task.objects}
        self._rest = {name: {p: pl.surface for p, pl in o.placements.items()
                             if pl.surface in self._fns}
                      for name, o in objects.items()}
        self._moving_placements = {name: [pl for pl in o.placements.values()
                                          if pl.surface in self._fns]
                                   for name, o in objects.items()}
        owner = w.geometry_owner
        self._object_radius: dict[str, float] = {}
        for b in self.bodies:
            obj = owner.get(b.name)
            if obj in objects and b.moving_frame is None:
                r = float(np.linalg.norm(b.placement.translation)) + _radius(b)
                self._object_radius[obj] = max(self._object_radius.get(obj, 0.0), r)

    def placeable(self, env: TaskEnv, sphere_radius: float, centre: np.ndarray,
                  clearance: float, until: float) -> str | None:
        """The name of a held object that, put down on a moving surface now or before
        ``until`` (s), could be carried closer than ``clearance`` (m) to the sphere at
        ``centre`` (module docstring), or None."""
        s = env.state
        mode = env.compiled.graph.modes[s.mode]
        c = np.asarray(centre, dtype=float)
        for obj in mode.held():
            for pl in self._moving_placements.get(obj, []):
                off = np.asarray(pl.offset.xyz, dtype=float)
                reach = (sphere_radius + clearance + self._object_radius.get(obj, 0.0)
                         + float(np.linalg.norm(off[:2])) + 0.5 * STEP_M)
                lo = np.array([b[0] if b else -np.inf for b in (pl.region.x, pl.region.y)]
                              + [off[2]])
                hi = np.array([b[1] if b else np.inf for b in (pl.region.x, pl.region.y)]
                              + [off[2]])
                cs = self._in_frame(pl.surface, c, s.t, until)
                if np.min(np.linalg.norm(cs - np.clip(cs, lo, hi), axis=1)) < reach:
                    return obj
        return None

    def _in_frame(self, frame: str, c: np.ndarray, t0: float, until: float) -> np.ndarray:
        """c written in ``frame`` at times t' ∈ [t0, until], sampled so that it moves at most
        ``STEP_M`` between samples (N×3, m)."""
        coarse = _coarse(t0, until)
        ps, rs = self._poses(frame, coarse)
        move = np.linalg.norm(np.diff(np.einsum("nji,nj->ni", rs, c - ps), axis=0), axis=1)
        ps, rs = self._poses(frame, _refined(coarse, move))
        return np.einsum("nji,nj->ni", rs, c - ps)

    def carried(self, env: TaskEnv) -> list[tuple[Body, str]]:
        """(body, moving frame) of every body a moving frame carries in the current mode."""
        mode = env.compiled.graph.modes[env.state.mode]
        owner = self.world.geometry_owner
        out = []
        for b in self.bodies:
            if b.moving_frame is not None:
                out.append((b, b.moving_frame))
                continue
            obj = owner.get(b.name)
            if obj in self._rest:
                surface = self._rest[obj].get(mode.state(obj))
                if surface is not None:
                    out.append((b, surface))
        return out

    def _poses(self, frame: str, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions (N×3, m) and rotations (N×3×3) of ``frame`` at the times ``ts``."""
        vals = np.asarray(self._fns[frame].map(len(ts))(ts.reshape(1, -1)))
        return vals[:3].T, vals[3:].T.reshape(-1, 3, 3).transpose(0, 2, 1)

    def blocked(self, env: TaskEnv, sphere: coal.Sphere, centre: np.ndarray, clearance: float,
                until: float) -> str | None:
        """The name of a carried body that comes closer than ``clearance`` (m) to the sphere
        at ``centre`` between now and ``until`` (s), or None. Samples whose body origin is
        farther than the two radii and the clearance are passed without a distance query."""
        s = env.state
        pairs = self.carried(env)
        if not pairs or until <= s.t:
            return None
        now = dict(zip((id(b) for b, _ in pairs),
                       self.poser.poses([b for b, _ in pairs], s.q, s.t), strict=True))
        c = np.asarray(centre, dtype=float)
        tf = coal.Transform3s(np.eye(3), c)
        req = coal.DistanceRequest()
        for frame in dict.fromkeys(f for _, f in pairs):
            p0, r0 = (x[0] for x in self._poses(frame, np.array([s.t])))
            rel = []
            for b, f in pairs:
                if f == frame:
                    m = now[id(b)]
                    rel.append((b, r0.T @ m[:3, :3], r0.T @ (m[:3, 3] - p0), _radius(b)))
            ps, rs = self._poses(frame, self._times(frame, rel, s.t, until))
            for b, rr, pr, radius in rel:
                origins = ps + rs @ pr
                near = np.flatnonzero(np.linalg.norm(origins - c, axis=1)
                                      < radius + sphere.radius + clearance)
                for k in near:
                    d = coal.distance(sphere, tf, b.shape,
                                      coal.Transform3s(rs[k] @ rr, origins[k]), req,
                                      coal.DistanceResult())
                    if d < clearance:
                        return b.name
        return None

    def _times(self, frame: str, rel: list, t0: float, until: float) -> np.ndarray:
        """Samples of [t0, until]: coarse, each interval split so that no carried point moves
        more than ``STEP_M`` within it."""
        coarse = _coarse(t0, until)
        ps, rs = self._poses(frame, coarse)
        move = np.zeros(len(coarse) - 1)
        # the frame's rotation between samples; the same for every body it carries
        turn = np.array([np.linalg.norm(pin.log3(rs[k].T @ rs[k + 1]))
                         for k in range(len(coarse) - 1)])
        for _, _, pr, radius in rel:
            origins = ps + rs @ pr
            move = np.maximum(move, np.linalg.norm(np.diff(origins, axis=0), axis=1)
                              + turn * radius)
        return _refined(coarse, move)


def _coarse(t0: float, until: float) -> np.ndarray:
    """[t0, until] every ``COARSE_S`` at most (both ends included), s."""
    return np.linspace(t0, until, max(2, math.ceil((until - t0) / COARSE_S) + 1))


def _refined(coarse: np.ndarray, move: np.ndarray) -> np.ndarray:
    """``coarse`` with interval k split into ⌈move[k] / STEP_M⌉ equal parts (``move``: how far
    a point goes over each interval, m); beyond ``MAX_SAMPLES`` uniform over the span."""
    out = [coarse[:1]]
    for k, mv in enumerate(move):
        n = max(1, math.ceil(mv / STEP_M))
        out.append(np.linspace(coarse[k], coarse[k + 1], n + 1)[1:])
    ts = np.concatenate(out)
    return ts if len(ts) <= MAX_SAMPLES else np.linspace(coarse[0], coarse[-1], MAX_SAMPLES)


def _radius(b: Body) -> float:
    """Radius (m) of the body's shape about its own frame's origin."""
    shape = b.shape
    shape.computeLocalAABB()
    return float(np.linalg.norm(np.asarray(shape.aabb_center))) + float(shape.aabb_radius)
