/* Box bounds on qdd from the joint limits (limits.py, AccelerationBounds.box). */
#include "rd.h"

int rd_version(void) { return RD_VERSION; }

/* k: n rows of [upper, -lower, bounded, 2a, delta, root0, a, velocity, accel] */
void rd_box(int n, const double *q, const double *qd, const double *k, double tau,
            double *lb, double *ub) {
    for (int i = 0; i < n; ++i) {
        const double *c = k + 9 * i;
        double eu = -q[i] + c[0], edu = -qd[i];
        double el = q[i] + c[1], edl = qd[i];
        double ru = rd_barrier(eu, edu, c[3], c[4], c[5], c[6], tau);
        double rl = rd_barrier(el, edl, c[3], c[4], c[5], c[6], tau);
        double lu = rd_mx(rd_mx(-c[8], (edu + c[7]) / -tau), c[2] != 0.0 ? ru : -INFINITY);
        double ll = rd_mx(rd_mx(-c[8], (edl + c[7]) / -tau), c[2] != 0.0 ? rl : -INFINITY);
        double u = -lu, l = ll;
        if (l > u) {
            double mid = rd_mn(rd_mx(0.5 * (l + u), -c[8]), c[8]);
            l = mid;
            u = mid;
        }
        lb[i] = l;
        ub[i] = u;
    }
}

