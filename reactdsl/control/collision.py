"""Collision-avoidance rows of the acceleration-level QP (docs/architecture.md).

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
   skipped without a coal call.
3. Exact distance (coal GJK/EPA) on the remaining pairs only: they are activated in the
   ``GeometryData`` and ``pin.computeDistances`` runs over them in one C++ loop (one Python
   call per pair cost more than the distance itself); then the activation filter on the
   exact d, and the rows from the witness points.

Where it runs: with the C kernels of ``native`` (default where they build) steps 1–3 around
the pinocchio/coal calls are two foreign calls, ``rd_broad`` and ``rd_witness``, which read
the joint placements and the distance results in place through the views of ``pin_views``;
otherwise the same formulas in numpy (``native_kernels=False`` forces it; the tests
compare the two). Moving obstacles' placements and point motions are numpy in both.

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

import ctypes
from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin

from ..graph.collision_pairs import CollisionPlan
from ..graph.modes import Mode, ModeGraph
from ..world.assemble import World
from . import native
from .barrier import SPEED_HORIZON
from .bounding_spheres import bounding_sphere
from .moving_obstacle import FLAT_P, FLAT_PD, FLAT_R, FLAT_W, FrameMotion, points_motion
from .pin_views import NORMAL, POINT1, POINT2, D, DistanceResults, JointPlacements
from .shapes import capsule_model

CONTACT_ALLOWANCE = 0.001
"""m: how far the true shapes of a touch pair (a held part and a support) may overlap: room
for the set-down's last step, not for passing through."""

_EMPTY = np.zeros(0)
_I4 = np.eye(4)


def _empty() -> np.ndarray:
    return _EMPTY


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
    offset: np.ndarray       # (P,) added to the distance (m): 0, touch pairs their allowance
    # filled by ``CollisionRows._finish_modes`` (joint slots index ``mask`` rows: 0 = world)
    mask: np.ndarray = field(default_factory=_empty)  # (1 + J, nv) support masks
    refs: list = field(default_factory=list)  # data.oMi[j] of ``joints`` (live references)
    joint_ids: np.ndarray = field(default_factory=_empty)  # ``joints`` as an array
    h: np.ndarray = field(default_factory=_empty)  # (1 + J, 4, 4) buffer: placements
    geo_a: np.ndarray = field(default_factory=_empty)  # (P,) geometry a of each pair
    geo_b: np.ndarray = field(default_factory=_empty)  # (P,) geometry b of each pair
    slots: np.ndarray = field(default_factory=_empty)  # (2, P) joint slot of a, b
    curv: np.ndarray = field(default_factory=_empty)  # (2, P) curvature radius of a, b (m)
    frames: list[str] = field(default_factory=list)  # moving frames of the mode's obstacles
    moving_geoms: list = field(default_factory=list)  # (slot, geometry, frame, local, centre)
    moving_slots: np.ndarray = field(default_factory=_empty)  # (M,) moving obstacles' slots
    moving_frame: np.ndarray = field(default_factory=_empty)  # (M,) their index in frames
    pair_frame: np.ndarray = field(default_factory=_empty)  # (2, P) frame of a, b (−1: none)


class CollisionRows:
    """Collision rows ``(d, J_d, ḋ, drift)`` of the pairs a mode checks.

    ``world``: the assembled task; ``collisions``: its ``CollisionPlan``; ``graph``: the
    ``ModeGraph`` (modes by index); ``margin`` (m) is kept for the controller;
    ``activation_distance`` (m): pairs at or beyond it give no row; ``link_shapes``:
    ``"capsule"`` (default) replaces every mesh by a fitted capsule containing it
    (``capsule_fit``), ``"hull"`` by its convex hull (``convex_meshes=True``) or keeps the
    BVH (``convex_meshes=False``; ``convex_meshes`` only matters with ``"hull"``).
    ``native_kernels``: use the C kernels of ``native`` where they load (else, or with
    False, the numpy implementation: the same rows, to the last bits of the sums).
    ``touching``: also check each mode's touch pairs (``CollisionPlan.touch``: a held part
    and the supports it can be set down on) with the contact allowance: their d is the
    model distance plus ``margin + r_a + r_b + CONTACT_ALLOWANCE`` (r: the swept-sphere
    radius the model added, ``BOX_ROUNDING`` on boxes), so ``d ≥ margin`` lets the true
    shapes touch and overlap by at most ``CONTACT_ALLOWANCE`` (exact for primitives; a
    capsule-fitted mesh keeps its capsule's excess away from the support).
    """

    def __init__(self, world: World, collisions: CollisionPlan, graph: ModeGraph,
                 margin: float, activation_distance: float, *, convex_meshes: bool = True,
                 link_shapes: str = "capsule", native_kernels: bool = True,
                 touching: bool = True):
        if world.model.nq != world.model.nv:
            raise ValueError("collision rows need nq == nv (one coordinate per dof)")
        if activation_distance <= margin:
            raise ValueError("activation_distance must exceed margin")
        self._bound = False            # until the views below exist (see ``_bind``)
        self.world = world
        self.margin = float(margin)
        self.activation_distance = float(activation_distance)
        self.model = world.model
        self.data = world.model.createData()
        self.geometry = world.geometry.copy()
        # pair ids are positions in collisionPairs, assigned as ``_mode`` adds them: pairs
        # already there (pinocchio's appendModel adds every pair between the models it
        # joins: a world of several robot URDFs) would make addCollisionPair a no-op and
        # hand one id to many pairs
        self.geometry.removeAllCollisionPairs()
        self.names = [g.name for g in self.geometry.geometryObjects]
        if link_shapes not in ("hull", "capsule"):
            raise ValueError(f"link_shapes must be 'hull' or 'capsule', not {link_shapes!r}")
        self.link_shapes = link_shapes
        if link_shapes == "capsule":
            for go in self.geometry.geometryObjects:
                go.geometry, go.placement = capsule_model(go.geometry, go.placement)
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
        self.modes = [self._mode(collisions.pairs(world, m),
                                 collisions.touch(world, m) if touching else [])
                      for m in graph.modes]
        self.geometry_data = pin.GeometryData(self.geometry)
        self._pair_a = np.array([p.first for p in self.geometry.collisionPairs], dtype=int)
        self._pair_b = np.array([p.second for p in self.geometry.collisionPairs], dtype=int)
        self._curvature = np.array([curvature_radius(go.geometry, r)
                                    for go, (_c, r) in zip(self.geometry.geometryObjects,
                                                           self._spheres, strict=True)])
        self._finish_modes()
        # zero-copy views of the joint placements and distance results (None: accessors);
        # ``computeDistances`` over the activated candidates replaces one Python call per
        # pair unless some geometry has collisions disabled (it would skip those pairs)
        self._placements = JointPlacements.of(self.model, self.data)
        self._results = None
        if not any(go.disableCollision for go in self.geometry.geometryObjects):
            self._results = DistanceResults.of(self.model, self.data, self.geometry,
                                               self.geometry_data)
        self._active = np.zeros((len(self.names), len(self.names)), dtype=bool)
        self._kernels = _Kernels.build(self) if native_kernels else None
        self._bound = True
        self.last_candidates = 0
        """Pairs that passed the bounding-sphere broad phase in the last ``rows`` call."""
        self.last_speed: np.ndarray = _EMPTY
        """Sphere-speed bound (m/s) of each of the mode's pairs in the last ``rows`` call."""
        self.last_pairs: np.ndarray = np.zeros(0, dtype=int)
        """Pair ids (into ``geometry.collisionPairs``) of the rows of the last ``rows`` call."""

    # ---------------------------------------------------------------- precomputation
    def _mode(self, body_pairs: list[tuple[str, str]],
              touch_pairs: list[tuple[str, str]] = ()) -> _ModePairs:
        pairs, offset = [], []
        objects = self.geometry.geometryObjects
        for a, b, touch in [(a, b, False) for a, b in body_pairs] + \
                [(a, b, True) for a, b in touch_pairs]:
            for ga in self._by_body.get(a, []):
                for gb in self._by_body.get(b, []):
                    key = (min(ga, gb), max(ga, gb))
                    if key not in self._pair_id:
                        self._pair_id[key] = len(self.geometry.collisionPairs)
                        self.geometry.addCollisionPair(pin.CollisionPair(*key))
                    pairs.append(key)
                    offset.append(self.margin + CONTACT_ALLOWANCE
                                  + objects[ga].geometry.getSweptSphereRadius()
                                  + objects[gb].geometry.getSweptSphereRadius() if touch
                                  else 0.0)
        ids = [self._pair_id[p] for p in pairs]
        # one id per geometry pair: the native broad phase clears a dropped pair's entry
        if len(set(ids)) != len(ids) or len(set(pairs)) != len(pairs):
            raise RuntimeError("a mode's collision pairs are not distinct")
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
            pair_ids=np.array(ids, dtype=int), ia=ia, ib=ib,
            radius_sum=radius[ia] + radius[ib] if pairs else _EMPTY, radius=radius, geoms=geoms,
            joint_slot=np.array([jslot.get(int(self._joint[g]), -1) + 1 for g in geoms],
                                dtype=int),
            joints=joints,
            local_center=np.concatenate((centers, np.ones((len(geoms), 1))), 1)[:, :, None],
            moving=[(i, int(g)) for i, g in enumerate(geoms) if int(g) in self._moving_local],
            pair_list=ids, offset=np.array(offset, dtype=float))

    # ---------------------------------------------------------------- data in place
    @property
    def data(self) -> pin.Data:
        """pinocchio ``Data`` of the kinematics (assigning another one re-points the views
        and kernels that read it in place)."""
        return self._data

    @data.setter
    def data(self, data: pin.Data) -> None:
        self._data = data
        if self._bound:
            self._bind()

    def forget_warm_starts(self) -> None:
        """Fresh coal query state: the next distances do not depend on earlier queries."""
        self.geometry_data = pin.GeometryData(self.geometry)

    @property
    def geometry_data(self) -> pin.GeometryData:
        """pinocchio ``GeometryData`` of the distance queries; assigning a fresh one (to
        forget coal's GJK guesses, ``forget_warm_starts``) re-points the views and
        kernels that read its results in place."""
        return self._geometry_data

    @geometry_data.setter
    def geometry_data(self, geometry_data: pin.GeometryData) -> None:
        self._geometry_data = geometry_data
        if self._bound:
            self._bind()

    def _bind(self) -> None:
        """After ``data`` or ``geometry_data`` changed: the joint references, the zero-copy
        views and the kernels' addresses follow the new objects (views that no longer fit
        are dropped, and with them the kernels: numpy then)."""
        for mp in self.modes:
            mp.refs = [self._data.oMi[j] for j in mp.joints]
        self._placements = JointPlacements.of(self.model, self._data)
        if self._results is not None:
            self._results = self._results.moved_to(self._geometry_data)
        if self._kernels is not None:
            self._kernels = self._kernels.bind(self)

    def _finish_modes(self) -> None:
        """Per-mode arrays of the per-call work that need the complete geometry set-up
        (joint placements of ``data``, curvature radii, moving frames)."""
        for mp in self.modes:
            nj = len(mp.joints)
            mp.mask = np.zeros((nj + 1, self.model.nv))   # row 0: the universe (no motion)
            if nj:
                mp.mask[1:] = self._mask[mp.joints]
            mp.refs = [self.data.oMi[j] for j in mp.joints]   # references: follow ``data``
            mp.joint_ids = np.array(mp.joints, dtype=int)
            mp.h = np.zeros((nj + 1, 4, 4))                   # homogeneous placements
            mp.h[:, 3, 3] = 1.0
            mp.h[0] = _I4
            mp.geo_a, mp.geo_b = self._pair_a[mp.pair_ids], self._pair_b[mp.pair_ids]
            mp.slots = np.stack((mp.joint_slot[mp.ia], mp.joint_slot[mp.ib])) \
                if len(mp.ia) else np.zeros((2, 0), dtype=int)
            mp.curv = self._curvature[mp.geoms][np.stack((mp.ia, mp.ib))] \
                if len(mp.ia) else np.zeros((2, 0))
            frames = sorted({self._moving_local[g][0] for _i, g in mp.moving})
            mp.frames = frames
            local_ids = {f: i for i, f in enumerate(frames)}
            geo_frame = np.full(len(mp.geoms), -1)
            mp.moving_geoms = []
            for i, g in mp.moving:
                frame, local = self._moving_local[g]
                geo_frame[i] = local_ids[frame]
                mp.moving_geoms.append((i, g, local_ids[frame], local, self._spheres[g][0]))
            mp.moving_slots = np.array([i for i, _g in mp.moving], dtype=int)
            mp.moving_frame = geo_frame[mp.moving_slots]
            mp.pair_frame = np.stack((geo_frame[mp.ia], geo_frame[mp.ib])) \
                if len(mp.ia) else np.zeros((2, 0), dtype=int)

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
        if len(mp.pair_list) == 0:
            self.last_pairs = mp.pair_ids
            return _EMPTY, np.zeros((0, nv)), _EMPTY, _EMPTY
        data = self.data
        pin.computeJointJacobiansTimeVariation(self.model, data, q, qd)
        pin.updateGeometryPlacements(self.model, data, self.geometry, self.geometry_data)
        flat = self._place_moving(mp, t) if mp.frames else None
        if self._kernels is not None:
            out = self._kernels.rows(mp, qd, flat, braking)
            if out is not None:
                return out
        # spatial velocity and velocity-product acceleration (world origin) of the universe
        # and of each of the mode's joints: (1 + J, 12)
        vs = mp.mask @ (np.concatenate((data.J, data.dJ)) * qd).T
        near, act = self._broad_phase(mp, vs, flat, braking)
        self.last_candidates = len(near)
        hit, found = self._distances(mp, near, act)
        if not len(hit):
            self.last_pairs = np.zeros(0, dtype=int)
            return _EMPTY, np.zeros((0, nv)), _EMPTY, _EMPTY
        return self._witness_rows(mp, hit, found, vs, qd, flat)

    def _moving_motion(self, mp: _ModePairs, flat: np.ndarray) -> np.ndarray:
        """(M, 7): world sphere centre, its velocity and ‖ω‖ of each moving obstacle of the
        mode (as ``_broad_phase`` computes them)."""
        gd = self.geometry_data
        c = np.array([gd.oMg[g].act(cl) for _i, g, _fi, _local, cl in mp.moving_geoms])
        fl = flat[mp.moving_frame]
        wf = fl[:, FLAT_W]
        v = fl[:, FLAT_PD] + _cross(wf, c - fl[:, FLAT_P])
        return np.concatenate((c, v, np.sqrt(np.einsum("ij,ij->i", wf, wf))[:, None]), axis=1)

    def _place_moving(self, mp: _ModePairs, t: float) -> np.ndarray:
        """Evaluate the mode's moving frames at t (``FrameMotion.flat``, (F, 24)) and place
        their obstacles (coal reads ``oMg``; ``updateGeometryPlacements`` put them at the
        frames' rest pose)."""
        flat = np.array([self._motions[f].flat(t) for f in mp.frames])
        gd = self.geometry_data
        for _i, g, fi, local, _c in mp.moving_geoms:
            gd.oMg[g] = pin.SE3(flat[fi, FLAT_R].reshape(3, 3, order="F").copy(),
                                flat[fi, FLAT_P].copy()) * local
        return flat

    def _broad_phase(self, mp: _ModePairs, vs: np.ndarray, flat: np.ndarray | None,
                     braking: float | None) -> tuple[np.ndarray, np.ndarray]:
        """(indices into the mode's pairs whose sphere bound is below their activation
        distance, the activation distance of every pair) — see ``rows``."""
        # bounding-sphere centres in the world
        if mp.joints:
            if self._placements is not None:
                h = mp.h
                placed = self._placements.array[mp.joint_ids]
                h[1:, :3, :3] = placed[:, :9].reshape(-1, 3, 3).transpose(0, 2, 1)
                h[1:, :3, 3] = placed[:, 9:]
            else:
                h = np.array([_I4] + [o.homogeneous for o in mp.refs])
            centers = np.matmul(h[mp.joint_slot], mp.local_center)[:, :3, 0]
        else:
            centers = mp.local_center[:, :3, 0].copy()
        gd = self.geometry_data
        for i, g, _fi, _local, c in mp.moving_geoms:
            centers[i] = gd.oMg[g].act(c)
        if braking is None:
            diff = centers[mp.ia] - centers[mp.ib]
            lower = np.sqrt(np.einsum("ij,ij->i", diff, diff)) - mp.radius_sum
            act = np.full(len(lower), self.activation_distance)
            self.last_speed = np.zeros(len(lower))
        else:
            # centre velocities v = V_lin + ω × c, ‖ω‖ (moving obstacles: their frame's)
            vg = vs[mp.joint_slot]                     # slot 0: the universe, at rest
            w = vg[:, 3:6]
            v = vg[:, :3] + _cross(w, centers)
            wn = np.sqrt(np.einsum("ij,ij->i", w, w))
            if flat is not None:
                ms = mp.moving_slots
                fl = flat[mp.moving_frame]
                wf = fl[:, FLAT_W]
                v[ms] = fl[:, FLAT_PD] + _cross(wf, centers[ms] - fl[:, FLAT_P])
                wn[ms] = np.sqrt(np.einsum("ij,ij->i", wf, wf))
            # both pair differences (centres, centre velocities) at once
            cv = np.concatenate((centers, v), axis=1).reshape(-1, 2, 3)
            diff = cv[mp.ia] - cv[mp.ib]
            norms = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
            lower = norms[:, 0] - mp.radius_sum
            wr = wn * mp.radius
            # sphere-speed bound ‖v_ca − v_cb‖ + ‖ω_a‖ r_a + ‖ω_b‖ r_b on −ḋ
            speed = norms[:, 1] + wr[mp.ia] + wr[mp.ib]
            self.last_speed = speed
            act = self.activation_distance + speed * (speed / (2.0 * braking) + SPEED_HORIZON)
        return np.flatnonzero(lower < act), act

    def _distances(self, mp: _ModePairs, near: np.ndarray, act: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """Exact distances of the candidates ``near`` (coal via pinocchio; computeDistance
        clears the kept result): (mode pair indices whose d is below their activation
        distance ``act``, their ``[d, n, p1, p2]`` rows as in ``pin_views``)."""
        if self._results is not None:
            # one C++ loop over the candidates, activated for this call only
            active = self._active
            active[:] = False
            active[mp.geo_a[near], mp.geo_b[near]] = True
            self.geometry_data.setActiveCollisionPairs(self.geometry, active, True)
            pin.computeDistances(self.geometry, self.geometry_data)
            found = self._results.array[mp.pair_ids[near]]
            within = found[:, D] + mp.offset[near] < act[near]
            return near[within], found[within]
        hits: list[int] = []
        found_l: list[np.ndarray] = []
        gm, gd, pair_list = self.geometry, self.geometry_data, mp.pair_list
        distance = pin.computeDistance
        act_l, off_l = act.tolist(), mp.offset.tolist()
        for k in near.tolist():
            res = distance(gm, gd, pair_list[k])
            d = res.min_distance
            if d + off_l[k] < act_l[k]:
                hits.append(k)
                found_l.append(np.concatenate(([d], res.normal, res.getNearestPoint1(),
                                               res.getNearestPoint2())))
        if not hits:
            return np.zeros(0, dtype=int), np.zeros((0, 10))
        return np.array(hits), np.array(found_l)

    def _witness_rows(self, mp: _ModePairs, hit: np.ndarray, found: np.ndarray,
                      vs: np.ndarray, qd: np.ndarray, flat: np.ndarray | None
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(d, J_d, ḋ, drift)`` of the mode's pairs ``hit`` from their distance results
        ``found`` (``[d, n, p1, p2]`` rows)."""
        kk = len(hit)
        self.last_pairs = mp.pair_ids[hit]
        d = found[:, D].copy()
        x = np.concatenate((found[:, POINT1], found[:, POINT2]))  # (2K, 3): p_a then p_b
        n = found[:, NORMAL]                   # coal: from a to b (sign flipped below)
        nn = np.einsum("ij,ij->i", n, n)
        if not np.abs(nn - 1.0).max() < 1e-6:  # (NaN: not unit either)
            n = self._fix_normals(d, n, x, kk, nn)
        d += mp.offset[hit]
        n = -n                                 # from b to a
        n2 = np.concatenate((n, n))            # the normal of each witness point's row
        # per witness point: F = [n; x × n] so that nᵀ J_x = s_j ∘ (Fᵀ J), with the spatial
        # velocity V_j and velocity-product acceleration A_j of its joint (world origin)
        slots = mp.slots.take(hit, axis=1).ravel()
        vj = vs[slots]
        w = vj[:, 3:6]
        # x × n, ω × x and ω × n in one product (rows 0:2K, 2K:4K, 4K:6K)
        k2 = 2 * kk
        prod = _cross(np.concatenate((x, w, w)), np.concatenate((n2, x, n2)))
        f = np.concatenate((n2, prod[:k2]), axis=1)
        side = (f @ self.data.J) * mp.mask[slots]
        rows = side[:kk] - side[kk:]
        # n·a_x = Fᵀ A_j + n·(ω × v_x),  v_x = V_lin + ω × x
        vx = vj[:, :3] + prod[k2:2 * k2]
        acc = np.einsum("ij,ij->i", f, vj[:, 6:]) + np.einsum("ij,ij->i", n2, _cross(w, vx))
        # witness points slide over curved surfaces: a rigid point on a surface of
        # curvature radius ρ overestimates d̈ by ρ |ω × n|² (exact for spheres)
        c = prod[2 * k2:]
        slide = mp.curv.take(hit, axis=1).ravel() * np.einsum("ij,ij->i", c, c)
        drift = acc[:kk] - acc[kk:]
        drift -= slide[:kk] + slide[kk:]
        dd = rows @ qd
        if flat is not None:
            self._moving_terms(mp, hit, flat, x, n, kk, dd, drift)
        return d, rows, dd, drift

    def _moving_terms(self, mp: _ModePairs, hit: np.ndarray, flat: np.ndarray, x: np.ndarray,
                      n: np.ndarray, kk: int, dd: np.ndarray, drift: np.ndarray) -> None:
        """Add the moving obstacles' point velocity/acceleration to ḋ and the drift (n: the
        rows' normals, b to a): ``± nᵀ v_o`` and ``± nᵀ a_o`` for a moving a (+) or b (−)."""
        frames = mp.pair_frame[:, hit]
        for side in (0, 1):
            ks = np.flatnonzero(frames[side] >= 0)
            if not len(ks):
                continue
            vo, ao = points_motion(flat[frames[side, ks]], x[side * kk + ks])
            nk = n[ks]
            if side == 0:
                dd[ks] += np.einsum("ij,ij->i", nk, vo)
                drift[ks] += np.einsum("ij,ij->i", nk, ao)
            else:
                dd[ks] -= np.einsum("ij,ij->i", nk, vo)
                drift[ks] -= np.einsum("ij,ij->i", nk, ao)

    def _fix_normals(self, d, n, x, kk, nn) -> np.ndarray:
        """Normals (coal's a→b sense, (K, 3)) where coal gives none (BVH meshes): from the
        witness points, else from the bounding-sphere centres' world offset (geometry
        placements)."""
        n = n.copy()
        for k in np.flatnonzero(~(np.abs(nn - 1.0) < 1e-6)):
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
        return n


class _Kernels:
    """The C kernels of ``native`` for ``CollisionRows.rows``: per-mode ``rd_mode``
    structures, the ``rd_world`` of this instance's pinocchio/coal arrays and the output
    buffers (sized for the largest mode). Needs the zero-copy views of ``pin_views`` and
    Jacobians stored column-major (pinocchio's), else ``build`` returns None."""

    def __init__(self, rows: CollisionRows, lib) -> None:
        self.lib, self.owner = lib, rows
        nv, ng = rows.model.nv, len(rows.names)
        modes = rows.modes
        p_max = max([len(mp.pair_ids) for mp in modes] + [1])
        g_max = max([len(mp.geoms) for mp in modes] + [1])
        s_max = max([len(mp.joints) + 1 for mp in modes])
        i32 = np.int32
        self.keep: list[np.ndarray] = []          # arrays the structures point into

        def arr(a: np.ndarray, dtype: type = float) -> int:
            a = np.ascontiguousarray(a, dtype=dtype)
            self.keep.append(a)
            return native.address(a)

        self.modes: dict[int, tuple[native.Mode, int]] = {}   # by id of the _ModePairs
        for mp in modes:
            st = native.CMode(
                P=len(mp.pair_ids), G=len(mp.geoms), S=len(mp.joints) + 1, nv=nv, ng=ng,
                slot_joint=arr(np.array([0] + mp.joints), i32),
                geo_slot=arr(mp.joint_slot, i32),
                local_center=arr(mp.local_center[:, :3, 0].reshape(-1, 3)),
                radius=arr(mp.radius), ia=arr(mp.ia, i32), ib=arr(mp.ib, i32),
                radius_sum=arr(mp.radius_sum), geo_a=arr(mp.geo_a, i32),
                geo_b=arr(mp.geo_b, i32), pair_ids=arr(mp.pair_ids, i32),
                slot_a=arr(mp.slots[0], i32), slot_b=arr(mp.slots[1], i32),
                curv_a=arr(mp.curv[0]), curv_b=arr(mp.curv[1]), mask=arr(mp.mask),
                offset=arr(mp.offset))
            self.modes[id(mp)] = (st, ctypes.addressof(st))
        self.vs, self.centers, self.vel = np.zeros((s_max, 12)), np.zeros((g_max, 3)), \
            np.zeros((g_max, 3))
        self.wr = np.zeros(g_max)
        self.world = native.CWorld(
            vs=native.address(self.vs), centers=native.address(self.centers),
            vel=native.address(self.vel), wr=native.address(self.wr),
            active=native.address(rows._active))
        self.world_at = ctypes.addressof(self.world)
        self.active = rows._active                    # the structure holds its address
        self.bind(rows)
        self.qd = np.zeros(nv)
        m_max = max([len(mp.moving_geoms) for mp in modes] + [1])
        self.mslot, self.mcv = np.zeros(m_max, dtype=i32), np.zeros((m_max, 7))
        self.act, self.speed = np.zeros(p_max), np.zeros(p_max)
        self.near, self.hit = np.zeros(p_max, dtype=i32), np.zeros(p_max, dtype=i32)
        self.d, self.dd, self.drift = np.zeros(p_max), np.zeros(p_max), np.zeros(p_max)
        self.jd = np.zeros((p_max, nv))
        self.xa, self.xb, self.nrm = (np.zeros((p_max, 3)) for _ in range(3))
        a = native.address
        self.broad_out = (a(self.act), a(self.speed), a(self.near))
        self.witness_out = (a(self.near), a(self.act), a(self.hit), a(self.d), a(self.jd),
                            a(self.dd), a(self.drift), a(self.xa), a(self.xb), a(self.nrm))
        self.moving_in = (a(self.mslot), a(self.mcv))
        self.qd_at = a(self.qd)

    @staticmethod
    def usable(rows: CollisionRows) -> bool:
        """Whether the kernels can read ``rows``' arrays in place: the zero-copy views exist,
        pinocchio's Jacobians are column-major views of matrices that stay where they are,
        and no geometry is a BVH mesh (coal may give it no normal: the numpy path repairs
        that)."""
        if (rows._placements is None or rows._results is None
                or any(isinstance(go.geometry, coal.BVHModelBase)
                       for go in rows.geometry.geometryObjects)):
            return False
        for name in ("J", "dJ"):
            a, b = getattr(rows.data, name), getattr(rows.data, name)
            if a.flags.owndata or not a.flags.f_contiguous or a.ctypes.data != b.ctypes.data:
                return False
        return True

    @classmethod
    def build(cls, rows: CollisionRows) -> _Kernels | None:
        """The kernels for ``rows``, or None where they do not apply (``usable``) or do not
        load."""
        if not cls.usable(rows):
            return None
        lib = native.library()
        return None if lib is None else cls(rows, lib)

    def bind(self, rows: CollisionRows) -> _Kernels | None:
        """Point ``rd_world`` at ``rows``' current pinocchio/coal arrays (self), or None when
        they can no longer be read in place."""
        if not self.usable(rows):
            return None
        results, placements = rows._results, rows._placements
        assert results is not None and placements is not None
        w = self.world
        w.placements = native.address(placements.array)
        w.J, w.dJ = rows.data.J.ctypes.data, rows.data.dJ.ctypes.data
        w.results, w.stride = results.array.ctypes.data, results.array.strides[0] // 8
        self.owners = (rows.data, placements, results)   # keep what the addresses point into
        return self

    def rows(self, mp: _ModePairs, qd: np.ndarray, flat: np.ndarray | None,
             braking: float | None
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """``CollisionRows.rows`` after the kinematics and placements (None: a normal is
        not a unit vector, use the numpy path, which repairs it)."""
        owner, lib = self.owner, self.lib
        st, st_at = self.modes[id(mp)]
        self.qd[:] = qd
        nm = 0
        if flat is not None:
            nm = len(mp.moving_geoms)
            self.mslot[:nm] = mp.moving_slots
            self.mcv[:nm] = owner._moving_motion(mp, flat)
        count = lib.rd_broad(st_at, self.world_at, self.qd_at, owner.activation_distance,
                             float(braking) if braking is not None else 0.0, SPEED_HORIZON,
                             nm, *self.moving_in, *self.broad_out)
        owner.last_candidates = count
        owner.last_speed = self.speed[:st.P].copy()
        nv = owner.model.nv
        if not count:
            owner.last_pairs = np.zeros(0, dtype=int)
            return _EMPTY, np.zeros((0, nv)), _EMPTY, _EMPTY
        gd = owner.geometry_data
        gd.setActiveCollisionPairs(owner.geometry, owner._active, True)
        pin.computeDistances(owner.geometry, gd)
        kk = lib.rd_witness(st_at, self.world_at, self.qd_at, count, *self.witness_out)
        if kk < 0:
            return None
        if not kk:
            owner.last_pairs = np.zeros(0, dtype=int)
            return _EMPTY, np.zeros((0, nv)), _EMPTY, _EMPTY
        hit = self.hit[:kk].astype(int)
        owner.last_pairs = mp.pair_ids[hit]
        d, rows, dd, drift = (self.d[:kk].copy(), self.jd[:kk].copy(), self.dd[:kk].copy(),
                              self.drift[:kk].copy())
        if flat is not None:
            owner._moving_terms(mp, hit, flat, np.concatenate((self.xa[:kk], self.xb[:kk])),
                                self.nrm[:kk], kk, dd, drift)
        return d, rows, dd, drift


_I1 = np.array([1, 2, 0])
_I2 = np.array([2, 0, 1])


def curvature_radius(shape: coal.CollisionGeometry, bounding_radius: float) -> float:
    """A bound on the curvature radius at a witness point of the shape (m): the radius of
    spheres, capsules and cylinders, for boxes their swept-sphere radius (flat faces; at the
    rounded edges and corners that radius), and for convex hulls of meshes half their smallest local
    extent (a link is roughly a cylinder of that radius)."""
    if isinstance(shape, coal.Sphere | coal.Capsule | coal.Cylinder):
        return float(shape.radius)
    if isinstance(shape, coal.Box):
        return float(shape.getSweptSphereRadius())
    try:
        shape.computeLocalAABB()
        box = shape.aabb_local
        return 0.5 * float(np.min(box.max_ - box.min_))
    except (AttributeError, RuntimeError):
        return 0.5 * bounding_radius


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise cross product of (N, 3) arrays (cheaper than ``np.cross`` for small N)."""
    return a.take(_I1, 1) * b.take(_I2, 1) - a.take(_I2, 1) * b.take(_I1, 1)
