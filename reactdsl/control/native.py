"""C kernels of the controller's per-step vector math (box bounds, collision broad phase,
witness-point rows and the braking barrier of the collision rows), compiled once per
machine and loaded with ctypes.

Why: a controller step is ~200 numpy operations on arrays of 3 to a few hundred entries, and
each costs ~0.5–1.5 µs of Python/numpy overhead whatever its size; these kernels do the
same arithmetic in one foreign call each (~1 µs). The numpy implementations stay next to
their callers (``limits.py``, ``collision.py``, ``barrier.py``): they are the reference the
tests compare the kernels with, and the fallback where no C compiler works
(``REACTDSL_NATIVE=0`` forces them).

The C code repeats the numpy formulas operation for operation (IEEE double, no fast-math,
no FMA contraction: ``-ffp-contract=off``), so elementwise results are bit-identical; sums
(the 3- and 6-term dot products, the products with the Jacobian) are taken left to right,
which may differ from numpy's einsum/BLAS order in the last bit.

Build: the sources in ``csrc/`` (``rd.h`` and one ``.c`` file per kernel family) are compiled
with the project's C compiler (``codegen.Compiler``, ``$CC`` or gcc) at ``-O2`` into
``<cache root>/native/<sha256>/`` (the same cache root as the task libraries; the key covers
the sources, the compiler's version and the flags), written under a temporary name and
renamed into place, so concurrent first uses are safe.

Data passing: every array a kernel reads or writes is a numpy array whose address is taken
once (``address``); the per-mode constant arrays go into one ``ctypes.Structure`` per mode,
passed by address, so a call converts a handful of scalars only.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import warnings
from pathlib import Path

import numpy as np

from ..codegen import CodegenError, Compiler, default_cache_root
from .native_build import Unit, build_shared, warning_flags

CSRC = Path(__file__).with_name("csrc")
"""The C sources: ``rd.h`` (shared declarations) and one file per kernel family."""
KERNEL_FILES = ("limits_box.c", "collision_rows.c", "barrier.c", "capacity.c")
"""The kernels of this library (the native core adds its own files, ``native_core``)."""


def source_text(names: tuple[str, ...] = KERNEL_FILES) -> str:
    """The header and the named sources as one text (what the cache key covers)."""
    return "\0".join((CSRC / n).read_text() for n in ("rd.h", *names))


FLAGS = ("-O2", "-ffp-contract=off", "-fno-fast-math")
"""No fast-math and no FMA contraction: the kernels must round as numpy does."""

_LIB: ctypes.CDLL | None = None
_TRIED = False

_P = ctypes.c_void_p
_I = ctypes.c_int
_D = ctypes.c_double


def address(a: np.ndarray) -> int:
    """The data address of a C-contiguous numpy array (kept alive by the caller)."""
    assert a.flags.c_contiguous or a.ndim <= 1, "kernel arrays must be C-contiguous"
    return a.ctypes.data


def library() -> ctypes.CDLL | None:
    """The kernels (built and loaded on the first call), or None when they are disabled
    (``REACTDSL_NATIVE=0``) or cannot be built here (with a warning: the controller then
    runs its numpy code, ~3× slower)."""
    global _LIB, _TRIED
    if _TRIED:
        return _LIB
    _TRIED = True
    if os.environ.get("REACTDSL_NATIVE", "1") == "0":
        return None
    try:
        try:
            _LIB = _load(_build())
        except OSError:                # a damaged cached file: build it again, once
            _LIB = _load(_build(fresh=True))
    except (CodegenError, OSError) as exc:
        warnings.warn(f"reactdsl: controller kernels unavailable, using numpy: {exc}",
                      RuntimeWarning, stacklevel=2)
        _LIB = None
    return _LIB


def _build(fresh: bool = False) -> Path:
    """The compiled library in the cache (compiled on a miss, or always with ``fresh``)."""
    compiler = Compiler(flags=FLAGS)
    key = hashlib.sha256("\0".join(
        [source_text(), *compiler.argv, compiler.version(), *compiler.flags]).encode()).hexdigest()
    folder = default_cache_root() / "native" / key[:32]
    lib = folder / "librdcontrol.so"
    if lib.is_file() and not fresh:
        return lib
    folder.mkdir(parents=True, exist_ok=True)
    tag = f"{os.getpid()}-{os.urandom(4).hex()}"
    tmp = folder / f".lib-{tag}.so"
    try:
        build_shared([Unit(CSRC / n, warning_flags()) for n in KERNEL_FILES], tmp,
                     compiler)
        os.replace(tmp, lib)           # atomic: a concurrent builder's copy is as good
    finally:
        tmp.unlink(missing_ok=True)
    return lib


def _load(path: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(path))
    lib.rd_version.restype = _I
    lib.rd_version.argtypes = []
    if lib.rd_version() != 5:
        raise CodegenError(f"{path}: unexpected kernel version")
    lib.rd_box.restype = None
    lib.rd_box.argtypes = [_I, _P, _P, _P, _D, _P, _P]
    lib.rd_broad.restype = _I
    lib.rd_broad.argtypes = [_P, _P, _P, _D, _D, _D, _I, _P, _P, _P, _P, _P]
    lib.rd_witness.restype = _I
    lib.rd_witness.argtypes = [_P, _P, _P, _I, _P, _P, _P, _P, _P, _P, _P, _P, _P, _P]
    lib.rd_select.restype = _I
    lib.rd_select.argtypes = [_I, _I, _P, _P, _P, _P, _P, _D, _D, _D, _D, _D, _P, _P]
    lib.rd_rhs.restype = None
    lib.rd_rhs.argtypes = [_I, _I, _P, _P, _P, _P, _P, _P, _P, _P, _D, _D, _D, _D, _P]
    lib.rd_capacity.restype = None
    lib.rd_capacity.argtypes = [_I, _I, _P, _P, _P, _D, _P, _P, _P]
    return lib


class CMode(ctypes.Structure):
    """``rd_mode``: the constant arrays of one mode's collision pairs."""

    _fields_ = [("P", _I), ("G", _I), ("S", _I), ("nv", _I), ("ng", _I),
                ("slot_joint", _P), ("geo_slot", _P), ("local_center", _P), ("radius", _P),
                ("ia", _P), ("ib", _P), ("radius_sum", _P), ("geo_a", _P), ("geo_b", _P),
                ("pair_ids", _P), ("slot_a", _P), ("slot_b", _P), ("curv_a", _P),
                ("curv_b", _P), ("mask", _P), ("offset", _P)]


class CWorld(ctypes.Structure):
    """``rd_world``: pinocchio's and coal's live arrays and the kernels' work buffers."""

    _fields_ = [("placements", _P), ("J", _P), ("dJ", _P), ("results", _P),
                ("stride", ctypes.c_long), ("vs", _P), ("centers", _P), ("vel", _P),
                ("wr", _P), ("active", _P)]
