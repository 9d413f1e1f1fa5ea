"""What the measure sees: pairs a mode does not check (they touch) are measured too, on the
true shapes, so a carried part passing through a table shows (dual's cube went 23–43 mm into
the right table before controller revision 5, and no figure said so)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from reactdsl.graph.modes import expand
from reactdsl.learn.disturb.measure import CONTACT_DEPTH_TOL, Measure
from reactdsl.spec import load_task
from reactdsl.world.assemble import assemble
from reactdsl.world.transforms import se3

TASKS = Path(__file__).resolve().parents[3] / "tasks"


@pytest.fixture(scope="module")
def dual():
    task = load_task(TASKS / "dual.yaml")
    return task, assemble(task, TASKS), expand(task)


def _env(dual, depth: float, label: str) -> SimpleNamespace:
    """A held cube ``depth`` (m) into the right table (top z = 0.15 at (0.45, 0.40))."""
    task, world, graph = dual
    cube = next(o for o in task.objects if o.name == "cube")
    q = world.neutral()
    i = world.index("cube/x")
    local = se3(cube.joint).inverse() * pin.SE3(np.eye(3),
                                                np.array([0.45, 0.40, 0.185 - depth]))
    q[i:i + 6] = [*local.translation, *pin.rpy.matrixToRpy(local.rotation)[::-1]]
    mode = next(m.index for m in graph.modes if m.label == label)
    state = SimpleNamespace(q=q, qd=np.zeros_like(q), t=0.0, mode=mode)
    return SimpleNamespace(world=world, state=state,
                           compiled=SimpleNamespace(task=task, graph=graph))


@pytest.mark.parametrize("depth", [0.0, 0.02])
def test_a_held_part_in_the_table_is_measured(dual, depth):
    m = Measure()
    m.start(_env(dual, depth, "cube=right_side"))
    r = m.report()
    assert r["max_contact_depth_m"] == pytest.approx(depth, abs=1e-6)
    assert r["pass_through_steps"] == int(depth > CONTACT_DEPTH_TOL)
    if depth:
        assert r["contact_depth_pair"] == "cube/geom0 – right_table/geom0"
    # the clearance is over the checked pairs; the cube × table pair is not one of them
    assert "right_table" not in r["closest_pair"] or "cube" not in r["closest_pair"]


def test_a_placed_part_touching_its_support_is_no_pass_through(dual):
    m = Measure()
    m.start(_env(dual, 0.0005, "cube=on_right"))
    r = m.report()
    assert r["max_contact_depth_m"] < CONTACT_DEPTH_TOL and r["pass_through_steps"] == 0
