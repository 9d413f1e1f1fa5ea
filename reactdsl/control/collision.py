"""Collision-avoidance rows of the acceleration-level QP (DESIGN §3, issue 4 item 2).

For every geometry pair that a mode checks (``CollisionPlan.pairs``: bodies not in contact
in that mode) and whose signed distance d (m) is below ``activation_distance``, with coal's
witness points p_a on a, p_b on b (world frame, m) and the unit normal n from b to a:

    ḋ  = nᵀ (v_a − v_b) = J_d q̇ + ∂d/∂t,      J_d = nᵀ (J_a − J_b)        (1 × nq)
    d̈  ≈ J_d q̈ + drift,                         drift = nᵀ (a_a − a_b)|_{q̈=0}

J_a is the Jacobian of the point of body a now at p_a (rigidly attached to a's joint),
``LOCAL_WORLD_ALIGNED``: ``v_a = J_a q̇``; a_a its classical acceleration. The controller adds
the hard rows ``J_d q̈ + drift ≥ r`` with r from the braking barrier (``barrier.py``).

With ``braking`` the broad phase is speed-aware: a pair's activation distance grows to
``D + s²/(2 braking) + s Δ``, s = ‖v_ca − v_cb‖ + ‖ω_a‖ r_a + ‖ω_b‖ r_b (bounding-sphere centre
velocities and radii; a bound on −ḋ), so a fast pair gets its row while it can still stop.

How it is computed, per call (``rows``):

1. ``computeJointJacobiansTimeVariation(q, q̇)``: joint placements, the WORLD joint Jacobian
   columns ``J = [Jv; Jω]`` (6 × nv, at the world origin) and their time derivative ``J̇``.
   For each joint j with support mask s_j the spatial velocity and the velocity-product
   acceleration at the world origin are ``V_j = J (s_j ∘ q̇)`` and ``A_j = J̇ (s_j ∘ q̇)``
   (one matrix product for all joints). A point x on j then has
   ``v = V_j,lin + V_j,ang × x`` and ``a = A_j,lin + A_j,ang × x + V_j,ang × v``, and
   ``nᵀ J_x = s_j ∘ (nᵀ Jv + (x × n)ᵀ Jω)``.
2. Broad phase: each geometry has a bounding sphere (``bounding_spheres``); pairs whose
   sphere lower bound ``‖c_a − c_b‖ − r_a − r_b`` is not below the activation distance are
   skipped with one vectorised numpy test (no coal call).
3. Exact distance (pinocchio ``computeDistance``, coal GJK/EPA) on the remaining pairs only,
   then the activation filter on the exact d.

Approximations and conventions:

- The rotation of the normal (ṅ) and the sliding of the witness points over the surfaces are
  neglected in the drift (the points are treated as fixed on their bodies). This is exact for
  a point-like feature against a fixed flat face; the error is of order
  curvature × relative speed² (e.g. ``r (|ω|² − (ω·n)²)`` for a sphere of radius r spinning at
  ω against a static face). ḋ and J_d are exact to first order away from feature switches.
- Meshes (coal BVH models) are replaced by conservative fitted capsules
  (``link_shapes="capsule"``, default; ``capsule_fit``): a smooth surface, so the closest
  feature never jumps between hull vertices (with hulls, ḋ jumped e.g. from −0.067 to
  −0.354 m/s within 20 ms when a UR5 upper arm turned against a box, which the velocity
  barrier cannot anticipate). The capsule contains the hull, so it is fatter than the mesh
  (e.g. the UR5 upper arm, a 0.12 × 0.13 × 0.55 m box: radius 0.086 m, segment 0.43 m).
  With ``link_shapes="hull"`` meshes are replaced by their convex hulls
  (``convex_meshes=True``): conservative (the hull contains the mesh), ~100× cheaper than the
  BVH, and GJK/EPA gives a true signed distance with a normal when they penetrate. With
  ``convex_meshes=False`` the BVH is queried as is; coal then reports 0 or a small negative
  value when triangles overlap, and the normal may be missing (we fall back to the witness
  points, then the bounding-sphere centres, for n).
- Penetration (d < 0) is returned as is, with coal's EPA normal (still from b to a), so the
  damped row pushes the bodies apart (d̈ ≥ −Kp (d − m) − Kd ḋ > 0 for d < m, ḋ ≈ 0).
- Obstacles on moving frames: their placement is set from the frame's pose at t before the
  query; the obstacle point's velocity and acceleration come from the analytic t-derivatives
  of the frame pose (``moving_obstacle``), and enter ḋ (as ∂d/∂t) and the drift.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from ..graph.collision_pairs import CollisionPlan
from ..graph.modes import Mode, ModeGraph
from ..world.assemble import World
from .barrier import SPEED_HORIZON
from .bounding_spheres import bounding_sphere
from .capsule_fit import capsule_of
from .moving_obstacle import FrameMotion, point_motion

_EMPTY = np.zeros(0)
_I4 = np.eye(4)


@dataclass
class _ModePairs:
    """Precomputed index arrays of one mode (P geometry pairs over G geometries)."""

    pair_ids: np.ndarray     # (P,) indices into the private GeometryModel.collisionPairs
    ia: np.ndarray           # (P,) slot of geometry a in ``geoms``
    ib: np.ndarray           # (P,) slot of geometry b in ``geoms``
    radius_sum: np.ndarray   # (P,) r_a + r_b (m)
    radius: np.ndarray       # (G,) bounding-sphere radius of each geometry (m)
    geoms: np.ndarray        # (G,) geometry indices the mode touches
    joint_slot: np.ndarray   # (G,) 1 + slot in ``joints`` of the geometry's joint (0: world)
    joints: list[int]        # joints carrying the mode's geometry (no universe)
    local_center: np.ndarray  # (G, 4, 1) homogeneous sphere centre in the joint frame
    moving: list[tuple[int, int]]  # (slot in geoms, geometry index) of moving obstacles
    pair_list: list[int]     # pair_ids as Python ints


class CollisionRows:
    """Collision rows ``(d, J_d, ḋ, drift)`` of the pairs a mode checks.

    ``world``: the assembled task; ``collisions``: its ``CollisionPlan``; ``graph``: the
    ``ModeGraph`` (modes by index); ``margin`` (m) is kept for the controller;
    ``activation_distance`` (m): pairs at or beyond it give no row; ``link_shapes``:
    ``"capsule"`` (default) replaces every mesh by a fitted capsule containing it
    (``capsule_fit``), ``"hull"`` by its convex hull (``convex_meshes=True``) or keeps the
    BVH (``convex_meshes=False``; ``convex_meshes`` only matters with ``"hull"``).
    """

    def __init__(self, world: World, collisions: CollisionPlan, graph: ModeGraph,
                 margin: float, activation_distance: float, *, convex_meshes: bool = True,
                 link_shapes: str = "capsule"):
        if world.model.nq != world.model.nv:
            raise ValueError("collision rows need nq == nv (one coordinate per dof)")
        if activation_distance <= margin:
            raise ValueError("activation_distance must exceed margin")
        self.world = world
        self.margin = float(margin)
        self.activation_distance = float(activation_distance)
        self.model = world.model
        self.data = world.model.createData()
        self.geometry = world.geometry.copy()
        self.names = [g.name for g in self.geometry.geometryObjects]
        if link_shapes not in ("hull", "capsule"):
            raise ValueError(f"link_shapes must be 'hull' or 'capsule', not {link_shapes!r}")
        self.link_shapes = link_shapes
        if link_shapes == "capsule":
            for go in self.geometry.geometryObjects:
                if isinstance(go.geometry, coal.BVHModelBase | coal.ConvexBase):
                    shape, local = capsule_of(go.geometry)
                    go.geometry = shape
                    go.placement = go.placement * local
        elif convex_meshes:
            for go in self.geometry.geometryObjects:
                if isinstance(go.geometry, coal.BVHModelBase):
                    bvh = go.geometry.clone()
                    bvh.buildConvexHull(True, "Qt")
                    go.geometry = bvh.convex
        self._spheres = [bounding_sphere(go.geometry) for go in self.geometry.geometryObjects]
        self._joint = np.array([go.parentJoint for go in self.geometry.geometryObjects])
        self._motions: dict[str, FrameMotion] = {}
        self._moving_local: dict[int, tuple[str, pin.SE3]] = {}
        for name, frame in world.moving_obstacles.items():
            g = self.names.index(name)
            if frame not in self._motions:
                self._motions[frame] = FrameMotion.build(world.frames, frame)
            p0, r0, *_ = self._motions[frame].at(0.0)
            local = pin.SE3(r0, p0).inverse() * self.geometry.geometryObjects[g].placement
            self._moving_local[g] = (frame, local)
        nv, nj = self.model.nv, self.model.njoints
        self._mask = np.zeros((nj, nv))
        for j in range(1, nj):
            for k in self.model.supports[j]:
                if k > 0:
                    jm = self.model.joints[k]
                    self._mask[j, jm.idx_v:jm.idx_v + jm.nv] = 1.0
        self._by_body: dict[str, list[int]] = {}
        for g, name in enumerate(self.names):
            self._by_body.setdefault(world.geometry_owner[name], []).append(g)
        self._pair_id: dict[tuple[int, int], int] = {}
        self.modes = [self._mode(collisions.pairs(world, m)) for m in graph.modes]
        self.geometry_data = pin.GeometryData(self.geometry)
        self._pair_a = np.array([p.first for p in self.geometry.collisionPairs], dtype=int)
        self._pair_b = np.array([p.second for p in self.geometry.collisionPairs], dtype=int)
        self._pair_info = [(int(self._joint[a]), int(self._joint[b]))
                           for a, b in zip(self._pair_a, self._pair_b, strict=True)]
        self._pair_geoms = [(int(a), int(b)) for a, b in zip(self._pair_a, self._pair_b,
                                                             strict=True)]
        self._curvature = np.array([curvature_radius(go.geometry, r)
                                    for go, (_c, r) in zip(self.geometry.geometryObjects,
                                                           self._spheres, strict=True)])
        self.last_candidates = 0
        """Pairs that passed the bounding-sphere broad phase in the last ``rows`` call."""
        self.last_speed: np.ndarray = _EMPTY
        """Sphere-speed bound (m/s) of each of the mode's pairs in the last ``rows`` call."""
        self.last_pairs: np.ndarray = np.zeros(0, dtype=int)
        """Pair ids (into ``geometry.collisionPairs``) of the rows of the last ``rows`` call."""

    # ---------------------------------------------------------------- precomputation
    def _mode(self, body_pairs: list[tuple[str, str]]) -> _ModePairs:
        pairs = []
        for a, b in body_pairs:
            for ga in self._by_body.get(a, []):
                for gb in self._by_body.get(b, []):
                    key = (min(ga, gb), max(ga, gb))
                    if key not in self._pair_id:
                        self._pair_id[key] = len(self.geometry.collisionPairs)
                        self.geometry.addCollisionPair(pin.CollisionPair(*key))
                    pairs.append(key)
        geoms = np.array(sorted({g for p in pairs for g in p}), dtype=int)
        slot = {g: i for i, g in enumerate(geoms)}
        joints = sorted({int(self._joint[g]) for g in geoms} - {0})
        jslot = {j: i for i, j in enumerate(joints)}
        centers = np.zeros((len(geoms), 3))
        for i, g in enumerate(geoms):
            c, _r = self._spheres[g]
            centers[i] = self.geometry.geometryObjects[int(g)].placement.act(c)
        radius = np.array([self._spheres[g][1] for g in geoms])
        ia = np.array([slot[a] for a, _ in pairs], dtype=int)
        ib = np.array([slot[b] for _, b in pairs], dtype=int)
        return _ModePairs(
            pair_ids=np.array([self._pair_id[p] for p in pairs], dtype=int), ia=ia, ib=ib,
            radius_sum=radius[ia] + radius[ib] if pairs else _EMPTY, radius=radius, geoms=geoms,
            joint_slot=np.array([jslot.get(int(self._joint[g]), -1) + 1 for g in geoms],
                                dtype=int),
            joints=joints,
            local_center=np.concatenate((centers, np.ones((len(geoms), 1))), 1)[:, :, None],
            moving=[(i, int(g)) for i, g in enumerate(geoms) if int(g) in self._moving_local],
            pair_list=[self._pair_id[p] for p in pairs])

    def _mode_of(self, mode: int | Mode) -> _ModePairs:
        return self.modes[mode.index if isinstance(mode, Mode) else int(mode)]

    def mode_pairs(self, mode: int | Mode) -> list[tuple[str, str]]:
        """Geometry-name pairs checked in a mode."""
        mp = self._mode_of(mode)
        return [(self.names[self._pair_a[k]], self.names[self._pair_b[k]]) for k in mp.pair_ids]

    def row_names(self) -> list[tuple[str, str]]:
        """Geometry-name pairs (a, b) of the rows of the last ``rows`` call."""
        return [(self.names[self._pair_a[k]], self.names[self._pair_b[k]])
                for k in self.last_pairs]

    # ---------------------------------------------------------------- per call
    def rows(self, q: np.ndarray, qd: np.ndarray, t: float, mode: int | Mode, *,
             braking: float | None = None
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(d (K,), J_d (K, nq), ḋ (K,), drift (K,))`` of the active pairs, in m, m/s, m/s².

        ``ḋ`` includes ∂d/∂t of moving obstacles (so ḋ ≠ J_d q̇ there); rows are ordered as
        ``row_names()``. With ``braking`` (m/s², > 0) a pair is also active while its
        bounding spheres could reach the activation distance before stopping at that
        deceleration: its activation distance becomes ``D + s²/(2 braking) + s Δ`` with s the
        sphere-speed bound (``last_speed``, see the module docstring) and Δ = 0.02 s.
        """
        mp = self._mode_of(mode)
        nv = self.model.nv
        self.last_candidates = 0
        if len(mp.pair_ids) == 0:
            self.last_pairs = mp.pair_ids
            return _EMPTY, np.zeros((0, nv)), _EMPTY, _EMPTY
        model, data, gm, gd = self.model, self.data, self.geometry, self.geometry_data
        pin.computeJointJacobiansTimeVariation(model, data, q, qd)
        pin.updateGeometryPlacements(model, data, gm, gd)
        # broad phase: bounding-sphere centres in the world, one vectorised bound
        if mp.joints:
            oMi = data.oMi
            h = np.array([_I4] + [oMi[j].homogeneous for j in mp.joints])
            centers = np.matmul(h[mp.joint_slot], mp.local_center)[:, :3, 0]
        else:
            centers = mp.local_center[:, :3, 0].copy()
        states = {}
        if mp.moving:
            for i, g in mp.moving:
                frame, local = self._moving_local[g]
                if frame not in states:
                    states[frame] = self._motions[frame].at(t)
                p, r = states[frame][0], states[frame][1]
                m = pin.SE3(r, p) * local
                gd.oMg[g] = m
                centers[i] = m.act(self._spheres[g][0])
        diff = centers[mp.ia] - centers[mp.ib]
        lower = np.sqrt(np.einsum("ij,ij->i", diff, diff)) - mp.radius_sum
        jac = data.J
        va = self._mask @ (np.concatenate((jac, data.dJ)) * qd).T   # (nj, 12)
        if braking is None:
            act = np.full(len(lower), self.activation_distance)
            self.last_speed = np.zeros(len(lower))
        else:
            speed = self._sphere_speed(mp, va, centers, states)
            act = self.activation_distance + speed * (speed / (2.0 * braking) + SPEED_HORIZON)
        near = np.flatnonzero(lower < act).tolist()
        self.last_candidates = len(near)
        # exact distances (coal via pinocchio; computeDistance clears the kept result)
        ids, dist, pts_a, pts_b, nrm, jas, jbs = [], [], [], [], [], [], []
        act = act.tolist()
        info = self._pair_info
        pair_ids = mp.pair_list
        for k in near:
            pid = pair_ids[k]
            res = pin.computeDistance(gm, gd, pid)
            d = res.min_distance
            if d < act[k]:
                ids.append(pid)
                dist.append(d)
                pts_a.append(res.getNearestPoint1())
                pts_b.append(res.getNearestPoint2())
                nrm.append(res.normal)
                ja, jb = info[pid]
                jas.append(ja)
                jbs.append(jb)
        kk = len(ids)
        self.last_pairs = np.array(ids, dtype=int)
        if not kk:
            return _EMPTY, np.zeros((0, nv)), _EMPTY, _EMPTY
        d = np.array(dist)
        x = np.array(pts_a + pts_b)            # (2K, 3) witness points: p_a then p_b
        n2 = np.array(nrm + nrm)               # coal: from a to b (sign flipped below)
        nn = np.einsum("ij,ij->i", n2, n2)
        if not (np.abs(nn - 1.0) < 1e-6).all():
            n2 = self._fix_normals(d, n2, x, kk, nn)
        n2 *= -1.0                             # from b to a
        jab = np.array(jas + jbs)
        # spatial velocity V_j and velocity-product acceleration A_j of every joint (world
        # origin), then per witness point: F = [n; x × n] so that nᵀ J_x = s_j ∘ (Fᵀ J)
        vj = va[jab]
        w = vj[:, 3:6]
        xn = _cross(x, n2)
        f = np.concatenate((n2, xn), axis=1)
        side = (f @ jac) * self._mask[jab]
        rows = side[:kk] - side[kk:]
        # n·a_x = Fᵀ A_j + n·(ω × v_x),  v_x = V_lin + ω × x
        vx = vj[:, :3] + _cross(w, x)
        acc = np.einsum("ij,ij->i", f, vj[:, 6:]) + np.einsum("ij,ij->i", n2, _cross(w, vx))
        drift = acc[:kk] - acc[kk:]
        # witness points slide over curved surfaces: a rigid point on a surface of
        # curvature radius ρ overestimates d̈ by ρ |ω × n|² (exact for spheres)
        geo = np.array([self._pair_geoms[pid] for pid in ids]).T.reshape(-1)
        drift -= (self._curvature[geo] * np.einsum("ij,ij->i", c := _cross(w, n2), c)
                  ).reshape(2, kk).sum(axis=0)
        dd = rows @ qd
        if states:
            self._moving_terms(states, x, n2, kk, dd, drift)
        return d, rows, dd, drift

    def _sphere_speed(self, mp: _ModePairs, va: np.ndarray, centers: np.ndarray, states
                      ) -> np.ndarray:
        """Per pair, a bound on the speed of any point of a's sphere relative to any point of
        b's: ``‖v_ca − v_cb‖ + ‖ω_a‖ r_a + ‖ω_b‖ r_b`` (m/s), hence on −ḋ."""
        g = len(mp.geoms)
        v = np.zeros((g, 3))
        wn = np.zeros(g)
        if mp.joints:
            vs = va[[0] + mp.joints]               # row 0: universe (zero velocity)
            vs[0] = 0.0
            vg = vs[mp.joint_slot]
            w = vg[:, 3:6]
            v = vg[:, :3] + _cross(w, centers)
            wn = np.sqrt(np.einsum("ij,ij->i", w, w))
        for i, gi in mp.moving:
            st = states[self._moving_local[gi][0]]
            v[i] = point_motion(st, centers[i])[0]
            wn[i] = float(np.sqrt(st[3] @ st[3]))
        dv = v[mp.ia] - v[mp.ib]
        self.last_speed = (np.sqrt(np.einsum("ij,ij->i", dv, dv)) + wn[mp.ia] * mp.radius[mp.ia]
                           + wn[mp.ib] * mp.radius[mp.ib])
        return self.last_speed

    def _moving_terms(self, states, x, n2, kk, dd, drift) -> None:
        """Add the moving obstacles' point velocity/acceleration to ḋ and the drift."""
        for k, pid in enumerate(self.last_pairs):
            for g, i, sign in ((self._pair_a[pid], k, 1.0), (self._pair_b[pid], kk + k, -1.0)):
                if int(g) in self._moving_local:
                    vo, ao = point_motion(states[self._moving_local[int(g)][0]], x[i])
                    dd[k] += sign * (n2[k] @ vo)
                    drift[k] += sign * (n2[k] @ ao)

    def _fix_normals(self, d, n2, x, kk, nn) -> np.ndarray:
        """Normals (coal's a→b sense) where coal gives none (BVH meshes): from the witness
        points, else from the bounding-sphere centres' world offset (geometry placements)."""
        n = n2[:kk].copy()
        for k in np.flatnonzero(~(np.abs(nn[:kk] - 1.0) < 1e-6)):
            v = x[kk + k] - x[k]                      # a → b
            if d[k] < 0:
                v = -v
            if v @ v < 1e-18:
                pid = int(self.last_pairs[k])
                ma = self.geometry_data.oMg[int(self._pair_a[pid])]
                mb = self.geometry_data.oMg[int(self._pair_b[pid])]
                v = mb.act(self._spheres[int(self._pair_b[pid])][0]) - \
                    ma.act(self._spheres[int(self._pair_a[pid])][0])
            if v @ v < 1e-18:
                v = np.array([0.0, 0.0, -1.0])
            n[k] = v / np.sqrt(v @ v)
        return np.concatenate((n, n))


_I1 = np.array([1, 2, 0])
_I2 = np.array([2, 0, 1])


def curvature_radius(shape: coal.CollisionGeometry, bounding_radius: float) -> float:
    """A bound on the curvature radius at a witness point of the shape (m): the radius of
    spheres, capsules and cylinders, 0 for boxes (flat faces; at edges and corners the
    witness point stays put), and for convex hulls of meshes half their smallest local
    extent (a link is roughly a cylinder of that radius)."""
    if isinstance(shape, coal.Sphere | coal.Capsule | coal.Cylinder):
        return float(shape.radius)
    if isinstance(shape, coal.Box):
        return 0.0
    try:
        shape.computeLocalAABB()
        box = shape.aabb_local
        return 0.5 * float(np.min(box.max_ - box.min_))
    except (AttributeError, RuntimeError):
        return 0.5 * bounding_radius


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N, 3) arrays (cheaper than ``np.cross`` for small N)."""
    return a.take(_I1, 1) * b.take(_I2, 1) - a.take(_I2, 1) * b.take(_I1, 1)
