"""The action set's JSON form (policy files and data sets store it)."""

from __future__ import annotations

import json

import numpy as np

from reactdsl.control.targets import ConfigTarget, ModeTarget
from reactdsl.env.actions import ActionSet


def test_round_trip_keeps_targets_and_the_width_of_an_empty_target_list() -> None:
    full = ActionSet(("a=x", "a=y"), np.arange(6.0).reshape(2, 3))
    back = ActionSet.from_json(json.loads(json.dumps(full.to_json())))
    assert back.modes == full.modes and np.array_equal(back.configs, full.configs)
    assert "coordinates" not in full.to_json()  # data identities of such sets are unchanged
    empty = ActionSet(("a=x",), np.zeros((0, 7)))  # random_targets: 0
    back = ActionSet.from_json(json.loads(json.dumps(empty.to_json())))
    assert back.configs.shape == (0, 7) and len(back) == 1
    assert isinstance(back.target(0), ModeTarget)
    assert isinstance(full.target(2), ConfigTarget)
