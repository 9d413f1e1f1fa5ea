"""A 3D replay of one run as a single self-contained HTML file (meshcat's viewer, inlined).

``write_replay(path, compiled, record)`` draws every body of the task (robot links from the
URDF meshes, objects, obstacles, obstacles added at run time from the moment they appear),
the gripper frames and the moving frames as axes, animates the episode at ``fps`` frames per
second, and adds a timeline of the tracked mode, the running controller, the smallest
true-shape distance and the disturbances (``replay_page``).

Why meshcat: its viewer is one JavaScript file that ships inside the Python package (the
viewer pinocchio's ``MeshcatVisualizer`` uses), its scene protocol has mesh files (STL, DAE,
OBJ), primitives and keyframe animation, and a page built from it needs no server. Its own
``static_html()`` asks meshcat's ZMQ server for the page; we build the same page in-process
(``replay_meshcat.Recorder``), so nothing listens on a port. viser, the actively developed
alternative, plays recordings only through its client build served over HTTP, not from a
single file.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Literal

import numpy as np

from ..files import atomic_write_text
from . import replay_meshcat as rm
from .replay_page import page
from .replay_scene import Body, Poser, bodies, collision_bodies

if TYPE_CHECKING:
    from ..compiler import CompiledTask
    from .run_record import RunRecord

MAX_DIST_POINTS = 2000


def _added_bodies(world, record: RunRecord) -> tuple[list[Body], list[float]]:
    from ..sim.obstacles import parse_obstacle, with_obstacle

    out: list[Body] = []
    times: list[float] = []
    w = world
    for t, desc in record.added_obstacles:
        ob = parse_obstacle(desc)
        w = with_obstacle(w, ob)
        for b in collision_bodies(w):
            if w.geometry_owner.get(b.name) == ob.name:
                b.kind = "obstacle"
                out.append(b)
                times.append(t)
    return out, times


def _segments(times: np.ndarray, values: np.ndarray) -> dict[str, list]:
    """Change points of a piecewise-constant series."""
    if not len(values):
        return {"t": [], "v": []}
    keep = np.concatenate([[0], np.flatnonzero(np.diff(values)) + 1])
    return {"t": [float(times[k]) for k in keep], "v": [int(values[k]) for k in keep]}


def timeline(record: RunRecord, margin: float) -> dict:
    """The page's timeline data (JSON)."""
    dist = None
    if record.min_distance is not None and len(record.min_distance):
        step = max(1, math.ceil(len(record.t) / MAX_DIST_POINTS))
        d = record.min_distance[::step]
        finite = d[np.isfinite(d)]
        top = float(min(max(finite.max(), 2 * margin), 0.5)) if finite.size else 0.5
        dist = {"t": [float(x) for x in record.t[::step]],
                "d": [float(x) if np.isfinite(x) else None for x in d],
                "top": top, "margin": margin}
    dec_t = np.array([d.t for d in record.decisions])
    dec_a = np.array([d.action for d in record.decisions], dtype=int)
    verdict = (f"goal reached at {record.time_s:.1f} s" if record.success
               else f"goal NOT reached ({record.time_s:.1f} s)")
    return {"duration": float(record.t[-1]) if len(record.t) else 0.0,
            "modes": _segments(record.t, record.mode),
            "actions": _segments(dec_t, dec_a),
            "mode_labels": record.mode_labels, "action_labels": record.action_labels,
            "dist": dist, "verdict": verdict,
            "events": [{"t": e.t, "kind": e.kind, "text": e.text} for e in record.events]}


def replay_html(compiled: CompiledTask, record: RunRecord, *, fps: float = 25.0,
                meshes: Literal["collision", "visual"] = "collision",
                task_dir: Path | None = None) -> str:
    world = compiled.world
    base = bodies(world, meshes, task_dir)
    extra, appear = _added_bodies(world, record)
    body_list = base + extra
    poser = Poser(world)
    frames = [f"{r.name}/{g.name}" for r in world.task.robots for g in r.grippers]
    frames += poser.moving_frames()

    rec = rm.Recorder()
    vis = rm.Visualizer(window=rec)
    missing = rm.add_bodies(vis, body_list, added=[False] * len(base) + [True] * len(extra))
    rm.add_triads(vis, frames)

    duration = float(record.t[-1]) if len(record.t) else 0.0
    n_frames = max(1, math.floor(duration * fps + 1e-9) + 1)
    idx = np.minimum(np.searchsorted(record.t, np.arange(n_frames) / fps - 1e-9),
                     len(record.t) - 1)
    paths = [rm.node(b) for b in body_list] + [f"frames/{n}" for n in frames]
    poses = []
    for k in idx:
        q, t = record.q[k], float(record.t[k])
        poses.append(poser.poses(body_list, q, t) + [poser.frame_pose(n, q, t) for n in frames])
    for path, pose in zip(paths, poses[0], strict=True):
        vis[path].set_transform(pose)
    centres = np.array([p[:3, 3] for p in poses[0][:len(body_list)]])
    lo, hi = centres.min(axis=0), centres.max(axis=0)
    rm.set_view(vis, (lo + hi) / 2, float(np.linalg.norm(hi - lo) / 2) + 0.2)
    visible = {rm.node(b): [float(record.t[k]) >= t0 - 1e-9 for k in idx]
               for b, t0 in zip(extra, appear, strict=True)}
    anim = rm.animation(vis, paths, poses, fps, visible)
    vis.set_animation(anim, play=True, repetitions=1)
    data = timeline(record, compiled.task.collision.margin)
    if missing:
        data["events"].append({"t": 0.0, "kind": "note",
                               "text": f"not drawn: {', '.join(missing)}"})
    title = f"{record.task}: {data['verdict']}"
    return page(title, rec.commands, data)


def write_replay(path: str | Path, compiled: CompiledTask, record: RunRecord, **kw) -> Path:
    """Write the replay page atomically; returns its path."""
    path = Path(path)
    atomic_write_text(path, replay_html(compiled, record, **kw))
    return path
