"""Braking capacity over the constrained motion of a mode (the safety protocol: docs/results.md).

In mode σ the accelerations satisfy the equality rows ``A q̈ = b`` (grasps, closed chains,
resting objects), so a row with gradient j (a collision row's J_d, a joint's unit vector e_i,
a hard inequality's G_k) cannot use the whole box ``|q̈| ≤ a``: a held cube's coordinates
move only as far as the arms move them, a valve turns only as fast as the wrist can turn it.
A barrier sized from the box alone brakes too late for such a row (measured: the delta's
held box got a design deceleration of 7.95 m/s² where the grasp allows 5.07; on pr2 the
valve's and the wrist's limit barriers, each feasible alone, were infeasible together).

The capacity of a row is the linear program (units of j·q̈, m/s² or rad/s²)

    c(j) = max j·x   s.t.   A x = 0,   −a ≤ x ≤ a

(the homogeneous part: what b takes is left to the design fraction β of the barriers).
``NullSpace.capacity`` returns a lower bound of it from feasible points, so barriers sized
with it are conservative. It works in the scaled coordinates y = x / a, where the box is
|y| ≤ 1 and the rows are j_s = j∘a, A_s = A diag(a) (unscaled, a slow joint in the
projection — the PR2 torso at 0.1 m/s² — capped every candidate at a tenth of what the
head could do): with P = I − V_r V_rᵀ the orthogonal projector onto null(A_s) (V_r: the
right singular vectors of A_s with singular value above ``RANK_TOL`` σ_max), for each
candidate w ∈ {sign(j_s), sign(P j_s), P j_s} the point y = P w / ‖P w‖_∞ lies on the box
and in null(A_s), and c(j) ≥ j_s·y. ``sign`` has a dead zone (``SIGN_TOL``): an entry within
10⁻¹² of the vector's largest is 0, since it is zero but for rounding (a collision row's
entry on a joint both bodies hang from, J_a − J_b, is exactly 0 from one kinematics and
±1e-17 from another), and its sign would otherwise add or drop a whole column of P in the
candidate by rounding alone (measured on dual: a 1 % different capacity, a collision row's
right-hand side 3e-3 apart between the C core and the Python controller). Without equality
rows P = I and the first candidate is the exact optimum Σᵢ |jᵢ| aᵢ.
"""

from __future__ import annotations

import numpy as np

from . import native

RANK_TOL = 1e-9
"""Relative singular value below which a direction of A is treated as absent."""
REFRESH = 5
"""Updates (control steps) between two SVDs of the same mode's equality rows (25 ms at
200 Hz)."""
FIXED_TOL = 1e-6
"""c(j) below this share of the box's Σ|jᵢ| aᵢ: the row is fixed by the equalities."""
SIGN_TOL = 1e-12
"""Entries of a candidate's vector within this share of its largest count as zero."""


def dead_zone_sign(x: np.ndarray) -> np.ndarray:
    """sign(x) row by row, 0 where |x| ≤ ``SIGN_TOL`` × max|x| of the row."""
    cut = SIGN_TOL * np.abs(x).max(axis=-1, keepdims=True)
    return np.where(np.abs(x) > cut, np.sign(x), 0.0)


class NullSpace:
    """The null space of a mode's equality rows and the capacities of rows within it.

    P is recomputed (an SVD) when the mode changes and every ``REFRESH`` updates in between;
    it turns slowly with q, and the capacities are lower bounds sized with a fraction β < 1
    anyway. ``coordinate_capacity`` is cached with P (the same array object until P changes,
    so callers may cache what they derive from it by identity)."""

    def __init__(self, accel: np.ndarray):
        self.accel = np.ascontiguousarray(np.maximum(np.asarray(accel, dtype=float), 1e-12))
        self.projector: np.ndarray | None = None
        """P (n × n), or None when the mode has no equality rows (P = I)."""
        self.pinv: np.ndarray | None = None
        """A_s⁺ = V_r Σ_r⁻¹ U_rᵀ (n × m), the pseudo-inverse of the scaled equality rows from
        the same SVD as P (``blocks.equality_governor``); None with P."""
        self._key: object = None
        self._age = 0
        self._coords: np.ndarray | None = None
        self._native: tuple | bool | None = None

    def reset(self) -> None:
        """Recompute P on the next ``update`` (the state jumped)."""
        self._key = None

    def update(self, a_rows: np.ndarray, key: object = None,
               select: np.ndarray | None = None) -> None:
        """Set P from the equality rows A (m × n) of this step (``a_rows[select]`` when
        ``select`` is given, taken only when P is recomputed); with a ``key`` (the mode),
        only when the key changes or P is ``REFRESH`` updates old."""
        if key is not None and key == self._key and self._age < REFRESH:
            self._age += 1
            return
        self._key, self._age, self._coords = key, 1, None
        if select is not None:
            a_rows = a_rows[select]
        if not len(a_rows):
            self.projector = self.pinv = None
            return
        u, s, vt = np.linalg.svd(a_rows * self.accel, full_matrices=False)
        keep = s > RANK_TOL * max(float(s[0]), 1e-300)
        vr = vt[keep]
        self.projector = np.ascontiguousarray(np.eye(a_rows.shape[1]) - vr.T @ vr)
        self.pinv = (vr.T / s[keep]) @ u[:, keep].T
        self._p_addr = self.projector.ctypes.data

    @property
    def coupled(self) -> bool:
        return self.projector is not None

    def capacity(self, rows: np.ndarray, fixed: np.ndarray | None = None) -> np.ndarray:
        """Lower bound of c(j) for each row j of ``rows`` (k × n). A row that the
        equalities fix (j in the row space of A, c(j) = 0: a resting object's coordinate)
        gets the box's Σ|jᵢ| aᵢ instead: its motion is the equality rows' to decide, and a
        barrier designed for zero deceleration would forbid what they ask. ``fixed`` (k,
        contiguous bool), when given, is set True at those rows (without equality rows: at rows with
        no gradient). (Kernel ``rd_capacity`` where available, else ``capacity_numpy``: the
        same formulas.)"""
        k = None if self.projector is None else self._kernel()
        if k is None:
            return self.capacity_numpy(rows, fixed)
        lib, accel_addr, work_addr = k
        rows = np.ascontiguousarray(rows, dtype=float)
        out = np.empty(len(rows))
        # numpy's bool is one byte of 0 or 1: the kernel writes the flags in place
        assert fixed is None or (fixed.dtype == np.bool_ and fixed.flags.c_contiguous)
        lib.rd_capacity(len(rows), len(self.accel), rows.ctypes.data, accel_addr,
                        self._p_addr, FIXED_TOL, work_addr, out.ctypes.data,
                        None if fixed is None else fixed.ctypes.data)
        return out

    def capacity_numpy(self, rows: np.ndarray, fixed: np.ndarray | None = None
                       ) -> np.ndarray:
        """``capacity`` in numpy (the reference of the kernel)."""
        free = np.abs(rows) @ self.accel
        if self.projector is None:
            if fixed is not None:
                fixed[...] = ~(free > 0.0)
            return free
        p = self.projector
        js = rows * self.accel                        # the LP in y = x / a: |y| ≤ 1
        pj = js @ p                                   # P symmetric: rows of (P jᵀ)ᵀ
        best = np.zeros(len(rows))
        for w in (dead_zone_sign(js), dead_zone_sign(pj), pj):
            y = w @ p
            reach = np.abs(y).max(axis=1)
            ok = reach > 1e-12
            value = np.einsum("ij,ij->i", js, y)
            best = np.maximum(best, np.where(ok, value / np.where(ok, reach, 1.0), 0.0))
        moves = best > FIXED_TOL * free
        if fixed is not None:
            fixed[...] = ~moves
        return np.where(moves, best, free)

    def coordinate_capacity(self) -> np.ndarray:
        """c(e_i) for every coordinate: how hard coordinate i alone can be braked (its own
        bound aᵢ when nothing couples it); cached with P (read-only)."""
        if self._coords is None:
            if self.projector is None:
                c = self.accel.copy()
            else:
                c = self.capacity(np.eye(len(self.accel)))
            c.flags.writeable = False
            self._coords = c
        return self._coords

    def _kernel(self) -> tuple | None:
        k = self._native
        if k is None:
            lib = native.library()
            if lib is None:
                k = self._native = False
            else:
                self._work = np.zeros(8 * len(self.accel))
                k = self._native = (lib, native.address(self.accel), native.address(self._work))
        return k or None
