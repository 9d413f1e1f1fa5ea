/* One controller step (controller.py, Controller.step), as the row blocks of
   control/blocks/, one function each, adding rows or cost terms to the QP of x = [qdd, eps]:

   hard_rows          blocks/hard_rows.py          J qdd (= or <=) -Kp f - Kd fd - fdd0, the
                                                   braking barrier on position inequalities
   joint_box          blocks/joint_box.py          lb <= qdd <= ub (coupled capacities in a grasp)
   governor_rows      blocks/governor.py           2 dJ qdd <= -(fdd0 - (1 - beta) c)/tau
   collision_barrier  blocks/collision_barrier.py  -J_d qdd <= drift - need
   regularisation     blocks/regularisation.py     w_a|qdd|^2 + w_0|qdd + qd/tau|^2
   soft_target        blocks/target.py             least squares / slackened rows of sigma', k_q'
   stack_qp           blocks/stack.py              the QP's rows in the blocks' order
   brake              fallback.py                  braked, relaxed, clipped tiers

   The numbers follow the Python reference operation for operation where the order of
   floating-point operations is visible (elementwise work); dot products run left to right
   (numpy's BLAS may sum in another order: differences in the last bits). */
#include <math.h>
#include <stdlib.h>

#include "core.h"

static const double RD_TWO_PI = 6.283185307179586; /* 2 pi as numpy's 2 * np.pi */

/* ---- rows of a mode ------------------------------------------------------------------ */

/* Row-major [J; G] (rows x nq) and rhs [-Kp f - Kd fd - fdd0; -g/tau - gd0] of mode k at
   (q, qd, t); J and G come column-major from the generated function. */
static int mode_rows(rd_core *c, int k, const double *q, const double *qd, double t,
                     double *rows, double *rhs) {
    const rd_sigma *m = c->modes + k;
    rd_fn *f = c->fns + m->fn;
    if (rd_fn_eval(f, q, qd, t)) return -1;
    int n = c->s.nq, nf = m->nf, ng = m->ng;
    const double *F = f->dense[0], *Jc = f->dense[1], *Fd = f->dense[2], *F0 = f->dense[3];
    const double *G = f->dense[4], *Gc = f->dense[5], *G0 = f->dense[6];
    for (int i = 0; i < nf; ++i) {
        for (int j = 0; j < n; ++j) rows[(long)n * i + j] = Jc[(long)nf * j + i];
        rhs[i] = -c->s.kp * F[i] - c->s.kd * Fd[i] - F0[i];
    }
    for (int i = 0; i < ng; ++i) {
        for (int j = 0; j < n; ++j) rows[(long)n * (nf + i) + j] = Gc[(long)ng * j + i];
        rhs[nf + i] = -G[i] / c->s.tau - G0[i];
    }
    return 0;
}

/* ---- the null space of the equality rows (capacity.py) -------------------------------- */

static void ns_pinv(rd_core *c, int me, int w, const double *U);

/* capacities of K rows (NullSpace.capacity): |rows| a without equality rows; with `act`
   (collision rows), rows rd_select drops whatever their capacity may skip part of the work
   (rd_capacity_lowrank); with `fixed`, 1 where the equalities fix the row (without
   equality rows: where the row has no gradient). */
static void ns_capacity_rows(rd_core *c, int K, const double *rows, double *out,
                             const rd_activation *act, unsigned char *fixed) {
    int n = c->s.nq;
    if (!c->ns.has_p) {
        for (int k = 0; k < K; ++k) {
            double s = 0.0;
            for (int j = 0; j < n; ++j) s += fabs(rows[(long)n * k + j]) * c->accel_ns[j];
            out[k] = s;
            if (fixed) fixed[k] = (unsigned char)!(s > 0.0);
        }
        return;
    }
    const rd_nullspace *ns = &c->ns;
    if (c->s.fast && 2 * ns->rank < n)
        rd_capacity_lowrank(K, n, ns->rank, rows, c->accel_ns, ns->V, c->s.fixed_tol,
                            ns->work, out, act, fixed);
    else if (c->s.fast && ns->nullity > 0 && 2 * ns->nullity < n)
        rd_capacity_lowrank(K, n, -ns->nullity, rows, c->accel_ns, ns->N, c->s.fixed_tol,
                            ns->work, out, act, fixed);
    else
        rd_capacity(K, n, rows, c->accel_ns, c->ns.P, c->s.fixed_tol, c->ns.work, out,
                    fixed);
}

static void ns_capacity(rd_core *c, int K, const double *rows, double *out) {
    ns_capacity_rows(c, K, rows, out, NULL, NULL);
}

static void ns_update(rd_core *c, int mode, const double *rows) {
    rd_nullspace *ns = &c->ns;
    int n = c->s.nq;
    if (ns->valid_key && ns->key == mode && ns->age < c->s.refresh) {
        ns->age += 1;
        return;
    }
    ns->key = mode;
    ns->valid_key = 1;
    ns->age = 1;
    const rd_sigma *m = c->modes + mode;
    if (!m->n_eq) {
        ns->has_p = 0;
        for (int i = 0; i < n; ++i) ns->coords[i] = c->accel_ns[i];
        return;
    }
    /* one Jacobi sweep on [A_s | I] (A_s: the equality rows scaled by accel_ns) gives both
       the projector (rd_projector's numbers) and A_s+ (the rotation in the I columns) */
    int me = m->n_eq, w = n + me;
    double *U = c->eqg_work;
    for (int i = 0; i < me; ++i) {
        double *ui = U + (long)w * i;
        const double *ri = rows + (long)n * m->eq_rows[i];
        for (int j = 0; j < n; ++j) ui[j] = ri[j] * c->accel_ns[j];
        for (int j = 0; j < me; ++j) ui[n + j] = i == j ? 1.0 : 0.0;
    }
    rd_jacobi_rows(me, n, w, U);
    ns_pinv(c, me, w, U);
    ns->rank = rd_projector_rows(me, n, w, U, c->s.rank_tol, ns->P, ns->V);
    ns->nullity = -1;
    if (c->s.fast && 2 * (n - ns->rank) < n)
        if (rd_null_basis(n, n - ns->rank, ns->P, ns->N, ns->work) == n - ns->rank)
            ns->nullity = n - ns->rank;
    ns->has_p = 1;
    /* coordinate capacities c(e_i): the rows of the identity */
    double *eye = c->tmp;
    memset(eye, 0, sizeof(double) * n * n);
    for (int i = 0; i < n; ++i) eye[(long)n * i + i] = 1.0;
    ns_capacity(c, n, eye, ns->coords);
    /* the box's position barriers designed for beta_q min(c, a) (limits.box_coupled) */
    double tau = c->s.tau;
    for (int i = 0; i < n; ++i) {
        double *row = c->box_coupled + 9 * i;
        double ai = rd_mx(c->s.limit_fraction * rd_mn(ns->coords[i], c->accel[i]), 1e-3);
        double delta = 0.5 * ai * (tau * tau);
        row[3] = 2.0 * ai;
        row[4] = delta;
        row[5] = sqrt(2.0 * ai * delta);
        row[6] = ai;
    }
}

/* ---- hard rows of sigma: damped rows, the braking barrier on position inequalities
        (blocks/hard_rows.py, HardRows.contribute) ------------------------------------- */

/* Fills c->rows, c->rhs and marks the inequality rows that need governor rows (c->gov_idx,
   gov_drift, gov_left: *n_hot of them). */
static int hard_rows(rd_core *c, int mode, const double *qm, const double *qdm, double tm,
                     int *n_hot) {
    const rd_sigma *m = c->modes + mode;
    int n = c->s.nq;
    double *rows = c->rows, *rhs = c->rhs;
    if (mode_rows(c, mode, qm, qdm, tm, rows, rhs)) return -1;
    rd_fn *f = c->fns + m->fn;
    const double *F = f->dense[0], *Fd = f->dense[2], *F0 = f->dense[3];
    ns_update(c, mode, rows);
    /* the velocity products of the equality rows, for the equality governor */
    const double *G0 = f->dense[6];
    for (int r = 0; r < m->n_eq; ++r) {
        int i = m->eq_rows[r];
        c->eqg_b[r] = i < m->nf ? -F0[i] : -G0[i - m->nf];
    }
    *n_hot = 0;
    if (!m->n_pin) return 0;
    int K = m->n_pin;
    double *prow = c->tmp;
    for (int r = 0; r < K; ++r)
        memcpy(prow + (long)n * r, rows + (long)n * m->pin_rows[r], sizeof(double) * n);
    double *cap = c->cap;
    unsigned char *fixed = c->fixed;
    ns_capacity_rows(c, K, prow, cap, NULL, fixed);
    int *hot = c->gov_idx, nh = 0;
    double *hot_drift = c->gov_drift, *hot_left = c->gov_left;
    double tau = c->s.tau, beta = c->s.fraction;
    for (int r = 0; r < K; ++r) {
        int i = m->pin_rows[r];
        double a = rd_mx(beta * cap[r], 1e-3);
        double e = -F[i], ed = -Fd[i], drift = F0[i];
        double delta = 0.5 * a * (tau * tau);
        double root = sqrt(2.0 * a * (rd_mx(e, 0.0) + delta));
        int pos = e >= 0.0;
        double phi = pos ? root - sqrt(2.0 * a * delta) : e / tau;
        double dphi = pos ? a / root : 1.0 / tau;
        double rr = (ed + phi) / -tau - dphi * ed;
        rhs[i] = -rr - drift;
        /* a row the equalities fix is theirs to decide: held, it could only fail the QP */
        if (fixed[r]) {
            rhs[i] = INFINITY;
            continue;
        }
        double left = (1.0 - beta) * cap[r];
        double T = c->s.gov_horizon;
        if (drift > left && e < drift * (T * T)) {
            hot[nh] = i;
            hot_drift[nh] = drift;
            hot_left[nh] = left;
            ++nh;
        }
    }
    *n_hot = nh;
    return 0;
}

/* ---- the joint-limit box (blocks/joint_box.py; limits.py) -------------------------- */

static void joint_box(rd_core *c, const double *q, const double *qd) {
    rd_box(c->s.nq, q, qd, c->ns.has_p ? c->box_coupled : c->box_table, c->s.tau, c->lb,
           c->ub);
}

/* ---- governor rows (blocks/governor.py) ------------------------------------------ */

/* c->gov, c->gov_rhs of the n_hot marked rows: J at q + h qd, t + h (a forward difference
   along the motion), the request never more than the box gives. */
static int governor_rows(rd_core *c, int mode, const double *qm, const double *qdm,
                         double tm, int n_hot) {
    if (!n_hot) return 0;
    const rd_sigma *m = c->modes + mode;
    rd_fn *f = c->fns + m->fn;
    int n = c->s.nq;
    double h = c->s.gov_step, tau = c->s.tau;
    double *qh = c->tmp;
    for (int j = 0; j < n; ++j) qh[j] = qm[j] + h * qdm[j];
    if (rd_fn_eval(f, qh, qdm, tm + h)) return -1;
    const double *J2 = f->dense[1];
    for (int g = 0; g < n_hot; ++g) {
        int i = c->gov_idx[g];
        double *row = c->gov + (long)n * g;
        for (int j = 0; j < n; ++j)
            row[j] = 2.0 * (J2[(long)m->nf * j + i] - c->rows[(long)n * i + j]) / h;
        double low = 0.0;
        for (int j = 0; j < n; ++j) low += rd_mn(row[j] * c->lb[j], row[j] * c->ub[j]);
        c->gov_rhs[g] = rd_mx(-(c->gov_drift[g] - c->gov_left[g]) / tau,
                              low + c->s.reserve * fabs(low));
    }
    return 0;
}

/* ---- equality governor rows (blocks/equality_governor.py) -------------------------- */

/* A_s+ (n x me, row k at c->eqg_pinv + me k) of sigma's equality rows in the scaled
   coordinates y = qdd / a (capacity.NullSpace.pinv), from the rows of U = [A_s | I] after
   rd_jacobi_rows (ns_update): the rotated rows are s_i v_i' beside R (A_s = R' S V'), so
   A_s+ = sum_i v_i R_i / s_i over the s_i above rank_tol s_max. Renewed with the
   projector. */
static void ns_pinv(rd_core *c, int me, int w, const double *U) {
    int n = c->s.nq;
    double smax = 0.0;
    for (int i = 0; i < me; ++i) {
        double s = 0.0;
        for (int j = 0; j < n; ++j) s += U[(long)w * i + j] * U[(long)w * i + j];
        smax = rd_mx(smax, sqrt(s));
    }
    double floor = c->s.rank_tol * rd_mx(smax, 1e-300);
    double *pinv = c->eqg_pinv;
    for (int k = 0; k < n * me; ++k) pinv[k] = 0.0;
    for (int i = 0; i < me; ++i) {
        const double *ui = U + (long)w * i;
        double s2 = 0.0;
        for (int j = 0; j < n; ++j) s2 += ui[j] * ui[j];
        if (!(sqrt(s2) > floor)) continue;
        /* s_i v_i = ui[0..n), so v_i / s_i = ui / s_i^2 */
        for (int k = 0; k < n; ++k) {
            double vk = ui[k] / s2;
            for (int r = 0; r < me; ++r) pinv[(long)me * k + r] += vk * ui[n + r];
        }
    }
}

/* Appends to c->gov (after the n_gov rows there) the rows of the coordinates whose share
   |y*_k| exceeds eq_share: sign(y*_k) (A_s+)_k D qdd <= -(|y*_k| - share)/tau, D = -2 dJ on
   the position equality rows (J at q + h qd, t + h), raised to what the box allows. Returns
   their number, or -1 when the mode function failed. */
static int equality_governor(rd_core *c, int mode, const double *qm, const double *qdm,
                             double tm, int n_gov) {
    const rd_sigma *m = c->modes + mode;
    int n = c->s.nq, me = m->n_eq;
    if (!me) return 0;
    /* y* = A_s+ b0 with the A_s+ of the last projector update */
    for (int k = 0; k < n; ++k) {
        const double *pk = c->eqg_pinv + (long)me * k;
        double s = 0.0;
        for (int r = 0; r < me; ++r) s += pk[r] * c->eqg_b[r];
        c->eqg_y[k] = s;
    }
    double share = c->s.eq_share;
    int hot = 0;
    for (int k = 0; k < n; ++k) hot += fabs(c->eqg_y[k]) > share;
    if (!hot) return 0;
    rd_fn *f = c->fns + m->fn;
    double h = c->s.gov_step, tau = c->s.tau;
    double *qh = c->tmp;
    for (int j = 0; j < n; ++j) qh[j] = qm[j] + h * qdm[j];
    if (rd_fn_eval(f, qh, qdm, tm + h)) return -1;
    const double *J2 = f->dense[1];
    int added = 0;
    for (int k = 0; k < n; ++k) {
        double yk = c->eqg_y[k];
        if (!(fabs(yk) > share)) continue;
        double sign = yk > 0.0 ? 1.0 : -1.0;
        const double *pk = c->eqg_pinv + (long)me * k;
        double *row = c->gov + (long)n * (n_gov + added);
        for (int j = 0; j < n; ++j) {
            double s = 0.0;
            for (int r = 0; r < me; ++r) {
                int i = m->eq_rows[r];
                if (i >= m->nf) continue;          /* velocity-level rows: D = 0 */
                s += pk[r] * (-2.0 * (J2[(long)m->nf * j + i] - c->rows[(long)n * i + j]) / h);
            }
            row[j] = sign * s;
        }
        double low = 0.0;
        for (int j = 0; j < n; ++j) low += rd_mn(row[j] * c->lb[j], row[j] * c->ub[j]);
        c->gov_rhs[n_gov + added] = rd_mx(-(fabs(yk) - share) / tau,
                                          low + c->s.reserve * fabs(low));
        ++added;
    }
    return added;
}

/* ---- collision rows (blocks/collision_barrier.py; collision.py, barrier.py) ----------- */

/* oMg of every geometry: joint placement x geometry placement, or the moving frame's
   pose x the local placement (frames: F x 24 flat motions, moving_obstacle.py). */
static void place_geometries(rd_core *c, const double *flat) {
    rd_geometry *g = c->geo;
    for (int k = 0; k < g->ng; ++k) {
        const double *A, *B = g->geo_place + 12 * k;
        double pf[12];
        if (g->geo_frame[k] >= 0 && flat) {
            const double *fl = flat + 24 * g->geo_frame[k];
            memcpy(pf, fl + 3, 9 * sizeof(double));
            memcpy(pf + 9, fl, 3 * sizeof(double));
            A = pf;
            B = g->geo_local + 12 * k;
        } else {
            A = c->oMi + 12 * g->geo_joint[k];
        }
        double *M = c->oMg + 12 * k;
        for (int col = 0; col < 3; ++col)
            for (int r = 0; r < 3; ++r)
                M[3 * col + r] = A[r] * B[3 * col] + A[3 + r] * B[3 * col + 1]
                                 + A[6 + r] * B[3 * col + 2];
        for (int r = 0; r < 3; ++r)
            M[9 + r] = A[r] * B[9] + A[3 + r] * B[10] + A[6 + r] * B[11] + A[9 + r];
    }
}

static void act(const double *M, const double *x, double *y) {
    for (int r = 0; r < 3; ++r) y[r] = M[r] * x[0] + M[3 + r] * x[1] + M[6 + r] * x[2] + M[9 + r];
}

/* A normal that is not a unit vector (coal gives none for some shapes): from the witness
   points, else the bounding-sphere centres, else -z (collision.py, _fix_normals). */
static void fix_normal(rd_core *c, int pid, double *r) {
    double nn = rd_dot3(r + 1, r + 1);
    if (fabs(nn - 1.0) < 1e-6) return;
    double v[3] = {r[7] - r[4], r[8] - r[5], r[9] - r[6]};
    if (r[0] < 0) { v[0] = -v[0]; v[1] = -v[1]; v[2] = -v[2]; }
    if (rd_dot3(v, v) < 1e-18) {
        rd_geometry *g = c->geo;
        int a = g->pair_a[pid], b = g->pair_b[pid];
        double ca[3], cb[3];
        act(c->oMg + 12 * a, g->geo_center + 3 * a, ca);
        act(c->oMg + 12 * b, g->geo_center + 3 * b, cb);
        for (int i = 0; i < 3; ++i) v[i] = cb[i] - ca[i];
    }
    if (rd_dot3(v, v) < 1e-18) { v[0] = 0; v[1] = 0; v[2] = -1; }
    double s = sqrt(rd_dot3(v, v));
    for (int i = 0; i < 3; ++i) r[1 + i] = v[i] / s;
}

/* A lower bound of the distance between box `box` and a sphere (centre x, radius r): the
   distance from x to the box without its swept radius, less that radius and r. */
static double box_sphere_gap(const rd_core *c, int box, const double *x, double r) {
    const double *M = c->oMg + 12 * box, *side = c->sp.shape_param + 4 * box;
    double dx[3] = {x[0] - M[9], x[1] - M[10], x[2] - M[11]}, s = 0.0;
    for (int i = 0; i < 3; ++i) {
        double e = fabs(rd_dot3(M + 3 * i, dx)) - 0.5 * side[i];
        if (e > 0.0) s += e * e;
    }
    return sqrt(s) - c->sp.shape_swept[box] - r;
}

/* The broad phase's bounding spheres are loose around long boxes (a door, a wall): drop the
   candidates whose box bound already reaches their activation distance. Their exact
   distance would be dropped after the query (collision.py: d < act), so the rows are the
   same; only coal's cached GJK guesses of those pairs age. Clearing a dropped pair's entry
   relies on no two of a mode's pairs sharing geometries (CollisionRows._mode checks it).
   Returns the candidates left. */
static int tight_broad_phase(rd_core *c, const rd_mode *mp, int count) {
    const int *kind = c->sp.shape_kind;
    int kept = 0;
    for (int i = 0; i < count; ++i) {
        int p = c->near[i], ga = mp->geo_a[p], gb = mp->geo_b[p];
        double lower = -INFINITY;
        if (kind[ga] == 2)
            lower = rd_mx(lower, box_sphere_gap(c, ga, c->centers + 3 * mp->ib[p],
                                                mp->radius[mp->ib[p]]));
        if (kind[gb] == 2)
            lower = rd_mx(lower, box_sphere_gap(c, gb, c->centers + 3 * mp->ia[p],
                                                mp->radius[mp->ia[p]]));
        if (lower + mp->offset[p] >= c->act[p]) {
            c->active[(long)ga * mp->ng + gb] = 0;
            continue;
        }
        c->near[kept++] = p;
    }
    return kept;
}

/* Fills d, jd, dd, drift, pairs of the kept rows and their a_k (c->a_k); returns K. */
static int collision_rows(rd_core *c, int mode, const double *q, const double *qd, double t,
                          const double *flat, double *min_d) {
    const rd_sigma *m = c->modes + mode;
    const rd_mode *mp = m->coll;
    rd_geometry *g = c->geo;
    int n = c->s.nq;
    (void)t;
    if (!mp || !mp->P) return 0;
    rd_kinematics(&g->chain, q, qd, n, c->oMi, c->J, c->dJ, c->V);
    place_geometries(c, flat);
    int nm = 0;
    for (int i = 0; i < m->nm; ++i) {
        int geo = m->m_geo[i];
        const double *fl = flat + 24 * g->geo_frame[geo];
        double *o = c->mcv + 7 * i;
        act(c->oMg + 12 * geo, g->geo_center + 3 * geo, o);
        double rel[3] = {o[0] - fl[0], o[1] - fl[1], o[2] - fl[2]}, wr[3];
        rd_cross(fl + 15, rel, wr);
        for (int r = 0; r < 3; ++r) o[3 + r] = fl[12 + r] + wr[r];
        o[6] = sqrt(rd_dot3(fl + 15, fl + 15));
        c->mslot[i] = m->m_slot[i];
        ++nm;
    }
    int count = rd_broad(mp, &c->world, qd, c->s.activation, c->s.braking_act, c->s.horizon,
                         nm, c->mslot, c->mcv, c->act, c->speed, c->near);
    if (count && c->s.fast) count = tight_broad_phase(c, mp, count);
    if (!count) return 0;
    if (rd_distance_compute(g->dist, g->ng, c->active, c->oMg, c->results, 10, c->s.fast))
        return -1;
    for (int i = 0; i < count; ++i) {
        int pid = mp->pair_ids[c->near[i]];
        fix_normal(c, pid, c->results + 10 * pid);
    }
    int K = rd_witness(mp, &c->world, qd, count, c->near, c->act, c->hit, c->d, c->jd, c->dd,
                       c->drift, c->xa, c->xb, c->nrm);
    if (K <= 0) return K;
    /* moving obstacles: their point velocity and acceleration enter d-dot and the drift */
    if (m->nm) {
        for (int k = 0; k < K; ++k) {
            int p = c->hit[k];
            for (int side = 0; side < 2; ++side) {
                int geo = side ? mp->geo_b[p] : mp->geo_a[p];
                int fr = g->geo_frame[geo];
                if (fr < 0) continue;
                const double *fl = flat + 24 * fr;
                const double *x = side ? c->xb + 3 * k : c->xa + 3 * k;
                double rel[3] = {x[0] - fl[0], x[1] - fl[1], x[2] - fl[2]}, wr[3], ar[3], wwr[3];
                rd_cross(fl + 15, rel, wr);
                rd_cross(fl + 21, rel, ar);
                rd_cross(fl + 15, wr, wwr);
                double vo[3], ao[3];
                for (int r = 0; r < 3; ++r) {
                    vo[r] = fl[12 + r] + wr[r];
                    ao[r] = fl[18 + r] + ar[r] + wwr[r];
                }
                const double *nk = c->nrm + 3 * k;
                double sv = rd_dot3(nk, vo), sa = rd_dot3(nk, ao);
                if (side == 0) { c->dd[k] += sv; c->drift[k] += sa; }
                else { c->dd[k] -= sv; c->drift[k] -= sa; }
            }
        }
    }
    /* Rows that separate (dd >= 0) beyond the zone are inactive whatever their capacity
       (rd_select: v = 0): drop them before the capacities, the costly part (O(K n^2)). */
    int pre = 0;
    for (int k = 0; k < K; ++k) {
        if (!(c->d[k] - c->s.margin < c->s.zone) && c->dd[k] >= 0.0) continue;
        if (pre != k) {
            c->d[pre] = c->d[k];
            c->dd[pre] = c->dd[k];
            c->drift[pre] = c->drift[k];
            c->hit[pre] = c->hit[k];
            memcpy(c->jd + (long)n * pre, c->jd + (long)n * k, sizeof(double) * n);
        }
        ++pre;
    }
    K = pre;
    if (!K) return 0;
    /* the barrier's active rows and design decelerations */
    const double *cap = NULL;
    if (c->ns.has_p) {
        rd_activation act = {c->d, c->dd, c->s.margin, c->s.zone, c->s.fraction,
                             c->s.min_braking, c->s.horizon};
        ns_capacity_rows(c, K, c->jd, c->cap, &act, NULL);
        cap = c->cap;
    }
    int kept = rd_select(K, n, c->d, c->jd, c->dd, c->accel, cap, c->s.margin, c->s.zone,
                         c->s.fraction, c->s.min_braking, c->s.horizon, c->keep, c->a_k);
    if (kept < K) {
        for (int i = 0; i < kept; ++i) {
            int k = c->keep[i];
            c->d[i] = c->d[k];
            c->dd[i] = c->dd[k];
            c->drift[i] = c->drift[k];
            c->hit[i] = c->hit[k];
            memmove(c->jd + (long)n * i, c->jd + (long)n * k, sizeof(double) * n);
        }
    }
    K = kept;
    if (!K) return 0;
    double md = c->d[0];
    for (int k = 1; k < K; ++k) md = rd_mn(md, c->d[k]);
    *min_d = md;
    for (int k = 0; k < K; ++k) c->pairs[k] = mp->pair_ids[c->hit[k]];
    rd_observer_correction(&c->obs, K, c->pairs, c->dd, t, &c->s, c->corr);
    for (int k = 0; k < K; ++k) c->drift[k] = c->drift[k] + c->corr[k];
    return K;
}

/* ---- the braking tiers (fallback.py) ------------------------------------------------ */

/* qdd from the first tier that solves; returns the status (1 braked, 2 relaxed, 3 clipped) */
static int brake(rd_core *c, const double *qd, int n_eq, const double *a_rows,
                 const double *a_rhs, int n_soft, const double *soft, const double *soft_rhs,
                 double *qdd) {
    int n = c->s.nq, k = n_soft, nx = n + k;
    rd_qp *qp = &c->brake_qp;
    for (int tier = 1; tier <= 2; ++tier) {
        int hard_eq = tier == 1;
        int me = hard_eq ? n_eq : 0;
        if (!rd_qp_data(qp, nx, me, k)) return 3;
        double *H = qp->H, *f = qp->f;
        memset(H, 0, sizeof(double) * nx * nx);
        for (int i = 0; i < n; ++i) H[(long)nx * i + i] = 2 * (c->s.w_acc + c->s.w_zero);
        for (int i = n; i < nx; ++i) H[(long)nx * i + i] = 2 * c->s.brake_weight;
        for (int i = 0; i < n; ++i) f[i] = 2 * c->s.w_zero * qd[i] / c->s.tau;
        for (int i = n; i < nx; ++i) f[i] = 0.0;
        if (!hard_eq) {
            double w2 = 2 * c->s.equality_weight;
            for (int a = 0; a < n; ++a) {
                for (int b = 0; b < n; ++b) {
                    double s = 0.0;
                    for (int r = 0; r < n_eq; ++r)
                        s += a_rows[(long)n * r + a] * a_rows[(long)n * r + b];
                    H[(long)nx * a + b] += w2 * s;
                }
                double s = 0.0;
                for (int r = 0; r < n_eq; ++r) s += a_rows[(long)n * r + a] * a_rhs[r];
                f[a] -= w2 * s;
            }
        }
        /* rows: [soft, -I] (k), then the equalities [A, 0] */
        double *A = qp->A;
        for (int r = 0; r < k; ++r) {
            double *row = A + (long)nx * r;
            memcpy(row, soft + (long)n * r, sizeof(double) * n);
            for (int i = 0; i < k; ++i) row[n + i] = i == r ? -1.0 : 0.0;
        }
        for (int r = 0; r < me; ++r) {
            double *row = A + (long)nx * (k + r);
            memcpy(row, a_rows + (long)n * r, sizeof(double) * n);
            for (int i = 0; i < k; ++i) row[n + i] = 0.0;
        }
        for (int i = 0; i < n; ++i) { qp->bu[i] = c->ub[i]; qp->bl[i] = c->lb[i]; }
        for (int i = n; i < nx; ++i) { qp->bu[i] = INFINITY; qp->bl[i] = 0.0; }
        for (int r = 0; r < k; ++r) { qp->bu[nx + r] = soft_rhs[r]; qp->bl[nx + r] = -INFINITY; }
        for (int r = 0; r < me; ++r) {
            qp->bu[nx + k + r] = a_rhs[r];
            qp->bl[nx + k + r] = a_rhs[r];
        }
        if (rd_qp_solve(qp, nx, me, k, 1)) {
            memcpy(qdd, qp->x, sizeof(double) * n);
            return tier;
        }
    }
    for (int i = 0; i < n; ++i) {
        double v = -qd[i] / c->s.tau;
        qdd[i] = v < c->lb[i] ? c->lb[i] : (v > c->ub[i] ? c->ub[i] : v);
    }
    return 3;
}

/* The collision block: the kept rows (collision_rows) and their right-hand sides
   drift - need (barrier.py, BrakingBarrier.rhs) in c->soft_rhs; returns K or -1. */
static int collision_barrier(rd_core *c, int mode, const double *q, const double *qd,
                             double t, const double *flat, double *min_d) {
    if (!c->geo) return 0;
    int coll = collision_rows(c, mode, q, qd, t, flat, min_d);
    if (coll <= 0) return coll;
    const double *limit = NULL;
    if (c->ns.has_p) {
        for (int k = 0; k < coll; ++k) c->cap[k] = c->a_k[k] / c->s.fraction;
        limit = c->cap;
    }
    rd_rhs(coll, c->s.nq, c->d, c->jd, c->dd, c->drift, c->a_k, c->lb, c->ub, limit,
           c->s.margin, c->s.tau_c, c->s.tau_c * c->s.tau_c, c->s.reserve, c->soft_rhs);
    return coll;
}

/* ---- the cost (blocks/regularisation.py, blocks/target.py) ------------------------- */

/* H = 2(w_a + w_0) I on qdd (zero elsewhere), f = 2 w_0 qd / tau (zero on the slacks). */
static void regularisation(rd_core *c, const double *qd, rd_qp *qp, int nx) {
    int n = c->s.nq;
    double *H = qp->H, *f = qp->f;
    memset(H, 0, sizeof(double) * nx * nx);
    for (int j = 0; j < n; ++j) H[(long)nx * j + j] = 2 * (c->s.w_acc + c->s.w_zero);
    for (int j = 0; j < n; ++j) f[j] = 2 * c->s.w_zero * qd[j] / c->s.tau;
    for (int j = n; j < nx; ++j) f[j] = 0.0;
}

/* The soft target's rows (sigma' at the midpoint into c->trows, c->trhs: read by stack_qp)
   and cost terms: + 2 w_s M'M, - 2 w_s M'm, 2 w_s on the slacks. *m_count: its least-squares
   rows. */
static int soft_target(rd_core *c, const rd_plan *plan, const double *qm, const double *qdm,
                       double tm, rd_qp *qp, int nx, int *m_count) {
    int n = c->s.nq;
    double *H = qp->H, *f = qp->f, ws2 = 2 * c->s.w_slack;
    *m_count = 0;
    if (plan->config) {
        for (int j = 0; j < n; ++j) {
            double e = qm[j] - plan->q_t[j];
            /* an unbounded angle goes the short way (targets.config_error); nearbyint
               rounds half to even, as numpy's round does */
            if (c->wrap[j] != 0.0) e -= RD_TWO_PI * nearbyint(e / RD_TWO_PI);
            double mj = -c->s.kp * e - c->s.kd * qdm[j];
            f[j] = f[j] - ws2 * (mj * c->robot[j]);
            H[(long)nx * j + j] += ws2 * c->robot[j];
            *m_count += c->robot[j] != 0.0;
        }
    } else if (plan->target >= 0) {
        if (mode_rows(c, plan->target, qm, qdm, tm, c->trows, c->trhs)) return -1;
        *m_count = plan->n_teq;
        for (int a = 0; a < n && plan->n_teq; ++a) {
            double s = 0.0;
            for (int r = 0; r < plan->n_teq; ++r)
                s += c->trows[(long)n * plan->t_eq[r] + a] * c->trhs[plan->t_eq[r]];
            f[a] = f[a] - ws2 * s;
            for (int b = 0; b < n; ++b) {
                double h = 0.0;
                for (int r = 0; r < plan->n_teq; ++r)
                    h += c->trows[(long)n * plan->t_eq[r] + a]
                         * c->trows[(long)n * plan->t_eq[r] + b];
                H[(long)nx * a + b] += ws2 * h;
            }
        }
    }
    for (int j = n; j < nx; ++j) H[(long)nx * j + j] = ws2;
    return 0;
}

/* ---- the QP's rows (blocks/stack.py, Stack.qp) --------------------------------------- */

/* Inequalities: sigma's, governor, collision, the target's with slacks; then sigma's
   equalities; the box on qdd and eps >= 0. */
static void stack_qp(rd_core *c, const rd_sigma *m, const rd_plan *plan, rd_qp *qp, int nx,
                     int n_gov, int coll) {
    int n = c->s.nq, k = plan->n_tin;
    int mi = m->n_in + n_gov + coll + k, me = m->n_eq;
    double *A = qp->A;
    int r = 0;
    for (int i = 0; i < m->n_in; ++i, ++r) {
        double *row = A + (long)nx * r;
        memcpy(row, c->rows + (long)n * m->in_rows[i], sizeof(double) * n);
        for (int j = n; j < nx; ++j) row[j] = 0.0;
        qp->bu[nx + r] = c->rhs[m->in_rows[i]];
    }
    for (int i = 0; i < n_gov; ++i, ++r) {
        double *row = A + (long)nx * r;
        memcpy(row, c->gov + (long)n * i, sizeof(double) * n);
        for (int j = n; j < nx; ++j) row[j] = 0.0;
        qp->bu[nx + r] = c->gov_rhs[i];
    }
    for (int i = 0; i < coll; ++i, ++r) {
        double *row = A + (long)nx * r;
        for (int j = 0; j < n; ++j) row[j] = -c->jd[(long)n * i + j];
        for (int j = n; j < nx; ++j) row[j] = 0.0;
        qp->bu[nx + r] = c->soft_rhs[i];
    }
    for (int i = 0; i < k; ++i, ++r) {
        double *row = A + (long)nx * r;
        memcpy(row, c->trows + (long)n * plan->t_in[i], sizeof(double) * n);
        for (int j = 0; j < k; ++j) row[n + j] = i == j ? -1.0 : 0.0;
        qp->bu[nx + r] = c->trhs[plan->t_in[i]];
    }
    for (int i = 0; i < mi; ++i) qp->bl[nx + i] = -INFINITY;
    for (int i = 0; i < me; ++i, ++r) {
        double *row = A + (long)nx * r;
        memcpy(row, c->rows + (long)n * m->eq_rows[i], sizeof(double) * n);
        for (int j = n; j < nx; ++j) row[j] = 0.0;
        qp->bu[nx + r] = qp->bl[nx + r] = c->rhs[m->eq_rows[i]];
    }
    for (int j = 0; j < n; ++j) { qp->bl[j] = c->lb[j]; qp->bu[j] = c->ub[j]; }
    for (int j = n; j < nx; ++j) { qp->bl[j] = 0.0; qp->bu[j] = INFINITY; }
}

/* The fallback's groups (fallback.TIERS): soft rows collision, sigma's inequalities,
   governor; the equalities for the hard or least-squares tier. */
static int brake_step(rd_core *c, const rd_sigma *m, const double *qd, int n_gov, int coll) {
    int n = c->s.nq, me = m->n_eq;
    double *soft = c->soft;
    for (int i = 0; i < coll; ++i) {
        for (int j = 0; j < n; ++j) soft[(long)n * i + j] = -c->jd[(long)n * i + j];
        c->u_all[i] = c->soft_rhs[i];
    }
    for (int i = 0; i < m->n_in; ++i) {
        memcpy(soft + (long)n * (coll + i), c->rows + (long)n * m->in_rows[i],
               sizeof(double) * n);
        c->u_all[coll + i] = c->rhs[m->in_rows[i]];
    }
    for (int i = 0; i < n_gov; ++i) {
        memcpy(soft + (long)n * (coll + m->n_in + i), c->gov + (long)n * i,
               sizeof(double) * n);
        c->u_all[coll + m->n_in + i] = c->gov_rhs[i];
    }
    double *a_rows = c->a_all, *a_rhs = c->b_all;
    for (int i = 0; i < me; ++i) {
        memcpy(a_rows + (long)n * i, c->rows + (long)n * m->eq_rows[i], sizeof(double) * n);
        a_rhs[i] = c->rhs[m->eq_rows[i]];
    }
    return brake(c, qd, me, a_rows, a_rhs, coll + m->n_in + n_gov, soft, c->u_all, c->qdd);
}

/* ---- the step ----------------------------------------------------------------------- */

/* qdd (c->qdd) for mode sigma and the plan's target at (q, qd, t); flat: the moving frames
   at t (NULL: none). Returns 0, or -1 when a generated function or coal failed. */
int rd_controller_step(rd_core *c, int mode, const rd_plan *plan, const double *q,
                       const double *qd, double t, const double *flat, rd_events *ev) {
    int n = c->s.nq;
    const rd_sigma *m = c->modes + mode;
    /* the midpoint state (midpoint.py) */
    double dt = c->s.dt, hh = 0.5 * dt;
    int jump = !c->has_last || !(0.0 < t - c->last_t && t - c->last_t <= 1.5 * dt);
    if (jump) rd_nullspace_reset(&c->ns);
    for (int j = 0; j < n; ++j) {
        double a = jump ? 0.0 : c->last_qdd[j];
        c->qm[j] = q[j] + hh * qd[j] + 0.5 * hh * hh * a;
        c->qdm[j] = qd[j] + hh * a;
    }
    double tm = t + hh;
    /* the blocks, in Controller.blocks' order */
    int n_gov = 0;
    if (hard_rows(c, mode, c->qm, c->qdm, tm, &n_gov)) return -1;
    joint_box(c, q, qd);
    if (governor_rows(c, mode, c->qm, c->qdm, tm, n_gov)) return -1;
    int n_eqg = equality_governor(c, mode, c->qm, c->qdm, tm, n_gov);
    if (n_eqg < 0) return -1;
    n_gov += n_eqg;
    double min_d = INFINITY;
    int coll = collision_barrier(c, mode, q, qd, t, flat, &min_d);
    if (coll < 0) return -1;
    int k = plan->n_tin, nx = n + k, m_count = 0;
    int mi = m->n_in + n_gov + coll + k, me = m->n_eq;
    rd_qp *qp = &c->main_qp;
    if (!rd_qp_data(qp, nx, me, mi)) return -1;
    regularisation(c, qd, qp, nx);
    if (soft_target(c, plan, c->qm, c->qdm, tm, qp, nx, &m_count)) return -1;
    stack_qp(c, m, plan, qp, nx, n_gov, coll);
    c->qp_n = nx;
    c->qp_me = me;
    c->qp_mi = mi;
    /* H unchanged since the last solve of this workspace: DAQP keeps its factorisation */
    const double *H = qp->H;
    int h_changed = 1;
    if (c->last_h_n == nx) {
        h_changed = 0;
        for (int i = 0; i < nx * nx; ++i)
            if (!(H[i] == c->last_h[i])) { h_changed = 1; break; }
    }
    int status;
    /* a braking spell (fallback.BRAKE_HOLD_S): the main QP not tried */
    int holding = c->brake_left > 0 && !jump;
    if (!holding && rd_qp_solve(qp, nx, me, mi, h_changed)) {
        memcpy(c->qdd, qp->x, sizeof(double) * n);
        status = 0;
        ev->qp_iterations += qp->iterations;
        memcpy(c->last_h, H, sizeof(double) * nx * nx);
        c->last_h_n = nx;
        c->brake_left = 0;
    } else {
        c->last_h_n = -1;             /* the workspace is gone: set up afresh */
        status = brake_step(c, m, qd, n_gov, coll);
        c->brake_left = holding ? c->brake_left - 1 : c->s.brake_hold;
    }
    if (coll) {
        /* the d-double-dot this solution predicts, for the observer */
        for (int i = 0; i < coll; ++i) {
            double s = 0.0;
            for (int j = 0; j < n; ++j) s += c->jd[(long)n * i + j] * c->qdd[j];
            c->tmp[i] = s + c->drift[i];
        }
        rd_observer_predicted(&c->obs, coll, c->pairs, c->tmp);
    }
    c->has_last = 1;
    c->last_t = t;
    memcpy(c->last_qdd, c->qdd, sizeof(double) * n);
    ev->status = status;
    ev->hard_rows = me + m->n_in + n_gov + coll;
    ev->target_rows = m_count + k;
    ev->collision_rows = coll;
    ev->last_min_distance = min_d;
    return 0;
}

void rd_nullspace_reset(rd_nullspace *ns) { ns->valid_key = 0; }
