"""The controller's QP as row blocks, the way mink and pink build a QP from tasks and limits.

Each block is one unit of the QP of a step (x = [q̈, ε]) and contributes to a ``Stack``:

=====================  ==========================================  =========================
block                  contributes                                 C function (csrc/step.c)
=====================  ==========================================  =========================
``HardRows``           σ's equalities (``equality``) and its        ``hard_rows``
                       inequalities under the braking barrier
                       (``inequality``); sets the null space
``JointBox``           the box lb ≤ q̈ ≤ ub of the joint limits      ``joint_box``
``Governor``           rows that slow the motion feeding an         ``governor_rows``
                       inequality's velocity-product term
``EqualityGovernor``   rows that slow the motion whose velocity     ``equality_governor``
                       products the equalities must cancel, before
                       they need more than the box (``governor``)
``CollisionBarrier``   the collision rows ``−J_d q̈ ≤ …``            ``collision_barrier``
                       (``collision``) and the drift observer
``Regularisation``     w_a‖q̈‖² + w_0‖q̈ + q̇/τ‖²                    ``regularisation``
``SoftTarget``         the target of σ' or q' as least squares     ``soft_target``
                       and slackened rows
=====================  ==========================================  =========================

``Controller.step`` runs the blocks in that order over one ``Stack`` and solves
``Stack.qp()``; when the QP fails, ``fallback.Fallback`` solves its tiers, each a choice of
which of the named row groups stay hard, become least squares or turn soft.
"""

from .collision_barrier import CollisionBarrier
from .equality_governor import EqualityGovernor
from .governor import Governor
from .hard_rows import HardRows
from .joint_box import JointBox
from .regularisation import Regularisation
from .stack import Block, Rows, Stack
from .target import SoftTarget

__all__ = ["Block", "CollisionBarrier", "EqualityGovernor", "Governor", "HardRows", "JointBox",
           "Regularisation", "Rows", "SoftTarget", "Stack"]
