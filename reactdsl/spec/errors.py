"""Problems found in a task file, and how they are printed.

Every problem carries the file, a 1-based line and column, the dotted field path and a
message, and prints as ``file:line:col: field.path: message`` so editors and terminals can
jump to it.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ..errors import ReactdslError

PathT = tuple[str | int, ...]


@dataclass(frozen=True, order=True)
class Problem:
    """One error in a task file."""

    file: str
    line: int
    column: int
    field: str
    message: str

    def format(self) -> str:
        """One line; control characters from the file show as escapes (``\\r``, ``\\x00``)."""
        field = f"{self.field}: " if self.field else ""
        return one_line(f"{self.file}:{self.line}:{self.column}: {field}{self.message}")


class SpecError(ReactdslError):
    """Raised when a task file is invalid; holds every problem found, sorted by position."""

    def __init__(self, problems: Sequence[Problem]):
        self.problems = sorted(set(problems))
        super().__init__("\n".join(p.format() for p in self.problems))


def one_line(text: str) -> str:
    """``text`` with line breaks and other control characters escaped, so that every problem
    prints as exactly one line."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in text)


def dotted(path: PathT) -> str:
    """Render a field path as ``robots[0].urdf.path``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        elif not _PLAIN_KEY.fullmatch(part):
            out += f"[{part!r}]"  # a key with spaces or dots: placements['fully closed']
        else:
            out += f".{part}" if out else str(part)
    return out


_PLAIN_KEY = re.compile(r"[A-Za-z0-9_\-/]+")


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """A `` (did you mean 'x'?)`` suffix naming the closest choice, or a list of the choices."""
    options = sorted({str(c) for c in choices})
    close = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    if close:
        return f"; did you mean '{close[0]}'?"
    if not options:
        return ""
    shown = ", ".join(f"'{o}'" for o in options[:8])
    more = ", ..." if len(options) > 8 else ""
    return f"; expected one of {shown}{more}"
