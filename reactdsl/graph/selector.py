"""Which modes a ``when:`` selector picks (all given conditions must hold)."""

from __future__ import annotations

from ..spec.constraints import When
from .modes import Mode


def selects(when: When | None, mode: Mode) -> bool:
    if when is None:
        return True
    held = set(mode.held())
    if any(o not in held for o in when.holding):
        return False
    if any(o in held for o in when.not_holding):
        return False
    return mode.matches(when.mode)
