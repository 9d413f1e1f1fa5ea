"""A plain-text account of a task's mode graph and kept joints, for ``reactdsl info``."""

from __future__ import annotations

from ..spec.summary import TaskSummary
from .modes import ModeGraph


def describe(graph: ModeGraph, summary: TaskSummary) -> str:
    """Kept joints per robot, then every mode (start and goal marked), then every transition
    as 'a <-> b' (transitions are undirected: pick and place, grasp and release)."""
    lines = ["joints kept in q:"]
    for r in summary.robots:
        base = "base_x, base_y, base_yaw, " if r.base_dof else ""
        lines.append(f"  {r.name}: {base}{', '.join(r.joints) or '(none)'}")
    lines.append(f"modes ({len(graph.modes)}):")
    goal = set(graph.goal)
    for m in graph.modes:
        marks = [w for w, on in (("start", m.index == graph.start), ("goal", m.index in goal))
                 if on]
        lines.append(f"  {m.index:3d}  {m.label}" + (f"  [{', '.join(marks)}]" if marks else ""))
    lines.append(f"transitions ({len(graph.transitions)}):")
    for a, b in graph.transitions:
        lines.append(f"  {graph.modes[a].label}  <->  {graph.modes[b].label}")
    return "\n".join(lines)
