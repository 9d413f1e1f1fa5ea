"""A trained switching policy at run time: the policy file, greedy and rollout decisions."""

from .bundle import Policy, PolicyError
from .rollout import Decider, Decision, RolloutConfig, parse_detours

__all__ = ["Decider", "Decision", "Policy", "PolicyError", "RolloutConfig", "parse_detours"]
