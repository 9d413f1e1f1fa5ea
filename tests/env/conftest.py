"""The lever task compiled once per session for the env tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from reactdsl.compiler import compile_task

ROOT = Path(__file__).resolve().parents[2]
LEVER = ROOT / "tasks" / "lever.yaml"


@pytest.fixture(scope="session")
def lever(tmp_path_factory: pytest.TempPathFactory):
    return compile_task(LEVER, tmp_path_factory.mktemp("env-lever"))
