/* DAQP with a kept workspace and hot starts, called from C (the mirror of
   qp/daqp_backend.py, DaqpSolver, which goes through daqp's Python Model: the same calls
   in the same order, so the same working sets and the same iterates).

       minimize 1/2 x'Hx + f'x   s.t.  bl <= [x; A x] <= bu

   The first n entries of bl/bu are simple bounds; sense 5 (active + immutable) marks an
   equality row. setup: a fresh workspace with the settings primal_tol and iter_limit
   (DAQP's defaults otherwise) when there is none or the dimensions changed; else an update
   of f, A, the bounds (and H when it changed) that keeps the working set of the last solve
   (daqp.Model.update without `sense`). Anything but "optimal" with a finite x drops the
   workspace, so the next solve starts from an empty working set. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "rd_qp.h"
#include "utils.h"

typedef struct {
    DAQPWorkspace *work;
    DAQPProblem qp;
} daqp_state;

#define WORK(s) (((daqp_state *)(s)->daqp)->work)
#define QP(s) (((daqp_state *)(s)->daqp)->qp)

static void drop(rd_qp *s) {
    if (s->daqp && WORK(s)) {
        if (s->has_model) {
            free_daqp_workspace(WORK(s));
            free_daqp_ldp(WORK(s));
        } else if (WORK(s)->settings) {
            free(WORK(s)->settings);
        }
        free(WORK(s));
        WORK(s) = NULL;
    }
    s->has_model = 0;
    s->has_solved = 0;
}

void rd_qp_reset(rd_qp *s) {
    drop(s);
    s->n = s->me = s->mi = -1;
}

void rd_qp_free(rd_qp *s) {
    drop(s);
    free(s->daqp);
    free(s->H); free(s->f); free(s->A); free(s->bu); free(s->bl); free(s->sense);
    free(s->x); free(s->lam);
    memset(s, 0, sizeof(*s));
}

static int reserve(rd_qp *s, int n, int m) {
    if (n * n > s->cap_h) {
        free(s->H);
        s->H = malloc(sizeof(double) * (size_t)n * n);
        s->cap_h = n * n;
    }
    if (n > s->cap_n) {
        free(s->f); free(s->x);
        s->f = malloc(sizeof(double) * (size_t)n);
        s->x = malloc(sizeof(double) * (size_t)n);
        s->cap_n = n;
    }
    if ((m - n) * n > s->cap_a) {
        free(s->A);
        s->A = malloc(sizeof(double) * (size_t)(m - n) * n);
        s->cap_a = (m - n) * n;
    }
    if (m > s->cap_m) {
        free(s->bu); free(s->bl); free(s->sense); free(s->lam);
        s->bu = malloc(sizeof(double) * (size_t)m);
        s->bl = malloc(sizeof(double) * (size_t)m);
        s->sense = malloc(sizeof(int) * (size_t)m);
        s->lam = malloc(sizeof(double) * (size_t)m);
        s->cap_m = m;
    }
    return s->H && s->f && s->x && (s->A || m == n) && s->bu && s->bl && s->sense && s->lam;
}

static int setup(rd_qp *s, int n, int me, int mi) {
    drop(s);
    if (!s->daqp) s->daqp = calloc(1, sizeof(daqp_state));
    if (!s->daqp) return -100;
    WORK(s) = calloc(1, sizeof(DAQPWorkspace));
    if (!WORK(s)) return -100;
    allocate_daqp_settings(WORK(s));   /* daqp.Model(): defaults */
    WORK(s)->settings->primal_tol = s->primal_tol;   /* Model.settings = {...} */
    WORK(s)->settings->iter_limit = s->iter_limit;
    DAQPSettings user = *WORK(s)->settings;
    free(WORK(s)->settings);           /* Model.setup: fresh settings, user values back */
    WORK(s)->settings = NULL;
    allocate_daqp_settings(WORK(s));
    *WORK(s)->settings = user;
    int m = n + mi + me;
    for (int i = 0; i < m; ++i) s->sense[i] = i >= n + mi ? 5 : 0;
    DAQPProblem qp = {n, m, n, s->H, s->f, m > n ? s->A : NULL, s->bu, s->bl, s->sense,
                      NULL, 0, 0};
    QP(s) = qp;
    double t = 0.0;
    int flag = setup_daqp_main(&QP(s), WORK(s), &t, 0);
    if (flag < 0) {
        allocate_daqp_settings(WORK(s));
        *WORK(s)->settings = user;
        s->has_model = 0;
        return flag;
    }
    *WORK(s)->settings = user;
    s->has_model = 1;
    s->has_solved = 0;
    s->n = n; s->me = me; s->mi = mi;
    return flag;
}

static int update(rd_qp *s, int h_changed) {
    int mask = DAQP_UPDATE_M | DAQP_UPDATE_v | DAQP_UPDATE_d;
    if (h_changed) mask |= DAQP_UPDATE_Rinv;
    /* no sense given: the working set of the last solve is kept */
    QP(s).sense = s->has_solved ? WORK(s)->sense : s->sense;
    mask |= DAQP_UPDATE_sense;
    return daqp_update_ldp(mask, WORK(s), &QP(s));
}

/* Solve with the data already written into s->H, s->f, s->A, s->bu, s->bl (rd_qp_data
   sized them); h_changed: H differs from the last solve's. Returns 1 when solved (x in
   s->x), 0 otherwise. */
int rd_qp_solve(rd_qp *s, int n, int me, int mi, int h_changed) {
    int flag;
    if (!s->has_model || s->n != n || s->me != me || s->mi != mi) {
        flag = setup(s, n, me, mi);
    } else {
        flag = update(s, h_changed);
        if (flag < 0) flag = setup(s, n, me, mi);   /* e.g. H lost definiteness */
    }
    if (flag < 0) {
        rd_qp_reset(s);
        s->exitflag = flag;
        return 0;
    }
    DAQPResult res = {s->x, s->lam, 0, 0, 0, 0, 0, 0, 0};
    daqp_solve(&res, WORK(s));
    s->has_solved = 1;
    s->exitflag = res.exitflag;
    s->iterations = res.iter;
    int finite = 1;
    for (int i = 0; i < n; ++i) finite &= isfinite(s->x[i]);
    if (res.exitflag == 1 && finite) return 1;
    rd_qp_reset(s);
    return 0;
}

/* Buffers for a QP of n variables, me equality and mi inequality rows (0: no memory). */
int rd_qp_data(rd_qp *s, int n, int me, int mi) {
    return reserve(s, n, n + me + mi);
}
