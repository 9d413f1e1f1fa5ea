"""Shared compiled-world fixtures for the graph tests (built once per session)."""

from __future__ import annotations

from pathlib import Path

import pytest

from reactdsl.graph.modes import expand
from reactdsl.graph.stack import build_constraints
from reactdsl.graph.symbols import SymbolicWorld
from reactdsl.spec import load_task
from reactdsl.world.assemble import assemble

TASKS = Path(__file__).resolve().parents[2] / "tasks"


class Built:
    def __init__(self, name: str):
        self.task = load_task(TASKS / f"{name}.yaml")
        self.world = assemble(self.task, TASKS)
        self.graph = expand(self.task)
        self.sw = SymbolicWorld(self.world)
        self.lib = build_constraints(self.sw, self.graph)


_CACHE: dict[str, Built] = {}


@pytest.fixture(scope="session")
def built():
    def get(name: str) -> Built:
        if name not in _CACHE:
            _CACHE[name] = Built(name)
        return _CACHE[name]
    return get
