"""``benchmarks/controller.py --baseline``: another checkout's controller takes this
checkout's targets (every baseline module, the step plans included, not just the controller)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from reactdsl.compiler import compile_task
from reactdsl.control.controller import Controller
from reactdsl.control.targets import ConfigTarget, ModeTarget
from reactdsl.graph.checks import nominal_start

ROOT = Path(__file__).resolve().parents[2]


def test_a_baseline_controller_steps_with_this_checkouts_targets(bench_script, tmp_path) -> None:
    bench = bench_script("controller")
    baseline = bench.load_baseline(ROOT / "reactdsl" / "control")   # this checkout as its own
    c = compile_task(ROOT / "tasks" / "lever.yaml", tmp_path)
    q0 = nominal_start(c.symbols)
    qd0 = np.zeros_like(q0)
    for target in (ModeTarget(1), ConfigTarget(q0 + 0.1)):
        got = baseline(c).step(c.graph.start, target, q0, qd0, 0.0)
        want = Controller(c).step(c.graph.start, target, q0, qd0, 0.0)
        assert got.status == want.status
        np.testing.assert_allclose(got.qdd, want.qdd, atol=1e-12)
