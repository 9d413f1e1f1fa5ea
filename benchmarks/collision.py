"""Collision rows (reactdsl.control.collision) per call, as JSON.

Per task (lever, dual, pr2): the start mode at the neutral configuration (and a random q̇),
median µs per ``CollisionRows.rows`` call over ``N_CALLS`` calls, the number of geometry
pairs the mode checks, how many pass the bounding-sphere broad phase, and how many rows come
out. For comparison, the exact distance over every checked pair with pinocchio's
``computeDistances`` (one C++ loop, convex hulls, no broad phase) is timed in the same run.
Run: ``.venv/bin/python benchmarks/collision.py [activation_distance]``
"""

from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # one core, as the controller runs

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
from timing import median_us as _median_us

from reactdsl.compiler import compile_task  # noqa: E402
from reactdsl.control.collision import CollisionRows  # noqa: E402

N_CALLS = 2000
ROOT = Path(__file__).resolve().parent.parent
TASKS = ("lever", "dual", "pr2")



def median_us(call, n: int = N_CALLS) -> float:
    return _median_us(call, n)


def bench(task: str, out: Path, activation: float) -> dict[str, object]:
    done = compile_task(ROOT / "tasks" / f"{task}.yaml", out / task)
    world = done.world
    margin = world.task.collision.margin
    t0 = time.perf_counter()
    cr = CollisionRows(world, done.collisions, done.graph, margin, activation)
    setup_s = time.perf_counter() - t0
    mode = done.graph.start
    q = world.neutral()
    qd = np.random.default_rng(0).normal(size=world.nq) * 0.3
    d, _jd, _dd, _drift = cr.rows(q, qd, 0.0, mode)
    mp = cr.modes[mode]
    per_call = median_us(lambda: cr.rows(q, qd, 0.0, mode))
    # exact distances of every pair of the mode, no broad phase (one C++ loop)
    gd = pin.GeometryData(cr.geometry)
    gd.deactivateAllCollisionPairs()
    for k in mp.pair_ids:
        gd.activateCollisionPair(int(k))
    data = world.model.createData()
    all_exact = median_us(lambda: pin.computeDistances(world.model, data, cr.geometry, gd, q),
                          n=max(20, N_CALLS // 50))
    return {"task": task, "nq": world.nq, "mode": mode, "geometry_pairs": len(mp.pair_ids),
            "broad_phase_candidates": cr.last_candidates, "rows": len(d),
            "min_distance_m": float(d.min()) if len(d) else None,
            "rows_us_median": per_call, "all_pairs_exact_us_median": all_exact,
            "setup_s": setup_s}


def main() -> None:
    activation = float(sys.argv[1]) if len(sys.argv) > 1 else 0.1
    with tempfile.TemporaryDirectory() as tmp:
        results = [bench(t, Path(tmp), activation) for t in TASKS]
    print(json.dumps({"benchmark": "collision_rows", "activation_distance_m": activation,
                      "n_calls": N_CALLS, "python": platform.python_version(),
                      "machine": platform.machine(), "results": results}, indent=2))


if __name__ == "__main__":
    main()
