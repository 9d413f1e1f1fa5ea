"""Loading a task file: read, parse YAML with positions, validate, cross-check.

``load_task(path)`` returns a ``TaskSpec`` or raises ``SpecError`` holding every problem at
once, each with file, line, column and field path.
"""

from __future__ import annotations

import types
import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from .checks import check
from .errors import PathT, Problem, SpecError, did_you_mean, dotted
from .task import TaskSpec
from .yaml_loader import MAX_FILE_BYTES, Located, load_yaml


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


def _data_path(loc: tuple, data: Any) -> PathT:
    """Keep the parts of a pydantic ``loc`` that address data (drop union-member tags)."""
    out: list[str | int] = []
    node = data
    for part in loc:
        if isinstance(node, dict) and part in node:
            out.append(part)
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            out.append(part)
            node = node[part]
        elif isinstance(node, dict) and isinstance(part, str) and part == loc[-1]:
            out.append(part)  # a missing field: the path names it
            node = None
    return tuple(out)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _message(err: dict, path: PathT, data: Any) -> tuple[str, bool]:
    """A readable message for one pydantic error and whether it points at a key."""
    kind = err["type"]
    msg = err["msg"]
    if kind == "missing":
        model = _model_at(path[:-1])
        desc = ""
        if model is not None:
            f = model.model_fields.get(str(path[-1]))
            if f is not None and f.description:
                desc = f" ({f.description.rstrip('.')})"
        return f"missing required field '{path[-1]}'{desc}", False
    if kind == "extra_forbidden":
        model = _model_at(path[:-1])
        allowed = list(model.model_fields) if model else []
        return f"unknown field '{path[-1]}'" + did_you_mean(str(path[-1]), allowed), True
    if kind == "value_error":
        return msg.removeprefix("Value error, "), False
    if kind == "string_pattern_mismatch":
        pattern = err.get("ctx", {}).get("pattern", "")
        if pattern.startswith("^[A-Za-z][A-Za-z0-9_\\-]{0,63}"):
            return (f"{_short(err['input'])} is not a valid name: start with a letter, then use "
                    "letters, digits, '_' or '-' (at most 64 characters)"), False
        if "/" in pattern and pattern.startswith("^[^/]"):
            return f"{_short(err['input'])} must have the form 'owner/name'", False
        return f"{_short(err['input'])} is not a valid reference ('name' or 'owner/name')", False
    if kind == "literal_error":
        expected = err.get("ctx", {}).get("expected", "")
        choices = [c.strip().strip("'") for c in expected.replace(" or ", ",").split(",")]
        return (f"got {_short(err['input'])}; expected {expected}"
                + (did_you_mean(str(err["input"]), choices).replace("; expected one of", "; one of")
                   if isinstance(err["input"], str) else "")), False
    if kind in ("model_type", "dict_type") and not path:
        return ("a task file must be a YAML mapping with at least 'name', 'robots', 'start' "
                "and 'goal'"), False
    if kind in ("model_type", "dict_type"):
        return f"expected a mapping of fields, got {_short(err['input'])}", False
    if kind in ("too_short", "too_long") and isinstance(err.get("input"), list):
        return msg.replace("List", "list"), False
    return f"{msg[0].lower()}{msg[1:]} (got {_short(err['input'])})", False


def _schema_problems(exc: ValidationError, located: Located, filename: str) -> list[Problem]:
    merged: dict[PathT, tuple[list[str], bool]] = {}
    for err in exc.errors(include_url=False):
        path = _data_path(tuple(err["loc"]), located.data)
        message, at_key = _message(err, path, located.data)
        msgs, _ = merged.setdefault(path, ([], at_key))
        if message not in msgs:
            msgs.append(message)
    problems = []
    for path, (msgs, at_key) in merged.items():
        line, col = located.position(path, key=at_key or path not in located.values)
        if len(msgs) > 1:
            msgs = [" or ".join(msgs)] if all(m.startswith(("got", "input")) for m in msgs) \
                else msgs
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
    return task


def load_task(path: str | Path) -> TaskSpec:
    """Read and validate one task file."""
    p = Path(path)
    name = str(path)
    try:
        if p.is_dir():
            raise SpecError([Problem(name, 1, 1, "", "is a folder, not a task file")])
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise SpecError([Problem(name, 1, 1, "", f"file is {size} bytes; task files are "
                                                     f"limited to {MAX_FILE_BYTES} bytes")])
        data = p.read_bytes()
    except FileNotFoundError:
        raise SpecError([Problem(name, 1, 1, "", "no such file")]) from None
    except OSError as exc:
        raise SpecError([Problem(name, 1, 1, "", f"cannot read: {exc.strerror}")]) from None
    return load_text(data, name, p.resolve().parent)
