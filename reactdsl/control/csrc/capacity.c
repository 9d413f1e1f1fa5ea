/* Braking capacity over the constrained motion (capacity.py, NullSpace.capacity). */
#include "rd.h"

/* The capacity from the three projected candidates y (3 x n): the best js . y / max|y|
   (a candidate with max|y| <= 1e-12 is skipped), or the box's `free` when the row is fixed
   (then *fixed = 1 where fixed is given). */
static double best_candidate(int n, const double *js, const double *y, double free,
                             double fixed_tol, unsigned char *fixed) {
    double best = 0.0;
    for (int c = 0; c < 3; ++c) {
        const double *yc = y + (long)n * c;
        double reach = 0.0, value = 0.0;
        for (int i = 0; i < n; ++i) {
            reach = rd_mx(reach, fabs(yc[i]));
            value += js[i] * yc[i];
        }
        if (reach > 1e-12) best = rd_mx(best, value / reach);
    }
    int moves = best > fixed_tol * free;
    if (fixed) *fixed = (unsigned char)!moves;
    return moves ? best : free;
}

/* w = sign(x) with the dead zone of capacity.dead_zone_sign: 0 where |x_i| <= SIGN_TOL
   max|x| (zero but for rounding). */
static void dead_zone_sign(int n, const double *x, double *w) {
    double big = 0.0;
    for (int i = 0; i < n; ++i) big = rd_mx(big, fabs(x[i]));
    double cut = 1e-12 * big;
    for (int i = 0; i < n; ++i) w[i] = fabs(x[i]) > cut ? (x[i] > 0 ? 1.0 : -1.0) : 0.0;
}

/* rows: K x n, accel: n, P: n x n (symmetric), work: 8n. For each row j, with
   js = j o a: free = sum |js_i|; best = max over w in {sign(js), sign(P js), P js} of
   js . y / max|y|, y = P w (skipped when max|y| <= 1e-12); out = best if best >
   fixed_tol * free, else free (the row is fixed by the equalities: fixed[k] = 1 where
   fixed is not NULL).

   The products with P are taken column by column (y += P[:, l] w_l, P symmetric: row l),
   which sums each y_i in the same order as the row-times-vector form (so the same bits)
   while the inner loop runs over contiguous memory; the three candidates share one pass. */
void rd_capacity(int K, int n, const double *rows, const double *accel, const double *P,
                 double fixed_tol, double *work, double *out, unsigned char *fixed) {
    double *js = work, *pj = work + n, *w = work + 2 * n;   /* w: 3 candidates x n */
    double *y = work + 5 * n;                                /* y: 3 products x n */
    for (int k = 0; k < K; ++k) {
        const double *row = rows + (long)n * k;
        double free = 0.0;
        for (int i = 0; i < n; ++i) {
            js[i] = row[i] * accel[i];
            free += fabs(row[i]) * accel[i];
            pj[i] = 0.0;
        }
        for (int l = 0; l < n; ++l) {
            const double *Pl = P + (long)n * l;
            double x = js[l];
            for (int i = 0; i < n; ++i) pj[i] += Pl[i] * x;
        }
        dead_zone_sign(n, js, w);
        dead_zone_sign(n, pj, w + n);
        for (int l = 0; l < n; ++l) w[2 * n + l] = pj[l];
        for (int i = 0; i < 3 * n; ++i) y[i] = 0.0;
        for (int l = 0; l < n; ++l) {
            const double *Pl = P + (long)n * l;
            double w0 = w[l], w1 = w[n + l], w2 = w[2 * n + l];
            double *y0 = y, *y1 = y + n, *y2 = y + 2 * n;
            for (int i = 0; i < n; ++i) {
                y0[i] += Pl[i] * w0;
                y1[i] += Pl[i] * w1;
                y2[i] += Pl[i] * w2;
            }
        }
        out[k] = best_candidate(n, js, y, free, fixed_tol, fixed ? fixed + k : NULL);
    }
}

/* y = P w with P = I - V'V (r > 0: V r x n orthonormal rows, 2 n r products instead of
   n^2) or P = N'N (r < 0: N -r x n orthonormal rows spanning the null space). */
static void project(int n, int r, const double *V, const double *w, double *y) {
    int null = r < 0, k = null ? -r : r;
    for (int i = 0; i < n; ++i) y[i] = null ? 0.0 : w[i];
    for (int b = 0; b < k; ++b) {
        const double *v = V + (long)n * b;
        double s = 0.0;
        for (int i = 0; i < n; ++i) s += v[i] * w[i];
        if (null)
            for (int i = 0; i < n; ++i) y[i] += s * v[i];
        else
            for (int i = 0; i < n; ++i) y[i] -= s * v[i];
    }
}

/* project for two vectors at once (ya = P wa, yb = P wb): the same sums in the same order
   as two calls, with the two dot products interleaved (one pass over V). */
static void project2(int n, int r, const double *V, const double *wa, const double *wb,
                     double *ya, double *yb) {
    int null = r < 0, k = null ? -r : r;
    for (int i = 0; i < n; ++i) {
        ya[i] = null ? 0.0 : wa[i];
        yb[i] = null ? 0.0 : wb[i];
    }
    for (int b = 0; b < k; ++b) {
        const double *v = V + (long)n * b;
        double sa = 0.0, sb = 0.0;
        for (int i = 0; i < n; ++i) {
            sa += v[i] * wa[i];
            sb += v[i] * wb[i];
        }
        if (null)
            for (int i = 0; i < n; ++i) { ya[i] += sa * v[i]; yb[i] += sb * v[i]; }
        else
            for (int i = 0; i < n; ++i) { ya[i] -= sa * v[i]; yb[i] -= sb * v[i]; }
    }
}

/* rd_capacity with the projector in a low-rank form (project: r > 0 the row space V,
   r < 0 a null-space basis; the same candidates and formulas, other rounding). The third
   candidate's product P (P js) is P js itself (P is a projector: P^2 = P), so it is not
   formed again. work: 8n.

   With `act` (the collision rows' activation data), a row that rd_select would drop even
   with the third candidate's value as its capacity gets that value and skips the other two
   products: the capacity is the best candidate (or the larger box value), so it is at least
   that value, a larger capacity gives a larger design deceleration and a shorter braking
   distance, and rd_select drops the row with either (every operation of the test is
   monotonic in correctly rounded arithmetic). The kept rows and their capacities are those
   of the full computation. */
void rd_capacity_lowrank(int K, int n, int r, const double *rows, const double *accel,
                         const double *V, double fixed_tol, double *work, double *out,
                         const rd_activation *act, unsigned char *fixed) {
    double *js = work, *pj = work + n, *w = work + 2 * n, *y = work + 5 * n;
    for (int k = 0; k < K; ++k) {
        const double *row = rows + (long)n * k;
        double free = 0.0;
        for (int i = 0; i < n; ++i) {
            js[i] = row[i] * accel[i];
            free += fabs(row[i]) * accel[i];
        }
        project(n, r, V, js, pj);
        if (act) {
            double reach = 0.0, value = 0.0;
            for (int i = 0; i < n; ++i) {
                reach = rd_mx(reach, fabs(pj[i]));
                value += js[i] * pj[i];
            }
            double lower = reach > 1e-12 ? rd_mx(0.0, value / reach) : 0.0;
            double a = rd_mx(act->fraction * lower, act->min_braking);
            if (!rd_row_active(act->d[k], act->dd[k], a, act->margin, act->zone,
                               act->horizon)) {
                out[k] = lower;
                if (fixed) fixed[k] = 0;
                continue;
            }
        }
        dead_zone_sign(n, js, w);
        dead_zone_sign(n, pj, w + n);
        project2(n, r, V, w, w + n, y, y + n);
        memcpy(y + 2 * n, pj, sizeof(double) * n);
        out[k] = best_candidate(n, js, y, free, fixed_tol, fixed ? fixed + k : NULL);
    }
}
