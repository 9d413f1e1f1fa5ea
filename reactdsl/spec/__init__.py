"""The task DSL: pydantic models of a task file, a position-aware loader and its checks."""

from .errors import Problem, SpecError
from .load import load_task, load_text
from .task import TaskSpec

__all__ = ["Problem", "SpecError", "TaskSpec", "load_task", "load_text"]
