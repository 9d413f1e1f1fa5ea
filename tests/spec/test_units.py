"""Unit tests of the DSL pieces: poses, the YAML loader's positions and limits."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from reactdsl.spec import SpecError
from reactdsl.spec.common import PoseFields
from reactdsl.spec.errors import did_you_mean, dotted
from reactdsl.spec.yaml_loader import load_yaml


def _quat_from_rpy(r: float, p: float, y: float) -> list[float]:
    cr, sr = math.cos(r / 2), math.sin(r / 2)
    cp, sp = math.cos(p / 2), math.sin(p / 2)
    cy, sy = math.cos(y / 2), math.sin(y / 2)
    return [sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy]


@given(st.floats(-3.0, 3.0), st.floats(-1.5, 1.5), st.floats(-3.0, 3.0))
def test_quaternion_round_trips_to_rpy(r: float, p: float, y: float) -> None:
    pose = PoseFields(quat=_quat_from_rpy(r, p, y))
    assert pose.rotation_rpy() == pytest.approx((r, p, y), abs=1e-6)


def test_positions_are_one_based_and_keys_are_tracked() -> None:
    loc = load_yaml("a:\n  b: [1, 2]\n  c: x\n", "t.yaml")
    assert loc.values[("a", "b", 1)] == (2, 10)
    assert loc.keys[("a", "c")] == (3, 3)
    assert loc.position(("a", "zz")) == (2, 3)


def test_alias_bomb_is_refused_quickly() -> None:
    lines = ['a: &a ["x","x","x","x","x","x","x","x","x","x"]']
    for i in range(1, 9):
        prev, cur = chr(ord("a") + i - 1), chr(ord("a") + i)
        lines.append(f"{cur}: &{cur} [" + ",".join([f"*{prev}"] * 10) + "]")
    with pytest.raises(SpecError, match="expands to more than"):
        load_yaml("\n".join(lines), "bomb.yaml")


def test_did_you_mean() -> None:
    assert did_you_mean("grpper", ["gripper", "handle"]) == "; did you mean 'gripper'?"
    assert did_you_mean("zzz", ["a", "b"]) == "; expected one of 'a', 'b'"
    assert dotted(("robots", 0, "urdf", "path")) == "robots[0].urdf.path"
