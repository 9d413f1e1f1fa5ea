/* Forward kinematics, world Jacobian columns and their time derivative for a tree of
   one-coordinate joints (native_core.py, Chain; the reference is pinocchio's
   computeJointJacobiansTimeVariation, which the collision rows of collision.py call).

   Every joint of an assembled world has one coordinate (world/assemble.py: revolute and
   prismatic joints, continuous joints as unbounded revolute ones, planar bases and free
   objects as chains of them). For joint j with parent p, placement X_j (in p's frame),
   unit axis a (in j's frame) and coordinate q_j:

       oM_j = oM_p X_j M(q_j),   M = rotation about a by q_j, or translation a q_j

   Its world column at the world origin, S_j = [v; w] (pinocchio's LOCAL_WORLD_ALIGNED
   convention at the origin, data.J): revolute w = R_j a, v = p_j x w; prismatic w = 0,
   v = R_j a. The spatial velocity of j is V_j = V_p + S_j qd_j and the time derivative
   of its column dS_j = V_j x S_j, with the motion cross product
   (v, w) x (v', w') = (w x v' + v x w', w x w') (pinocchio's data.dJ). */
#include "core.h"

/* R (column-major) of the rotation by angle th about the unit axis a (Rodrigues). */
static void axis_rotation(const double *a, double th, double *R) {
    double c = cos(th), s = sin(th), t = 1.0 - c;
    double x = a[0], y = a[1], z = a[2];
    R[0] = t * x * x + c;     R[3] = t * x * y - s * z; R[6] = t * x * z + s * y;
    R[1] = t * x * y + s * z; R[4] = t * y * y + c;     R[7] = t * y * z - s * x;
    R[2] = t * x * z - s * y; R[5] = t * y * z + s * x; R[8] = t * z * z + c;
}

/* C = A B for column-major 3 x 3 matrices */
static void mat_mul(const double *A, const double *B, double *C) {
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r)
            C[3 * c + r] = A[r] * B[3 * c] + A[3 + r] * B[3 * c + 1] + A[6 + r] * B[3 * c + 2];
}

static void mat_vec(const double *A, const double *x, double *y) {
    for (int r = 0; r < 3; ++r) y[r] = A[r] * x[0] + A[3 + r] * x[1] + A[6 + r] * x[2];
}

/* oMi (nj x 12), J and dJ (6 x nv, column-major), V (nj x 6 work: [v; w] of each joint) */
void rd_kinematics(const rd_chain *c, const double *q, const double *qd, int nv,
                   double *oMi, double *J, double *dJ, double *V) {
    memset(J, 0, sizeof(double) * 6 * (size_t)nv);
    memset(dJ, 0, sizeof(double) * 6 * (size_t)nv);
    double *o0 = oMi;
    for (int r = 0; r < 12; ++r) o0[r] = (r == 0 || r == 4 || r == 8) ? 1.0 : 0.0;
    for (int r = 0; r < 6; ++r) V[r] = 0.0;
    for (int j = 1; j < c->nj; ++j) {
        const double *P = oMi + 12 * c->parent[j], *X = c->placement + 12 * j;
        const double *a = c->axis + 3 * j;
        double R0[9], p0[3];
        mat_mul(P, X, R0);
        mat_vec(P, X + 9, p0);
        for (int r = 0; r < 3; ++r) p0[r] += P[9 + r];
        double *M = oMi + 12 * j;
        int i = c->coord[j];
        double qi = i >= 0 ? q[i] : 0.0, qdi = i >= 0 ? qd[i] : 0.0;
        double aw[3], S[6];
        mat_vec(R0, a, aw);
        if (c->prismatic[j]) {
            memcpy(M, R0, 9 * sizeof(double));
            for (int r = 0; r < 3; ++r) M[9 + r] = p0[r] + aw[r] * qi;
            S[0] = aw[0]; S[1] = aw[1]; S[2] = aw[2];
            S[3] = S[4] = S[5] = 0.0;
        } else {
            double Rq[9];
            axis_rotation(a, qi, Rq);
            mat_mul(R0, Rq, M);
            memcpy(M + 9, p0, 3 * sizeof(double));
            rd_cross(p0, aw, S);
            S[3] = aw[0]; S[4] = aw[1]; S[5] = aw[2];
        }
        const double *Vp = V + 6 * c->parent[j];
        double *Vj = V + 6 * j;
        for (int r = 0; r < 6; ++r) Vj[r] = Vp[r] + S[r] * qdi;
        if (i < 0) continue;
        memcpy(J + 6 * i, S, 6 * sizeof(double));
        double t1[3], t2[3];
        double *d = dJ + 6 * i;
        rd_cross(Vj + 3, S, t1);          /* w x v' */
        rd_cross(Vj, S + 3, t2);          /* v x w' */
        for (int r = 0; r < 3; ++r) d[r] = t1[r] + t2[r];
        rd_cross(Vj + 3, S + 3, d + 3);   /* w x w' */
    }
}
