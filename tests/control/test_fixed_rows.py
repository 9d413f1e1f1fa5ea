"""Hard inequality rows that the equality rows fix are left free, in Python and in C.

On delta a box set down 0.49 mm outside its belt region (inside the switch tolerance of
1 mm) made every main QP of the mode infeasible for the rest of the episode: the belt's
no-slip rows fix the box's y, and the region row asked to pull it back in."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.control import native_core
from reactdsl.control.controller import Controller
from reactdsl.control.targets import ModeTarget
from reactdsl.env.starts import StartSampler

ROOT = Path(__file__).resolve().parents[2]
MODE = "box1=on_carrier, box2=on_carrier, box3=on_belt"
BELT_Y = -0.3          # tasks/delta.yaml: the belt frame; region y in [-0.06, 0.06]


@pytest.fixture(scope="module")
def outside(tmp_path_factory: pytest.TempPathFactory):
    """delta in MODE with box3 0.5 mm beyond its belt region (a valid state otherwise)."""
    c = compile_task(ROOT / "tasks" / "delta.yaml", tmp_path_factory.mktemp("fixed"))
    mode = next(m.index for m in c.graph.modes if m.label == MODE)
    state = StartSampler(c).sample(np.random.default_rng(0), mode)
    names = [co.name for co in c.world.coordinates]
    state.q[names.index("box3/y")] = BELT_Y + 0.06 + 5e-4
    return c, state


def test_python_controller_solves_with_the_fixed_region_row_free(outside) -> None:
    c, s = outside
    ctl = Controller(c, solver="daqp")
    res = ctl.step(s.mode, ModeTarget(s.mode), s.q, s.qd, s.t)
    assert res.status == "solved"
    rhs = ctl.last_stack.groups["inequality"].rhs
    # every inequality of this mode is a resting box's (region, upright): all fixed
    assert len(rhs) == 14 and np.isinf(rhs).all()
    # the box stays on the belt: its y is the equalities' (no pull back into the region)
    names = [co.name for co in c.world.coordinates]
    assert abs(res.qdd[names.index("box3/y")]) < 1e-6


@pytest.mark.skipif(native_core.library() is None, reason="native core unavailable here")
def test_native_core_does_the_same(outside) -> None:
    c, s = outside
    py = Controller(c)
    core = Controller(c).native_core()
    assert core is not None
    core.exact_reference()
    want = py.step(s.mode, ModeTarget(s.mode), s.q, s.qd, s.t)
    qdd, ev = core.step(s.mode, ModeTarget(s.mode), s.q, s.qd, s.t)
    assert native_core.STATUS[ev.status] == want.status == "solved"
    assert np.max(np.abs(qdd - want.qdd)) <= 1e-8 * max(1.0, np.max(np.abs(want.qdd)))
