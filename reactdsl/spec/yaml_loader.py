"""A safe YAML loader that remembers where every node came from.

Built on ``yaml.SafeLoader``'s composer, so no Python object is ever constructed from a tag.
Each value and each mapping key gets its 1-based (line, column), keyed by its field path, so
that later checks can point at the exact spot. Duplicate keys, non-string keys, alias
expansion bombs, strings that are not Unicode text (lone surrogates from ``"\ud800"``
escapes) and oversized files are rejected with a position.

Plain scalars are read with the YAML 1.2 core schema (YAML 1.2.2 §10.3.2), not PyYAML's
YAML 1.1 rules. Core schema: ``null``/``Null``/``NULL``/``~``/empty are null;
``true``/``True``/``TRUE`` and the three ``false`` spellings are booleans; ``[-+]?[0-9]+``
is a decimal integer (leading zeros included: ``010`` is 10);
``[-+]?(.[0-9]+|[0-9]+(.[0-9]*)?)([eE][-+]?[0-9]+)?``, ``.inf``,
``-.inf`` and ``.nan`` (each in three spellings) are floats; everything else is a string.
So ``1:30`` (1.1: sexagesimal 90), ``yes``/``off`` (1.1: booleans), ``1_000`` and
``2024-01-01`` (1.1: a date) are strings, and a number field holding one reports it. One
deliberate departure from the core schema: ``0x10`` and ``0o17`` are strings too, not
integers (no implicit hex or octal in a task file: a joint limit written ``0x10`` is more
likely a typo than 16).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import yaml

from .errors import PathT, Problem, SpecError

MAX_FILE_BYTES = 2 * 1024 * 1024
"""Task files are hand-written; anything larger is almost certainly a mistake."""

MAX_NODES = 200_000
"""Bound on nodes after alias expansion, which defeats 'billion laughs' style files."""

MAX_DEPTH = 64
"""Deepest nesting of collections; task files nest a handful of levels."""

TOO_BIG = f"file is larger than {MAX_FILE_BYTES} bytes, the limit for task files"

Pos = tuple[int, int]


@dataclass
class Located:
    """Plain data loaded from YAML plus the positions of its values and keys."""

    data: Any
    values: dict[PathT, Pos] = field(default_factory=dict)
    keys: dict[PathT, Pos] = field(default_factory=dict)

    def position(self, path: PathT, *, key: bool = False) -> Pos:
        """Position of the node at ``path`` or, failing that, of its closest ancestor."""
        if key and path in self.keys:
            return self.keys[path]
        for n in range(len(path), -1, -1):
            pos = self.values.get(path[:n])
            if pos is not None:
                return pos
        return (1, 1)


def _mark(node: yaml.Node) -> Pos:
    return (node.start_mark.line + 1, node.start_mark.column + 1)


class _Builder:
    def __init__(self, filename: str):
        self.filename = filename
        self.out = Located(None)
        self.count = 0
        self.problems: list[Problem] = []

    def problem(self, pos: Pos, path: PathT, msg: str) -> None:
        from .errors import dotted

        self.problems.append(Problem(self.filename, pos[0], pos[1], dotted(path), msg))

    def scalar(self, node: yaml.ScalarNode, path: PathT) -> Any:
        try:
            value = _construct(node)
        except (yaml.YAMLError, ValueError, OverflowError):
            self.problem(_mark(node), path, f"cannot read the value {_short(node.value)}")
            return _BAD
        if isinstance(value, str) and _SURROGATE.search(value):
            c = _SURROGATE.search(value).group()
            self.problem(_mark(node), path, f"the string {_short(value)} holds a lone surrogate"
                         f" (U+{ord(c):04X}), which is not Unicode text; write the character "
                         f"itself or its \\U0001XXXX escape")
            return _BAD
        return value

    def build(self, node: yaml.Node, path: PathT, depth: int = 0) -> Any:
        self.count += 1
        if self.count > MAX_NODES:
            raise _TooBig(_mark(node))
        if depth > MAX_DEPTH:
            raise _TooDeep(_mark(node))
        self.out.values[path] = _mark(node)
        if node.tag not in _STANDARD_TAGS:
            tag = node.tag
            if tag.startswith(_YAML_TAG_PREFIX):
                tag = "!!" + tag.removeprefix(_YAML_TAG_PREFIX)
            self.problem(_mark(node), path, f"YAML tag '{tag}' is not allowed in task "
                         "files; remove it")
            return None
        if isinstance(node, yaml.ScalarNode):
            value = self.scalar(node, path)
            return None if value is _BAD else value
        if isinstance(node, yaml.SequenceNode):
            return [self.build(child, (*path, i), depth + 1) for i, child in enumerate(node.value)]
        assert isinstance(node, yaml.MappingNode)
        result: dict[str, Any] = {}
        for key_node, value_node in node.value:
            if key_node.tag == "tag:yaml.org,2002:merge":
                self.problem(_mark(key_node), path, "YAML merge keys ('<<') are not supported; "
                             "write the fields out")
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                self.problem(_mark(key_node), path, "mapping keys must be plain strings")
                continue
            key = self.scalar(key_node, path)
            if key is _BAD:
                continue
            if not isinstance(key, str):
                self.problem(_mark(key_node), path,
                             f"mapping key {key_node.value!r} must be a string; quote it")
                continue
            if key in result:
                first = self.out.keys[(*path, key)]
                self.problem(_mark(key_node), (*path, key),
                             f"duplicate key '{key}' (first defined at line {first[0]})")
                continue
            self.out.keys[(*path, key)] = _mark(key_node)
            result[key] = self.build(value_node, (*path, key), depth + 1)
        return result


class _TooBig(Exception):
    def __init__(self, pos: Pos):
        self.pos = pos


class _TooDeep(_TooBig):
    pass


_SCALAR_LOADER = yaml.SafeLoader("")
_BAD = object()
"""What ``_Builder.scalar`` returns for a value it reported as a problem."""
_SURROGATE = re.compile("[\ud800-\udfff]")


def _short(value: str) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


class _CoreLoader(yaml.SafeLoader):
    """``SafeLoader`` whose plain-scalar resolution is the YAML 1.2 core schema."""

    yaml_implicit_resolvers: dict = {}


_CORE = {
    "null": r"null|Null|NULL|~|",
    "bool": r"true|True|TRUE|false|False|FALSE",
    "int": r"[-+]?[0-9]+",
    "float": r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?"
             r"|[-+]?\.(inf|Inf|INF)|\.(nan|NaN|NAN)",
}
_CORE_RE = {tag: re.compile(f"(?:{rx})$") for tag, rx in _CORE.items()}
for _tag in ("null", "bool", "int", "float"):  # int before float: "12" is an int
    _CoreLoader.add_implicit_resolver(f"tag:yaml.org,2002:{_tag}", _CORE_RE[_tag],
                                      list("-+0123456789.~nNtTfF") + [""])
_CoreLoader.add_implicit_resolver("tag:yaml.org,2002:merge", re.compile(r"<<$"), ["<"])


def _construct(node: yaml.ScalarNode) -> Any:
    """The value of a scalar under the core schema (also for explicit ``!!int`` etc.)."""
    tag, v = node.tag.removeprefix(_YAML_TAG_PREFIX), node.value
    if tag == "str":
        return v
    if tag in _CORE_RE and not _CORE_RE[tag].match(v):
        raise ValueError(f"{v!r} is not a YAML 1.2 {tag}")
    if tag == "null":
        return None
    if tag == "bool":
        return v.lower() == "true"
    if tag == "int":
        return int(v, 10)
    if tag == "float":
        low = v.lower()
        if low.endswith(".inf"):
            return -math.inf if low.startswith("-") else math.inf
        return math.nan if low == ".nan" else float(v)
    return _SCALAR_LOADER.construct_object(node)  # !!timestamp, !!binary (explicit only)
_YAML_TAG_PREFIX = "tag:yaml.org,2002:"
_STANDARD_TAGS = frozenset(
    f"{_YAML_TAG_PREFIX}{t}"
    for t in ("str", "int", "float", "bool", "null", "seq", "map", "timestamp", "binary")
)


def _line_col(text: str | bytes, offset: int) -> Pos:
    """1-based line and column of a character (or byte) offset."""
    nl = "\n" if isinstance(text, str) else b"\n"
    line = text.count(nl, 0, offset) + 1
    return (line, offset - (text.rfind(nl, 0, offset) + 1) + 1)


def _yaml_error(exc: yaml.MarkedYAMLError) -> tuple[Pos, str]:
    """Position and one-line message of a PyYAML parse error."""
    mark = exc.problem_mark or exc.context_mark
    pos = (mark.line + 1, mark.column + 1) if mark else (1, 1)
    what = exc.problem or exc.context or "invalid YAML"
    if exc.context and exc.problem and exc.context_mark is not None and (
            exc.problem_mark is None or exc.context_mark.line != exc.problem_mark.line
            or exc.context_mark.column != exc.problem_mark.column):
        cm = exc.context_mark
        what += f" ({exc.context} at line {cm.line + 1}, column {cm.column + 1})"
    if "'\\t'" in what:
        what += "; YAML does not allow tabs for indentation, use spaces"
    return pos, "invalid YAML: " + " ".join(what.split())


def load_yaml(text: str | bytes, filename: str) -> Located:
    """Parse one YAML document into plain data with positions; raise SpecError on any problem."""
    def fail(pos: Pos, msg: str) -> SpecError:
        return SpecError([Problem(filename, pos[0], pos[1], "", msg)])

    if len(text) > MAX_FILE_BYTES or (isinstance(text, str) and len(text) * 4 > MAX_FILE_BYTES
                                      and len(text.encode("utf-8", "replace")) > MAX_FILE_BYTES):
        raise fail((1, 1), TOO_BIG)
    if isinstance(text, bytes):
        if text.startswith((b"\xff\xfe\x00\x00", b"\x00\x00\xfe\xff")):
            raise fail((1, 1), "file is UTF-32 text; save it as UTF-8")
        if text.startswith((b"\xff\xfe", b"\xfe\xff")):
            raise fail((1, 1), "file is UTF-16 text; save it as UTF-8")
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as exc:
            bad = exc.object[exc.start]
            raise fail(_line_col(exc.object, exc.start),
                       f"file is not UTF-8 text (byte 0x{bad:02x}); is this a YAML task file? "
                       "Save it as UTF-8") from None
    if "\x00" in text:
        raise fail(_line_col(text, text.index("\x00")),
                   "file contains NUL bytes; is this a YAML task file?")
    try:
        docs = list(yaml.compose_all(text, Loader=_CoreLoader))
    except yaml.MarkedYAMLError as exc:
        raise fail(*_yaml_error(exc)) from None
    except yaml.reader.ReaderError as exc:
        pos = _line_col(text, exc.position) if isinstance(exc.position, int) else (1, 1)
        char = exc.character
        code = f"U+{ord(char):04X}" if isinstance(char, str) else f"0x{char:02x}"
        raise fail(pos, f"invalid YAML: character {code} is not allowed in YAML text") from None
    except yaml.YAMLError as exc:
        raise fail((1, 1), "invalid YAML: " + " ".join(str(exc).split())) from None
    except RecursionError:
        raise fail((1, 1), f"YAML nesting deeper than {MAX_DEPTH} levels") from None
    docs = [d for d in docs if d is not None]
    if not docs:
        if text.strip():
            raise fail((1, 1), "file holds only comments; a task file needs at least 'name', "
                               "'robots', 'start' and 'goal'")
        raise fail((1, 1), "file is empty; a task file needs at least 'name', 'robots', "
                           "'start' and 'goal'")
    if len(docs) > 1:
        raise fail(_mark(docs[1]), "file holds several YAML documents ('---'); put one task "
                                   "in each file")
    builder = _Builder(filename)
    try:
        data = builder.build(docs[0], ())
    except _TooDeep as exc:
        raise fail(exc.pos, f"YAML nesting deeper than {MAX_DEPTH} levels") from None
    except _TooBig as exc:
        raise fail(exc.pos, f"YAML expands to more than {MAX_NODES} nodes (aliases "
                            "referring to aliases?); write the task out plainly") from None
    except yaml.YAMLError as exc:
        raise fail((1, 1), "invalid YAML: " + " ".join(str(exc).split())) from None
    if builder.problems:
        raise SpecError(builder.problems)
    builder.out.data = data
    return builder.out
