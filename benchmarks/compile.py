"""Compile time per task file (cold and cached) and per-call time of the compiled per-mode
functions against the CasADi virtual machine on the same inputs, as JSON.

Cold: a fresh output folder (gcc runs). Cached: the same folder again (no gcc). Per call:
median µs over ``N`` calls of the start mode's function ``(q, q̇, t) -> (f, J, ḟ, f̈₀, g, G,
ġ₀)``: the CasADi VM with numpy arguments, the VM through ``Function.buffer()``, and the
compiled C through ``CompiledFunction.call_views`` (inputs copied into preallocated buffers,
outputs are views). Ratios are against the VM measured in the same run.

    .venv/bin/python benchmarks/compile.py [task ...]     (default: all four tasks)
"""

from __future__ import annotations

import json
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from timing import median_us as _median_us

from reactdsl.compiler import _functions, compile_task, mode_function_name

ROOT = Path(__file__).resolve().parents[1]
N = 3000



def median_us(call, n: int = N) -> float:
    return _median_us(call, n)


def bench(name: str, folder: Path) -> dict:
    path = ROOT / "tasks" / f"{name}.yaml"
    t0 = time.perf_counter()
    cold = compile_task(path, folder / name)
    cold_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    warm = compile_task(path, folder / name)
    cached_s = time.perf_counter() - t0
    assert warm.library.from_cache
    start = warm.graph.start
    largest = max(range(len(warm.graph.modes)),
                  key=lambda m: sum(c.rows for c in warm.constraints.of(m, bounds=False)))
    calls = {"start_mode": _calls(warm, start), "largest_mode": _calls(warm, largest)}
    return {
        "task": name, "modes": len(warm.graph.modes), "nq": warm.world.nq,
        "compile_cold_s": round(cold_s, 3), "compile_cached_s": round(cached_s, 3),
        "codegen_timings_s": {k: round(v, 3) for k, v in cold.library.timings_s.items()},
        "per_call": calls,
    }


def _calls(done, mode: int) -> dict:
    vm = _functions(done.symbols, done.graph, done.constraints)[mode_function_name(mode)]
    fn = done.mode_function(mode)
    rng = np.random.default_rng(0)
    q = done.world.neutral() + rng.uniform(-0.3, 0.3, done.world.nq)
    qd = rng.uniform(-0.5, 0.5, done.world.nq)
    t = np.array([1.0])
    buf, trigger = vm.buffer()
    outs = [np.zeros(vm.nnz_out(i)) for i in range(vm.n_out())]
    ins = [q.copy(), qd.copy(), t.copy()]
    for i, a in enumerate(ins):
        buf.set_arg(i, memoryview(a))
    for i, o in enumerate(outs):
        buf.set_res(i, memoryview(o))
    vm_np = median_us(lambda: vm.call([q, qd, t]))
    vm_buf = median_us(trigger)
    compiled = median_us(lambda: fn.call_views(q, qd, t))
    got = fn(q, qd, t)
    want = [np.asarray(x) for x in vm.call([q, qd, t])]
    err = max(float(np.abs(np.asarray(g).reshape(w.shape) - w).max()) if w.size else 0.0
              for g, w in zip(got, want, strict=True))
    return {
        "mode": mode, "rows": int(sum(c.rows for c in done.constraints.of(mode, bounds=False))),
        "instructions": vm.n_instructions(),
        "us": {"vm_numpy": round(vm_np, 2), "vm_buffer": round(vm_buf, 2),
               "compiled_views": round(compiled, 2)},
        "speedup_vs_vm_numpy": round(vm_np / compiled, 1),
        "speedup_vs_vm_buffer": round(vm_buf / compiled, 1),
        "max_abs_diff_vs_vm": err,
    }


def main(names: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        results = [bench(n, Path(tmp)) for n in names]
    print(json.dumps({"benchmark": "compile", "machine": platform.processor() or
                      platform.machine(), "calls": N, "results": results}, indent=1))


if __name__ == "__main__":
    main(sys.argv[1:] or ["lever", "dual", "delta", "pr2"])
