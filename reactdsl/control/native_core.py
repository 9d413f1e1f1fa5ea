"""The native decision step: one C call advances the simulator by up to N controller steps.

``NativeCore(controller)`` hands the C core (``csrc/core.h``) the tables of a ``Controller``:
the compiled mode functions (their ``CompiledFunction`` buffers, called directly from C),
row layouts, the limit box, the collision plan (the kernels' ``rd_mode`` structures), the
controller's geometry model (kinds and sizes of its conservative shapes for coal's C++
API), the joint tree for the kinematics, and the scalar settings. ``simulate`` then runs
controller steps, double integration, mode tracking and the goal test in C; nothing of
Python runs inside the loop. Moving frames are functions of t alone, so their motions
(``moving_obstacle.FrameMotion.flat``) are evaluated for every step time of a call before
it starts.

Each C block mirrors one Python module (``csrc/step.c``'s header lists them); the Python
controller stays the reference (``tests/control/test_native_core.py`` holds the two
together) and the fallback: ``REACTDSL_NATIVE=0``, a library that does not build (no
compiler, no DAQP sources: ``python -m reactdsl.control.daqp_source`` fetches them at
install), or a task the core does not cover (``NativeUnavailable``: a joint other than
a one-coordinate revolute/prismatic one, a mesh kept as a mesh).

Differences from the reference, by design: when DAQP does not solve the main QP the core
goes to the braking tiers at once, while ``qp.select``'s ``auto`` first re-solves with PIQP;
measured on 20 s of random switching per task, PIQP never solved a QP that DAQP had failed
(dual: 471 of 4000 steps went to the tiers either way). The DAQP sources are compiled here,
not taken from the wheel, so iterates can differ in the last bits.
"""

from __future__ import annotations

import ctypes
import fcntl
import hashlib
import os
import warnings
from pathlib import Path

import coal
import numpy as np

from ..codegen import CodegenError, Compiler, default_cache_root
from . import native
from .barrier import CAPACITY_RESERVE, MIN_BRAKING, SPEED_HORIZON
from .blocks.equality_governor import SHARE as EQUALITY_SHARE
from .blocks.governor import GOVERNOR_STEP
from .blocks.hard_rows import GOVERNOR_HORIZON
from .capacity import FIXED_TOL, RANK_TOL, REFRESH
from .daqp_source import DAQP_FILES, DAQP_FLAGS, daqp_sources
from .drift_observer import MAX_CORRECTION, MAX_DT, SMOOTHING
from .fallback import BRAKE_SLACK_WEIGHT, EQUALITY_WEIGHT
from .limits import LIMIT_BRAKING_FRACTION
from .native_build import Unit, build_shared, cxx_version, warning_flags
from .targets import ConfigTarget, ModeTarget, Target

CORE_FILES = ("kinematics.c", "mode_fn.c", "nullspace.c", "observer.c", "step.c",
              "closed_form.c", "simulate.c", "qp_daqp.c", "distance.cpp")
"""The core's own sources (beside ``native.KERNEL_FILES``, which it links too)."""
STATUS = ("solved", "braked", "relaxed", "clipped")

_P, _I, _D = ctypes.c_void_p, ctypes.c_int, ctypes.c_double


class NativeUnavailable(Exception):
    """The core cannot run this controller (the reason is the message)."""


# ---- the C structures (csrc/core.h) --------------------------------------------------------
class CFn(ctypes.Structure):
    _fields_ = [("fn", _P), ("arg", _P), ("res", _P), ("iw", _P), ("w", _P), ("mem", _I),
                ("in_", _P * 3), ("nq", _I), ("n_out", _I), ("nz", _P * 7), ("idx", _P * 7),
                ("nnz", _I * 7), ("dense", _P * 7)]


class CSigma(ctypes.Structure):
    _fields_ = [("fn", _I), ("nf", _I), ("ng", _I), ("eq", _P), ("n_eq", _I),
                ("eq_rows", _P), ("n_in", _I), ("in_rows", _P), ("n_pin", _I),
                ("pin_rows", _P), ("coll", _P), ("nm", _I), ("m_slot", _P), ("m_geo", _P)]


class CPlan(ctypes.Structure):
    _fields_ = [("target", _I), ("config", _I), ("q_t", _P), ("n_teq", _I), ("t_eq", _P),
                ("n_tin", _I), ("t_in", _P), ("switch_to", _I)]


class CChain(ctypes.Structure):
    _fields_ = [("nj", _I), ("parent", _P), ("coord", _P), ("prismatic", _P), ("axis", _P),
                ("placement", _P)]


_SETTINGS = ("tau kp kd dt w_acc w_slack w_zero margin zone tau_c activation braking_act "
             "fraction min_braking reserve horizon limit_fraction rank_tol fixed_tol").split()
_SETTINGS2 = ("gov_horizon gov_step obs_max_dt obs_max_corr obs_smooth brake_weight "
              "equality_weight tol_p tol_v goal_tol eq_share").split()


class CSettings(ctypes.Structure):
    _fields_ = ([("nq", _I)] + [(n, _D) for n in _SETTINGS] + [("refresh", _I)]
                + [(n, _D) for n in _SETTINGS2] + [("fast", _I), ("brake_hold", _I)])


class CSpec(ctypes.Structure):
    _fields_ = [("s", CSettings), ("n_modes", _I), ("fns", _P), ("modes", _P), ("goal", _P),
                ("goal_eq", _P), ("goal_rows", _I), ("neighbours", _P), ("box_table", _P),
                ("accel", _P), ("accel_ns", _P), ("robot", _P), ("wrap", _P), ("has_geometry", _I),
                ("chain", CChain), ("ng", _I), ("npairs", _I), ("geo_joint", _P),
                ("geo_place", _P), ("geo_local", _P), ("geo_center", _P), ("geo_frame", _P),
                ("pair_a", _P), ("pair_b", _P), ("shape_kind", _P), ("shape_param", _P),
                ("shape_swept", _P), ("max_rows", _I), ("max_pairs", _I), ("max_geoms", _I),
                ("max_slots", _I)]


class CEvents(ctypes.Structure):
    _fields_ = [("steps", _I), ("braked", _I), ("relaxed", _I), ("clipped", _I),
                ("switched", _I), ("reached", _I), ("qp_iterations", ctypes.c_longlong),
                ("min_distance", _D), ("status", _I), ("hard_rows", _I), ("target_rows", _I),
                ("collision_rows", _I), ("last_min_distance", _D)]


# ---- the library ---------------------------------------------------------------------------
_LIB: ctypes.CDLL | None = None
_TRIED = False
_WHY = ""


def _coal_paths() -> tuple[Path, Path, Path]:
    """(include, lib, Eigen include) of the coal wheel and casadi's Eigen."""
    import casadi

    cmeel = Path(coal.__file__).resolve()
    while cmeel.name != "cmeel.prefix" and cmeel.parent != cmeel:
        cmeel = cmeel.parent
    eigen = Path(casadi.__file__).parent / "include" / "eigen3"
    for p in (cmeel / "include" / "coal", cmeel / "lib", eigen / "Eigen"):
        if not p.exists():
            raise CodegenError(f"{p} not found (coal's C++ headers, its library or Eigen)")
    return cmeel / "include", cmeel / "lib", eigen


def _build(fresh: bool = False) -> Path:
    daqp = daqp_sources()
    if daqp is None:
        raise CodegenError("DAQP's C sources are missing: run "
                           "`python -m reactdsl.control.daqp_source` (make install does)")
    inc, lib_dir, eigen = _coal_paths()
    csrc = native.CSRC
    own = (*native.KERNEL_FILES, *CORE_FILES)
    compiler = Compiler(flags=())
    warn = warning_flags()
    units = []
    for name in own:
        flags = [*native.FLAGS, *warn, f"-I{csrc}", f"-I{daqp / 'include'}"]
        if name.endswith(".cpp"):
            flags += ["-isystem", str(inc), "-isystem", str(eigen)]
        units.append(Unit(csrc / name, tuple(flags)))
    units += [Unit(daqp / "src" / f, (*DAQP_FLAGS, f"-I{daqp / 'include'}", "-w"))
              for f in DAQP_FILES]
    link = (f"-L{lib_dir}", "-lcoal", f"-Wl,-rpath,{lib_dir}")
    text = "\0".join([native.source_text(own), *(str(u.flags) for u in units), *link,
                      compiler.version(), cxx_version(), coal.__version__,
                      *((daqp / "src" / f).read_text() for f in DAQP_FILES)])
    key = hashlib.sha256(text.encode()).hexdigest()
    folder = default_cache_root() / "native" / f"core-{key[:32]}"
    out = folder / "librdcore.so"
    if out.is_file() and not fresh:
        return out
    folder.mkdir(parents=True, exist_ok=True)
    # one builder at a time (data workers start together): the others wait and load its copy
    with open(folder / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if out.is_file() and not fresh:
            return out
        tmp = folder / f".lib-{os.getpid()}-{os.urandom(4).hex()}.so"
        try:
            build_shared(units, tmp, compiler, link=link)
            os.replace(tmp, out)
        finally:
            tmp.unlink(missing_ok=True)
    return out


def _load(path: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(path))
    if lib.rd_version() != 5:
        raise CodegenError(f"{path}: unexpected core version")
    lib.rd_core_new.restype, lib.rd_core_new.argtypes = _P, [_P]
    lib.rd_core_free.restype, lib.rd_core_free.argtypes = None, [_P]
    lib.rd_core_reset.restype, lib.rd_core_reset.argtypes = None, [_P]
    lib.rd_core_simulate.restype = _I
    lib.rd_core_simulate.argtypes = [_P, _P, _P, _P, _P, _P, _I, _I, _P, _I, _P, _P]
    lib.rd_core_step.restype = _I
    lib.rd_core_step.argtypes = [_P, _I, _P, _P, _P, _D, _P, _P, _P]
    lib.rd_core_last_qdd.restype, lib.rd_core_last_qdd.argtypes = None, [_P, _P]
    lib.rd_core_last_qp.restype = _I
    lib.rd_core_last_qp.argtypes = [_P, _P, _P, _P, _P, _P, _P]
    lib.rd_core_set_fast.restype = None
    lib.rd_core_set_fast.argtypes = [_P, _I]
    lib.rd_kinematics.restype = None
    lib.rd_kinematics.argtypes = [_P, _P, _P, _I, _P, _P, _P, _P]
    lib.rd_capsule_box.restype = _I
    lib.rd_capsule_box.argtypes = [_P, _D, _D, _P, _P, _D, _I, _P]
    lib.rd_projector.restype = _I
    lib.rd_projector.argtypes = [_I, _I, _P, _P, _D, _P, _P, _P]
    return lib


def library() -> ctypes.CDLL | None:
    """The core library (built on first use, cached), or None where it is disabled
    (``REACTDSL_NATIVE=0``) or cannot be built (a warning says why)."""
    global _LIB, _TRIED, _WHY
    if _TRIED:
        return _LIB
    _TRIED = True
    if os.environ.get("REACTDSL_NATIVE", "1") == "0":
        _WHY = "REACTDSL_NATIVE=0"
        return None
    try:
        try:
            _LIB = _load(_build())
        except OSError:
            _LIB = _load(_build(fresh=True))
    except (CodegenError, OSError) as exc:
        _WHY = str(exc)
        warnings.warn(f"reactdsl: native core unavailable, using the Python controller: {exc}",
                      RuntimeWarning, stacklevel=2)
        _LIB = None
    return _LIB


def unavailable_reason() -> str:
    return _WHY


# ---- tables from a Controller -------------------------------------------------------------
_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _se3(m) -> np.ndarray:
    return np.concatenate((np.asarray(m.rotation).reshape(-1, order="F"),
                           np.asarray(m.translation).reshape(3)))


def _shape(geometry) -> tuple[int, list[float]]:
    """Kind (csrc/distance.cpp's RD_*) and 4 parameters of a coal shape."""
    g = geometry
    if isinstance(g, coal.Sphere):
        return 0, [g.radius, 0, 0, 0]
    if isinstance(g, coal.Capsule):
        return 1, [g.radius, 2 * g.halfLength, 0, 0]
    if isinstance(g, coal.Box):
        return 2, [*(2 * np.asarray(g.halfSide)), 0]
    if isinstance(g, coal.Cylinder):
        return 3, [g.radius, 2 * g.halfLength, 0, 0]
    if isinstance(g, coal.Cone):
        return 4, [g.radius, 2 * g.halfLength, 0, 0]
    if isinstance(g, coal.Ellipsoid):
        return 5, [*np.asarray(g.radii), 0]
    raise NativeUnavailable(f"no native distance for a {type(g).__name__}")


class NativeCore:
    """The C controller + simulator of one ``Controller`` (its tables are read once; a
    changed world, ``Controller.use_world``, makes a new core)."""

    def __init__(self, controller, lib: ctypes.CDLL | None = None):
        lib = lib or library()
        if lib is None:
            raise NativeUnavailable(f"native core library: {unavailable_reason()}")
        self.lib = lib
        self.controller = controller
        self._keep: list = []
        self._motions: list = []
        self.frames: list[str] = []
        self._spec = self._make_spec(controller)
        self._core = lib.rd_core_new(ctypes.byref(self._spec))
        if not self._core:
            raise NativeUnavailable("rd_core_new failed (a shape coal cannot build)")
        self._events = CEvents()
        self._mode = ctypes.c_int(0)
        self._t = ctypes.c_double(0.0)
        self._qdd = np.zeros(controller.nq)
        self._maps: dict[tuple[int, int], object] = {}
        self._plans: dict[tuple[int, int], tuple] = {}

    # -- tables -------------------------------------------------------------------------------
    def _arr(self, a, dtype=float) -> int:
        a = np.ascontiguousarray(a, dtype=dtype)
        self._keep.append(a)
        return a.ctypes.data if a.size else 0

    def _fn(self, f) -> CFn:
        if not all(s.is_dense for s in f.sparsity_in) or f.n_in != 3 or f.n_out > 7:
            raise NativeUnavailable(f"function {f.c_name}: unexpected inputs or outputs")
        self._keep.append(f)
        out = CFn(fn=ctypes.cast(f._fn, _P).value, arg=ctypes.addressof(f._arg),
                 res=ctypes.addressof(f._res), iw=ctypes.addressof(f._iw),
                 w=ctypes.addressof(f._w), mem=f._mem, nq=self.controller.nq, n_out=f.n_out)
        for i in range(3):
            out.in_[i] = f._nz_in[i].ctypes.data
        for j, s in enumerate(f.sparsity_out):
            out.nz[j] = f._nz_out[j].ctypes.data if f._nz_out[j].size else 0
            out.nnz[j] = int(s.nnz)
            out.dense[j] = f.outputs[j].ctypes.data if f.outputs[j].size else 0
            out.idx[j] = 0 if s.is_dense else self._arr(s.flat_index, np.int64)
        return out

    def _make_spec(self, ctl) -> CSpec:
        compiled, n = ctl.compiled, ctl.nq
        graph = compiled.graph
        nm = len(graph.modes)
        fns = (CFn * nm)(*[self._fn(f) for f in ctl.hard.fns])
        self._keep.append(fns)
        sigmas = (CSigma * nm)()
        self._keep.append(sigmas)
        coll = ctl.collisions
        if coll is not None and coll._kernels is None:
            raise NativeUnavailable("collision kernels unavailable (a mesh kept as a mesh)")
        max_rows = 1
        for k in range(nm):
            pos, vel = ctl.rows.position[k].equality, ctl.rows.velocity[k].equality
            eq = np.concatenate((pos, vel))
            sg = sigmas[k]
            sg.fn, sg.nf, sg.ng = k, len(pos), len(vel)
            max_rows = max(max_rows, len(eq))
            sg.eq = self._arr(eq, np.uint8)
            sg.eq_rows = self._arr(ctl.plans.eq_rows[k], np.int32)
            sg.n_eq = len(ctl.plans.eq_rows[k])
            ineq = np.flatnonzero(~eq)
            sg.in_rows, sg.n_in = self._arr(ineq, np.int32), len(ineq)
            pin = ctl.plans.pos_ineq[k]
            sg.pin_rows, sg.n_pin = self._arr(pin, np.int32), len(pin)
            if coll is not None:
                mp = coll.modes[k]
                sg.coll = coll._kernels.modes[id(mp)][1] if len(mp.pair_ids) else 0
                sg.nm = len(mp.moving)
                sg.m_slot = self._arr([i for i, _g in mp.moving], np.int32)
                sg.m_geo = self._arr([g for _i, g in mp.moving], np.int32)
        neighbours = np.zeros((nm, nm), dtype=np.uint8)
        for m in graph.modes:
            for o in graph.neighbours(m.index):
                neighbours[m.index, o] = 1
        b = ctl.bounds
        table = b._kernel(ctl.tau)
        if table is None:
            raise NativeUnavailable("limit kernels unavailable")
        box = b._cache[("table", ctl.tau)][0]
        tol = compiled.task.controller.tolerance
        s = CSettings(nq=n, tau=ctl.tau, kp=ctl.kp, kd=ctl.kd, dt=ctl.dt, w_acc=ctl.w_acc,
                     w_slack=ctl.w_slack, w_zero=ctl.w_zero, margin=ctl.barrier.margin,
                     zone=ctl.barrier.zone, tau_c=ctl.barrier.tau,
                     activation=coll.activation_distance if coll else 0.0,
                     braking_act=ctl.braking_act, fraction=ctl.barrier.fraction,
                     min_braking=MIN_BRAKING, reserve=CAPACITY_RESERVE, horizon=SPEED_HORIZON,
                     limit_fraction=LIMIT_BRAKING_FRACTION, rank_tol=RANK_TOL,
                     fixed_tol=FIXED_TOL, refresh=REFRESH,
                     gov_horizon=GOVERNOR_HORIZON, gov_step=GOVERNOR_STEP, obs_max_dt=MAX_DT,
                     obs_max_corr=MAX_CORRECTION, obs_smooth=SMOOTHING,
                     brake_weight=BRAKE_SLACK_WEIGHT, equality_weight=EQUALITY_WEIGHT,
                     tol_p=tol.position, tol_v=tol.velocity, goal_tol=tol.position,
                     eq_share=EQUALITY_SHARE,
                     fast=1, brake_hold=ctl.brake_hold)
        spec = CSpec(s=s, n_modes=nm, fns=ctypes.addressof(fns), modes=ctypes.addressof(sigmas),
                    neighbours=self._arr(neighbours, np.uint8), box_table=self._arr(box),
                    accel=self._arr(b.accel), accel_ns=self._arr(ctl.null_space.accel),
                    robot=self._arr(ctl.target_block.robot_float),
                    wrap=self._arr(ctl.target_block.wrap_float), max_rows=max_rows)
        self._goal_modes = frozenset(graph.goal)
        lib = compiled.constraints
        eqs = [np.full(lib.constraints[c].rows, lib.constraints[c].equality)
               for c in lib.goal_region]
        goal_eq = np.concatenate(eqs) if eqs else np.zeros(0, bool)
        if len(goal_eq):
            goal = CFn * 1
            g = goal(self._fn(compiled.library["goal_region"]))
            self._keep.append(g)
            spec.goal = ctypes.addressof(g)
            spec.goal_eq = self._arr(goal_eq, np.uint8)
            spec.goal_rows = len(goal_eq)
            spec.max_rows = max(spec.max_rows, len(goal_eq))
        if coll is not None:
            self._geometry(spec, coll)
        return spec

    def _geometry(self, spec: CSpec, coll) -> None:
        model = coll.model
        nj = model.njoints
        parent = np.array(model.parents, dtype=np.int32)
        coord, prismatic = np.full(nj, -1, np.int32), np.zeros(nj, np.int32)
        axis, place = np.zeros((nj, 3)), np.zeros((nj, 12))
        for j in range(1, nj):
            jm = model.joints[j]
            name = jm.shortname().removeprefix("JointModel")
            if jm.nq != 1 or jm.nv != 1:
                raise NativeUnavailable(f"joint {model.names[j]}: {name} has {jm.nq} coordinates")
            if name in ("RX", "RY", "RZ", "PX", "PY", "PZ"):
                axis[j] = _AXES[name[1]]
                prismatic[j] = name[0] == "P"
            elif name in ("RevoluteUnaligned", "PrismaticUnaligned"):
                axis[j] = np.asarray(jm.extract().axis).reshape(3)
                prismatic[j] = name.startswith("Prismatic")
            else:
                raise NativeUnavailable(f"joint {model.names[j]}: {name} is not supported")
            coord[j] = jm.idx_q
            place[j] = _se3(model.jointPlacements[j])
        spec.chain = CChain(nj=nj, parent=self._arr(parent, np.int32),
                           coord=self._arr(coord, np.int32),
                           prismatic=self._arr(prismatic, np.int32), axis=self._arr(axis),
                           placement=self._arr(place))
        objs = coll.geometry.geometryObjects
        ng = len(objs)
        kinds, params, swept = np.zeros(ng, np.int32), np.zeros((ng, 4)), np.zeros(ng)
        for g, go in enumerate(objs):
            kinds[g], params[g] = _shape(go.geometry)
            swept[g] = go.geometry.getSweptSphereRadius()
        self.frames = sorted(set(coll._motions))
        index = {f: i for i, f in enumerate(self.frames)}
        frame, local = np.full(ng, -1, np.int32), np.zeros((ng, 12))
        for g, (f, loc) in coll._moving_local.items():
            frame[g], local[g] = index[f], _se3(loc)
        spec.has_geometry = 1
        spec.ng, spec.npairs = ng, len(coll._pair_a)
        spec.geo_joint = self._arr([go.parentJoint for go in objs], np.int32)
        spec.geo_place = self._arr(np.array([_se3(go.placement) for go in objs]).reshape(ng, 12))
        spec.geo_local = self._arr(local)
        spec.geo_center = self._arr(np.array([c for c, _r in coll._spheres]).reshape(ng, 3))
        spec.geo_frame = self._arr(frame, np.int32)
        spec.pair_a = self._arr(coll._pair_a, np.int32)
        spec.pair_b = self._arr(coll._pair_b, np.int32)
        spec.shape_kind, spec.shape_param = self._arr(kinds, np.int32), self._arr(params)
        spec.shape_swept = self._arr(swept)
        spec.max_pairs = max([len(mp.pair_ids) for mp in coll.modes] + [1])
        spec.max_geoms = max([len(mp.geoms) for mp in coll.modes] + [1])
        spec.max_slots = max([len(mp.joints) + 1 for mp in coll.modes] + [1])
        self._motions = [coll._motions[f] for f in self.frames]

    # -- calls --------------------------------------------------------------------------------
    def reset(self) -> None:
        """``Controller.reset`` for the core's own carried state."""
        self._alive()
        self.lib.rd_core_reset(self._core)

    def plan(self, mode: int, target: Target) -> tuple[CPlan, tuple]:
        """The ``rd_plan`` of (σ, target) and the arrays it points into (cached per mode and
        target object; the entry keeps the target, so its id stays its own)."""
        key = (mode, id(target))
        hit = self._plans.get(key)
        if hit is not None and hit[0] is target:
            return hit[1], hit[2]
        if len(self._plans) > 4096:
            self._plans.clear()
        plan, keep = self._make_plan(mode, target)
        self._plans[key] = (target, plan, keep)
        return plan, keep

    def _make_plan(self, mode: int, target: Target) -> tuple[CPlan, tuple]:
        p = self.controller.plan(mode, target)
        q_t = np.ascontiguousarray(target.q, dtype=float) if isinstance(target, ConfigTarget) \
            else np.zeros(0)
        t_eq = np.ascontiguousarray(p.t_eq, dtype=np.int32)
        t_in = np.ascontiguousarray(p.t_ineq, dtype=np.int32)
        switch = target.mode if isinstance(target, ModeTarget) else -1
        plan = CPlan(target=-1 if p.target is None else p.target, config=int(p.config),
                    q_t=q_t.ctypes.data if q_t.size else 0,
                    n_teq=len(t_eq) if p.target is not None else 0,
                    t_eq=t_eq.ctypes.data if t_eq.size else 0, n_tin=p.k,
                    t_in=t_in.ctypes.data if t_in.size else 0, switch_to=switch)
        return plan, (q_t, t_eq, t_in)

    def flats(self, t: float, steps: int, dt: float) -> np.ndarray | None:
        """(steps, F·24) moving-frame motions at each step's t: t, t + dt, … summed in
        order, as the C loop advances t; one mapped CasADi call per frame."""
        if not self._motions:
            return None
        ts = np.add.accumulate(np.concatenate(([t], np.full(max(steps - 1, 0), dt))))
        out = np.empty((steps, 24 * len(self._motions)))
        for i in range(len(self._motions)):
            out[:, 24 * i:24 * (i + 1)] = self._mapped(i, steps)(ts[None, :]).full().T
        return out

    def _mapped(self, frame: int, steps: int):
        """Frame ``frame``'s flat motion function mapped over ``steps`` times (cached)."""
        f = self._maps.get((frame, steps))
        if f is None:
            f = self._maps[(frame, steps)] = self._motions[frame]._flat[0].map(steps)
        return f

    def simulate(self, state, target: Target, steps: int, *, check_goal: bool = False,
                 record: np.ndarray | None = None) -> CEvents:
        """Up to ``steps`` controller steps of ``target`` from ``state`` (a ``sim.State``,
        updated in place); stops at a mode switch or (``check_goal``) the goal."""
        self._alive()
        # fresh arrays, as the Python simulator makes each step: an array the caller holds
        # (a start configuration) is never changed in place
        state.q = np.array(state.q, dtype=float)
        state.qd = np.array(state.qd, dtype=float)
        plan, _keep = self.plan(state.mode, target)
        flats = self.flats(state.t, steps, self.controller.dt)
        self._mode.value = state.mode
        self._t.value = state.t
        ev = self._events
        rc = self.lib.rd_core_simulate(
            self._core, ctypes.byref(self._mode), ctypes.byref(plan), state.q.ctypes.data,
            state.qd.ctypes.data, ctypes.byref(self._t), steps, int(check_goal),
            flats.ctypes.data if flats is not None else None,
            flats.shape[1] if flats is not None else 0,
            record.ctypes.data if record is not None else None, ctypes.byref(ev))
        if rc:
            raise RuntimeError("native core: a generated function or coal failed")
        state.mode = self._mode.value
        state.t = self._t.value
        return ev

    def step(self, mode: int, target: Target, q: np.ndarray, qd: np.ndarray, t: float
             ) -> tuple[np.ndarray, CEvents]:
        """One controller step without integration: (q̈, events of the step)."""
        self._alive()
        plan, _keep = self.plan(mode, target)
        flats = self.flats(t, 1, self.controller.dt)
        q = np.ascontiguousarray(q, dtype=float)
        qd = np.ascontiguousarray(qd, dtype=float)
        rc = self.lib.rd_core_step(self._core, mode, ctypes.byref(plan), q.ctypes.data,
                                   qd.ctypes.data, float(t),
                                   flats.ctypes.data if flats is not None else None,
                                   self._qdd.ctypes.data, ctypes.byref(self._events))
        if rc:
            raise RuntimeError("native core: a generated function or coal failed")
        return self._qdd.copy(), self._events

    def exact_reference(self, on: bool = True) -> None:
        """Make the core's steps those of the Python controller to rounding: without the
        shortcuts of ``csrc/step.c``: the box bound of the broad phase
        (``tight_broad_phase``: it skips coal queries whose rows would be dropped anyway, but
        leaves those pairs' cached GJK guesses older, so their later distances differ within
        GJK's tolerance) and the low-rank products with the projector (other rounding)."""
        self.lib.rd_core_set_fast(self._core, int(not on))

    def last_qp(self) -> dict[str, np.ndarray] | None:
        """The main QP of the last step as the core built it (``stack_qp``), in the
        ``qp.problem.QP`` layout: H, g, A, b (equalities), C, u (inequalities), lb, ub on x;
        None before the first step. For inspection and the tests that hold the blocks of
        ``csrc/step.c`` to those of ``control/blocks``."""
        self._alive()
        dims = np.zeros(3, dtype=np.int32)
        if self.lib.rd_core_last_qp(self._core, dims.ctypes.data, None, None, None, None,
                                    None):
            return None
        n, me, mi = (int(x) for x in dims)
        h, f = np.zeros((n, n)), np.zeros(n)
        a, bl, bu = np.zeros((me + mi, n)), np.zeros(n + me + mi), np.zeros(n + me + mi)
        self.lib.rd_core_last_qp(self._core, dims.ctypes.data, h.ctypes.data, f.ctypes.data,
                                 a.ctypes.data, bl.ctypes.data, bu.ctypes.data)
        return {"H": h, "g": f, "C": a[:mi], "u": bu[n:n + mi], "A": a[mi:],
                "b": bu[n + mi:], "lb": bl[:n], "ub": bu[:n]}

    def last_qdd(self) -> np.ndarray:
        """q̈ of the last step (a copy)."""
        self._alive()
        self.lib.rd_core_last_qdd(self._core, self._qdd.ctypes.data)
        return self._qdd.copy()

    def _alive(self) -> None:
        if not self._core:
            raise RuntimeError("this native core is closed (its controller's world changed: "
                               "take Controller.native_core() again)")

    def close(self) -> None:
        if self._core:
            self.lib.rd_core_free(self._core)
            self._core = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass
