"""``reactdsl check``: sample every mode of a task and name what blocks it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from .cli import EXIT_INVALID, app, err, out, report
from .files import atomic_write_text
from .spec import SpecError

SHOWN = 3
"""Colliding pairs listed per mode or state (the most frequent first)."""


def _pairs(counter, total: int) -> str:
    return "; ".join(f"{a} x {b} ({n}/{total})" for (a, b), n in counter.most_common(SHOWN))


@app.command()
def check(
    file: Annotated[Path, typer.Argument(help="Task file (YAML).")],
    samples: Annotated[int, typer.Option("--samples", "-n", min=1, help="Valid states wanted "
                                         "per mode.")] = 10,
    tries: Annotated[int, typer.Option("--tries", min=1, help="Candidates drawn per mode at "
                                       "most.")] = 100,
    seed: Annotated[int, typer.Option("--seed", min=0, help="Random seed.")] = 0,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Folder of the compiled "
                                                "task [default: build/<task name> in the "
                                                "current folder].")] = None,
    json_out: Annotated[Path | None, typer.Option("--json", help="Also write the report as "
                                                  "JSON to this file.")] = None,
) -> None:
    """Compile a task, sample valid states in every mode and report the acceptance rate and
    the body pairs that collide in each mode, placement, grasp and at the start.

    Exits 0 when every mode has a valid state, 1 when some mode has none, 2 on an invalid or
    uncompilable task."""
    from .check import check_task
    from .codegen import CodegenError
    from .compiler import compile_task
    from .graph.checks import CompileError

    try:
        with err.status("compiling", spinner="dots") as status:
            compiled = compile_task(file, output, progress=lambda m: status.update(f"{file}: {m}"))
            rep = check_task(compiled, samples=samples, tries=tries, seed=seed,
                             progress=lambda m: status.update(f"{file}: sampling {m}"))
    except SpecError as exc:
        report(exc)
        raise typer.Exit(EXIT_INVALID) from None
    except CompileError as exc:
        err.print(exc.format(file), markup=False, soft_wrap=True)
        raise typer.Exit(EXIT_INVALID) from None
    except CodegenError as exc:
        err.print(f"{file}: error: {exc}", markup=False, soft_wrap=True)
        raise typer.Exit(EXIT_INVALID) from None

    def say(line: str) -> None:
        out.print(line, markup=False, soft_wrap=True)

    say(f"{file}: {len(rep.modes)} modes, margin {rep.margin} m, up to {tries} candidates per "
        "mode (feasible: collision checks of candidates meeting the constraints and limits, "
        "a repaired candidate counts twice; accepted: also clear of collisions)")
    for m in rep.modes:
        line = (f"  mode {m.index} ({m.label}): {m.accepted}/{m.tries} accepted "
                f"({100 * m.acceptance:.0f} %), {m.feasible} feasible")
        if m.collisions:
            line += f"; colliding: {_pairs(m.collisions, m.feasible)}"
        if m.feasible == 0:
            line += "; no candidate met the constraints (a placement, grasp or loop cannot hold)"
        say(line)
    for s in rep.states:
        if not s.collisions:
            continue
        say(f"  {s.kind} {s.obj}={s.state}: colliding {_pairs(s.collisions, s.feasible)}")
        own = s.blocked_by_own()
        if own:
            bodies = sorted({b for p, _ in own for b in p if b in s.own_bodies})
            say(f"    grasp '{s.state}' is blocked by the gripper's own collision bodies "
                f"({', '.join(bodies)}); move the grasp pose away from them or list them in "
                "the grasp's 'contacts'")
    if rep.start_collisions:
        pairs = "; ".join(f"{a} x {b} ({d:.3f} m)" for (a, b), d in rep.start_collisions)
        say(f"  nominal start: below the margin: {pairs}")
    bad = rep.unsampled
    if json_out is not None:
        atomic_write_text(json_out, json.dumps(rep.to_json(), indent=1) + "\n")
    if bad:
        err.print(f"{file}: {len(bad)} mode(s) without a valid state in {tries} tries: "
                  + "; ".join(m.label for m in bad), markup=False, soft_wrap=True)
        raise typer.Exit(1)
    say(f"{file}: every mode has valid states")
