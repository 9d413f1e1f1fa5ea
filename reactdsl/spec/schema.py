"""The JSON Schema of task files, generated from the pydantic models.

Editors (via the ``yaml-language-server`` comment at the top of a task file) use it to
complete and check task files; a test keeps the checked-in copy in sync.
"""

from __future__ import annotations

import json
from typing import Any

from .task import TaskSpec

SCHEMA_ID = "https://reactdsl.dev/schemas/task.schema.json"


def task_schema() -> dict[str, Any]:
    """The schema as a dict (JSON Schema draft 2020-12)."""
    schema = TaskSpec.model_json_schema(mode="validation")
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": SCHEMA_ID,
            **schema}


def schema_text() -> str:
    """The schema as the exact text that is checked in."""
    return json.dumps(task_schema(), indent=2, ensure_ascii=False, sort_keys=True) + "\n"
