"""Acceptance of the valid-state sampler per mode, as JSON (docs/results.md).

For each task and each mode: ``--states`` valid states drawn as ``StartSampler`` draws them
(hull-checked collisions at the task's margin, limits, the mode's rows within tolerance),
with at most ``--max-tries`` tries per mode; reported per mode: tries, accepted, acceptance
overall and per kind of try (direct: plain projection; repaired: projection with collision
repulsion; neighbour: repaired, from a neighbour mode's valid state), and wall seconds per
accepted state. A mode with none accepted is listed under ``not_found``.

    .venv/bin/python benchmarks/sampler.py [lever dual delta pr2] [--states 10]
        [--max-tries 400] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def task_acceptance(name: str, states: int, max_tries: int, seed: int) -> dict:
    from reactdsl.compiler import compile_task
    from reactdsl.env.starts import StartSampler

    compiled = compile_task(ROOT / "tasks" / f"{name}.yaml")
    sampler = StartSampler(compiled).sampler
    modes, not_found = {}, []
    for m in compiled.graph.modes:
        sampler.stats.pop(m.index, None)
        t0 = time.perf_counter()
        got = sampler.sample(m.index, states, seed=seed, max_tries=max_tries)
        wall = time.perf_counter() - t0
        st = sampler.stats[m.index].to_json()
        st.update(states=len(got.states), tries=got.tries, acceptance=got.acceptance,
                  from_neighbour=got.seeded, wall_s=wall,
                  s_per_state=wall / len(got.states) if got.states else None)
        modes[m.label] = st
        if not got.states:
            not_found.append(m.label)
        print(f"{name}: {m.label}: {len(got.states)}/{got.tries} in {wall:.1f} s",
              file=sys.stderr, flush=True)
    return {"modes": modes, "not_found": not_found, "n_modes": len(modes)}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("tasks", nargs="*", default=["lever", "dual", "delta", "pr2"])
    p.add_argument("--states", type=int, default=10)
    p.add_argument("--max-tries", type=int, default=400)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    out = {"states": a.states, "max_tries": a.max_tries, "seed": a.seed,
           "tasks": {t: task_acceptance(t, a.states, a.max_tries, a.seed) for t in a.tasks}}
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
