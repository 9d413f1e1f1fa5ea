"""Configuration targets reach unbounded angles the short way round, in Python and C."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.control import native_core
from reactdsl.control.controller import Controller
from reactdsl.control.targets import ConfigTarget, config_error
from reactdsl.graph.checks import nominal_start

ROOT = Path(__file__).resolve().parents[2]


def test_config_error_wraps_only_the_flagged_angles():
    q = np.array([3.0, 3.0, 0.5, -3.1])
    target = np.array([-3.0, -3.0, 0.25, 3.1])
    wrap = np.array([True, False, True, True])
    e = config_error(q, target, wrap)
    np.testing.assert_allclose(e, [6.0 - 2 * np.pi, 6.0, 0.25, -6.2 + 2 * np.pi], atol=1e-15)
    assert np.all(np.abs(e[wrap]) <= np.pi)
    # a whole turn and more away is still the short way
    np.testing.assert_allclose(config_error(np.array([0.1 + 4 * np.pi]), np.array([0.0]),
                                            np.array([True])), [0.1], atol=1e-12)


@pytest.fixture(scope="module")
def pr2(tmp_path_factory: pytest.TempPathFactory):
    return compile_task(ROOT / "tasks" / "pr2.yaml", tmp_path_factory.mktemp("pr2"))


def test_continuous_joint_turns_the_short_way(pr2):
    """r_forearm_roll_joint (continuous in the PR2's URDF) at 3 rad, its target at −3 rad:
    the controller accelerates it upwards, through π (0.28 rad), not down by 6 rad; the C
    core computes the same q̈."""
    i = pr2.world.index("pr2/r_forearm_roll_joint")
    assert pr2.world.coordinates[i].wraps
    q = nominal_start(pr2.symbols)
    q[i] = 3.0
    goal = q.copy()
    goal[i] = -3.0
    target, qd, mode = ConfigTarget(goal), np.zeros(pr2.world.nq), pr2.graph.start
    py = Controller(pr2).step(mode, target, q, qd, 0.0)
    assert py.qdd[i] > 0.0
    unwrapped = Controller(pr2)
    unwrapped.target_block.wrap[:] = False
    assert unwrapped.step(mode, target, q, qd, 0.0).qdd[i] < 0.0   # what it did before
    if native_core.library() is None:
        pytest.skip(f"native core unavailable here: {native_core.unavailable_reason()}")
    core = Controller(pr2).native_core()
    assert core is not None
    core.exact_reference()
    qdd, _ = core.step(mode, target, q, qd, 0.0)
    np.testing.assert_allclose(qdd, py.qdd, rtol=0, atol=1e-8 * max(1.0, np.abs(py.qdd).max()))
