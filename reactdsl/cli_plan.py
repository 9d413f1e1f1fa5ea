"""The planner commands of the ``reactdsl`` command line: ``plan``, and the planner side of
``evaluate --planner`` (``evaluate_planner_command``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from .cli import app, err, out
from .cli_learning import Task, _user_errors
from .files import atomic_write_text

BudgetOpt = Annotated[float, typer.Option("--budget-s", min=0.1, help="Planning budget per "
                                          "plan, CPU seconds.")]


@app.command()
def plan(
    file: Task,
    seed: Annotated[int, typer.Option(help="Seed of the start state (rng([seed, 0]), as "
                                      "'reactdsl run') and of the search.")] = 0,
    budget_s: BudgetOpt = 60.0,
    output: Annotated[Path | None, typer.Option("--output", "-o", help="Write the plan "
                      "(JSON: controller sequence with switching conditions).")] = None,
) -> None:
    """Plan with the constraint planner (paper ref. [3]): a tree search over controller runs
    from a random valid start; prints the controller sequence and the planning time."""
    import numpy as np

    from .compiler import compile_task
    from .env.starts import StartSampler
    from .plan import ConstraintPlanner, PlannerConfig

    with _user_errors(file):
        compiled = compile_task(file)
        start = StartSampler(compiled).sample(np.random.default_rng([seed, 0]))
        planner = ConstraintPlanner(compiled, config=PlannerConfig(budget_s=budget_s))
        with err.status("planning", spinner="dots"):
            res = planner.plan(start, np.random.default_rng([seed, 0, 2]))
    if output is not None:
        atomic_write_text(output, json.dumps(res.to_json(), indent=1) + "\n")
    why = ", ".join(f"{k}: {v}" for k, v in sorted(res.rejected.items())) or "none"
    out.print(f"planning: {res.planning_s:.2f} s wall ({res.cpu_s:.2f} s CPU), "
              f"{res.nodes} nodes, {res.expansions} expansions (rejected: {why})",
              markup=False, soft_wrap=True)
    if res.plan is None:
        out.print(f"no plan found within {budget_s:g} CPU s; closest mode reached: "
                  f"{res.closest}", markup=False, soft_wrap=True)
        raise typer.Exit(1)
    out.print(f"plan: {len(res.plan.steps)} steps, {res.plan.planned_time_s:.2f} s simulated",
              markup=False)
    for k, step in enumerate(res.plan.steps, 1):
        out.print(f"  {k}. {step.describe()}", markup=False, soft_wrap=True)
    if output is not None:
        out.print(f"plan file: {output}", markup=False)


def evaluate_planner_command(file: Path, *, trials: int, seed: int, budget_s: float,
                             workers: int | None, output: Path | None) -> None:
    """``reactdsl evaluate FILE --planner``: the paper's protocol for the planner."""
    from .compiler import compile_task
    from .plan import PlannerConfig
    from .plan.protocol import evaluate_planner

    with _user_errors(file):
        compiled = compile_task(file)
        ev = evaluate_planner(file, trials=trials, seed=seed, workers=workers,
                              config=PlannerConfig(budget_s=budget_s))
    s = ev.summary()
    path = output or compiled.folder / f"planner-evaluation-seed{seed}.json"
    atomic_write_text(path, json.dumps(ev.to_json(), indent=1) + "\n")
    fmt = (lambda v: "-" if v is None else f"{v:.2f}")  # noqa: E731
    table = Table(title=f"{compiled.task.name}: constraint planner, {s['trials']} trials "
                  f"(plan from one start, execute from another)", title_justify="left")
    table.add_column("measure")
    table.add_column("value", justify="right")
    table.add_row("success", f"{100 * s['success_rate']:.1f} %")
    table.add_row("plans found", f"{100 * s['planning_success_rate']:.1f} %")
    table.add_row("execution time (s)", fmt(s["execution_time_s"]))
    table.add_row("planning time (s, wall / CPU)",
                  f"{fmt(s['planning_time_s'])} / {fmt(s['planning_cpu_s'])}")
    table.add_row("planning + execution (s)", fmt(s["planning_plus_execution_s"]))
    table.add_row("wall time (s)", f"{s['wall_s']:.0f} on {s['workers']} worker(s)")
    out.print(table)
    out.print(f"report: {path}", markup=False)
