"""Load a task file with the Python API, print what it declares and the layout of q.

    python examples/inspect_task.py tasks/pr2.yaml
"""

from __future__ import annotations

import sys
from pathlib import Path

from reactdsl.spec import SpecError, load_task
from reactdsl.world.assemble import assemble


def main(path: str) -> int:
    try:
        task = load_task(path)
    except SpecError as exc:
        print(exc, file=sys.stderr)
        return 2
    world = assemble(task, Path(path).resolve().parent)
    print(f"task '{task.name}': q has {world.nq} coordinates, "
          f"{world.geometry.ngeoms} collision geometries")
    for i, c in enumerate(world.coordinates):
        print(f"  q[{i:2d}] {c.name:32s} {c.kind:10s} [{c.lower:8.3f}, {c.upper:8.3f}] "
              f"|v| ≤ {c.velocity:.2f}  |a| ≤ {c.acceleration:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "tasks/lever.yaml"))
