/* rb_integrator.h: internal interface of integrator.c (Butcher tables, a generic fixed-step
 * ERKStep wrapper, the engine integrator state). Not part of the public API (rb.h).
 *
 * SUNDIALS 6.4.1 (Debian 12) defect, sundials issue 311: ERKStep treats every table whose last
 * node c[s-1] is 1 as first-same-as-last (FSAL) and reuses F[s-1] = f(t+h, Y[s-1]) as the next
 * step's first stage, although Y[s-1] is y(n+1) only when the last row of A equals b. Such
 * tables (classical RK4, Heun-Euler, the ARK*-ERK tables, ...) silently lose order. rb_table_create
 * repairs them by appending one stage whose row is b (c = 1): the table is then truly FSAL.
 * With a postprocess-step function set, 6.4.1 never reuses the last stage (it re-evaluates f at
 * the processed y(n+1)): the repair is then still correct but costs one right-hand side per step
 * on the tables it touched (see rb_table_rhs_per_step).
 */
#ifndef RB_INTEGRATOR_H
#define RB_INTEGRATOR_H

#include "rb.h"

#include <stdio.h> /* arkode_butcher.h uses FILE without including it (6.4.1) */
#include <arkode/arkode_butcher.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RB_RKC_MAX_STAGES 200 /* stages of rkc1/rkc2 (beta ~ 2 s^2, 0.65 s^2) */

/* ---- Butcher tables -------------------------------------------------------------------------- */
typedef struct rb_table_info {
    const char *name; /* accepted name ("rk4", "zonneveld_5_3_4", "rkc2", ...) */
    int order;        /* q, the order of the method (proven by tests/test_integrator.c) */
    int stabilized;   /* 1: Runge-Kutta-Chebyshev family, the caller chooses the stages s */
    int min_stages;   /* stabilized: smallest s accepted */
    int arkode_id;    /* ARKODE_ERKTableID, or -1 for a table written here */
} rb_table_info;

/* The accepted tables: count, entry i (0 <= i < count), and look-up by name (NULL: unknown). */
int rb_table_count(void);
const rb_table_info *rb_table_get(int i);
const rb_table_info *rb_table_find(const char *name);

/* A new table by name; `stages` is used by the stabilized tables only (s >= min_stages). The
 * issue-311 repair is applied. 0, or -1 with err filled. Free with ARKodeButcherTable_Free. */
int rb_table_create(const char *name, int stages, ARKodeButcherTable *out, rb_error *err);
/* The same table without the repair (negative controls in the tests). */
int rb_table_create_unrepaired(const char *name, int stages, ARKodeButcherTable *out,
                               rb_error *err);

/* Last node 1 (6.4.1 then reuses the last stage), and last row of A equal to b (truly FSAL). */
int rb_table_last_node_one(ARKodeButcherTable B);
int rb_table_is_fsal(ARKodeButcherTable B);
/* New right-hand-side evaluations per fixed step on SUNDIALS 6.4.1 ERKStep: stages - 1 when the
 * last node is 1 and no postprocess-step function is set (the last stage is reused), else
 * stages. The first step costs one more. */
int rb_table_rhs_per_step(ARKodeButcherTable B, int postprocess);

/* Stability function R(z) = 1 + z b^T (I - z A)^-1 1 at a real z (explicit tables). */
double rb_table_stability_function(ARKodeButcherTable B, double z);
/* Real negative stability interval beta: |R(z)| <= 1 on [-beta, 0], found by a scan along the
 * negative real axis and bisection to 1e-10 relative. */
double rb_table_real_stability(ARKodeButcherTable B);
/* Stabilized tables: smallest s with beta(s) * safety >= h_rho (h times the spectral radius),
 * beta computed as above; -1 for an unknown or non-stabilized name, or above RB_RKC_MAX_STAGES. */
int rb_table_min_stages(const char *name, double h_rho, double safety);

/* ---- generic fixed-step ERKStep wrapper (used by the engine and by the tests) ---------------- */
/* ydot = f(t, y): 0 ok, > 0 recoverable failure (the step fails), < 0 fatal. */
typedef int (*rb_erk_rhs_fn)(double t, const double *y, double *ydot, void *user);
/* Called on y(n+1) after each accepted step (may modify y). */
typedef void (*rb_erk_post_fn)(double t, double *y, void *user);

typedef struct rb_erk rb_erk;

/* Fixed-step ERKStep on the caller's array y (n entries, wrapped, updated after each step) from
 * t0 with the named table and step h. post may be NULL. NULL with err on failure. Allocates;
 * the first step allocates the stage vectors, no later step allocates. */
rb_erk *rb_erk_create(int n, double *y, double t0, const char *table, int stages, double h,
                      rb_erk_rhs_fn f, rb_erk_post_fn post, void *user, rb_error *err);
/* The same with a table built by the caller (copied; the caller keeps B). */
rb_erk *rb_erk_create_table(int n, double *y, double t0, ARKodeButcherTable B, double h,
                            rb_erk_rhs_fn f, rb_erk_post_fn post, void *user, rb_error *err);
/* One step of length h (changes the fixed step when h differs). On success *t is the new time
 * and y the new state: returns 0. On failure y and the integrator's time are left at the last
 * step and the ARKODE flag (< 0) is returned. */
int rb_erk_step(rb_erk *e, double h, double *t);
/* Restart at (t, y) with y the current array: the first stage is recomputed (no allocation). */
int rb_erk_reset(rb_erk *e, double t);
long rb_erk_nrhs(const rb_erk *e);                /* f evaluations so far */
int rb_erk_stages(const rb_erk *e);               /* stages of the (repaired) table */
ARKodeButcherTable rb_erk_table(const rb_erk *e); /* the table in use (owned by e) */
void rb_erk_free(rb_erk *e);

/* Euler parameters of every body of y back to unit norm (after each step). */
void rb_renormalise(const rb_model *m, double *y);

/* ---- the spectral radius by power iteration (integrator.c) ---------------------------------- */
/* out = f(y): 0 ok, nonzero failure. */
typedef int (*rb_vec_fn)(void *user, const double *y, double *out);
/* Spectral radius of df/dy at y by nonlinear power iteration on finite-difference products
 * (RKC's spcrad), n entries; work (3 n), the last direction left as a unit vector in work + n.
 * thorough: at least 12 iterations and three ratios in a row within 1e-3. 0 or -1. */
int rb_power_radius(int n, const double *y, rb_vec_fn f, void *user, double *work, int thorough,
                    double *rho, int *converged);

/* ---- the multirate rkc2 (mrkc.c, integrator table name "mrkc2") ------------------------------ */
#define RB_MRKC_NAME "mrkc2"
typedef struct rb_mrkc rb_mrkc;
/* The fast partition, stages and frozen-operator data for m at the state in d (allocates; start
 * up only). *stab gets the slow partition's radius, stages, interval and substeps. NULL with
 * err when no stable configuration exists or a configured one is unstable. */
rb_mrkc *rb_mrkc_create(const rb_model *m, rb_data *d, rb_stability *stab, rb_error *err);
/* One tick of length h in n substeps (no allocation). 0, or RB_STEP_FAILED. */
int rb_mrkc_step(rb_mrkc *mr, const rb_model *m, rb_data *d, double h, int n);
/* Forget the frozen operator (the next step refreshes it at the state in d). */
void rb_mrkc_restart(rb_mrkc *mr);
void rb_mrkc_free(rb_mrkc *mr, rb_data *d);
/* What it chose: fast joints (indices into m->joint, up to cap), their count is returned;
 * slow stages, fast rhs per step, radii of the partitions, fast rhs so far. */
typedef struct rb_mrkc_info {
    int nfast, slow_stages, fast_per_step; /* fast joints, slow stages, fast rhs a step */
    int peak_stages, max_stages;           /* most slow stages since init; the ladder's top */
    long raises, saturated;                /* slow stage raises; needs above the ladder */
    long jvps;                             /* the running estimate's products */
    double rho_run;                        /* its slow radius now (1/s) */
    double rho_full, rho_slow, rho_fast;
    long nfast_rhs;
} rb_mrkc_info;
int rb_mrkc_get(const rb_mrkc *mr, rb_mrkc_info *info, int *fast, int cap);

/* ---- the engine integrator (d->integ) -------------------------------------------------------- */
typedef struct rb_integ {
    rb_erk *erk;
    rb_mrkc *mr;       /* the multirate integrator (table "mrkc2"), erk is NULL then */
    const rb_model *m; /* for the callbacks, refreshed by every rb_step */
    rb_data *d;
    const rb_table_info *info;
    int stages;        /* stages s of a stabilized table (0 otherwise) */
    int substeps;      /* substeps per tick (configured or chosen) */
    double h;          /* current substep (s) */
    rb_stability stab; /* estimate made by rb_integrator_init */
    int oscillatory;   /* the fastest modes looked complex (power iteration cycled) */
    double *work;      /* (4 ny): stable-step estimate scratch (3 ny), then ylast */
    double *ylast;     /* (ny) d->y after the last rb_step: a change made outside restarts */
    double tlast;      /* d->t after the last rb_step */
    /* The running stable-step estimate (rb.h, rb_integ_status): a power iteration warm-started
     * from the last dominant direction, one Jacobian-vector product at a time at fixed tick
     * counts, and a ladder of integrators, one per stage count, made at init. */
    rb_erk **ladder;    /* (lad_hi - lad_lo + 1) integrators, stages lad_lo..lad_hi, or NULL */
    double *lad_beta;   /* (same) their real stability intervals */
    int lad_lo, lad_hi; /* stage range of the ladder; lad_lo is the start-up choice */
    int adapt;          /* 1: the stages follow the running estimate (stabilized, stages auto) */
    int every;          /* ticks between products while tracking (<= 0: no running estimate) */
    long ticks;         /* rb_step calls since init */
    long next_jvp;      /* tick of the next product */
    int capture;        /* 1: engine_rhs copies the next f(t, y) into jv_f0 */
    int jvp_due;        /* a product started this tick (jv_fv holds f(t, y + e v)) */
    int burst;          /* products left at one per tick (after init, a raise or a rise) */
    double jv_eps;      /* perturbation norm of the product in progress */
    double *jv_v;       /* (ny) unit direction (the last estimate of the dominant vector) */
    double *jv_fv;      /* (ny) f(t, y + eps v) */
    double *jv_f0;      /* (ny) f(t, y) as the step's first stage computed it */
    double *jv_v0;      /* (ny) the direction at init (rb_integrator_restart) */
    double hist[4];     /* the last ratios |J v| (1/s), newest at hist[0] */
    int nhist;
    int low_count;      /* consecutive decisions that would allow fewer stages */
    uint32_t seed;      /* xorshift state of the direction's small random admixture */
    double latent;      /* rb_tire_latent_root at the end of the last tick (1/s) */
    rb_integ_status st; /* what rb_integrator_status reports */
} rb_integ;

/* The stable step (rb_stable_step) divides the table's real stability interval by the spectral
 * radius. For the classical tables that also covers a dominant complex pair (RK4: imaginary
 * interval 2.83, real 2.79); the RKC region is a thin strip along the negative real axis, so
 * for RKC it holds only for (nearly) real fast eigenvalues, e.g. overdamped bushings. */

/* rb_reference_integrate_method and enum rb_reference_method are public: rb.h. */

#ifdef __cplusplus
}
#endif
#endif
