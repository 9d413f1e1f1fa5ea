"""Decisions at run time: the greedy action, or the best of the top-k after a short rollout.

Greedy: a* = argmax_a Q(s, a), over the actions s allows when the policy has an action mask
(``env.action_mask``; then the candidates and every max below range over those too).

Rollout (on by default, ``learning.rollout``; docs/dsl.md, `learning`): for each of the k
actions with the highest Q(s, ·), simulate from a copy of the current state that controller
for ``steps`` decisions (stopping in the goal set), and score it by the n-step return

    G(a) = Σ_{i<n} γ^i r_i + γ^n max_a' Q(s_n, a')   (no bootstrap when s_n is in the goal set)

with r = −1 per decision, so G counts (discounted) decisions to the goal. The action with the
highest G is taken; ties keep the Q order. The candidate is kept for the whole rollout rather
than followed by the greedy policy: a controller usually needs more than one decision to reach
its target (grasping the lever takes ~2 s), and the greedy continuation is exactly what cycles
in the paper's failure mode (two controllers whose Q-values are both over-estimated, taking
turns). The simulation is the same deterministic controller and integrator the real step uses.

Standstills (``learning.rollout.standstill``, a tolerance, 1e-3 by default; 0 = off): a
candidate whose roll-out ends where it began (``plans``: same mode, the observation unchanged
but for t, no moving frame) is bootstrapped with the best G of the candidates that move,

    G(a) = Σ_{i<n} γ^i r_i + γ^n max_{b moves} G(b)   <   max_{b moves} G(b),

since from s_n = s the decider would face the same choice again; with Q(s_n) instead, staying
put borrows the value Q promises for leaving, which is how pr2's policies held a handle to
the time limit (docs/results.md, sessions 10–12). Where every top-k candidate stands still,
the next actions in Q order are rolled out until one moves.

Detours (``learning.rollout.detours``, decision counts R, [1, 3] by default; empty = off):
where the switch Q ranks first (the best mode action other than the tracked mode's own) does
not leave the mode in its roll-out, each allowed random target j is also tried as the plan
"j for R decisions, then that switch for ``steps``", scored like a roll-out (bootstrapped
after R + steps decisions) under j, which is what is taken if it wins. A mode-switch
controller stuck in a local minimum (a finger against the cabinet) often switches after one
such detour. Measured (same policies, same 100 starts): pr2 80 / 42 / 67 % → 98 / 100 / 96 %,
delta seed 2 88 → 100 %, the lever 100 → 100 %.

Workers (``Decider(workers=W)``, ``--rollout-workers``): each batch of plans (the top-k,
then the detours) runs in W processes (``pool``), with the outcomes, and so the decisions,
of the in-process runs (measured on the lever and dual).

Repeats (``learning.rollout.avoid_repeats``, off by default; greedy decisions too): the
actions already taken in this episode from a matching earlier state (``revisits``) are left
out of the candidates, unless that leaves none.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ...env.task_env import TaskEnv
from ...sim.state import State
from .bundle import Policy
from .plans import Outcome, Plan, PlanRunner
from .pool import PlanPool
from .revisits import Revisits

if TYPE_CHECKING:
    from ...spec.learning import LearningSpec


@dataclass(frozen=True)
class RolloutConfig:
    enabled: bool = True
    actions: int = 4
    steps: int = 4
    gamma: float = 0.95
    avoid_repeats: bool = False
    standstill: float = 1e-3
    """Bound on the observed entries' change that makes a roll-out a standstill (0: off)."""
    detours: tuple[int, ...] = (1, 3)
    """Decisions R of a random-target detour before the best switch (empty: none)."""

    @classmethod
    def from_spec(cls, learning: LearningSpec, *, enabled: bool = True,
                  actions: int | None = None, steps: int | None = None,
                  avoid_repeats: bool | None = None, standstill: float | None = None,
                  detours: tuple[int, ...] | None = None) -> RolloutConfig:
        """The task's ``learning.rollout`` and γ; ``enabled=False`` turns it off; the other
        keywords override the task's (None: the task's)."""
        r = learning.rollout
        return cls(enabled and r.enabled, r.actions if actions is None else actions,
                   r.steps if steps is None else steps, learning.gamma,
                   r.avoid_repeats if avoid_repeats is None else avoid_repeats,
                   r.standstill if standstill is None else float(standstill),
                   tuple(r.detours if detours is None else detours))

    def describe(self) -> str:
        """'on (top 4 x 4 decisions)' or 'off', and what else is on."""
        if not self.enabled:
            return "off" + (", avoiding repeats" if self.avoid_repeats else "")
        extra = [f"standstill {self.standstill:g}"] if self.standstill > 0 else []
        extra += [f"detours {','.join(map(str, self.detours))}"] if self.detours else []
        extra += ["avoiding repeats"] if self.avoid_repeats else []
        return f"on (top {self.actions} x {self.steps} decisions)" + "".join(
            ", " + e for e in extra)

    def to_json(self) -> dict:
        out = {"enabled": self.enabled, "actions": self.actions, "steps": self.steps,
               "avoid_repeats": self.avoid_repeats}
        # keys only where they act: reports of the plain roll-out and greedy ones, written
        # before these existed, still match theirs (``--standstill 0 --detours none``)
        if self.enabled and self.standstill > 0:
            out["standstill"] = self.standstill
        if self.enabled and self.detours:
            out["detours"] = list(self.detours)
        return out


def parse_detours(text: str) -> tuple[int, ...]:
    """Detour lengths from the command line: '1,3' as (1, 3), 'none' as (); ValueError
    with the reason otherwise."""
    if text.strip().lower() == "none":
        return ()
    try:
        out = tuple(int(r) for r in text.split(","))
    except ValueError:
        out = (0,)
    if any(r < 1 for r in out):
        raise ValueError(f"expected decisions >= 1 separated by commas (e.g. 1,3) or 'none', "
                         f"not {text!r}")
    return out


@dataclass
class Decision:
    action: int
    q_values: np.ndarray
    """Q(s, ·); −inf at the actions the policy's mask forbids."""
    scores: dict[int, float]
    """G(a) of each rolled-out action, the best plan starting with a (empty without rollout)."""
    plan: Plan = field(default=())
    """The plan that won the roll-out (empty without rollout)."""


class Decider:
    """Chooses actions for ``env``'s current state; rollouts run in a private copy."""

    def __init__(self, policy: Policy, env: TaskEnv, config: RolloutConfig, *,
                 workers: int = 1):
        policy.check_observation(env.observation_space.shape)
        self.policy = policy
        self.env = env
        self.config = config
        self.runner = PlanRunner(env, config.gamma, config.standstill)
        self.revisits = Revisits(env.compiled) if config.avoid_repeats else None
        self.pool: PlanPool | None = None
        """Roll-out worker processes (``workers`` > 1 with the roll-out on; ``pool``)."""
        if workers > 1 and config.enabled and config.actions > 1:
            self.pool = PlanPool(env, config.gamma, self.runner.tolerance, workers)

    def close(self) -> None:
        """End the roll-out workers, if any."""
        if self.pool is not None:
            self.pool.close()
            self.pool = None

    def _run_all(self, start: State, plans: list[Plan]) -> dict[Plan, Outcome]:
        """The outcomes of ``plans`` from ``start``: in the pool when there is one (the same
        outcomes, in parallel), else one after another."""
        out = self.pool.run_many(start, plans) if self.pool is not None and plans else None
        if out is None:
            out = [self.runner.run(start, p) for p in plans]
        return dict(zip(plans, out, strict=True))

    def reset(self) -> None:
        """A new episode begins (forgets the states of the last one)."""
        if self.revisits is not None:
            self.revisits.clear()

    def decide(self, obs: np.ndarray) -> Decision:
        d = self._decide(obs)
        if self.revisits is not None:
            self.revisits.record(self.env.state, d.action)
        return d

    def _decide(self, obs: np.ndarray) -> Decision:
        q = self.policy.masked_q(obs)
        order = np.argsort(-q, kind="stable")
        order = order[: int(np.isfinite(q).sum()) or len(order)]
        if self.revisits is not None:
            taken = self.revisits.taken(self.env.state)
            fresh = np.array([a for a in order if int(a) not in taken], dtype=order.dtype)
            if fresh.size:
                order = fresh
        if not self.config.enabled or self.config.actions <= 1:
            return Decision(int(order[0]), q, {})
        start = self.env.clone_state()
        order = [int(a) for a in order]
        n = self.config.steps
        runs = self._run_all(start, [((a, n),) for a in order[: self.config.actions]])
        for a in order[self.config.actions:]:  # until one moves (only with standstills)
            if any(not o.still for o in runs.values()):
                break
            runs |= self._run_all(start, [((a, n),)])
        runs |= self._detours(start, order, runs)
        scores = self._scores(runs)
        # max keeps the first of equal scores, and the dict is in Q order, detours after
        best = max(scores, key=scores.__getitem__)
        per_action: dict[int, float] = {}
        for plan, g in scores.items():
            a = plan[0][0]
            per_action[a] = max(per_action.get(a, -np.inf), g)
        return Decision(best[0][0], q, per_action, best)

    def _detours(self, start: State, order: list[int], runs: dict[Plan, Outcome]
                 ) -> dict[Plan, Outcome]:
        """The detour plans, where the best-ranked switch does not leave the mode."""
        if not self.config.detours:
            return {}
        n_modes, mode, n = self.env.actions.n_modes, int(start.mode), self.config.steps
        switch = next((a for a in order if a < n_modes and a != mode), None)
        if switch is None:
            return {}
        own = runs.get(((switch, n),)) or self.runner.run(start, ((switch, n),))
        extra: dict[Plan, Outcome] = {((switch, n),): own}
        if own.mode != mode or own.discount == 0.0:
            return extra
        return extra | self._run_all(start, [((j, r), (switch, n))
                                             for j in order if j >= n_modes
                                             for r in self.config.detours])

    def _scores(self, runs: dict[Plan, Outcome]) -> dict[Plan, float]:
        """G of every plan; standstills bootstrapped from the best plan that moves."""
        boot = {p: self._with_q(o) for p, o in runs.items() if not o.still}
        if not boot:  # nothing moves: Q is all there is to go by
            return {p: self._with_q(o) for p, o in runs.items()}
        v = max(boot.values())
        return {p: boot[p] if p in boot else o.reward + o.discount * v
                for p, o in runs.items()}

    def _with_q(self, o: Outcome) -> float:
        """G bootstrapped with max Q where the plan ended (none in the goal set)."""
        if not o.discount:
            return o.reward
        return o.reward + o.discount * float(np.max(self.policy.masked_q(o.obs)))
