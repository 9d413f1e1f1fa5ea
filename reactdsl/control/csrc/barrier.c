/* The collision barrier: active rows and their right-hand side (barrier.py). */
#include "rd.h"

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
        double a = rd_mx(fraction * s, min_braking);
        if (rd_row_active(d[k], dd[k], a, margin, zone, horizon)) {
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
        double root = sqrt(2.0 * ak * (rd_mx(e, 0.0) + delta));
        int pos = e >= 0.0;
        double phi = pos ? root - sqrt(2.0 * ak * delta) : e / tau;
        double dphi = pos ? ak / root : 1.0 / tau;
        double r = (ed + phi) / -tau - dphi * ed;
        const double *row = jd + (long)nv * k;
        double cap = 0.0;
        for (int i = 0; i < nv; ++i) cap += rd_mx(row[i] * lb[i], row[i] * ub[i]);
        if (limit) cap = rd_mn(cap, limit[k]);
        cap = cap + drift[k];
        double need = rd_mn(r, cap - reserve * fabs(cap));
        rhs[k] = drift[k] - need;
    }
}

