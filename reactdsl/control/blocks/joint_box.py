"""The box lb ≤ q̈ ≤ ub of the joint position, velocity and acceleration limits.

The math is ``limits.AccelerationBounds.box`` (one coordinate each, so bounds, not rows);
in a mode with equality rows the position barriers are designed over the constrained motion
(the coordinates' capacities ``NullSpace.coordinate_capacity``), since a coordinate coupled
through a grasp can be braked only as hard as its holders allow.
"""

from __future__ import annotations

from ..capacity import NullSpace
from ..limits import AccelerationBounds
from .stack import Stack


class JointBox:
    def __init__(self, bounds: AccelerationBounds, tau: float, null_space: NullSpace):
        self.bounds = bounds
        self.tau = tau
        self.null_space = null_space

    def contribute(self, stack: Stack) -> None:
        ns = self.null_space
        stack.lb, stack.ub = self.bounds.box(stack.q, stack.qd, self.tau,
                                             ns.coordinate_capacity() if ns.coupled else None)
