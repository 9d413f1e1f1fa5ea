"""World assembly: one pinocchio model and one coal geometry model for a whole task.

Robots are appended at their base poses (a planar base adds joints x, y, yaw in front of the
root link), objects become joints of their declared type under their parent frame, and
obstacles become geometry on the world. Frame names:

- ``robot/link`` (URDF links, BODY frames), ``robot/joint`` (JOINT frames),
- ``robot/gripper`` (gripper tool frames), ``object`` (object body), ``object/handle``,
- a static named frame by its name; moving frames live in ``FrameTree`` (they depend on t).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from ..errors import ReactdslError
from ..spec.objects import FREE_COORDINATES, ObjectSpec
from ..spec.robot import PlanarLimits
from ..spec.task import TaskSpec
from ..spec.urdf import share_roots
from .coordinates import Coordinate
from .moving_frames import FrameTree
from .robots import limits_of, load_robot, with_limits
from .transforms import se3

FREE_AXES = tuple(zip(FREE_COORDINATES, (pin.JointModelPX, pin.JointModelPY, pin.JointModelPZ,
                                          pin.JointModelRZ, pin.JointModelRY, pin.JointModelRX),
                      strict=True))
"""Free objects: translation, then R = Rz(yaw) Ry(pitch) Rx(roll) as a chain of joints."""


class AssemblyError(ReactdslError):
    """The task cannot be turned into a world model; the message says why."""


@dataclass
class World:
    """The whole task as one kinematic tree plus geometry; q is ``coordinates``."""

    task: TaskSpec
    model: pin.Model
    geometry: pin.GeometryModel
    coordinates: list[Coordinate]
    frames: FrameTree
    geometry_owner: dict[str, str] = field(default_factory=dict)
    """Geometry object name -> body name (robot link 'robot/link', object, obstacle)."""
    moving_obstacles: dict[str, str] = field(default_factory=dict)
    """Obstacle geometry name -> moving frame it is attached to."""

    @property
    def nq(self) -> int:
        return len(self.coordinates)

    def index(self, name: str) -> int:
        """Position in q of a coordinate ('robot/joint', 'object' or 'object/x')."""
        for i, c in enumerate(self.coordinates):
            if c.name == name:
                return i
        raise KeyError(name)

    def frame_id(self, ref: str) -> int:
        """pinocchio frame id of a reference; 'world' is the universe frame."""
        if ref == "world":
            return 0
        if not self.model.existFrame(ref):
            raise KeyError(ref)
        return self.model.getFrameId(ref)

    def neutral(self) -> np.ndarray:
        """A configuration inside every finite limit (midpoints; 0 where unbounded)."""
        q = np.zeros(self.nq)
        for i, c in enumerate(self.coordinates):
            if c.bounded:
                q[i] = 0.0 if c.lower <= 0.0 <= c.upper else 0.5 * (c.lower + c.upper)
        return q


def _add_frame(model: pin.Model, name: str, joint: int, placement: pin.SE3) -> int:
    parent_frame = model.getFrameId(model.names[joint], pin.JOINT) if joint else 0
    return model.addFrame(pin.Frame(name, joint, parent_frame, placement, pin.OP_FRAME))


def _shape(g) -> coal.CollisionGeometry:
    if g.box is not None:
        return coal.Box(*g.box)
    if g.sphere is not None:
        return coal.Sphere(g.sphere)
    if g.cylinder is not None:
        return coal.Cylinder(*g.cylinder)
    if g.capsule is not None:
        return coal.Capsule(*g.capsule)
    raise AssemblyError("mesh geometry on objects and obstacles is not supported yet")


def _static_pose(frames: FrameTree, name: str, what: str) -> pin.SE3:
    if frames.moves(name):
        raise AssemblyError(f"{what} is attached to the moving frame '{name}'; attach it to a "
                            "static frame (objects ride moving frames through surface placements)")
    p, r = frames.pose_at(name, 0.0)
    return pin.SE3(r, p)


class _Builder:
    def __init__(self, task: TaskSpec, task_dir: Path):
        self.task = task
        self.dir = task_dir
        self.model = pin.Model()
        self.model.name = task.name
        self.geometry = pin.GeometryModel()
        self.frames = FrameTree.from_specs(task.frames)
        self.coords: dict[int, Coordinate] = {}
        self.owner: dict[str, str] = {}
        self.moving_obstacles: dict[str, str] = {}

    def joint(self, parent: int, jm, placement: pin.SE3, coord: Coordinate) -> int:
        jid = self.model.addJoint(parent, jm, placement, coord.name)
        self.model.appendBodyToJoint(jid, pin.Inertia.Zero(), pin.SE3.Identity())
        with_limits(self.model, jid, coord.lower, coord.upper, coord.velocity)
        self.coords[jid] = coord
        return jid

    def robots(self) -> None:
        dirs = [str(p) for p in share_roots()] + [str(self.dir)]
        for r in self.task.robots:
            rm = load_robot(r, self.dir, dirs)
            base = se3(r.base)
            frame = 0
            if r.base.joint == "planar":
                lim = r.base.limits
                lim = lim or PlanarLimits()
                parent = 0
                # an unbounded yaw is an angle like a continuous joint's (Coordinate.wraps)
                yaw = lim.yaw or (-math.inf, math.inf)
                for axis, jm, rng, placement in (("x", pin.JointModelPX(), lim.x, base),
                                                 ("y", pin.JointModelPY(), lim.y, None),
                                                 ("yaw", pin.JointModelRZ(), yaw, None)):
                    kind = "prismatic" if axis != "yaw" else \
                        "revolute" if lim.yaw is not None else "continuous"
                    parent = self.joint(parent, jm, placement or pin.SE3.Identity(), Coordinate(
                        f"{r.name}/base_{axis}", "base", r.name, kind,
                        rng[0], rng[1], lim.velocity, lim.acceleration))
                frame = _add_frame(self.model, f"{r.name}/base", parent, pin.SE3.Identity())
                base = pin.SE3.Identity()
            offset = self.model.njoints
            self.model, self.geometry = pin.appendModel(self.model, rm.model, self.geometry,
                                                        rm.geometry, frame, base)
            for jid in range(offset, self.model.njoints):
                name = self.model.names[jid]
                cont = name in rm.continuous
                lower, upper, vel, acc = limits_of(r, self.model, name, cont)
                with_limits(self.model, jid, lower, upper, vel)
                kind = "continuous" if cont else "prismatic" if "Prismatic" in \
                    self.model.joints[jid].shortname() or self.model.joints[jid].shortname() \
                    .startswith("JointModelP") else "revolute"
                self.coords[jid] = Coordinate(name, "robot", r.name, kind, lower, upper, vel, acc)
            for g in r.grippers:
                link = f"{r.name}/{g.frame}"
                fid = self.model.getFrameId(link)
                f = self.model.frames[fid]
                _add_frame(self.model, f"{r.name}/{g.name}", f.parentJoint, f.placement * se3(g))

    def static_frames(self) -> None:
        for f in self.task.frames:
            if not self.frames.moves(f.name) and self.frames.carrier(f.name) is None:
                _add_frame(self.model, f.name, 0, _static_pose(self.frames, f.name, "frame"))

    def link_frames(self) -> None:
        """Frames fixed on robot links (parents first): pinocchio frames on the link's joint."""
        todo = [f for f in self.task.frames if self.frames.carrier(f.name) is not None]
        while todo:
            ready = [f for f in todo if self.model.existFrame(f.parent)]
            if not ready:
                raise AssemblyError(f"frame '{todo[0].name}': parent '{todo[0].parent}' is not "
                                    "a link or gripper of a robot")
            for f in ready:
                parent = self.model.frames[self.model.getFrameId(f.parent)]
                _add_frame(self.model, f.name, parent.parentJoint, parent.placement * se3(f))
            todo = [f for f in todo if f not in ready]

    def obj(self, o: ObjectSpec) -> None:
        j = o.joint
        placement = _static_pose(self.frames, j.parent, f"object '{o.name}'") * se3(j)
        acc = j.acceleration
        if j.type == "fixed":
            parent = 0
            body = placement
        elif j.type == "free":
            parent = 0
            for k, (axis, jm) in enumerate(FREE_AXES):
                kind = "revolute" if axis in ("roll", "pitch", "yaw") else "prismatic"
                parent = self.joint(parent, jm(), placement if k == 0 else pin.SE3.Identity(),
                                    Coordinate(f"{o.name}/{axis}", "object", o.name, kind,
                                               -math.inf, math.inf, j.velocity, acc))
            body = pin.SE3.Identity()
        else:
            axis = np.asarray(j.axis, dtype=float)
            axis /= np.linalg.norm(axis)
            jm = (pin.JointModelRevoluteUnaligned(axis) if j.type == "revolute"
                  else pin.JointModelPrismaticUnaligned(axis))
            lo, hi = j.limits if j.limits is not None else (-math.inf, math.inf)
            parent = self.joint(0, jm, placement, Coordinate(
                o.name, "object", o.name, j.type, lo, hi, j.velocity, acc))
            body = pin.SE3.Identity()
        fid = _add_frame(self.model, o.name, parent, body)
        for h in o.handles:
            _add_frame(self.model, f"{o.name}/{h.name}", parent, body * se3(h))
        for k, g in enumerate(o.geometry):
            name = f"{o.name}/geom{k}"
            self.geometry.addGeometryObject(
                pin.GeometryObject(name, parent, fid, body * se3(g), _shape(g)))
            self.owner[name] = o.name

    def obstacles(self) -> None:
        for ob in self.task.obstacles:
            if self.frames.moves(ob.parent):
                p, r = self.frames.pose_at(ob.parent, 0.0)
                base = pin.SE3(r, p)
            else:
                base = _static_pose(self.frames, ob.parent, f"obstacle '{ob.name}'")
            for k, g in enumerate(ob.geometry):
                name = f"{ob.name}/geom{k}"
                self.geometry.addGeometryObject(
                    pin.GeometryObject(name, 0, 0, base * se3(ob) * se3(g), _shape(g)))
                self.owner[name] = f"{ob.name}/{g.name}" if g.name else ob.name
                if self.frames.moves(ob.parent):
                    self.moving_obstacles[name] = ob.parent

    def build(self) -> World:
        self.static_frames()
        self.robots()
        self.link_frames()
        for o in self.task.objects:
            self.obj(o)
        self.obstacles()
        coords = [self.coords[j] for j in range(1, self.model.njoints)]
        for g in self.geometry.geometryObjects:
            self.owner.setdefault(g.name, self.model.frames[g.parentFrame].name)
        world = World(self.task, self.model, self.geometry, coords, self.frames,
                      self.owner, self.moving_obstacles)
        self._body_poses(world)
        return world

    def _body_poses(self, world: World) -> None:
        """Object and handle frames at the neutral configuration, for surfaces on objects."""
        names = [n for o in self.task.objects for n in (o.name, *(f"{o.name}/{h.name}"
                                                                   for h in o.handles))]
        if not names:
            return
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, world.neutral())
        for n in names:
            m = data.oMf[self.model.getFrameId(n)]
            self.frames.body_poses[n] = (m.translation.copy(), m.rotation.copy())


def assemble(task: TaskSpec, task_dir: Path) -> World:
    """The world of a validated task; ``task_dir`` anchors relative URDF and mesh paths."""
    return _Builder(task, task_dir).build()
