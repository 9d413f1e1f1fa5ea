"""The drop disturbance: when, where to, and the re-grasp it reports."""

from __future__ import annotations

import numpy as np

from reactdsl.learn.disturb import Measure
from reactdsl.learn.disturb.drop import Drop
from reactdsl.learn.episode import run_episode


class After:
    """Records the state right after each step (runs after the drop probe)."""

    name = "after"

    def start(self, env) -> None:
        self.rows = []

    def after_step(self, env) -> None:
        s = env.state
        self.rows.append((s.t, s.mode, s.q.copy(), s.qd.copy()))

    def report(self) -> dict:
        return {}


def test_drop_puts_the_lever_back_at_rest_and_it_is_grasped_again(lever, env, start, script,
                                                                   grasp) -> None:
    drop, after = Drop(np.random.default_rng(0), after_s=1.0), After()
    res = run_episode(env, script([grasp]), start=start, probes=[drop, Measure(), after])
    rep = res.extra["drop"]
    assert rep["applied"] and rep["object"] == "lever" and rep["placement"] == "closed"
    dt = env.sim.dt
    assert abs(rep["drop_s"] - (rep["first_grasp_s"] + 1.0)) <= dt + 1e-9
    k = next(i for i, r in enumerate(after.rows) if r[0] >= rep["drop_s"] - 1e-9)
    t, mode, q, qd = after.rows[k]
    lever_i = lever.world.index("lever")
    assert lever.graph.modes[mode].label == "lever=closed"
    assert q[lever_i] == -0.6 and qd[lever_i] == 0.0
    # the grasp controller keeps running: the lever is held again later
    assert rep["regrasp_s"] is not None and rep["drop_to_regrasp_s"] > 0
    assert [e["kind"] for e in res.extra["events"]][:2] == ["drop", "regrasp"]
    assert res.extra["measure"]["penetration_steps"] == 0


def test_no_grasp_no_drop(env, start, script) -> None:
    env.horizon = 2.0
    res = run_episode(env, script([0]), start=start, probes=[Drop(np.random.default_rng(0))])
    assert res.extra["drop"]["applied"] is False and res.extra["drop"]["object"] is None
