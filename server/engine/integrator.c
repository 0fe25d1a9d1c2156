/* integrator.c: Butcher tables (with the SUNDIALS 6.4.1 FSAL repair), Runge-Kutta-Chebyshev
 * tables, a fixed-step ERKStep wrapper, the engine integrator with its substeps, the stable-step
 * estimate, and the variable-step reference run (CVODE BDF or adaptive Dormand-Prince). */
#include "rb_integrator.h"
#include "rb_internal.h"

#include <arkode/arkode_butcher_erk.h>
#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <float.h>
#include <stdatomic.h>
#include <math.h>
#include <nvector/nvector_serial.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

/* ---- the table registry ---------------------------------------------------------------------- */

/* Every table accepted here has passed the convergence-order test of tests/test_integrator.c.
 * Not accepted: none of the 6.4.1 ERK tables had to be dropped. */
static const rb_table_info table_list[] = {
    {"euler", 1, 0, 0, -1},
    {"midpoint", 2, 0, 0, -1},
    {"ralston", 2, 0, 0, -1},
    {"heun_euler", 2, 0, 0, ARKODE_HEUN_EULER_2_1_2},
    {"bogacki_shampine", 3, 0, 0, ARKODE_BOGACKI_SHAMPINE_4_2_3},
    {"ark324", 3, 0, 0, ARKODE_ARK324L2SA_ERK_4_2_3},
    {"knoth_wolke", 3, 0, 0, ARKODE_KNOTH_WOLKE_3_3},
    {"rk4", 4, 0, 0, -1},
    {"zonneveld_5_3_4", 4, 0, 0, ARKODE_ZONNEVELD_5_3_4},
    {"ark436", 4, 0, 0, ARKODE_ARK436L2SA_ERK_6_3_4},
    {"ark437", 4, 0, 0, ARKODE_ARK437L2SA_ERK_7_3_4},
    {"sayfy_aburub", 4, 0, 0, ARKODE_SAYFY_ABURUB_6_3_4},
    {"cash_karp", 5, 0, 0, ARKODE_CASH_KARP_6_4_5},
    {"fehlberg", 5, 0, 0, ARKODE_FEHLBERG_6_4_5},
    {"dormand_prince", 5, 0, 0, ARKODE_DORMAND_PRINCE_7_4_5},
    {"ark548", 5, 0, 0, ARKODE_ARK548L2SA_ERK_8_4_5},
    {"ark548b", 5, 0, 0, ARKODE_ARK548L2SAb_ERK_8_4_5},
    {"verner", 6, 0, 0, ARKODE_VERNER_8_5_6},
    {"fehlberg_13_7_8", 8, 0, 0, ARKODE_FEHLBERG_13_7_8},
    {"rkc1", 1, 1, 1, -1},
    {"rkc2", 2, 1, 2, -1},
};
#define NTABLE ((int)(sizeof table_list / sizeof table_list[0]))

int rb_table_count(void)
{
    return NTABLE;
}

const rb_table_info *rb_table_get(int i)
{
    return i >= 0 && i < NTABLE ? &table_list[i] : NULL;
}

const rb_table_info *rb_table_find(const char *name)
{
    for (int i = 0; name && i < NTABLE; i++)
        if (!strcmp(table_list[i].name, name)) return &table_list[i];
    return NULL;
}

/* The accepted names, comma separated, for error messages. */
static const char *table_names(void)
{
    static char buf[512];
    if (!buf[0]) {
        size_t n = 0;
        for (int i = 0; i < NTABLE && n < sizeof buf; i++)
            n += (size_t)snprintf(buf + n, sizeof buf - n, "%s%s", i ? ", " : "",
                                  table_list[i].name);
    }
    return buf;
}

/* Tables written here (classical, from Hairer, Norsett & Wanner I, II.1). */
static ARKodeButcherTable table_classic(const char *name)
{
    if (!strcmp(name, "euler")) {
        double c[1] = {0}, A[1] = {0}, b[1] = {1};
        return ARKodeButcherTable_Create(1, 1, 0, c, A, b, NULL);
    }
    if (!strcmp(name, "midpoint")) {
        double c[2] = {0, 0.5}, A[4] = {0, 0, 0.5, 0}, b[2] = {0, 1};
        return ARKodeButcherTable_Create(2, 2, 0, c, A, b, NULL);
    }
    if (!strcmp(name, "ralston")) {
        double c[2] = {0, 2.0 / 3.0}, A[4] = {0, 0, 2.0 / 3.0, 0}, b[2] = {0.25, 0.75};
        return ARKodeButcherTable_Create(2, 2, 0, c, A, b, NULL);
    }
    if (!strcmp(name, "rk4")) {
        double c[4] = {0, 0.5, 0.5, 1};
        double A[16] = {0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 1, 0};
        double b[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};
        return ARKodeButcherTable_Create(4, 4, 0, c, A, b, NULL);
    }
    return NULL;
}

/* Runge-Kutta-Chebyshev of order 1 or 2 with s stages as an ERK table (tech-reference f;
 * Verwer, Hundsdorfer & Sommeijer 1990; Sommeijer, Shampine & Verwer 1998). The Butcher rows
 * follow the stage recurrence: A[j] = mu_j A[j-1] + nu_j A[j-2] + mut_j e_(j-1) + gt_j e_0. */
static ARKodeButcherTable table_rkc(int order, int s)
{
    double eps = order == 1 ? 0.05 : 2.0 / 13.0;
    double w0 = 1.0 + eps / ((double)s * s);
    size_t n1 = (size_t)s + 1;
    double *buf = calloc(5 * n1 + n1 * n1 + (size_t)s * (size_t)s + 2 * (size_t)s, sizeof(double));
    if (!buf) return NULL;
    double *T = buf, *T1 = T + n1, *T2 = T1 + n1, *bj = T2 + n1, *aj = bj + n1;
    double *A = aj + n1;      /* (s + 1) x (s + 1): rows 0..s-1 stages, row s weights */
    double *Ae = A + n1 * n1; /* s x s ERK matrix */
    double *c = Ae + (size_t)s * s, *b = c + s;
    T[0] = 1, T[1] = w0, T1[1] = 1; /* T1 = T', T2 = T'' */
    for (int j = 2; j <= s; j++) {
        T[j] = 2 * w0 * T[j - 1] - T[j - 2];
        T1[j] = 2 * T[j - 1] + 2 * w0 * T1[j - 1] - T1[j - 2];
        T2[j] = 4 * T1[j - 1] + 2 * w0 * T2[j - 1] - T2[j - 2];
    }
    double w1;
    if (order == 1) {
        w1 = T[s] / T1[s];
        for (int j = 0; j <= s; j++)
            bj[j] = 1.0 / T[j];
    } else {
        w1 = T1[s] / T2[s];
        for (int j = 2; j <= s; j++)
            bj[j] = T2[j] / (T1[j] * T1[j]);
        bj[0] = bj[1] = bj[2];
    }
    for (int j = 0; j <= s; j++)
        aj[j] = 1.0 - bj[j] * T[j];
    A[n1 * 1 + 0] = bj[1] * w1;
    for (int j = 2; j <= s; j++) {
        double mu = 2 * bj[j] * w0 / bj[j - 1], nu = -bj[j] / bj[j - 2];
        double mut = 2 * bj[j] * w1 / bj[j - 1], gt = order == 2 ? -aj[j - 1] * mut : 0.0;
        double *r = A + n1 * j, *r1 = r - n1, *r2 = r1 - n1;
        for (int k = 0; k < j; k++)
            r[k] = mu * r1[k] + nu * r2[k];
        r[j - 1] += mut;
        r[0] += gt;
    }
    for (int j = 0; j < s; j++) {
        for (int k = 0; k < j; k++) {
            Ae[j * s + k] = A[n1 * j + k];
            c[j] += A[n1 * j + k];
        }
        b[j] = A[n1 * s + j];
    }
    ARKodeButcherTable B = ARKodeButcherTable_Create(s, order, 0, c, Ae, b, NULL);
    free(buf);
    return B;
}

int rb_table_last_node_one(ARKodeButcherTable B)
{
    /* the test of arkode_erkstep.c in 6.4.1 (|c[s-1] - 1| <= TINY = 1e-10) */
    return fabs(B->c[B->stages - 1] - 1.0) <= 1e-10;
}

int rb_table_is_fsal(ARKodeButcherTable B)
{
    int s = B->stages;
    if (!rb_table_last_node_one(B)) return 0;
    for (int k = 0; k < s; k++)
        if (fabs(B->A[s - 1][k] - B->b[k]) > 1e-14) return 0;
    return 1;
}

int rb_table_rhs_per_step(ARKodeButcherTable B, int postprocess)
{
    return (!postprocess && rb_table_last_node_one(B)) ? B->stages - 1 : B->stages;
}

/* Issue 311: append the row b (c = 1) to a table whose last node is 1 but is not FSAL. */
static ARKodeButcherTable repair_fsal(ARKodeButcherTable B)
{
    int s = B->stages, S = s + 1, emb = B->d != NULL;
    double *buf = calloc((size_t)(S * S + 3 * S), sizeof(double));
    if (!buf) return NULL;
    double *A = buf, *c = A + S * S, *b = c + S, *d = b + S;
    for (int j = 0; j < s; j++) {
        for (int k = 0; k < s; k++)
            A[j * S + k] = B->A[j][k];
        c[j] = B->c[j];
        b[j] = B->b[j];
        if (emb) d[j] = B->d[j];
    }
    for (int k = 0; k < s; k++)
        A[s * S + k] = B->b[k];
    c[s] = 1.0;
    ARKodeButcherTable R =
        ARKodeButcherTable_Create(S, B->q, emb ? B->p : 0, c, A, b, emb ? d : NULL);
    free(buf);
    return R;
}

static int table_make(const char *name, int stages, int repair, ARKodeButcherTable *out,
                      rb_error *err)
{
    *out = NULL;
    const rb_table_info *info = rb_table_find(name);
    if (!info)
        return rb_error_set(err, NULL, 0, 0, "unknown integrator table '%s' (accepted: %s)",
                            name ? name : "(null)", table_names());
    ARKodeButcherTable B;
    if (info->stabilized) {
        if (stages < info->min_stages || stages > RB_RKC_MAX_STAGES)
            return rb_error_set(err, NULL, 0, 0, "table '%s' needs %d <= stages <= %d (got %d)",
                                name, info->min_stages, RB_RKC_MAX_STAGES, stages);
        B = table_rkc(info->order, stages);
    } else if (info->arkode_id >= 0) {
        B = ARKodeButcherTable_LoadERK((ARKODE_ERKTableID)info->arkode_id);
    } else {
        B = table_classic(name);
    }
    if (!B) return rb_error_set(err, NULL, 0, 0, "table '%s': out of memory", name);
    if (repair && rb_table_last_node_one(B) && !rb_table_is_fsal(B)) {
        ARKodeButcherTable R = repair_fsal(B);
        ARKodeButcherTable_Free(B);
        if (!R) return rb_error_set(err, NULL, 0, 0, "table '%s': out of memory", name);
        B = R;
    }
    *out = B;
    return 0;
}

int rb_table_create(const char *name, int stages, ARKodeButcherTable *out, rb_error *err)
{
    return table_make(name, stages, 1, out, err);
}

int rb_table_create_unrepaired(const char *name, int stages, ARKodeButcherTable *out, rb_error *err)
{
    return table_make(name, stages, 0, out, err);
}

/* R(z) with g (stages) as workspace: g = (I - z A)^-1 1 by forward substitution (A strictly
 * lower triangular). */
static double stability_function(ARKodeButcherTable B, double z, double *g)
{
    double R = 1.0;
    for (int i = 0; i < B->stages; i++) {
        double acc = 0;
        for (int j = 0; j < i; j++)
            acc += B->A[i][j] * g[j];
        g[i] = 1.0 + z * acc;
        R += z * B->b[i] * g[i];
    }
    return R;
}

double rb_table_stability_function(ARKodeButcherTable B, double z)
{
    double *g = malloc(sizeof(double) * (size_t)B->stages);
    double R = g ? stability_function(B, z, g) : NAN;
    free(g);
    return R;
}

double rb_table_real_stability(ARKodeButcherTable B)
{
    int s = B->stages;
    for (int i = 0; i < s; i++)
        for (int j = i; j < s; j++)
            if (B->A[i][j] != 0.0) return NAN; /* not explicit */
    /* An explicit s-stage method has beta <= 2 s^2 (the Chebyshev bound). The scan step is
     * 1e-3 max(|z|, 1): an excursion of |R| above 1 narrower than that would be missed. The
     * damped Chebyshev tables stay below 1 - eps/3 inside their interval, and the classical
     * tables cross |R| = 1 cleanly, so the first crossing found is the boundary. */
    double zmax = 2.0 * s * s + 1.0, lo = 0.0, hi = 0.0, tol = 1e-12;
    double *g = malloc(sizeof(double) * (size_t)s);
    if (!g) return NAN;
    for (;;) {
        hi = lo + 1e-3 * fmax(lo, 1.0);
        if (hi > zmax) {
            free(g);
            return zmax;
        }
        if (fabs(stability_function(B, -hi, g)) > 1.0 + tol) break;
        lo = hi;
    }
    while (hi - lo > 1e-10 * hi) {
        double mid = 0.5 * (lo + hi);
        if (fabs(stability_function(B, -mid, g)) > 1.0 + tol)
            hi = mid;
        else
            lo = mid;
    }
    free(g);
    return lo;
}

/* Real stability interval of a stabilized table with s stages (NAN on failure). A pure function
 * of (order, s), cached for the process: the scan and bisection cost about 1 ms a table at 20
 * stages, and every init asks for its whole ladder. Threads may fill an entry at once: they
 * store the same bits, atomically. */
static double rkc_interval(const rb_table_info *info, int s)
{
    static _Atomic double cache[2][RB_RKC_MAX_STAGES + 1];
    int o = info->order == 1 ? 0 : 1, ok = s >= 1 && s <= RB_RKC_MAX_STAGES;
    if (ok) {
        double c = atomic_load_explicit(&cache[o][s], memory_order_relaxed);
        if (c > 0) return c;
    }
    ARKodeButcherTable B;
    if (table_make(info->name, s, 1, &B, NULL)) return NAN;
    double beta = rb_table_real_stability(B);
    ARKodeButcherTable_Free(B);
    if (ok && beta > 0) atomic_store_explicit(&cache[o][s], beta, memory_order_relaxed);
    return beta;
}

/* Smallest s with beta(s) * safety >= h_rho, or -1 above RB_RKC_MAX_STAGES. beta(s) grows with
 * s; start from the asymptotic law and walk to the exact answer. */
static int rkc_stages_for(const rb_table_info *info, double h_rho, double safety)
{
    double cst = info->order == 1 ? 2.0 - 4.0 * 0.05 / 3.0 : 0.65;
    int s = (int)ceil(sqrt(h_rho / (safety * cst)));
    if (s < info->min_stages) s = info->min_stages;
    if (s > RB_RKC_MAX_STAGES) s = RB_RKC_MAX_STAGES;
    if (rkc_interval(info, s) * safety >= h_rho) {
        while (s > info->min_stages && rkc_interval(info, s - 1) * safety >= h_rho)
            s--;
        return s;
    }
    while (++s <= RB_RKC_MAX_STAGES)
        if (rkc_interval(info, s) * safety >= h_rho) return s;
    return -1;
}

int rb_table_min_stages(const char *name, double h_rho, double safety)
{
    const rb_table_info *info = rb_table_find(name);
    if (!info || !info->stabilized || !(safety > 0)) return -1;
    return rkc_stages_for(info, h_rho, safety);
}

/* ---- the generic fixed-step ERKStep wrapper -------------------------------------------------- */

/* ERKStep forms every stage as one linear combination z = sum_j c_j X_j of the previous stages'
 * derivatives (tech-reference f: an s-stage RKC table costs O(s^2) vector passes). The serial
 * N_Vector's own fused version streams z once per vector; for our state (a few hundred doubles)
 * that is load/store bound. This one keeps a block of z in registers and runs the vectors inside
 * it, so z is written once. The sum runs over j in the same order as the serial version
 * (c_0 X_0, then + c_j X_j), in separate multiplies and adds (no contraction into FMA: the
 * result does not depend on the machine's instruction set), so it is bitwise equal to it. */
#define RB_LC_BLOCK 8
static int rb_nv_linear_combination(int nvec, realtype *c, N_Vector *X, N_Vector z)
{
    const sunindextype n = NV_LENGTH_S(z);
    realtype *zd = NV_DATA_S(z);
    enum { NMAX = RB_RKC_MAX_STAGES + 2 }; /* the stages, y_n, and a repaired table's extra row */
    const realtype *xd[NMAX];
    if (nvec < 1 || nvec > NMAX) return -1;
    for (int j = 0; j < nvec; j++)
        xd[j] = NV_DATA_S(X[j]);
    sunindextype i = 0;
    for (; i + RB_LC_BLOCK <= n; i += RB_LC_BLOCK) {
        realtype acc[RB_LC_BLOCK];
#pragma GCC ivdep
        for (int k = 0; k < RB_LC_BLOCK; k++)
            acc[k] = c[0] * xd[0][i + k];
        for (int j = 1; j < nvec; j++) {
            const realtype cj = c[j], *x = xd[j] + i;
#pragma GCC ivdep
            for (int k = 0; k < RB_LC_BLOCK; k++) {
                realtype p = cj * x[k];
                acc[k] = acc[k] + p;
            }
        }
        for (int k = 0; k < RB_LC_BLOCK; k++)
            zd[i + k] = acc[k];
    }
    for (; i < n; i++) {
        realtype a = c[0] * xd[0][i];
        for (int j = 1; j < nvec; j++) {
            realtype p = c[j] * xd[j][i];
            a = a + p;
        }
        zd[i] = a;
    }
    return 0;
}

struct rb_erk {
    SUNContext ctx;
    N_Vector y; /* wraps the caller's array */
    void *mem;
    ARKodeButcherTable B;
    rb_erk_rhs_fn f;
    rb_erk_post_fn post;
    void *user;
    double t, h;
    long nrhs;
};

static int erk_rhs(realtype t, N_Vector y, N_Vector ydot, void *ud)
{
    rb_erk *e = ud;
    e->nrhs++;
    int r = e->f(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot), e->user);
    return r > 0 ? 1 : r; /* > 0: recoverable, the step fails (ERKStep cannot retry it) */
}

static int erk_post(realtype t, N_Vector y, void *ud)
{
    rb_erk *e = ud;
    e->post(t, N_VGetArrayPointer(y), e->user);
    return 0;
}

/* ARKODE's default handler prints to stderr: failures are reported by return codes here. */
static void erk_silent(int code, const char *module, const char *fn, char *msg, void *ud)
{
    (void)code, (void)module, (void)fn, (void)msg, (void)ud;
}

void rb_erk_free(rb_erk *e)
{
    if (!e) return;
    if (e->mem) ERKStepFree(&e->mem);
    if (e->y) N_VDestroy(e->y);
    if (e->B) ARKodeButcherTable_Free(e->B);
    if (e->ctx) SUNContext_Free(&e->ctx);
    free(e);
}

rb_erk *rb_erk_create_table(int n, double *y, double t0, ARKodeButcherTable B, double h,
                            rb_erk_rhs_fn f, rb_erk_post_fn post, void *user, rb_error *err)
{
    if (n <= 0 || !y || !B || !f || !(h > 0)) {
        rb_error_set(err, NULL, 0, 0, "rb_erk: bad arguments (n %d, h %g)", n, h);
        return NULL;
    }
    rb_erk *e = calloc(1, sizeof *e);
    if (e && !SUNContext_Create(NULL, &e->ctx) && (e->y = N_VMake_Serial(n, y, e->ctx)))
        e->y->ops->nvlinearcombination = rb_nv_linear_combination; /* ERKStep's clones copy it */
    if (!e || !e->y || !(e->B = ARKodeButcherTable_Copy(B)) ||
        !(e->mem = ERKStepCreate(erk_rhs, t0, e->y, e->ctx))) {
        rb_error_set(err, NULL, 0, 0, "rb_erk: cannot create the ERKStep integrator");
        rb_erk_free(e);
        return NULL;
    }
    e->f = f, e->post = post, e->user = user, e->t = t0, e->h = h;
    int flag = ERKStepSetErrHandlerFn(e->mem, erk_silent, NULL);
    if (!flag) flag = ERKStepSetUserData(e->mem, e);
    if (!flag) flag = ERKStepSetTable(e->mem, e->B);
    if (!flag) flag = ERKStepSetFixedStep(e->mem, h);
    if (!flag && post) flag = ERKStepSetPostprocessStepFn(e->mem, erk_post);
    if (flag) {
        char *what = ERKStepGetReturnFlagName(flag); /* allocated by SUNDIALS */
        rb_error_set(err, NULL, 0, 0, "rb_erk: ERKStep set-up failed (%s)", what ? what : "?");
        free(what);
        rb_erk_free(e);
        return NULL;
    }
    return e;
}

rb_erk *rb_erk_create(int n, double *y, double t0, const char *table, int stages, double h,
                      rb_erk_rhs_fn f, rb_erk_post_fn post, void *user, rb_error *err)
{
    ARKodeButcherTable B;
    if (rb_table_create(table, stages, &B, err)) return NULL;
    rb_erk *e = rb_erk_create_table(n, y, t0, B, h, f, post, user, err);
    ARKodeButcherTable_Free(B);
    return e;
}

int rb_erk_step(rb_erk *e, double h, double *t)
{
    if (h != e->h) {
        int flag = ERKStepSetFixedStep(e->mem, h);
        if (flag) return flag < 0 ? flag : -flag;
        e->h = h;
    }
    realtype tret = e->t;
    int flag = ERKStepEvolve(e->mem, e->t + h, e->y, &tret, ARK_ONE_STEP);
    if (flag < 0) return flag; /* y and the integrator stay at e->t */
    e->t = tret;
    if (t) *t = tret;
    return 0;
}

int rb_erk_reset(rb_erk *e, double t)
{
    e->t = t;
    return ERKStepReset(e->mem, t, e->y);
}

long rb_erk_nrhs(const rb_erk *e)
{
    return e->nrhs;
}
int rb_erk_stages(const rb_erk *e)
{
    return e->B->stages;
}
ARKodeButcherTable rb_erk_table(const rb_erk *e)
{
    return e->B;
}

/* ---- the engine integrator ------------------------------------------------------------------- */

void rb_renormalise(const rb_model *m, double *y)
{
    for (int k = 0; k < m->nbody; k++) {
        double *p = y + 7 * k + 3;
        double n = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]);
        if (n > 0)
            for (int i = 0; i < 4; i++)
                p[i] /= n;
    }
}

static int engine_rhs(double t, const double *y, double *ydot, void *user)
{
    rb_integ *in = user;
    int r = rb_rhs(in->m, in->d, t, y, ydot); /* counts nrhs and non-finite values */
    if (in->capture) {
        /* the first stage after the restart rb_step made: f(t, y) at the tick's start, the
         * base of the running estimate's product (checked, not assumed) */
        in->capture = 0;
        if (!r && t == in->d->t && !memcmp(y, in->d->y, sizeof(double) * (size_t)in->m->ny))
            memcpy(in->jv_f0, ydot, sizeof(double) * (size_t)in->m->ny);
        else
            in->jvp_due = 0;
    }
    return r;
}

static void engine_post(double t, double *y, void *user)
{
    (void)t;
    rb_renormalise(((rb_integ *)user)->m, y);
}

void rb_integrator_free(rb_data *d)
{
    if (!d || !d->integ) return;
    rb_integ *in = d->integ;
    rb_mrkc_free(in->mr, d);
    if (in->ladder) {
        for (int k = 0; k <= in->lad_hi - in->lad_lo; k++)
            rb_erk_free(in->ladder[k]); /* in->erk is one of them */
    } else {
        rb_erk_free(in->erk);
    }
    free(in->ladder);
    free(in->lad_beta);
    free(in->jv_v);
    free(in->work);
    free(in);
    d->integ = NULL;
}

/* The single-rate table the engine integrator runs: the model's, or rkc2 for "mrkc2" on a model
 * without a bushing joint (nothing to split: the multirate step would be rkc2's). */
static const char *single_table(const rb_model *m)
{
    return strcmp(m->integ.table, RB_MRKC_NAME) ? m->integ.table : "rkc2";
}

static double safety_of(const rb_model *m)
{
    return m->integ.safety > 0 && m->integ.safety <= 1 ? m->integ.safety : 0.8;
}

/* rb_integrator.h */
int rb_power_radius(int n, const double *y, rb_vec_fn f, void *user, double *work, int thorough,
                    double *rho, int *converged)
{
    /* thorough (the running estimate's start): at least 12 iterations and three ratios in a
     * row within 1e-3; two ratios after 3 iterations stopped the 10 km/h ideal car at 242 1/s
     * of its 2.8e4 (wheel spin, Cs R^2 / (I V)) */
    enum { MAXIT = 100, TAIL = 20 };
    const int maxit = thorough ? 100 : 50, minit = thorough ? 12 : 2;
    double *fn = work, *v = work + n, *fv = work + 2 * n, hist[MAXIT];
    if (f(user, y, fn)) return -1;
    double ynrm = 0, vnrm = 0;
    for (int i = 0; i < n; i++)
        ynrm += y[i] * y[i];
    ynrm = sqrt(ynrm);
    double dyn = sqrt(DBL_EPSILON) * (ynrm > 0 ? ynrm : 1.0);
    uint32_t seed = 2463534242u; /* fixed start: reproducible estimates */
    for (int i = 0; i < n; i++) {
        seed ^= seed << 13, seed ^= seed >> 17, seed ^= seed << 5;
        v[i] = 0.5 + (double)(seed >> 8) / (double)(1u << 24);
        if (i & 1) v[i] = -v[i];
        vnrm += v[i] * v[i];
    }
    vnrm = sqrt(vnrm);
    for (int i = 0; i < n; i++)
        v[i] = y[i] + v[i] * (dyn / vnrm);
    int it, done = 0;
    double sigma = 0;
    for (it = 0; it < maxit && !done; it++) {
        if (f(user, v, fv)) return -1;
        double dfn = 0;
        for (int i = 0; i < n; i++)
            dfn += (fv[i] - fn[i]) * (fv[i] - fn[i]);
        dfn = sqrt(dfn);
        double prev = sigma;
        sigma = dfn / dyn;
        hist[it] = sigma;
        if (dfn == 0.0 || (it >= minit && fabs(sigma - prev) <= 1e-3 * sigma &&
                           (!thorough || fabs(prev - hist[it - 2]) <= 1e-3 * prev)))
            done = 1;
        if (dfn > 0)
            for (int i = 0; i < n; i++)
                v[i] = y[i] + (fv[i] - fn[i]) * (dyn / dfn);
    }
    if (!done) {
        double lsum = 0;
        for (int k = maxit - TAIL; k < maxit; k++)
            lsum += log(hist[k] > 0 ? hist[k] : DBL_MIN);
        sigma = exp(lsum / TAIL);
    }
    *rho = sigma;
    *converged = done;
    /* leave the last direction, as a unit vector, in work + n (the running estimate's start) */
    vnrm = 0;
    for (int i = 0; i < n; i++)
        v[i] = (v[i] - y[i]) / dyn, vnrm += v[i] * v[i];
    vnrm = sqrt(vnrm);
    for (int i = 0; i < n; i++)
        v[i] = vnrm > 0 && isfinite(vnrm) ? v[i] / vnrm : 0.0;
    return 0;
}

typedef struct rhs_at {
    const rb_model *m;
    rb_data *d;
} rhs_at;

static int rhs_at_t(void *user, const double *y, double *out)
{
    rhs_at *a = user;
    return rb_rhs(a->m, a->d, a->d->t, y, out);
}

/* Spectral radius of df/dy at (d->t, d->y): nonlinear power iteration on finite-difference
 * Jacobian-vector products, as in RKC's spcrad (Sommeijer, Shampine & Verwer 1998): the
 * perturbation keeps the norm sqrt(eps) |y| and is redirected along f(y + v) - f(y). A real
 * dominant eigenvalue gives converging ratios; a complex pair makes them cycle, then the
 * geometric mean of the last ratios (||J^k v||^(1/k)) is used. */
static int spectral_radius(const rb_model *m, rb_data *d, double *work, double *rho, int *converged,
                           int thorough)
{
    rhs_at a = {m, d};
    if (rb_power_radius(m->ny, d->y, rhs_at_t, &a, work, thorough, rho, converged)) return -1;
    return rb_rhs(m, d, d->t, d->y, d->ydot) ? -1 : 0; /* outputs back at the current state */
}

/* Interval, stages and substeps for the table in m->integ at spectral radius rho. */
static int choose_steps(const rb_model *m, const rb_table_info *info, double rho, rb_stability *out)
{
    double safety = safety_of(m), dt = m->integ.dt;
    int n = m->integ.substeps;
    out->rho = rho;
    out->stages = 0;
    if (info->stabilized) {
        int s = m->integ.stages;
        if (s > 0 && n <= 0) { /* configured stages, substeps from beta(s) */
            double nn = ceil(dt * rho / (safety * rkc_interval(info, s)));
            n = nn < 1 ? 1 : nn > 1e6 ? -1 : (int)nn;
            if (n < 0) return -1;
        }
        if (n <= 0) n = 1;
        if (s <= 0) {
            /* smallest s for the configured substeps; more substeps only past the largest s */
            while ((s = rkc_stages_for(info, dt / n * rho, safety)) < 0) {
                double bmax = rkc_interval(info, RB_RKC_MAX_STAGES);
                int n2 = (int)ceil(dt * rho / (safety * bmax));
                n = n2 > n ? n2 : n + 1;
                if (m->integ.substeps > 0) return -1;
            }
            if (s < m->integ.min_stages) s = m->integ.min_stages; /* a margin asked for */
        }
        out->stages = s;
        out->interval = rkc_interval(info, s);
    } else {
        ARKodeButcherTable B;
        if (rb_table_create(info->name, 0, &B, NULL)) return -1;
        out->interval = rb_table_real_stability(B);
        ARKodeButcherTable_Free(B);
        if (n <= 0) {
            double nn = ceil(dt * rho / (safety * out->interval));
            n = nn < 1 ? 1 : nn > 1e6 ? -1 : (int)nn;
            if (n < 0) return -1;
        }
    }
    out->substeps = n;
    out->h_stable = rho > 0 ? out->interval / rho : INFINITY;
    return 0;
}

/* rb_stable_step, also telling whether the power iteration converged (a real dominant
 * eigenvalue) or cycled (a complex pair). */
static int stable_step(const rb_model *m, rb_data *d, rb_stability *out, int *converged,
                       int thorough)
{
    memset(out, 0, sizeof *out);
    const rb_table_info *info = rb_table_find(single_table(m));
    if (!info || !(m->integ.dt > 0)) return -1;
    rb_integ *in = d->integ;
    double *work = in ? in->work : malloc(sizeof(double) * 3 * (size_t)m->ny);
    if (!work) return -1;
    double rho = 0;
    /* with the clearances closed: inside a gap a bushing has no stiffness, and a step chosen
     * there goes unstable at the first contact */
    d->gaps_closed = 1;
    int r = spectral_radius(m, d, work, &rho, converged, thorough);
    d->gaps_closed = 0;
    if (!in) free(work);
    if (r) return -1;
    return choose_steps(m, info, rho, out);
}

int rb_stable_step(const rb_model *m, rb_data *d, rb_stability *out)
{
    int converged;
    return stable_step(m, d, out, &converged, 0);
}

/* The state the integrator holds; rb_step restarts when d->t or d->y were changed outside. */
static void remember(const rb_model *m, rb_data *d)
{
    rb_integ *in = d->integ;
    in->tlast = d->t;
    memcpy(in->ylast, d->y, sizeof(double) * (size_t)m->ny);
}

static int changed_outside(const rb_model *m, const rb_data *d)
{
    const rb_integ *in = d->integ;
    return d->t != in->tlast || memcmp(d->y, in->ylast, sizeof(double) * (size_t)m->ny) != 0;
}

/* ---- the running estimate (rb.h: rb_integ_status) ---- */

#define RAISE_TO    1.2  /* a raise takes the stages for this times the estimate */
#define LOWER_AT    1.5  /* a lower needs the stages for this times the estimate to be fewer */
#define LOWER_AFTER 16   /* ... in this many decisions in a row */
#define BURST       8    /* products at one per tick after init and after a raise */
#define ADMIX       1e-7 /* random part of each new direction: no mode stays hidden */

static void tangent_project(const rb_model *m, const double *y, double *v);
static void decide_stages(const rb_model *m, rb_data *d, rb_integ *in, double hs, int lower);

static double xorshift_unit(uint32_t *seed)
{
    uint32_t x = *seed;
    x ^= x << 13, x ^= x >> 17, x ^= x << 5;
    *seed = x;
    return (double)(x >> 8) / (double)(1u << 24) - 0.5;
}

/* One step of the ERK instance on d->y and back: its first step allocates its stage vectors,
 * so this one is taken at init, not in the run. Counters and outputs are restored. */
static void warm_instance(const rb_model *m, rb_data *d, rb_integ *in, rb_erk *e)
{
    size_t ny = (size_t)m->ny;
    long nrhs = d->nrhs, warn[RB_WARN_COUNT];
    double drift = d->max_drift, t = d->t;
    memcpy(warn, d->warning, sizeof warn);
    memcpy(in->work, d->y, sizeof(double) * ny);
    rb_erk_step(e, in->h, NULL);
    memcpy(d->y, in->work, sizeof(double) * ny);
    rb_erk_reset(e, t);
    d->t = t;
    memcpy(d->warning, warn, sizeof warn);
    d->max_drift = drift;
    d->nrhs = nrhs;
}

static int running_estimate_init(const rb_model *m, rb_data *d, rb_integ *in, rb_error *err)
{
    const rb_integrator_opts *o = &m->integ;
    size_t ny = (size_t)m->ny;
    in->adapt = in->info->stabilized && o->stages == 0 && o->substeps >= 0;
    in->every = o->recheck_every > 0                 ? o->recheck_every
                : o->recheck_every == 0 && in->adapt ? RB_RECHECK_EVERY_DEFAULT
                                                     : 0;
    if (in->every <= 0) in->adapt = 0; /* recheck_every: off keeps the start-up stages */
    in->st.stages = in->st.start_stages = in->st.peak_stages = in->st.max_stages = in->stages;
    in->st.rho_start = in->stab.rho;
    if (in->every <= 0) return 0;
    in->jv_v = malloc(sizeof(double) * 4 * ny);
    if (!in->jv_v) return rb_error_set(err, m->source, 0, 0, "integrator: out of memory");
    in->jv_fv = in->jv_v + ny, in->jv_f0 = in->jv_fv + ny, in->jv_v0 = in->jv_f0 + ny;
    memcpy(in->jv_v, in->work + ny, sizeof(double) * ny); /* the start-up direction */
    double vn = 0;
    for (size_t i = 0; i < ny; i++)
        vn += in->jv_v[i] * in->jv_v[i];
    if (!(vn > 0.5)) /* no usable direction: the first component */
        for (size_t i = 0; i < ny; i++)
            in->jv_v[i] = i == 0;
    memcpy(in->jv_v0, in->jv_v, sizeof(double) * ny);
    in->seed = 88675123u;
    in->burst = BURST, in->next_jvp = 0;
    if (!in->adapt) return 0;
    /* auto: 12 above the start (the paper's car at rest on the steady-state tire needs 13-16:
     * +10 ideal, +6 bushing and compliant); every rung is an integrator made and warmed here */
    int lo = in->stages, hi = o->max_stages > 0 ? o->max_stages : lo + 12;
    if (hi > RB_RKC_MAX_STAGES) hi = RB_RKC_MAX_STAGES;
    if (hi < lo) hi = lo;
    int nl = hi - lo + 1;
    in->ladder = calloc((size_t)nl, sizeof *in->ladder);
    in->lad_beta = malloc(sizeof(double) * (size_t)nl);
    if (!in->ladder || !in->lad_beta)
        return rb_error_set(err, m->source, 0, 0, "integrator: out of memory");
    in->lad_lo = lo, in->lad_hi = hi;
    in->st.max_stages = hi;
    for (int k = 0; k < nl; k++) {
        in->lad_beta[k] = rkc_interval(in->info, lo + k);
        if (k == 0) {
            in->ladder[0] = in->erk;
            continue;
        }
        in->ladder[k] = rb_erk_create(m->ny, d->y, d->t, in->info->name, lo + k, in->h, engine_rhs,
                                      engine_post, in, err);
        if (!in->ladder[k]) return -1;
        warm_instance(m, d, in, in->ladder[k]);
    }
    /* the outputs in d back at the current state (the warm-up steps moved them) */
    long nrhs = d->nrhs;
    rb_rhs(m, d, d->t, d->y, d->ydot);
    d->nrhs = nrhs;
    /* a tire airborne or sliding at the start: its latent root may ask for more stages than
     * the estimate (the ladder's floor stays the estimate's choice) */
    in->st.rho = in->stab.rho;
    in->latent = rb_tire_latent_root(m, d);
    decide_stages(m, d, in, in->h, 0);
    in->st.rho = 0;
    in->st.raises = 0;
    in->st.start_stages = in->stages;
    return 0;
}

void rb_integrator_restart(const rb_model *m, rb_data *d)
{
    rb_integ *in = d->integ;
    if (!in) return;
    in->m = m, in->d = d;
    rb_kkt_drive_rates_sync(m, d); /* the state restored is consistent with these rates */
    if (in->mr) {
        rb_mrkc_restart(in->mr);
        return;
    }
    if (in->every > 0) {
        int s0 = in->st.start_stages, lo = in->lad_lo;
        if (in->ladder) in->erk = in->ladder[s0 - lo];
        in->stages = s0;
        memcpy(in->jv_v, in->jv_v0, sizeof(double) * (size_t)m->ny);
        in->seed = 88675123u;
        in->burst = BURST, in->next_jvp = 0, in->ticks = 0;
        in->nhist = 0, in->low_count = 0, in->capture = in->jvp_due = 0;
        in->latent = 0;
        double rho0 = in->st.rho_start;
        int mx = in->st.max_stages;
        memset(&in->st, 0, sizeof in->st);
        in->st.stages = in->st.start_stages = in->st.peak_stages = s0;
        in->st.max_stages = mx, in->st.rho_start = rho0;
    }
    rb_erk_reset(in->erk, d->t);
    remember(m, d);
}

/* Start of a tick: the perturbed half of a product when one is due (f(t, y + eps v), with the
 * tick's inputs), and a restart so that the step's first stage recomputes f(t, y). Counters
 * are left as they were: the product is not part of the simulation. */
static void product_begin(const rb_model *m, rb_data *d, rb_integ *in)
{
    in->jvp_due = 0;
    if (in->every <= 0 || in->ticks++ < in->next_jvp) return;
    int n = m->ny;
    double ynrm = 0, *yp = in->work;
    for (int i = 0; i < n; i++)
        ynrm += d->y[i] * d->y[i];
    ynrm = sqrt(ynrm);
    double eps = sqrt(DBL_EPSILON) * (ynrm > 1.0 ? ynrm : 1.0);
    if (in->st.jvps == 0) tangent_project(m, d->y, in->jv_v); /* the start-up direction */
    for (int i = 0; i < n; i++)
        yp[i] = d->y[i] + eps * in->jv_v[i];
    long warn[RB_WARN_COUNT];
    double drift = d->max_drift;
    memcpy(warn, d->warning, sizeof warn);
    int r = rb_rhs(m, d, d->t, yp, in->jv_fv);
    memcpy(d->warning, warn, sizeof warn);
    d->max_drift = drift;
    if (in->burst > 0) in->burst--;
    in->next_jvp = in->ticks + (in->burst > 0 ? 0 : in->every - 1);
    if (r) return;
    in->jv_eps = eps;
    in->jvp_due = 1;
    in->capture = 1;
    rb_erk_reset(in->erk, d->t);
}

static void switch_stages(const rb_model *m, rb_data *d, rb_integ *in, int s)
{
    if (s > in->stages)
        in->st.raises++, in->burst = BURST;
    else
        in->st.lowers++;
    in->erk = in->ladder[s - in->lad_lo];
    in->stages = in->st.stages = s;
    if (s > in->st.peak_stages) in->st.peak_stages = s;
    in->low_count = 0;
    rb_erk_reset(in->erk, d->t); /* the next step starts from (t, y) with the new table */
    (void)m;
}

/* Remove from v the part of each body's Euler-parameter block along p (y's own): the rhs never
 * moves |p| (the rate G^T w / 2 is tangent, and the step renormalises), but A(p) of a
 * non-unit p stretches every body-fixed point, so a stiff bushing answers such a v with a large
 * |J v| that belongs to no mode: on the compliant car it read 3.5e5 1/s for its 4.7e4. */
static void tangent_project(const rb_model *m, const double *y, double *v)
{
    for (int k = 0; k < m->nbody; k++) {
        const double *p = y + 7 * k + 3;
        double *q = v + 7 * k + 3;
        double pp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3];
        double c = pp > 0 ? (p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3]) / pp : 0;
        for (int i = 0; i < 4; i++)
            q[i] -= c * p[i];
    }
}

/* End of a tick: the ratio |J v|, the new direction, and the stage decision. */
static void product_end(const rb_model *m, rb_data *d, rb_integ *in, double hs)
{
    in->capture = 0;
    if (!in->jvp_due) return;
    in->jvp_due = 0;
    int n = m->ny;
    double *w = in->jv_fv, wn = 0, rn = 0, *r = in->work;
    for (int i = 0; i < n; i++) {
        w[i] = (w[i] - in->jv_f0[i]) / in->jv_eps;
        wn += w[i] * w[i];
    }
    wn = sqrt(wn);
    if (!(wn > 0) || !isfinite(wn)) return;
    for (int i = 0; i < n; i++)
        r[i] = xorshift_unit(&in->seed), rn += r[i] * r[i];
    rn = sqrt(rn);
    double vn = 0;
    for (int i = 0; i < n; i++)
        in->jv_v[i] = w[i] / wn + ADMIX * r[i] / rn;
    tangent_project(m, d->y, in->jv_v);
    for (int i = 0; i < n; i++)
        vn += in->jv_v[i] * in->jv_v[i];
    vn = sqrt(vn);
    if (!(vn > 0)) return;
    for (int i = 0; i < n; i++)
        in->jv_v[i] /= vn;
    in->st.jvps++;
    double prev = in->st.rho; /* the estimate before this ratio */
    for (int k = 3; k > 0; k--)
        in->hist[k] = in->hist[k - 1];
    in->hist[0] = wn;
    if (in->nhist < 4) in->nhist++;
    /* the geometric mean of the last ratios, (|J^k v| / |v|)^(1/k): a single ratio of a stiff
     * oscillator alternates between about w^2 and 1 (position in, velocity out, and back), and
     * the mean converges to |lambda| as the plain power iteration does */
    double lsum = 0;
    for (int k = 0; k < in->nhist; k++)
        lsum += log(in->hist[k]);
    double rho = exp(lsum / in->nhist);
    in->st.rho = rho;
    if (rho > in->st.rho_peak) in->st.rho_peak = rho;
    /* the estimate rising within a factor 2 of what the stages allow: look again soon (the
     * estimate, not a single ratio: an oscillatory mode's ratios cycle about it) */
    if (in->adapt && rho > 1.05 * prev && in->burst < 2 &&
        hs * rho / safety_of(m) > 0.5 * in->lad_beta[in->stages - in->lad_lo])
        in->burst = 2;
    if (in->adapt) decide_stages(m, d, in, hs, 1);
    if (in->burst > 0) in->next_jvp = in->ticks; /* the next tick */
}

/* Raise at once when h rho exceeds safety beta(s); lower after LOWER_AFTER decisions. */
static void decide_stages(const rb_model *m, rb_data *d, rb_integ *in, double hs, int lower)
{
    /* the interval the step needs: the power estimate with the safety factor (an iterate, from
     * below), the latent tire root as it is (a model value) */
    double need = fmax(hs * in->st.rho / safety_of(m), hs * in->latent);
    int lo = in->lad_lo, hi = in->lad_hi, s = in->stages;
    if (need > in->lad_beta[s - lo]) {
        if (s == hi) {
            in->st.saturated++; /* the ladder's top: counted, the server may act on it */
            return;
        }
        int t = s + 1;
        while (t < hi && in->lad_beta[t - lo] < RAISE_TO * need)
            t++;
        if (in->lad_beta[t - lo] < need) in->st.saturated++;
        switch_stages(m, d, in, t);
    } else if (lower && s > lo) {
        int t = lo;
        while (t < s && in->lad_beta[t - lo] < LOWER_AT * need)
            t++;
        if (t < s) {
            if (++in->low_count >= LOWER_AFTER) switch_stages(m, d, in, t);
        } else {
            in->low_count = 0;
        }
    }
}

int rb_integrator_status(const rb_data *d, rb_integ_status *out)
{
    const rb_integ *in = d->integ;
    memset(out, 0, sizeof *out);
    if (!in) return -1;
    *out = in->st;
    out->latent = in->latent;
    if (in->mr) { /* the multirate integrator's slow stages */
        rb_mrkc_info mi;
        rb_mrkc_get(in->mr, &mi, NULL, 0);
        out->stages = mi.slow_stages, out->peak_stages = mi.peak_stages;
        out->max_stages = mi.max_stages;
        out->raises = mi.raises, out->saturated = mi.saturated;
        out->rho = mi.rho_run, out->jvps = mi.jvps;
    }
    return 0;
}

/* With the stages following the running estimate: the start-up estimate again, thoroughly
 * (spectral_radius), kept when it finds a larger radius. The quick estimate's choice stands
 * otherwise, so that runs it served well keep their stages and their bits. */
static int thorough_start(const rb_model *m, rb_data *d, rb_integ *in)
{
    rb_stability st;
    int conv;
    if (stable_step(m, d, &st, &conv, 1)) return -1;
    if (st.rho > in->stab.rho) in->stab = st;
    return 0;
}

/* rb_integrator_init for the multirate table (mrkc.c). */
static int mrkc_init(const rb_model *m, rb_data *d, rb_error *err)
{
    rb_integ *in = calloc(1, sizeof *in);
    if (!in || !(in->work = malloc(sizeof(double) * 4 * (size_t)m->ny))) {
        free(in);
        return rb_error_set(err, m->source, 0, 0, "integrator: out of memory");
    }
    in->m = m, in->d = d, in->info = rb_table_find("rkc2");
    in->ylast = in->work + 3 * m->ny;
    d->integ = in;
    if (!(in->mr = rb_mrkc_create(m, d, &in->stab, err))) {
        rb_integrator_free(d);
        return -1;
    }
    in->stages = in->stab.stages;
    in->substeps = in->stab.substeps;
    in->h = m->integ.dt / in->substeps;
    in->st.stages = in->st.start_stages = in->st.peak_stages = in->st.max_stages = in->stages;
    in->st.rho_start = in->stab.rho;
    return 0;
}

int rb_integrator_init(const rb_model *m, rb_data *d, rb_error *err)
{
    rb_integrator_free(d);
    const rb_integrator_opts *o = &m->integ;
    if (!strcmp(o->table, RB_MRKC_NAME) && m->nbushing > 0) {
        if (!(o->dt > 0))
            return rb_error_set(err, m->source, 0, 0, "integrator dt must be > 0 (got %g)", o->dt);
        return mrkc_init(m, d, err);
    }
    const rb_table_info *info = rb_table_find(single_table(m));
    if (!info)
        return rb_error_set(err, m->source, 0, 0, "unknown integrator table '%s' (accepted: %s)",
                            o->table, table_names());
    if (!(o->dt > 0))
        return rb_error_set(err, m->source, 0, 0, "integrator dt must be > 0 (got %g)", o->dt);
    if (info->stabilized && o->min_stages > RB_RKC_MAX_STAGES)
        return rb_error_set(err, m->source, 0, 0, "table '%s': min_stages %d above %d", o->table,
                            o->min_stages, RB_RKC_MAX_STAGES);
    if (info->stabilized && o->stages != 0 &&
        (o->stages < info->min_stages || o->stages > RB_RKC_MAX_STAGES))
        return rb_error_set(err, m->source, 0, 0, "table '%s' needs %d <= stages <= %d (got %d)",
                            o->table, info->min_stages, RB_RKC_MAX_STAGES, o->stages);
    rb_integ *in = calloc(1, sizeof *in);
    if (!in || !(in->work = malloc(sizeof(double) * 4 * (size_t)m->ny))) {
        free(in);
        return rb_error_set(err, m->source, 0, 0, "integrator: out of memory");
    }
    in->m = m, in->d = d, in->info = info;
    in->ylast = in->work + 3 * m->ny;
    d->integ = in;
    int rerun = info->stabilized && o->stages == 0 && o->recheck_every >= 0;
    if (stable_step(m, d, &in->stab, &in->oscillatory, 0) || (rerun && thorough_start(m, d, in))) {
        rb_integrator_free(d);
        return rb_error_set(err, m->source, 0, 0,
                            "integrator '%s': no stable-step estimate at the initial state "
                            "(non-finite right-hand side, or more than %d stages / 1e6 substeps "
                            "needed)",
                            o->table, RB_RKC_MAX_STAGES);
    }
    in->oscillatory = !in->oscillatory;
    if (in->oscillatory && info->stabilized)
        fprintf(stderr,
                "rtbush: integrator '%s': the fastest modes look oscillatory (the spectral-radius "
                "iteration cycles); the RKC stability region hugs the negative real axis, so the "
                "stable step %g s may be optimistic: prefer a classical table\n",
                o->table, in->stab.h_stable);
    in->stages = in->stab.stages;
    in->substeps = in->stab.substeps;
    in->h = o->dt / in->substeps;
    if (in->h > in->stab.h_stable) {
        char stages[32] = "";
        if (info->stabilized) snprintf(stages, sizeof stages, " with %d stages", in->stages);
        rb_error_set(err, m->source, 0, 0,
                     "integrator '%s'%s: step dt/n = %g s (dt %g s, %d substeps) exceeds the "
                     "stable step %g s (spectral radius %g 1/s, interval %g); raise substeps%s or "
                     "set them to 0 (auto)",
                     o->table, stages, in->h, o->dt, in->substeps, in->stab.h_stable, in->stab.rho,
                     in->stab.interval, info->stabilized ? " or stages" : "");
        rb_integrator_free(d);
        return -1;
    }
    if (in->h > safety_of(m) * in->stab.h_stable)
        fprintf(stderr,
                "rtbush: integrator '%s': step %g s is above %g of the stable step %g s "
                "(spectral radius %g 1/s)\n",
                o->table, in->h, safety_of(m), in->stab.h_stable, in->stab.rho);
    in->erk = rb_erk_create(m->ny, d->y, d->t, info->name, in->stages, in->h, engine_rhs,
                            engine_post, in, err);
    if (!in->erk || running_estimate_init(m, d, in, err)) {
        rb_integrator_free(d);
        return -1;
    }
    remember(m, d);
    return 0;
}

int rb_step(const rb_model *m, rb_data *d, double h, int substeps)
{
    rb_integ *in = d->integ;
    if (!in) return RB_STEP_NOT_READY;
    int n = substeps > 0 ? substeps : in->substeps;
    double hs = h / n;
    in->m = m, in->d = d;
    if (in->mr) return rb_mrkc_step(in->mr, m, d, h, n);
    if (changed_outside(m, d)) rb_erk_reset(in->erk, d->t); /* reset, assembly, state load */
    product_begin(m, d, in);
    int r = RB_STEP_OK;
    for (int i = 0; i < n; i++) {
        double t;
        if (rb_erk_step(in->erk, hs, &t)) {
            d->warning[RB_WARN_INTEGRATOR]++;
            rb_erk_reset(in->erk, d->t); /* d->y holds the last good substep */
            r = RB_STEP_FAILED;
            break;
        }
        d->t = t;
        d->nstep++;
    }
    if (r == RB_STEP_OK) {
        int product = in->jvp_due;
        if (in->adapt) in->latent = rb_tire_latent_root(m, d);
        product_end(m, d, in, hs);
        if (in->adapt && !product) decide_stages(m, d, in, hs, 0); /* raises only */
    } else
        in->capture = in->jvp_due = 0;
    remember(m, d);
    return r;
}

int rb_integrator_chosen(const rb_data *d, rb_stability *out)
{
    const rb_integ *in = d->integ;
    memset(out, 0, sizeof *out);
    if (!in) return -1;
    *out = in->stab;
    out->substeps = in->substeps;
    out->stages = in->stages;
    return 0;
}

void rb_integrator_state_loaded(const rb_model *m, rb_data *d)
{
    rb_kkt_drive_rates_sync(m, d);
}

void rb_integrator_inputs_changed(const rb_model *m, rb_data *d)
{
    rb_integ *in = d->integ;
    if (!in) return;
    in->m = m, in->d = d;
    /* a drive's rate that jumps moves the driven bodies' velocities at once */
    if (rb_kkt_drive_rates_changed(m, d) < 0) d->warning[RB_WARN_SOLVE]++;
    if (in->mr) return; /* the split is exact whatever the inputs of the frozen operator */
    rb_erk_reset(in->erk, d->t);
    remember(m, d);
}

/* ---- the reference run ----------------------------------------------------------------------- */

typedef struct ref_ctx {
    const rb_model *m;
    rb_data *d;
} ref_ctx;

static int ref_rhs(realtype t, N_Vector y, N_Vector ydot, void *ud)
{
    ref_ctx *c = ud;
    return rb_rhs(c->m, c->d, t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot)) ? 1 : 0;
}

static int ref_bdf(ref_ctx *c, SUNContext ctx, N_Vector y, double tend, double rtol, double atol)
{
    int n = c->m->ny, flag = -1;
    void *mem = CVodeCreate(CV_BDF, ctx);
    SUNMatrix A = SUNDenseMatrix(n, n, ctx);
    SUNLinearSolver LS = A ? SUNLinSol_Dense(y, A, ctx) : NULL;
    if (mem && LS && !CVodeInit(mem, ref_rhs, c->d->t, y) && !CVodeSStolerances(mem, rtol, atol) &&
        !CVodeSetUserData(mem, c) && !CVodeSetLinearSolver(mem, LS, A) &&
        !CVodeSetMaxNumSteps(mem, 10000000) && !CVodeSetStopTime(mem, tend)) {
        realtype tret;
        flag = CVode(mem, tend, y, &tret, CV_NORMAL);
    }
    CVodeFree(&mem);
    if (LS) SUNLinSolFree(LS);
    if (A) SUNMatDestroy(A);
    return flag < 0 ? -1 : 0;
}

static int ref_dopri(ref_ctx *c, SUNContext ctx, N_Vector y, double tend, double rtol, double atol)
{
    int flag = -1;
    void *mem = ERKStepCreate(ref_rhs, c->d->t, y, ctx);
    if (mem && !ERKStepSetTableNum(mem, ARKODE_DORMAND_PRINCE_7_4_5) &&
        !ERKStepSStolerances(mem, rtol, atol) && !ERKStepSetUserData(mem, c) &&
        !ERKStepSetMaxNumSteps(mem, 100000000) && !ERKStepSetStopTime(mem, tend)) {
        realtype tret;
        flag = ERKStepEvolve(mem, tend, y, &tret, ARK_NORMAL);
    }
    ERKStepFree(&mem);
    return flag < 0 ? -1 : 0;
}

int rb_reference_integrate_method(const rb_model *m, rb_data *d, double tend, double rtol,
                                  double atol, int method)
{
    if (!(tend >= d->t) || !(rtol > 0) || !(atol > 0)) return -1;
    if (tend == d->t) return 0;
    SUNContext ctx;
    if (SUNContext_Create(NULL, &ctx)) return -1;
    N_Vector y = N_VMake_Serial(m->ny, d->y, ctx);
    ref_ctx c = {m, d};
    int r = -1;
    if (y) {
        r = method == RB_REF_DORMAND_PRINCE ? ref_dopri(&c, ctx, y, tend, rtol, atol)
                                            : ref_bdf(&c, ctx, y, tend, rtol, atol);
        N_VDestroy(y);
    }
    SUNContext_Free(&ctx);
    if (r) return -1;
    d->t = tend;
    rb_renormalise(m, d->y);
    if (rb_rhs(m, d, d->t, d->y, d->ydot)) return -1; /* outputs at the final state */
    if (d->integ) rb_integrator_inputs_changed(m, d); /* the fixed-step run restarts here */
    return 0;
}

int rb_reference_integrate(const rb_model *m, rb_data *d, double tend, double rtol, double atol)
{
    return rb_reference_integrate_method(m, d, tend, rtol, atol, RB_REF_BDF);
}
