/* The drift observer of the collision rows (drift_observer.py, DriftObserver): maps from
   pair id to the last d-dot, the predicted d-double-dot and the filtered error, replaced
   whole at each call as the Python dicts are. */
#include "core.h"

void rd_observer_reset(rd_observer *o) {
    o->has_t = 0;
    ++o->dd_gen;
    ++o->pred_gen;
    ++o->err_gen;
}

/* The correction e (<= 0) of each of the K active pairs (ids `pairs`, d-dot `dd`). */
void rd_observer_correction(rd_observer *o, int K, const int *pairs, const double *dd,
                            double t, const rd_settings *s, double *out) {
    int has_dt = o->has_t;
    double dt = has_dt ? t - o->t : 0.0;
    if (!has_dt || !(0.0 < dt && dt <= s->obs_max_dt)) {
        ++o->dd_gen;
        ++o->pred_gen;
        ++o->err_gen;
    }
    int err_gen = o->err_gen + 1;          /* the new error map */
    for (int i = 0; i < K; ++i) {
        int k = pairs[i];
        out[i] = 0.0;
        if (has_dt && o->dd_stamp[k] == o->dd_gen && o->pred_stamp[k] == o->pred_gen) {
            double e = rd_mn(0.0, (dd[i] - o->dd[k]) / dt - o->pred[k]);
            e = rd_mx(e, -s->obs_max_corr);
            double filt = o->err_stamp[k] == o->err_gen ? o->err[k] : 0.0;
            out[i] = s->obs_smooth * filt + (1 - s->obs_smooth) * e;
        }
    }
    /* write the new maps after reading the old ones (a pair id appears once per call) */
    for (int i = 0; i < K; ++i) {
        int k = pairs[i];
        int had = has_dt && o->dd_stamp[k] == o->dd_gen && o->pred_stamp[k] == o->pred_gen;
        if (had) {
            o->err[k] = out[i];
            o->err_stamp[k] = err_gen;
        }
    }
    o->err_gen = err_gen;
    int dd_gen = o->dd_gen + 1;
    for (int i = 0; i < K; ++i) {
        o->dd[pairs[i]] = dd[i];
        o->dd_stamp[pairs[i]] = dd_gen;
    }
    o->dd_gen = dd_gen;
    o->t = t;
    o->has_t = 1;
}

void rd_observer_predicted(rd_observer *o, int K, const int *pairs, const double *ddd) {
    int gen = o->pred_gen + 1;
    for (int i = 0; i < K; ++i) {
        o->pred[pairs[i]] = ddd[i];
        o->pred_stamp[pairs[i]] = gen;
    }
    o->pred_gen = gen;
}
