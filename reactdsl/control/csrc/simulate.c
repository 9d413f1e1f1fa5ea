/* The native decision: up to N controller steps with exact double integration and mode
   tracking (sim/simulator.py, Simulator.step; sim/tracking.py, holds; env/goal.py), and the
   life cycle of a core (allocation from a spec, reset, free). */
#include <stdlib.h>

#include "core.h"

static void *zalloc(size_t count, size_t size) {
    return calloc(count ? count : 1, size);
}

void rd_core_free(rd_core *c) {
    if (!c) return;
    rd_qp_free(&c->main_qp);
    rd_qp_free(&c->brake_qp);
    if (c->geo) rd_distance_free(c->geo->dist);
    void *bufs[] = {c->box_coupled, c->last_qdd, c->ns.P, c->ns.V, c->ns.N, c->ns.coords,
                    c->ns.work,
                    c->obs.dd, c->obs.pred, c->obs.err, c->obs.dd_stamp, c->obs.pred_stamp,
                    c->obs.err_stamp, c->last_h, c->rows, c->rhs, c->trows, c->trhs, c->gov,
                    c->gov_rhs, c->gov_drift, c->gov_left, c->gov_idx, c->eqg_work, c->eqg_y,
                    c->eqg_pinv, c->eqg_b, c->qm, c->qdm, c->lb,
                    c->ub, c->qdd, c->cap, c->a_k, c->tmp, c->fixed,
                    c->oMi, c->J, c->dJ, c->V, c->oMg, c->results, c->vs, c->centers, c->vel,
                    c->wr, c->active, c->act, c->speed, c->d, c->jd, c->dd, c->drift, c->xa,
                    c->xb, c->nrm, c->mcv, c->corr, c->near, c->hit, c->keep, c->mslot,
                    c->pairs, c->u_all, c->a_all, c->b_all, c->soft, c->soft_rhs};
    for (size_t i = 0; i < sizeof(bufs) / sizeof(bufs[0]); ++i) free(bufs[i]);
    free(c);
}

/* Forget what is carried from step to step (controller.Controller.reset). */
void rd_core_reset(rd_core *c) {
    c->has_last = 0;
    c->brake_left = 0;
    rd_observer_reset(&c->obs);
    rd_nullspace_reset(&c->ns);
    rd_qp_reset(&c->main_qp);
    rd_qp_reset(&c->brake_qp);
    c->last_h_n = -1;
    if (c->geo) rd_distance_reset(c->geo->dist);
}

rd_core *rd_core_new(const rd_spec *sp) {
    rd_core *c = calloc(1, sizeof(rd_core));
    if (!c) return NULL;
    c->sp = *sp;
    c->s = sp->s;
    c->fns = sp->fns;
    c->modes = sp->modes;
    c->box_table = sp->box_table;
    c->accel = sp->accel;
    c->accel_ns = sp->accel_ns;
    c->robot = sp->robot;
    c->wrap = sp->wrap;
    int n = sp->s.nq, R = sp->max_rows > n ? sp->max_rows : n, P = sp->max_pairs + 1;
    int G = sp->max_geoms + 1, S = sp->max_slots + 1, W = R > P ? R : P;
    size_t d = sizeof(double);
    c->box_coupled = zalloc((size_t)n * 9, d);
    memcpy(c->box_coupled, sp->box_table, sizeof(double) * 9 * (size_t)n);
    c->last_qdd = zalloc(n, d);
    c->ns.P = zalloc((size_t)n * n, d);
    c->ns.V = zalloc((size_t)R * n, d);
    c->ns.N = zalloc((size_t)n * n, d);
    c->ns.coords = zalloc(n, d);
    c->ns.work = zalloc((size_t)R * n + 8 * (size_t)n, d);
    int np = sp->npairs + 1;
    c->obs.dd = zalloc(np, d);
    c->obs.pred = zalloc(np, d);
    c->obs.err = zalloc(np, d);
    c->obs.dd_stamp = zalloc(np, sizeof(int));
    c->obs.pred_stamp = zalloc(np, sizeof(int));
    c->obs.err_stamp = zalloc(np, sizeof(int));
    c->obs.dd_gen = c->obs.pred_gen = c->obs.err_gen = 1;
    c->last_h = zalloc((size_t)(n + R) * (n + R), d);
    c->rows = zalloc((size_t)R * n, d);
    c->rhs = zalloc(R, d);
    c->trows = zalloc((size_t)R * n, d);
    c->trhs = zalloc(R, d);
    /* governor rows: the hot inequalities (<= R), then the equality governor's (<= n) */
    c->gov = zalloc((size_t)(R + n) * n, d);
    c->gov_rhs = zalloc(R + n, d);
    c->eqg_work = zalloc((size_t)R * (n + R), d);
    c->eqg_y = zalloc(n, d);
    c->eqg_pinv = zalloc((size_t)n * R, d);
    c->eqg_b = zalloc(R, d);
    c->gov_drift = zalloc(R, d);
    c->gov_left = zalloc(R, d);
    c->gov_idx = zalloc(R, sizeof(int));
    c->qm = zalloc(n, d);
    c->qdm = zalloc(n, d);
    c->lb = zalloc(n, d);
    c->ub = zalloc(n, d);
    c->qdd = zalloc(n, d);
    c->cap = zalloc(W, d);
    c->fixed = zalloc(W, 1);
    c->a_k = zalloc(W, d);
    c->tmp = zalloc((size_t)(W > n ? W : n) * n + n, d);
    int nj = sp->has_geometry ? sp->chain.nj : 1, ng = sp->has_geometry ? sp->ng : 1;
    c->oMi = zalloc((size_t)nj * 12, d);
    c->J = zalloc((size_t)6 * n, d);
    c->dJ = zalloc((size_t)6 * n, d);
    c->V = zalloc((size_t)nj * 6, d);
    c->oMg = zalloc((size_t)ng * 12, d);
    c->results = zalloc((size_t)np * 10, d);
    c->vs = zalloc((size_t)S * 12, d);
    c->centers = zalloc((size_t)G * 3, d);
    c->vel = zalloc((size_t)G * 3, d);
    c->wr = zalloc(G, d);
    c->active = zalloc((size_t)ng * ng, 1);
    c->act = zalloc(P, d);
    c->speed = zalloc(P, d);
    c->d = zalloc(P, d);
    c->jd = zalloc((size_t)P * n, d);
    c->dd = zalloc(P, d);
    c->drift = zalloc(P, d);
    c->xa = zalloc((size_t)P * 3, d);
    c->xb = zalloc((size_t)P * 3, d);
    c->nrm = zalloc((size_t)P * 3, d);
    c->mcv = zalloc((size_t)G * 7, d);
    c->corr = zalloc(P, d);
    c->near = zalloc(P, sizeof(int));
    c->hit = zalloc(P, sizeof(int));
    c->keep = zalloc(P, sizeof(int));
    c->mslot = zalloc(G, sizeof(int));
    c->pairs = zalloc(P, sizeof(int));
    int soft_rows = 2 * R + n + P;
    c->soft = zalloc((size_t)soft_rows * n, d);
    c->u_all = zalloc(soft_rows, d);
    c->soft_rhs = zalloc(P, d);
    c->a_all = zalloc((size_t)R * n, d);
    c->b_all = zalloc(R, d);
    c->main_qp.primal_tol = c->brake_qp.primal_tol = 1e-8;
    c->main_qp.iter_limit = c->brake_qp.iter_limit = 1000;
    c->main_qp.n = c->main_qp.me = c->main_qp.mi = -1;
    c->brake_qp.n = c->brake_qp.me = c->brake_qp.mi = -1;
    c->last_h_n = -1;
    if (sp->has_geometry) {
        rd_geometry *g = &c->geo_store;
        g->chain = sp->chain;
        g->ng = sp->ng;
        g->npairs = sp->npairs;
        g->geo_joint = sp->geo_joint;
        g->geo_place = sp->geo_place;
        g->geo_frame = sp->geo_frame;
        g->geo_local = sp->geo_local;
        g->geo_center = sp->geo_center;
        g->pair_a = sp->pair_a;
        g->pair_b = sp->pair_b;
        g->dist = rd_distance_new(sp->ng, sp->shape_kind, sp->shape_param, sp->shape_swept,
                                  sp->npairs, sp->pair_a, sp->pair_b);
        if (!g->dist) {
            rd_core_free(c);
            return NULL;
        }
        c->geo = g;
        rd_world *w = &c->world;
        w->placements = c->oMi;
        w->J = c->J;
        w->dJ = c->dJ;
        w->results = c->results;
        w->stride = 10;
        w->vs = c->vs;
        w->centers = c->centers;
        w->vel = c->vel;
        w->wr = c->wr;
        w->active = c->active;
    }
    return c;
}

/* tracking.holds: every position row within tol_p (equalities |f|, inequalities f), the
   equality rows' rates within tol_v, the velocity rows within tol_v. */
static int mode_holds(rd_core *c, int k, const double *q, const double *qd, double t) {
    const rd_sigma *m = c->modes + k;
    rd_fn *f = c->fns + m->fn;
    if (rd_fn_eval(f, q, qd, t)) return 0;
    const double *F = f->dense[0], *Fd = f->dense[2], *G = f->dense[4];
    double tp = c->s.tol_p, tv = c->s.tol_v;
    for (int i = 0; i < m->nf; ++i) {
        if (m->eq[i] ? fabs(F[i]) > tp : F[i] > tp) return 0;
    }
    for (int i = 0; i < m->nf; ++i)
        if (m->eq[i] && fabs(Fd[i]) > tv) return 0;
    for (int i = 0; i < m->ng; ++i) {
        if (m->eq[m->nf + i] ? fabs(G[i]) > tv : G[i] > tv) return 0;
    }
    return 1;
}

/* goal.GoalSet.reached for a state in a goal mode: every goal-region row holds. */
static int goal_holds(rd_core *c, const double *q, const double *qd, double t) {
    rd_fn *f = c->sp.goal;
    if (!f) return 1;
    if (rd_fn_eval(f, q, qd, t)) return 0;
    const double *F = f->dense[0];
    double tol = c->s.goal_tol;
    for (int i = 0; i < c->sp.goal_rows; ++i) {
        if (c->sp.goal_eq[i] ? !(fabs(F[i]) <= tol) : !(F[i] <= tol)) return 0;
    }
    return 1;
}

/* Up to `steps` control steps of the plan from (q, qd, t) in *mode (all updated in
   place). Stops early when the tracked mode switches to plan->switch_to (ev->switched)
   or, with check_goal (the mode is a goal mode), when the goal holds (ev->reached; also
   checked before the first step, as the env does). flats: the moving frames at each step's
   t (steps x frame_stride doubles, NULL: none); record: [t, mode, q, qd] after each step
   (NULL: none). Returns 0, or -1 when a generated function or coal failed. */
int rd_core_simulate(rd_core *c, int *mode, const rd_plan *plan, double *q, double *qd,
                     double *t, int steps, int check_goal, const double *flats,
                     int frame_stride, double *record, rd_events *ev) {
    int n = c->s.nq;
    double dt = c->s.dt, half_dt2 = 0.5 * (dt * dt);
    memset(ev, 0, sizeof(*ev));
    ev->min_distance = INFINITY;
    ev->last_min_distance = INFINITY;
    for (int k = 0; k < steps; ++k) {
        if (check_goal && goal_holds(c, q, qd, *t)) {
            ev->reached = 1;
            return 0;
        }
        const double *flat = flats ? flats + (long)frame_stride * k : NULL;
        if (rd_controller_step(c, *mode, plan, q, qd, *t, flat, ev)) return -1;
        const double *qdd = c->qdd;
        int finite = 1;
        for (int j = 0; j < n; ++j) finite &= isfinite(qdd[j]);
        for (int j = 0; j < n; ++j) {
            double a = finite ? qdd[j] : 0.0;
            q[j] = q[j] + qd[j] * dt + half_dt2 * a;
            qd[j] = qd[j] + a * dt;
        }
        *t += dt;
        ev->steps += 1;
        ev->braked += ev->status == 1;
        ev->relaxed += ev->status == 2;
        ev->clipped += ev->status == 3;
        ev->min_distance = rd_mn(ev->min_distance, ev->last_min_distance);
        int to = plan->switch_to;
        if (to >= 0 && to != *mode && c->sp.neighbours[(long)c->sp.n_modes * *mode + to]
                && mode_holds(c, to, q, qd, *t)) {
            *mode = to;
            ev->switched = 1;
        }
        if (record) {
            double *r = record + (long)(2 + 2 * n) * k;
            r[0] = *t;
            r[1] = *mode;
            memcpy(r + 2, q, sizeof(double) * n);
            memcpy(r + 2 + n, qd, sizeof(double) * n);
        }
        if (ev->switched) return 0;
    }
    if (check_goal && goal_holds(c, q, qd, *t)) ev->reached = 1;
    return 0;
}

/* One controller step without integration (the reference tests): qdd_out (nq). */
int rd_core_step(rd_core *c, int mode, const rd_plan *plan, const double *q,
                 const double *qd, double t, const double *flat, double *qdd_out,
                 rd_events *ev) {
    memset(ev, 0, sizeof(*ev));
    if (rd_controller_step(c, mode, plan, q, qd, t, flat, ev)) return -1;
    memcpy(qdd_out, c->qdd, sizeof(double) * c->s.nq);
    return 0;
}

void rd_core_last_qdd(const rd_core *c, double *out) {
    memcpy(out, c->qdd, sizeof(double) * c->s.nq);
}

/* The main QP of the last step as stack_qp wrote it (inspection, tests): dims = (n, me, mi);
   with H (n x n), f (n), A ((mi + me) x n: inequalities first), bl and bu (n + mi + me:
   the bounds on x, then the rows') not NULL, their contents. Returns 0, or -1 when no step
   has run. */
int rd_core_last_qp(const rd_core *c, int *dims, double *H, double *f, double *A,
                    double *bl, double *bu) {
    if (!c->has_last) return -1;
    const rd_qp *qp = &c->main_qp;
    int n = c->qp_n, rows = c->qp_me + c->qp_mi;
    dims[0] = n;
    dims[1] = c->qp_me;
    dims[2] = c->qp_mi;
    if (H) memcpy(H, qp->H, sizeof(double) * n * n);
    if (f) memcpy(f, qp->f, sizeof(double) * n);
    if (A) memcpy(A, qp->A, sizeof(double) * rows * n);
    if (bl) memcpy(bl, qp->bl, sizeof(double) * (n + rows));
    if (bu) memcpy(bu, qp->bu, sizeof(double) * (n + rows));
    return 0;
}

/* The shortcuts of step.c on or off (the box bound of the broad phase, the low-rank
   projector): off, the steps are those of the Python controller to rounding. */
void rd_core_set_fast(rd_core *c, int on) { c->s.fast = on; }
