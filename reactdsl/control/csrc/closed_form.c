/* Closed-form distance of a capsule and a box (both possibly with a swept-sphere radius),
   the most frequent pair of the controller's model (a link's fitted capsule against a
   door, a table, a wall); coal answers it with GJK. Used by distance.cpp in the core's
   fast mode; coal stays the reference (tests/control/test_native_core.py compares them).

   In the box's frame the capsule's segment is p(t) = a + t u, t in [0, 1]. The squared
   distance to the box core [-h, h] is f(t) = sum_i max(|p_i(t)| - h_i, 0)^2, convex and
   piecewise quadratic with breakpoints where p_i(t) = +-h_i; on each piece f is
   A t^2 + B t + C with the coordinates that lie outside, so its minimum is a clamped
   vertex. The witness points are p(t*) and its projection q onto the box core, moved out
   by the radii along n = (q - p) / |q - p|; the signed distance is |q - p| - r_c - r_b.
   Where the segment touches the box core (|q - p| below 1e-9) the penetration needs EPA:
   the caller asks coal. */
#include "rd.h"

static double sq_dist(const double *a, const double *u, const double *h, double t,
                      double *p, double *q) {
    double s = 0.0;
    for (int i = 0; i < 3; ++i) {
        p[i] = a[i] + t * u[i];
        q[i] = p[i] > h[i] ? h[i] : (p[i] < -h[i] ? -h[i] : p[i]);
        double e = p[i] - q[i];
        s += e * e;
    }
    return s;
}

/* Mc, Mb: world placements [R column-major, t] of the capsule (axis z, half length hl,
   radius rc) and the box (half sides h, swept radius rb). out: [d, n (first to second),
   point on the first, point on the second], the capsule first when capsule_first.
   Returns 0, or -1 when the segment touches the box core (use coal). */
int rd_capsule_box(const double *Mc, double rc, double hl, const double *Mb, const double *h,
                   double rb, int capsule_first, double *out) {
    double a_w[3], b_w[3], a[3], u[3], b[3];
    for (int i = 0; i < 3; ++i) {
        a_w[i] = Mc[9 + i] - hl * Mc[6 + i];
        b_w[i] = Mc[9 + i] + hl * Mc[6 + i];
    }
    for (int i = 0; i < 3; ++i) {        /* into the box frame: R' (x - t) */
        double da[3] = {a_w[0] - Mb[9], a_w[1] - Mb[10], a_w[2] - Mb[11]};
        double db[3] = {b_w[0] - Mb[9], b_w[1] - Mb[10], b_w[2] - Mb[11]};
        a[i] = rd_dot3(Mb + 3 * i, da);
        b[i] = rd_dot3(Mb + 3 * i, db);
    }
    for (int i = 0; i < 3; ++i) u[i] = b[i] - a[i];
    double ts[8];
    int nt = 0;
    ts[nt++] = 0.0;
    ts[nt++] = 1.0;
    for (int i = 0; i < 3; ++i) {
        if (u[i] == 0.0) continue;
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            double t = (sgn * h[i] - a[i]) / u[i];
            if (t > 0.0 && t < 1.0) ts[nt++] = t;
        }
    }
    for (int i = 1; i < nt; ++i)         /* insertion sort of <= 8 values */
        for (int j = i; j > 0 && ts[j - 1] > ts[j]; --j) {
            double x = ts[j]; ts[j] = ts[j - 1]; ts[j - 1] = x;
        }
    double best = INFINITY, best_t = 0.0, p[3], q[3];
    for (int k = 0; k + 1 < nt; ++k) {
        double t0 = ts[k], t1 = ts[k + 1];
        if (!(t1 > t0)) continue;
        double tm = 0.5 * (t0 + t1), A = 0.0, B = 0.0;
        for (int i = 0; i < 3; ++i) {
            double x = a[i] + tm * u[i];
            double bound = x > h[i] ? h[i] : (x < -h[i] ? -h[i] : NAN);
            if (bound != bound) continue;                /* inside on this axis */
            A += u[i] * u[i];
            B += 2.0 * u[i] * (a[i] - bound);
        }
        double t = A > 0.0 ? -B / (2.0 * A) : t0;
        t = t < t0 ? t0 : (t > t1 ? t1 : t);
        double f = sq_dist(a, u, h, t, p, q);
        if (f < best) { best = f; best_t = t; }
    }
    for (int k = 0; k < nt; ++k) {                       /* the breakpoints themselves */
        double f = sq_dist(a, u, h, ts[k], p, q);
        if (f < best) { best = f; best_t = ts[k]; }
    }
    sq_dist(a, u, h, best_t, p, q);
    double dist = sqrt(best);
    if (!(dist > 1e-9)) return -1;
    double n_l[3] = {(q[0] - p[0]) / dist, (q[1] - p[1]) / dist, (q[2] - p[2]) / dist};
    double pw[3], qw[3], nw[3];                          /* back to the world */
    for (int r = 0; r < 3; ++r) {
        pw[r] = Mb[r] * p[0] + Mb[3 + r] * p[1] + Mb[6 + r] * p[2] + Mb[9 + r];
        qw[r] = Mb[r] * q[0] + Mb[3 + r] * q[1] + Mb[6 + r] * q[2] + Mb[9 + r];
        nw[r] = Mb[r] * n_l[0] + Mb[3 + r] * n_l[1] + Mb[6 + r] * n_l[2];
    }
    double on_c[3], on_b[3];                              /* n points capsule -> box */
    for (int r = 0; r < 3; ++r) {
        on_c[r] = pw[r] + rc * nw[r];
        on_b[r] = qw[r] - rb * nw[r];
    }
    out[0] = dist - rc - rb;
    double sgn = capsule_first ? 1.0 : -1.0;
    for (int r = 0; r < 3; ++r) {
        out[1 + r] = sgn * nw[r];
        out[4 + r] = capsule_first ? on_c[r] : on_b[r];
        out[7 + r] = capsule_first ? on_b[r] : on_c[r];
    }
    return 0;
}
