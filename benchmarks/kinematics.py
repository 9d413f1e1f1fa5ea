"""Timing of the symbolic kinematics on PR2 (all frames), printed as JSON.

Build time: ``SymbolicKinematics(model)`` + ``casadi_function()`` (seconds). Per-call time:
median over 1000 calls (microseconds) of the SX Function in the CasADi virtual machine,
called with a numpy array (``f(q)``, includes argument/result conversion) and through
``Function.buffer()`` (preallocated buffers, no conversion); pinocchio's
``framesForwardKinematics`` on the same model is given for reference.

Run: ``.venv/bin/python benchmarks/kinematics.py``
"""

from __future__ import annotations

import json
import time

import numpy as np
import pinocchio as pin
from timing import median_us as _median_us

from reactdsl.spec.urdf import package_dir
from reactdsl.world.kinematics import SymbolicKinematics

N_CALLS = 1000



def median_us(call, n: int = N_CALLS) -> float:
    return _median_us(call, n)


def bench(root: str | None, jacobian: bool) -> dict[str, object]:
    urdf = package_dir("example-robot-data") / "robots/pr2_description/urdf/pr2.urdf"
    model = (pin.buildModelFromUrdf(str(urdf), pin.JointModelPlanar()) if root == "planar"
             else pin.buildModelFromUrdf(str(urdf)))
    t = time.perf_counter()
    kin = SymbolicKinematics(model)
    f = kin.casadi_function(jacobian=jacobian)
    build_s = time.perf_counter() - t

    q = np.random.default_rng(0).uniform(-1.0, 1.0, kin.nq)
    buf, run = f.buffer()
    arg = np.array(q)
    outs = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]  # nonzeros, column-major
    buf.set_arg(0, memoryview(arg))
    for i, o in enumerate(outs):
        buf.set_res(i, memoryview(o))
    run()
    assert np.allclose(outs[-1], f(q)[f.n_out() - 1].nonzeros())

    data, qp = model.createData(), kin.to_pin_q(q)
    return {
        "robot": "pr2" + (f"+{root}" if root else ""),
        "nq": kin.nq,
        "frames": model.nframes,
        "jacobian": jacobian,
        "build_s": round(build_s, 4),
        "n_instructions": f.n_instructions(),
        "call_numpy_us": round(median_us(lambda: f(q)), 2),
        "call_buffer_us": round(median_us(run), 2),
        "pinocchio_framesForwardKinematics_us": round(
            median_us(lambda: pin.framesForwardKinematics(model, data, qp)), 2),
    }


def main() -> None:
    results = [bench(root, jac) for root in (None, "planar") for jac in (False, True)]
    print(json.dumps({"benchmark": "kinematics", "calls": N_CALLS, "results": results},
                     indent=2))


if __name__ == "__main__":
    main()
