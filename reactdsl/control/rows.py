"""Row bookkeeping of the compiled per-mode functions: sense and owner of every row.

Mode k's function stacks the position-level constraints of ``lib.of(k, level="position",
bounds=False)`` and the velocity-level ones of ``lib.of(k, level="velocity", bounds=False)``
in that order; this module records, per mode, which rows are equalities and which rows
belong to constraints that another mode does not have (the target rows of a switch σ → σ').
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..graph.stack import ConstraintLibrary


@dataclass(frozen=True)
class RowLayout:
    names: tuple[str, ...]
    """Constraint owning each row."""
    equality: np.ndarray
    """Bool per row."""

    @property
    def size(self) -> int:
        return len(self.names)

    def rows_not_in(self, other: RowLayout) -> np.ndarray:
        """Indices of rows whose constraint is absent from ``other``."""
        theirs = set(other.names)
        return np.array([i for i, n in enumerate(self.names) if n not in theirs], dtype=int)


def _layout(cs) -> RowLayout:
    names: list[str] = []
    eq: list[bool] = []
    for c in cs:
        names += [c.name] * c.rows
        eq += [c.equality] * c.rows
    return RowLayout(tuple(names), np.array(eq, dtype=bool))


@dataclass
class ModeRows:
    """Position and velocity row layouts of every mode, and cached target selections."""

    position: list[RowLayout]
    velocity: list[RowLayout]
    _targets: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    @classmethod
    def from_library(cls, lib: ConstraintLibrary) -> ModeRows:
        n = len(lib.stacks)
        return cls([_layout(lib.of(k, level="position", bounds=False)) for k in range(n)],
                   [_layout(lib.of(k, level="velocity", bounds=False)) for k in range(n)])

    def target_rows(self, current: int, target: int) -> tuple[np.ndarray, np.ndarray]:
        """(position rows, velocity rows) of ``target`` that ``current`` lacks."""
        key = (current, target)
        if key not in self._targets:
            self._targets[key] = (
                self.position[target].rows_not_in(self.position[current]),
                self.velocity[target].rows_not_in(self.velocity[current]))
        return self._targets[key]
