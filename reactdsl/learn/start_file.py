"""A start state from a file, for ``reactdsl run --start FILE``.

YAML (or JSON) mapping:

    mode: {lever: closed}          # optional: object -> state; default the task's start mode
    q: {arm/shoulder_pan_joint: 0.3, arm/elbow_joint: 1.57}   # optional: coordinate -> value
    qd: {arm/shoulder_pan_joint: 0.1}                        # optional, default 0

Coordinates not given take the task's nominal start (``start.q`` over the placements). The
state must be valid in its mode (constraints, limits, collision margin) — it is projected onto
the mode's equality rows first, so a hand-written start need not be exact.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..compiler import CompiledTask
from ..errors import ReactdslError
from ..graph.checks import nominal_start
from ..sim.state import State
from ..spec.errors import SpecError
from ..spec.yaml_loader import load_yaml


class StartFileError(ReactdslError, ValueError):
    pass


def load_start(path: str | Path, compiled: CompiledTask) -> State:
    path = Path(path)
    try:  # read like task files: YAML 1.2 core schema, problems with their position
        raw = path.read_bytes()
        blank = not any(s.strip() and not s.lstrip().startswith(b"#") for s in raw.splitlines())
        data = {} if blank else load_yaml(raw, str(path)).data
    except OSError as exc:
        raise StartFileError(f"{path}: cannot read a start state: {exc.strerror or exc}"
                             ) from None
    except SpecError as exc:
        raise StartFileError(exc.problems[0].format()) from None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise StartFileError(f"{path}: expected a mapping with 'mode', 'q', 'qd'")
    unknown = set(data) - {"mode", "q", "qd"}
    if unknown:
        raise StartFileError(f"{path}: unknown key(s) {sorted(unknown)}; expected 'mode', "
                             f"'q', 'qd'")
    world, graph = compiled.world, compiled.graph
    mode = graph.start
    if data.get("mode") is not None:
        want = data["mode"]
        if not isinstance(want, dict):
            raise StartFileError(f"{path}: mode: expected a mapping object -> state")
        for obj, state in want.items():
            if not isinstance(state, str):
                raise StartFileError(f"{path}: mode.{obj}: expected a state name (a placement, "
                                     f"or a grasp such as arm/hand), got {state!r}")
        match = [m.index for m in graph.modes if m.matches(want)]
        if len(match) != 1:
            labels = ", ".join(m.label for m in graph.modes)
            raise StartFileError(f"{path}: mode: {want} matches {len(match)} modes; the "
                                 f"task's modes are: {labels}")
        mode = match[0]
    q = nominal_start(compiled.symbols)
    qd = np.zeros(world.nq)
    for key, vec in (("q", q), ("qd", qd)):
        values = data.get(key) or {}
        if not isinstance(values, dict):
            raise StartFileError(f"{path}: {key}: expected a mapping coordinate -> number")
        for name, value in values.items():
            try:
                i = world.index(str(name))
            except KeyError:
                names = ", ".join(c.name for c in world.coordinates)
                raise StartFileError(f"{path}: {key}.{name}: no such coordinate; the task's "
                                     f"coordinates are: {names}") from None
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not math.isfinite(value):
                raise StartFileError(f"{path}: {key}.{name}: expected a finite number, got "
                                     f"{value!r}")
            vec[i] = float(value)
    from ..env.starts import StartSampler

    sampler = StartSampler(compiled).sampler
    projected = sampler.project(mode, q)
    if projected is None or not sampler.valid(mode, projected):
        raise StartFileError(f"{path}: the state is not valid in mode "
                             f"'{graph.modes[mode].label}' (constraints, joint limits or "
                             f"collision margin {compiled.task.collision.margin} m)")
    return State(projected, qd, 0.0, mode)
