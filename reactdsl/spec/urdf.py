"""Finding URDF files and reading the names and limits they declare.

Only the XML is read here (joints, links, limits), which is enough to check a task file's
references without building a kinematic model. ``package: NAME`` resolves to NAME's share
folder: a cmeel prefix in site-packages (where example-robot-data installs), the
environment's ``share`` folder, or a folder listed in ``REACTDSL_PACKAGE_PATH`` (os.pathsep
separated folders that contain packages).
"""

from __future__ import annotations

import functools
import math
import os
import site
import sys
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ReactdslError

MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    type: str
    parent: str
    child: str
    lower: float
    upper: float
    velocity: float | None

    @property
    def movable(self) -> bool:
        return self.type in MOVABLE


@dataclass
class UrdfInfo:
    path: Path
    name: str
    links: list[str] = field(default_factory=list)
    joints: dict[str, UrdfJoint] = field(default_factory=dict)

    @property
    def movable_joints(self) -> list[str]:
        return [n for n, j in self.joints.items() if j.movable]

    @property
    def root_link(self) -> str:
        children = {j.child for j in self.joints.values()}
        roots = [link for link in self.links if link not in children]
        return roots[0] if roots else (self.links[0] if self.links else "")


class UrdfError(ReactdslError):
    """A URDF that cannot be found or read; the message says why and ``field`` names the
    task-file field at fault ('package' or 'path')."""

    def __init__(self, message: str, field: str = "path"):
        super().__init__(message)
        self.field = field


def share_roots() -> list[Path]:
    """Folders that contain packages, in search order."""
    roots: list[Path] = []
    for entry in os.environ.get("REACTDSL_PACKAGE_PATH", "").split(os.pathsep):
        if entry:
            roots.append(Path(entry))
    site_dirs = [*site.getsitepackages(), site.getusersitepackages(), *sys.path]
    for d in site_dirs:
        p = Path(d) / "cmeel.prefix" / "share"
        if p.is_dir() and p not in roots:
            roots.append(p)
    p = Path(sys.prefix) / "share"
    if p.is_dir():
        roots.append(p)
    return roots


def package_dir(package: str) -> Path:
    """The share folder of ``package``; raise UrdfError naming where it looked."""
    import difflib

    roots = share_roots()
    for root in roots:
        if (root / package).is_dir():
            return root / package
    known: set[str] = set()
    for root in roots:
        try:
            known.update(p.name for p in root.iterdir() if p.is_dir())
        except OSError:
            continue
    close = difflib.get_close_matches(package, sorted(known), n=1, cutoff=0.8)
    if close:
        raise UrdfError(f"package '{package}' not found; did you mean '{close[0]}'?", "package")
    looked = ", ".join(str(r) for r in roots) or "no package folders"
    hint = " (pip install example-robot-data)" if package == "example-robot-data" else ""
    raise UrdfError(f"package '{package}' not found{hint}; looked in {looked} (add folders "
                    "with REACTDSL_PACKAGE_PATH)", "package")


def resolve(package: str | None, path: str, task_dir: Path) -> Path:
    """Absolute path of a URDF given by package + path, or by a path relative to the task."""
    base = package_dir(package) if package else task_dir
    try:
        full = (base / path).resolve()
        found = full.is_file()
    except (OSError, ValueError, RuntimeError):
        found = False
    if not found:
        where = f"package '{package}'" if package else "the task file's folder"
        near = near_file(base, path)
        hint = f"; did you mean '{near}'?" if near else ""
        raise UrdfError(f"URDF file '{path}' not found in {where}{hint}")
    return full


def near_file(base: Path, path: str) -> str | None:
    """``path`` with each missing part replaced by its closest sibling, if that names a file:
    'robots/ur5_description/urdf/ur5_robt.urdf' -> 'robots/ur_description/urdf/ur5_robot.urdf'."""
    import difflib

    parts = Path(path).parts
    if not parts or Path(path).is_absolute():
        return None
    cur = base
    fixed: list[str] = []
    for part in parts:
        try:
            if part in ("..", ".") or (cur / part).exists():
                fixed.append(part)
                cur = cur / part
                continue
            names = sorted(p.name for p in cur.iterdir())
        except (OSError, ValueError):
            return None
        close = difflib.get_close_matches(part, names, n=1, cutoff=0.6)
        if not close:
            return None
        fixed.append(close[0])
        cur = cur / close[0]
    return "/".join(fixed) if cur.is_file() and fixed != list(parts) else None


def _float(value: str | None, default: float) -> float:
    try:
        return float(value) if value is not None else default
    except ValueError:
        return default


@functools.lru_cache(maxsize=32)
def _read(path: Path, mtime_ns: int) -> UrdfInfo:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise UrdfError(f"URDF '{path.name}' is not valid XML: {exc}") from None
    except OSError as exc:
        raise UrdfError(f"cannot read URDF '{path}': {exc.strerror}") from None
    if root.tag != "robot":
        raise UrdfError(f"'{path.name}' is not a URDF: its root element is <{root.tag}>, "
                        "not <robot>")
    info = UrdfInfo(path=path, name=root.get("name", path.stem))
    info.links = [link.get("name", "") for link in root.findall("link")]
    for j in root.findall("joint"):
        kind = j.get("type", "fixed")
        lim = j.find("limit")
        lower, upper = (-math.pi, math.pi) if kind == "continuous" else (0.0, 0.0)
        velocity = None
        if lim is not None and kind != "continuous":
            lower, upper = _float(lim.get("lower"), 0.0), _float(lim.get("upper"), 0.0)
        if lim is not None:
            velocity = _float(lim.get("velocity"), 0.0) or None
        parent, child = j.find("parent"), j.find("child")
        info.joints[j.get("name", "")] = UrdfJoint(
            name=j.get("name", ""),
            type=kind,
            parent=parent.get("link", "") if parent is not None else "",
            child=child.get("link", "") if child is not None else "",
            lower=lower,
            upper=upper,
            velocity=velocity,
        )
    return info


def read(path: Path) -> UrdfInfo:
    """Names and limits declared in a URDF (cached while the file is unchanged)."""
    try:
        mtime = path.stat().st_mtime_ns
    except OSError as exc:
        raise UrdfError(f"cannot read URDF '{path}': {exc.strerror}") from None
    return _read(path, mtime)
