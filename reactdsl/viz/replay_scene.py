"""What a replay draws: every body of a world as a shape on a frame, and its pose at (q, t).

A ``Body`` is one geometry object: its shape (a mesh file or a primitive), where it hangs
(a pinocchio joint of the world model, or the world, possibly on a moving frame) and its
placement there. The world pose at (q, t) is

    ᵂT_body = ᵂT_joint(q) · ʲT_body                      (robot links, objects)
    ᵂT_body = ᵂT_frame(t) · ᵂT_frame(0)⁻¹ · ᵂT_body(0)   (obstacles on a moving frame)

with ᵂT_joint from pinocchio's forward kinematics (q is the world's flat q: every joint of
the world model has one coordinate). Meshes come from the URDFs: ``meshes="collision"`` uses
the world's own collision geometry (the shapes the controllers keep clear), ``"visual"``
reloads each robot's URDF visual meshes and hangs them on the same link frames.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import casadi as ca
import coal
import numpy as np
import pinocchio as pin

from ..world.assemble import World

Kind = Literal["robot", "object", "obstacle"]

COLOURS: dict[str, int] = {"robot": 0x5a7fb8, "object": 0xe8912a, "obstacle": 0xb04a3a,
                           "added": 0xc2339e}
"""RGB of each kind of body (run-time obstacles: ``added``)."""


@dataclass
class Body:
    name: str
    """Geometry object name ('arm/wrist_1_link_0', 'lever/geom0', 'wall/geom0')."""
    kind: Kind
    shape: coal.CollisionGeometry | None
    mesh: Path | None
    """Mesh file (STL, DAE or OBJ) when the shape comes from one."""
    scale: np.ndarray
    joint: int
    """World-model joint the body hangs on (0: the world)."""
    placement: pin.SE3
    """Pose in the joint's frame (for joint 0: the world pose at t = 0)."""
    moving_frame: str | None = None
    visual: bool = False
    """From the URDF's visual geometry (drawn from the mesh file as is)."""


def _kind(world: World, owner: str) -> Kind:
    if owner in {o.name for o in world.task.objects}:
        return "object"
    if owner in {o.name for o in world.task.obstacles}:
        return "obstacle"
    return "robot"


def _mesh_path(g: pin.GeometryObject) -> Path | None:
    p = Path(g.meshPath) if g.meshPath else None
    return p if p is not None and p.is_file() else None


def collision_bodies(world: World) -> list[Body]:
    out = []
    for g in world.geometry.geometryObjects:
        owner = world.geometry_owner.get(g.name, "")
        out.append(Body(g.name, _kind(world, owner), g.geometry, _mesh_path(g),
                        np.asarray(g.meshScale, dtype=float).copy(), int(g.parentJoint),
                        pin.SE3(g.placement), world.moving_obstacles.get(g.name)))
    return out


def visual_bodies(world: World, task_dir: Path) -> list[Body]:
    """Robot links from the URDFs' visual meshes; objects and obstacles as in the world."""
    from ..spec.urdf import resolve, share_roots

    dirs = [str(p) for p in share_roots()] + [str(task_dir)]
    out = [b for b in collision_bodies(world) if b.kind != "robot"]
    for r in world.task.robots:
        path = resolve(r.urdf.package, r.urdf.path, task_dir)
        model = pin.buildModelFromUrdf(str(path))
        geom = pin.buildGeomFromUrdf(model, str(path), pin.VISUAL, package_dirs=dirs)
        for g in geom.geometryObjects:
            link = f"{r.name}/{model.frames[g.parentFrame].name}"
            if not world.model.existFrame(link):
                continue  # a link the task does not load (none today; kept safe)
            wf = world.model.frames[world.model.getFrameId(link)]
            # placement relative to the link frame, then onto the world's copy of that frame
            local = model.frames[g.parentFrame].placement.inverse() * g.placement
            out.append(Body(f"{r.name}/{g.name}", "robot", g.geometry, _mesh_path(g),
                            np.asarray(g.meshScale, dtype=float).copy(), int(wf.parentJoint),
                            wf.placement * local, visual=True))
    return out


def bodies(world: World, meshes: Literal["collision", "visual"] = "collision",
           task_dir: Path | None = None) -> list[Body]:
    if meshes == "visual":
        return visual_bodies(world, task_dir or Path.cwd())
    if meshes != "collision":
        raise ValueError(f"meshes must be 'collision' or 'visual', not {meshes!r}")
    return collision_bodies(world)


class Poser:
    """World poses (4×4 homogeneous matrices, m) of bodies at (q, t)."""

    def __init__(self, world: World):
        self.world = world
        self.data = world.model.createData()
        self._frame0: dict[str, pin.SE3] = {}
        self._fns: dict[str, ca.Function] = {}

    def _frame(self, name: str, t: float) -> pin.SE3:
        fn = self._fns.get(name)
        if fn is None:  # FrameTree.pose_at builds a CasADi function per call: cache one
            ts = ca.SX.sym("t")
            fn = self._fns[name] = ca.Function("pose", [ts], list(
                self.world.frames.world_pose(name, ts)))
        p, r = fn(t)
        return pin.SE3(np.asarray(r), np.asarray(p).reshape(3))

    def moving_frames(self) -> list[str]:
        return self.world.frames.moving()

    def poses(self, body_list: list[Body], q: np.ndarray, t: float) -> list[np.ndarray]:
        pin.forwardKinematics(self.world.model, self.data, np.asarray(q, dtype=float))
        out = []
        for b in body_list:
            if b.moving_frame is not None:
                f0 = self._frame0.setdefault(b.moving_frame, self._frame(b.moving_frame, 0.0))
                pose = self._frame(b.moving_frame, t) * f0.inverse() * b.placement
            elif b.joint == 0:
                pose = b.placement
            else:
                pose = self.data.oMi[b.joint] * b.placement
            out.append(pose.homogeneous)
        return out

    def frame_pose(self, name: str, q: np.ndarray, t: float) -> np.ndarray:
        """Pose of a world-model frame ('arm/hand') or of a moving frame at (q, t)."""
        model = self.world.model
        if model.existFrame(name):
            pin.forwardKinematics(model, self.data, np.asarray(q, dtype=float))
            return pin.updateFramePlacement(model, self.data, model.getFrameId(name)).homogeneous
        return self._frame(name, t).homogeneous
