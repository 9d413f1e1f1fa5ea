"""The ``reactdsl`` command line."""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

try:  # recent typer vendors click; its usage errors are not click's classes
    from typer._click.exceptions import ClickException
except ImportError:  # pragma: no cover - older typer uses click itself
    from click.exceptions import ClickException

from . import __version__
from .errors import ReactdslError
from .files import atomic_write_text
from .spec import SpecError, load_task

app = typer.Typer(
    name="reactdsl",
    help="Compile declarative manipulation tasks into reactive controllers.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
out = Console(highlight=False, soft_wrap=True)
err = Console(stderr=True, highlight=False, soft_wrap=True)

EXIT_INVALID = 2
EXIT_INTERRUPTED = 130
"""Ctrl-C: 128 + SIGINT, as shells report a process killed by it."""


def _version(value: bool) -> None:
    if value:
        out.print(f"reactdsl {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
) -> None:
    """reactdsl: a task DSL and compiler for reactive robot manipulation."""


MAX_PROBLEMS = 50
"""Problems printed per file; a garbage file would otherwise print thousands."""


def report(exc: SpecError) -> None:
    """Print a file's problems, one ``file:line:col: field: message`` line each."""
    for p in exc.problems[:MAX_PROBLEMS]:
        err.print(p.format(), markup=False, emoji=False, soft_wrap=True)
    hidden = len(exc.problems) - MAX_PROBLEMS
    if hidden > 0:
        err.print(f"... and {hidden} more problem(s) in {exc.problems[0].file}", markup=False,
                  soft_wrap=True)


def os_error(exc: OSError) -> str:
    """``cannot write 'x': Permission denied`` from an ``OSError`` (no errno numbers)."""
    what = exc.strerror or str(exc) or type(exc).__name__
    names = [n for n in (exc.filename, exc.filename2) if n is not None]
    return f"{what}: {' -> '.join(repr(str(n)) for n in names)}" if names else what


@contextmanager
def user_errors(file: Path | str | None) -> Iterator[None]:
    """Bad input of any kind: a clear message and exit code 2, never a traceback.

    ``SpecError``: every problem as ``file:line:col``; any other ``ReactdslError``: one line
    ``FILE: error: message``; ``OSError`` (an output that cannot be written, a folder that is a
    file): the operation, the reason and the path."""
    where = f"{file}: " if file is not None else ""
    try:
        yield
    except SpecError as exc:
        report(exc)
        raise typer.Exit(EXIT_INVALID) from None
    except ReactdslError as exc:
        # a compile-stage error names the construct's file:line:col itself
        located = hasattr(exc, "locate") and file is not None
        err.print(exc.format(file) if located else f"{where}error: {exc}", markup=False,
                  soft_wrap=True)
        raise typer.Exit(EXIT_INVALID) from None
    except OSError as exc:
        if isinstance(exc, ConnectionError):  # a cluster that is not there: callers decide
            raise
        err.print(f"{where}error: {os_error(exc)}", markup=False, soft_wrap=True)
        raise typer.Exit(EXIT_INVALID) from None


def output_folder(option: str, path: Path | None) -> None:
    """Refuse (exit 2) an output folder option that names an existing non-folder."""
    if path is None:
        return
    try:
        not_a_folder = path.exists() and not path.is_dir()
    except OSError as exc:  # a name too long, a loop of links
        err.print(f"{option}: {os_error(exc)}", markup=False, soft_wrap=True)
        raise typer.Exit(EXIT_INVALID) from None
    if not_a_folder:
        err.print(f"{option}: '{path}' is a file, not a folder; name a folder (it is created "
                  f"if missing)", markup=False, soft_wrap=True)
        raise typer.Exit(EXIT_INVALID)


@app.command()
def validate(
    files: Annotated[list[Path], typer.Argument(help="Task files (YAML).", show_default=False)],
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="Print problems only.")] = False,
) -> None:
    """Check task files: schema, names, URDFs. Prints every problem as file:line:col.

    Exits 0 when all files are valid and 2 otherwise."""
    bad = 0
    for f in files:
        try:
            load_task(f)
        except SpecError as exc:
            bad += 1
            report(exc)
            continue
        except ReactdslError as exc:
            bad += 1
            err.print(f"{f}: error: {exc}", markup=False, soft_wrap=True)
            continue
        if not quiet:
            out.print(f"{f}: ok", markup=False)
    if bad:
        err.print(f"{bad} of {len(files)} file(s) invalid", markup=False)
        raise typer.Exit(EXIT_INVALID)


@app.command()
def info(file: Annotated[Path, typer.Argument(help="Task file (YAML).")]) -> None:
    """Validate a task file and show what it declares: robots, joints kept, DoF of q, modes
    and transitions."""
    from .graph.describe import describe
    from .graph.modes import expand
    from .spec.summary import summarize

    task = _load_or_exit(file)
    with user_errors(file):
        s = summarize(task, file.resolve().parent)
    table = Table(title=f"task '{s.name}' ({file})", title_justify="left")
    for col in ("part", "what", "DoF"):
        table.add_column(col)
    for r in s.robots:
        base = " + planar base" if r.base_dof else ""
        table.add_row(f"robot {r.name}", f"{r.urdf}, {len(r.joints)} joints{base}", str(r.dof))
    for name, dof in s.object_dof.items():
        table.add_row(f"object {name}", "", str(dof))
    table.add_row("total", f"{s.placements} placements, {s.grasps} grasps, "
                  f"{s.constraints} extra constraints, {s.loops} loop closures", str(s.dof))
    out.print(table)
    out.print(describe(expand(task), s), markup=False)


@app.command(name="compile")
def compile_(
    file: Annotated[Path, typer.Argument(help="Task file (YAML).")],
    output: Annotated[Path | None, typer.Option(
        "--output", "-o", help="Folder for the library, graph.json and manifest.json "
        "[default: build/<task name> in the current folder].")] = None,
    flag: Annotated[list[str] | None, typer.Option(
        "--flag", help="C compiler flag (repeatable) [default: -O1].")] = None,
) -> None:
    """Compile a task: modes, constraints and their derivatives as a C shared library."""
    from .compiler import compile_task

    output_folder("--output", output)
    with user_errors(file), err.status("compiling", spinner="dots") as status:
        done = compile_task(file, output, flags=flag or None,
                            progress=lambda msg: status.update(f"{file}: {msg}"))
    lib = done.library
    rows = sum(c.rows for c in done.constraints.constraints.values() if not c.bounds)
    total = sum(done.timings_s.values())
    how = "from the cache" if lib.from_cache else "compiled"
    out.print(f"{file}: {len(done.graph.modes)} modes, {len(done.graph.transitions)} "
              f"transitions, q has {done.world.nq} coordinates, {len(done.constraints.constraints)}"
              f" constraints ({rows} rows), {len(lib.functions)} functions {how} in "
              f"{total:.2f} s -> {done.folder}", markup=False, soft_wrap=True)


@app.command()
def graph(
    file: Annotated[Path, typer.Argument(help="Task file (YAML).")],
    output: Annotated[Path, typer.Option("--output", "-o", help="Picture to write: .svg, .png "
                                         "or .dot.")] = Path("graph.svg"),
) -> None:
    """Draw the mode graph the compiler derives (start and goal marked)."""
    from .graph.checks import CompileError, check_graph
    from .graph.modes import expand
    from .viz.modegraph import SUPPORTED, render

    if output.suffix.lower() not in SUPPORTED:
        err.print(f"--output: cannot write '{output.suffix or output.name}'; use one of "
                  f"{', '.join(SUPPORTED)}", markup=False)
        raise typer.Exit(EXIT_INVALID)
    task = _load_or_exit(file)
    with user_errors(file):
        g = expand(task)
        render(g, output, f"{task.name}: {len(g.modes)} modes, {len(g.transitions)} "
               f"transitions")
    out.print(f"wrote {output} ({len(g.modes)} modes, {len(g.transitions)} transitions, "
              f"start mode {g.start}, {len(g.goal)} goal mode(s))", markup=False)
    try:
        check_graph(g)
    except CompileError as exc:
        err.print(exc.locate(task).format(file, warning=True), markup=False, soft_wrap=True)


def _load_or_exit(file: Path):
    with user_errors(file):
        return load_task(file)


@app.command()
def schema(
    output: Annotated[Path, typer.Option("--output", "-o", help="Where to write it.")] = Path(
        "schemas/task.schema.json"),
    check: Annotated[bool, typer.Option("--check", help="Exit 1 if the file is out of date.")
                     ] = False,
) -> None:
    """Write the JSON Schema of task files (for editors and other tools)."""
    from .spec.schema import schema_text

    text = schema_text()
    if check:
        try:
            current = output.read_text(encoding="utf-8") if output.is_file() else ""
        except (OSError, UnicodeDecodeError):
            current = ""
        if current != text:
            err.print(f"{output} is out of date; run 'reactdsl schema -o {output}'",
                      markup=False)
            raise typer.Exit(1)
        out.print(f"{output}: up to date", markup=False)
        return
    with user_errors(None):
        atomic_write_text(output, text)
    out.print(f"wrote {output}", markup=False)


from . import cli_check  # noqa: E402,F401,I001  (registers check)
from . import cli_learning, cli_plan  # noqa: E402,F401  (register train, run, evaluate, plan)


def main() -> None:
    """Console entry point: no traceback reaches the user for bad input or an interrupt.

    Ctrl-C (SIGINT) anywhere, start-up included (``reactdsl/__init__`` installs a quiet
    handler for the console script until this point), ends with one line ``interrupted`` on
    stderr and exit code 130. What is out of reach: the interpreter's own start-up before
    ``reactdsl/__init__`` runs (``site`` and the environment's ``.pth`` files, a few tens of
    ms), where Python itself reports the interrupt."""
    rc: object = 0
    try:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        try:
            rc = app(standalone_mode=False)
        except ClickException as exc:
            exc.show()
            rc = exc.exit_code
        # the work is done: a Ctrl-C while the interpreter shuts down must not kill it silently
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except (KeyboardInterrupt, typer.Abort):
        _interrupted()
    if rc == EXIT_INTERRUPTED:
        # typer turns a KeyboardInterrupt inside a command into a silent Exit(130); no command
        # of reactdsl exits 130 on its own, so this is an interrupt that printed nothing yet
        _interrupted()
    sys.exit(rc if isinstance(rc, int) else 0)


def _interrupted() -> None:
    """One line on stderr, exit code 130; a second Ctrl-C meanwhile changes nothing."""
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread (an embedding caller): nothing to ignore there
        pass
    try:
        sys.stderr.flush()
    except BaseException:  # noqa: BLE001 - a closed stream
        pass
    try:
        # straight to the descriptor: a console caught mid-write may print nothing
        os.write(2, b"interrupted\n")
    except OSError:
        pass
    sys.exit(EXIT_INTERRUPTED)


if __name__ == "__main__":  # python -m reactdsl.cli: run the package's module, not a copy
    from reactdsl.cli import main as _main  # the commands registered themselves on that one

    _main()
