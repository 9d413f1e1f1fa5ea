"""Scripted controller sequences solve the benchmark tasks in simulation (solvability proofs,
docs/results.md): each test runs mode-switch controllers (and, where needed, configuration
targets computed from the compiled constraint functions) from the nominal start and checks
that the goal mode is reached, with no NaN, through the expected modes, within a time bound."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from reactdsl.control.controller import Controller
from reactdsl.control.targets import ModeTarget
from reactdsl.graph.checks import nominal_start
from reactdsl.sim.simulator import Simulator
from reactdsl.sim.state import State


def _sim(compiled) -> Simulator:
    ctl = Controller(compiled, solver="piqp")
    q0 = nominal_start(compiled.symbols)
    return Simulator(compiled, ctl, State(q0, np.zeros(compiled.world.nq), 0.0,
                                          compiled.graph.start))


def _to_mode(sim: Simulator, mode: int, seconds: float) -> None:
    """Run the mode-switch controller k_σ' until the tracked mode is ``mode``."""
    for _ in range(int(seconds / sim.dt)):
        sim.step(ModeTarget(mode))
        assert np.all(np.isfinite(sim.state.q)) and np.all(np.isfinite(sim.state.qd))
        if sim.state.mode == mode:
            return


def test_dual_pick_handover_place(compiled) -> None:
    """Left arm picks the cube, both arms hold it in the window, left releases, right
    places it on the right table: pure mode switches."""
    c = compiled("dual")
    labels = {m.label: m.index for m in c.graph.modes}
    script = [labels["cube=left_top"], labels["cube=left_top+right_side"],
              labels["cube=right_side"], labels["cube=on_right"]]
    sim = _sim(c)
    model = c.world.model
    data, frame = model.createData(), c.world.frame_id("cube")

    def cube_at(q: np.ndarray) -> np.ndarray:     # world position of the cube's centre
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[frame].translation.copy()

    assert cube_at(sim.state.q)[0] < -0.3         # starts on the left table
    for mode in script:
        _to_mode(sim, mode, 10.0)
        assert sim.state.mode == mode, (c.graph.modes[mode].label, sim.state.t)
    assert sim.state.mode in c.graph.goal
    assert [s[1:] for s in sim.events.switches] == list(zip([c.graph.start, *script[:-1]],
                                                            script, strict=True))
    assert sim.state.t < 12.0
    end = cube_at(sim.state.q)
    assert end[0] > 0.3                           # it went through the window
    assert abs(end[2] - 0.185) < 2e-3             # resting on the right table top


def _carry_target(sim: Simulator, box_x: int, xyz: list[float]) -> np.ndarray:
    """A configuration of the current (held) mode with the box at ``xyz``: Gauss–Newton on
    the mode's position equality rows plus the three box coordinates."""
    ctl, s = sim.controller, sim.state
    q = s.q.copy()
    pos = ctl.rows.position[s.mode].equality
    idx = np.arange(box_x, box_x + 3)
    for _ in range(100):
        f, jac, *_ = ctl.evaluate(s.mode, q, np.zeros_like(q), s.t)
        r = np.concatenate([f.ravel()[pos], q[idx] - xyz])
        if np.abs(r).max() < 1e-10:
            break
        a = np.vstack([np.asarray(jac)[pos], np.eye(len(q))[idx]])
        q = q - np.linalg.lstsq(a, r, rcond=None)[0]
    assert np.abs(r).max() < 1e-8
    return q


def _to_config(sim: Simulator, q: np.ndarray, seconds: float) -> None:
    from reactdsl.control.targets import ConfigTarget

    rob = sim.controller.robot
    for _ in range(int(seconds / sim.dt)):
        sim.step(ConfigTarget(q))
        if np.abs(sim.state.q[rob] - q[rob]).max() < 2e-3 and np.abs(sim.state.qd).max() < 2e-2:
            return


def test_delta_three_boxes_onto_the_belt(compiled) -> None:
    """Each box: suck it off its rotating carrier, carry it upstream on the belt side (a
    configuration target: left alone, the belt's no-slip row drags the held box downstream
    to the edge of the delta's reach, 8 mm short of the belt region), put it on the belt."""
    c = compiled("delta")
    labels = {m.label: m.index for m in c.graph.modes}
    sim = _sim(c)
    states = {"box1": "on_carrier", "box2": "on_carrier", "box3": "on_carrier"}
    for k, box in enumerate(("box1", "box2", "box3"), start=1):
        states[box] = f"suck{k}"
        held = labels[", ".join(f"{b}={s}" for b, s in states.items())]
        _to_mode(sim, held, 10.0)
        assert sim.state.mode == held, (box, sim.state.t)
        _to_config(sim, _carry_target(sim, c.world.index(f"{box}/x"), [-0.12, -0.27, 0.32]),
                   6.0)
        states[box] = "on_belt"
        placed = labels[", ".join(f"{b}={s}" for b, s in states.items())]
        _to_mode(sim, placed, 10.0)
        assert sim.state.mode == placed, (box, sim.state.t)
    assert sim.state.mode in c.graph.goal
    assert sim.state.t < 40.0
    assert sim.events.clipped == 0


def test_pr2_opens_the_door(compiled) -> None:
    """The first two steps of pr2 (grasp the door handle, swing it open) by mode switches.
    The rest is not scripted yet: a collision-free lever grasp exists (33 mm clear), but a
    straight configuration target to it stalls against the cabinet (docs/results.md)."""
    c = compiled("pr2")
    labels = {m.label: m.index for m in c.graph.modes}
    grasp = labels["door=door_grasp, lever=closed, valve=closed"]
    opened = labels["door=open, lever=closed, valve=closed"]
    sim = _sim(c)
    for mode in (grasp, opened):
        _to_mode(sim, mode, 10.0)
        assert sim.state.mode == mode, (c.graph.modes[mode].label, sim.state.t)
    assert sim.events.clipped == 0 and sim.events.relaxed == 0
    assert sim.state.t < 8.0
    door = c.world.index("door")
    assert sim.state.q[door] < -1.0               # swung open (closed at 0)
