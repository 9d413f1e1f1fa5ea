"""Disturbance ``obstacle``: a sphere appears in front of the moving gripper.

At a random time (uniform in [0.1, 0.9] of the undisturbed episode's duration), at the first
control step from then on at which a gripper moves (speed ≥ 2 cm/s; the fastest one), a
sphere of radius r appears on the gripper's path: at p + v̂ (r + m + ℓ), with p, v the
gripper's position and velocity, m the collision margin and ℓ = max(5 cm, v · 0.5 s) the
distance it would travel in half a second. It must not touch anything when it appears (every
body ≥ m + 1 cm away on the true shapes and on the controllers' capsules; otherwise ℓ grows
by half, twice, and then the next try is 10 steps later), and no moving body may be inside
its braking distance of it: on the controllers' shapes, a body whose nearest point approaches
the sphere at s (m/s) needs d ≥ m + 1 cm + s²/(2 a) + s Δ, a = the controllers' activation
braking (``BrakingBarrier.activation_braking``: the deceleration they count on for any
link), Δ = ``barrier.SPEED_HORIZON``. Closer than that no controller can stop in time; on
``tasks/lever.yaml`` such a sphere (22 cm ahead of the gripper, ≥ 3 cm clear of every
capsule, but in the path of the swinging wrist) was penetrated by 4.9 mm with every QP
solved, by the Python controller and the native core alike. The policy is not told; the
controllers get its collision rows (``TaskEnv.add_obstacle``), rollouts included.

Placement rule (``placement``): ``"clear_path"`` (the default) also rejects a sphere that
blocks a forced path (``forced_path``): closer than the margin m (on the controllers' shapes)
to the volume that a 1-DOF object must sweep from its current q to its goal q, and with it the
robot where the mode's rows pin every joint to that q (a 6-joint arm holding the object with a
full grasp: the path is traced), else the link of a gripper that holds it rigidly, or, while
nothing holds it, the links of the grippers that could (a sphere in every grasp's way). Such a
sphere makes the goal unreachable for every controller, so an episode with it measures
impossibility, not reactivity: on ``tasks/lever.yaml`` a sphere ahead of the hand that holds
the lever lies on the lever's arc (0 of 11 such episodes could succeed). A rejected candidate
counts like one that touches something (ℓ grows, then the next try is 10 steps later), so the
sphere appears later, or, if every try until the end is blocked, not at all (reported,
``applied`` false, ``rejected_on_path`` > 0). ``"ahead"`` is the earlier rule (no path check),
kept so both figures can be reported. Why this rule and not "only while nothing is held": it is
as cheap (a few hundred distance queries per candidate), it still places spheres while an
object is held whenever they leave its path open (ahead of a gripper carrying a free object, or
far enough along the tangent of an arc), and it also rejects a sphere that a free gripper would
leave on a 1-DOF object's future path. The rule also refuses a sphere on a carried path
(``carried_path``): where a moving frame (a conveyor, a turntable) takes an object resting on
it, or an obstacle fixed to it, before the episode's horizon; no controller moves the belt,
and on ``tasks/delta.yaml`` boxes on the belt were carried through such spheres (3 of 40
episodes, 1.9–30.6 mm deep, session 8). It refuses too a sphere where a *held* object could
be carried to once put down on a moving frame (``CarriedPaths.placeable``: the placement's
region swept by the frame until the horizon), recorded as "placement on a moving frame".
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import coal
import numpy as np
import pinocchio as pin

from ...control.barrier import SPEED_HORIZON
from ...viz.replay_scene import Poser, collision_bodies
from .carried_path import CarriedPaths
from .forced_path import controller_bodies, path_blocked

if TYPE_CHECKING:
    from ...env.task_env import TaskEnv

NAME = "appearing_sphere"
MIN_SPEED = 0.02
"""m/s: slower grippers do not count as moving."""
PLACEMENTS = ("clear_path", "ahead")


class AppearingObstacle:
    name = "obstacle"

    def __init__(self, rng: np.random.Generator, reference_s: float, radius: float = 0.05,
                 placement: str = "clear_path"):
        if placement not in PLACEMENTS:
            raise ValueError(f"obstacle placement {placement!r}: choose from "
                             f"{', '.join(PLACEMENTS)}")
        self.radius = radius
        self.placement = placement
        self.at = float(rng.uniform(0.1, 0.9)) * reference_s

    def start(self, env: TaskEnv) -> None:
        self.appeared_t: float | None = None
        self.centre: list[float] | None = None
        self.gripper: dict[str, list[float]] | None = None
        self.mode: str | None = None
        self.holding = False
        self.events: list[dict[str, Any]] = []
        self.rejected: list[dict[str, Any]] = []
        self.added: list[dict[str, Any]] = []
        self._next_try = self.at
        w = env.compiled.world
        self._grippers = [w.model.getFrameId(f"{r.name}/{g.name}")
                          for r in w.task.robots for g in r.grippers]
        self._data = w.model.createData()
        self._bodies = collision_bodies(w)
        self._poser = Poser(w)
        self._carried = CarriedPaths(env, controller_bodies(env)) \
            if self.placement == "clear_path" else None

    def _gripper(self, env: TaskEnv) -> tuple[np.ndarray, np.ndarray] | None:
        model, data, s = env.compiled.world.model, self._data, env.state
        pin.forwardKinematics(model, data, s.q, s.qd)
        best = None
        for fid in self._grippers:
            v = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear
            if best is None or np.linalg.norm(v) > np.linalg.norm(best[1]):
                best = (pin.updateFramePlacement(model, data, fid).translation.copy(), v.copy())
        return best

    def _clear(self, env: TaskEnv, centre: np.ndarray, need: float) -> bool:
        """Every body ≥ ``need`` (m) from the sphere, on the true shapes and on the
        controllers' own (fatter) ones: a sphere that appears inside a link's capsule gives the
        controllers a violated row at once, which no barrier can honour. On the controllers'
        shapes a moving body also needs its braking distance (module docstring)."""
        s = env.state
        sphere = coal.Sphere(self.radius)
        tf = coal.Transform3s(np.eye(3), centre)
        req = coal.DistanceRequest()
        model, data = env.compiled.world.model, self._data
        pin.forwardKinematics(model, data, s.q, s.qd)
        brake = env.controller.braking_act
        for own, bodies in ((False, self._bodies), (True, controller_bodies(env))):
            for b, pose in zip(bodies, self._poser.poses(bodies, s.q, s.t), strict=True):
                if b.shape is None:
                    continue
                res = coal.DistanceResult()
                d = coal.distance(sphere, tf, b.shape,
                                  coal.Transform3s(pose[:3, :3], pose[:3, 3]), req, res)
                extra = 0.0
                if own and b.joint > 0:
                    s_in = _approach_speed(data, b.joint, res.getNearestPoint2(),
                                           res.getNearestPoint1())
                    extra = s_in * s_in / (2.0 * brake) + s_in * SPEED_HORIZON
                if d < need + extra:
                    return False
        return True

    def after_step(self, env: TaskEnv) -> None:
        if self.appeared_t is not None or env.state.t < self._next_try - 1e-9:
            return
        g = self._gripper(env)
        if g is None:
            return
        p, v = g
        speed = float(np.linalg.norm(v))
        if speed < MIN_SPEED:
            return
        margin = env.compiled.task.collision.margin
        lead = max(0.05, 0.5 * speed)
        for grow in (1.0, 1.5, 2.25):
            c = p + v / speed * (self.radius + margin + lead * grow)
            if not self._clear(env, c, margin + 0.01):
                continue
            if self.placement == "clear_path":
                sphere = coal.Sphere(self.radius)
                obj = path_blocked(env, controller_bodies(env), sphere, c, margin)
                why = "forced path"
                if obj is None:
                    obj = self._carried.blocked(env, sphere, c, margin, env.horizon)
                    why = "carried path"
                if obj is None:
                    obj = self._carried.placeable(env, self.radius, c, margin, env.horizon)
                    why = "placement on a moving frame"
                if obj is not None:
                    self.rejected.append({"t": env.state.t, "xyz": [float(x) for x in c],
                                          "object": obj, "path": why})
                    continue
            desc = {"name": NAME, "xyz": [float(x) for x in c],
                    "geometry": [{"sphere": self.radius}]}
            env.add_obstacle(desc)
            self.appeared_t, self.centre = env.state.t, desc["xyz"]
            self.gripper = {"xyz": p.tolist(), "velocity": v.tolist()}
            mode = env.compiled.graph.modes[env.state.mode]
            self.mode, self.holding = mode.label, bool(mode.grasps())
            self.events.append({"t": env.state.t, "kind": "obstacle",
                                "text": f"sphere r = {self.radius} m appears "
                                        f"{self.radius + margin + lead * grow:.2f} m ahead"})
            self.added.append({"t": env.state.t, "obstacle": desc})
            return
        self._next_try = env.state.t + 10 * env.sim.dt

    def report(self) -> dict[str, Any]:
        return {"planned_s": self.at, "appeared_s": self.appeared_t,
                "applied": self.appeared_t is not None, "centre": self.centre,
                "gripper": self.gripper, "mode": self.mode, "while_holding": self.holding,
                "radius_m": self.radius, "placement": self.placement,
                "rejected_on_path": len(self.rejected),
                "first_rejections": self.rejected[:5], "events": self.events,
                "added_obstacles": self.added}


def _approach_speed(data: pin.Data, joint: int, on_body: np.ndarray,
                    on_sphere: np.ndarray) -> float:
    """m/s at which the body's point ``on_body`` (world) moves towards ``on_sphere``
    (pinocchio's ``data`` after ``forwardKinematics`` with q̇): v_o + ω × (p − o), projected on
    the unit vector from the point to the sphere's nearest point; 0 when moving away."""
    v = data.v[joint]
    m = data.oMi[joint]
    w_lin, w_ang = m.rotation @ v.linear, m.rotation @ v.angular
    p = np.asarray(on_body, dtype=float)
    vp = w_lin + np.cross(w_ang, p - m.translation)
    gap = np.asarray(on_sphere, dtype=float) - p
    norm = float(np.linalg.norm(gap))
    if norm < 1e-9:
        return float(np.linalg.norm(vp))
    return max(0.0, float(vp @ gap) / norm)
