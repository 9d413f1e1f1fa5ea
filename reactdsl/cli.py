"""The ``reactdsl`` command line."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from . import __version__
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
        if not quiet:
            out.print(f"{f}: ok", markup=False)
    if bad:
        err.print(f"{bad} of {len(files)} file(s) invalid", markup=False)
        raise typer.Exit(EXIT_INVALID)


@app.command()
def info(file: Annotated[Path, typer.Argument(help="Task file (YAML).")]) -> None:
    """Validate a task file and show what it declares: robots, joints kept, DoF of q."""
    from .spec.summary import summarize

    task = _load_or_exit(file)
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


@app.command(name="compile")
def compile_(
    file: Annotated[Path, typer.Argument(help="Task file (YAML).")],
    output: Annotated[Path | None, typer.Option(
        "--output", "-o", help="Folder for the library, graph.json and manifest.json "
        "[default: build/<task name>].")] = None,
    flag: Annotated[list[str] | None, typer.Option(
        "--flag", help="C compiler flag (repeatable) [default: -O1].")] = None,
) -> None:
    """Compile a task: modes, constraints and their derivatives as a C shared library."""
    from .codegen import CodegenError
    from .compiler import compile_task
    from .graph.checks import CompileError

    try:
        with err.status("compiling", spinner="dots") as status:
            done = compile_task(file, output, flags=flag or None,
                                progress=lambda msg: status.update(f"{file}: {msg}"))
    except SpecError as exc:
        report(exc)
        raise typer.Exit(EXIT_INVALID) from None
    except (CompileError, CodegenError) as exc:
        err.print(f"{file}: error: {exc}", markup=False, soft_wrap=True)
        raise typer.Exit(EXIT_INVALID) from None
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
    g = expand(task)
    render(g, output, f"{task.name}: {len(g.modes)} modes, {len(g.transitions)} transitions")
    out.print(f"wrote {output} ({len(g.modes)} modes, {len(g.transitions)} transitions, "
              f"start mode {g.start}, {len(g.goal)} goal mode(s))", markup=False)
    try:
        check_graph(g)
    except CompileError as exc:
        err.print(f"{file}: warning: {exc}", markup=False, soft_wrap=True)


def _load_or_exit(file: Path):
    try:
        return load_task(file)
    except SpecError as exc:
        report(exc)
        raise typer.Exit(EXIT_INVALID) from None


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
        current = output.read_text() if output.is_file() else ""
        if current != text:
            err.print(f"{output} is out of date; run 'reactdsl schema -o {output}'",
                      markup=False)
            raise typer.Exit(1)
        out.print(f"{output}: up to date", markup=False)
        return
    atomic_write_text(output, text)
    out.print(f"wrote {output}", markup=False)


from . import cli_learning, cli_plan  # noqa: E402,F401  (register train, run, evaluate, plan)


def main() -> None:
    """Console entry point: no traceback reaches the user for bad input."""
    try:
        app()
    except KeyboardInterrupt:
        err.print("interrupted")
        sys.exit(130)


if __name__ == "__main__":
    main()
