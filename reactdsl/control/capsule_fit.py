"""Conservative capsules fitted to convex hulls of link meshes (smooth distance rows).

The distance between a polytope and a box jumps in rate (ḋ) whenever the closest feature of
the polytope switches from one vertex to another, which a velocity barrier cannot anticipate.
A capsule has a smooth surface (no vertex switching), so ``CollisionRows(link_shapes=
"capsule")`` replaces every mesh by a capsule that contains its convex hull:

- axis: the principal direction (largest-variance PCA axis) of the hull vertices;
- axis offset: the better (smaller maximal radial distance) of the vertices' centroid and the
  centre of their bounding box in the plane normal to the axis;
- radius r: the largest distance of any vertex from the axis line;
- segment: the vertex extent along the axis, shortened at each end as far as the
  hemispherical caps still contain every vertex (a vertex at axial coordinate s and radial
  distance ρ needs the segment end beyond ``s − √(r² − ρ²)``).

Every hull vertex is then within r of the segment, so (the capsule being convex) the capsule
contains the hull, hence the mesh: distances are conservative.
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin


def fit_capsule(points: np.ndarray) -> tuple[pin.SE3, float, float]:
    """``(placement, radius, length)`` of a capsule containing the points (N, 3) (m).

    ``placement`` maps the capsule frame (segment along its local z, centred at the origin,
    as ``coal.Capsule``) to the points' frame; ``length`` is the segment length (coal's lz).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    mean = p.mean(axis=0)
    _w, vec = np.linalg.eigh(np.cov((p - mean).T) if len(p) > 1 else np.eye(3))
    axis = vec[:, 2]
    ex, ey = vec[:, 0], vec[:, 1]
    s = (p - mean) @ axis
    uv = np.stack(((p - mean) @ ex, (p - mean) @ ey), axis=1)
    best = None
    for c2 in (np.zeros(2), 0.5 * (uv.min(axis=0) + uv.max(axis=0))):
        rho = np.linalg.norm(uv - c2, axis=1)
        if best is None or rho.max() < best[1].max():
            best = (c2, rho)
    c2, rho = best
    r = float(rho.max())
    cap = np.sqrt(np.maximum(r * r - rho * rho, 0.0))
    hi = float(np.max(s - cap))
    lo = float(np.min(s + cap))
    if lo > hi:                        # caps overlap: a sphere-like capsule (zero segment)
        mid = 0.5 * (lo + hi)
        lo = hi = mid
        r = float(np.sqrt(np.max((s - mid) ** 2 + rho ** 2)))
    r *= 1.0 + 1e-9
    center = mean + c2[0] * ex + c2[1] * ey + 0.5 * (lo + hi) * axis
    z = axis
    x = ex
    y = np.cross(z, x)
    rot = np.column_stack((x, y, z))
    return pin.SE3(rot, center), r, hi - lo


def hull_points(geometry: coal.CollisionGeometry) -> np.ndarray:
    """Vertices (N, 3) of a coal convex or BVH mesh in its own frame (m)."""
    if isinstance(geometry, coal.BVHModelBase):
        bvh = geometry.clone()
        bvh.buildConvexHull(True, "Qt")
        geometry = bvh.convex
    return np.asarray(geometry.points(), dtype=float)


def capsule_of(geometry: coal.CollisionGeometry) -> tuple[coal.Capsule, pin.SE3]:
    """A ``coal.Capsule`` containing the mesh and its placement in the geometry's frame."""
    m, r, length = fit_capsule(hull_points(geometry))
    return coal.Capsule(r, length), m


def capsule_distance_bound(points: np.ndarray, placement: pin.SE3, radius: float,
                           length: float) -> float:
    """Largest (distance to the segment − radius) over the points: ≤ 0 when all are inside."""
    local = (np.asarray(points) - placement.translation) @ placement.rotation
    z = np.clip(local[:, 2], -0.5 * length, 0.5 * length)
    off = local - np.column_stack((np.zeros((len(z), 2)), z))
    return float(np.max(np.linalg.norm(off, axis=1)) - radius)
