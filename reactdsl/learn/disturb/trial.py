"""One evaluation trial under a disturbance, in a worker: run it, measure it, and write a
replay page when it fails (``evaluate --html-failures``)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from . import DisturbSpec, probes_for

if TYPE_CHECKING:
    from ...env.task_env import TaskEnv
    from ...sim.state import State
    from ..episode import EpisodeResult
    from ..evaluate import TrialOptions
    from ..policy.rollout import Decider


def disturbed_trial(env: TaskEnv, decider: Decider, start: State, seed: int, trial: int,
                    opts: TrialOptions) -> EpisodeResult:
    from ..episode import run_episode

    spec = opts.disturb or DisturbSpec()
    record = opts.html_failures is not None
    probes = probes_for(spec, seed, trial, opts.reference_s, series=record)
    res = run_episode(env, decider, start=start, record=record, probes=probes)
    if record and not res.success:
        from ...viz.replay import write_replay
        from ...viz.run_record import RunRecord

        rec = RunRecord.from_episode(env.compiled, env.actions, res)
        write_replay(Path(opts.html_failures) / f"trial{trial:03d}-{spec.kind}.html",
                     env.compiled, rec)
    # what goes back to the parent process: the figures, not the recording
    res.trajectory = None
    res.decision_log = []
    if res.extra:
        res.extra.pop("min_distance_series", None)
    return res
