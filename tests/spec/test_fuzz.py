"""Fuzzing the task loader: whatever the input, it loads or raises SpecError, nothing else.

Mutations of tasks/lever.yaml (keys deleted, values replaced by random types, random keys
inserted, text truncated or spliced with random bytes) and random YAML-ish text.
Deterministic by default; REACTDSL_FUZZ_EXAMPLES=N sets the examples per test and
REACTDSL_FUZZ_RANDOM=1 draws fresh random examples (for bug hunting).
"""

from __future__ import annotations

import copy
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from reactdsl.spec import SpecError, TaskSpec, load_text

ROOT = Path(__file__).resolve().parents[2]
LEVER = ROOT / "tasks" / "lever.yaml"
LEVER_TEXT = LEVER.read_text()
LEVER_DATA = yaml.safe_load(LEVER_TEXT)
EXAMPLES = int(os.environ.get("REACTDSL_FUZZ_EXAMPLES", "150"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None,
                derandomize="REACTDSL_FUZZ_RANDOM" not in os.environ,
                suppress_health_check=[HealthCheck.too_slow])


def _paths(node: Any, path: tuple = ()) -> list[tuple]:
    out = [path]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*path, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += _paths(v, (*path, i))
    return out


PATHS = _paths(LEVER_DATA)


def _at(data: Any, path: tuple) -> Any:
    for part in path:
        data = data[part]
    return data


MAPPING_PATHS = [p for p in PATHS if isinstance(_at(LEVER_DATA, p), dict)]
FIELD_NAMES = sorted({str(p[-1]) for p in PATHS if p and isinstance(p[-1], str)})

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**30, 10**30),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(["arm", "lever", "world", "arm/hand", "lever/grip", "closed", "open",
                     "tool0", "held", "", " ", "a b", "x" * 70]),
)
values = st.recursive(
    scalars,
    lambda inner: st.lists(inner, max_size=4)
    | st.dictionaries(st.one_of(st.sampled_from(FIELD_NAMES), st.text(max_size=6)), inner,
                      max_size=3),
    max_leaves=8,
)
mutation = st.one_of(
    st.tuples(st.just("delete"), st.sampled_from(PATHS[1:]), st.none()),
    st.tuples(st.just("replace"), st.sampled_from(PATHS), values),
    st.tuples(st.just("insert"), st.sampled_from(MAPPING_PATHS),
              st.tuples(st.one_of(st.sampled_from(FIELD_NAMES), st.text(min_size=1, max_size=8)),
                        values)),
)


def _mutate(data: Any, muts: list) -> Any:
    data = copy.deepcopy(data)
    for kind, path, arg in muts:
        try:
            parent = _at(data, path[:-1]) if path else None
            if kind == "delete":
                del parent[path[-1]]
            elif kind == "replace":
                if not path:
                    data = arg
                else:
                    parent[path[-1]] = arg
            else:
                target = _at(data, path)
                if isinstance(target, dict):
                    target[arg[0]] = arg[1]
        except (KeyError, IndexError, TypeError):
            continue  # an earlier mutation removed or retyped this path
    return data


def check_loads_or_spec_error(text: str | bytes) -> TaskSpec | None:
    """The property: a TaskSpec or a SpecError whose problems are well-formed lines."""
    try:
        return load_text(text, "fuzz.yaml", LEVER.parent)
    except SpecError as exc:
        assert exc.problems, "a SpecError must hold at least one problem"
        for p in exc.problems:
            assert p.line >= 1 and p.column >= 1, p
            line = p.format()
            assert line.startswith(f"fuzz.yaml:{p.line}:{p.column}: "), line
            assert "\n" not in line and "\r" not in line, line
        return None


@FUZZ
@given(st.lists(mutation, min_size=1, max_size=3))
def test_mutated_lever_data(muts: list) -> None:
    data = _mutate(LEVER_DATA, muts)
    check_loads_or_spec_error(yaml.safe_dump(data, allow_unicode=True, sort_keys=False))


@FUZZ
@given(st.integers(0, len(LEVER_TEXT)))
def test_truncated_lever_text(cut: int) -> None:
    check_loads_or_spec_error(LEVER_TEXT[:cut])


@FUZZ
@given(st.integers(0, len(LEVER_TEXT)), st.binary(min_size=1, max_size=16))
def test_lever_text_with_random_bytes(at: int, junk: bytes) -> None:
    raw = LEVER_TEXT.encode()
    check_loads_or_spec_error(raw[:at] + junk + raw[at:])


@FUZZ
@given(st.binary(max_size=200))
def test_random_bytes(data: bytes) -> None:
    check_loads_or_spec_error(data)


TOKENS = [*"ab01:-[]{},&*!|>'\"#%@`?. \t\n\r\\<~", "name", "robots", "start", "goal", "---",
          "\n  ", "- ", ": ", "<<", "!!str", "!!python/none", "&a", "*a", "1e400", ".nan"]
YAMLISH = st.lists(st.sampled_from(TOKENS), max_size=60).map("".join)


@FUZZ
@given(st.one_of(YAMLISH, st.text(max_size=80)))
def test_random_yaml_text(text: str) -> None:
    check_loads_or_spec_error(text)


def test_lever_itself_loads() -> None:
    assert check_loads_or_spec_error(LEVER_TEXT) is not None


def _cli_exe() -> list[str]:
    exe = Path(sys.executable).with_name("reactdsl")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "reactdsl.cli"]


@settings(max_examples=5, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(mutation, min_size=1, max_size=3), st.integers(0, len(LEVER_TEXT)))
def test_cli_on_mutants(tmp_path_factory, muts: list, cut: int) -> None:
    folder = tmp_path_factory.mktemp("fuzz")
    mutant = yaml.safe_dump(_mutate(LEVER_DATA, muts), allow_unicode=True, sort_keys=False)
    files = [folder / "mutant.yaml", folder / "cut.yaml"]
    files[0].write_text(mutant)
    files[1].write_text(LEVER_TEXT[:cut])
    r = subprocess.run([*_cli_exe(), "validate", *map(str, files)], capture_output=True,
                       text=True, timeout=60, cwd=ROOT)
    assert r.returncode in (0, 2), r.stdout + r.stderr
    assert "Traceback" not in r.stdout + r.stderr
