"""One short recorded lever episode (scripted decisions, an obstacle appears) for the
pictures of a run: replay page, timeline, mode path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.env.task_env import TaskEnv
from reactdsl.learn.disturb import DisturbSpec, probes_for
from reactdsl.learn.episode import run_episode
from reactdsl.learn.policy.rollout import Decision

ROOT = Path(__file__).resolve().parents[2]
LEVER = ROOT / "tasks" / "lever.yaml"


class Scripted:
    """Decides a fixed action sequence (the last one repeats); Q = 1 for the action taken."""

    def __init__(self, n_actions: int, seq: list[int]):
        self.n, self.seq, self.i = n_actions, seq, 0

    def reset(self) -> None:
        """A new episode: the sequence starts again."""
        self.i = 0

    def decide(self, obs) -> Decision:
        a = self.seq[min(self.i, len(self.seq) - 1)]
        self.i += 1
        q = np.linspace(-1.0, 0.0, self.n)
        q[a] = 1.0
        return Decision(a, q, {})


@pytest.fixture(scope="session")
def lever_compiled(tmp_path_factory: pytest.TempPathFactory):
    return compile_task(LEVER, tmp_path_factory.mktemp("viz-lever"))


@pytest.fixture(scope="session")
def lever_run(lever_compiled):
    """(compiled, actions, episode): grasp then open for 6 s; a sphere appears on the way."""
    from reactdsl.viz.run_record import RunRecord

    env = TaskEnv(lever_compiled)
    env.horizon = 6.0
    labels = [m.label for m in lever_compiled.graph.modes]
    grasp = next(i for i, m in enumerate(lever_compiled.graph.modes) if m.grasps())
    seq = [grasp] * 3 + [labels.index("lever=open")] * 3
    start = env.sampler.sample(np.random.default_rng([0, 0]))
    for trial in range(40):
        # the first trial whose sphere the protocol places (it refuses some) and that still
        # grasps the lever, so the run shows both
        res = run_episode(env, Scripted(len(env.actions), seq), start=start, record=True,
                          probes=probes_for(DisturbSpec("obstacle"), 0, trial, 5.0,
                                            series=True))
        if res.extra.get("added_obstacles") and len(res.modes) >= 2:
            break
    return lever_compiled, env.actions, res, RunRecord.from_episode(lever_compiled,
                                                                    env.actions, res)
