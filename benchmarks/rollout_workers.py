"""Decision wall time with the roll-outs in W worker processes (``learn/policy/pool.py``), as
one JSON object.

The same episodes (starts ``rng([seed, i])``, the default roll-out: top 4 × 4 decisions,
standstills, detours) are run once per W; the decisions must come out identical (checked:
the script fails otherwise), so each decision's wall time can be compared pairwise. Per W:
median / p90 / p99 / max seconds per decision, the decisions over the decision period, and
the paired ratio t(W=1) / t(W) over the decisions, its median and over the slowest tenth
(where detours run and the pool has most to share out).

    .venv/bin/python benchmarks/rollout_workers.py --task dual --policy P [--workers 1,2]
        [--episodes 3] [--seed 0]

Without ``--policy`` an untrained network decides (the roll-outs cost the same per plan,
but an untrained network rarely reaches the goal, so episodes run to the time limit). On a
2-core machine W = 2 can at most halve the roll-out part; the figures are only meaningful
on an otherwise idle machine (``load_average_1min`` is in the output).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def episodes(compiled, policy, workers: int, n: int, seed: int, decisions: int | None
             ) -> tuple[list[list[int]], list[float]]:
    """The actions of ``n`` episodes and the wall time of every decision."""
    from reactdsl.env import TaskEnv
    from reactdsl.learn.policy import Decider, RolloutConfig

    env = TaskEnv(compiled, actions=policy.actions, observe_time=policy.observes_time)
    decider = Decider(policy, env, RolloutConfig.from_spec(compiled.task.learning),
                      workers=workers)
    actions: list[list[int]] = []
    times: list[float] = []
    try:
        for i in range(n):
            start = env.sampler.sample(np.random.default_rng([seed, i]))
            obs, _ = env.reset(options={"state": start})
            decider.reset()
            actions.append([])
            done = False
            while not done and (decisions is None or len(actions[-1]) < decisions):
                t0 = time.perf_counter()
                a = decider.decide(obs).action
                times.append(time.perf_counter() - t0)
                actions[-1].append(a)
                obs, _, term, trunc, _ = env.step(a)
                done = term or trunc
    finally:
        decider.close()
    return actions, times


def _figures(times: list[float], period: float) -> dict:
    t = np.asarray(times)
    return {"median_s": float(np.median(t)), "p90_s": float(np.quantile(t, 0.9)),
            "p99_s": float(np.quantile(t, 0.99)), "max_s": float(t.max()),
            "late": int((t > period).sum()), "decisions": len(t)}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--task", default="lever")
    p.add_argument("--policy", type=Path)
    p.add_argument("--workers", default="1,2", help="comma-separated W; the first is the "
                   "baseline of the ratios")
    p.add_argument("--episodes", type=int, default=3)
    p.add_argument("--decisions", type=int, help="at most this many decisions per episode")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    from reactdsl.compiler import compile_task
    from reactdsl.learn.policy import Policy

    compiled = compile_task(ROOT / "tasks" / f"{args.task}.yaml",
                            ROOT / "build" / "bench" / args.task)
    policy = (Policy.load(args.policy, compiled) if args.policy is not None
              else Policy.untrained(compiled))
    period = 1.0 / compiled.task.learning.decision_hz
    ws = [int(w) for w in args.workers.split(",")]
    runs = {}
    for w in ws:
        t0 = time.perf_counter()
        runs[w] = (*episodes(compiled, policy, w, args.episodes, args.seed, args.decisions),
                   time.perf_counter() - t0)
    base_actions, base_times, _ = runs[ws[0]]
    out = {"benchmark": "rollout_workers", "task": args.task, "cpu_count": os.cpu_count(),
           "load_average_1min": os.getloadavg()[0], "trained_policy": args.policy is not None,
           "episodes": args.episodes, "seed": args.seed, "period_s": period, "by_workers": {}}
    slow = np.argsort(base_times)[-max(1, len(base_times) // 10):]
    for w, (actions, times, wall) in runs.items():
        if actions != base_actions:
            raise SystemExit(f"error: the decisions with {w} workers differ from those with "
                             f"{ws[0]}")
        ratio = np.asarray(base_times) / np.asarray(times)
        out["by_workers"][str(w)] = {**_figures(times, period), "wall_s": wall,
                                     "paired_ratio_median": float(np.median(ratio)),
                                     "paired_ratio_slowest_tenth": float(np.median(ratio[slow]))}
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
