"""Bounding spheres of coal geometries: the cheap lower bound of the collision broad phase.

A sphere (centre c in the geometry's frame, radius r) encloses the geometry's local AABB:
``c`` is the AABB centre and ``r`` its half diagonal. For two geometries with world centres
c_a, c_b the signed distance is at least ``‖c_a − c_b‖ − r_a − r_b``, so a pair whose lower
bound exceeds the activation distance needs no exact (coal) distance query.
"""

from __future__ import annotations

import coal
import numpy as np


def bounding_sphere(geometry: coal.CollisionGeometry) -> tuple[np.ndarray, float]:
    """Centre (3,) in the geometry's own frame (m) and radius (m) enclosing it."""
    if isinstance(geometry, coal.Sphere):
        return np.zeros(3), float(geometry.radius)
    geometry.computeLocalAABB()
    box = geometry.aabb_local
    lo, hi = np.asarray(box.min_, dtype=float), np.asarray(box.max_, dtype=float)
    return 0.5 * (lo + hi), float(0.5 * np.linalg.norm(hi - lo))
