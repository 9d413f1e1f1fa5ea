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

Build: the source below is compiled with the project's C compiler (``codegen.Compiler``,
``$CC`` or gcc) at ``-O2`` into ``<cache root>/native/<sha256>/`` (the same cache root as the
task libraries; the key covers the source, the compiler's version and the flags), written
under a temporary name and renamed into place, so concurrent first uses are safe.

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

SOURCE = r"""
#include <math.h>
#include <string.h>

#define RD_VERSION 3
int rd_version(void) { return RD_VERSION; }

/* np.maximum / np.minimum: NaN if either is NaN */
static double mx(double a, double b) { return (a > b || a != a) ? a : b; }
static double mn(double a, double b) { return (a < b || a != a) ? a : b; }

static void cross(const double *a, const double *b, double *out) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static double dot3(const double *a, const double *b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* ---- box bounds (limits.py, AccelerationBounds.box) ------------------------------ */

/* braking_barrier with the constant parts given: two_a = 2a, delta = a tau^2/2,
   root0 = sqrt(2 a delta) */
static double barrier(double e, double ed, double two_a, double delta, double root0,
                      double a, double tau) {
    double root = sqrt(two_a * (mx(e, 0.0) + delta));
    int pos = e >= 0.0;
    double phi = pos ? root - root0 : e / tau;
    double dphi = pos ? a / root : 1.0 / tau;
    return (ed + phi) / -tau - dphi * ed;
}

/* k: n rows of [upper, -lower, bounded, 2a, delta, root0, a, velocity, accel] */
void rd_box(int n, const double *q, const double *qd, const double *k, double tau,
            double *lb, double *ub) {
    for (int i = 0; i < n; ++i) {
        const double *c = k + 9 * i;
        double eu = -q[i] + c[0], edu = -qd[i];
        double el = q[i] + c[1], edl = qd[i];
        double ru = barrier(eu, edu, c[3], c[4], c[5], c[6], tau);
        double rl = barrier(el, edl, c[3], c[4], c[5], c[6], tau);
        double lu = mx(mx(-c[8], (edu + c[7]) / -tau), c[2] != 0.0 ? ru : -INFINITY);
        double ll = mx(mx(-c[8], (edl + c[7]) / -tau), c[2] != 0.0 ? rl : -INFINITY);
        double u = -lu, l = ll;
        if (l > u) {
            double mid = mn(mx(0.5 * (l + u), -c[8]), c[8]);
            l = mid;
            u = mid;
        }
        lb[i] = l;
        ub[i] = u;
    }
}

/* ---- collision rows (collision.py, CollisionRows.rows) --------------------------- */

typedef struct {
    int P, G, S, nv, ng;        /* pairs, geometries, joint slots (1 + J), dofs, all geoms */
    const int *slot_joint;      /* S: pinocchio joint of each slot (slot 0: universe) */
    const int *geo_slot;        /* G: slot of each geometry's joint */
    const double *local_center; /* G x 3: sphere centre in its joint's frame */
    const double *radius;       /* G */
    const int *ia, *ib;         /* P: geometry (mode slot) a, b of each pair */
    const double *radius_sum;   /* P */
    const int *geo_a, *geo_b;   /* P: geometry index a, b (GeometryModel) */
    const int *pair_ids;        /* P: index into collisionPairs / distanceResults */
    const int *slot_a, *slot_b; /* P: joint slot of a, b */
    const double *curv_a, *curv_b; /* P: curvature radius of a, b */
    const double *mask;         /* S x nv: support mask of each slot */
} rd_mode;

typedef struct {
    const double *placements;   /* njoints x 12: oMi, [R column-major, t] */
    const double *J, *dJ;       /* 6 x nv, column-major (pinocchio's data.J, data.dJ) */
    const double *results;      /* distanceResults: [d, n, p1, p2] every `stride` doubles */
    long stride;
    double *vs;                 /* S_max x 12: work, V and A of each slot */
    double *centers, *vel, *wr; /* G_max x 3, G_max x 3, G_max: work */
    unsigned char *active;      /* ng x ng: collision map for setActiveCollisionPairs */
} rd_world;

/* V_s = J (mask_s o qd), A_s = dJ (mask_s o qd) for every slot */
static void slot_motion(const rd_mode *m, const rd_world *w, const double *qd) {
    int nv = m->nv;
    for (int s = 0; s < m->S; ++s) {
        double *v = w->vs + 12 * s;
        const double *mk = m->mask + (long)nv * s;
        for (int r = 0; r < 12; ++r) v[r] = 0.0;
        for (int j = 0; j < nv; ++j) {
            double sq = mk[j] * qd[j];
            if (sq == 0.0) continue;
            const double *cj = w->J + 6 * j, *dj = w->dJ + 6 * j;
            for (int r = 0; r < 6; ++r) {
                v[r] += cj[r] * sq;
                v[6 + r] += dj[r] * sq;
            }
        }
    }
}

/* Broad phase. Writes act (P), speed (P) and the candidates (mode pair indices, ascending)
   into near; sets their entries of the collision map. braking <= 0: no speed term.
   Moving obstacles: nm slots `mslot` whose centre, velocity and |omega| (7 numbers each,
   `mcv`) replace the joint-based ones. Returns the number of candidates. */
int rd_broad(const rd_mode *m, const rd_world *w, const double *qd, double D,
             double braking, double horizon, int nm, const int *mslot, const double *mcv,
             double *act, double *speed, int *near) {
    slot_motion(m, w, qd);
    for (int g = 0; g < m->G; ++g) {
        int s = m->geo_slot[g];
        const double *lc = m->local_center + 3 * g;
        double *c = w->centers + 3 * g;
        if (s == 0) {
            c[0] = lc[0]; c[1] = lc[1]; c[2] = lc[2];
        } else {
            const double *T = w->placements + 12 * m->slot_joint[s];
            for (int r = 0; r < 3; ++r)
                c[r] = T[r] * lc[0] + T[3 + r] * lc[1] + T[6 + r] * lc[2] + T[9 + r];
        }
        const double *V = w->vs + 12 * s;
        double wx[3];
        cross(V + 3, c, wx);
        double *v = w->vel + 3 * g;
        v[0] = V[0] + wx[0]; v[1] = V[1] + wx[1]; v[2] = V[2] + wx[2];
        w->wr[g] = sqrt(dot3(V + 3, V + 3)) * m->radius[g];
    }
    for (int i = 0; i < nm; ++i) {
        int g = mslot[i];
        const double *src = mcv + 7 * i;
        memcpy(w->centers + 3 * g, src, 3 * sizeof(double));
        memcpy(w->vel + 3 * g, src + 3, 3 * sizeof(double));
        w->wr[g] = src[6] * m->radius[g];
    }
    memset(w->active, 0, (size_t)m->ng * m->ng);
    int count = 0;
    for (int p = 0; p < m->P; ++p) {
        const double *ca = w->centers + 3 * m->ia[p], *cb = w->centers + 3 * m->ib[p];
        double dc[3] = {ca[0] - cb[0], ca[1] - cb[1], ca[2] - cb[2]};
        double lower = sqrt(dot3(dc, dc)) - m->radius_sum[p];
        double s = 0.0, a = D;
        if (braking > 0.0) {
            const double *va = w->vel + 3 * m->ia[p], *vb = w->vel + 3 * m->ib[p];
            double dv[3] = {va[0] - vb[0], va[1] - vb[1], va[2] - vb[2]};
            s = sqrt(dot3(dv, dv)) + w->wr[m->ia[p]] + w->wr[m->ib[p]];
            a = D + s * (s / (2.0 * braking) + horizon);
        }
        speed[p] = s;
        act[p] = a;
        if (lower < a) {
            near[count++] = p;
            w->active[(long)m->geo_a[p] * m->ng + m->geo_b[p]] = 1;
        }
    }
    return count;
}

/* Rows of the candidates whose exact distance (distanceResults, after computeDistances)
   is below their activation distance: hit (mode pair index), d, J_d (K x nv), d-dot,
   drift, the witness points xa, xb (K x 3) and the normals n (K x 3, from b to a).
   Returns K, or -1 when a normal is not a unit vector (the caller falls back). */
int rd_witness(const rd_mode *m, const rd_world *w, const double *qd, int count,
               const int *near, const double *act, int *hit, double *d, double *rows,
               double *dd, double *drift, double *xa, double *xb, double *nrm) {
    int nv = m->nv, k = 0;
    for (int c = 0; c < count; ++c) {
        int p = near[c];
        const double *r = w->results + w->stride * m->pair_ids[p];
        if (!(r[0] < act[p])) continue;
        double nn = dot3(r + 1, r + 1);
        if (!(fabs(nn - 1.0) < 1e-6)) return -1;
        double n[3] = {-r[1], -r[2], -r[3]};
        double *row = rows + (long)nv * k;
        double acc[2], slide[2];
        for (int side = 0; side < 2; ++side) {
            int s = side ? m->slot_b[p] : m->slot_a[p];
            const double *x = r + (side ? 7 : 4);
            const double *V = w->vs + 12 * s, *om = V + 3, *A = V + 6;
            const double *mk = m->mask + (long)nv * s;
            double f[6], wx[3], vx[3], wv[3], c3[3];
            f[0] = n[0]; f[1] = n[1]; f[2] = n[2];
            cross(x, n, f + 3);
            for (int j = 0; j < nv; ++j) {
                const double *cj = w->J + 6 * j;
                double v = (f[0] * cj[0] + f[1] * cj[1] + f[2] * cj[2] + f[3] * cj[3]
                            + f[4] * cj[4] + f[5] * cj[5]) * mk[j];
                row[j] = side ? row[j] - v : v;
            }
            cross(om, x, wx);
            vx[0] = V[0] + wx[0]; vx[1] = V[1] + wx[1]; vx[2] = V[2] + wx[2];
            cross(om, vx, wv);
            acc[side] = (f[0] * A[0] + f[1] * A[1] + f[2] * A[2] + f[3] * A[3] + f[4] * A[4]
                         + f[5] * A[5]) + dot3(n, wv);
            cross(om, n, c3);
            slide[side] = (side ? m->curv_b[p] : m->curv_a[p]) * dot3(c3, c3);
        }
        double dr = acc[0] - acc[1];
        dr -= slide[0] + slide[1];
        double v = 0.0;
        for (int j = 0; j < nv; ++j) v += row[j] * qd[j];
        hit[k] = p;
        d[k] = r[0];
        dd[k] = v;
        drift[k] = dr;
        memcpy(xa + 3 * k, r + 4, 3 * sizeof(double));
        memcpy(xb + 3 * k, r + 7, 3 * sizeof(double));
        memcpy(nrm + 3 * k, n, 3 * sizeof(double));
        ++k;
    }
    return k;
}

/* ---- collision barrier (barrier.py, BrakingBarrier.select / .rhs) ---------------- */

/* a_k = max(fraction sum_i |jd_ki| accel_i, min_braking); row k is kept when
   d_k - margin < zone + v (v / (2 a_k) + horizon), v = max(-dd_k, 0). Writes the kept
   indices (ascending) and their a_k; returns how many. */
int rd_select(int K, int nv, const double *d, const double *jd, const double *dd,
              const double *accel, const double *cap, double margin, double zone,
              double fraction, double min_braking, double horizon, int *keep,
              double *a_out) {
    int n = 0;
    for (int k = 0; k < K; ++k) {
        const double *row = jd + (long)nv * k;
        double s = 0.0;
        if (cap) s = cap[k];
        else for (int i = 0; i < nv; ++i) s += fabs(row[i]) * accel[i];
        double a = mx(fraction * s, min_braking);
        double v = mx(-dd[k], 0.0);
        if (d[k] - margin < zone + v * (v / (2.0 * a) + horizon)) {
            keep[n] = k;
            a_out[n] = a;
            ++n;
        }
    }
    return n;
}

/* The collision rows' right-hand side drift - need (QP row -jd qdd <= drift - need):
   need = min(r, cap - reserve |cap|), r the braking barrier (barrier.braking_barrier with
   e = d - margin, de = dd, a_k), cap = min(sum_i max(jd_i lb_i, jd_i ub_i), limit_k) + drift
   (limit: NULL, or the capacities over the constrained motion). */
void rd_rhs(int K, int nv, const double *d, const double *jd, const double *dd,
            const double *drift, const double *a, const double *lb, const double *ub,
            const double *limit, double margin, double tau, double tau2, double reserve,
            double *rhs) {
    for (int k = 0; k < K; ++k) {
        double e = d[k] - margin, ed = dd[k], ak = a[k];
        double delta = 0.5 * ak * tau2;
        double root = sqrt(2.0 * ak * (mx(e, 0.0) + delta));
        int pos = e >= 0.0;
        double phi = pos ? root - sqrt(2.0 * ak * delta) : e / tau;
        double dphi = pos ? ak / root : 1.0 / tau;
        double r = (ed + phi) / -tau - dphi * ed;
        const double *row = jd + (long)nv * k;
        double cap = 0.0;
        for (int i = 0; i < nv; ++i) cap += mx(row[i] * lb[i], row[i] * ub[i]);
        if (limit) cap = mn(cap, limit[k]);
        cap = cap + drift[k];
        double need = mn(r, cap - reserve * fabs(cap));
        rhs[k] = drift[k] - need;
    }
}

/* ---- capacity over the constrained motion (capacity.py, NullSpace.capacity) -------- */

/* rows: K x n, accel: n, P: n x n (symmetric), work: 3n. For each row j, with
   js = j o a: free = sum |js_i|; best = max over w in {sign(js), sign(P js), P js} of
   js . y / max|y|, y = P w (skipped when max|y| <= 1e-12); out = best if best >
   fixed_tol * free, else free. */
void rd_capacity(int K, int n, const double *rows, const double *accel, const double *P,
                 double fixed_tol, double *work, double *out) {
    double *js = work, *pj = work + n, *w = work + 2 * n;   /* w: 3 candidates x n */
    for (int k = 0; k < K; ++k) {
        const double *row = rows + (long)n * k;
        double free = 0.0;
        for (int i = 0; i < n; ++i) {
            js[i] = row[i] * accel[i];
            free += fabs(row[i]) * accel[i];
        }
        for (int i = 0; i < n; ++i) {
            double s = 0.0;
            const double *Pi = P + (long)n * i;
            for (int l = 0; l < n; ++l) s += Pi[l] * js[l];
            pj[i] = s;
        }
        for (int l = 0; l < n; ++l) {
            w[l] = js[l] > 0 ? 1.0 : (js[l] < 0 ? -1.0 : 0.0);
            w[n + l] = pj[l] > 0 ? 1.0 : (pj[l] < 0 ? -1.0 : 0.0);
            w[2 * n + l] = pj[l];
        }
        double best = 0.0;
        for (int c = 0; c < 3; ++c) {
            const double *wc = w + (long)n * c;
            double reach = 0.0, value = 0.0;
            for (int i = 0; i < n; ++i) {
                double s = 0.0;
                const double *Pi = P + (long)n * i;
                for (int l = 0; l < n; ++l) s += Pi[l] * wc[l];
                reach = mx(reach, fabs(s));
                value += js[i] * s;
            }
            if (reach > 1e-12) best = mx(best, value / reach);
        }
        out[k] = best > fixed_tol * free ? best : free;
    }
}
"""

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
        [SOURCE, *compiler.argv, compiler.version(), *compiler.flags]).encode()).hexdigest()
    folder = default_cache_root() / "native" / key[:32]
    lib = folder / "librdcontrol.so"
    if lib.is_file() and not fresh:
        return lib
    folder.mkdir(parents=True, exist_ok=True)
    tag = f"{os.getpid()}-{os.urandom(4).hex()}"
    src, tmp = folder / f".src-{tag}.c", folder / f".lib-{tag}.so"
    try:
        src.write_text(SOURCE)
        compiler.compile(src, tmp)
        os.replace(tmp, lib)           # atomic: a concurrent builder's copy is as good
    finally:
        src.unlink(missing_ok=True)
        tmp.unlink(missing_ok=True)
    return lib


def _load(path: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(path))
    lib.rd_version.restype = _I
    lib.rd_version.argtypes = []
    if lib.rd_version() != 3:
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
    lib.rd_capacity.argtypes = [_I, _I, _P, _P, _P, _D, _P, _P]
    return lib


class Mode(ctypes.Structure):
    """``rd_mode``: the constant arrays of one mode's collision pairs."""

    _fields_ = [("P", _I), ("G", _I), ("S", _I), ("nv", _I), ("ng", _I),
                ("slot_joint", _P), ("geo_slot", _P), ("local_center", _P), ("radius", _P),
                ("ia", _P), ("ib", _P), ("radius_sum", _P), ("geo_a", _P), ("geo_b", _P),
                ("pair_ids", _P), ("slot_a", _P), ("slot_b", _P), ("curv_a", _P),
                ("curv_b", _P), ("mask", _P)]


class World(ctypes.Structure):
    """``rd_world``: pinocchio's and coal's live arrays and the kernels' work buffers."""

    _fields_ = [("placements", _P), ("J", _P), ("dJ", _P), ("results", _P),
                ("stride", ctypes.c_long), ("vs", _P), ("centers", _P), ("vel", _P),
                ("wr", _P), ("active", _P)]
