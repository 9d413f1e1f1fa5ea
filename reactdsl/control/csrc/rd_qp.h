/* The DAQP wrapper of the native core (qp_daqp.c). */
#ifndef RD_QP_H
#define RD_QP_H

typedef struct {
    void *daqp;                  /* qp_daqp.c's workspace and problem (NULL: none) */
    int has_model, has_solved;
    int n, me, mi;               /* dimensions of the kept workspace (-1: none) */
    double primal_tol;
    int iter_limit;
    int exitflag, iterations;
    double *H, *f, *A, *bu, *bl, *x, *lam;   /* row-major H (n x n), A ((mi + me) x n) */
    int *sense;
    int cap_h, cap_n, cap_a, cap_m;
} rd_qp;

void rd_qp_reset(rd_qp *s);
void rd_qp_free(rd_qp *s);
int rd_qp_data(rd_qp *s, int n, int me, int mi);
int rd_qp_solve(rd_qp *s, int n, int me, int mi, int h_changed);

#endif
