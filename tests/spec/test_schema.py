"""The checked-in JSON Schema matches the models, and it agrees with the loader on real files."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from reactdsl.spec import load_task
from reactdsl.spec.schema import schema_text, task_schema

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = ROOT / "schemas" / "task.schema.json"
GOOD = sorted((ROOT / "tasks").glob("*.yaml")) + sorted(
    (ROOT / "tests" / "fixtures" / "good").glob("*.yaml"))


def test_checked_in_schema_is_up_to_date() -> None:
    assert SCHEMA.read_text() == schema_text(), (
        "schemas/task.schema.json is out of date: run 'reactdsl schema'")


def test_schema_is_valid_against_its_metaschema() -> None:
    jsonschema.Draft202012Validator.check_schema(task_schema())


def test_schema_forbids_unknown_keys() -> None:
    validator = jsonschema.Draft202012Validator(json.loads(SCHEMA.read_text()))
    doc = yaml.safe_load((ROOT / "tasks" / "lever.yaml").read_text())
    doc["robots"][0]["bse"] = {}
    assert not validator.is_valid(doc)


@pytest.mark.parametrize("path", GOOD, ids=lambda p: p.name)
def test_good_files_pass_schema_and_loader(path: Path) -> None:
    doc = yaml.safe_load(path.read_text())
    jsonschema.Draft202012Validator(json.loads(SCHEMA.read_text())).validate(doc)
    load_task(path)


@pytest.mark.parametrize("path", sorted((ROOT / "tasks").glob("*.yaml")), ids=lambda p: p.name)
def test_task_files_carry_the_schema_comment(path: Path) -> None:
    first = path.read_text().splitlines()[0]
    assert first == "# yaml-language-server: $schema=../schemas/task.schema.json"
