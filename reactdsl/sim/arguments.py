"""Argument checks of the env's and the simulator's public methods (actions, states, drops).

Each function returns the value in canonical form or raises ``ArgumentError`` (a
``ValueError``) saying which argument, what it got and what it expected; nothing that could
make the next step compute with NaN, a wrong length or an unknown name gets through.
"""

from __future__ import annotations

import math
from numbers import Integral
from typing import Any

import numpy as np

from ..errors import ReactdslError
from ..spec.errors import did_you_mean


class ArgumentError(ReactdslError, ValueError):
    """An argument of an env or simulator method is not what the method accepts."""


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def integer(name: str, value: Any, n: int) -> int:
    """An index in 0..n−1: a Python or NumPy integer (or a one-element integer array, as SB3's
    ``predict`` returns); bool, float, str, None and NaN are refused."""
    v = value
    if isinstance(v, np.ndarray) and v.size == 1 and v.ndim <= 1:
        v = v.reshape(()).item() if v.dtype.kind in "iu" else v
    if isinstance(v, bool | np.bool_) or not isinstance(v, Integral | np.integer):
        raise ArgumentError(f"{name} must be an integer in 0..{n - 1}, got "
                            f"{type(value).__name__} {_show(value)}")
    i = int(v)
    if not 0 <= i < n:
        raise ArgumentError(f"{name} must be an integer in 0..{n - 1}, got {i}")
    return i


def vector(name: str, value: Any, n: int) -> np.ndarray:
    """A finite float vector of exactly n entries (a copy)."""
    if value is None or isinstance(value, str | bytes | dict):
        raise ArgumentError(f"{name} must be {n} finite numbers, got {_show(value)}")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"{name} must be {n} finite numbers, got {_show(value)}") from None
    if arr.shape != (n,):
        raise ArgumentError(f"{name} must have shape ({n},), got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if len(bad):
        raise ArgumentError(f"{name}[{int(bad[0])}] is {arr[bad[0]]}; {name} must be finite")
    return arr


def scalar(name: str, value: Any, *, minimum: float | None = None) -> float:
    """A finite number (not bool), at least ``minimum`` when given."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | float | np.number):
        raise ArgumentError(f"{name} must be a finite number, got {_show(value)}")
    v = float(value)
    if not math.isfinite(v) or (minimum is not None and v < minimum):
        lo = f" ≥ {minimum}" if minimum is not None else ""
        raise ArgumentError(f"{name} must be a finite number{lo}, got {v}")
    return v


def mode(compiled, value: Any) -> int:
    """A mode index of the task, or a mode label (``"lever=open"``)."""
    modes = compiled.graph.modes
    if isinstance(value, str):
        for m in modes:
            if m.label == value:
                return m.index
        raise ArgumentError(f"mode {value!r} is not a mode of task '{compiled.task.name}'"
                            + did_you_mean(value, [m.label for m in modes]))
    return integer("mode", value, len(modes))


def state(compiled, value: Any):
    """A ``State`` of this task: q and q̇ of length nq and finite, t finite ≥ 0, a known
    mode. Returns a checked copy."""
    from .state import State

    if not isinstance(value, State):
        raise ArgumentError(f"state must be a reactdsl.sim.State, got {type(value).__name__}")
    nq = compiled.world.nq
    return State(vector("state.q", value.q, nq), vector("state.qd", value.qd, nq),
                 scalar("state.t", value.t, minimum=0.0), mode(compiled, value.mode))


def object_name(compiled, name: Any):
    """The spec of object ``name``."""
    objects = compiled.world.task.objects
    for o in objects:
        if o.name == name:
            return o
    names = [o.name for o in objects]
    if not isinstance(name, str):
        raise ArgumentError(f"object must be a name (str), got {_show(name)}")
    raise ArgumentError(f"no object '{name}' in task '{compiled.task.name}'"
                        + (did_you_mean(name, names) if names else "; it has no objects"))


def placement(spec, name: Any) -> str:
    """A placement name of object ``spec``."""
    if not isinstance(name, str) or name not in spec.placements:
        raise ArgumentError(f"object '{spec.name}' has no placement {_show(name)}"
                            + did_you_mean(str(name), spec.placements))
    return name
