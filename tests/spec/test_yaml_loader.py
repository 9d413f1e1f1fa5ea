"""The loader reads YAML 1.2 core-schema scalars and puts every problem at its own position."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from reactdsl.spec import SpecError, load_text
from reactdsl.spec.yaml_loader import load_yaml

ROOT = Path(__file__).resolve().parents[2]
LEVER = (ROOT / "tasks" / "lever.yaml").read_text()

CORE = [
    ("1:30", "1:30"), ("0x10", "0x10"), ("0o17", "0o17"), ("010", 10), ("-0", 0), ("+12", 12),
    ("yes", "yes"), ("off", "off"), ("True", True), ("FALSE", False), ("~", None),
    ("Null", None), ("1e3", 1000.0), ("1.", 1.0), (".5", 0.5), ("-.INF", -math.inf),
    ("2024-01-01", "2024-01-01"), ("1_000", "1_000"), ("0b11", "0b11"), ('"0x10"', "0x10"),
    ("!!float 3", 3.0), ("!!str 12", "12"),
]


@pytest.mark.parametrize(("text", "value"), CORE, ids=[c[0] for c in CORE])
def test_plain_scalars_follow_the_yaml_1_2_core_schema(text: str, value) -> None:
    got = load_yaml(f"v: {text}\n", "x.yaml").data["v"]
    assert got == value and type(got) is type(value)


def test_nan_and_explicit_mismatch() -> None:
    assert math.isnan(load_yaml("v: .NaN\n", "x").data["v"])
    with pytest.raises(SpecError, match="1:4: v: cannot read the value 'yes'"):
        load_yaml("v: !!bool yes\n", "x")


def test_sexagesimal_is_not_a_number() -> None:
    text = LEVER.replace("velocity: 1.5", "velocity: 1:30")
    with pytest.raises(SpecError, match=r"velocity: expected a number, got '1:30'"):
        load_text(text, "t.yaml", ROOT / "tasks")


def _line_of(text: str, needle: str) -> int:
    return text[: text.index(needle)].count("\n") + 1


def test_lone_surrogate_in_description_is_refused_at_its_place() -> None:
    text = "\n".join('description: "\\ud800 a lever"' if line.startswith("description:")
                     else line for line in LEVER.splitlines()) + "\n"
    line = _line_of(text, "description:")
    with pytest.raises(SpecError) as exc:
        load_text(text, "t.yaml", ROOT / "tasks")
    (p,) = exc.value.problems
    assert (p.line, p.field) == (line, "description") and "lone surrogate" in p.message


def test_bad_key_with_a_surrogate_is_reported_on_its_own_line() -> None:
    text = LEVER + '"bad\\udc00key": 1\n'
    with pytest.raises(SpecError) as exc:
        load_text(text, "t.yaml", ROOT / "tasks")
    (p,) = exc.value.problems
    assert p.line == text.count("\n") and "lone surrogate" in p.message


def test_utf32_is_called_utf32() -> None:
    for bom, enc in ((b"\xff\xfe\x00\x00", "utf-32-le"), (b"\x00\x00\xfe\xff", "utf-32-be")):
        with pytest.raises(SpecError, match="UTF-32"):
            load_yaml(bom + "name: x\n".encode(enc), "x")
    with pytest.raises(SpecError, match="UTF-16"):
        load_yaml(b"\xff\xfe" + "name: x\n".encode("utf-16-le"), "x")
