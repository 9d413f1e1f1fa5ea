"""The search tree of the constraint planner and how it picks the node to expand.

A node is a state (q, q̇, t, σ) reached from its parent by one controller run. Its goal
distance h(σ) is the number of mode switches from σ to the nearest goal mode in the mode graph.

Its residual r is how far it is from the switch to a closer mode: the smallest, over the
neighbours σ' of σ with a smaller h, of the violation ‖f_σ'‖ of the rows σ' adds to σ (m or
rad; 0 in a goal mode, inf without a closer neighbour).

Selection (``Tree.select``): with probability ``greedy`` the node is drawn from the open nodes
of the smallest h (the frontier closest to the goal), ranked by r (smallest first): the k-th
with probability ∝ 2^−k, after sorting by (number of times tried, r), so that the search
pushes on from the state closest to the next switch but spreads once a state has been tried;
otherwise a uniformly random open node (exploration, so a frontier that leads nowhere does not
trap the search). A node is closed after ``max_failures`` rejected expansions
from it (``planner.Reject``), and once it has ``max_children`` children.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..sim.state import State


@dataclass
class Node:
    state: State
    parent: int
    """Index of the parent node (−1: the root)."""
    target: object | None
    """The controller (``ModeTarget``/``ConfigTarget``) that led here from the parent."""
    duration_s: float
    """How long it ran (s)."""
    switched: bool
    """Whether the run ended in the mode switch it aimed at."""
    h: int
    residual: float = float("inf")
    expansions: int = 0
    failures: int = 0
    closed: bool = False
    tried: set[int] = field(default_factory=set)
    """Modes whose switch controller was run from here (it is deterministic: once is enough)."""


class Tree:
    def __init__(self, root: State, h: int, residual: float = float("inf"), *,
                 greedy: float = 0.7, max_failures: int = 6, max_children: int = 12):
        self.nodes = [Node(root, -1, None, 0.0, False, h, residual)]
        self.greedy = greedy
        self.max_failures = max_failures
        self.max_children = max_children

    def add(self, node: Node) -> int:
        self.nodes.append(node)
        parent = self.nodes[node.parent]
        parent.expansions += 1
        parent.closed |= parent.expansions >= self.max_children
        return len(self.nodes) - 1

    def open(self) -> list[int]:
        return [i for i, n in enumerate(self.nodes) if not n.closed]

    def select(self, rng: np.random.Generator) -> int | None:
        """The node to expand next, or None when every node is closed."""
        live = self.open()
        if not live:
            return None
        if rng.random() >= self.greedy:
            return int(live[rng.integers(len(live))])
        best = min(self.nodes[i].h for i in live)
        front = [i for i in live if self.nodes[i].h == best]
        front.sort(key=lambda i: (self.nodes[i].expansions + self.nodes[i].failures,
                                  self.nodes[i].residual))
        w = 0.5 ** np.arange(len(front))
        return int(front[rng.choice(len(front), p=w / w.sum())])

    def failed(self, i: int) -> None:
        n = self.nodes[i]
        n.failures += 1
        n.closed |= n.failures >= self.max_failures

    def path(self, i: int) -> list[int]:
        """Node indices from the root to ``i``."""
        out = []
        while i >= 0:
            out.append(i)
            i = self.nodes[i].parent
        return out[::-1]
