"""Zero-copy numpy views of records that pinocchio and coal keep in C++ (collision hot path).

pinocchio's ``Data.oMi`` is a std::vector of SE3 (rotation, column-major 3×3, then the
translation: 12 doubles each) and ``GeometryData.distanceResults`` a std::vector of coal
``DistanceResult`` (``min_distance``, ``normal``, ``nearest_points[2]`` one after the other).
Their Python accessors cost ~0.2–0.6 µs per element and call (``oMi[j].homogeneous``,
``res.getNearestPoint1()``, …), which made reading them the larger part of a collision-row
call; one strided numpy view over the records reads all of them with one numpy operation.

These layouts are not part of either library's API, so ``JointPlacements.of`` and
``DistanceResults.of`` take every address from the official accessors (``rotation``,
``translation`` and ``normal`` are numpy views into the records themselves), check that the
records are equally spaced as assumed, and compare the view with the accessors on real
values; anything unexpected gives None, and the caller keeps using the accessors. A view is
valid while its owner lives and is not resized: both vectors are sized once, when the owner is
built, and each view object keeps a reference to its owner.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

_SE3_DOUBLES = 12
"""An SE3 record: rotation (9, column-major) then translation (3)."""
RESULT_COLUMNS = 10
"""Columns of ``DistanceResults.array``: min_distance, normal (3), nearest point on the
first geometry (3), on the second (3)."""
D, NORMAL, POINT1, POINT2 = 0, slice(1, 4), slice(4, 7), slice(7, 10)


def _same(a: object, b: object) -> bool:
    """Bitwise-equal numbers (NaN equal to NaN)."""
    return np.array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float), equal_nan=True)


def _doubles(address: int, count: int) -> np.ndarray:
    """``count`` doubles of foreign memory at ``address`` (no copy, no ownership)."""
    return np.ctypeslib.as_array((ctypes.c_double * count).from_address(address))


@dataclass(frozen=True)
class JointPlacements:
    """``array[j] = [vec(R_j) column-major (9), p_j (3)]``: ``owner.oMi[j]``, live."""

    owner: pin.Data
    array: np.ndarray

    @classmethod
    def of(cls, model: pin.Model, data: pin.Data) -> JointPlacements | None:
        """The view of ``data.oMi``, or None when its memory is not laid out as assumed."""
        nj = model.njoints
        oMi = data.oMi
        rot = [oMi[j].rotation for j in range(nj)]
        if any(r.flags.owndata or not r.flags.f_contiguous for r in rot):
            return None
        base = rot[0].ctypes.data
        step = 8 * _SE3_DOUBLES
        for j in range(nj):
            if (rot[j].ctypes.data != base + step * j
                    or oMi[j].translation.ctypes.data != base + step * j + 72):
                return None
        array = _doubles(base, _SE3_DOUBLES * nj).reshape(nj, _SE3_DOUBLES)
        array.flags.writeable = False
        view = cls(data, array)
        # values: a configuration that moves every joint
        q = pin.neutral(model) + 0.1 * np.arange(1, model.nq + 1) / model.nq
        pin.forwardKinematics(model, data, q)
        for j in range(nj):
            if not (_same(array[j, :9].reshape(3, 3, order="F"), oMi[j].rotation)
                    and _same(array[j, 9:], oMi[j].translation)):
                return None
        return view


@dataclass(frozen=True)
class DistanceResults:
    """``array[i] = [d, n (3), p1 (3), p2 (3)]`` of ``owner.distanceResults[i]``, live."""

    owner: pin.GeometryData
    array: np.ndarray

    @classmethod
    def of(cls, model: pin.Model, data: pin.Data, geometry: pin.GeometryModel,
           geometry_data: pin.GeometryData) -> DistanceResults | None:
        """The view of ``geometry_data.distanceResults``, or None when its memory is not laid
        out as assumed. The values are compared on a scratch ``GeometryData`` of the same
        model (every pair once, at the neutral configuration): coal's GJK starts from the
        previous query of a pair, so querying ``geometry_data`` itself here would change
        its later results in the last bits."""
        view = cls._view(geometry_data)
        scratch = pin.GeometryData(geometry)
        check = cls._view(scratch)
        if view is None or check is None or check.strides != view.strides:
            return None
        pin.updateGeometryPlacements(model, data, geometry, scratch, pin.neutral(model))
        for i in range(len(check)):
            res = pin.computeDistance(geometry, scratch, i)
            row = check[i]
            if not (_same(row[D], res.min_distance) and _same(row[NORMAL], res.normal)
                    and _same(row[POINT1], res.getNearestPoint1())
                    and _same(row[POINT2], res.getNearestPoint2())):
                return None
        return cls(geometry_data, view)

    def moved_to(self, geometry_data: pin.GeometryData) -> DistanceResults | None:
        """The same view over another ``GeometryData`` of the same ``GeometryModel`` (the
        records' layout is the one checked by ``of``; the addresses are checked again), or
        None if it does not fit."""
        view = self._view(geometry_data)
        if view is None or view.shape != self.array.shape or view.strides != self.array.strides:
            return None
        return DistanceResults(geometry_data, view)

    @staticmethod
    def _view(geometry_data: pin.GeometryData) -> np.ndarray | None:
        """The (pairs, 10) view over ``distanceResults`` if the normals (views into the
        records) are equally spaced, else None."""
        results = geometry_data.distanceResults
        m = len(results)
        if m == 0:
            return None
        normals = [results[i].normal for i in range(m)]
        if any(nv.flags.owndata for nv in normals):
            return None
        first = normals[0].ctypes.data
        step = normals[1].ctypes.data - first if m > 1 else 8 * RESULT_COLUMNS
        if step % 8 or step < 8 * RESULT_COLUMNS:
            return None
        if any(nv.ctypes.data != first + step * i for i, nv in enumerate(normals)):
            return None
        # min_distance is the double before the normal, the nearest points follow it
        buf = _doubles(first - 8, (m - 1) * (step // 8) + RESULT_COLUMNS)
        return np.lib.stride_tricks.as_strided(buf, shape=(m, RESULT_COLUMNS),
                                               strides=(step, 8), writeable=False)
