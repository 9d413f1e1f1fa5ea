"""One generated C function, called through ``ctypes`` with preallocated buffers.

All buffers are allocated once: a nonzero buffer per input and output, the ``arg``/``res``
pointer arrays and the ``iw``/``w`` work vectors that ``NAME_work`` asks for. A call is then
one foreign call (~0.4 µs) plus copying the inputs in and (for :meth:`__call__`) the outputs
out. Dense inputs and outputs are numpy views of the nonzero buffers themselves (column-
major, so a ``m x n`` matrix is a Fortran-ordered array); sparse ones are gathered from /
scattered into dense arrays with their CCS pattern (structural zeros stay 0).

Three ways to call, fastest last:

* ``f(*inputs) -> tuple[np.ndarray, ...]``: fresh output arrays, safe to keep;
* ``f.call_into(inputs, outputs)``: writes into caller-owned arrays, no allocation;
* write ``f.inputs[i][...] = x``, call ``f.eval()``, read ``f.outputs[j]`` (or
  ``f.call_views(*inputs)``): no copies at all, but the output arrays are **overwritten by
  the next call**.

An instance is not thread-safe (its buffers are shared by its calls); use :meth:`clone` to
get one per thread. The foreign call releases the GIL.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from typing import Any

import numpy as np

from .errors import CodegenError
from .sparsity import Sparsity

_INT = ctypes.c_longlong
_REAL = ctypes.c_double
_INT_P = ctypes.POINTER(_INT)


class CompiledFunction:
    """A CasADi-generated function ``c_name`` in a loaded library.

    ``name`` is the original (task-file) name, ``c_name`` the exported C symbol.
    """

    def __init__(self, lib: ctypes.CDLL, c_name: str, name: str | None = None) -> None:
        self.name = name if name is not None else c_name
        self.c_name = c_name
        self._lib = lib
        try:
            self._fn = getattr(lib, c_name)
            n_in_fn = getattr(lib, f"{c_name}_n_in")
            n_out_fn = getattr(lib, f"{c_name}_n_out")
            sp_in, sp_out = (getattr(lib, f"{c_name}_sparsity_{s}") for s in ("in", "out"))
            work = getattr(lib, f"{c_name}_work")
            self._checkout = getattr(lib, f"{c_name}_checkout", None)
            self._release = getattr(lib, f"{c_name}_release", None)
            self._incref = getattr(lib, f"{c_name}_incref", None)
            self._decref = getattr(lib, f"{c_name}_decref", None)
            names_in = getattr(lib, f"{c_name}_name_in", None)
            names_out = getattr(lib, f"{c_name}_name_out", None)
        except AttributeError as exc:
            raise CodegenError(f"library lacks the symbols of function {c_name!r}: {exc}") from exc
        self._fn.restype = ctypes.c_int
        for g in (n_in_fn, n_out_fn):
            g.restype, g.argtypes = _INT, []
        for g in (sp_in, sp_out):
            g.restype, g.argtypes = _INT_P, [_INT]
        for g in (names_in, names_out):
            if g is not None:
                g.restype, g.argtypes = ctypes.c_char_p, [_INT]
        work.restype, work.argtypes = ctypes.c_int, [_INT_P] * 4
        self.n_in, self.n_out = int(n_in_fn()), int(n_out_fn())
        self.sparsity_in = tuple(Sparsity.from_pointer(sp_in(i)) for i in range(self.n_in))
        self.sparsity_out = tuple(Sparsity.from_pointer(sp_out(i)) for i in range(self.n_out))
        self.name_in = tuple(_decode(names_in, i) for i in range(self.n_in))
        self.name_out = tuple(_decode(names_out, i) for i in range(self.n_out))
        sz = [_INT() for _ in range(4)]
        if work(*(ctypes.byref(s) for s in sz)) != 0:
            raise CodegenError(f"{c_name}_work failed")
        sz_arg, sz_res, sz_iw, sz_w = (max(int(s.value), 1) for s in sz)

        if self._incref is not None:
            self._incref.restype, self._incref.argtypes = None, []
            self._incref()
        self._mem = 0
        if self._checkout is not None:
            self._checkout.restype, self._checkout.argtypes = ctypes.c_int, []
            self._mem = int(self._checkout())
        self._closed = False

        # Nonzero buffers (what C reads/writes) and the dense arrays the user sees.
        self._nz_in = [np.zeros(s.nnz) for s in self.sparsity_in]
        self._nz_out = [np.zeros(s.nnz) for s in self.sparsity_out]
        self.inputs: tuple[np.ndarray, ...] = tuple(
            _dense_view(nz, s) for nz, s in zip(self._nz_in, self.sparsity_in, strict=True))
        self.outputs: tuple[np.ndarray, ...] = tuple(
            _dense_view(nz, s) for nz, s in zip(self._nz_out, self.sparsity_out, strict=True))
        # (nonzero buffer, flat column-major view of the dense array, nonzero positions)
        self._gather = [(self._nz_in[i], self.inputs[i].reshape(-1, order="F"), s.flat_index)
                        for i, s in enumerate(self.sparsity_in) if not s.is_dense]
        self._scatter = [(self.outputs[j].reshape(-1, order="F"), s.flat_index, self._nz_out[j])
                         for j, s in enumerate(self.sparsity_out) if not s.is_dense]
        self._arg = (ctypes.c_void_p * sz_arg)(*(nz.ctypes.data for nz in self._nz_in))
        self._res = (ctypes.c_void_p * sz_res)(*(nz.ctypes.data for nz in self._nz_out))
        self._iw = (_INT * sz_iw)()
        self._w = (_REAL * sz_w)()
        self._cmem = ctypes.c_int(self._mem)

    # -- calling ---------------------------------------------------------------------------
    def eval(self) -> None:
        """Evaluate on the current :attr:`inputs`, writing :attr:`outputs` in place."""
        for nz, flat, idx in self._gather:
            nz[:] = flat[idx]
        rc = self._fn(self._arg, self._res, self._iw, self._w, self._cmem)
        if rc:
            raise CodegenError(f"generated function {self.c_name!r} returned {rc}")
        for flat, idx, nz in self._scatter:
            flat[idx] = nz

    def _set_inputs(self, inputs: Sequence[Any]) -> None:
        if len(inputs) != self.n_in:
            raise TypeError(f"{self.name}() takes {self.n_in} inputs, got {len(inputs)}")
        for buf, x in zip(self.inputs, inputs):  # noqa: B905 - lengths checked above
            try:
                buf[...] = x
            except ValueError:
                arr = np.asarray(x, dtype=float)
                if arr.size != buf.size:
                    raise ValueError(f"{self.name}(): input of shape {arr.shape} where "
                                     f"{buf.shape} is expected") from None
                buf[...] = arr.reshape(buf.shape, order="F")

    def call_views(self, *inputs: Any) -> tuple[np.ndarray, ...]:
        """Evaluate and return the internal output arrays (overwritten on the next call)."""
        self._set_inputs(inputs)
        self.eval()
        return self.outputs

    def __call__(self, *inputs: Any) -> tuple[np.ndarray, ...]:
        """Evaluate on ``inputs`` (array-likes of the input shapes; scalars for 1x1) and
        return freshly allocated dense outputs."""
        self._set_inputs(inputs)
        self.eval()
        return tuple([o.copy() for o in self.outputs])

    def call_into(self, inputs: Sequence[Any], outputs: Sequence[np.ndarray | None]) -> None:
        """Evaluate on ``inputs`` and copy output ``j`` into ``outputs[j]`` (a float array of
        the output's shape; ``None`` skips it). Allocates nothing."""
        self._set_inputs(inputs)
        self.eval()
        for dst, src in zip(outputs, self.outputs, strict=False):
            if dst is not None:
                np.copyto(dst, src)

    # -- bookkeeping -----------------------------------------------------------------------
    @property
    def shapes_in(self) -> tuple[tuple[int, ...], ...]:
        """numpy shapes of the inputs (``(n,)`` for column vectors)."""
        return tuple(s.shape for s in self.sparsity_in)

    @property
    def shapes_out(self) -> tuple[tuple[int, ...], ...]:
        """numpy shapes of the outputs (``(n,)`` for column vectors)."""
        return tuple(s.shape for s in self.sparsity_out)

    def signature(self) -> dict[str, object]:
        """Input/output names, shapes and nonzero counts, as stored in the manifest."""
        return {
            "inputs": [{"name": n, **s.to_json()} for n, s in
                       zip(self.name_in, self.sparsity_in, strict=True)],
            "outputs": [{"name": n, **s.to_json()} for n, s in
                        zip(self.name_out, self.sparsity_out, strict=True)],
        }

    def clone(self) -> CompiledFunction:
        """Another instance of the same function with its own buffers (e.g. per thread)."""
        return CompiledFunction(self._lib, self.c_name, self.name)

    def close(self) -> None:
        """Release the CasADi memory object; further calls raise :class:`CodegenError`."""
        if self._closed:
            return
        self._closed = True
        self._fn = self._closed_stub
        if self._release is not None:
            self._release.restype, self._release.argtypes = None, [ctypes.c_int]
            self._release(self._mem)
        if self._decref is not None:
            self._decref.restype, self._decref.argtypes = None, []
            self._decref()

    def _closed_stub(self, *_args: object) -> int:
        raise CodegenError(f"function {self.name!r} is closed (its library was unloaded)")

    def __repr__(self) -> str:
        ins = ", ".join(f"{n}{list(s.shape)}" for n, s in zip(self.name_in, self.sparsity_in,
                                                               strict=True))
        outs = ", ".join(f"{n}{list(s.shape)}" for n, s in zip(self.name_out, self.sparsity_out,
                                                                strict=True))
        return f"CompiledFunction({self.name!r} -> {self.c_name}: ({ins}) -> ({outs}))"


def _decode(getter: Any, i: int) -> str:
    if getter is None:
        return f"i{i}"
    raw = getter(i)
    return raw.decode() if raw else f"i{i}"


def _dense_view(nz: np.ndarray, s: Sparsity) -> np.ndarray:
    """The dense array for pattern ``s``: a view of ``nz`` when dense, else zeros."""
    if s.is_dense:
        return nz.reshape(s.shape, order="F")
    return np.zeros(s.shape, order="F")
