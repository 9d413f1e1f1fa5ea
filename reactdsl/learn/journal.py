"""The journal of an evaluation: finished trials kept on disk, so that an interrupted run
resumes where it stopped instead of starting again.

An evaluation of 100 starts on a benchmark takes 20–40 min here (docs/results.md); its trials
are independent and each is deterministic given (policy, start, roll-out, controller), so a
finished trial never needs to run again. ``<report>.partial.jsonl`` holds

- line 1, the header: what makes these trials these trials (``identity``: the format, the
  task's hash, the policy file's SHA-256, trials, seed, roll-out, controller revision and
  each trial's options);
- one line per finished trial: ``{"i": index, "record": …, "extra": …, "decide_s": […],
  "period_s": …}``, appended and fsynced as the trial ends (a kill leaves at most a torn last
  line, which is dropped on reading).

A journal whose header is not this evaluation's (another policy, other starts) is not used:
``load`` says so and the run starts afresh, overwriting it. It is plain JSON read with
``json.loads``: nothing in it is executed or unpickled, and a line that is not a trial record
of this evaluation is refused (``JournalError``). The caller removes the journal once the
report is written (``discard``).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

from ..errors import ReactdslError
from ..files import atomic_write_text
from .episode import EpisodeResult

FORMAT = "reactdsl-evaluation-journal"
VERSION = 1
_RECORD = ("success", "time_s", "decisions", "actions", "modes", "back_and_forth", "braked",
           "clipped", "min_distance")


class JournalError(ReactdslError, ValueError):
    """A journal line that is not a trial of this evaluation."""


def file_sha256(path: str | os.PathLike[str]) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def journal_path(report: str | os.PathLike[str], part: str | None = None) -> Path:
    """Where the journal of the evaluation whose report is ``report`` lives (``part``: one
    of several evaluations in one report, e.g. a disturbance)."""
    p = Path(report)
    return p.with_name(p.name + (f".{part}" if part else "") + ".partial.jsonl")


class Journal:
    """The finished trials of one evaluation (``identity``: JSON-able, compared exactly)."""

    def __init__(self, path: str | os.PathLike[str], identity: dict[str, Any]):
        self.path = Path(path)
        self.identity = {"format": FORMAT, "version": VERSION, **identity}
        self._file = None

    def load(self, say=print) -> dict[int, EpisodeResult]:
        """The trials a run of this same evaluation finished (empty if none)."""
        try:
            lines = self.path.read_text().splitlines()
        except FileNotFoundError:
            return {}
        except (OSError, UnicodeDecodeError) as e:
            raise JournalError(f"{self.path}: cannot read the journal ({e})") from None
        if not lines:
            return {}
        try:
            head = json.loads(lines[0])
        except ValueError:
            head = None
        if head != json.loads(json.dumps(self.identity)):
            say(f"{self.path}: a journal of another evaluation; starting afresh")
            return {}
        out: dict[int, EpisodeResult] = {}
        n = int(self.identity.get("trials", 0))
        for k, line in enumerate(lines[1:], start=2):
            try:
                entry = json.loads(line)
            except ValueError:
                if k == len(lines):
                    break  # torn by a kill while it was written
                raise JournalError(f"{self.path}:{k}: not JSON") from None
            i, res = _trial(entry, n, f"{self.path}:{k}")
            out[i] = res
        return out

    def start(self, kept: dict[int, EpisodeResult]) -> None:
        """Rewrite the journal with its header and the ``kept`` trials, then keep it open
        for ``append``."""
        lines = [self.identity, *(_entry(i, kept[i]) for i in sorted(kept))]
        atomic_write_text(self.path, "".join(json.dumps(x) + "\n" for x in lines))
        self._file = open(self.path, "a")  # noqa: SIM115 (closed in close())

    def append(self, i: int, res: EpisodeResult) -> None:
        if self._file is None:
            raise RuntimeError("call start() first")
        self._file.write(json.dumps(_entry(i, res)) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None

    def discard(self) -> None:
        """The report is written: the journal has served."""
        self.close()
        self.path.unlink(missing_ok=True)


def _entry(i: int, r: EpisodeResult) -> dict[str, Any]:
    extra = {k: v for k, v in (r.extra or {}).items() if k != "min_distance_series"}
    return {"i": i, "record": {k: getattr(r, k) for k in _RECORD}, "extra": extra or None,
            "decide_s": list(r.decide_s), "period_s": r.period_s}


def _trial(entry: Any, n: int, where: str) -> tuple[int, EpisodeResult]:
    """(index, trial) from a journal line, checked field by field."""
    try:
        i, rec = entry["i"], entry["record"]
        extra, decide, period = entry["extra"], entry["decide_s"], entry["period_s"]
        ok = (isinstance(i, int) and 0 <= i < n and isinstance(rec, dict)
              and set(rec) == set(_RECORD) and isinstance(rec["success"], bool)
              and all(isinstance(rec[k], int) for k in ("decisions", "back_and_forth",
                                                         "braked", "clipped"))
              and all(isinstance(rec[k], int | float) for k in ("time_s", "min_distance"))
              and isinstance(rec["actions"], list)
              and all(isinstance(a, int) for a in rec["actions"])
              and isinstance(rec["modes"], list)
              and all(isinstance(m, str) for m in rec["modes"])
              and (extra is None or isinstance(extra, dict))
              and isinstance(decide, list) and all(isinstance(d, int | float) for d in decide)
              and isinstance(period, int | float))
    except (KeyError, TypeError):
        ok = False
    if not ok:
        raise JournalError(f"{where}: not a trial record of this evaluation (expected "
                           f"{{'i': 0..{n - 1}, 'record': {{{', '.join(_RECORD)}}}, 'extra', "
                           f"'decide_s', 'period_s'}}); delete the journal to start afresh")
    return i, EpisodeResult(rec["success"], float(rec["time_s"]), rec["decisions"],
                            rec["actions"], rec["modes"], rec["back_and_forth"], rec["braked"],
                            rec["clipped"], float(rec["min_distance"]), extra=extra,
                            decide_s=[float(d) for d in decide], period_s=float(period))
