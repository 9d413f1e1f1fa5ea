"""Which modes a ``when:`` selector picks: all conditions of one selector must hold; a list of
selectors picks the modes any one of them picks."""

from __future__ import annotations

from ..spec.constraints import When
from .modes import Mode


def selects(when: When | list[When] | None, mode: Mode) -> bool:
    if when is None:
        return True
    if isinstance(when, list):
        return any(selects(w, mode) for w in when)
    held = set(mode.held())
    if any(o not in held for o in when.holding):
        return False
    if any(o in held for o in when.not_holding):
        return False
    return mode.matches(when.mode)
