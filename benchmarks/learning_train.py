"""Offline dueling double DQN training speed: seconds per epoch per 10^5 transitions.

Paper sizes (Section V-A): observation dim 50, 40 actions (20 mode-switch + 20 random-target
controllers), batch 320, Dense(64) + 6 residual blocks, γ 0.95, Adam 1e-4. Random data (the
speed does not depend on the values). Prints one JSON object.

    .venv/bin/python benchmarks/learning_train.py [--transitions 100000] [--epochs 3]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np
import torch

from reactdsl.learn.common import Transitions
from reactdsl.learn.dqn import OfflineConfig, train_offline


def random_transitions(n: int, obs_dim: int, n_actions: int, seed: int = 0) -> Transitions:
    rng = np.random.default_rng(seed)
    return Transitions(
        observations=rng.uniform(-1, 1, (n, obs_dim)).astype(np.float32),
        actions=rng.integers(0, n_actions, n),
        rewards=-np.ones(n, np.float32),
        next_observations=rng.uniform(-1, 1, (n, obs_dim)).astype(np.float32),
        dones=rng.random(n) < 0.01,
    )


def measure(data: Transitions, n_actions: int, epochs: int, threads: int,
            deterministic: bool) -> dict[str, float]:
    # one extra, untimed warm-up epoch
    config = OfflineConfig(epochs=epochs + 1, deterministic=deterministic, num_threads=threads)
    result = train_offline(data, config, n_actions=n_actions)
    per_epoch = [h.seconds for h in result.history[1:]]
    scale = 1e5 / len(data)
    steps = result.history[0].n_updates
    return {
        "threads": threads,
        "deterministic": deterministic,
        "s_per_epoch_per_1e5": statistics.median(per_epoch) * scale,
        "s_per_epoch_per_1e5_min": min(per_epoch) * scale,
        "ms_per_gradient_step": statistics.median(per_epoch) / steps * 1e3,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--transitions", type=int, default=100_000)
    parser.add_argument("--epochs", type=int, default=3, help="timed epochs (after 1 warm-up)")
    parser.add_argument("--obs-dim", type=int, default=50)
    parser.add_argument("--actions", type=int, default=40)
    args = parser.parse_args()

    data = random_transitions(args.transitions, args.obs_dim, args.actions)
    default_threads = torch.get_num_threads()
    t0 = time.perf_counter()
    runs = [measure(data, args.actions, args.epochs, default_threads, True)]
    if default_threads != 1:
        runs.append(measure(data, args.actions, args.epochs, 1, True))
    runs.append(measure(data, args.actions, args.epochs, default_threads, False))
    best_run = min(runs, key=lambda r: r["s_per_epoch_per_1e5"])
    best = best_run["s_per_epoch_per_1e5"]
    paper_transitions = 10_000 * 1000  # 10^4 episodes × ≤ 1000 steps: an upper bound
    print(json.dumps({
        "benchmark": "learning_train",
        "transitions": args.transitions,
        "obs_dim": args.obs_dim,
        "actions": args.actions,
        "batch_size": 320,
        "network": "Dense(64) + 6 residual blocks (13 hidden) + dueling head",
        "cpu_count": os.cpu_count(),
        "torch": torch.__version__,
        "machine": platform.processor() or platform.machine(),
        "runs": runs,
        "s_per_epoch_per_1e5": best,
        "best_run": {k: best_run[k] for k in ("threads", "deterministic")},
        "load_average_1min": os.getloadavg()[0],
        "projected_100_epochs_1e7_transitions_h": best * 100 * paper_transitions / 1e5 / 3600,
        "wall_s": time.perf_counter() - t0,
    }, indent=2))


if __name__ == "__main__":
    main()
