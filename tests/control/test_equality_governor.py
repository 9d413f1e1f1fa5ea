"""The equality governor: the share of the box the equalities' velocity products take, its
rows on a fast held door, and the C core's rows and q̈ against the Python blocks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.control import native_core
from reactdsl.control.blocks.equality_governor import SHARE
from reactdsl.control.capacity import NullSpace
from reactdsl.control.controller import Controller
from reactdsl.control.targets import ModeTarget
from reactdsl.env.starts import StartSampler
from reactdsl.sim.state import State

ROOT = Path(__file__).resolve().parents[2]


def test_the_null_space_keeps_the_scaled_pseudo_inverse():
    """NullSpace.pinv: A_s⁺ of A diag(a), so y* = A_s⁺ b is the least-norm y with
    A diag(a) y = b; the rank cut drops the dependent row's direction."""
    rng = np.random.default_rng(3)
    a = rng.uniform(0.5, 4.0, 9)
    rows = rng.normal(size=(4, 9))
    rows[3] = rows[0] + rows[1]
    b = rows @ rng.normal(size=9)                 # consistent
    ns = NullSpace(a)
    ns.update(rows)
    y = ns.pinv @ b
    np.testing.assert_allclose(y, np.linalg.lstsq(rows * a, b, rcond=None)[0], atol=1e-12)
    np.testing.assert_allclose((rows * a) @ y, b, atol=1e-12)
    np.testing.assert_allclose(ns.pinv, np.linalg.pinv(rows * a, rcond=1e-9), atol=1e-12)
    ns.update(rows[:0])
    assert ns.pinv is None and ns.projector is None


@pytest.fixture(scope="module")
def pr2(tmp_path_factory: pytest.TempPathFactory):
    return compile_task(ROOT / "tasks" / "pr2.yaml", tmp_path_factory.mktemp("pr2"))


def _fast_held_door(pr2) -> State:
    """A valid state with the door held, moving along the grasp (q̇ in the null space of the
    equality rows) with the fastest robot joint at 1.45 rad/s of its 1.5."""
    labels = {m.label: m.index for m in pr2.graph.modes}
    mode = labels["door=door_grasp, lever=closed, valve=closed"]
    s = StartSampler(pr2).sample(np.random.default_rng(0), mode)
    ctl = Controller(pr2)
    f, jac, _, _, g, big_g, _ = ctl.hard.evaluate(mode, s.q, s.qd, 0.0)
    rows = np.concatenate((jac, big_g))[ctl.plans.eq_rows[mode]]
    null = np.linalg.svd(rows)[2][len(rows):]
    qd = null.T @ np.random.default_rng(11).normal(size=len(null))
    robot = np.array([c.owner == "robot" for c in pr2.world.coordinates])
    qd *= 1.45 / np.abs(qd[robot]).max()
    return State(s.q, qd, 0.0, mode)


def test_a_fast_held_door_gets_governor_rows_and_the_core_agrees(pr2):
    s = _fast_held_door(pr2)
    target = ModeTarget(pr2.graph.start)
    py = Controller(pr2)
    want = py.step(s.mode, target, s.q, s.qd, s.t)
    stack = py.last_stack
    y = py.null_space.pinv @ stack.eq_drift
    hot = int((np.abs(y) > SHARE).sum())
    assert hot > 0, np.abs(y).max()
    gov = stack.groups["governor"]
    assert len(gov.rhs) >= hot
    assert np.all(gov.rhs[-hot:] <= 0.0)          # each asks |y*_k| to shrink (or no more)
    if native_core.library() is None:
        pytest.skip(f"native core unavailable here: {native_core.unavailable_reason()}")
    core = Controller(pr2).native_core()
    assert core is not None
    core.exact_reference()
    qdd, ev = core.step(s.mode, target, s.q, s.qd, s.t)
    assert native_core.STATUS[ev.status] == want.status
    assert (ev.hard_rows, ev.target_rows, ev.collision_rows) == \
        (want.hard_rows, want.target_rows, want.collision_rows)
    scale = max(1.0, float(np.abs(want.qdd).max()))
    assert float(np.abs(qdd - want.qdd).max()) <= 1e-8 * scale
