"""Modes whose constraints contradict each other by construction, whatever q is.

A mode's discrete placements fix object coordinates (``q_o = c``). Any position-level row
f(q, t) of the mode that depends on nothing but those coordinates is then a number: an
equality must read 0 and an inequality ≤ 0 (within ``tol``), or no state of the mode is valid
and its controller could never reach it. Such modes are reported with the states that fix the
row and the ``rules.forbid`` entry that removes them.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..spec.errors import PathT
from .checks import CompileError
from .constraint import Constraint
from .modes import Mode, ModeGraph
from .stack import ConstraintLibrary
from .symbols import SymbolicWorld


def _fixed(sw: SymbolicWorld, mode: Mode) -> dict[int, tuple[str, str, float]]:
    """q index -> (object, placement, value) for the 'q' placements of the mode."""
    objects = {o.name: o for o in sw.world.task.objects}
    out = {}
    for obj, state in mode.states:
        if isinstance(state, frozenset):
            continue
        pl = objects[obj].placements[state]
        if pl.kind == "q":
            out[sw.world.index(obj)] = (obj, state, float(pl.q[0]))
    return out


def _path(sw: SymbolicWorld, name: str) -> PathT:
    for i, c in enumerate(sw.world.task.constraints):
        if name == c.name or name.startswith(f"{c.name}/"):
            return ("constraints", i)
    return ("rules", "forbid")


def impossible_modes(sw: SymbolicWorld, graph: ModeGraph, lib: ConstraintLibrary, *,
                     tol: float = 1e-9) -> list[tuple[Mode, Constraint, float, dict[str, str]]]:
    """(mode, constraint, worst row value, fixing states) for every contradictory mode."""
    index = {str(sw.q[i]): i for i in range(sw.world.nq)}
    depends: dict[str, list[int] | None] = {}
    worst_of: dict[tuple[str, tuple[float, ...]], float] = {}
    found = []
    for mode in graph.modes:
        fixed = _fixed(sw, mode)
        for c in lib.of(mode.index, level="position", bounds=False):
            if c.name not in depends:
                # the symbols the rows contain: one pass over the expression graph
                used = [str(v) for v in ca.symvar(c.expr)]
                depends[c.name] = None if any(u not in index for u in used) else sorted(
                    index[u] for u in used)  # None: depends on t (or another symbol)
            on_q = depends[c.name]
            if on_q is None or not set(on_q) <= set(fixed):
                continue
            key = (c.name, tuple(fixed[i][2] for i in on_q))
            if key not in worst_of:  # modes share placements: evaluate each combination once
                fn = ca.Function("f", [sw.q[i] for i in on_q], [c.expr])
                v = np.asarray(fn(*key[1])).ravel() if on_q else np.asarray(ca.evalf(c.expr))
                v = v.ravel()
                worst_of[key] = float(np.abs(v).max() if c.equality else v.max()) \
                    if v.size else 0.0
            worst = worst_of[key]
            if worst > tol:
                states = {fixed[i][0]: fixed[i][1] for i in on_q}
                found.append((mode, c, worst, states))
                break
    return found


def check_modes(sw: SymbolicWorld, graph: ModeGraph, lib: ConstraintLibrary) -> None:
    """Raise ``CompileError`` naming the first mode no valid state can reach."""
    found = impossible_modes(sw, graph, lib)
    if not found:
        return
    mode, c, worst, states = found[0]
    sense = "= 0" if c.equality else "≤ 0"
    cond = ", ".join(f"{o}: {s}" for o, s in states.items())
    more = f" ({len(found) - 1} more such mode(s))" if len(found) > 1 else ""
    raise CompileError(
        f"mode ({mode.label}) can never hold: constraint '{c.name}' must be {sense} but is "
        f"{worst:.3g} there whatever the robots do, because {cond} "
        f"{'fixes' if len(states) == 1 else 'fix'} it{more}; remove such "
        f"modes with 'rules: {{forbid: [{{{cond}}}]}}' or narrow the constraint's 'when'",
        _path(sw, c.name))
