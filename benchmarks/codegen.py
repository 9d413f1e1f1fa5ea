"""Compiled C functions (reactdsl.codegen) against the CasADi virtual machine, as JSON.

The function is a 20-joint spatial chain (revolute joints about alternating z/y/x axes,
unit-ish links) written directly in CasADi SX: ``chain(q[20], qd[20], t[1]) -> (f[12],
J[12x20], fd[12], fdd0[12])`` where ``f`` is the end-effector position and rotation
(column-major) plus a time-varying target offset, ``J = ∂f/∂q``, ``fd`` and ``fdd0`` the
first and second time derivatives (docs/architecture.md, "Derivatives").

Per-call medians (µs, over ``N_CALLS`` calls, same inputs):

* ``vm_numpy``: ``f(q, qd, t)`` with numpy arguments (DM conversion both ways);
* ``vm_buffer``: ``Function.buffer()`` with preallocated numpy buffers;
* ``compiled_call``: ``CompiledFunction.__call__`` (copies in, fresh outputs);
* ``compiled_views``: ``call_views`` (copies in, internal outputs returned);
* ``compiled_eval``: ``eval()`` on inputs already in the buffers (one ctypes call).

Also: max |compiled − VM| over the outputs, cold build time and cache-hit time, and gcc
compile times at -O1 and -O2. Run: ``.venv/bin/python benchmarks/codegen.py``
"""

from __future__ import annotations

import json
import platform
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np
from timing import median_us as _median_us

from reactdsl.codegen import build_library

N_CALLS = 5000
N_JOINTS = 20



def median_us(call, n: int = N_CALLS) -> float:
    return _median_us(call, n)


def rot(axis: int, a: ca.SX) -> ca.SX:
    """Rotation matrix about coordinate axis ``axis`` by angle ``a``."""
    c, s = ca.cos(a), ca.sin(a)
    if axis == 0:
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, -s), ca.horzcat(0, s, c))
    if axis == 1:
        return ca.vertcat(ca.horzcat(c, 0, s), ca.horzcat(0, 1, 0), ca.horzcat(-s, 0, c))
    return ca.vertcat(ca.horzcat(c, -s, 0), ca.horzcat(s, c, 0), ca.horzcat(0, 0, 1))


def chain_function(n: int = N_JOINTS) -> ca.Function:
    """The benchmark function (see the module docstring)."""
    q, qd, t = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("t")
    r, p = ca.SX.eye(3), ca.SX.zeros(3)
    for i in range(n):
        r = r @ rot(i % 3, q[i])
        p = p + r @ ca.DM([0.1, 0.02 * (i % 2), 0.3 / (1 + i % 4)])
    target = ca.vertcat(0.3 * ca.sin(t), 0.2 * ca.cos(2 * t), 0.5)
    f = ca.vertcat(p - target, ca.vec(r))
    z, zd = ca.vertcat(q, t), ca.vertcat(qd, 1)
    fd = ca.jtimes(f, z, zd)
    fdd0 = ca.jtimes(fd, z, zd)
    return ca.Function("chain", [q, qd, t], [f, ca.jacobian(f, q), fd, fdd0],
                       ["q", "qd", "t"], ["f", "J", "fd", "fdd0"])


def main() -> None:
    f = chain_function()
    rng = np.random.default_rng(0)
    q, qd, t = rng.standard_normal(N_JOINTS), rng.standard_normal(N_JOINTS), np.array([0.3])
    out: dict[str, object] = {"machine": platform.processor() or platform.machine(),
                              "function": str(f), "n_instructions": f.n_instructions()}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        compile_s = {}
        for flag in ("-O1", "-O2"):
            t0 = time.perf_counter()
            lib = build_library([f], cache_root=root, flags=[flag], key_parts={"b": 1})
            compile_s[flag] = {"build_s": time.perf_counter() - t0, **lib.timings_s}
        t0 = time.perf_counter()
        hit = build_library(lambda: [f], cache_root=root, key_parts={"b": 1})
        out["cache_hit_s"] = time.perf_counter() - t0
        assert hit.from_cache
        out["cold_build"] = compile_s
        g = hit["chain"]

        ref = [np.array(ca.densify(o)) for o in f(q, qd, t)]
        got = g(q, qd, t)
        out["max_abs_error"] = max(float(np.abs(a.reshape(r.shape) - r).max())
                                   for a, r in zip(got, ref, strict=True))

        buf, trigger = f.buffer()
        ins = [q.copy(), qd.copy(), t.copy()]
        outs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, a in enumerate(ins):
            buf.set_arg(i, memoryview(a))
        for j, o in enumerate(outs):
            buf.set_res(j, memoryview(o))
        g.call_views(q, qd, t)
        out["per_call_us"] = {
            "vm_numpy": median_us(lambda: f(q, qd, t)),
            "vm_buffer": median_us(trigger),
            "compiled_call": median_us(lambda: g(q, qd, t)),
            "compiled_views": median_us(lambda: g.call_views(q, qd, t)),
            "compiled_eval": median_us(g.eval),
        }
        per = out["per_call_us"]
        out["ratio_vm_numpy_over_compiled_call"] = per["vm_numpy"] / per["compiled_call"]
        out["ratio_vm_buffer_over_compiled_eval"] = per["vm_buffer"] / per["compiled_eval"]
        hit.close()
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
