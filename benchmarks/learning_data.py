"""Offline data generation speed on tasks/lever.yaml, as JSON: transitions per second.

Runs the same small data set (``--episodes`` episodes of at most ``--max-steps`` decisions,
one episode per shard) several ways; every run makes the same bytes:

- ``in_process``: one env in this process, no executor (the generation speed of one core,
  without start-up);
- ``local``: ``generate`` with 1 worker process and with all (``os.cpu_count()``); its wall
  time includes spawning the workers (imports, loading the compiled task, building the env);
- ``ray``: a local Ray instance with all CPUs; ``ray_init_s`` is ``ray.init`` alone, the
  run's wall time adds the actors' start-up;
- ``startup_s``: the wall time of a run that makes one 1-decision episode per worker: the
  cost of starting the workers (spawn, imports, loading the compiled task, the env).

One transition is one decision (1 s simulated, 200 controller steps). The machine may be
shared: ``cores_free`` (how many pure-Python loops run side by side at full speed, measured
just before, out of ``cpu_count``) and ``load_average_1min`` say how busy it was.

    .venv/bin/python benchmarks/learning_data.py [--episodes 24] [--max-steps 10] [--no-ray]
"""

from __future__ import annotations

# Light imports only at module level: spawned workers import this file again as __mp_main__.
import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASK = ROOT / "tasks" / "lever.yaml"


def _spin(_: int) -> float:
    t0 = time.perf_counter()
    s = 0
    for i in range(5_000_000):
        s += i
    return time.perf_counter() - t0


def cores_free(n: int) -> float:
    """About how many of ``n`` cores are free: n × (one loop alone) / (n loops side by side)."""
    import multiprocessing as mp

    alone = _spin(0)
    with mp.get_context("spawn").Pool(n) as pool:
        pool.map(_spin, range(n))  # warm: the workers exist
        side_by_side = max(pool.map(_spin, range(n)))
    return n * alone / side_by_side


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=24)
    parser.add_argument("--max-steps", type=int, default=10)
    parser.add_argument("--no-ray", action="store_true", help="skip the Ray run")
    args = parser.parse_args()

    from reactdsl.compiler import compile_task
    from reactdsl.env import ActionSet, TaskEnv
    from reactdsl.learn.data import GenerationConfig, data_episode, generate
    from reactdsl.learn.data.executors import ray_available

    t_start = time.perf_counter()
    build = ROOT / "build" / "bench" / "lever"
    compiled = compile_task(TASK, build)
    actions = ActionSet.from_task(compiled, compiled.task.learning.seed)
    config = GenerationConfig(episodes=args.episodes, max_steps=args.max_steps, repeat=(0, 10),
                              seed=0, episodes_per_shard=1)
    cpus = os.cpu_count() or 1

    env = TaskEnv(compiled, actions=actions, starts="any")
    t0 = time.perf_counter()
    transitions = sum(len(data_episode(env, i, config)) for i in range(config.episodes))
    in_process_s = time.perf_counter() - t0
    out: dict = {
        "benchmark": "learning_data",
        "cores_free": cores_free(cpus),
        "task": "lever",
        "episodes": config.episodes,
        "max_steps": config.max_steps,
        "transitions": transitions,
        "cpu_count": cpus,
        "machine": platform.processor() or platform.machine(),
        "in_process": {"wall_s": in_process_s, "transitions_per_s": transitions / in_process_s},
        "local": [],
    }

    rate = transitions / in_process_s

    def run(folder: Path, cfg=config, **kw) -> dict:
        info = generate(TASK, folder, cfg, actions, build_dir=build, progress=False, **kw)
        return {"workers": info.workers, "wall_s": info.wall_s,
                "transitions_per_s": info.transitions_per_s,
                "per_worker_vs_in_process": info.transitions_per_s / info.workers / rate}

    with tempfile.TemporaryDirectory() as tmp:
        for workers in sorted({1, cpus}):
            tiny = GenerationConfig(episodes=workers, max_steps=1, repeat=(0, 0), seed=0,
                                    episodes_per_shard=1)
            startup = run(Path(tmp) / f"startup{workers}", tiny, workers=workers)["wall_s"]
            out["local"].append({**run(Path(tmp) / f"local{workers}", workers=workers),
                                 "startup_s": startup})
        one = out["local"][0]["transitions_per_s"]
        for r in out["local"]:
            r["speedup_vs_1"] = r["transitions_per_s"] / one
        if not args.no_ray and ray_available():
            import ray

            t0 = time.perf_counter()
            ray.init(num_cpus=cpus, include_dashboard=False, logging_level="warning")
            ray_init_s = time.perf_counter() - t0
            try:
                out["ray"] = {"ray_init_s": ray_init_s,
                              **run(Path(tmp) / "ray", executor="ray", workers=cpus)}
            finally:
                ray.shutdown()
    out["load_average_1min"] = os.getloadavg()[0]
    out["wall_s"] = time.perf_counter() - t_start
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
