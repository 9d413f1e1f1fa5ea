"""The appearing obstacle and the pushes: where, when, and what they leave intact."""

from __future__ import annotations

import numpy as np

from reactdsl.learn.disturb import DisturbSpec, Measure, probes_for
from reactdsl.learn.disturb.obstacle import NAME, AppearingObstacle
from reactdsl.learn.disturb.push import Push
from reactdsl.learn.episode import run_episode


def test_sphere_appears_ahead_of_the_moving_gripper_and_is_avoided(lever, env, start, script,
                                                                    grasp) -> None:
    ob = AppearingObstacle(np.random.default_rng(1), reference_s=3.0, radius=0.05)
    res = run_episode(env, script([grasp]), start=start, probes=[ob, Measure()])
    rep = res.extra["obstacle"]
    assert rep["applied"] and rep["appeared_s"] >= rep["planned_s"] - 1e-9
    p, v = np.array(rep["gripper"]["xyz"]), np.array(rep["gripper"]["velocity"])
    ahead = np.array(rep["centre"]) - p
    assert np.linalg.norm(v) >= 0.02
    cos = ahead @ v / (np.linalg.norm(ahead) * np.linalg.norm(v))
    assert cos > 0.999  # on the gripper's line of motion, in front of it
    assert np.linalg.norm(ahead) >= 0.05 + lever.task.collision.margin + 0.05 - 1e-9
    # the controllers avoid it (its rows are in), and the true shapes never touch it
    assert NAME in env.world.geometry_owner.values()
    assert NAME in env.controller.collisions.world.geometry_owner.values()
    m = res.extra["measure"]
    assert m["penetration_steps"] == 0 and m["min_clearance_m"] > 0
    assert res.extra["added_obstacles"][0]["obstacle"]["name"] == NAME


def test_pushes_stay_within_velocity_limits_and_keep_the_grasp(lever, env, start, script,
                                                              grasp) -> None:
    push = Push(np.random.default_rng(3), reference_s=6.0, count=4)
    vmax = np.array([c.velocity for c in lever.world.coordinates])
    seen: list[np.ndarray] = []

    class Watch:
        name = "watch"

        def start(self, e) -> None: ...

        def after_step(self, e) -> None:
            seen.append(np.abs(e.state.qd) / vmax)

        def report(self) -> dict:
            return {}

    res = run_episode(env, script([grasp]), start=start, probes=[push, Watch()])
    rep = res.extra["push"]
    assert rep["applied"] == 4
    assert [round(p["t"], 9) for p in rep["pushes"]] == \
        sorted(round(p["t"], 9) for p in rep["pushes"])
    assert max(r.max() for r in seen) <= 1.0 + 1e-9
    # an impulse in the grasp mode moves nothing the grasp rows forbid: J Δq̇ = 0
    env.reset(options={"state": start})
    s = env.state
    s.mode = grasp
    push.start(env)
    delta, joints = push._impulse(env)
    out = env.controller.evaluate(grasp, s.q, s.qd, s.t)
    jac = np.asarray(out[1])[env.controller.rows.position[grasp].equality]
    assert joints and np.abs(jac @ delta).max() < 1e-9


def test_probes_are_seeded_per_trial() -> None:
    a = probes_for(DisturbSpec("push"), 0, 5, 10.0)[0].times
    b = probes_for(DisturbSpec("push"), 0, 5, 10.0)[0].times
    c = probes_for(DisturbSpec("push"), 0, 6, 10.0)[0].times
    assert a == b and a != c
    assert all(1.0 <= t <= 9.0 for t in a)
    kinds = [type(p).__name__ for p in probes_for(DisturbSpec("obstacle"), 0, 0, 5.0)]
    assert kinds == ["AppearingObstacle", "Measure"]


def test_a_push_is_cut_to_what_the_controllers_can_still_stop(lever, env) -> None:
    """Straight at the closest obstacle, from 16 mm: the full impulse would need more
    braking distance than there is; the push keeps the largest scale that leaves enough."""
    from reactdsl.control.barrier import SPEED_HORIZON

    st = env.sampler.sample(np.random.default_rng([0, 5]))
    env.reset(options={"state": st})
    push = Push(np.random.default_rng(0), reference_s=5.0)
    push.start(env)
    ctl = env.controller
    d, jd, _, _ = push._rows.rows(st.q, st.qd, st.t, st.mode, braking=ctl.braking_act)
    moving = np.abs(jd).sum(axis=1) > 0
    k = int(np.flatnonzero(moving)[np.argmin(d[moving])])
    pair = push._rows.row_names()[k]
    assert d[k] < 0.03
    vmax = np.array([c.velocity for c in lever.world.coordinates])
    toward = -jd[k] / np.abs(jd[k] / vmax).max()          # at the velocity limit, d falls
    s = push.recoverable(env, toward, 1.0)
    assert 0.0 < s < 1.0
    d2, jd2, dd2, _ = push._rows.rows(st.q, st.qd + s * toward, st.t, st.mode,
                                      braking=ctl.braking_act)
    j = push._rows.row_names().index(pair)
    v = max(-dd2[j], 0.0)
    assert v > 0 and d2[j] >= v * v / (2 * ctl.barrier.design(jd2)[j]) + v * SPEED_HORIZON
    assert push.recoverable(env, 1e-3 * toward, 1.0) == 1.0   # a nudge is left whole
