/* Calling a generated CasADi function from C (codegen/compiled_function.py, eval): write
   the inputs into its nonzero buffers, call, scatter sparse outputs into their dense
   column-major arrays (structural zeros stay 0). */
#include "core.h"

/* Returns the function's status (0: success). */
int rd_fn_eval(rd_fn *f, const double *q, const double *qd, double t) {
    memcpy(f->in[0], q, sizeof(double) * (size_t)f->nq);
    memcpy(f->in[1], qd, sizeof(double) * (size_t)f->nq);
    f->in[2][0] = t;
    if (f->fn(f->arg, f->res, f->iw, f->w, f->mem)) return -1;
    for (int j = 0; j < f->n_out; ++j) {
        const long long *idx = f->idx[j];
        if (!idx) continue;
        double *dst = f->dense[j];
        const double *src = f->nz[j];
        for (int k = 0; k < f->nnz[j]; ++k) dst[idx[k]] = src[k];
    }
    return 0;
}
