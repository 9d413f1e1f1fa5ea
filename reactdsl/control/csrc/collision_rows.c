/* Collision rows: broad phase and witness-point rows (collision.py, CollisionRows.rows). */
#include "rd.h"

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
        rd_cross(V + 3, c, wx);
        double *v = w->vel + 3 * g;
        v[0] = V[0] + wx[0]; v[1] = V[1] + wx[1]; v[2] = V[2] + wx[2];
        w->wr[g] = sqrt(rd_dot3(V + 3, V + 3)) * m->radius[g];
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
        double lower = sqrt(rd_dot3(dc, dc)) - m->radius_sum[p];
        double s = 0.0, a = D;
        if (braking > 0.0) {
            const double *va = w->vel + 3 * m->ia[p], *vb = w->vel + 3 * m->ib[p];
            double dv[3] = {va[0] - vb[0], va[1] - vb[1], va[2] - vb[2]};
            s = sqrt(rd_dot3(dv, dv)) + w->wr[m->ia[p]] + w->wr[m->ib[p]];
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
        double dist = r[0] + m->offset[p];
        if (!(dist < act[p])) continue;
        double nn = rd_dot3(r + 1, r + 1);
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
            rd_cross(x, n, f + 3);
            for (int j = 0; j < nv; ++j) {
                const double *cj = w->J + 6 * j;
                double v = (f[0] * cj[0] + f[1] * cj[1] + f[2] * cj[2] + f[3] * cj[3]
                            + f[4] * cj[4] + f[5] * cj[5]) * mk[j];
                row[j] = side ? row[j] - v : v;
            }
            rd_cross(om, x, wx);
            vx[0] = V[0] + wx[0]; vx[1] = V[1] + wx[1]; vx[2] = V[2] + wx[2];
            rd_cross(om, vx, wv);
            acc[side] = (f[0] * A[0] + f[1] * A[1] + f[2] * A[2] + f[3] * A[3] + f[4] * A[4]
                         + f[5] * A[5]) + rd_dot3(n, wv);
            rd_cross(om, n, c3);
            slide[side] = (side ? m->curv_b[p] : m->curv_a[p]) * rd_dot3(c3, c3);
        }
        double dr = acc[0] - acc[1];
        dr -= slide[0] + slide[1];
        double v = 0.0;
        for (int j = 0; j < nv; ++j) v += row[j] * qd[j];
        hit[k] = p;
        d[k] = dist;
        dd[k] = v;
        drift[k] = dr;
        memcpy(xa + 3 * k, r + 4, 3 * sizeof(double));
        memcpy(xb + 3 * k, r + 7, 3 * sizeof(double));
        memcpy(nrm + 3 * k, n, 3 * sizeof(double));
        ++k;
    }
    return k;
}

