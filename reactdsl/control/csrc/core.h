/* The native decision step: the controller of controller.py and the simulator of
   sim/simulator.py in C, one call per decision (native_core.py builds these tables from a
   Controller; every block here has its Python reference in the module named beside it). */
#ifndef RD_CORE_H
#define RD_CORE_H

#include "rd.h"
#include "rd_qp.h"

typedef int (*rd_casadi_fn)(const double **arg, double **res, long long *iw, double *w,
                            int mem);

/* One generated CasADi function, with the buffers of its Python CompiledFunction
   (codegen/compiled_function.py): inputs (q, qd, t) and 7 outputs (f, J, fd, fdd0, g, G,
   gd0). Sparse outputs are scattered into their dense column-major arrays. */
typedef struct {
    rd_casadi_fn fn;
    const double **arg;
    double **res;
    long long *iw;
    double *w;
    int mem;
    double *in[3];
    int nq;                      /* length of the q and qd inputs */
    int n_out;
    double *nz[7];
    const long long *idx[7];     /* nonzero positions in the dense array (NULL: dense) */
    int nnz[7];
    double *dense[7];
} rd_fn;

/* One mode: its function, row layout (position rows then velocity rows) and pairs. */
typedef struct {
    int fn;
    int nf, ng;
    const unsigned char *eq;      /* nf + ng: equality flag of each stacked row */
    int n_eq;
    const int *eq_rows;
    int n_in;
    const int *in_rows;           /* inequality rows, position and velocity level */
    int n_pin;
    const int *pin_rows;          /* position-level inequality rows */
    const rd_mode *coll;          /* NULL: no pairs */
    int nm;                       /* moving obstacles among its geometries */
    const int *m_slot, *m_geo;    /* their slot in coll's geometries, their index */
} rd_sigma;

/* What a (mode, target) pair keeps (controller.py, _Plan). */
typedef struct {
    int target;                   /* mode whose rows are the soft target (-1: none) */
    int config;                   /* 1: k_q' (configuration target q_t) */
    const double *q_t;
    int n_teq;
    const int *t_eq;              /* least-squares rows of the target */
    int n_tin;
    const int *t_in;              /* slackened rows of the target */
    int switch_to;                /* mode the tracker switches to (-1: none) */
} rd_plan;

/* The tree of one-coordinate joints (kinematics.c). */
typedef struct {
    int nj;
    const int *parent;
    const int *coord;
    const int *prismatic;
    const double *axis;
    const double *placement;
} rd_chain;

void rd_kinematics(const rd_chain *c, const double *q, const double *qd, int nv,
                   double *oMi, double *J, double *dJ, double *V);

typedef struct rd_distance rd_distance;
rd_distance *rd_distance_new(int ng, const int *kind, const double *param,
                             const double *swept, int np, const int *pa, const int *pb);
void rd_distance_free(rd_distance *d);
void rd_distance_reset(rd_distance *d);
int rd_distance_compute(rd_distance *d, int ng, const unsigned char *active,
                        const double *oMg, double *results, long stride, int fast);

/* Scalar settings of the controller and simulator (Python constants named beside). */
typedef struct {
    int nq;
    double tau, kp, kd, dt;
    double w_acc, w_slack, w_zero;
    double margin, zone, tau_c;                  /* collision: margin, D - margin, tau_c */
    double activation, braking_act;              /* D, a_act (barrier.py) */
    double fraction, min_braking, reserve, horizon;   /* barrier.py */
    double limit_fraction;                       /* limits.LIMIT_BRAKING_FRACTION */
    double rank_tol, fixed_tol;                  /* capacity.py */
    int refresh;                                 /* capacity.REFRESH */
    double gov_horizon, gov_step;                /* controller.GOVERNOR_* */
    double obs_max_dt, obs_max_corr, obs_smooth; /* drift_observer.py */
    double brake_weight, equality_weight;        /* fallback.py */
    double tol_p, tol_v;                         /* controller tolerance (tracking.py) */
    double goal_tol;                             /* goal.py: position tolerance */
    double eq_share;                             /* equality_governor.SHARE */
    int fast;                    /* 1: step.c's box bound and low-rank projector (0: as Python) */
    int brake_hold;              /* Controller.brake_hold: steps of a braking spell */
} rd_settings;

/* The collision world: kinematics, geometry placements and distances. */
typedef struct {
    rd_chain chain;
    int ng, npairs;
    const int *geo_joint;        /* ng: parent joint */
    const double *geo_place;     /* ng x 12: placement in the joint's frame */
    const int *geo_frame;        /* ng: moving frame (-1: none) */
    const double *geo_local;     /* ng x 12: placement in the moving frame */
    const double *geo_center;    /* ng x 3: bounding-sphere centre in the geometry's frame */
    const int *pair_a, *pair_b;  /* npairs */
    rd_distance *dist;
} rd_geometry;

/* Events of one call (sim/simulator.py Events, env info). */
typedef struct {
    int steps, braked, relaxed, clipped, switched, reached;
    long long qp_iterations;
    double min_distance;
    /* the last step (controller.StepResult) */
    int status;                  /* 0 solved, 1 braked, 2 relaxed, 3 clipped */
    int hard_rows, target_rows, collision_rows;
    double last_min_distance;
} rd_events;

/* The drift observer (drift_observer.py): per collision pair, the last d-dot, the
   predicted d-double-dot and the filtered error; an entry is present when its stamp equals
   the map's generation (a whole map is replaced by starting a new generation). */
typedef struct {
    int has_t;
    double t;
    double *dd, *pred, *err;
    int *dd_stamp, *pred_stamp, *err_stamp;
    int dd_gen, pred_gen, err_gen;
} rd_observer;

/* The null space of the mode's equality rows (capacity.py, NullSpace). */
typedef struct {
    int has_p, key, age, valid_key;
    double *P;                   /* n x n */
    double *V;                   /* rank x n: P = I - V'V */
    int rank;
    double *N;                   /* nullity x n: P = N'N */
    int nullity;
    double *coords;              /* n: coordinate capacities of P */
    double *work;                /* Jacobi SVD work */
} rd_nullspace;

/* What Python hands over (native_core.py, _Spec): the tables of a Controller; the
   arrays stay owned (and alive) on the Python side. */
typedef struct {
    rd_settings s;
    int n_modes;
    rd_fn *fns;                  /* one per mode */
    rd_sigma *modes;
    rd_fn *goal;                 /* goal_region (NULL: none) */
    const unsigned char *goal_eq;
    int goal_rows;
    const unsigned char *neighbours;   /* n_modes x n_modes */
    const double *box_table;     /* nq x 9 (limits.py, rd_box) */
    const double *accel;         /* nq: acceleration bounds */
    const double *accel_ns;      /* nq: max(accel, 1e-12) (NullSpace.accel) */
    const double *robot;         /* nq: 1.0 for robot coordinates */
    const double *wrap;          /* nq: 1.0 for unbounded angles (q - q' taken modulo 2 pi) */
    int has_geometry;
    rd_chain chain;
    int ng, npairs;
    const int *geo_joint;
    const double *geo_place, *geo_local, *geo_center;
    const int *geo_frame;
    const int *pair_a, *pair_b;
    const int *shape_kind;
    const double *shape_param, *shape_swept;
    int max_rows, max_pairs, max_geoms, max_slots;
} rd_spec;

/* Everything of one native controller + simulator. */
typedef struct {
    rd_spec sp;
    rd_settings s;
    rd_fn *fns;
    rd_sigma *modes;
    const double *box_table, *accel, *accel_ns, *robot, *wrap;
    double *box_coupled;         /* nq x 9: the table with coupled designs */
    rd_geometry geo_store;
    rd_geometry *geo;            /* NULL: no collision rows */
    /* state kept from step to step */
    int has_last;
    double last_t;
    double *last_qdd;
    rd_nullspace ns;
    rd_observer obs;
    int brake_left;                /* steps left of the braking spell (fallback.py) */
    int qp_n, qp_me, qp_mi;        /* the last main QP's size (rd_core_last_qp) */
    rd_qp main_qp, brake_qp;
    double *last_h;
    int last_h_n;
    /* work buffers */
    double *rows, *rhs, *trows, *trhs, *gov, *gov_rhs, *gov_drift, *gov_left;
    double *eqg_work, *eqg_y, *eqg_pinv, *eqg_b;   /* equality governor: Jacobi rows, y*,
                                                     A_s+, the rows' velocity products */
    int *gov_idx;
    double *qm, *qdm, *lb, *ub, *qdd;
    double *cap, *a_k, *tmp;
    unsigned char *fixed;          /* hard inequality rows the equalities fix (hard_rows) */
    double *oMi, *J, *dJ, *V, *oMg, *results, *vs, *centers, *vel, *wr;
    unsigned char *active;
    rd_world world;
    double *act, *speed, *d, *jd, *dd, *drift, *xa, *xb, *nrm, *mcv, *corr;
    int *near, *hit, *keep, *mslot, *pairs;
    double *u_all, *a_all, *b_all, *soft, *soft_rhs;
} rd_core;

int rd_fn_eval(rd_fn *f, const double *q, const double *qd, double t);
void rd_nullspace_reset(rd_nullspace *ns);
void rd_observer_reset(rd_observer *o);
void rd_observer_correction(rd_observer *o, int K, const int *pairs, const double *dd,
                            double t, const rd_settings *s, double *out);
void rd_observer_predicted(rd_observer *o, int K, const int *pairs, const double *ddd);
void rd_jacobi_rows(int m, int n, int w, double *U);
int rd_projector_rows(int m, int n, int w, double *U, double rank_tol, double *P, double *V);
int rd_projector(int m, int n, const double *A, const double *accel, double rank_tol,
                 double *work, double *P, double *V);
int rd_null_basis(int n, int k, const double *P, double *N, double *work);
int rd_controller_step(rd_core *c, int mode, const rd_plan *plan, const double *q,
                       const double *qd, double t, const double *flat, rd_events *ev);

#endif
