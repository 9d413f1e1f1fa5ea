"""The Gymnasium environment generated from a compiled task (``reactdsl/Task-v0``)."""

from .actions import ActionSet
from .goal import GoalSet
from .observation import ObservationMap
from .starts import NoValidState, StartSampler
from .task_env import TaskEnv

__all__ = ["ActionSet", "GoalSet", "NoValidState", "ObservationMap", "StartSampler",
           "TaskEnv"]
