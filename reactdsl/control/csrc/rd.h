/* Shared declarations of reactdsl's controller kernels (one C function per piece of the
   controller's per-step math; the Python module of the same concept holds the numpy
   reference of each). IEEE double, no fast-math, no FMA contraction (-ffp-contract=off):
   elementwise results match numpy bit for bit; sums run left to right. */
#ifndef RD_H
#define RD_H

#include <math.h>
#include <string.h>

#define RD_VERSION 5

/* np.maximum / np.minimum: NaN if either is NaN */
static inline double rd_mx(double a, double b) { return (a > b || a != a) ? a : b; }
static inline double rd_mn(double a, double b) { return (a < b || a != a) ? a : b; }

/* rd_select's test (barrier.py, BrakingBarrier._active): a collision row at distance d with
   d-dot dd and design deceleration a is active when d - margin < zone + v (v / (2 a) +
   horizon), v = max(-dd, 0). */
static inline int rd_row_active(double d, double dd, double a, double margin, double zone,
                                double horizon) {
    double v = rd_mx(-dd, 0.0);
    return d - margin < zone + v * (v / (2.0 * a) + horizon);
}

static inline void rd_cross(const double *a, const double *b, double *out) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

static inline double rd_dot3(const double *a, const double *b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* barrier.braking_barrier with the constant parts given: two_a = 2a, delta = a tau^2/2,
   root0 = sqrt(2 a delta) */
static inline double rd_barrier(double e, double ed, double two_a, double delta,
                                double root0, double a, double tau) {
    double root = sqrt(two_a * (rd_mx(e, 0.0) + delta));
    int pos = e >= 0.0;
    double phi = pos ? root - root0 : e / tau;
    double dphi = pos ? a / root : 1.0 / tau;
    return (ed + phi) / -tau - dphi * ed;
}

/* The constant arrays of one mode's collision pairs (collision.py, _ModePairs). */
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
    const double *offset;       /* P: added to the distance (m): a touch pair's allowance */
} rd_mode;

/* Kinematics and distance results the collision kernels read, and their work buffers. */
typedef struct {
    const double *placements;   /* njoints x 12: oMi, [R column-major, t] */
    const double *J, *dJ;       /* 6 x nv, column-major (pinocchio's data.J, data.dJ) */
    const double *results;      /* distanceResults: [d, n, p1, p2] every `stride` doubles */
    long stride;
    double *vs;                 /* S_max x 12: work, V and A of each slot */
    double *centers, *vel, *wr; /* G_max x 3, G_max x 3, G_max: work */
    unsigned char *active;      /* ng x ng: collision map for setActiveCollisionPairs */
} rd_world;

int rd_version(void);
void rd_box(int n, const double *q, const double *qd, const double *k, double tau,
            double *lb, double *ub);
int rd_broad(const rd_mode *m, const rd_world *w, const double *qd, double D,
             double braking, double horizon, int nm, const int *mslot, const double *mcv,
             double *act, double *speed, int *near);
int rd_witness(const rd_mode *m, const rd_world *w, const double *qd, int count,
               const int *near, const double *act, int *hit, double *d, double *rows,
               double *dd, double *drift, double *xa, double *xb, double *nrm);
int rd_select(int K, int nv, const double *d, const double *jd, const double *dd,
              const double *accel, const double *cap, double margin, double zone,
              double fraction, double min_braking, double horizon, int *keep,
              double *a_out);
void rd_rhs(int K, int nv, const double *d, const double *jd, const double *dd,
            const double *drift, const double *a, const double *lb, const double *ub,
            const double *limit, double margin, double tau, double tau2, double reserve,
            double *rhs);
/* What rd_select tests, so that a capacity kernel can skip rows it proves inactive. */
typedef struct {
    const double *d, *dd;
    double margin, zone, fraction, min_braking, horizon;
} rd_activation;

/* fixed (K, or NULL): 1 where the equalities fix the row (capacity.NullSpace.capacity). */
void rd_capacity_lowrank(int K, int n, int r, const double *rows, const double *accel,
                         const double *V, double fixed_tol, double *work, double *out,
                         const rd_activation *act, unsigned char *fixed);
void rd_capacity(int K, int n, const double *rows, const double *accel, const double *P,
                 double fixed_tol, double *work, double *out, unsigned char *fixed);

#endif
