"""One robot as a pinocchio model: its URDF, joints kept, limits and names prefixed.

Names become ``robot/joint`` and ``robot/link`` so several copies of one URDF can share a
world. Continuous joints are rewritten to unbounded revolute joints (see ``coordinates``).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..spec.robot import Robot
from ..spec.urdf import read, resolve

UNBOUNDED = 1e4
"""Finite stand-in for ±∞ in pinocchio's limits of continuous joints (rad)."""


@dataclass
class RobotModel:
    name: str
    model: pin.Model
    geometry: pin.GeometryModel
    continuous: set[str]
    urdf: Path


def _revolute_xml(path: Path) -> tuple[str, set[str]]:
    """URDF text with continuous joints as revolute joints with huge limits."""
    root = ET.parse(path).getroot()
    continuous: set[str] = set()
    for j in root.findall("joint"):
        if j.get("type") == "continuous":
            j.set("type", "revolute")
            lim = j.find("limit")
            if lim is None:
                lim = ET.SubElement(j, "limit", {"effort": "0", "velocity": "0"})
            lim.set("lower", str(-UNBOUNDED))
            lim.set("upper", str(UNBOUNDED))
            continuous.add(j.get("name", ""))
    return ET.tostring(root, encoding="unicode"), continuous


def _prefix(model: pin.Model, geometry: pin.GeometryModel, prefix: str) -> None:
    for i in range(1, model.njoints):
        model.names[i] = f"{prefix}/{model.names[i]}"
    for k in range(1, len(model.frames)):
        f = model.frames[k]
        f.name = f"{prefix}/{f.name}"
        model.frames[k] = f
    for g in geometry.geometryObjects:
        g.name = f"{prefix}/{g.name}"


def load_robot(robot: Robot, task_dir: Path, package_dirs: list[str]) -> RobotModel:
    """Build the reduced, prefixed model of one robot (base pose is applied by the caller)."""
    path = resolve(robot.urdf.package, robot.urdf.path, task_dir)
    xml, continuous = _revolute_xml(path)
    model = pin.buildModelFromXML(xml)
    geometry = pin.buildGeomFromUrdfString(model, xml, pin.COLLISION, package_dirs=package_dirs)
    movable = read(path).movable_joints
    keep = set(robot.joints.active if robot.joints.active is not None else movable)
    keep -= set(robot.joints.locked)
    q_ref = pin.neutral(model)
    lock = []
    for name in movable:
        jid = model.getJointId(name)
        if name in robot.joints.locked:
            q_ref[model.joints[jid].idx_q] = robot.joints.locked[name]
        if name not in keep:
            lock.append(jid)
    if lock:
        model, geometry = pin.buildReducedModel(model, geometry, lock, q_ref)
    for i in range(1, model.njoints):
        if model.joints[i].nq != 1:
            raise ValueError(f"robot '{robot.name}': joint '{model.names[i]}' has "
                             f"{model.joints[i].nq} coordinates; only one-DoF joints are supported")
    _prefix(model, geometry, robot.name)
    return RobotModel(robot.name, model, geometry, {f"{robot.name}/{c}" for c in continuous}, path)


def limits_of(robot: Robot, model: pin.Model, joint: str, continuous: bool
              ) -> tuple[float, float, float, float]:
    """(lower, upper, velocity, acceleration) of one robot joint after the task's overrides."""
    jid = model.getJointId(joint)
    iq, iv = model.joints[jid].idx_q, model.joints[jid].idx_v
    lower, upper = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
    if continuous:
        lower, upper = -math.inf, math.inf
    velocity = float(model.velocityLimit[iv]) or math.inf
    acceleration = math.inf
    short = joint.split("/", 1)[1]
    for lim in (robot.joints.limits, robot.joints.overrides.get(short)):
        if lim is None:
            continue
        if lim.position is not None:
            lower, upper = lim.position
        if lim.velocity is not None:
            velocity = lim.velocity
        if lim.acceleration is not None:
            acceleration = lim.acceleration
    if not math.isfinite(velocity):
        velocity = 1.0
    if not math.isfinite(acceleration):  # unreachable: DefaultJointLimits sets it
        acceleration = robot.joints.limits.acceleration
    return lower, upper, velocity, acceleration


def with_limits(model: pin.Model, jid: int, lower: float, upper: float, velocity: float) -> None:
    """Write limits into pinocchio's arrays (±∞ become ±UNBOUNDED)."""
    iq, iv = model.joints[jid].idx_q, model.joints[jid].idx_v
    lo = np.array(model.lowerPositionLimit)
    hi = np.array(model.upperPositionLimit)
    vel = np.array(model.velocityLimit)
    lo[iq] = max(lower, -UNBOUNDED)
    hi[iq] = min(upper, UNBOUNDED)
    vel[iv] = velocity
    model.lowerPositionLimit, model.upperPositionLimit, model.velocityLimit = lo, hi, vel
    if hasattr(model, "upperVelocityLimit"):  # pinocchio ≥ 4 keeps signed bounds too
        model.upperVelocityLimit = vel.copy()
        model.lowerVelocityLimit = -vel
