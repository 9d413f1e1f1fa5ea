"""reactdsl: task-specification DSL and compiler for reactive manipulation."""


def _quiet_interrupt_at_startup() -> None:
    """For the command line only (the ``reactdsl`` console script, ``python -m reactdsl``):
    Ctrl-C while modules load (about a second) exits with one line and code 130 instead of an
    import traceback; ``cli.main`` puts Python's handler back once it can catch
    ``KeyboardInterrupt`` itself.

    Runs first in the package (only modules the interpreter has already loaded are used), so
    the part of start-up it cannot cover is Python's own: the interpreter and ``site`` with
    the environment's ``.pth`` files, before any reactdsl code runs."""
    import os
    import signal
    import sys

    argv = getattr(sys, "orig_argv", None) or sys.argv
    script = os.path.basename(sys.argv[0]) if sys.argv else ""
    as_module = any(a == "-m" and b in ("reactdsl", "reactdsl.cli")
                    for a, b in zip(argv, argv[1:], strict=False))
    if script != "reactdsl" and not (as_module and sys.argv[:1] == ["-m"]):
        return

    def stop(_signum, _frame):
        os.write(2, b"interrupted\n")
        os._exit(130)

    try:
        signal.signal(signal.SIGINT, stop)
    except ValueError:  # not the main thread: an embedding program owns the signals
        pass


_quiet_interrupt_at_startup()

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
