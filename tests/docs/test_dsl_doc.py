"""docs/dsl.md keeps up with the DSL models.

- every field name in the generated JSON schema (root and every ``$defs`` entry, nested
  properties included) appears in the reference as `` `field` ``;
- every ```yaml block that is a complete task (``name`` and ``robots`` at top level)
  validates with the real loader, cross-reference checks included;
- every other ```yaml block is valid YAML, and those made of top-level task sections are
  schema-valid for those sections.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
import yaml
from pydantic import TypeAdapter, ValidationError

from reactdsl.spec import SpecError, TaskSpec, load_text
from reactdsl.spec.schema import task_schema

DOCS = Path(__file__).resolve().parents[2] / "docs"
DOC = DOCS / "dsl.md"
FENCE = re.compile(r"^```yaml[ \t]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)


def _text() -> str:
    return DOC.read_text(encoding="utf-8")


def _blocks() -> list[tuple[int, str]]:
    """(line of the opening fence, block text) for every ```yaml block."""
    text = _text()
    return [(text.count("\n", 0, m.start()) + 1, m.group(1)) for m in FENCE.finditer(text)]


def _walk_properties(node: Any, where: str, out: dict[str, str]) -> None:
    """Collect every key of every ``properties`` mapping below ``node``."""
    if isinstance(node, dict):
        props = node.get("properties")
        if isinstance(props, dict):
            for name in props:
                out.setdefault(name, where)
        for key, value in node.items():
            _walk_properties(value, f"{where}.{key}" if key != "properties" else where, out)
    elif isinstance(node, list):
        for item in node:
            _walk_properties(item, where, out)


def _schema_fields() -> dict[str, str]:
    """Field name -> the schema definition it was first seen in."""
    schema = task_schema()
    fields: dict[str, str] = {}
    _walk_properties({"properties": schema["properties"]}, "TaskSpec", fields)
    for name, definition in schema["$defs"].items():
        _walk_properties(definition, name, fields)
    return fields


def _parse(block: str) -> Any:
    return yaml.safe_load(block)


def _is_task(data: Any) -> bool:
    return isinstance(data, dict) and "name" in data and "robots" in data


def test_schema_has_fields() -> None:
    fields = _schema_fields()
    # a sanity check on the walker itself, so the next test cannot pass vacuously
    for expected in ("robots", "max_grasps", "free_axis", "zero_velocity_weight", "not_holding"):
        assert expected in fields
    assert len(fields) > 100


def test_every_schema_field_is_documented() -> None:
    text = _text()
    missing = sorted(
        f"{name} (in {where})" for name, where in _schema_fields().items()
        if f"`{name}`" not in text
    )
    assert not missing, "fields of the models not documented in docs/dsl.md as `field`:\n  " \
        + "\n  ".join(missing)


def test_doc_has_complete_tasks() -> None:
    tasks = [line for line, block in _blocks() if _is_task(_parse(block))]
    assert len(tasks) >= 3, f"expected several complete task examples, found at lines {tasks}"


@pytest.mark.parametrize(("line", "block"), _blocks(),
                         ids=[f"line{line}" for line, _ in _blocks()])
def test_yaml_block(line: int, block: str) -> None:
    try:
        data = _parse(block)
    except yaml.YAMLError as exc:
        pytest.fail(f"docs/dsl.md:{line}: ```yaml block is not valid YAML: {exc}")
    if _is_task(data):
        try:
            load_text(block, "doc.yaml", DOCS)
        except SpecError as exc:
            pytest.fail(f"docs/dsl.md:{line}: the task example does not validate "
                        f"(positions are relative to the block):\n{exc}")
        return
    # A fragment: if it consists of task sections only, each must be schema-valid.
    if isinstance(data, dict) and data and set(data) <= set(TaskSpec.model_fields):
        for key, value in data.items():
            annotation = TaskSpec.model_fields[key].annotation
            try:
                TypeAdapter(annotation).validate_python(value)
            except ValidationError as exc:
                pytest.fail(f"docs/dsl.md:{line}: section '{key}' of the example is invalid:"
                            f"\n{exc}")
