"""The progress bar of long learning work (data, epochs, evaluation trials), on stderr.

Columns: label, bar, done/total, unit, a free ``note`` field (rates, loss, success so far),
elapsed and remaining time. ``enabled=False`` gives the same object, drawing nothing.
"""

from __future__ import annotations

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    TaskID,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)


def progress_bar(label: str, total: int, *, completed: int = 0, unit: str = "",
                 note: str = "", enabled: bool = True) -> tuple[Progress, TaskID]:
    """A started-on-enter ``Progress`` and its one task; update with ``note=...``."""
    bar = Progress(TextColumn(f"[bold]{label}"), BarColumn(), MofNCompleteColumn(),
                   TextColumn(unit), TextColumn("{task.fields[note]}"), TimeElapsedColumn(),
                   TimeRemainingColumn(), console=Console(stderr=True), disable=not enabled)
    return bar, bar.add_task(label, total=total, completed=completed, note=note)
