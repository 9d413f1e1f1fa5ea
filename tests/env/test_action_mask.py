"""The reachable-action mask: which actions each tracked mode allows, its JSON form, the
action set that carries it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from reactdsl.env.action_mask import ActionMask, ActionMaskError
from reactdsl.env.actions import ActionSet


def test_reachable_allows_own_mode_neighbours_and_every_random_target() -> None:
    # a chain 0 - 1 - 2 with 2 random targets
    mask = ActionMask.reachable([[1], [0, 2], [1]], 2)
    assert mask.allowed.tolist() == [[True, True, False, True, True],
                                     [True, True, True, True, True],
                                     [False, True, True, True, True]]
    obs = np.array([[0.3, -0.2, 1, 0, 0], [0.1, 0.0, 0, 0, 1]], dtype=np.float32)
    assert mask.modes_of(obs).tolist() == [0, 2]
    q = np.array([[5.0, 1, 9, 2, 3], [9.0, 1, 2, 3, 4]])
    masked = mask.apply(q, obs)
    assert masked[0, 2] == -np.inf and masked[1, 0] == -np.inf
    assert np.argmax(masked, axis=1).tolist() == [0, 4]
    assert mask.of_obs(obs[0]).shape == (5,)


def test_json_round_trip_and_malformed_masks_refused() -> None:
    mask = ActionMask.reachable([[1], [0, 2], [1]], 2)
    back = ActionMask.from_json(json.loads(json.dumps(mask.to_json())), 3, 5)
    assert np.array_equal(back.allowed, mask.allowed)
    for bad in ([], {"kind": "all"}, {"kind": "reachable", "switches": [[0], [1]]},
                {"kind": "reachable", "switches": [[0], [1], [3]]},
                {"kind": "reachable", "switches": [[0], [True], [2]]},
                {"kind": "reachable", "switches": [[0], "1", [2]]}):
        with pytest.raises(ActionMaskError):
            ActionMask.from_json(bad, 3, 5)
    with pytest.raises(ActionMaskError, match="at least one"):
        ActionMask(np.zeros((2, 2), dtype=bool))


def test_lever_action_set_carries_the_mask_of_its_graph(lever) -> None:
    graph = lever.graph
    plain = ActionSet.from_task(lever, 0, 3, mask="none")
    assert plain.mask is None and "mask" not in plain.to_json()
    assert plain.allowed_in(graph.start).tolist() == list(range(len(plain)))
    masked = ActionSet.from_task(lever, 0, 3, mask="reachable")
    n = masked.n_modes
    for m in graph.modes:
        allowed = masked.allowed_in(m.index)
        assert set(allowed[allowed < n].tolist()) == {m.index, *graph.neighbours(m.index)}
        assert set(allowed[allowed >= n].tolist()) == set(range(n, n + 3))
    # the lever's goal mode is not a neighbour of its start mode: the mask has work to do
    assert not set(graph.goal) & {graph.start, *graph.neighbours(graph.start)}
    back = ActionSet.from_json(json.loads(json.dumps(masked.to_json())))
    assert back.mask is not None and np.array_equal(back.mask.allowed, masked.mask.allowed)
    assert np.array_equal(back.configs, masked.configs)  # same targets with and without
    with pytest.raises(ValueError, match="unknown action mask"):
        ActionSet.from_task(lever, 0, 3, mask="some")
