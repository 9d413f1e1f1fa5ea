"""CasADi functions → one C source text (``casadi.CodeGenerator``).

Every function is exported under its sanitised C name (see :mod:`.names`) with CasADi's
generated calling convention::

    int NAME(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
    int NAME_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w);
    casadi_int NAME_n_in(void), NAME_n_out(void);
    const casadi_int* NAME_sparsity_in(casadi_int i), * NAME_sparsity_out(casadi_int i);
    int NAME_checkout(void); void NAME_release(int mem); void NAME_incref(void), NAME_decref(void);

with ``casadi_real = double`` and ``casadi_int = long long`` (:data:`C_TYPES`).
Internal symbols carry the prefix ``rdcg_`` (:data:`MODULE`), which user names may not use.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca

MODULE = "rdcg"
"""CodeGenerator module name: prefix of the generated file's internal symbols."""

C_TYPES = {"casadi_real": "double", "casadi_int": "long long"}
"""The C types the generated code and the ctypes loader agree on."""

CODEGEN_OPTIONS: dict[str, object] = {"with_header": False, "with_export": True, **C_TYPES}
"""Options passed to ``casadi.CodeGenerator`` (part of the cache key)."""


def renamed(f: ca.Function, c_name: str) -> ca.Function:
    """``f`` under the name ``c_name`` (``f`` itself when the name already matches).

    SX functions are re-traced on fresh symbols (same expression graph, new name); other
    functions are wrapped in an MX function that calls them.
    """
    if f.name() == c_name:
        return f
    if f.is_a("SXFunction"):
        args = f.sx_in()
    else:
        args = f.mx_in()
    outs = f.call(args)
    return ca.Function(c_name, args, outs, f.name_in(), f.name_out())


def generate_c(functions: Sequence[tuple[str, ca.Function]]) -> str:
    """The C source exporting every ``(c_name, function)`` pair under ``c_name``."""
    cg = ca.CodeGenerator(MODULE, dict(CODEGEN_OPTIONS))
    for c_name, f in functions:
        cg.add(renamed(f, c_name))
    return cg.dump()
