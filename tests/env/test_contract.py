"""The env's contract: integer actions in range, checked states, drops, obstacles, options."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reactdsl.env import TaskEnv
from reactdsl.sim.state import State


@pytest.fixture(scope="module")
def env(lever) -> TaskEnv:
    e = TaskEnv(lever)
    e.reset(seed=0)
    return e


BAD_ACTIONS = [2.7, 0.5, 1.0, True, False, "1", math.nan, None, -1, 10**6, np.float64(1.0),
               np.bool_(True), np.array([1, 2]), np.array(1.0), [1], object()]


@pytest.mark.parametrize("action", BAD_ACTIONS, ids=repr)
def test_anything_but_an_integer_in_range_is_refused(env, action) -> None:
    before = env.state.copy()
    with pytest.raises(ValueError, match=r"action must be an integer in 0\.\.\d+"):
        env.step(action)
    assert env.state.t == before.t  # nothing was simulated


@pytest.mark.parametrize("action", [0, np.int64(0), np.uint8(0), np.array(0), np.array([0])],
                         ids=repr)
def test_python_and_numpy_integers_are_actions(lever, action) -> None:
    e = TaskEnv(lever)
    e.reset(seed=1)
    e.steps_per_decision = 2  # the contract, not the motion, is under test
    e.step(action)
    assert e.state.t > 0


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"q": [math.nan] * 7}, r"q\[0\] is nan"),
    ({"q": [0.0] * 6}, r"q must have shape \(7,\)"),
    ({"qd": [0, 0, 0, math.inf, 0, 0, 0]}, r"qd\[3\] is inf"),
    ({"q": "0000000"}, "q must be 7 finite numbers"),
    ({"q": None, "t": math.nan}, "t must be a finite number"),
    ({"t": -1.0}, "t must be a finite number ≥ 0.0"),
    ({"q": [0.0] * 7, "t": "1"}, "t must be a finite number"),
])
def test_set_state_checks_everything_before_setting_anything(env, kwargs, match) -> None:
    before = env.state.copy()
    with pytest.raises(ValueError, match=match):
        env.sim.set_state(**kwargs)
    np.testing.assert_array_equal(env.state.q, before.q)
    assert env.state.t == before.t
    assert np.all(np.isfinite(env.observe()))


@pytest.mark.parametrize(("args", "match"), [
    (("levr", "open"), "no object 'levr'.*did you mean 'lever'"),
    ((None, "open"), "object must be a name"),
    (("lever", "opn"), "no placement 'opn'.*did you mean 'open'"),
    (("lever", "open", [math.nan]), r"q_object\[0\] is nan"),
    (("lever", "open", [0.1, 0.2]), r"q_object must have shape \(1,\)"),
])
def test_drop_checks_names_and_values(env, args, match) -> None:
    before = env.state.copy()
    with pytest.raises(ValueError, match=match):
        env.sim.drop(*args)
    np.testing.assert_array_equal(env.state.q, before.q)
    assert env.state.mode == before.mode


@pytest.mark.parametrize(("options", "match"), [
    ({"mode": -1}, r"mode must be an integer in 0\.\.2"),
    ({"mode": 99}, r"mode must be an integer in 0\.\.2"),
    ({"mode": "mode_-1"}, "not a mode of task 'lever'"),
    ({"mode": 0.5}, "mode must be an integer"),
    ({"mode": True}, "mode must be an integer"),
    ({"modes": 0}, r"unknown reset option\(s\) \['modes'\]"),
    ({"state": "start"}, "state must be a reactdsl.sim.State"),
    ({"world": 3}, "must be a reactdsl World"),
    ([("mode", 0)], "options must be a dict"),
])
def test_reset_options_are_checked(lever, options, match) -> None:
    e = TaskEnv(lever)
    with pytest.raises(ValueError, match=match):
        e.reset(seed=0, options=options)


def test_reset_state_must_be_finite_and_sized(lever, env) -> None:
    e = TaskEnv(lever)
    good = env.state.copy()
    for bad, match in (
            (State(np.full(7, math.nan), good.qd, 0.0, good.mode), r"state\.q\[0\] is nan"),
            (State(good.q[:3], good.qd, 0.0, good.mode), r"state\.q must have shape"),
            (State(good.q, good.qd, math.inf, good.mode), "state.t must be a finite"),
            (State(good.q, good.qd, 0.0, 7), r"mode must be an integer in 0\.\.2")):
        with pytest.raises(ValueError, match=match):
            e.reset(options={"state": bad})
    obs, _ = e.reset(options={"state": good, "mode": None})
    assert np.all(np.isfinite(obs))
    obs, info = e.reset(seed=0, options={"mode": "lever=open"})
    assert info["mode_label"] == "lever=open"


@pytest.mark.parametrize(("description", "match"), [
    (None, "obstacle must be a mapping"),
    ([1, 2], "obstacle must be a mapping"),
    ({"name": "b", "xyz": [math.nan, 0, 0], "geometry": [{"box": [0.1, 0.1, 0.1]}]},
     "finite"),
    ({"name": "b", "geometry": [{"box": [math.inf, 0.1, 0.1]}]}, "finite"),
    ({"name": "b", "geometry": [{"sphere": 0.1}], "colour": "red"}, "colour"),
])
def test_add_obstacle_checks_its_description(env, description, match) -> None:
    with pytest.raises(ValueError, match=match):
        env.add_obstacle(description)
