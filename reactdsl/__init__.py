"""reactdsl: task-specification DSL and compiler for reactive manipulation."""
__version__ = "0.1.0"

ENV_ID = "reactdsl/Task-v0"


def _register_env() -> None:
    """``gymnasium.make("reactdsl/Task-v0", task=PATH)`` after ``import reactdsl`` (only the
    entry point string is stored: nothing heavy is imported here)."""
    try:
        import gymnasium
    except ImportError:  # pragma: no cover - gymnasium is a dependency
        return
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(ENV_ID, entry_point="reactdsl.env.task_env:TaskEnv")


_register_env()
