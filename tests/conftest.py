"""Every test runs in a temporary current folder, never in the repository.

Commands that write to a default place (``compile`` and ``train`` without ``-o``: ``build/``
in the current folder; ``compile -o .`` or ``-o ''``; ``graph``'s ``graph.svg``) once left
``graph.json``, ``manifest.json`` and ``.lock`` at the repository's root during a fuzz run;
from here they land in a session folder under pytest's temporary root. Tests that need the
repository as their current folder pass ``cwd=`` to their subprocess or ``monkeypatch.chdir``.

A ``python -c`` subprocess used to import this checkout because the repository was its
current folder (the first entry of its ``sys.path``); ``PYTHONPATH`` keeps it that way.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session", autouse=True)
def _outside_the_repository(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    before, path = os.getcwd(), os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join([str(ROOT), *([path] if path else [])])
    os.chdir(tmp_path_factory.mktemp("cwd"))
    try:
        yield
    finally:
        os.chdir(before)
        if path is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = path
