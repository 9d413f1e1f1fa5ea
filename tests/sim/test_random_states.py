"""Valid random states: on the mode's constraints, inside the limits, reproducible."""

from __future__ import annotations

import numpy as np

from reactdsl.sim.random_states import StateSampler


def test_samples_satisfy_their_mode(compiled) -> None:
    c = compiled("dual")
    sampler = StateSampler(c)
    for mode in c.graph.modes:
        got = sampler.sample(mode.index, 3, seed=1, max_tries=400)
        assert got.states, f"no valid state for {mode.label}"
        assert 0 < got.acceptance <= 1
        for s in got.states:
            assert s.mode == mode.index and not s.qd.any()
            f = c.mode_function(mode.index)(s.q, s.qd, np.array([s.t]))[0].ravel()
            eq = sampler.rows.position[mode.index].equality
            assert np.abs(f[eq]).max(initial=0) < 1e-4
            assert f[~eq].max(initial=-1) <= 1e-6


def test_sampling_is_reproducible_and_rejects_collisions(compiled) -> None:
    c = compiled("lever")
    a = StateSampler(c).sample(0, 4, seed=3)
    b = StateSampler(c).sample(0, 4, seed=3)
    assert [s.q.tolist() for s in a.states] == [s.q.tolist() for s in b.states]
    never = StateSampler(c, min_distance=lambda q, t, m: -1.0).sample(0, 2, max_tries=20)
    assert never.states == [] and never.tries == 20


def test_objects_on_moving_surfaces_move_with_them(compiled) -> None:
    c = compiled("delta")
    sampler = StateSampler(c)
    start = c.graph.start                         # every box on its turning carrier
    got = sampler.sample(start, 2, seed=0, max_tries=200)
    assert got.states
    vel = sampler.rows.velocity[start].equality
    for s in got.states:
        assert s.qd.any()                         # the turntables carry the boxes along
        out = c.mode_function(start)(s.q, s.qd, np.array([s.t]))
        fd, g = out[2].ravel(), out[4].ravel()          # ḟ = J q̇ + ∂f/∂t, g = G q̇ + g₀
        eq = sampler.rows.position[start].equality
        assert np.abs(fd[eq]).max(initial=0) < 1e-9    # equalities at rest to first order
        assert np.abs(g[vel]).max(initial=0) < 1e-9     # no slip on the carriers


def test_every_dual_mode_gets_a_hull_checked_valid_state(compiled) -> None:
    """The two-hand handover included (plain rejection found 1 in 300 tries there)."""
    from reactdsl.sim.safety import all_pairs

    c = compiled("dual")
    checker = all_pairs(c)

    def mind(q, t, mode):
        d = checker.rows(q, np.zeros_like(q), t, mode)[0]
        return float(d.min()) if len(d) else np.inf

    sampler = StateSampler(c, min_distance=mind, collisions=checker)
    for mode in c.graph.modes:
        got = sampler.sample(mode.index, 2, seed=5, max_tries=400)
        assert len(got.states) == 2, f"{mode.label}: {sampler.stats[mode.index].to_json()}"
        eq = sampler.rows.position[mode.index].equality
        for s in got.states:
            assert np.all(s.q >= sampler.lo - 1e-9) and np.all(s.q <= sampler.hi + 1e-9)
            f = c.mode_function(mode.index)(s.q, s.qd, np.array([s.t]))[0].ravel()
            assert np.abs(f[eq]).max(initial=0) < 1e-4 and f[~eq].max(initial=-1) <= 1e-6
            assert mind(s.q, s.t, mode.index) >= c.task.collision.margin
    handover = next(m.index for m in c.graph.modes if len(m.grasps()) == 2)
    st = sampler.stats[handover]
    assert st.tries["repaired"] + st.tries["neighbour"] > 0   # it needed the repaired tries
    assert 0 < st.acceptance <= 1


def test_limit_violations_are_projected_inside(compiled) -> None:
    c = compiled("lever")
    s = StateSampler(c)
    q = s._initial(0, np.random.default_rng(0))
    robot = np.flatnonzero(s.robot & np.isfinite(s.hi))
    q[robot[0]] = s.hi[robot[0]] + 0.5                  # far outside its limit
    p = s.project(0, q)
    assert p is not None and s.lo[robot[0]] <= p[robot[0]] <= s.hi[robot[0]]
