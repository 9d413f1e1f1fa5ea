"""A fingerprint of what a task *is*, for telling whether data or a policy belongs to it.

``task_hash`` is the SHA-256 over

- the task spec as canonical JSON (``TaskSpec.model_dump(mode="json")``, keys sorted), without
  the ``learning`` section (how much data, how long to train: changing it does not change the
  task) and without ``description`` (prose);
- for each robot, in spec order: its name and the bytes of its URDF file, resolved the way the
  compiler resolves it (``compiler.key_parts``), so editing a URDF changes the hash.

It is not a compile cache key: it ignores reactdsl's version and the compiler flags, and the
mesh files a URDF refers to are not read.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Protocol

from ...spec import TaskSpec
from ...spec.urdf import resolve

EXCLUDED = ("learning", "description")
"""Top-level spec fields left out of the hash."""


class HasTask(Protocol):
    """What ``task_hash`` needs of a ``CompiledTask``: the spec and the task file's path."""

    task: TaskSpec
    path: Path


def task_hash(compiled: HasTask) -> str:
    """Hex SHA-256 of the task spec (less ``EXCLUDED``) and its robots' URDF bytes."""
    spec = compiled.task.model_dump(mode="json")
    for key in EXCLUDED:
        spec.pop(key, None)
    h = hashlib.sha256()
    h.update(b"reactdsl-task-hash-v1\0")
    h.update(json.dumps(spec, sort_keys=True, separators=(",", ":")).encode())
    task_dir = Path(compiled.path).resolve().parent
    for robot in compiled.task.robots:
        urdf = resolve(robot.urdf.package, robot.urdf.path, task_dir).read_bytes()
        # length-prefixed fields: no two different (name, file) sequences hash alike
        for part in (robot.name.encode(), urdf):
            h.update(len(part).to_bytes(8, "little"))
            h.update(part)
    return h.hexdigest()
