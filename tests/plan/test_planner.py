"""The constraint planner solves the lever, its plan replays, its branches end for the
stated reasons, and ``reactdsl plan`` prints the plan."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from reactdsl.cli import app
from reactdsl.control.targets import ConfigTarget, ModeTarget
from reactdsl.env.starts import StartSampler
from reactdsl.plan import ConstraintPlanner, Plan, PlannerConfig, execute, goal_distances
from reactdsl.plan.planner import Reject
from reactdsl.plan.tree import Node
from reactdsl.sim.simulator import Simulator

ROOT = Path(__file__).resolve().parents[2]
LEVER = str(ROOT / "tasks" / "lever.yaml")
# the node budget, not the clock, bounds these searches: reproducible on a loaded machine
SMALL = PlannerConfig(budget_s=300.0, max_nodes=80)


def test_goal_distances_follow_the_mode_graph(compiled) -> None:
    c = compiled("lever")
    h = goal_distances(c)
    closed, open_ = c.graph.find({"lever": "closed"})[0], c.graph.goal[0]
    held = next(m.index for m in c.graph.modes if m.held())
    assert (h[open_], h[held], h[closed]) == (0, 1, 2)


def test_planner_solves_the_lever_and_the_plan_replays(compiled) -> None:
    c = compiled("lever")
    start = StartSampler(c).sample(np.random.default_rng([1, 0]))
    planner = ConstraintPlanner(c, config=SMALL)
    res = planner.plan(start, np.random.default_rng([1, 0, 2]))
    assert res.success, res.rejected
    plan = res.plan
    assert plan.start_mode == start.mode and res.nodes <= SMALL.max_nodes
    kinds = {s.kind for s in plan.steps}
    assert "mode" in kinds and plan.steps[-1].kind == "mode"
    assert plan.steps[-1].target in c.graph.goal and plan.steps[-1].until == "switch"
    assert abs(sum(s.duration_s for s in plan.steps) - plan.planned_time_s) < 1e-6
    # a plan is data: it survives JSON and replays from its own start
    again = Plan.from_json(json.loads(json.dumps(plan.to_json())))
    planner.controller.reset()
    ex = execute(again, Simulator(c, planner.controller, start.copy()), planner.goal, 60.0)
    assert ex.success and ex.modes[0] == c.graph.modes[start.mode].label
    assert ex.time_s <= plan.planned_time_s + 5.0


def test_a_run_that_does_not_move_ends_the_branch(compiled) -> None:
    c = compiled("lever")
    start = StartSampler(c).sample(np.random.default_rng([2, 0]))
    planner = ConstraintPlanner(c, config=SMALL)
    node = Node(start, -1, None, 0.0, False, 2)
    try:
        planner._expand(node, 0, ConfigTarget(start.q.copy()))  # already there: no motion
    except Reject as why:
        assert str(why) == "no progress"
    else:
        raise AssertionError("a run that stays put was accepted")
    held = next(m.index for m in c.graph.modes if m.held())
    child = planner._expand(node, 0, ModeTarget(held))  # towards the grasp: it moves
    assert child.parent == 0 and child.duration_s > 0.0
    assert np.abs(child.state.q - start.q).max() > SMALL.min_motion


def test_plan_command_prints_the_plan(tmp_path: Path) -> None:
    out = tmp_path / "plan.json"
    res = CliRunner().invoke(app, ["plan", LEVER, "--seed", "1", "--budget-s", "120",
                                   "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert "planning:" in res.output and "k_σ' → lever=open" in res.output
    data = json.loads(out.read_text())
    assert data["success"] and data["plan"]["steps"]


def test_plan_command_bad_task_is_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nrobots: 3\n")
    res = CliRunner().invoke(app, ["plan", str(bad)])
    assert res.exit_code == 2 and "Traceback" not in res.output
