"""Objects as placement surfaces of objects: a box in a drawer, a cube on the box. The placed
object rides along in the constraint graph: its no-slip and contact rows are relative to the
supporting object, whatever moves that one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import reactdsl.api as rd
from reactdsl.control.targets import ModeTarget
from reactdsl.graph.modes import expand
from reactdsl.spec import SpecError, load_task, load_text

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "good" / "drawer_stack.yaml"


@pytest.fixture(scope="module")
def compiled(tmp_path_factory: pytest.TempPathFactory) -> rd.CompiledTask:
    return rd.compile(FIXTURE, tmp_path_factory.mktemp("surfaces") / "ds")


def _x(c: rd.CompiledTask, q: np.ndarray, obj: str) -> np.ndarray:
    i = rd.joints(c).index(f"{obj}/x")
    return q[i:i + 3]


def test_nominal_start_stacks_on_the_supports(compiled: rd.CompiledTask) -> None:
    s = rd.start_state(compiled)
    np.testing.assert_allclose(_x(compiled, s.q, "box"), [0.6, 0.15, 0.15 + 0.04])
    np.testing.assert_allclose(_x(compiled, s.q, "cube"), [0.6, 0.15, 0.19 + 0.03 + 0.02])
    assert rd.simulator(compiled, s).mode_holds(s.mode)


def test_the_no_slip_rows_make_the_stack_ride_the_drawer(compiled: rd.CompiledTask) -> None:
    """In the pull mode the velocity-level rows g(q, q̇) of the box and the cube vanish only
    when both move with the drawer: the drawer at v (along its axis, −x) with box and cube
    still violates them; with box and cube at ẋ = −v they hold."""
    pull = rd.mode(compiled, {"drawer": "pull", "box": "in_drawer", "cube": "on_box"})
    s = rd.random_state(compiled, pull, seed=0)
    names = rd.joints(compiled)
    fn = compiled.mode_function(pull)
    t = np.array([0.0])
    still = s.qd.copy()
    still[names.index("drawer")] += 0.1
    g_still = np.array(fn.call_views(s.q, still, t)[4]).ravel()  # views: copy before reuse
    along = still.copy()
    along[names.index("box/x")] -= 0.1
    along[names.index("cube/x")] -= 0.1
    g_along = np.array(fn.call_views(s.q, along, t)[4]).ravel()
    assert g_still.size >= 6  # x, y, yaw no-slip of the box and of the cube
    assert np.abs(g_still).max() > 0.09
    assert np.abs(g_along).max() < 1e-9


def test_pulling_the_drawer_carries_the_box_and_the_cube(compiled: rd.CompiledTask) -> None:
    pull = rd.mode(compiled, {"drawer": "pull", "box": "in_drawer", "cube": "on_box"})
    s = rd.random_state(compiled, pull, seed=0)
    sim = rd.simulator(compiled, s)
    drawer = rd.joints(compiled).index("drawer")
    d0, box0, cube0 = s.q[drawer], _x(compiled, s.q, "box"), _x(compiled, s.q, "cube")
    sim.run(ModeTarget(rd.mode(compiled, {"drawer": "open", "box": "in_drawer",
                                          "cube": "on_box"})), 1.0)
    moved = sim.state.q[drawer] - d0
    assert moved > 1e-3  # the drawer opens (along −x); how far depends on the arm's start
    np.testing.assert_allclose(_x(compiled, sim.state.q, "box") - box0, [-moved, 0, 0],
                               atol=2e-4)
    np.testing.assert_allclose(_x(compiled, sim.state.q, "cube") - cube0, [-moved, 0, 0],
                               atol=2e-4)
    assert sim.mode_holds(pull)


def test_objects_never_rest_on_each_other_in_a_ring() -> None:
    text = FIXTURE.read_text().replace(
        "      on_spot: {surface: spot, offset: {xyz: [0, 0, 0.03]}}",
        "      on_spot: {surface: spot, offset: {xyz: [0, 0, 0.03]}}\n"
        "      on_cube: {surface: cube, offset: {xyz: [0, 0, 0.05]}}")
    graph = expand(load_text(text, "t.yaml", FIXTURE.parent))
    labels = {m.label for m in graph.modes}
    assert "drawer=closed, box=on_cube, cube=on_spot" in labels
    assert "drawer=closed, box=on_cube, cube=on_box" not in labels
    assert "drawer=closed, box=on_cube, cube=pick" in labels  # the box rides the held cube
    # box=on_cube adds: drawer closed/open x cube on_spot/pick, and drawer=pull x cube on_spot
    assert len(graph.modes) == len(expand(load_task(FIXTURE)).modes) + 5


def test_a_surface_on_an_object_is_checked() -> None:
    for old, new, msg in (
        ("surface: box/top", "surface: box/tip", "object 'box' has no handle 'tip'; did you "
         "mean 'top'?"),
        ("surface: drawer", "surface: box", "object 'box' cannot rest on itself"),
    ):
        with pytest.raises(SpecError, match=msg):
            load_text(FIXTURE.read_text().replace(old, new), "t.yaml", FIXTURE.parent)
