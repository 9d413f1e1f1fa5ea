"""The compiler pipeline: task file → world → mode graph → constraint stacks → compiled C.

``compile_task`` runs every stage, checks what no schema can (reachability, selectors, loop
closure), generates one CasADi function per mode,

    mode k: (q, q̇, t) -> (f, J, ḟ, f̈₀, g, G, ġ₀)     (see ``graph.derivatives``)

plus the goal region, compiles them into one shared library (cached by a hash of everything
that affects it) and writes ``graph.json`` beside the library and its manifest.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca

from . import __version__
from .codegen import Library, build_library
from .codegen.names import task_folder_name
from .files import atomic_write_text
from .graph.checks import CompileError, check_graph, check_loops, check_selectors
from .graph.collision_pairs import CollisionPlan, collision_plan
from .graph.consistency import check_modes
from .graph.derivatives import derivative_function, stack_expr
from .graph.export import graph_json
from .graph.modes import ModeGraph, expand
from .graph.stack import ConstraintLibrary, build_constraints
from .graph.symbols import SymbolicWorld
from .spec import TaskSpec, load_task
from .spec.urdf import resolve
from .world.assemble import World, assemble

Progress = Callable[[str], None]
_SOURCES = ("spec", "world", "graph", "codegen")


def mode_function_name(index: int) -> str:
    return f"mode_{index}"


@dataclass
class CompiledTask:
    """Everything the later stages (controllers, simulator, learning) need."""

    path: Path
    task: TaskSpec
    world: World
    symbols: SymbolicWorld
    graph: ModeGraph
    constraints: ConstraintLibrary
    collisions: CollisionPlan
    library: Library
    folder: Path
    timings_s: dict[str, float] = field(default_factory=dict)

    def mode_function(self, index: int):
        return self.library[mode_function_name(index)]


def _source_hash() -> str:
    """Hash of the modules whose code shapes the generated C."""
    h = hashlib.sha256()
    root = Path(__file__).resolve().parent
    for sub in _SOURCES:
        for p in sorted((root / sub).rglob("*.py")):
            h.update(p.relative_to(root).as_posix().encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def key_parts(task: TaskSpec, task_dir: Path) -> dict[str, object]:
    """Everything besides versions and flags that determines the generated library."""
    urdfs = {r.name: resolve(r.urdf.package, r.urdf.path, task_dir) for r in task.robots}
    return {
        "spec": json.loads(task.model_dump_json()),
        "urdf": {name: p.read_bytes() for name, p in urdfs.items()},
        "reactdsl": __version__,
        "sources": _source_hash(),
    }


def _functions(sw: SymbolicWorld, graph: ModeGraph, lib: ConstraintLibrary
               ) -> dict[str, ca.Function]:
    fns = {}
    for m in graph.modes:
        fns[mode_function_name(m.index)] = derivative_function(
            sw, mode_function_name(m.index), lib.of(m.index, level="position", bounds=False),
            lib.of(m.index, level="velocity", bounds=False))
    region = [lib.constraints[n] for n in lib.goal_region]
    fns["goal_region"] = ca.Function("goal_region", [sw.q, sw.qd, sw.t], [stack_expr(region)],
                                     ["q", "qd", "t"], ["f"])
    return fns


def default_output(task: TaskSpec) -> Path:
    return Path("build") / task_folder_name(task.name)


def compile_task(path: str | Path, out_dir: str | Path | None = None, *,
                 flags: list[str] | None = None, progress: Progress | None = None
                 ) -> CompiledTask:
    """Compile a task file; raise SpecError, CompileError or CodegenError on failure."""
    say = progress or (lambda _msg: None)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()

    def mark(step: str) -> None:
        nonlocal t0
        now = time.perf_counter()
        timings[step] = now - t0
        t0 = now

    path = Path(path)
    say("validating the task")
    task = load_task(path)
    task_dir = path.resolve().parent
    mark("validate")
    say("assembling the world (URDFs, geometry)")
    world = assemble(task, task_dir)
    mark("assemble")
    try:
        say("expanding modes")
        graph = expand(task)
        check_graph(graph)
        mark("modes")
        say("building constraints")
        sw = SymbolicWorld(world)
        lib = build_constraints(sw, graph)
        check_selectors(sw, graph)
        check_loops(sw, lib)
        check_modes(sw, graph, lib)
        collisions = collision_plan(world)
        mark("constraints")
    except CompileError as exc:
        raise exc.locate(task) from None
    folder = Path(out_dir) if out_dir is not None else default_output(task)
    library = build_library(lambda: _functions(sw, graph, lib), name=task.name,
                            key_parts=key_parts(task, task_dir), out_dir=folder, flags=flags,
                            progress=say)
    mark("codegen")
    say("writing graph.json")
    atomic_write_text(folder / "graph.json",
                      json.dumps(graph_json(world, graph, lib, collisions), indent=1) + "\n")
    mark("graph.json")
    return CompiledTask(path, task, world, sw, graph, lib, collisions, library, folder, timings)
