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
    depends: dict[str, tuple[list[int], bool]] = {}
    found = []
    for mode in graph.modes:
        fixed = _fixed(sw, mode)
        for c in lib.of(mode.index, level="position", bounds=False):
            if c.name not in depends:
                on_q = [i for i, d in enumerate(ca.which_depends(c.expr, sw.q, 1, False)) if d]
                depends[c.name] = (on_q, bool(ca.depends_on(c.expr, sw.t)))
            on_q, on_t = depends[c.name]
            if on_t or not set(on_q) <= set(fixed):
                continue
            qs = ca.vertcat(*[sw.q[i] for i in on_q]) if on_q else ca.SX(0, 1)
            vals = ca.DM([fixed[i][2] for i in on_q]) if on_q else ca.DM(0, 1)
            expr = ca.substitute(c.expr, qs, ca.SX(vals)) if on_q else c.expr
            v = np.asarray(ca.evalf(expr)).ravel()
            worst = float(np.abs(v).max() if c.equality else v.max()) if v.size else 0.0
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
