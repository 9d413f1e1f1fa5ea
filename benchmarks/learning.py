"""The learning pipeline's speed on tasks/lever.yaml, as one JSON object (docs/results.md,
"Learning pipeline speed"):

- ``data``: transitions per second of offline data generation, 1 worker and all workers
  (``benchmarks/learning_data.py``, run as a subprocess);
- ``training``: seconds per training epoch per 10^5 transitions (``benchmarks/learning_train.py``);
- ``decision``: latency of one policy decision, greedy (one network evaluation) and with
  rollout (top-4 actions × 4 decisions simulated: 16 s of simulated control per decision),
  median over decisions along episodes from random starts.

    .venv/bin/python benchmarks/learning.py [--policy build/lever/policy-seed0-quick/policy.zip]
        [--decisions 20] [--quick] [--task pr2] [--python-baseline]

``--task`` times the decisions on another task (untrained network, unless ``--policy``);
``--python-baseline`` adds the same data and decision figures with the Python controller
(``REACTDSL_NATIVE=0``, in subprocesses) and their ratios, same run.

Without ``--policy`` an untrained network is used (latency does not depend on the weights,
but a rollout that reaches the goal stops early, so a trained policy gives the honest figure).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASK = ROOT / "tasks" / "lever.yaml"


def sub(script: str, *args: str, python: bool = False) -> dict:
    env = {**os.environ, "REACTDSL_NATIVE": "0"} if python else None
    res = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), *args],
                         capture_output=True, text=True, check=True, env=env)
    return json.loads(res.stdout[res.stdout.index("{"):])


def decision_latency(policy_path: Path | None, decisions: int, task: str = "lever") -> dict:

    from reactdsl.compiler import compile_task
    from reactdsl.env import TaskEnv
    from reactdsl.learn.policy import Decider, Policy, RolloutConfig

    compiled = compile_task(ROOT / "tasks" / f"{task}.yaml", ROOT / "build" / "bench" / task)
    policy = (Policy.load(policy_path, compiled) if policy_path is not None
              else Policy.untrained(compiled))
    env = TaskEnv(compiled, actions=policy.actions)
    out = {}
    for name, cfg in (("greedy", RolloutConfig(enabled=False)), ("rollout", RolloutConfig())):
        decider = Decider(policy, env, cfg)
        times: list[float] = []
        episode = 0
        while len(times) < decisions:
            obs, _ = env.reset(seed=1000 + episode)
            episode += 1
            done = False
            while not done and len(times) < decisions:
                t0 = time.perf_counter()
                a = decider.decide(obs).action
                times.append(time.perf_counter() - t0)
                obs, _, term, trunc, _ = env.step(a)
                done = term or trunc
        out[name] = {"median_ms": 1e3 * statistics.median(times),
                     "mean_ms": 1e3 * statistics.fmean(times), "decisions": len(times)}
    out["rollout_over_greedy"] = out["rollout"]["median_ms"] / out["greedy"]["median_ms"]
    out["trained_policy"] = policy_path is not None
    out["task"] = task
    out["native"] = env.controller.native_core() is not None
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", type=Path, default=None)
    parser.add_argument("--decisions", type=int, default=20)
    parser.add_argument("--quick", action="store_true", help="smaller data and training runs")
    parser.add_argument("--task", default="lever", help="task of the decision latency")
    parser.add_argument("--python-baseline", action="store_true",
                        help="also with the Python controller (REACTDSL_NATIVE=0), same run")
    parser.add_argument("--decision-only", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.decision_only:
        print(json.dumps(decision_latency(args.policy, args.decisions, args.task)))
        return
    data_args = ["--episodes", "6", "--max-steps", "5"] if args.quick else []
    train_args = ["--transitions", "20000", "--epochs", "2"] if args.quick else []
    result = {
        "benchmark": "learning", "task": "lever", "cpu_count": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        "data": sub("learning_data.py", *data_args),
        "training": sub("learning_train.py", *train_args),
        "decision": decision_latency(args.policy, args.decisions, args.task),
    }
    if args.python_baseline:
        extra = ["--policy", str(args.policy)] if args.policy else []
        py_data = sub("learning_data.py", *data_args, python=True)
        py_dec = sub("learning.py", "--decision-only", "--task", args.task, "--decisions",
                     str(args.decisions), *extra, python=True)
        result["python"] = {"data": py_data, "decision": py_dec}
        nat = result["data"]["local"]
        result["speedup_vs_python"] = {
            "data_in_process": result["data"]["in_process"]["transitions_per_s"]
            / py_data["in_process"]["transitions_per_s"],
            "data_workers": [a["transitions_per_s"] / b["transitions_per_s"]
                             for a, b in zip(nat, py_data["local"], strict=True)],
            "rollout_decision": py_dec["rollout"]["median_ms"]
            / result["decision"]["rollout"]["median_ms"]}
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
