"""The constraint-planner baseline (paper ref. [3]): tree search over controller runs."""

from .plan import Execution, Plan, Step, execute
from .planner import ConstraintPlanner, PlannerConfig, PlanResult, goal_distances

__all__ = ["ConstraintPlanner", "Execution", "Plan", "PlanResult", "PlannerConfig", "Step",
           "execute", "goal_distances"]
