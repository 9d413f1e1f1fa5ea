"""Every test runs in a temporary current folder, never in the repository.

Commands that write to a default place (``compile`` and ``train`` without ``-o``: ``build/``
in the current folder; ``compile -o .`` or ``-o ''``; ``graph``'s ``graph.svg``) once left
``graph.json``, ``manifest.json`` and ``.lock`` at the repository's root during a fuzz run;
from here they land in a session folder under pytest's temporary root. Tests that need the
repository as their current folder pass ``cwd=`` to their subprocess or ``monkeypatch.chdir``.
"""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest


@pytest.fixture(scope="session", autouse=True)
def _outside_the_repository(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    before = os.getcwd()
    os.chdir(tmp_path_factory.mktemp("cwd"))
    try:
        yield
    finally:
        os.chdir(before)
