"""Controller.step reproduces the recorded q̈ of the reference runs (``data/``).

The reference was recorded with the controller before its speed-up (the per-(mode, target)
plans of the QP) by
``data/make_controller_reference.py``; the states are rebuilt by integrating the recorded q̈
(open loop), so every step sees the state the reference saw, and the controller's own memory
(the previous q̈ of the midpoint rule, the drift observer, DAQP's working set) follows the
same sequence. The QP has a positive definite cost, so its solution is unique: q̈ must agree
to rounding (relative 1e-8), and the row counts exactly.

Rounding is all that may differ, but it is amplified: the original code itself reproduces
the recorded q̈ only to ~1e-10 (lever) and ~2.5e-9 (dual) in another process (it depends on
where numpy's arrays happen to lie: some of its SIMD reductions, and BLAS, sum in an order
that depends on the alignment), and the QP (accelerations weighted 1e-3 against rows of
weight 1) turns last-bit changes of its data into ~1e-9 changes of q̈ on some steps. The new
code, numpy or C kernels, stays within the same ~2.5e-9.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from reactdsl.compiler import compile_task
from reactdsl.control import native
from reactdsl.control.controller import Controller

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DATA = HERE / "data" / "controller_reference.npz"
RTOL = 1e-8


def _maker():
    spec = importlib.util.spec_from_file_location("make_controller_reference",
                                                  HERE / "data" / "make_controller_reference.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def compiled_tasks(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("ref")
    return {n: compile_task(ROOT / "tasks" / f"{n}.yaml", out / n) for n in TASKS}


TASKS = ("lever", "dual", "pr2")


@pytest.mark.parametrize("kernels", [True, False], ids=["kernels", "numpy"])
@pytest.mark.parametrize("name", TASKS)
def test_steps_match_the_reference(name: str, kernels: bool, compiled_tasks,
                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """Both implementations: the C kernels (default where they build) and numpy."""
    if not kernels:
        monkeypatch.setattr(native, "library", lambda: None)
    elif native.library() is None:
        pytest.skip("no C kernels here")
    ref = np.load(DATA)
    maker = _maker()
    compiled = compiled_tasks[name]
    targets = maker.target_list(len(compiled.graph.modes), ref[f"{name}_configs"])
    ctl = Controller(compiled)
    assert (ctl.collisions is not None and ctl.collisions._kernels is not None) == kernels
    dt = 1.0 / compiled.task.controller.rate_hz
    for seg in range(int(ref["segments"])):
        p = f"{name}_{seg}_"
        q, qd, t = ref[p + "q0"].copy(), ref[p + "qd0"].copy(), float(ref[p + "t0"])
        ctl.reset()
        for k, (mode, code, want, counts) in enumerate(zip(
                ref[p + "mode"], ref[p + "target"], ref[p + "qdd"], ref[p + "counts"],
                strict=True)):
            res = ctl.step(int(mode), targets[int(code)], q, qd, t)
            got = (res.hard_rows, res.target_rows, res.collision_rows,
                   ("solved", "braked", "clipped", "relaxed").index(res.status))
            assert got == tuple(int(c) for c in counts), f"{p}{k}: rows/status {got} != {counts}"
            err = float(np.max(np.abs(res.qdd - want)))
            scale = max(1.0, float(np.max(np.abs(want))))
            assert err <= RTOL * scale, f"{p}{k}: |Δq̈| = {err:.3g} (scale {scale:.3g})"
            q = q + qd * dt + (0.5 * dt**2) * want
            qd = qd + want * dt
            t += dt
