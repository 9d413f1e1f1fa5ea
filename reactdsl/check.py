"""Geometric diagnosis of a compiled task: can each mode be sampled, and what blocks it?

Per mode, ``sim.random_states.StateSampler`` draws random configurations and projects them
onto the mode's constraints; a candidate that meets the constraints and the joint limits is
*feasible*, and it is *accepted* when every body pair the mode checks keeps distance ≥
``collision.margin`` (measured on the links' convex hulls, as the start sampler does). For
every feasible candidate that is rejected the pairs below the margin are tallied, so the
report names what blocks a mode (a box that starts inside a wall) instead of a bare
``NoValidState``. Tallies are also gathered per object state (a placement, a grasp) over the
modes that contain it; a grasp whose object collides with links of the gripper's own robot
has its approach blocked by the gripper's own collision bodies (a safety box in the URDF).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .compiler import CompiledTask
from .graph.checks import check_loops
from .sim.random_states import StateSampler
from .sim.safety import all_pairs

Pair = tuple[str, str]


@dataclass
class ModeReport:
    index: int
    label: str
    tries: int = 0
    accepted: int = 0
    feasible: int = 0
    """Collision checks of candidates that met the constraints and limits; a repaired try
    (bodies pushed apart after a first projection) is checked twice, so this can exceed
    ``tries``."""
    collisions: Counter = field(default_factory=Counter)
    """Body pair -> feasible candidates in which it was below the margin."""

    @property
    def acceptance(self) -> float:
        return self.accepted / max(1, self.tries)


@dataclass
class StateReport:
    """One object state (a placement or a grasp label) over the modes that contain it."""

    obj: str
    state: str
    kind: str
    """'placement' or 'grasp'."""
    feasible: int = 0
    collisions: Counter = field(default_factory=Counter)
    own_bodies: set[str] = field(default_factory=set)
    """For a grasp: links of the gripper's robot (they may block its approach)."""

    def blocked_by_own(self, share: float = 0.5) -> list[tuple[Pair, int]]:
        """Pairs of the object with the gripper's own links that collide in at least
        ``share`` of the feasible states: the object held there sits in the robot's own
        geometry whatever the arm does (occasional hits are the arm folding onto itself)."""
        return [(p, n) for p, n in self.collisions.most_common()
                if any(b in self.own_bodies for b in p) and n >= share * max(1, self.feasible)]


@dataclass
class CheckReport:
    modes: list[ModeReport]
    states: list[StateReport]
    start_collisions: list[tuple[Pair, float]]
    """Pairs below the margin at the nominal start configuration, with their distance (m)."""
    margin: float

    @property
    def unsampled(self) -> list[ModeReport]:
        return [m for m in self.modes if m.accepted == 0]

    def to_json(self) -> dict:
        return {
            "margin_m": self.margin,
            "modes": [{"index": m.index, "label": m.label, "tries": m.tries,
                       "feasible": m.feasible, "accepted": m.accepted,
                       "acceptance": m.acceptance,
                       "collisions": [{"pair": list(p), "count": n}
                                      for p, n in m.collisions.most_common()]}
                      for m in self.modes],
            "states": [{"object": s.obj, "state": s.state, "kind": s.kind,
                        "feasible": s.feasible,
                        "collisions": [{"pair": list(p), "count": n}
                                       for p, n in s.collisions.most_common()],
                        "blocked_by_own_bodies": [list(p) for p, _ in s.blocked_by_own()]}
                       for s in self.states],
            "start_collisions": [{"pair": list(p), "distance_m": d}
                                 for p, d in self.start_collisions],
        }


class _Recorder:
    """The sampler's ``min_distance``: the smallest distance of the mode's pairs, tallying the
    body pairs below the margin of each candidate it is asked about."""

    def __init__(self, compiled: CompiledTask):
        self.rows = all_pairs(compiled)
        self.owner = compiled.world.geometry_owner
        self.margin = compiled.task.collision.margin
        self.report: ModeReport | None = None

    def below(self, q: np.ndarray, t: float, mode: int) -> tuple[float, list[tuple[Pair, float]]]:
        d = self.rows.rows(q, np.zeros_like(q), t, mode)[0]
        if not len(d):
            return np.inf, []
        worst: dict[Pair, float] = {}
        for (ga, gb), dk in zip(self.rows.row_names(), d, strict=True):
            if dk < self.margin:
                pair = tuple(sorted((self.owner.get(ga, ga), self.owner.get(gb, gb))))
                worst[pair] = min(worst.get(pair, np.inf), float(dk))
        return float(d.min()), sorted(worst.items())

    def __call__(self, q: np.ndarray, t: float, mode: int) -> float:
        dmin, hits = self.below(q, t, mode)
        # the sampler also checks states of neighbour modes it seeds from: not this mode's
        if self.report is not None and mode == self.report.index:
            self.report.feasible += 1
            self.report.collisions.update(p for p, _ in hits)
        return dmin


def check_task(compiled: CompiledTask, *, samples: int = 10, tries: int = 100, seed: int = 0,
               progress: Callable[[str], None] | None = None) -> CheckReport:
    """Sample every mode (``samples`` valid states within ``tries`` candidates each) and
    tally what blocks the rejected ones."""
    say = progress or (lambda _msg: None)
    rec = _Recorder(compiled)
    sampler = StateSampler(compiled, min_distance=rec, collisions=rec.rows)  # as env.starts
    graph = compiled.graph
    reports = []
    for m in graph.modes:
        say(f"mode {m.index + 1}/{len(graph.modes)}: {m.label}")
        rec.report = ModeReport(m.index, m.label)
        got = sampler.sample(m.index, samples, seed=seed + m.index, max_tries=tries)
        rec.report.tries, rec.report.accepted = got.tries, len(got.states)
        reports.append(rec.report)
    rec.report = None
    q0 = check_loops(compiled.symbols, compiled.constraints)
    start = rec.below(q0, 0.0, graph.start)[1] if graph.start >= 0 else []
    return CheckReport(reports, _by_state(compiled, reports), start, rec.margin)


def _by_state(compiled: CompiledTask, reports: list[ModeReport]) -> list[StateReport]:
    robot_links = {b for b, kind in compiled.collisions.bodies.items() if kind.startswith("link:")}
    grippers = {g.label: g.gripper.split("/", 1)[0] for g in compiled.task.grasps}
    out: dict[tuple[str, str], StateReport] = {}
    for m, rep in zip(compiled.graph.modes, reports, strict=True):
        for obj, state in m.states:
            names = sorted(state) if isinstance(state, frozenset) else [state]
            for name in names:
                kind = "grasp" if isinstance(state, frozenset) else "placement"
                s = out.get((obj, name))
                if s is None:
                    own = {b for b in robot_links if b.split("/", 1)[0] == grippers.get(name)}
                    s = out[(obj, name)] = StateReport(obj, name, kind, own_bodies=own)
                s.feasible += rep.feasible
                s.collisions.update({p: n for p, n in rep.collisions.items() if obj in p})
    return list(out.values())
