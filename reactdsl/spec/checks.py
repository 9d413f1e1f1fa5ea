"""Cross-reference checks run after the schema: every name a task file uses must exist.

Each check yields ``(path, message)`` with the field path of the offending value; the loader
turns paths into file positions. Unknown names get a "did you mean" suggestion.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

from .errors import PathT, did_you_mean
from .objects import FREE_COORDINATES, ObjectSpec
from .rules import GRASP_SET, HELD
from .task import TaskSpec
from .urdf import UrdfError, UrdfInfo, near_file, read, resolve

Issue = tuple[PathT, str]


@dataclass
class Names:
    """The task's namespaces, built once for all checks."""

    robots: dict[str, int] = field(default_factory=dict)
    objects: dict[str, ObjectSpec] = field(default_factory=dict)
    frames: set[str] = field(default_factory=set)
    obstacles: set[str] = field(default_factory=set)
    urdf: dict[str, UrdfInfo] = field(default_factory=dict)
    grippers: dict[str, set[str]] = field(default_factory=dict)
    grasps_of: dict[str, list[str]] = field(default_factory=dict)

    def states(self, obj: str, *, held: bool) -> set[str]:
        o = self.objects[obj]
        out = set(o.placements) | set(self.grasps_of.get(obj, []))
        return out | {HELD} if held else out


class Checker:
    def __init__(self, task: TaskSpec, task_dir: Path):
        self.t = task
        self.dir = task_dir
        self.n = Names()
        self.issues: list[Issue] = []
        self.moving: set[str] = set()
        self.carried: dict[str, str] = {}
        """Frames fixed on a robot link -> that 'robot/link' (or 'robot/gripper')."""

    def add(self, path: PathT, msg: str) -> None:
        self.issues.append((path, msg))

    def run(self) -> list[Issue]:
        for step in (self.names, self.robots, self.frames, self.objects, self.grasps,
                     self.obstacles, self.constraints, self.loops, self.collision,
                     self.rules, self.start_goal):
            step()
        return self.issues

    # names ---------------------------------------------------------------------------
    def names(self) -> None:
        seen: dict[str, str] = {}

        def claim(name: str, kind: str, path: PathT) -> None:
            if name == "world":
                self.add(path, "'world' is reserved for the world frame; choose another name")
            elif name in seen:
                self.add(path, f"duplicate name '{name}' (already used by {seen[name]})")
            else:
                seen[name] = kind

        for i, r in enumerate(self.t.robots):
            claim(r.name, "a robot", ("robots", i, "name"))
            self.n.robots[r.name] = i
        for i, f in enumerate(self.t.frames):
            claim(f.name, "a frame", ("frames", i, "name"))
            self.n.frames.add(f.name)
        for i, o in enumerate(self.t.objects):
            claim(o.name, "an object", ("objects", i, "name"))
            self.n.objects[o.name] = o
        for i, ob in enumerate(self.t.obstacles):
            claim(ob.name, "an obstacle", ("obstacles", i, "name"))
            self.n.obstacles.add(ob.name)

    def _unique(self, items: list, path: PathT, what: str) -> None:
        seen: set[str] = set()
        for i, item in enumerate(items):
            if item.name in seen:
                self.add((*path, i, "name"), f"duplicate {what} name '{item.name}'")
            seen.add(item.name)

    # robots --------------------------------------------------------------------------
    def robots(self) -> None:
        for i, r in enumerate(self.t.robots):
            p: PathT = ("robots", i)
            self._unique(r.grippers, (*p, "grippers"), "gripper")
            self.n.grippers[r.name] = {g.name for g in r.grippers}
            try:
                info = read(resolve(r.urdf.package, r.urdf.path, self.dir))
            except UrdfError as exc:
                self.add((*p, "urdf", exc.field), str(exc))
                continue
            self.n.urdf[r.name] = info
            for name, uj in info.joints.items():
                if uj.type in ("planar", "floating"):  # several coordinates: not expressible
                    self.add((*p, "urdf", "path"), f"joint '{name}' of {info.path.name} is "
                             f"{uj.type}; only revolute, continuous, prismatic and fixed joints "
                             f"are supported (for a mobile base use 'base: {{joint: planar}}')")
            movable = info.movable_joints
            j = r.joints
            for k, name in enumerate(j.active or []):
                if name in (j.active or [])[:k]:
                    self.add((*p, "joints", "active", k), f"joint '{name}' is listed twice")
                elif name not in info.joints:
                    self.add((*p, "joints", "active", k),
                             f"no joint '{name}' in {info.path.name}" + did_you_mean(name, movable))
                elif name not in movable:
                    self.add((*p, "joints", "active", k),
                             f"joint '{name}' is {info.joints[name].type}, not movable")
                elif name in j.locked:
                    self.add((*p, "joints", "active", k),
                             f"joint '{name}' is both active and locked")
            for section in ("locked", "overrides"):
                for name in getattr(j, section):
                    if name not in movable:
                        self.add((*p, "joints", section, name),
                                 f"no movable joint '{name}' in {info.path.name}"
                                 + did_you_mean(name, movable))
            for name, value in j.locked.items():
                uj = info.joints.get(name)
                inside = uj is None or uj.lower - 1e-9 <= value <= uj.upper + 1e-9
                if uj and uj.type != "continuous" and not inside:
                    self.add((*p, "joints", "locked", name),
                             f"{value} is outside the joint's limits [{uj.lower}, {uj.upper}]")
            for k, g in enumerate(r.grippers):
                if g.frame not in info.links:
                    self.add((*p, "grippers", k, "frame"),
                             f"no link '{g.frame}' in {info.path.name}"
                             + did_you_mean(g.frame, info.links))

    # frames --------------------------------------------------------------------------
    def _frame_parent(self, name: str, path: PathT, what: str = "") -> None:
        """A world frame: 'world' or a frame not fixed on a robot link; ``what`` names the
        entry for the message when the frame rides a robot."""
        if name != "world" and name not in self.n.frames:
            hint = ""
            if "/" in name or name in self.n.objects:
                hint = ("; objects and robot links cannot be used here, only 'world' and "
                        "frames from 'frames' that are not fixed on a robot")
            self.add(path, f"unknown frame '{name}'"
                     + (hint or did_you_mean(name, self.n.frames | {"world"})))
        elif name in self.carried and what:
            self.add(path, f"frame '{name}' is fixed on robot link '{self.carried[name]}'; "
                     f"{what} needs a frame in the world ('world' or a frame whose parents "
                     "are not robot links)")

    def frames(self) -> None:
        parents = {f.name: f.parent for f in self.t.frames if f.name != "world"}
        reported: set[str] = set()
        for i, f in enumerate(self.t.frames):
            if "/" in f.parent:
                self._link_parent(f.parent, ("frames", i, "parent"))
            else:
                self._frame_parent(f.parent, ("frames", i, "parent"))
            if f.name == "world" or f.name in reported:
                continue
            chain, cur = [f.name], f.parent
            while cur in parents and cur not in chain:
                chain.append(cur)
                cur = parents[cur]
            if cur == f.name:  # f lies on a cycle: report it once, at its first frame
                reported.update(chain)
                loop = " -> ".join([*chain, f.name])
                self.add(("frames", i, "parent"), f"frame parents form a cycle: {loop}")
        for f in self.t.frames:
            chain, cur = set(), f
            while cur is not None and cur.name not in chain:
                chain.add(cur.name)
                if cur.motion is not None and (cur.motion.linear or cur.motion.angular):
                    self.moving.add(f.name)
                    break
                cur = next((g for g in self.t.frames if g.name == cur.parent), None)
        for i, f in enumerate(self.t.frames):
            chain, cur = {f.name}, f.parent
            while cur in parents and cur not in chain:
                chain.add(cur)
                cur = parents[cur]
            if "/" not in cur:
                continue
            self.carried[f.name] = cur
            if f.motion is not None and (f.motion.linear or f.motion.angular):
                self.add(("frames", i, "motion"), f"frame '{f.name}' is fixed on robot link "
                         f"'{cur}' and moves with it; it cannot have a motion of its own")

    def _link_parent(self, ref: str, path: PathT) -> None:
        """A frame's parent with a '/': a link or gripper of a robot."""
        head = ref.split("/", 1)[0]
        if head in self.n.robots:
            self.ref(ref, path)
        elif head in self.n.objects:
            self.add(path, f"'{ref}' is on object '{head}'; frames can be fixed on robot links "
                     "and grippers only: give the object a handle there instead")
        else:
            self.add(path, f"'{ref}' is not a robot link or gripper; a frame's parent is "
                     "'world', another frame, or 'robot/link'"
                     + did_you_mean(head, self.n.robots))

    # objects -------------------------------------------------------------------------
    def objects(self) -> None:
        for i, o in enumerate(self.t.objects):
            p: PathT = ("objects", i)
            self._unique(o.handles, (*p, "handles"), "handle")
            self._meshes(o.geometry, (*p, "geometry"))
            self._frame_parent(o.joint.parent, (*p, "joint", "parent"), "an object's joint")
            if o.joint.parent in self.moving:
                self.add((*p, "joint", "parent"), f"frame '{o.joint.parent}' moves; attach the "
                         "object to a static frame and ride the moving one with a 'surface' "
                         "placement")
            dof = o.joint.dof
            if dof > 0 and not o.placements:
                self.add((*p, "placements"),
                         f"object '{o.name}' moves ({o.joint.type} joint) but has no placements; "
                         "give it at least one rest state")
            if dof == 0 and o.placements:
                self.add((*p, "placements"), "a fixed object cannot have placements")
            for name, pl in o.placements.items():
                pp: PathT = (*p, "placements", name)
                for k, ref in enumerate(pl.support):
                    self.body(ref, (*pp, "support", k))
                    self.whole_support(ref, (*pp, "support", k))
                if name == HELD:
                    self.add(pp, f"'{HELD}' is reserved for 'any grasp'; rename the placement")
                if pl.kind == "q":
                    if o.joint.type not in ("revolute", "prismatic"):
                        self.add((*pp, "q"), f"'q' placements are for revolute/prismatic objects;"
                                 f" a {o.joint.type} object uses 'pose' or 'surface'")
                    elif len(pl.q) != dof:
                        self.add((*pp, "q"), f"expected {dof} value(s), got {len(pl.q)}")
                    elif o.joint.limits is not None:
                        lo, hi = o.joint.limits
                        if not lo <= pl.q[0] <= hi:
                            self.add((*pp, "q", 0), f"{pl.q[0]} is outside the joint limits "
                                     f"[{lo}, {hi}]")
                elif o.joint.type != "free":
                    self.add((*pp, pl.kind), f"'{pl.kind}' placements are for free objects; "
                             f"a {o.joint.type} object uses 'q'")
                elif pl.kind == "surface":
                    self._surface(o.name, pl.surface, (*pp, "surface"))

    def _surface(self, obj: str, ref: str, path: PathT) -> None:
        """A surface: a world frame, another object, or a handle of another object."""
        head, _, tail = ref.partition("/")
        if head in self.n.robots:
            self.add(path, f"'{ref}' is on robot '{head}'; a surface is 'world', a frame in the "
                     "world, another object or 'object/handle'")
        elif head not in self.n.objects:
            self._frame_parent(ref, path, "a surface placement")
        elif head == obj:
            self.add(path, f"object '{obj}' cannot rest on itself")
        elif tail and tail not in {h.name for h in self.n.objects[head].handles}:
            handles = [h.name for h in self.n.objects[head].handles]
            self.add(path, f"object '{head}' has no handle '{tail}'" + did_you_mean(tail, handles))

    def grasps(self) -> None:
        labels: set[str] = set()
        for i, g in enumerate(self.t.grasps):
            p: PathT = ("grasps", i)
            for k, ref in enumerate(g.contacts):
                self.body(ref, (*p, "contacts", k))
            robot, grip = g.gripper.split("/", 1)
            if robot not in self.n.robots:
                self.add((*p, "gripper"), f"unknown robot '{robot}'"
                         + did_you_mean(robot, self.n.robots))
            elif grip not in self.n.grippers.get(robot, set()):
                self.add((*p, "gripper"), f"robot '{robot}' has no gripper '{grip}'"
                         + did_you_mean(grip, self.n.grippers[robot]))
            obj, handle = g.handle.split("/", 1)
            o = self.n.objects.get(obj)
            if o is None:
                self.add((*p, "handle"), f"unknown object '{obj}'"
                         + did_you_mean(obj, self.n.objects))
                continue
            if handle not in {h.name for h in o.handles}:
                self.add((*p, "handle"), f"object '{obj}' has no handle '{handle}'"
                         + did_you_mean(handle, [h.name for h in o.handles]))
            if o.joint.dof == 0:
                self.add((*p, "handle"), f"object '{obj}' is fixed and cannot be grasped")
            if g.label in labels:
                self.add((*p, "name" if g.name else "handle"), f"duplicate grasp '{g.label}'")
            elif g.label in o.placements:
                self.add((*p, "name"), f"grasp name '{g.label}' is also a placement of '{obj}'")
            labels.add(g.label)
            self.n.grasps_of.setdefault(obj, []).append(g.label)

    def _meshes(self, geometry: list, path: PathT) -> None:
        """Mesh files are relative to the task file and must exist."""
        for k, g in enumerate(geometry):
            if g.mesh is None:
                continue
            try:
                found = (self.dir / g.mesh.file).is_file()
            except (OSError, ValueError):
                found = False
            if not found:
                near = near_file(self.dir, g.mesh.file)
                self.add((*path, k, "mesh", "file"),
                         f"mesh file '{g.mesh.file}' not found in the task file's folder"
                         + (f"; did you mean '{near}'?" if near else ""))
            else:
                self.add((*path, k, "mesh"), "mesh geometry on objects and obstacles is not "
                         "supported yet; approximate it with box, sphere, cylinder or capsule "
                         "(robot links may use meshes in their URDF)")

    def obstacles(self) -> None:
        for i, ob in enumerate(self.t.obstacles):
            self._meshes(ob.geometry, ("obstacles", i, "geometry"))
            seen: set[str] = set()
            for k, g in enumerate(ob.geometry):
                if g.name in seen:
                    self.add(("obstacles", i, "geometry", k, "name"),
                             f"duplicate part name '{g.name}' in obstacle '{ob.name}'")
                if g.name:
                    seen.add(g.name)
            self._frame_parent(ob.parent, ("obstacles", i, "parent"), "an obstacle")

    # references ----------------------------------------------------------------------
    def ref(self, ref: str, path: PathT, *, whole_robot: bool = False, joint: bool = False
            ) -> None:
        """Check 'world', 'frame', 'object', 'obstacle', 'robot/link|gripper', 'object/handle'.

        With ``joint`` the reference names a joint: 'robot/joint' or a one-DoF object."""
        head, _, tail = ref.partition("/")
        if not tail:
            if joint:
                o = self.n.objects.get(ref)
                if o is None or o.joint.dof != 1:
                    one = [n for n, o in self.n.objects.items() if o.joint.dof == 1]
                    self.add(path, f"'{ref}' is not 'robot/joint' or a one-DoF object"
                             + did_you_mean(ref, one))
                return
            plain = {"world"} | self.n.frames | set(self.n.objects) | self.n.obstacles
            if whole_robot:
                plain |= set(self.n.robots)
            if ref not in plain:
                self.add(path, f"unknown frame '{ref}'" + did_you_mean(ref, plain))
            return
        if head in self.n.robots:
            info = self.n.urdf.get(head)
            if info is None:
                return  # the URDF problem is reported already
            if joint:
                names = info.movable_joints
                what = "joint"
            else:
                names = info.links + sorted(self.n.grippers.get(head, ()))
                what = "link or gripper"
            if tail not in names:
                self.add(path, f"robot '{head}' has no {what} '{tail}'"
                         + did_you_mean(tail, names))
            return
        if head in self.n.objects and not joint:
            handles = [h.name for h in self.n.objects[head].handles]
            if tail not in handles:
                self.add(path, f"object '{head}' has no handle '{tail}'"
                         + did_you_mean(tail, handles))
            return
        owners = set(self.n.robots) | (set() if joint else set(self.n.objects))
        self.add(path, f"unknown robot or object '{head}'" + did_you_mean(head, owners))

    def body(self, ref: str, path: PathT, *, robots: bool = True) -> None:
        """Check a collision body: a robot (all links), 'robot/link', an object, an obstacle."""
        head, _, tail = ref.partition("/")
        if tail and head in self.n.robots:
            info = self.n.urdf.get(head)
            if info is not None and tail not in info.links:
                self.add(path, f"robot '{head}' has no link '{tail}'"
                         + did_you_mean(tail, info.links))
            return
        obstacle = next((ob for ob in self.t.obstacles if ob.name == head), None)
        if tail and obstacle is not None:
            parts = [g.name for g in obstacle.geometry if g.name]
            if tail not in parts:
                self.add(path, f"obstacle '{head}' has no part named '{tail}'"
                         + (did_you_mean(tail, parts) if parts else
                            "; name one of its geometry entries ({name: ..., box: ...})"))
            return
        bodies = set(self.n.objects) | self.n.obstacles | (set(self.n.robots) if robots else set())
        if tail or ref not in bodies:
            what = "a robot, 'robot/link', an object or an obstacle" if robots else \
                "'robot/link', an object or an obstacle"
            self.add(path, f"'{ref}' is not a collision body ({what})"
                     + did_you_mean(ref, bodies))

    def whole_support(self, ref: str, path: PathT) -> None:
        """A support exempts the whole body it names from the object's collision rows, while
        placed and while carried: an obstacle of several primitives (a bin: floor and walls)
        or a whole robot would exempt far more than the contact the placement needs."""
        if ref in self.n.robots:
            self.add(path, f"'{ref}' is a whole robot: a support exempts every body it names "
                     f"from the object's collision rows, placed and carried; name the link "
                     f"the object rests on ('{ref}/<link>')")
            return
        obstacle = next((ob for ob in self.t.obstacles if ob.name == ref), None)
        unnamed = [g for g in obstacle.geometry if not g.name] if obstacle is not None else []
        if len(unnamed) > 1:
            self.add(path, f"obstacle '{ref}' has {len(unnamed)} unnamed geometry entries: a "
                     f"support exempts every one of them (walls included) from the object's "
                     f"collision rows, placed and carried; give the entry the object rests on "
                     f"a name ({{name: floor, box: ...}}) and write '{ref}/floor'")

    def coordinates(self) -> list[str]:
        """Names of the entries of q, as the world assembles them."""
        out: list[str] = []
        for r in self.t.robots:
            if r.base.joint == "planar":
                out += [f"{r.name}/base_{a}" for a in ("x", "y", "yaw")]
            info = self.n.urdf.get(r.name)
            if info is not None:
                active = r.joints.active
                out += [f"{r.name}/{j}" for j in info.movable_joints
                        if (active is None or j in active) and j not in r.joints.locked]
        for o in self.t.objects:
            if o.joint.type == "free":
                out += [f"{o.name}/{a}" for a in FREE_COORDINATES]
            elif o.joint.dof == 1:
                out.append(o.name)
        return out

    def body_refs(self, body, path: PathT) -> None:
        kind = body.kind
        c = body.body
        p: PathT = (*path, kind)
        if kind in ("position", "orientation", "relative_pose"):
            self.ref(c.frame, (*p, "frame"))
            self.ref(c.relative_to, (*p, "relative_to"))
        elif kind == "distance":
            self.ref(c.a, (*p, "a"))
            self.ref(c.b, (*p, "b"))
        elif kind == "pointing":
            self.ref(c.frame, (*p, "frame"))
            self.ref(c.target, (*p, "target"))
        elif kind == "joint_range":
            self.ref(c.joint, (*p, "joint"), joint=True)

    def when(self, w, path: PathT) -> None:
        if isinstance(w, list):
            for k, item in enumerate(w):
                self.when(item, (*path, k))
            return
        for key in ("holding", "not_holding"):
            for k, name in enumerate(getattr(w, key)):
                if name not in self.n.objects:
                    self.add((*path, key, k), f"unknown object '{name}'"
                             + did_you_mean(name, self.n.objects))
                elif not self.n.grasps_of.get(name):
                    self.add((*path, key, k), f"object '{name}' has no grasps, so it is never held")
        self.mode_map(w.mode, path + ("mode",), held=True, complete=False)

    def mode_map(self, mode: dict, path: PathT, *, held: bool, complete: bool) -> None:
        for obj, want in mode.items():
            if obj not in self.n.objects:
                self.add((*path, obj), f"unknown object '{obj}'"
                         + did_you_mean(obj, self.n.objects))
                continue
            options = want if isinstance(want, list) else [want]
            for k, state in enumerate(options):
                self.state(obj, state, (*path, obj, k) if isinstance(want, list)
                           else (*path, obj), held=held)
        if complete:
            for obj, o in self.n.objects.items():
                if o.joint.dof > 0 and obj not in mode:
                    states = ", ".join(sorted(self.n.states(obj, held=False)))
                    self.add(path, f"missing object '{obj}'; give its start state ({states})")

    def state(self, obj: str, state: str, path: PathT, *, held: bool) -> None:
        """One state word of a condition: a state of ``obj`` or, with '+', a grasp set."""
        if GRASP_SET not in state:
            states = self.n.states(obj, held=held)
            if state not in states:
                self.add(path, f"object '{obj}' has no state '{state}'"
                         + did_you_mean(state, states))
            return
        parts = state.split(GRASP_SET)
        grasps = {g.label: g for g in self.t.grasps if g.object == obj}
        bad = [p for p in parts if p not in grasps]
        if bad:
            self.add(path, f"'{bad[0]}' in '{state}' is not a grasp of object '{obj}'"
                     + did_you_mean(bad[0], grasps))
        elif len(set(parts)) != len(parts):
            self.add(path, f"'{state}' lists a grasp twice")
        elif len({grasps[p].gripper for p in parts}) != len(parts):
            self.add(path, f"the grasps in '{state}' share a gripper, so they never hold "
                     "together")
        elif len(parts) > self.n.objects[obj].max_grasps:
            self.add(path, f"'{state}' has {len(parts)} grasps but object '{obj}' is held by at "
                     f"most {self.n.objects[obj].max_grasps} (its max_grasps)")

    def constraints(self) -> None:
        self._unique(self.t.constraints, ("constraints",), "constraint")
        for i, c in enumerate(self.t.constraints):
            self.body_refs(c, ("constraints", i))
            if c.when is not None:
                self.when(c.when, ("constraints", i, "when"))

    def loops(self) -> None:
        for i, lp in enumerate(self.t.loops):
            self.ref(lp.a, ("loops", i, "a"))
            self.ref(lp.b, ("loops", i, "b"))
            if lp.a == lp.b:
                self.add(("loops", i, "b"), "a loop closes two different frames; a = b here")
                continue
            ba, bb = self.rigid_body(lp.a), self.rigid_body(lp.b)
            if ba is not None and ba == bb:
                self.add(("loops", i, "b"), f"'{lp.a}' and '{lp.b}' are both on {ba}, one rigid "
                         "body, so the loop is always closed or can never close; a loop joins "
                         "frames on two different bodies (two arms' tools, a link and a fixed "
                         "frame): remove it or move one end to another body")

    def rigid_body(self, ref: str, depth: int = 0) -> str | None:
        """The rigid body a reference is fixed on, described for messages ('the world', "link
        'wrist_3_link' of robot 'arm'", "object 'lever'", "moving frame 'belt'"); None when a
        name is unknown (reported elsewhere). Robot links joined by joints that are not in q
        (fixed, locked or inactive) are one body; a fixed robot base is the world."""
        if depth > 64:
            return None
        if ref == "world":
            return "the world"
        head, _, tail = ref.partition("/")
        frames = {f.name: f for f in self.t.frames}
        if not tail and ref in frames:
            f = frames[ref]
            if f.motion is not None and (f.motion.linear or f.motion.angular):
                return f"moving frame '{ref}'"
            return self.rigid_body(f.parent, depth + 1)
        obstacle = next((ob for ob in self.t.obstacles if ob.name == ref), None)
        if obstacle is not None:
            return self.rigid_body(obstacle.parent, depth + 1)
        if head in self.n.objects:
            o = self.n.objects[head]
            return f"object '{head}'" if o.joint.dof > 0 else self.rigid_body(o.joint.parent,
                                                                                depth + 1)
        r = next((r for r in self.t.robots if r.name == head), None)
        info = self.n.urdf.get(head)
        if r is None or info is None or not tail:
            return None
        link = next((g.frame for g in r.grippers if g.name == tail), tail)
        kept = {j.split("/", 1)[1] for j in self.coordinates() if j.startswith(f"{head}/")}
        by_child = {j.child: j for j in info.joints.values()}
        seen: set[str] = set()
        while link in by_child and link not in seen:
            seen.add(link)
            j = by_child[link]
            if j.name in kept:
                return f"link '{link}' of robot '{head}'"
            link = j.parent
        if r.base.joint == "planar":
            return f"link '{link}' of robot '{head}' (its mobile base)"
        return "the world"

    def collision(self) -> None:
        for key in ("exclude", "include"):
            for i, pair in enumerate(getattr(self.t.collision, key)):
                for k, ref in enumerate(pair):
                    self.body(ref, ("collision", key, i, k))

    def rules(self) -> None:
        for i, cond in enumerate(self.t.rules.forbid):
            self.mode_map(cond, ("rules", "forbid", i), held=True, complete=False)
        for obj, per in self.t.rules.take.items():
            p: PathT = ("rules", "take", obj)
            o = self.n.objects.get(obj)
            if o is None:
                self.add(p, f"unknown object '{obj}'" + did_you_mean(obj, self.n.objects))
                continue
            grasps = [g for g in self.t.grasps if g.object == obj]
            allowed = {g.label for g in grasps} | {g.gripper for g in grasps}
            for placement, who in per.items():
                if placement not in o.placements:
                    self.add((*p, placement), f"object '{obj}' has no placement '{placement}'"
                             + did_you_mean(placement, o.placements))
                for k, name in enumerate(who):
                    if name not in allowed:
                        self.add((*p, placement, k), f"'{name}' is neither a grasp of '{obj}' "
                                 "nor a gripper with one" + did_you_mean(name, allowed))

    def start_goal(self) -> None:
        self.mode_map(self.t.start.mode, ("start", "mode"), held=False, complete=True)
        coords = self.coordinates()
        robots_ok = all(r.name in self.n.urdf for r in self.t.robots)
        for key in self.t.start.q:
            if robots_ok and key not in coords:
                self.add(("start", "q", key), f"'{key}' is not a coordinate of q"
                         + did_you_mean(key, coords))
        self.mode_map(self.t.goal.mode, ("goal", "mode"), held=True, complete=False)
        for i, body in enumerate(self.t.goal.region):
            self.body_refs(body, ("goal", "region", i))


def check(task: TaskSpec, task_dir: Path) -> Iterator[Issue]:
    """All cross-reference problems of a schema-valid task."""
    yield from Checker(task, task_dir).run()
