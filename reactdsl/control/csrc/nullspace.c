/* The projector onto the null space of a mode's scaled equality rows (capacity.py,
   NullSpace.update): P = I - V_r V_r', V_r the right singular vectors of As = A diag(a)
   whose singular values exceed rank_tol * s_max.

   One-sided Jacobi (Hestenes) on the rows of As: plane rotations of row pairs until all
   rows are mutually orthogonal; the row norms are then the singular values and the
   normalised rows the right singular vectors (the same subspace numpy's SVD gives, to
   rounding, whenever the rank decision is not within rounding of rank_tol). */
#include "core.h"

#define SWEEPS 60

/* The sweeps: plane rotations of the m rows of U (row stride w) until their first n
   columns are mutually orthogonal; columns n..w-1 are rotated along (ns_update in step.c keeps
   the rotation there, for the pseudo-inverse). */
void rd_jacobi_rows(int m, int n, int w, double *U) {
    for (int sweep = 0; sweep < SWEEPS; ++sweep) {
        int rotated = 0;
        for (int i = 0; i < m - 1; ++i) {
            double *ri = U + (long)w * i;
            for (int k = i + 1; k < m; ++k) {
                double *rk = U + (long)w * k;
                double alpha = 0.0, beta = 0.0, gamma = 0.0;
                for (int j = 0; j < n; ++j) {
                    alpha += ri[j] * ri[j];
                    beta += rk[j] * rk[j];
                    gamma += ri[j] * rk[j];
                }
                if (gamma == 0.0 || fabs(gamma) <= 1e-15 * sqrt(alpha * beta)) continue;
                double zeta = (beta - alpha) / (2.0 * gamma);
                double t = (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                double c = 1.0 / sqrt(1.0 + t * t), s = c * t;
                for (int j = 0; j < w; ++j) {
                    double x = ri[j], y = rk[j];
                    ri[j] = c * x - s * y;
                    rk[j] = s * x + c * y;
                }
                rotated = 1;
            }
        }
        if (!rotated) break;
    }
}

/* P and V from the m rows of U (row stride w) after rd_jacobi_rows: their first n columns
   are s_i v_i'. Normalises those rows in place. Returns the rank kept. */
int rd_projector_rows(int m, int n, int w, double *U, double rank_tol, double *P, double *V) {
    double smax = 0.0;
    for (int i = 0; i < m; ++i) {
        double s = 0.0;
        const double *ri = U + (long)w * i;
        for (int j = 0; j < n; ++j) s += ri[j] * ri[j];
        s = sqrt(s);
        smax = rd_mx(smax, s);
    }
    for (int i = 0; i < n * n; ++i) P[i] = 0.0;
    for (int i = 0; i < n; ++i) P[(long)n * i + i] = 1.0;
    double floor = rank_tol * rd_mx(smax, 1e-300);
    int rank = 0;
    for (int i = 0; i < m; ++i) {
        double *ri = U + (long)w * i;
        double s = 0.0;
        for (int j = 0; j < n; ++j) s += ri[j] * ri[j];
        s = sqrt(s);
        if (!(s > floor)) continue;
        for (int j = 0; j < n; ++j) ri[j] /= s;
        if (V) memcpy(V + (long)n * rank, ri, sizeof(double) * n);
        ++rank;
        for (int a = 0; a < n; ++a)
            for (int b = 0; b < n; ++b) P[(long)n * a + b] -= ri[a] * ri[b];
    }
    return rank;
}

/* A: m x n row-major; work: m x n; V (NULL or m x n): the kept right singular vectors,
   one per row. Returns the rank kept. */
int rd_projector(int m, int n, const double *A, const double *accel, double rank_tol,
                 double *work, double *P, double *V) {
    double *U = work;
    for (int i = 0; i < m; ++i)
        for (int j = 0; j < n; ++j) U[(long)n * i + j] = A[(long)n * i + j] * accel[j];
    rd_jacobi_rows(m, n, n, U);
    return rd_projector_rows(m, n, n, U, rank_tol, P, V);
}

/* An orthonormal basis N (k x n rows, k = n - rank) of the range of the projector P (n x n,
   symmetric, idempotent): Gram-Schmidt on its columns, the largest residual first, so that
   P = N'N. Returns k (stops early at residuals below 1e-9). work: n. */
int rd_null_basis(int n, int k, const double *P, double *N, double *work) {
    int got = 0;
    for (int step = 0; step < k; ++step) {
        int best = -1;
        double best_norm = 0.0;
        for (int j = 0; j < n; ++j) {
            const double *col = P + (long)n * j;        /* P symmetric: row j = column j */
            for (int i = 0; i < n; ++i) work[i] = col[i];
            for (int b = 0; b < got; ++b) {
                const double *v = N + (long)n * b;
                double s = 0.0;
                for (int i = 0; i < n; ++i) s += v[i] * work[i];
                for (int i = 0; i < n; ++i) work[i] -= s * v[i];
            }
            double nn = 0.0;
            for (int i = 0; i < n; ++i) nn += work[i] * work[i];
            if (nn > best_norm) { best_norm = nn; best = j; }
        }
        if (best < 0 || best_norm < 1e-18) break;
        double *v = N + (long)n * got;
        const double *col = P + (long)n * best;
        for (int i = 0; i < n; ++i) v[i] = col[i];
        for (int b = 0; b < got; ++b) {
            const double *u = N + (long)n * b;
            double s = 0.0;
            for (int i = 0; i < n; ++i) s += u[i] * v[i];
            for (int i = 0; i < n; ++i) v[i] -= s * u[i];
        }
        double nrm = 0.0;
        for (int i = 0; i < n; ++i) nrm += v[i] * v[i];
        nrm = sqrt(nrm);
        for (int i = 0; i < n; ++i) v[i] /= nrm;
        ++got;
    }
    return got;
}
