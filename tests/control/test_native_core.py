"""The native core (``control/native_core.py``, ``csrc/``) against the Python reference.

Tolerances: q̈ to relative 1e-8, as ``test_controller_reference.py`` holds the Python
controller to its recorded values. The core sums left to right where numpy's BLAS and SIMD
reductions may not, and its DAQP is compiled here rather than taken from the wheel; the QP
(accelerations weighted 1e-3 against rows of weight 1) turns such last-bit changes into
~1e-9 changes of q̈ on some steps. Measured: ≤ 1e-11 on 400–600 steps of every task.
Whole decisions are compared more loosely (1e-6 in q after 1 s), since the closed loop
amplifies rounding.
"""

from __future__ import annotations

import ctypes
import importlib.util
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from reactdsl.compiler import compile_task
from reactdsl.control import native_core
from reactdsl.control.controller import Controller
from reactdsl.control.targets import ConfigTarget, ModeTarget
from reactdsl.graph.checks import nominal_start
from reactdsl.sim.simulator import Simulator
from reactdsl.sim.state import State

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DATA = HERE / "data" / "controller_reference.npz"
RTOL = 1e-8

pytestmark = pytest.mark.skipif(native_core.library() is None,
                                reason=f"native core unavailable here: "
                                       f"{native_core.unavailable_reason()}")


class _Tasks(dict):
    """Compiled shipped tasks, each compiled on first use."""

    def __init__(self, out: Path):
        super().__init__()
        self.out = out

    def __missing__(self, name: str):
        self[name] = compile_task(ROOT / "tasks" / f"{name}.yaml", self.out / name)
        return self[name]


@pytest.fixture(scope="module")
def tasks(tmp_path_factory: pytest.TempPathFactory) -> _Tasks:
    return _Tasks(tmp_path_factory.mktemp("native"))


def _maker():
    spec = importlib.util.spec_from_file_location("make_controller_reference",
                                                  HERE / "data" / "make_controller_reference.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("name", ["lever", "dual", "pr2"])
def test_steps_match_the_recorded_reference(name: str, tasks) -> None:
    """The recorded reference runs (open loop, as the Python controller's test does)."""
    ref = np.load(DATA)
    compiled = tasks[name]
    targets = _maker().target_list(len(compiled.graph.modes), ref[f"{name}_configs"])
    ctl = Controller(compiled)
    core = ctl.native_core()
    assert core is not None
    core.exact_reference()
    dt = 1.0 / compiled.task.controller.rate_hz
    order = ("solved", "braked", "clipped", "relaxed")
    for seg in range(int(ref["segments"])):
        p = f"{name}_{seg}_"
        q, qd, t = ref[p + "q0"].copy(), ref[p + "qd0"].copy(), float(ref[p + "t0"])
        ctl.reset()
        for k, (mode, code, want, counts) in enumerate(zip(
                ref[p + "mode"], ref[p + "target"], ref[p + "qdd"], ref[p + "counts"],
                strict=True)):
            qdd, ev = core.step(int(mode), targets[int(code)], q, qd, t)
            got = (ev.hard_rows, ev.target_rows, ev.collision_rows,
                   order.index(native_core.STATUS[ev.status]))
            assert got == tuple(int(c) for c in counts), f"{p}{k}: rows/status {got} != {counts}"
            err = float(np.max(np.abs(qdd - want)))
            scale = max(1.0, float(np.max(np.abs(want))))
            assert err <= RTOL * scale, f"{p}{k}: |Δq̈| = {err:.3g} (scale {scale:.3g})"
            q = q + qd * dt + (0.5 * dt**2) * want
            qd = qd + want * dt
            t += dt


def _episode(compiled, seconds: int, seed: int):
    """States and targets of a random-switching run with the Python controller."""
    rng = np.random.default_rng(seed)
    targets = [ModeTarget(k) for k in range(len(compiled.graph.modes))]
    n = compiled.world.nq
    lo = np.array([c.lower if c.bounded else -np.pi for c in compiled.world.coordinates])
    hi = np.array([c.upper if c.bounded else np.pi for c in compiled.world.coordinates])
    targets += [ConfigTarget(rng.uniform(lo, hi)) for _ in range(3)]
    q0 = nominal_start(compiled.symbols)
    sim = Simulator(compiled, Controller(compiled), State(q0, np.zeros(n), 0.0,
                                                          compiled.graph.start), native=False)
    out = []
    for _ in range(seconds):
        target = targets[rng.integers(len(targets))]
        for _ in range(round(1.0 / sim.dt)):
            out.append((sim.state.copy(), target))
            sim.step(target)
    return out


@pytest.mark.parametrize("name", ["lever", "dual", "pr2", "delta"])
def test_steps_match_the_python_controller(name: str, tasks) -> None:
    """Step by step through a random-switching run: same q̈, rows and status."""
    compiled = tasks[name]
    states = _episode(compiled, 1, 0)
    py, core = Controller(compiled), Controller(compiled).native_core()
    assert core is not None
    core.exact_reference()
    for k, (s, target) in enumerate(states):
        want = py.step(s.mode, target, s.q, s.qd, s.t)
        qdd, ev = core.step(s.mode, target, s.q, s.qd, s.t)
        assert native_core.STATUS[ev.status] == want.status, k
        assert (ev.hard_rows, ev.target_rows, ev.collision_rows) == \
            (want.hard_rows, want.target_rows, want.collision_rows), k
        scale = max(1.0, float(np.max(np.abs(want.qdd))))
        assert float(np.max(np.abs(qdd - want.qdd))) <= RTOL * scale, k
        if want.collision_rows:
            assert ev.last_min_distance == pytest.approx(want.min_distance, abs=1e-12)


@pytest.mark.parametrize("name", ["lever", "dual", "pr2", "delta"])
def test_the_core_builds_the_qp_of_the_python_blocks(name: str, tasks) -> None:
    """csrc/step.c mirrors control/blocks: the QP the core hands DAQP is the Stack's QP
    (H, g, equalities, inequalities in the same row order, bounds), to rounding."""
    compiled = tasks[name]
    states = _episode(compiled, 1, 1)
    py, core = Controller(compiled), Controller(compiled).native_core()
    assert core is not None
    core.exact_reference()
    compared = 0
    for k, (s, target) in enumerate(states):
        py.step(s.mode, target, s.q, s.qd, s.t)
        core.step(s.mode, target, s.q, s.qd, s.t)
        if k % 10:
            continue
        assert py.last_stack is not None
        want, got = py.last_stack.qp(), core.last_qp()
        assert got is not None
        for key in ("H", "g", "A", "b", "C", "u", "lb", "ub"):
            a, b = np.asarray(getattr(want, key)), got[key]
            assert a.shape == b.shape, (k, key)
            finite = np.isfinite(a)
            assert np.array_equal(finite, np.isfinite(b)), (k, key)
            scale = max(1.0, float(np.max(np.abs(a[finite]), initial=0.0)))
            assert np.max(np.abs(a[finite] - b[finite]), initial=0.0) <= 1e-9 * scale, (k, key)
        compared += 1
    assert compared >= 20


@pytest.mark.parametrize("name", ["lever", "dual"])
def test_whole_decisions_agree(name: str, tasks) -> None:
    """One decision (1 s, 200 steps) from the same state: native and Python end together."""
    compiled = tasks[name]
    q0 = nominal_start(compiled.symbols)
    n = len(q0)
    for target in (ModeTarget(1), ModeTarget(0)):
        ends = []
        for native in (True, False):
            sim = Simulator(compiled, Controller(compiled),
                            State(q0.copy(), np.zeros(n), 0.0, compiled.graph.start),
                            native=native)
            record: list = []
            adv = sim.advance(target, 200, record=record)
            assert adv.steps == len(record) == sim.events.steps
            ends.append((sim.state.copy(), sim.events, record))
        (a, ea, ra), (b, eb, rb) = ends
        assert a.mode == b.mode and a.t == pytest.approx(b.t, abs=1e-12)
        assert np.max(np.abs(a.q - b.q)) < 1e-6
        assert (ea.braked, ea.relaxed, ea.clipped, len(ea.switches)) == \
            (eb.braked, eb.relaxed, eb.clipped, len(eb.switches))
        assert [r[3] for r in ra] == [r[3] for r in rb]


@pytest.mark.parametrize("name", ["pr2", "delta"])
def test_kinematics_matches_pinocchio(name: str, tasks) -> None:
    """rd_kinematics: joint placements, world Jacobian and its time derivative."""
    compiled = tasks[name]
    core = Controller(compiled).native_core()
    model = compiled.world.model
    data = model.createData()
    rng = np.random.default_rng(1)
    nj, nv = model.njoints, model.nv
    oMi, J, dJ, V = np.zeros((nj, 12)), np.zeros((nv, 6)), np.zeros((nv, 6)), np.zeros((nj, 6))
    for _ in range(5):
        q, qd = rng.uniform(-1, 1, model.nq), rng.uniform(-2, 2, nv)
        core.lib.rd_kinematics(native_core.ctypes.addressof(core._spec.chain), q.ctypes.data,
                               qd.ctypes.data, nv, oMi.ctypes.data, J.ctypes.data,
                               dJ.ctypes.data, V.ctypes.data)
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        for j in range(1, nj):
            m = data.oMi[j]
            want = np.concatenate((m.rotation.reshape(-1, order="F"), m.translation))
            assert np.allclose(oMi[j], want, atol=1e-12), j
        assert np.allclose(J.T, data.J, atol=1e-12)
        assert np.allclose(dJ.T, data.dJ, atol=1e-11)


def test_projector_matches_the_svd(tasks) -> None:
    """rd_projector (Jacobi) against numpy's SVD, full-rank and rank-deficient rows."""
    core = Controller(tasks["lever"]).native_core()
    rng = np.random.default_rng(2)
    n = 12
    for m, rank in ((4, 4), (8, 5), (12, 12), (3, 1)):
        a = rng.normal(size=(rank, n))
        rows = np.ascontiguousarray(rng.normal(size=(m, rank)) @ a)
        accel = rng.uniform(0.1, 10, n)
        p, work = np.zeros((n, n)), np.zeros(m * n)
        got_rank = core.lib.rd_projector(m, n, rows.ctypes.data, accel.ctypes.data, 1e-9,
                                         work.ctypes.data, p.ctypes.data, None)
        _, s, vt = np.linalg.svd(rows * accel, full_matrices=False)
        vr = vt[s > 1e-9 * s[0]]
        assert got_rank == rank == len(vr)
        assert np.allclose(p, np.eye(n) - vr.T @ vr, atol=1e-12)


class _Activation(ctypes.Structure):
    _fields_ = [("d", ctypes.c_void_p), ("dd", ctypes.c_void_p)] + [
        (k, ctypes.c_double) for k in ("margin", "zone", "fraction", "min_braking", "horizon")]


def test_capacity_skip_keeps_the_rows_and_capacities_of_the_full_computation(tasks) -> None:
    """rd_capacity_lowrank with the activation data: the rows rd_select keeps and their
    capacities are those without it; the rows it skips are dropped either way."""
    core = Controller(tasks["lever"]).native_core()
    lib = core.lib
    rng = np.random.default_rng(7)
    n, m, K = 14, 4, 400
    accel = rng.uniform(0.5, 8.0, n)
    rows_eq = rng.normal(size=(m, n))
    _, _, vt = np.linalg.svd(rows_eq * accel, full_matrices=False)
    v = np.ascontiguousarray(vt)                       # the row space: P = I − VᵀV
    jd = np.ascontiguousarray(rng.normal(size=(K, n)) * 0.3)
    d = np.ascontiguousarray(rng.uniform(0.0, 0.6, K))
    dd = np.ascontiguousarray(rng.normal(0.0, 1.0, K))
    act = _Activation(d.ctypes.data, dd.ctypes.data, 0.02, 0.08, 0.5, 1e-3, 0.02)
    work = np.zeros(8 * n)
    full, fast = np.zeros(K), np.zeros(K)
    for out, a in ((full, None), (fast, ctypes.byref(act))):
        lib.rd_capacity_lowrank(ctypes.c_int(K), ctypes.c_int(n), ctypes.c_int(m),
                                ctypes.c_void_p(jd.ctypes.data),
                                ctypes.c_void_p(accel.ctypes.data),
                                ctypes.c_void_p(v.ctypes.data), ctypes.c_double(1e-6),
                                ctypes.c_void_p(work.ctypes.data),
                                ctypes.c_void_p(out.ctypes.data), a, None)
    kept = []
    for cap in (full, fast):
        keep, a_out = np.zeros(K, dtype=np.int32), np.zeros(K)
        ptr = [ctypes.c_void_p(x.ctypes.data) for x in (d, jd, dd, accel, cap, keep, a_out)]
        consts = [ctypes.c_double(x) for x in (0.02, 0.08, 0.5, 1e-3, 0.02)]
        k = lib.rd_select(ctypes.c_int(K), ctypes.c_int(n), *ptr[:5], *consts, *ptr[5:])
        kept.append((keep[:k].copy(), a_out[:k].copy()))
    skipped = np.flatnonzero(fast != full)
    assert len(skipped) > K // 10                     # the shortcut was taken
    assert not np.isin(skipped, kept[0][0]).any()
    np.testing.assert_array_equal(kept[0][0], kept[1][0])
    np.testing.assert_array_equal(kept[0][1], kept[1][1])
    assert np.all(fast <= full)


def test_python_fallback_when_the_core_is_off(tasks, monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the library the controller says why and the simulator runs Python."""
    monkeypatch.setattr(native_core, "library", lambda: None)
    monkeypatch.setattr(native_core, "_WHY", "REACTDSL_NATIVE=0")
    compiled = tasks["lever"]
    ctl = Controller(compiled)
    assert ctl.native_core() is None and "REACTDSL_NATIVE=0" in ctl.native_unavailable
    q0 = nominal_start(compiled.symbols)
    sim = Simulator(compiled, ctl, State(q0, np.zeros_like(q0), 0.0, compiled.graph.start))
    assert sim.native is None
    assert sim.advance(ModeTarget(1), 10).steps == 10 and sim.last.backend != "native"


def test_a_new_world_rebuilds_the_core(tasks) -> None:
    """An obstacle added at run time: the core is rebuilt with its pairs."""
    compiled = tasks["lever"]
    q0 = nominal_start(compiled.symbols)
    sim = Simulator(compiled, Controller(compiled),
                    State(q0, np.zeros_like(q0), 0.0, compiled.graph.start))
    before = sim.native
    pairs = before._spec.npairs
    sim.add_obstacle({"name": "ball", "xyz": [0.3, 0.3, 0.4], "geometry": [{"sphere": 0.05}]})
    after = sim.native
    assert after is not None and after is not before and after._spec.npairs > pairs
    assert sim.advance(ModeTarget(1), 20).steps == 20


def test_capsule_box_closed_form_matches_coal(tasks) -> None:
    """csrc/closed_form.c against coal's GJK (tolerance 1e-6 on distances: GJK's own)."""
    import coal

    core = Controller(tasks["lever"]).native_core()
    rng = np.random.default_rng(3)
    checked = 0
    for _ in range(300):
        rc, hl, rb = rng.uniform(0.02, 0.1), rng.uniform(0.05, 0.3), rng.choice([0.0, 0.003])
        half = rng.uniform(0.05, 0.5, 3)
        mc = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.8, 0.8, 3))
        mb = pin.SE3(pin.exp3(rng.normal(size=3)), rng.uniform(-0.3, 0.3, 3))
        cap, box = coal.Capsule(rc, 2 * hl), coal.Box(*(2 * half))
        box.setSweptSphereRadius(rb)
        res = coal.DistanceResult()
        coal.distance(cap, coal.Transform3s(mc.rotation, mc.translation), box,
                      coal.Transform3s(mb.rotation, mb.translation), coal.DistanceRequest(), res)
        flat = [np.concatenate((m.rotation.reshape(-1, order="F"), m.translation))
                for m in (mc, mb)]
        out = np.zeros(10)
        rc_ = core.lib.rd_capsule_box(flat[0].ctypes.data, rc, hl, flat[1].ctypes.data,
                                      np.ascontiguousarray(half).ctypes.data, rb, 1,
                                      out.ctypes.data)
        if rc_ != 0:
            assert res.min_distance < rc + rb + 1e-6        # the segment touches the core
            continue
        checked += 1
        assert out[0] == pytest.approx(res.min_distance, abs=1e-6)
        if res.min_distance > 1e-3:
            assert np.allclose(out[1:4], res.normal, atol=1e-3)
            assert np.linalg.norm(out[7:10] - out[4:7]) == pytest.approx(out[0], abs=1e-9)
    assert checked > 200
