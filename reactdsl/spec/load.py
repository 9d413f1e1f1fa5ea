"""Loading a task file: read, parse YAML with positions, validate, cross-check.

``load_task(path)`` returns a ``TaskSpec`` or raises ``SpecError`` holding every problem at
once, each with file, line, column and field path.
"""

from __future__ import annotations

import datetime
import math
import types
import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from .checks import check
from .errors import PathT, Problem, SpecError, did_you_mean, dotted
from .task import TaskSpec
from .yaml_loader import MAX_FILE_BYTES, TOO_BIG, Located, load_yaml

TYPE_NAMES = {
    "literal_error": None,  # the choices, from the error's context
    "list_type": "a list",
    "tuple_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
    "string_type": "a string",
    "float_type": "a number",
    "float_parsing": "a number",
    "int_type": "a whole number",
    "int_parsing": "a whole number",
    "int_from_float": "a whole number",
    "int_parsing_size": "a whole number",
    "bool_type": "true or false",
    "bool_parsing": "true or false",
}
"""Pydantic error types that mean 'the value has the wrong type', and what was expected."""

BOUNDS = {
    "greater_than": ("greater than", "gt"),
    "greater_than_equal": ("at least", "ge"),
    "less_than": ("less than", "lt"),
    "less_than_equal": ("at most", "le"),
}


def _inner_types(tp: Any) -> list[Any]:
    """Unwrap Annotated / Optional / Union / list / dict to the types they contain."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        return _inner_types(typing.get_args(tp)[0])
    if origin in (typing.Union, types.UnionType):
        return [t for a in typing.get_args(tp) for t in _inner_types(a)]
    return [tp]


def _model_at(path: PathT) -> type[BaseModel] | None:
    """The pydantic model that validates the mapping at ``path`` (for unknown-key hints)."""
    current: list[Any] = [TaskSpec]
    for part in path:
        nxt: list[Any] = []
        for tp in current:
            origin = typing.get_origin(tp)
            if isinstance(tp, type) and issubclass(tp, BaseModel) and isinstance(part, str):
                f = tp.model_fields.get(part)
                if f is not None:
                    nxt.extend(_inner_types(f.annotation))
            elif origin is list and isinstance(part, int):
                nxt.extend(_inner_types(typing.get_args(tp)[0]))
            elif origin is dict and isinstance(part, str):
                nxt.extend(_inner_types(typing.get_args(tp)[1]))
        current = nxt
    models = [t for t in current if isinstance(t, type) and issubclass(t, BaseModel)]
    return models[0] if models else None


def _field_description(path: PathT) -> str:
    """The description of the model field at ``path``, or ''."""
    if not path:
        return ""
    model = _model_at(path[:-1])
    f = model.model_fields.get(str(path[-1])) if model is not None else None
    return (f.description or "").strip() if f is not None else ""


def _data_path(loc: tuple, data: Any) -> tuple[PathT, bool, tuple[int, str] | None]:
    """Split a pydantic ``loc`` into the path of the data it addresses, whether it points at a
    mapping key (``[key]``), and where a union member tag appeared (data depth, tag)."""
    out: list[str | int] = []
    node = data
    at_key = False
    union: tuple[int, str] | None = None
    last = len(loc) - 1
    for i, part in enumerate(loc):
        if part == "[key]" and i == last and out:
            at_key = True
        elif isinstance(node, dict) and part in node:
            out.append(part)
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            out.append(part)
            node = node[part]
        elif isinstance(node, dict) and isinstance(part, str) and i == last and part.isidentifier():
            out.append(part)  # a missing field: the path names it
            node = None
        elif union is None and isinstance(part, str):
            union = (len(out), part)  # a union member's tag, not data
    return tuple(out), at_key, union


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def describe_value(value: Any) -> str:
    """How a loaded YAML value reads in a message."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and not math.isfinite(value):
        return ".nan" if math.isnan(value) else (".inf" if value > 0 else "-.inf")
    if isinstance(value, int | float | str):
        return _short(value)
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)} item{'s' if len(value) != 1 else ''}"
    if isinstance(value, datetime.date):
        return f"the date {value.isoformat()}"
    if isinstance(value, bytes):
        return "binary data"
    return _short(value)


def _expected(err: dict) -> str | None:
    """For a wrong-type error, what was expected; None for other errors."""
    kind = err["type"]
    if kind not in TYPE_NAMES:
        return None
    if kind == "literal_error":
        return err.get("ctx", {}).get("expected", "one of the allowed values")
    return TYPE_NAMES[kind]


def _type_message(expected: list[str], value: Any) -> str:
    joiner = ", or " if any(" or " in e for e in expected) else " or "
    msg = f"expected {joiner.join(expected)}, got {describe_value(value)}"
    if isinstance(value, str) and value:
        choices = [c.strip().strip("'") for e in expected if e.startswith("'")
                   for c in e.replace(" or ", ",").split(",")]
        hint = did_you_mean(value, choices) if choices else ""
        if hint.startswith("; did you mean"):
            msg += hint
    if expected == ["a string"] and isinstance(value, int | float | datetime.date):
        msg += "; quote it to make it a string"
    return msg


def _message(err: dict, path: PathT, at_key: bool) -> str:
    """A readable message for one pydantic error that is not a wrong-type error."""
    kind = err["type"]
    msg = err["msg"]
    value = err.get("input")
    ctx = err.get("ctx", {})
    if kind == "missing":
        desc = _field_description(path).split(". ")[0].rstrip(".")
        desc = f" ({desc})" if desc and len(desc) <= 40 else ""
        return f"missing required field '{path[-1]}'{desc}"
    if kind == "extra_forbidden":
        model = _model_at(path[:-1])
        allowed = list(model.model_fields) if model else []
        return f"unknown field '{path[-1]}'" + did_you_mean(str(path[-1]), allowed)
    if kind in ("value_error", "assertion_error"):
        return msg.removeprefix("Value error, ").removeprefix("Assertion failed, ")
    if kind == "string_pattern_mismatch":
        pattern = ctx.get("pattern", "")
        if pattern.startswith("^[A-Za-z][A-Za-z0-9_\\-]{0,63}"):
            return (f"{_short(value)} is not a valid name: start with a letter, then use "
                    "letters, digits, '_' or '-' (at most 64 characters)")
        if pattern.startswith("^[^/]"):
            form = _field_description(path).rstrip(".") or "'owner/name'"
            return f"{_short(value)} must have the form {form}"
        return (f"{_short(value)} is not a valid reference: 'name' or 'owner/name' (letters, "
                "digits, '_' or '-')")
    if kind in ("too_short", "too_long"):
        n = ctx.get("min_length" if kind == "too_short" else "max_length")
        bound = "at least" if kind == "too_short" else "at most"
        got = ctx.get("actual_length", len(value) if isinstance(value, list | dict) else "?")
        items = "item" if n == 1 else "items"
        return f"expected {bound} {n} {items}, got {got}"
    if kind in BOUNDS:
        words, key = BOUNDS[kind]
        return f"must be {words} {ctx.get(key)}, got {describe_value(value)}"
    if kind == "finite_number":
        return f"must be a finite number, got {describe_value(value)}"
    return f"{msg[0].lower()}{msg[1:]} (got {describe_value(value)})"


def _keep_best_union_branches(errors: list[tuple[dict, PathT, bool, Any]]
                              ) -> list[tuple[dict, PathT, bool, Any]]:
    """Of a union's failed members, report only those that got furthest: a list given for
    ``str | list[float]`` reports the list's problems, not 'expected a string'."""
    score: dict[tuple[PathT, str], float] = {}
    for err, path, _, union in errors:
        if union is None:
            continue
        depth, tag = union
        s = len(path) - depth + (0.0 if err["type"] in TYPE_NAMES else 0.5)
        k = (path[:depth], tag)
        score[k] = max(score.get(k, -1.0), s)
    best: dict[PathT, float] = {}
    for (upath, _), s in score.items():
        best[upath] = max(best.get(upath, -1.0), s)
    return [e for e in errors
            if e[3] is None or score[(e[1][:e[3][0]], e[3][1])] == best[e[1][:e[3][0]]]]


def _schema_problems(exc: ValidationError, located: Located, filename: str) -> list[Problem]:
    errors = []
    for err in exc.errors(include_url=False):
        path, at_key, union = _data_path(tuple(err["loc"]), located.data)
        errors.append((err, path, at_key, union))
    errors = _keep_best_union_branches(errors)

    if any(e[0]["type"] in ("model_type", "dict_type") and not e[1] for e in errors):
        return [Problem(filename, *located.position(()), "",
                        "a task file must be a YAML mapping with at least 'name', 'robots', "
                        f"'start' and 'goal' (got {describe_value(located.data)})")]

    # path -> (at_key, messages, expected types, the wrong value)
    merged: dict[PathT, tuple[bool, list[str], list[str], list[Any]]] = {}
    for err, path, at_key, _ in errors:
        is_key = at_key or err["type"] == "extra_forbidden"
        entry = merged.setdefault(path, (is_key, [], [], []))
        expected = _expected(err)
        if expected is not None:
            if expected not in entry[2]:
                entry[2].append(expected)
            entry[3][:] = [err.get("input")]
        else:
            message = _message(err, path, at_key)
            if message not in entry[1]:
                entry[1].append(message)
    problems = []
    for path, (is_key, msgs, expected, value) in merged.items():
        if expected:
            msgs = [*msgs, _type_message(expected, value[0])]
        line, col = located.position(path, key=is_key or path not in located.values)
        for m in msgs:
            problems.append(Problem(filename, line, col, dotted(path), m))
    return problems


def load_text(text: str | bytes, filename: str, task_dir: Path) -> TaskSpec:
    """Validate task text; ``task_dir`` anchors relative URDF and mesh paths."""
    located = load_yaml(text, filename)
    try:
        task = TaskSpec.model_validate(located.data)
    except ValidationError as exc:
        raise SpecError(_schema_problems(exc, located, filename)) from None
    problems = [
        Problem(filename, *located.position(path), dotted(path), msg)
        for path, msg in check(task, task_dir)
    ]
    if problems:
        raise SpecError(problems)
    task._source = (filename, located)
    return task


def load_task(path: str | Path) -> TaskSpec:
    """Read and validate one task file."""
    p = Path(path)
    name = str(path)

    def fail(msg: str) -> SpecError:
        return SpecError([Problem(name, 1, 1, "", msg)])

    try:
        if p.is_dir():
            raise fail("is a folder, not a task file")
        if not p.exists():
            raise fail("no such file")
        if not p.is_file():
            raise fail("is not a regular file")
        with p.open("rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise fail("no such file") from None
    except IsADirectoryError:
        raise fail("is a folder, not a task file") from None
    except OSError as exc:
        raise fail(f"cannot read: {exc.strerror or exc}") from None
    except ValueError as exc:  # e.g. a NUL character in the path
        raise fail(f"cannot read: {exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise fail(TOO_BIG)
    return load_text(data, name, p.resolve().parent)
