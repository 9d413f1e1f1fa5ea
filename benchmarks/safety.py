"""The safety protocol (docs/results.md, "Safety protocol") as a measurement, printed as JSON.

Per task: ``states`` valid random states spread over all modes, each followed by ``switches``
random controller switches at 1 Hz (``reactdsl.sim.safety.random_switching``); reported: the
smallest distance over the mode's checked pairs (on the links' convex hulls), how many
episodes went below margin − 1e-3, the largest hard-row and joint-limit violations, braked,
relaxed and clipped steps. The default is the full protocol, 50 × 20 (minutes per task).

    .venv/bin/python benchmarks/safety.py [task ...] [--states N] [--switches K]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from reactdsl.compiler import compile_task
from reactdsl.control.controller import Controller
from reactdsl.sim.safety import all_pairs, random_switching, spread_states

ROOT = Path(__file__).resolve().parents[1]
TOL = 1e-3


def run(name: str, n: int, switches: int) -> dict:
    c = compile_task(ROOT / "tasks" / f"{name}.yaml", ROOT / "build" / "bench" / name)
    ctl = Controller(c)
    checker = all_pairs(c)
    states = spread_states(c, checker, n)
    rng = np.random.default_rng(0)
    margin = c.task.collision.margin
    t0 = time.perf_counter()
    reports = []
    for k in range(n):
        ctl.observer.reset()
        reports.append(random_switching(c, ctl, states[k % len(states)], rng,
                                        switches=switches, checker=checker))
    md = np.array([r.min_distance for r in reports])
    mv = np.array([r.max_violation for r in reports])
    return {
        "task": name, "episodes": n, "switches": switches, "margin": margin,
        "min_distance": float(md.min()), "median_min_distance": float(np.median(md)),
        "closest_pair": reports[int(np.argmin(md))].closest,
        "episodes_below_margin": int((md < margin - TOL).sum()),
        "max_hard_row_violation": float(mv.max()), "episodes_over_hard_tol": int((mv > TOL).sum()),
        "max_limit_violation": float(max(r.max_limit_violation for r in reports)),
        "braked": sum(r.braked for r in reports), "relaxed": sum(r.relaxed for r in reports),
        "clipped": sum(r.clipped for r in reports),
        "steps": sum(r.steps for r in reports),
        "non_finite": sum(not r.finite for r in reports),
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("tasks", nargs="*", default=["lever", "dual", "pr2", "delta"])
    ap.add_argument("--states", type=int, default=50)
    ap.add_argument("--switches", type=int, default=20)
    args = ap.parse_args()
    print(json.dumps({"benchmark": "safety",
                      "results": [run(t, args.states, args.switches) for t in args.tasks]},
                     indent=1))


if __name__ == "__main__":
    main()
