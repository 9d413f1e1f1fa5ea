"""reactdsl: task-specification DSL and compiler for reactive manipulation."""
__version__ = "0.1.0"
