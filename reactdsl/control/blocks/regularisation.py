"""The regularisation w_a‖q̈‖² + w_0‖q̈ + q̇/τ‖² (small; a soft zero velocity).

In ½xᵀHx + gᵀx form it adds 2(w_a + w_0) to H's q̈ diagonal and g = 2 w_0 q̇/τ (the constant
w_0‖q̇/τ‖² is dropped). w_0 pulls q̇ to zero with time constant τ where nothing else asks for
motion.
"""

from __future__ import annotations

from .stack import Stack


class Regularisation:
    def __init__(self, w_acc: float, w_zero: float, tau: float):
        self.w_acc, self.w_zero, self.tau = w_acc, w_zero, tau

    def contribute(self, stack: Stack) -> None:
        stack.diagonal += self.w_acc + self.w_zero
        stack.add_gradient(2 * self.w_zero * stack.qd / self.tau)
