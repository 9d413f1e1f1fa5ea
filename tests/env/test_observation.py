"""The observation map: its layout, and the time entry only where the world depends on t."""

from __future__ import annotations

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.env import ObservationMap
from reactdsl.env.observation import observes_time, time_entry
from reactdsl.sim.state import State

from .conftest import LEVER

SPINNER = """
frames:
  - {name: spinner, xyz: [1.0, 1.0, 0.0], motion: {angular: {axis: [0, 0, 1], rate: 0.2}}}
"""


def _state(compiled, t: float) -> State:
    nq = compiled.world.nq
    return State(q=np.zeros(nq), qd=np.zeros(nq), t=t, mode=compiled.graph.start)


def test_auto_leaves_the_time_out_of_a_task_without_moving_frames(lever) -> None:
    assert observes_time(lever)  # the default is the paper's observation, with t
    assert not observes_time(lever, "auto")
    obs = ObservationMap(lever, 60.0, time=False)
    n, m = lever.world.nq, len(lever.graph.modes)
    assert obs.dim == 2 * n + m and obs.to_json()["time"] is False
    early, late = obs(_state(lever, 1.0)), obs(_state(lever, 500.0))
    np.testing.assert_array_equal(early, late)  # the same state at any time
    assert early[2 * n + lever.graph.start] == 1.0 and early[2 * n:].sum() == 1.0


def test_always_puts_the_normalised_time_before_the_mode(lever) -> None:
    assert observes_time(lever, "always") and not observes_time(lever, "never")
    obs = ObservationMap(lever, 60.0, time=True)
    n = lever.world.nq
    o = obs(_state(lever, 15.0))
    assert obs.dim == 2 * n + 1 + len(lever.graph.modes)
    assert o[2 * n] == pytest.approx(2 * 15.0 / 60.0 - 1)
    assert o[2 * n + 1 + lever.graph.start] == 1.0
    assert obs(_state(lever, 1e6))[2 * n] == 5.0  # clipped to the space's bound


def test_auto_observes_time_once_a_frame_moves(tmp_path) -> None:
    task = tmp_path / "spinning.yaml"
    text = LEVER.read_text()
    assert "\nframes:" not in text  # else the block below would be a second key
    task.write_text(text + SPINNER)
    compiled = compile_task(task, tmp_path / "build")
    assert compiled.world.frames.moving() == ["spinner"]
    assert observes_time(compiled, "auto")
    obs = ObservationMap(compiled, 60.0, time=observes_time(compiled, "auto"))
    assert obs.dim == 2 * compiled.world.nq + 1 + len(compiled.graph.modes)
    assert not observes_time(compiled, "never")


def test_a_bad_setting_and_a_bad_record_are_refused(lever) -> None:
    with pytest.raises(ValueError, match="'auto', 'always' or 'never'"):
        observes_time(lever, "sometimes")
    assert time_entry({"lo": []}) is True  # recorded before the choice existed: t observed
    with pytest.raises(TypeError, match="true or false"):
        time_entry({"time": "yes"})
