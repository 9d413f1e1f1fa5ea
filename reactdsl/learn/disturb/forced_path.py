"""Forced paths: the volume a 1-DOF object must sweep to reach the goal, and what it carries.

An object on a revolute or prismatic joint has one coordinate q_o. If the goal condition puts
it in a placement with a ``q`` (``goal: {mode: {lever: open}}``, ``open: {q: [0.6]}``), every
way to the goal moves q_o through the whole interval between its current value and the goal
value: a bounded joint cannot go round, so that interval is the only path (an unbounded
revolute joint has two, the arcs either way round; the path is blocked only if both are).
While a gripper holds the object with a rigid grasp (no ``free_axis``), the mode's grasp rows
fix the gripper frame to the handle, so the bodies of the gripper's link follow the object
on that same path: their pose along it is

    ᵂT_link(q_o') = ᵂT_o(q_o') · ᵂT_o(q_o)⁻¹ · ᵂT_link(q_o)      (relative pose measured now)

A sphere that comes closer than the collision margin m to any of these bodies at any q_o' on
the path makes the goal unreachable for every controller (they keep bodies ≥ m apart), so it
tests no reactivity. The distances are on the controllers' own shapes (``controller_bodies``:
fitted capsules around link meshes, fatter than the meshes), since those are what they keep
m apart: on the true meshes a sphere can leave the path open and still stop the arm.
``path_blocked`` says whether it does, by sampling the path with steps of
at most ``STEP_RAD`` (rad) or ``STEP_M`` (m): a point 0.5 m from a revolute axis moves ≤ 5 mm
between samples, much less than the 2 cm margin plus the sphere radius, so a blocking sphere
cannot hide between two samples.

While nothing holds the object, it moves only once a gripper grasps it, and a rigid grasp
puts the gripper frame at ``G = H · T_g⁻¹`` (``graph.grasp``: ``G⁻¹ H = T_g``), so the link
of the gripper that *will* hold it follows the same path at

    ᵒT_link = ᵒT_H · T_g⁻¹ · (ʲT_G)⁻¹      (handle in the object's joint frame, gripper frame
                                            in its link's joint frame)

for each grasp g of the object. At a sample of the path where the sphere comes within the
margin of that link for *every* grasp of the object, whichever gripper holds it there would
have to pass through the sphere: the path is blocked (on the lever, a sphere where the hand
must come down onto the grip, measured in docs/results.md, session 13). Where some grasp of
the object leaves a rotation free (``free_axis``), its link's pose is not fixed: nothing is
said about the future grippers then.

Not covered (stated, not guessed): the other links of the arm (their path depends on the arm's
redundancy and IK branch), goals given by a ``region`` only, objects on free joints (no fixed
path), and a handover to another grasp while the object is held (the holding gripper's link
is swept to the goal).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin

from ...viz.replay_scene import Body
from ...world.transforms import se3

if TYPE_CHECKING:
    from ...env.task_env import TaskEnv

STEP_RAD = 0.01
"""Largest sampling step along a revolute path (rad)."""
STEP_M = 0.005
"""Largest sampling step along a prismatic path (m)."""
MAX_SAMPLES = 4000
GN_ITERS = 20
GN_TOL = 1e-6
"""Gauss–Newton iterations per traced sample, and the row tolerance (m or rad)."""

Swept = list[tuple[Body, pin.SE3]]
"""Bodies with their poses relative to the object's joint frame."""


@dataclass
class ForcedPath:
    """One object's forced path: its coordinate index, joint and goal values."""

    obj: str
    index: int
    """Position of q_o in the world's q."""
    joint: int
    """World-model joint of the object."""
    revolute: bool
    bounded: bool
    goals: list[float]
    """q_o of each goal placement the condition allows (any of them reaches the goal)."""


def controller_bodies(env: TaskEnv) -> list[Body]:
    """The bodies the controllers keep clear, with their shapes (capsules for link meshes)."""
    w = env.compiled.world
    out = []
    for g in env.controller.collisions.geometry.geometryObjects:
        owner = w.geometry_owner.get(g.name)
        if owner is None:
            continue  # a run-time obstacle (none yet when a sphere is being placed)
        kind = "object" if owner in {o.name for o in w.task.objects} else (
            "obstacle" if owner in {o.name for o in w.task.obstacles} else "robot")
        out.append(Body(g.name, kind, g.geometry, None, np.ones(3), int(g.parentJoint),
                        pin.SE3(g.placement), w.moving_obstacles.get(g.name)))
    return out


def forced_paths(env: TaskEnv) -> list[ForcedPath]:
    """The 1-DOF objects whose goal condition names placements with a ``q``."""
    w = env.compiled.world
    task = w.task
    out = []
    for o in task.objects:
        if o.joint.type not in ("revolute", "prismatic") or o.name not in task.goal.mode:
            continue
        want = task.goal.mode[o.name]
        words = want if isinstance(want, list) else [want]
        goals = [float(o.placements[x].q[0]) for x in words
                 if x in o.placements and o.placements[x].q is not None]
        if not goals or len(goals) < len(words):
            continue  # some allowed goal state is not a fixed q (a grasp, 'held'): no fixed path
        i = w.index(o.name)
        c = w.coordinates[i]
        out.append(ForcedPath(o.name, i, int(w.model.getJointId(o.name)),
                              o.joint.type == "revolute", c.bounded, goals))
    return out


def _samples(a: float, b: float, step: float) -> np.ndarray:
    n = min(MAX_SAMPLES, max(2, math.ceil(abs(b - a) / step) + 1))
    return np.linspace(a, b, n)


def _routes(p: ForcedPath, q0: float, goal: float) -> list[np.ndarray]:
    """The q_o samples of each way from q0 to goal."""
    step = STEP_RAD if p.revolute else STEP_M
    if p.revolute and not p.bounded:
        d = (goal - q0) % (2 * math.pi)  # the arc going +, then the one going −
        return [_samples(q0, q0 + d, step), _samples(q0, q0 + d - 2 * math.pi, step)]
    return [_samples(q0, goal, step)]


def _swept(env: TaskEnv, p: ForcedPath, bodies: list[Body]) -> Swept:
    """Bodies on the path, each with its pose relative to the object's joint frame."""
    w = env.compiled.world
    model, data = w.model, w.model.createData()
    pin.forwardKinematics(model, data, np.asarray(env.state.q, dtype=float))
    o_inv = data.oMi[p.joint].inverse()
    out = [(b, b.placement) for b in bodies
           if b.shape is not None and b.joint == p.joint
           and w.geometry_owner.get(b.name) == p.obj]
    mode = env.compiled.graph.modes[env.state.mode]
    state = mode.state(p.obj)
    if isinstance(state, frozenset):  # held now: the rigidly grasping grippers' links follow
        for g in w.task.grasps:
            if g.label not in state or g.free_axis is not None:
                continue
            link_joint = int(model.frames[model.getFrameId(g.gripper)].parentJoint)
            rel = o_inv * data.oMi[link_joint]
            out += [(b, rel * b.placement) for b in bodies
                    if b.shape is not None and b.joint == link_joint and b.kind == "robot"]
    return out


def _future_grips(env: TaskEnv, p: ForcedPath, bodies: list[Body]) -> list[Swept]:
    """Where nothing holds the object now: for each grasp of it, the bodies of the gripper's
    link at that grasp (module docstring); empty where it is held, where some grasp of it is
    not rigid, or where a grasp's link has no bodies (then nothing is said)."""
    w = env.compiled.world
    model = w.model
    state = env.compiled.graph.modes[env.state.mode].state(p.obj)
    grasps = [g for g in w.task.grasps if g.object == p.obj]
    if isinstance(state, frozenset) or not grasps or any(g.free_axis for g in grasps):
        return []
    out = []
    for g in grasps:
        handle = model.frames[model.getFrameId(g.handle)]
        grip = model.frames[model.getFrameId(g.gripper)]
        if int(handle.parentJoint) != p.joint:
            return []
        rel = handle.placement * se3(g).inverse() * grip.placement.inverse()
        link = [(b, rel * b.placement) for b in bodies
                if b.shape is not None and b.joint == int(grip.parentJoint)
                and b.kind == "robot"]
        if not link:
            return []
        out.append(link)
    return out


def _route_blocked(model: pin.Model, data: pin.Data, q: np.ndarray, p: ForcedPath,
                   route: np.ndarray, swept: Swept, sphere: coal.Sphere,
                   tf: coal.Transform3s, clearance: float, grips: list[Swept] | None = None
                   ) -> bool:
    """Whether, at a sample of the path, a body on it comes closer than ``clearance`` (m),
    or every grasp's future gripper link does (``grips``)."""
    q = q.copy()
    req = coal.DistanceRequest()

    def near(bs: Swept, oj: pin.SE3) -> bool:
        return any(_gap(sphere, tf, b.shape, oj * rel, req) < clearance for b, rel in bs)

    for qo in route:
        q[p.index] = qo
        pin.forwardKinematics(model, data, q)
        oj = data.oMi[p.joint]
        if near(swept, oj) or (grips and all(near(g, oj) for g in grips)):
            return True
    return False


def _gap(sphere: coal.Sphere, tf: coal.Transform3s, shape: coal.CollisionGeometry,
         pose: pin.SE3, req: coal.DistanceRequest) -> float:
    """Distance (m) between the sphere at ``tf`` and ``shape`` at ``pose``."""
    return coal.distance(sphere, tf, shape, coal.Transform3s(pose.rotation, pose.translation),
                         req, coal.DistanceResult())


def trace(env: TaskEnv, p: ForcedPath, route: np.ndarray) -> list[np.ndarray] | None:
    """The whole configuration along ``route`` when the current mode pins it: None unless the
    mode's equality rows f_eq(q) = 0 leave one degree of freedom, q_o (rank of ∂f_eq/∂q
    without q_o's column = nq − 1: q_o fixes every other coordinate locally). Then each sample
    q_o' is followed by Gauss–Newton on the other coordinates from the previous sample
    (continuation: it stays on the current branch, which the robot cannot leave while the
    rows hold). Ends early where it stops converging (a singularity or the rows' end)."""
    w = env.compiled.world
    mode = env.state.mode
    fn = env.compiled.mode_function(mode)
    eq = env.controller.rows.position[mode].equality
    if not eq.any():
        return None
    q = np.asarray(env.state.q, dtype=float).copy()
    zero, t = np.zeros(w.nq), np.array([env.state.t])
    other = np.array([i for i in range(w.nq) if i != p.index])
    jac = np.array(fn.call_views(q, zero, t)[1])[eq][:, other]
    if np.linalg.matrix_rank(jac, tol=1e-6) < len(other):
        return None  # the mode leaves the robot free to move otherwise: not one fixed path
    out = []
    for qo in route:
        q[p.index] = qo
        for _ in range(GN_ITERS):
            f, jac = fn.call_views(q, zero, t)[:2]
            r = np.array(f).ravel()[eq]
            if np.abs(r).max() < GN_TOL:
                break
            q[other] -= np.linalg.lstsq(np.array(jac)[eq][:, other], r, rcond=None)[0]
        else:
            return out
        out.append(q.copy())
    return out


def _route_blocked_traced(model: pin.Model, data: pin.Data, qs: list[np.ndarray],
                          bodies: list[Body], sphere: coal.Sphere, tf: coal.Transform3s,
                          clearance: float) -> bool:
    req = coal.DistanceRequest()
    moving = [b for b in bodies if b.shape is not None and b.joint != 0
              and b.moving_frame is None]
    for q in qs:
        pin.forwardKinematics(model, data, q)
        if any(_gap(sphere, tf, b.shape, data.oMi[b.joint] * b.placement, req) < clearance
               for b in moving):
            return True
    return False


def path_blocked(env: TaskEnv, bodies: list[Body], sphere: coal.Sphere, centre: np.ndarray,
                 clearance: float) -> str | None:
    """The object whose forced path the sphere blocks (closer than ``clearance`` m to a body
    on it, on every way to every allowed goal), or None. Where the mode pins the whole
    configuration to q_o (``trace``), every moving body on the traced path counts; otherwise
    the object and the rigidly grasping links (``_swept``)."""
    w = env.compiled.world
    model, data = w.model, w.model.createData()
    now = np.asarray(env.state.q, dtype=float)
    tf = coal.Transform3s(np.eye(3), np.asarray(centre, dtype=float))
    for p in forced_paths(env):
        q0 = float(now[p.index])
        ways = [r for g in p.goals for r in _routes(p, q0, g)]
        traced = [trace(env, p, r) for r in ways]
        if all(x is not None for x in traced):
            if all(_route_blocked_traced(model, data, x, bodies, sphere, tf, clearance)
                   for x in traced if x is not None):
                return p.obj
            continue
        swept, grips = _swept(env, p, bodies), _future_grips(env, p, bodies)
        if (swept or grips) and all(_route_blocked(model, data, now, p, r, swept, sphere, tf,
                                                   clearance, grips) for r in ways):
            return p.obj
    return None
