"""Box bounds on q̈ from the joint limits (one coordinate each, so no QP rows).

For coordinate i with position limits [l, u], velocity bound v and acceleration bound a,
and the critically damped gains Kp = 1/τ², Kd = 2/τ:

- position: the braking barrier of ``barrier.braking_barrier`` on the distance to the limit,
  e = u − q (upper) and e = q − l (lower), with design deceleration β_q a
  (β_q = ``LIMIT_BRAKING_FRACTION``) and time constant τ: ``q̈ ≤ −r(u − q, −q̇)`` and
  ``q̈ ≥ r(q − l, q̇)``. Within ~β_q a τ²/2 of the limit, and beyond it, this is the critically
  damped ``q̈ ≤ −Kp (q − u) − Kd q̇`` (Kp = 1/τ², Kd = 2/τ); farther away it bounds the speed
  towards the limit by √(2 β_q a e) instead of asking a deceleration ∝ q̇ that the
  acceleration bound cannot give (a joint at 1.5 rad/s overshot its limit by 0.1 rad);
- velocity (first order, paper eq. 2): ``q̈ ≤ (v − q̇)/τ`` and ``q̈ ≥ (−v − q̇)/τ``;
- acceleration: ``−a ≤ q̈ ≤ a``.

Where the bounds cross (far outside a limit while moving fast) the acceleration bound wins
and the box collapses to the braking value nearest the crossing, so the QP stays feasible
in these rows.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..world.coordinates import Coordinate
from . import native

LIMIT_BRAKING_FRACTION = 0.7
"""β_q: share of a joint's acceleration bound its position-limit barrier is designed for."""


@dataclass(frozen=True)
class AccelerationBounds:
    lower: np.ndarray
    upper: np.ndarray
    accel: np.ndarray
    velocity: np.ndarray
    bounded: np.ndarray
    _cache: dict[tuple[str, float], tuple | None] = field(
        default_factory=dict, init=False, repr=False, compare=False)
    """Per τ: ``("numpy", τ)`` the constants of ``box_numpy``, ``("kernel", τ)`` the
    ``rd_box`` call with its buffers (None: no kernels), ``("table", τ)`` its constants."""

    @classmethod
    def from_coordinates(cls, coords: list[Coordinate]) -> AccelerationBounds:
        return cls(
            lower=np.array([c.lower if c.bounded else -np.inf for c in coords]),
            upper=np.array([c.upper if c.bounded else np.inf for c in coords]),
            accel=np.array([c.acceleration for c in coords]),
            velocity=np.array([c.velocity for c in coords]),
            bounded=np.array([c.bounded for c in coords]),
        )

    def _constants(self, tau: float) -> tuple:
        """The τ-dependent constants of ``box`` for 2n stacked entries (upper side first,
        then lower), from the same expressions as ``braking_barrier`` (the same numbers)."""
        c = self._cache.get(("numpy", tau))
        if c is None:
            n = len(self.accel)
            a = LIMIT_BRAKING_FRACTION * self.accel
            a2 = np.concatenate((a, a))
            delta = 0.5 * a2 * tau**2
            sign = np.concatenate((-np.ones(n), np.ones(n)))
            # with a > 0 no operation of ``_barrier`` makes a NaN from numbers (unbounded
            # sides are ±inf throughout): the floating-point guard only for a zero bound
            safe = bool(np.all(a > 0))
            c = (sign, np.concatenate((self.upper, -self.lower)),
                 np.concatenate((self.bounded, self.bounded)), 2.0 * a2, delta,
                 np.sqrt(2.0 * a2 * delta), a2, np.concatenate((self.velocity, self.velocity)),
                 -np.concatenate((self.accel, self.accel)), safe)
            self._cache[("numpy", tau)] = c
        return c

    def box(self, q: np.ndarray, qd: np.ndarray, tau: float,
            capacity: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(lb, ub) on q̈ for the state (q, q̇) (the C kernel ``rd_box`` where available, else
        ``box_numpy``: the same numbers); with ``capacity``, the box of ``box_coupled``."""
        kernel = self._kernel(tau)
        if kernel is None:
            if capacity is not None:
                return self.box_coupled(q, qd, tau, capacity)
            return self.box_numpy(q, qd, tau)
        if capacity is not None:
            kernel = self._coupled_kernel(tau, capacity, kernel)
        fn, args, qbuf, qdbuf, lb, ub = kernel
        qbuf[:] = q
        qdbuf[:] = qd
        fn(*args)
        return lb.copy(), ub.copy()

    def _coupled_kernel(self, tau: float, capacity: np.ndarray, plain: tuple) -> tuple:
        """``rd_box`` on a copy of the table whose barrier columns (2a, δ, √(2aδ), a) hold
        the design of ``box_coupled``; rebuilt when ``capacity`` is another array object
        (``NullSpace.coordinate_capacity`` keeps one per projector)."""
        key = ("coupled", tau)
        entry = self._cache.get(key)
        if entry is None:
            fn, args, qbuf, qdbuf, lb, ub = plain
            table = self._cache[("table", tau)][0].copy()
            args = (args[0], args[1], args[2], native.address(table), *args[4:])
            entry = self._cache[key] = [None, table, (fn, args, qbuf, qdbuf, lb, ub)]
        if entry[0] is not capacity:
            a = np.maximum(LIMIT_BRAKING_FRACTION * np.minimum(capacity, self.accel), 1e-3)
            delta = 0.5 * a * tau**2
            table = entry[1]
            table[:, 3], table[:, 4], table[:, 5], table[:, 6] = \
                2.0 * a, delta, np.sqrt(2.0 * a * delta), a
            entry[0] = capacity
        return entry[2]

    def _kernel(self, tau: float) -> tuple | None:
        """``rd_box`` with its argument buffers for τ (None: no kernels)."""
        key = ("kernel", tau)
        if key not in self._cache:
            lib = native.library()
            kernel = None
            if lib is not None:
                n = len(self.accel)
                _sign, offset, bounded, two_a, delta, root0, a2, _v, _a, _safe = \
                    self._constants(tau)
                table = np.ascontiguousarray(np.stack(
                    (self.upper, offset[n:], bounded[:n].astype(float), two_a[:n], delta[:n],
                     root0[:n], a2[:n], self.velocity, self.accel), axis=1))
                qbuf, qdbuf, lb, ub = (np.zeros(n) for _ in range(4))
                args = (n, *(native.address(x) for x in (qbuf, qdbuf, table)), float(tau),
                        native.address(lb), native.address(ub))
                kernel = (lib.rd_box, args, qbuf, qdbuf, lb, ub)
                self._cache[("table", tau)] = (table,)  # kept alive: the kernel reads it
            self._cache[key] = kernel
        return self._cache[key]

    def box_numpy(self, q: np.ndarray, qd: np.ndarray, tau: float
                  ) -> tuple[np.ndarray, np.ndarray]:
        """(lb, ub) on q̈ for the state (q, q̇), in numpy.

        Computed as 2n lower bounds L = [−ub; lb] (the upper side negated, which is exact):
        with e = [u − q; q − l], ė = [−q̇; q̇] and r = ``braking_barrier(e, ė, β_q a, τ)``,
        L = max(−a, −(v + ė)/τ, r) where the joint is bounded (else the position term is
        −inf); the velocity term is −(v − q̇)/τ above and (−v − q̇)/τ below."""
        _sign, _offset, _bounded, two_a, delta, root0, a2, _v, _a, safe = self._constants(tau)
        return self._box(q, qd, tau, two_a, delta, root0, a2, safe)

    def box_coupled(self, q: np.ndarray, qd: np.ndarray, tau: float, capacity: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
        """``box_numpy`` with the position barriers designed for β_q × ``capacity`` instead
        of β_q a: the deceleration a coordinate can get while the mode's equality rows
        hold (``capacity.NullSpace.coordinate_capacity``, ≤ a; floor 1e-3). The velocity
        and acceleration terms are unchanged."""
        a = np.maximum(LIMIT_BRAKING_FRACTION * np.minimum(capacity, self.accel), 1e-3)
        a2 = np.concatenate((a, a))
        delta = 0.5 * a2 * tau**2
        return self._box(q, qd, tau, 2.0 * a2, delta, np.sqrt(2.0 * a2 * delta), a2, True)

    def _box(self, q, qd, tau, two_a, delta, root0, a2, safe) -> tuple[np.ndarray, np.ndarray]:
        """The box of ``box_numpy`` for position barriers with the given constants."""
        sign, offset, bounded, _two_a, _delta, _root0, _a2, vel2, neg_acc2, _safe = \
            self._constants(tau)
        n = len(q)
        e = sign * np.concatenate((q, q)) + offset
        ed = sign * np.concatenate((qd, qd))
        if safe:
            r = self._barrier(e, ed, two_a, delta, root0, a2, tau)
        else:
            with np.errstate(invalid="ignore"):
                r = self._barrier(e, ed, two_a, delta, root0, a2, tau)
        low = np.maximum(np.maximum(neg_acc2, (ed + vel2) / -tau), np.where(bounded, r, -np.inf))
        ub, lb = -low[:n], low[n:]
        crossed = lb > ub
        if crossed.any():
            # far outside a limit while moving fast: brake at the value nearest the
            # crossing, within the acceleration bound
            mid = np.clip(0.5 * (lb + ub), -self.accel, self.accel)
            lb = np.where(crossed, mid, lb)
            ub = np.where(crossed, mid, ub)
        # every bound is within ±a already (the acceleration term of L): no final clip
        return lb, ub

    @staticmethod
    def _barrier(e: np.ndarray, ed: np.ndarray, two_a: np.ndarray, delta: np.ndarray,
                 root0: np.ndarray, a: np.ndarray, tau: float) -> np.ndarray:
        """``barrier.braking_barrier(e, ė, a, τ)`` with its constant parts precomputed:
        ``two_a`` = 2a, ``delta`` = aτ²/2, ``root0`` = √(2aδ)."""
        root = np.sqrt(two_a * (np.maximum(e, 0.0) + delta))
        pos = e >= 0.0
        phi = np.where(pos, root - root0, e / tau)
        dphi = np.where(pos, a / root, 1.0 / tau)
        return (ed + phi) / -tau - dphi * ed
