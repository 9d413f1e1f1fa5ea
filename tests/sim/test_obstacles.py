"""An obstacle that appears at run time: every controller keeps clear of it from then on."""

from __future__ import annotations

import numpy as np
import pytest

from reactdsl.control.collision import CollisionRows
from reactdsl.control.controller import Controller
from reactdsl.control.targets import ModeTarget
from reactdsl.graph.checks import nominal_start
from reactdsl.graph.collision_pairs import collision_plan
from reactdsl.sim.obstacles import ObstacleError, parse_obstacle, with_obstacle
from reactdsl.sim.simulator import Simulator
from reactdsl.sim.state import State

RADIUS = 0.05


def _start(c) -> State:
    q0 = nominal_start(c.symbols)
    return State(q0, np.zeros_like(q0), 0.0, c.graph.start)


def _tool(c, q) -> np.ndarray:
    import pinocchio as pin

    data = c.world.model.createData()
    pin.framesForwardKinematics(c.world.model, data, q)
    return data.oMf[c.world.frame_id("arm/hand")].translation.copy()


def _obstacle_distance(world, c, sim_states) -> float:
    checker = CollisionRows(world, collision_plan(world), c.graph, c.task.collision.margin, 1e9,
                            link_shapes="hull")
    worst = np.inf
    for s in sim_states:
        d = checker.rows(s.q, s.qd, s.t, s.mode)[0]
        names = checker.row_names()
        mine = [x for x, (a, b) in zip(d, names, strict=True) if "ball/" in a or "ball/" in b]
        worst = min(worst, min(mine, default=np.inf))
    return float(worst)


def _grasp_run(c, sim, held: int, seconds: float) -> list[State]:
    states = []
    for _ in range(round(seconds / sim.dt)):
        sim.step(ModeTarget(held))
        states.append(sim.state.copy())
    return states


@pytest.fixture(scope="module")
def lever(compiled):
    return compiled("lever")


def test_controllers_avoid_an_obstacle_added_at_run_time(lever) -> None:
    c = lever
    held = next(m.index for m in c.graph.modes if m.held())
    free = Simulator(c, Controller(c), _start(c))
    path = _grasp_run(c, free, held, 3.0)
    # a ball on the tool's path, half-way between the start and the grasp
    centre = _tool(c, path[len(path) // 4].q)
    ball = {"name": "ball", "xyz": centre.tolist(), "geometry": [{"sphere": RADIUS}]}
    world = with_obstacle(c.world, parse_obstacle(ball))
    assert _obstacle_distance(world, c, path) < 0.0  # without its rows the arm hits it

    sim = Simulator(c, Controller(c), _start(c))
    sim.step(ModeTarget(held))
    sim.add_obstacle(ball)
    states = _grasp_run(c, sim, held, 6.0)
    assert _obstacle_distance(sim.world, c, states) >= c.task.collision.margin - 1e-3
    assert all(np.all(np.isfinite(s.q)) for s in states)


def test_bad_obstacles_are_clear_errors(lever) -> None:
    with pytest.raises(ObstacleError, match="geometry"):
        parse_obstacle({"name": "x", "geometry": []})
    with pytest.raises(ObstacleError, match="exists already"):
        with_obstacle(lever.world, parse_obstacle({"name": "wall",
                                                   "geometry": [{"sphere": 0.1}]}))
