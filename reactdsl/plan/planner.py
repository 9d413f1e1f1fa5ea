"""The constraint planner (paper ref. [3], Schmitt et al., ICRA 2019): a kinodynamic tree
search over runs of the same low-level controllers the learned policy switches between.

From the start state the planner grows a tree (``tree.Tree``) until a node is in the goal set
or the budget (CPU seconds, or nodes) runs out. One expansion:

1. picks a node (``Tree.select``: goal-biased, see there);
2. samples a controller for it: if the node was reached by a mode switch k_σ' that has not
   switched yet, the same k_σ' again with probability ``p_continue`` (a switch takes longer
   than one period to converge: grasping across the workspace takes 2–4 s); otherwise, with
   probability ``p_switch`` (when its mode has neighbours) a mode switch k_σ' to a
   neighbour σ' of its mode not yet tried from this node, drawn with weight ``w_closer`` if
   σ' is closer to the goal in the mode graph than the node's mode and 1 otherwise; else a fresh
   random-target controller k_q' with q' uniform inside the coordinate limits (continuous
   joints in [−π, π]), new for every expansion (the learned policy has N_r fixed ones);
3. runs it from the node's state with a fresh controller state for one decision period
   (1 / ``learning.decision_hz``), stopping early when the tracked mode switches or the goal
   set is reached; the end state becomes a child;
4. if that run was a mode switch that has not happened yet but got closer (residual r of
   ``tree``), runs it on, one period and one node at a time, while it keeps getting closer
   (``_connect``, at most ``connect_periods``): a switch takes 2–5 s to converge on the lever.

What ends a branch (the child is rejected, ``Reject``): a non-finite state; no progress
(the mode did not change and no robot coordinate moved more than ``min_motion``); the
controller stuck against its constraints (its fallback braked, relaxed or clipped on more
than ``max_fallback`` of the steps: in contact or at a limit, typically). A node with
``Tree.max_failures`` rejected expansions is closed.

The plan (``plan.Plan``) is the controller sequence from the root to the goal node, runs of
the same controller in a row merged, each with its switching condition: a mode switch that
happened ends its step (``until="switch"``), every other step runs for its planned duration.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..compiler import CompiledTask
from ..control.controller import Controller
from ..control.targets import ConfigTarget, ModeTarget, Target
from ..env.goal import GoalSet
from ..sim.safety import random_targets
from ..sim.simulator import Simulator
from ..sim.state import State
from .plan import Plan, Step
from .tree import Node, Tree


@dataclass(frozen=True)
class PlannerConfig:
    budget_s: float = 60.0
    """Planning budget in CPU seconds of the planning process (s): on a machine shared by
    other work, wall time would make the budget, and so the results, depend on the load."""
    max_nodes: int = 5000
    p_continue: float = 0.7
    p_switch: float = 0.5
    w_closer: float = 4.0
    greedy: float = 0.7
    min_motion: float = 1e-3
    """rad or m: a run that moves no robot coordinate farther is no progress."""
    max_fallback: float = 0.5
    """Share of a run's steps on which the controller may fall back (brake) before the run
    counts as stuck. Braking itself is normal: a lever switch from a random grasp brakes on
    4–13 % of its steps (measured, 4 starts)."""
    max_failures: int = 6
    max_children: int = 12
    connect_periods: int = 8
    """At most this many extra periods of a converging mode switch per expansion."""


class Reject(Exception):
    """An expansion whose end state ends the branch; the message says why."""


@dataclass
class PlanResult:
    plan: Plan | None
    planning_s: float
    """Wall-clock planning time (s)."""
    cpu_s: float
    """CPU time of the planning process (s)."""
    nodes: int
    expansions: int
    rejected: dict[str, int] = field(default_factory=dict)
    """Rejected expansions by reason."""
    closest: str = ""
    """Label of the mode closest to the goal (smallest h) that the tree reached."""

    @property
    def success(self) -> bool:
        return self.plan is not None

    def to_json(self) -> dict:
        return {"success": self.success, "planning_s": self.planning_s, "cpu_s": self.cpu_s,
                "nodes": self.nodes, "expansions": self.expansions, "rejected": self.rejected,
                "closest": self.closest,
                "plan": self.plan.to_json() if self.plan else None}


def goal_distances(compiled: CompiledTask) -> dict[int, int]:
    """h(σ): mode switches from σ to the nearest goal mode (modes that cannot reach one are
    left out)."""
    h: dict[int, int] = {}
    for g in compiled.graph.goal:
        for m, d in compiled.graph.distances_from(g).items():
            h[m] = min(d, h.get(m, d))
    return h


class ConstraintPlanner:
    def __init__(self, compiled: CompiledTask, controller: Controller | None = None,
                 config: PlannerConfig | None = None):
        self.compiled = compiled
        self.controller = controller or Controller(compiled)
        self.config = config or PlannerConfig()
        self.goal = GoalSet(compiled)
        self.h = goal_distances(compiled)
        self.unreachable = 1 + max(self.h.values(), default=0)
        self.period = 1.0 / compiled.task.learning.decision_hz
        self.robot = np.array([c.owner != "object" for c in compiled.world.coordinates])
        self._labels = [m.label for m in compiled.graph.modes]

    def plan(self, start: State, rng: np.random.Generator) -> PlanResult:
        cfg = self.config
        t0, c0 = time.perf_counter(), time.process_time()
        tree = Tree(start.copy(), self._h(start.mode), self._residual(start), greedy=cfg.greedy,
                    max_failures=cfg.max_failures, max_children=cfg.max_children)
        rejected: dict[str, int] = {}
        expansions = 0
        found = 0 if self.goal.reached(start) else None
        while (found is None and len(tree.nodes) < cfg.max_nodes
               and time.process_time() - c0 < cfg.budget_s):
            i = tree.select(rng)
            if i is None:
                break
            expansions += 1
            node = tree.nodes[i]
            target = self._sample_target(node, rng)
            try:
                child = self._expand(node, i, target)
            except Reject as why:
                rejected[str(why)] = rejected.get(str(why), 0) + 1
                tree.failed(i)
                continue
            j = tree.add(child)
            if self.goal.reached(child.state):
                found = j
            else:
                found, n_ext = self._connect(tree, j, rejected)
                expansions += n_ext
        plan = None if found is None else self._extract(tree, found)
        closest = min(tree.nodes, key=lambda n: n.h).state.mode
        return PlanResult(plan, time.perf_counter() - t0, time.process_time() - c0,
                          len(tree.nodes), expansions, rejected, self._labels[closest])

    def _connect(self, tree: Tree, j: int, rejected: dict[str, int]) -> tuple[int | None, int]:
        """Extend a mode switch that is converging (the CONNECT step of RRT-Connect): while
        the last child was reached by k_σ' without switching yet and its residual r fell by
        more than ``min_motion`` over the period, run the same k_σ' one more period from it,
        at most ``connect_periods`` times; every period is a node. (goal node, expansions)."""
        n = 0
        while n < self.config.connect_periods:
            node, parent = tree.nodes[j], tree.nodes[tree.nodes[j].parent]
            if not isinstance(node.target, ModeTarget) or node.switched or \
                    node.target.mode in node.tried or \
                    not node.residual < parent.residual - self.config.min_motion:
                break
            node.tried.add(node.target.mode)
            n += 1
            try:
                child = self._expand(node, j, node.target)
            except Reject as why:
                rejected[str(why)] = rejected.get(str(why), 0) + 1
                tree.failed(j)
                break
            j = tree.add(child)
            if self.goal.reached(child.state):
                return j, n
        return None, n

    def _h(self, mode: int) -> int:
        return self.h.get(mode, self.unreachable)

    def _sample_target(self, node: Node, rng: np.random.Generator) -> Target:
        """A controller to run from ``node``; a mode switch already run from it is never
        drawn again (the controllers are deterministic: it would give the same child)."""
        cont = node.target
        if isinstance(cont, ModeTarget) and not node.switched and cont.mode not in node.tried \
                and rng.random() < self.config.p_continue:
            node.tried.add(cont.mode)
            return cont
        mode = node.state.mode
        nbrs = [m for m in self.compiled.graph.neighbours(mode) if m not in node.tried]
        if nbrs and rng.random() < self.config.p_switch:
            w = np.array([self.config.w_closer if self._h(m) < self._h(mode) else 1.0
                          for m in nbrs])
            m = int(nbrs[rng.choice(len(nbrs), p=w / w.sum())])
            node.tried.add(m)
            return ModeTarget(m)
        return ConfigTarget(random_targets(self.compiled, 1, rng)[0])

    def _expand(self, node: Node, parent: int, target: Target) -> Node:
        """Run ``target`` from ``node`` for one period; the child, or ``Reject``."""
        self.controller.reset()  # the run starts from a stored state, not from the last step
        sim = Simulator(self.compiled, self.controller, node.state.copy())
        mode0, q0 = sim.state.mode, sim.state.q.copy()
        n = max(1, round(self.period / sim.dt))
        fallback = 0
        for _ in range(n):
            res = sim.step(target)
            fallback += res.status != "solved"
            s = sim.state
            if not (np.all(np.isfinite(s.q)) and np.all(np.isfinite(s.qd))):
                raise Reject("non-finite state")
            if s.mode != mode0 or self.goal.reached(s):
                break
        s = sim.state
        steps = sim.events.steps
        switched = s.mode != mode0
        if fallback > self.config.max_fallback * steps:
            raise Reject("controller stuck (fallback)")
        if not switched and not self.goal.reached(s) and \
                np.abs(s.q - q0)[self.robot].max(initial=0.0) < self.config.min_motion:
            raise Reject("no progress")
        return Node(s.copy(), parent, target, steps * sim.dt, switched, self._h(s.mode),
                    self._residual(s))

    def _residual(self, s: State) -> float:
        """r of ``tree``: distance (m or rad) to the nearest switch towards the goal."""
        h = self._h(s.mode)
        if h == 0:
            return 0.0
        rows = self.controller.rows
        best = np.inf
        for m in self.compiled.graph.neighbours(s.mode):
            if self._h(m) >= h:
                continue
            f = self.controller.evaluate(m, s.q, s.qd, s.t)[0].ravel()
            sel = rows.target_rows(s.mode, m)[0]
            eq = rows.position[m].equality[sel]
            v = np.where(eq, np.abs(f[sel]), np.maximum(f[sel], 0.0))
            best = min(best, float(np.linalg.norm(v)))
        return best

    def _extract(self, tree: Tree, goal: int) -> Plan:
        steps: list[Step] = []
        path = tree.path(goal)
        for k in path[1:]:
            n = tree.nodes[k]
            t = n.target
            last = steps[-1] if steps else None
            if isinstance(t, ModeTarget):
                if last is not None and last.kind == "mode" and last.target == t.mode \
                        and last.until == "duration":
                    last.duration_s += n.duration_s
                    last.until = "switch" if n.switched else "duration"
                    continue
                steps.append(Step("mode", n.duration_s, "switch" if n.switched else "duration",
                                  t.mode, self._labels[t.mode]))
            else:
                q = [float(x) for x in t.q]
                if last is not None and last.kind == "config" and last.q == q:
                    last.duration_s += n.duration_s
                    continue
                steps.append(Step("config", n.duration_s, "duration", q=q))
        s0 = tree.nodes[0].state
        return Plan(steps, s0.mode, float(tree.nodes[goal].state.t - s0.t))
