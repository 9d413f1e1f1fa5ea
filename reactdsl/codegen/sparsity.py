"""CasADi's compressed column storage (CCS) pattern, as the generated C exports it.

``NAME_sparsity_in(i)`` / ``NAME_sparsity_out(i)`` return a ``casadi_int`` array
``[nrow, ncol, colind[0..ncol], row[0..nnz-1]]``, or ``[nrow, ncol, 1]`` for a dense
matrix (a real CCS has ``colind[0] == 0``, so the ``1`` is unambiguous). Nonzeros are
stored column by column (column-major), so nonzero ``k`` in column ``j`` sits at
``dense[row[k], j]``, i.e. at flat Fortran-order index ``row[k] + nrow * j``.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Sparsity:
    """A ``nrow x ncol`` pattern; ``flat_index[k]`` is the column-major position of nonzero k."""

    nrow: int
    ncol: int
    flat_index: np.ndarray

    @property
    def nnz(self) -> int:
        """Number of structural nonzeros."""
        return int(self.flat_index.size)

    @property
    def is_dense(self) -> bool:
        """Every entry is a structural nonzero (the nonzero vector *is* the dense matrix)."""
        return self.nnz == self.nrow * self.ncol

    @property
    def shape(self) -> tuple[int, ...]:
        """numpy shape of the dense value: ``(nrow,)`` for a column vector, else 2-D."""
        return (self.nrow,) if self.ncol == 1 else (self.nrow, self.ncol)

    @classmethod
    def from_pointer(cls, ptr: ctypes._Pointer) -> Sparsity:  # type: ignore[name-defined]
        """Decode a compressed pattern pointed to by a ``POINTER(c_longlong)``."""
        if not ptr:
            raise ValueError("null sparsity pointer")
        nrow, ncol = int(ptr[0]), int(ptr[1])
        if ptr[2] == 1 or ncol == 0:
            return cls(nrow, ncol, np.arange(nrow * ncol, dtype=np.intp))
        colind = np.array(ptr[2: 3 + ncol], dtype=np.intp)
        nnz = int(colind[-1])
        row = np.array(ptr[3 + ncol: 3 + ncol + nnz], dtype=np.intp)
        cols = np.repeat(np.arange(ncol, dtype=np.intp), np.diff(colind))
        return cls(nrow, ncol, row + nrow * cols)

    def to_json(self) -> dict[str, object]:
        """Shape and nonzero count, as stored in the manifest."""
        return {"shape": [self.nrow, self.ncol], "nnz": self.nnz}
