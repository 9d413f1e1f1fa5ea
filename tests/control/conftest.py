"""Compiled lever shared by the controller tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from reactdsl.compiler import compile_task

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def lever_compiled(tmp_path_factory: pytest.TempPathFactory):
    return compile_task(ROOT / "tasks" / "lever.yaml", tmp_path_factory.mktemp("ctl") / "lever")
