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


def _quiet_interrupt_at_startup() -> None:
    """For the ``reactdsl`` console script only: Ctrl-C while modules load (about a second)
    exits with one line and code 130 instead of an import traceback; ``cli.main`` puts
    Python's handler back once it can catch ``KeyboardInterrupt`` itself."""
    import os
    import signal
    import sys
    import threading

    def stop(_signum, _frame):
        os.write(2, b"interrupted\n")
        os._exit(130)

    if (os.path.basename(sys.argv[0] if sys.argv else "") == "reactdsl"
            and threading.current_thread() is threading.main_thread()):
        signal.signal(signal.SIGINT, stop)


_quiet_interrupt_at_startup()
_register_env()
