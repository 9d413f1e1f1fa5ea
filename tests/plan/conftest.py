"""Compiled tasks shared by the planner tests (compiled once per session)."""

from __future__ import annotations

from pathlib import Path

import pytest

from reactdsl.compiler import compile_task

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def compiled(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("plan-compiled")
    cache: dict = {}

    def get(name: str):
        if name not in cache:
            cache[name] = compile_task(ROOT / "tasks" / f"{name}.yaml", out / name)
        return cache[name]
    return get
