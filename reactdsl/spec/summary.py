"""A short account of what a valid task declares: robots, joints kept, DoF of q."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .task import TaskSpec
from .urdf import read, resolve


@dataclass(frozen=True)
class RobotSummary:
    name: str
    urdf: str
    joints: list[str]
    base_dof: int

    @property
    def dof(self) -> int:
        return self.base_dof + len(self.joints)


@dataclass(frozen=True)
class TaskSummary:
    name: str
    robots: list[RobotSummary]
    object_dof: dict[str, int]
    placements: int
    grasps: int
    constraints: int
    loops: int

    @property
    def dof(self) -> int:
        """Length of q: every kept robot joint, mobile base coordinates and object DoF."""
        return sum(r.dof for r in self.robots) + sum(self.object_dof.values())


def summarize(task: TaskSpec, task_dir: Path) -> TaskSummary:
    """Count what ``task`` puts into q; ``task_dir`` anchors relative URDF paths."""
    robots = []
    for r in task.robots:
        info = read(resolve(r.urdf.package, r.urdf.path, task_dir))
        movable = info.movable_joints
        kept = [j for j in movable if j in r.joints.active] if r.joints.active is not None \
            else movable
        kept = [j for j in kept if j not in r.joints.locked]
        robots.append(RobotSummary(r.name, info.path.name, kept,
                                   3 if r.base.joint == "planar" else 0))
    return TaskSummary(
        name=task.name,
        robots=robots,
        object_dof={o.name: o.joint.dof for o in task.objects},
        placements=sum(len(o.placements) for o in task.objects),
        grasps=len(task.grasps),
        constraints=len(task.constraints),
        loops=len(task.loops),
    )
