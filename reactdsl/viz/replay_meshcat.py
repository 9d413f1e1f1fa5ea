"""The replay's scene as meshcat commands: shapes, materials, the camera and the animation.

meshcat's Python side lowers each command to a dict that its viewer (``main.min.js``, three.js
inside) decodes from MessagePack. Normally a ZMQ window sends them to meshcat's server; here a
recording window keeps the packed bytes in order, so the page can replay them without any
server (what meshcat's own ``static_html()`` does, minus the server round trip).

Scene tree: ``/meshcat/<kind>/<body name>`` carries the animated world pose; its children
hold the shape with a fixed local transform (mesh scale; meshcat cylinders lie along y, coal's
along z; a capsule is a cylinder and two spheres). The animation is one meshcat ``Animation``
sampled at ``fps`` frames per second (keys inside a run of identical poses are dropped);
bodies that appear at run time are hidden until then by a ``visible`` track.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence

import coal
import numpy as np
import umsgpack

with warnings.catch_warnings():  # its ZMQ server module, unused here, imports a deprecated API
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat.geometry as mg
    import meshcat.transformations as mtf
    from meshcat import Visualizer
    from meshcat.animation import Animation

from .replay_scene import COLOURS, Body

_RX90 = mtf.rotation_matrix(math.pi / 2, [1, 0, 0])
"""Turns meshcat's y-axis cylinder onto coal's z axis."""


class Recorder:
    """Stands in for meshcat's ZMQ window: keeps each command's MessagePack bytes in order."""

    def __init__(self) -> None:
        self.commands: list[bytes] = []

    def send(self, command) -> None:
        self.commands.append(umsgpack.packb(command.lower()))


def _parts(b: Body) -> list[tuple[object, np.ndarray]]:
    """(meshcat geometry, local 4×4 transform) pieces drawing one body; [] if unknown."""
    s = b.shape
    if b.mesh is not None and b.mesh.suffix.lower() in (".dae", ".obj") and b.kind == "robot" \
            and b.visual:
        # visual meshes keep their materials through three.js's own loaders
        load = mg.DaeMeshGeometry if b.mesh.suffix.lower() == ".dae" else mg.ObjMeshGeometry
        return [(load.from_file(str(b.mesh)), np.diag([*b.scale, 1.0]))]
    if isinstance(s, coal.Box):
        return [(mg.Box(2 * np.asarray(s.halfSide)), np.eye(4))]
    if isinstance(s, coal.Sphere):
        return [(mg.Sphere(s.radius), np.eye(4))]
    if isinstance(s, coal.Cylinder):
        return [(mg.Cylinder(2 * s.halfLength, s.radius), _RX90)]
    if isinstance(s, coal.Capsule):
        return [(mg.Cylinder(2 * s.halfLength, s.radius), _RX90),
                (mg.Sphere(s.radius), mtf.translation_matrix([0, 0, s.halfLength])),
                (mg.Sphere(s.radius), mtf.translation_matrix([0, 0, -s.halfLength]))]
    if isinstance(s, coal.BVHModelBase) and s.num_vertices:
        # the triangles pinocchio loaded (any format it reads; STL files often carry zero
        # normals, which three.js draws black: the viewer computes vertex normals here)
        v = np.asarray(s.vertices(), dtype=float)  # already scaled by the loader
        f = np.array([[t[0], t[1], t[2]] for t in (s.tri_indices(i) for i in range(s.num_tris))],
                     dtype=np.uint32)
        return [(mg.TriangularMeshGeometry(v, f), np.eye(4))]
    return []


def node(b: Body) -> str:
    return f"{b.kind}/{b.name}"


def add_bodies(vis: Visualizer, body_list: Sequence[Body], *, added: Sequence[bool] = ()
               ) -> list[str]:
    """Set every body's shape; returns the names of bodies that have nothing to draw."""
    missing = []
    for k, b in enumerate(body_list):
        extra = bool(added[k]) if k < len(added) else False
        colour = COLOURS["added" if extra else b.kind]
        opacity = 0.55 if b.kind == "obstacle" and not extra else 1.0
        parts = _parts(b)
        if not parts:
            missing.append(b.name)
        for i, (geom, local) in enumerate(parts):
            mat = mg.MeshLambertMaterial(color=colour, opacity=opacity)
            child = vis[node(b)][f"part{i}"]
            child.set_object(geom, mat)
            child.set_transform(local)
    return missing


def add_triads(vis: Visualizer, names: Sequence[str], scale: float = 0.08) -> None:
    for n in names:
        vis["frames"][n].set_object(mg.triad(scale))


def set_view(vis: Visualizer, centre: np.ndarray, radius: float) -> None:
    """A plain light background and a camera on the −y side, looking at ``centre``."""
    for key in ("top_color", "bottom_color"):
        vis["/Background"].set_property(key, [0.96, 0.96, 0.96])
    vis["/Grid"].set_property("visible", False)  # a 20 m grid that reads badly at this scale
    vis["/Cameras/default"].set_transform(mtf.translation_matrix(centre))
    d = np.array([0.55, -1.0, 0.6])
    d *= (1.3 * radius + 0.3) / np.linalg.norm(d)
    # the camera sits in meshcat's y-up 'rotated' frame: world (x, y, z) is (x, z, −y) there
    vis["/Cameras/default/rotated/<object>"].set_property("position",
                                                           [d[0], d[2], -d[1]])


def _keep(values: list[np.ndarray]) -> list[int]:
    """Frame indices worth a key: the ends and any frame that differs from a neighbour."""
    n = len(values)
    keep = []
    for k in range(n):
        if k in (0, n - 1) or not (np.array_equal(values[k], values[k - 1])
                                   and np.array_equal(values[k], values[k + 1])):
            keep.append(k)
    return keep


def animation(vis: Visualizer, paths: Sequence[str], poses: Sequence[Sequence[np.ndarray]],
              fps: float, visible: dict[str, list[bool]] | None = None) -> Animation:
    """``poses[k][j]``: pose of ``paths[j]`` at frame k; ``visible[path][k]`` where given."""
    anim = Animation(default_framerate=fps)
    for j, path in enumerate(paths):
        series = [np.round(p[j], 6) for p in poses]
        for k in _keep(series):
            with anim.at_frame(vis, k) as f:
                f[path].set_transform(series[k])
    for path, flags in (visible or {}).items():
        for k, on in enumerate(flags):
            if k in (0, len(flags) - 1) or on != flags[k - 1]:
                with anim.at_frame(vis, k) as f:
                    f[path].set_property("visible", "boolean", bool(on))
    return anim
