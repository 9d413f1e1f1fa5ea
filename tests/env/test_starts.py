"""Random starts in any mode skip the modes that have no valid state, reproducibly; a start
clear on the hulls but overlapping in the controller's model is refused."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reactdsl.env.starts import NoValidState, StartSampler


def test_sample_any_skips_modes_without_states(lever) -> None:
    starts = StartSampler(lever)
    starts._probed = {0: False, 2: False}          # as if their probes had found nothing
    modes = {starts.sample_any(np.random.default_rng([7, i])).mode for i in range(6)}
    assert modes == {1}
    assert starts.has_states(1) and 1 in starts._probed


def test_sample_any_draws_do_not_depend_on_history(lever) -> None:
    a, b = StartSampler(lever), StartSampler(lever)
    for i in range(3):                              # b has drawn before, a has not
        b.sample_any(np.random.default_rng([9, i]))
    sa = a.sample_any(np.random.default_rng([3, 0]))
    sb = b.sample_any(np.random.default_rng([3, 0]))
    assert sa.mode == sb.mode and np.array_equal(sa.q, sb.q)


def test_no_mode_with_states_is_a_clear_error(lever) -> None:
    starts = StartSampler(lever)
    starts._probed = dict.fromkeys(range(starts.n_modes), False)
    with pytest.raises(NoValidState, match="no mode has a valid state"):
        starts.sample_any(np.random.default_rng(0))


def test_no_valid_start_names_the_colliding_pair(tmp_path, monkeypatch) -> None:
    """The box of tests/fixtures/good/check_problems.yaml starts inside a post: the error
    says which pair collides instead of only how many tries failed."""
    from pathlib import Path

    import reactdsl.api as rd
    from reactdsl.env import starts

    monkeypatch.setattr(starts, "MAX_TRIES", 100)  # every try fails the same way
    fixture = Path(__file__).resolve().parents[1] / "fixtures" / "good" / "check_problems.yaml"
    c = rd.compile(fixture, tmp_path / "build")
    with pytest.raises(NoValidState) as info:
        StartSampler(c).sample(np.random.default_rng(0))
    msg = str(info.value)
    assert msg.startswith("no valid state of mode 'box=on_table' in 100 tries: ")
    assert "most often: box x post (" in msg and "'reactdsl check'" in msg


def test_a_start_overlapping_in_the_controllers_model_is_refused(tmp_path) -> None:
    """dual, trial 3 of the seed-0 starts: the hulls were above the margin while the right
    hand's capsule was 11 mm into a wall (the controller would start inside its own rows)."""
    from reactdsl.compiler import compile_task
    from reactdsl.control.collision import CollisionRows

    c = compile_task(Path(__file__).resolve().parents[2] / "tasks" / "dual.yaml", tmp_path)
    model = CollisionRows(c.world, c.collisions, c.graph, -1e-3, 0.0)
    state = StartSampler(c).sample(np.random.default_rng([0, 3]))
    assert len(model.rows(state.q, np.zeros_like(state.q), state.t, state.mode)[0]) == 0
