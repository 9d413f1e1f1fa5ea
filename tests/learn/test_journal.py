"""The evaluation journal: trials kept across an interruption, checked when read back."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from reactdsl.learn.episode import EpisodeResult
from reactdsl.learn.journal import Journal, JournalError, journal_path

IDENTITY = {"task_hash": "ab", "policy_sha256": "cd", "trials": 3, "seed": 0,
            "rollout_config": {"enabled": True, "detours": [1, 3]}}


def _res(i: int) -> EpisodeResult:
    return EpisodeResult(i % 2 == 0, 7.5 + i, 8, [2, 2, 1], ["lever=closed", "lever=open"], 0,
                         12, 0, float("inf") if i == 2 else 0.031,
                         extra={"stall": {"blockers": []}, "min_distance_series": [1.0]},
                         decide_s=[0.5, 0.25], period_s=1.0)


def test_trials_come_back_as_they_were_written(tmp_path: Path) -> None:
    book = Journal(journal_path(tmp_path / "e.json"), IDENTITY)
    assert book.path.name == "e.json.partial.jsonl" and book.load() == {}
    book.start({})
    for i in (2, 0):
        book.append(i, _res(i))
    book.close()
    back = Journal(book.path, IDENTITY).load()
    assert sorted(back) == [0, 2]
    for i, r in back.items():
        assert r.to_json() == _res(i).to_json()  # the series is left out, as in reports
        assert (r.decide_s, r.period_s) == ([0.5, 0.25], 1.0)
    assert journal_path(tmp_path / "r.json", "drop").name == "r.json.drop.partial.jsonl"


def test_a_torn_last_line_is_dropped_a_bad_one_refused(tmp_path: Path) -> None:
    book = Journal(tmp_path / "j.jsonl", IDENTITY)
    book.start({0: _res(0), 1: _res(1)})
    book.close()
    lines = book.path.read_text().splitlines()
    book.path.write_text("\n".join(lines[:2] + [lines[2][:20]]) + "\n")
    assert sorted(Journal(book.path, IDENTITY).load()) == [0]
    book.path.write_text("\n".join([lines[0], "not json", lines[2]]) + "\n")
    with pytest.raises(JournalError, match=r"j.jsonl:2: not JSON"):
        Journal(book.path, IDENTITY).load()
    crafted = json.loads(lines[1])
    for bad in ({**crafted, "i": 3}, {**crafted, "record": {"success": "yes"}},
                {**crafted, "decide_s": "fast"}, [1, 2], {"__class__": "os.system"}):
        book.path.write_text("\n".join([lines[0], json.dumps(bad), lines[2]]) + "\n")
        with pytest.raises(JournalError, match="not a trial record of this evaluation"):
            Journal(book.path, IDENTITY).load()


def test_a_journal_of_another_evaluation_is_not_used(tmp_path: Path) -> None:
    book = Journal(tmp_path / "j.jsonl", IDENTITY)
    book.start({0: _res(0)})
    book.close()
    said: list[str] = []
    other = Journal(book.path, {**IDENTITY, "seed": 1})
    assert other.load(said.append) == {} and "another evaluation" in said[0]
    other.start({})
    other.close()
    assert book.path.read_text().count("\n") == 1  # rewritten: its header alone
    book.discard()
    assert not book.path.exists()
