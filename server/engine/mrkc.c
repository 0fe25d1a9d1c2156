/* mrkc.c: the multirate rkc2 integrator (table name "mrkc2", issue 18; docs/performance.md).
 *
 * The right-hand side is split, at every step, into a fast and a slow part, f = f_F + f_S:
 *     f_F(y) = ( qdot(v) ; A0 (F_fast(q, v) - F_el0) ; 0 )       f_S(y) = f(y) - f_F(y)
 * F_fast the forces of the fast bushing joints alone; F_el0 their elastic part at the step's
 * start (the forces at the start's positions with every velocity 0: the static load they carry,
 * which goes to the slow part); A0 the constrained inverse-mass operator frozen at the step's
 * start (the factor of K = [M D^T; D -E] that the end-of-step evaluation of the last step made:
 * the workspaces of d and of the fast data are exchanged, no refactoring). qdot is in f_F, so
 * f_S moves only velocities and extra states (its q rows are exactly 0). The sum f_F + f_S is f
 * exactly whatever A0 and F_el0 are.
 *
 * The coupling is the multirate infinitesimal step (MIS; Wensch, Knoth & Galant 2009) on the
 * rkc2 table of s_S stages (A, b, c): stage i is the fast flow from Y_i-1 over
 * (c_i - c_i-1) H forced by sum_j (a_ij - a_i-1,j) / (c_i - c_i-1) f_S(Y_j), the last one up to
 * c = 1 with the weights b; each fast flow is taken by rkc2 steps sized for the fast radius.
 * Without a fast part it is the rkc2 step (the slow stability interval is rkc2's); order 2
 * (tests/test_mrkc.c measures it). A fast rhs costs kinematics, the fast bushings and a forward
 * and backward substitution with A0's factor; a slow rhs a full rhs and a fast one.
 *
 * The fast partition is chosen at start-up from the stable-step analysis: the bushing joints
 * ordered by their own fastest rate (rb_bushing_rate), each candidate set every joint at or
 * above one rate, and for each the spectral radii of f_S and f_F by power iteration
 * (rb_power_radius), the stages they need, and the cost estimate (assumption MR1 below); the
 * cheapest is taken. Configured stages (`stages`) are the slow stages and are refused when the
 * slow partition's radius exceeds their interval, as rb_integrator_init refuses rkc2.
 * At run time the slow stages follow integrator.c's rule: a ladder from the start's count,
 * raised before a tick on the latent tire root or the running estimate (a power iteration on
 * f_S, one product every MR_EVERY ticks, or integrator.recheck_every's), lowered after
 * MR_LOWER_AFTER ticks; `recheck_every: off` keeps the start's slow stages, as it keeps rkc2's.
 * No allocation after rb_mrkc_create; the order of every operation is fixed: deterministic.
 */
#include "rb_integrator.h"
#include "rb_internal.h"

#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MR_MAX_FAST     12   /* candidate fast sets (rate thresholds) tried at most */
#define MR_FAST_COST    0.2  /* MR1: a fast rhs costs this fraction of a full rhs (measured 0.2) */
#define MR_MAX_FSUB     16   /* fast substeps per stage interval at most */
#define MR_FAST_STAGES  16   /* more fast substeps before more fast stages than this */
#define MR_MAX_SLOW     32   /* slow stages at most */
#define MR_LADDER       12   /* slow stage counts above the start's (the rkc2 ladder's 12) */
#define MR_RAISE_TO     1.2  /* a raise takes the stages for this times the need (integrator.c) */
#define MR_LOWER_AT     1.5  /* a lower needs the stages for this times the need */
#define MR_LOWER_AFTER  16   /* ... in this many ticks in a row */
#define MR_EVERY        20   /* ticks between the running estimate's products (integrator.c's) */
#define MR_BURST        8    /* products at one a tick after init and after a rise */
#define MR_ADMIX        1e-7 /* random part of each new direction */
#define MR_SLOW_H_OMEGA 1.0  /* MR2: h sqrt(K / m) of a bushing left in the slow partition */

typedef struct rkc_coef {
    int s;
    double mu[MR_FAST_STAGES + 1], nu[MR_FAST_STAGES + 1], mut[MR_FAST_STAGES + 1];
    double gt[MR_FAST_STAGES + 1], c[MR_FAST_STAGES + 1];
} rkc_coef;

/* One slow stage count: the rkc2 table of s stages (Butcher form, A row-major), its real
 * stability interval, and per stage interval i (1 .. s, the last one up to c = 1) the fast
 * rkc2 coefficients and substeps. */
typedef struct mis_plan {
    int s;
    double beta;
    double *A, *b, *c;
    rkc_coef *cf;
    int *mf;
} mis_plan;

struct rb_mrkc {
    rb_data *df; /* the fast partition's data: its workspace holds the frozen factor */
    int *fast;   /* (njoint) the fast bushing joints, nfast of them */
    int nfast;
    int swapped;   /* d and df have exchanged their constraint workspaces (odd times) */
    int frozen_ok; /* df's factor is of the state (tlast, ylast) */
    double tlast;
    double *ylast, *ystart, *y0, *yb[3], *F0, *Fj, *tmp, *work;
    double *f0; /* (6 nbody) the fast forces at the step's start: f_F is their increment */
    /* the slow stage counts s0 .. s0 + nplan - 1 (the start's choice first) and the one in use;
     * the slow stage derivatives (s max) and the forcing of a fast flow */
    mis_plan *plan;
    int nplan, cur, low_count;
    double safety; /* the stable-step safety factor */
    /* the running estimate of the slow partition's radius (integrator.c's, on f_S): one
     * product every MR_EVERY ticks (every tick in a burst), warm-started direction */
    double *jv_v, *jv_fv, hist[4], rho_run;
    int nhist, burst;
    int every; /* ticks between products (integrator.recheck_every; MR_EVERY when 0 there); 0:
                  off, the start-up slow stages throughout, as rkc2's `recheck_every: off` */
    long ticks, next_jvp;
    uint32_t seed;
    double H; /* the step the plans were made for */
    double *FS, *g;
    const rb_model *m;
    rb_data *d;
    double tfast; /* the frozen time of the fast flow in progress */
    rb_mrkc_info info;
};

/* rkc2 with s stages as a three-term recurrence (Sommeijer, Shampine & Verwer 1998), the same
 * coefficients as integrator.c's Butcher form (table_rkc): Y_j = (1 - mu - nu) Y_0 + mu Y_j-1
 * + nu Y_j-2 + mut h F_j-1 + gt h F_0. */
static void rkc2_coef(int s, rkc_coef *co)
{
    double eps = 2.0 / 13.0, w0 = 1.0 + eps / ((double)s * s);
    double T[RB_RKC_MAX_STAGES + 1], T1[RB_RKC_MAX_STAGES + 1], T2[RB_RKC_MAX_STAGES + 1];
    double b[RB_RKC_MAX_STAGES + 1] = {0}, a[RB_RKC_MAX_STAGES + 1];
    memset(co, 0, sizeof *co);
    co->s = s;
    T[0] = 1, T[1] = w0, T1[0] = 0, T1[1] = 1, T2[0] = T2[1] = 0;
    for (int j = 2; j <= s; j++) {
        T[j] = 2 * w0 * T[j - 1] - T[j - 2];
        T1[j] = 2 * T[j - 1] + 2 * w0 * T1[j - 1] - T1[j - 2];
        T2[j] = 4 * T1[j - 1] + 2 * w0 * T2[j - 1] - T2[j - 2];
    }
    double w1 = T1[s] / T2[s];
    for (int j = 2; j <= s; j++)
        b[j] = T2[j] / (T1[j] * T1[j]);
    b[0] = b[1] = b[2];
    for (int j = 0; j <= s; j++)
        a[j] = 1.0 - b[j] * T[j];
    co->mut[1] = b[1] * w1;
    co->c[1] = co->mut[1];
    for (int j = 2; j <= s; j++) {
        co->mu[j] = 2 * b[j] * w0 / b[j - 1];
        co->nu[j] = -b[j] / b[j - 2];
        co->mut[j] = 2 * b[j] * w1 / b[j - 1];
        co->gt[j] = -a[j - 1] * co->mut[j];
        co->c[j] = co->mu[j] * co->c[j - 1] + co->nu[j] * co->c[j - 2] + co->mut[j] + co->gt[j];
    }
}

typedef int (*mr_fn)(rb_mrkc *mr, double t, const double *y, double *out);

/* One rkc2 step of length h on y (in place). Nonzero when f failed. */
static int rkc_step(rb_mrkc *mr, const rkc_coef *co, mr_fn f, double t, double h, double *y)
{
    const int n = mr->m->ny;
    double *Y0 = mr->y0, *F0 = mr->F0, *Fj = mr->Fj;
    memcpy(Y0, y, sizeof(double) * (size_t)n);
    if (f(mr, t, Y0, F0)) return 1;
    int i1 = 0, i2 = -1; /* Y_j-1 and Y_j-2 (-1: Y_0) */
    double *Y1 = mr->yb[0], h1 = h * co->mut[1];
    for (int i = 0; i < n; i++)
        Y1[i] = Y0[i] + h1 * F0[i];
    for (int j = 2; j <= co->s; j++) {
        const double *Ym1 = mr->yb[i1], *Ym2 = i2 < 0 ? Y0 : mr->yb[i2];
        if (f(mr, t + co->c[j - 1] * h, Ym1, Fj)) return 1;
        int ij = 0;
        while (ij == i1 || ij == i2)
            ij++;
        double *Yj = mr->yb[ij];
        const double mu = co->mu[j], nu = co->nu[j], a0 = 1.0 - mu - nu;
        const double hm = h * co->mut[j], hg = h * co->gt[j];
        for (int i = 0; i < n; i++)
            Yj[i] = a0 * Y0[i] + mu * Ym1[i] + nu * Ym2[i] + hm * Fj[i] + hg * F0[i];
        i2 = i1, i1 = ij;
    }
    memcpy(y, mr->yb[i1], sizeof(double) * (size_t)n);
    return 0;
}

static int fast_fn(rb_mrkc *mr, double t, const double *y, double *out)
{
    mr->info.nfast_rhs++;
    return rb_rhs_fast(mr->m, mr->df, t, y, out, mr->fast, mr->nfast, mr->f0);
}

/* The fast flow's right-hand side: f_F plus the slow forcing g of the stage interval. */
static int forced_fn(rb_mrkc *mr, double t, const double *y, double *out)
{
    int r = fast_fn(mr, t, y, out);
    const int n = mr->m->ny;
    for (int i = 0; i < n; i++)
        out[i] += mr->g[i];
    return r;
}

static int slow_fn(rb_mrkc *mr, double t, const double *y, double *out)
{
    const int n = mr->m->ny;
    int r = rb_rhs(mr->m, mr->d, t, y, out);
    r |= fast_fn(mr, t, y, mr->tmp);
    for (int i = 0; i < n; i++)
        out[i] -= mr->tmp[i];
    return r;
}

static int full_fn(rb_mrkc *mr, double t, const double *y, double *out)
{
    return rb_rhs(mr->m, mr->d, t, y, out);
}

/* rb_power_radius adaptors at the frozen time mr->tfast */
static int pw_fast(void *u, const double *y, double *out)
{
    rb_mrkc *mr = u;
    return fast_fn(mr, mr->tfast, y, out);
}
static int pw_slow(void *u, const double *y, double *out)
{
    rb_mrkc *mr = u;
    return slow_fn(mr, mr->tfast, y, out);
}
static int pw_full(void *u, const double *y, double *out)
{
    rb_mrkc *mr = u;
    return full_fn(mr, mr->tfast, y, out);
}

/* The split of this step: f_F carries the fast forces minus their elastic part at the step's
 * start (the forces at the start's positions with every velocity 0: the static load a bushing
 * carries), which goes to the slow part, so that each partition stays near balance. Found with
 * the Strang composition tried first (docs/performance.md): there, moving the whole start force
 * (damping included) to the slow part was unstable, a constant damping force acting on
 * velocities the fast flow had already damped; the damping part stays fast. */
static void capture_f0(rb_mrkc *mr, double t, const double *y)
{
    const rb_model *m = mr->m;
    const int nb = 3 * m->nbody;
    double *ys = mr->tmp;
    memcpy(ys, y, sizeof(double) * (size_t)m->ny);
    memset(ys + m->nq, 0, sizeof(double) * (size_t)m->nv);
    rb_fast_forces(m, mr->df, t, ys, mr->fast, mr->nfast);
    memcpy(mr->f0, mr->df->frc, sizeof(double) * (size_t)nb);
    memcpy(mr->f0 + nb, mr->df->trq, sizeof(double) * (size_t)nb);
}

static void swap_work(rb_mrkc *mr, rb_data *d)
{
    if (!d->kkt_work) return;
    rb_kkt_work *w = d->kkt_work;
    d->kkt_work = mr->df->kkt_work;
    mr->df->kkt_work = w;
    mr->swapped ^= 1;
}

static void sync_inputs(const rb_model *m, const rb_data *d, rb_data *df)
{
    if (m->ninput) {
        memcpy(df->input, d->input, sizeof(double) * (size_t)m->ninput);
        memcpy(df->input_rate, d->input_rate, sizeof(double) * (size_t)m->ninput);
    }
    df->input_t0 = d->input_t0;
    df->t = d->t;
    df->gaps_closed = d->gaps_closed;
}

/* The outputs in d at its state, and the frozen operator of that state into df. */
static int refresh(rb_mrkc *mr, const rb_model *m, rb_data *d)
{
    int r = rb_rhs(m, d, d->t, d->y, d->ydot);
    swap_work(mr, d);
    mr->tlast = d->t;
    memcpy(mr->ylast, d->y, sizeof(double) * (size_t)m->ny);
    mr->frozen_ok = !r;
    return r;
}

static double xorshift_unit(uint32_t *seed)
{
    uint32_t x = *seed;
    x ^= x << 13, x ^= x >> 17, x ^= x << 5;
    *seed = x;
    return (double)(x >> 8) / (double)(1u << 24) - 0.5;
}

/* The running estimate as at the start: the start-up radius, a fixed direction in the
 * velocities and extra states (f_S moves no position). */
static void running_reset(rb_mrkc *mr)
{
    const rb_model *m = mr->m;
    mr->seed = 88675123u;
    double vn = 0;
    for (int i = 0; i < m->ny; i++) {
        mr->jv_v[i] = i < m->nq ? 0.0 : xorshift_unit(&mr->seed);
        vn += mr->jv_v[i] * mr->jv_v[i];
    }
    for (int i = 0; i < m->ny; i++)
        mr->jv_v[i] /= sqrt(vn);
    mr->rho_run = mr->info.rho_slow;
    mr->info.rho_run = mr->rho_run, mr->info.jvps = 0;
    mr->nhist = 0, mr->burst = MR_BURST, mr->ticks = 0, mr->next_jvp = 0;
}

/* Before the step (f0 captured at y): f_S(t, y + eps v) into jv_fv; *eps its perturbation, 0
 * when no product is due or it failed. Counters and drift are left as they were. */
static void product_begin(rb_mrkc *mr, double t, const double *y, double *eps)
{
    rb_data *d = mr->d;
    const int n = mr->m->ny;
    *eps = 0;
    if (mr->ticks++ < mr->next_jvp) return;
    double ynrm = 0, *yp = mr->yb[0]; /* scratch until the step */
    for (int i = 0; i < n; i++)
        ynrm += y[i] * y[i];
    const double e = sqrt(DBL_EPSILON) * fmax(sqrt(ynrm), 1.0);
    for (int i = 0; i < n; i++)
        yp[i] = y[i] + e * mr->jv_v[i];
    long warn[RB_WARN_COUNT];
    double drift = d->max_drift;
    memcpy(warn, d->warning, sizeof warn);
    int r = slow_fn(mr, t, yp, mr->jv_fv);
    memcpy(d->warning, warn, sizeof warn);
    d->max_drift = drift;
    if (mr->burst > 0) mr->burst--;
    mr->next_jvp = mr->ticks + (mr->burst > 0 ? 0 : mr->every - 1);
    if (!r) *eps = e;
}

/* After the step: |J_S v| from f_S(y) (the step's first slow stage), the next direction, and
 * the estimate: the geometric mean of the last ratios, as integrator.c's. */
static void product_end(rb_mrkc *mr, double eps)
{
    const int n = mr->m->ny;
    double *w = mr->jv_fv, wn = 0, vn = 0;
    for (int i = 0; i < n; i++) {
        w[i] = (w[i] - mr->FS[i]) / eps;
        wn += w[i] * w[i];
    }
    wn = sqrt(wn);
    if (!(wn > 0) || !isfinite(wn)) return;
    for (int i = 0; i < n; i++) {
        mr->jv_v[i] = i < mr->m->nq ? 0.0 : w[i] / wn + MR_ADMIX * xorshift_unit(&mr->seed);
        vn += mr->jv_v[i] * mr->jv_v[i];
    }
    for (int i = 0; i < n; i++)
        mr->jv_v[i] /= sqrt(vn);
    for (int k = 3; k > 0; k--)
        mr->hist[k] = mr->hist[k - 1];
    mr->hist[0] = wn;
    if (mr->nhist < 4) mr->nhist++;
    double lsum = 0;
    for (int k = 0; k < mr->nhist; k++)
        lsum += log(mr->hist[k]);
    const double prev = mr->rho_run;
    mr->rho_run = exp(lsum / mr->nhist);
    mr->info.rho_run = mr->rho_run;
    if (mr->rho_run > 1.05 * prev && mr->burst < 2) mr->burst = 2, mr->next_jvp = mr->ticks;
    mr->info.jvps++;
}

void rb_mrkc_free(rb_mrkc *mr, rb_data *d)
{
    if (!mr) return;
    if (mr->swapped && d) swap_work(mr, d); /* each data gets its own workspace back */
    rb_data_free(mr->df);
    free(mr->fast);
    for (int k = 0; mr->plan && k < mr->nplan; k++) {
        free(mr->plan[k].A);
        free(mr->plan[k].cf);
        free(mr->plan[k].mf);
    }
    free(mr->plan);
    free(mr->FS);
    free(mr->ylast);
    free(mr);
}

void rb_mrkc_restart(rb_mrkc *mr)
{
    if (!mr) return;
    running_reset(mr);
    mr->frozen_ok = 0;
    mr->cur = 0, mr->low_count = 0; /* the start's stages (rb_integrator_restart) */
    mr->info.slow_stages = mr->info.peak_stages = mr->plan[0].s;
    mr->info.raises = mr->info.saturated = 0;
}

int rb_mrkc_get(const rb_mrkc *mr, rb_mrkc_info *info, int *fast, int cap)
{
    *info = mr->info;
    for (int k = 0; fast && k < mr->nfast && k < cap; k++)
        fast[k] = mr->fast[k];
    return mr->nfast;
}

static double rkc2_beta(int s)
{
    ARKodeButcherTable B;
    if (rb_table_create("rkc2", s, &B, NULL)) return NAN;
    double beta = rb_table_real_stability(B);
    ARKodeButcherTable_Free(B);
    return beta;
}

/* Fast stages and substeps per half step for h_rho = (H / 2) rho_F: the fewest rhs. */
static int fast_plan(double h_rho, double safety, int *stages, int *sub)
{
    int best = -1;
    for (int m = 1; m <= MR_MAX_FSUB; m++) {
        int s = rb_table_min_stages("rkc2", h_rho / m, safety);
        if (s < 0 || s > MR_FAST_STAGES) continue;
        if (best < 0 || m * s < best) best = m * s, *stages = s, *sub = m;
    }
    return best < 0 ? -1 : 0;
}

/* The rkc2 table of s stages, unrepaired (its last node is not 1: the final interval is
 * 1 - c[s-1] > 0), as A (s x s), b, c. 0, or -1 (nodes not increasing: no stage intervals). */
static int slow_table(int s, double *A, double *b, double *c)
{
    ARKodeButcherTable B;
    if (rb_table_create_unrepaired("rkc2", s, &B, NULL)) return -1;
    int ok = 1;
    for (int i = 0; i < s; i++) {
        for (int j = 0; j < s; j++)
            A[i * s + j] = B->A[i][j];
        b[i] = B->b[i], c[i] = B->c[i];
        if (i > 0 && !(c[i] > c[i - 1])) ok = 0;
    }
    if (!(c[s - 1] < 1.0)) ok = 0;
    ARKodeButcherTable_Free(B);
    return ok ? 0 : -1;
}

/* Fast rhs per step for s slow stages at H rho_F (the stage intervals' fast plans). */
static int fast_rhs(int s, double h_rho, double safety, int *nrhs)
{
    double A[MR_MAX_SLOW * MR_MAX_SLOW], b[MR_MAX_SLOW], c[MR_MAX_SLOW];
    if (slow_table(s, A, b, c)) return -1;
    *nrhs = 0;
    for (int i = 1; i <= s; i++) {
        double di = (i < s ? c[i] : 1.0) - c[i - 1];
        int sf = 0, mf = 0;
        if (fast_plan(di * h_rho, safety, &sf, &mf)) return -1;
        *nrhs += sf * mf;
    }
    return 0;
}

static int plan_make(mis_plan *P, int s, double h_rho, double safety)
{
    P->s = s;
    P->beta = rkc2_beta(s);
    P->A = malloc(sizeof(double) * (size_t)(s * s + 2 * s));
    P->cf = calloc((size_t)s + 1, sizeof *P->cf);
    P->mf = calloc((size_t)s + 1, sizeof *P->mf);
    if (!P->A || !P->cf || !P->mf || !(P->beta > 0)) return -1;
    P->b = P->A + s * s, P->c = P->b + s;
    if (slow_table(s, P->A, P->b, P->c)) return -1;
    for (int i = 1; i <= s; i++) {
        double di = (i < s ? P->c[i] : 1.0) - P->c[i - 1];
        int sf = 0;
        if (fast_plan(di * h_rho, safety, &sf, &P->mf[i])) return -1;
        rkc2_coef(sf, &P->cf[i]);
    }
    return 0;
}

/* The ladder of slow stage counts from s0 (MR_LADDER above it, as the rkc2 integrator's), and
 * the stage derivatives' storage for the largest. */
static int mis_setup(rb_mrkc *mr, int s0, double h_rho, double safety)
{
    int hi = s0 + MR_LADDER > MR_MAX_SLOW ? MR_MAX_SLOW : s0 + MR_LADDER;
    mr->plan = calloc((size_t)(hi - s0 + 1), sizeof *mr->plan);
    if (!mr->plan) return -1;
    mr->nplan = 0;
    for (int s = s0; s <= hi; s++) {
        mis_plan *P = &mr->plan[mr->nplan];
        if (plan_make(P, s, h_rho, safety)) {
            free(P->A), free(P->cf), free(P->mf);
            memset(P, 0, sizeof *P);
            if (s == s0) return -1;
            break;
        }
        mr->nplan++;
    }
    const size_t ny = (size_t)mr->m->ny, smax = (size_t)mr->plan[mr->nplan - 1].s;
    mr->FS = malloc(sizeof(double) * (smax + 1) * ny);
    if (!mr->FS) return -1;
    mr->g = mr->FS + smax * ny;
    mr->cur = 0;
    return 0;
}

/* The slow stages for this tick (before it): raised at once when the need (the start-up radius
 * with the safety factor, or the latent tire root of the last tick's outputs, rb_internal.h)
 * exceeds the interval in use; lowered after MR_LOWER_AFTER ticks in a row that would allow
 * fewer. The rkc2 integrator's rule (integrator.c) without its running power iteration. */
static void decide_plan(rb_mrkc *mr, const rb_model *m, const rb_data *d)
{
    const double need = mr->H * fmax(mr->rho_run / mr->safety, rb_tire_latent_root(m, d));
    int c = mr->cur;
    if (need > mr->plan[c].beta) {
        int t = c;
        while (t + 1 < mr->nplan && mr->plan[t].beta < MR_RAISE_TO * need)
            t++;
        if (mr->plan[t].beta < need) mr->info.saturated++;
        if (t > c) mr->info.raises++;
        mr->cur = t, mr->low_count = 0;
    } else if (c > 0) {
        int t = 0;
        while (t < c && mr->plan[t].beta < MR_LOWER_AT * need)
            t++;
        if (t >= c)
            mr->low_count = 0;
        else if (++mr->low_count >= MR_LOWER_AFTER)
            mr->cur = t, mr->low_count = 0;
    }
    mr->info.slow_stages = mr->plan[mr->cur].s;
    if (mr->info.slow_stages > mr->info.peak_stages) mr->info.peak_stages = mr->info.slow_stages;
}

rb_mrkc *rb_mrkc_create(const rb_model *m, rb_data *d, rb_stability *stab, rb_error *err)
{
    const rb_integrator_opts *o = &m->integ;
    const size_t ny = (size_t)m->ny;
    memset(stab, 0, sizeof *stab);
    rb_mrkc *mr = calloc(1, sizeof *mr);
    if (mr)
        mr->every = o->recheck_every > 0 ? o->recheck_every : o->recheck_every == 0 ? MR_EVERY : 0;
    if (mr) mr->df = rb_data_make(m), mr->fast = malloc(sizeof(int) * (size_t)(m->njoint + 1));
    if (mr) mr->ylast = malloc(sizeof(double) * 16 * ny + sizeof(double) * 6 * (size_t)m->nbody);
    if (!mr || !mr->df || !mr->fast || !mr->ylast) {
        rb_mrkc_free(mr, d);
        rb_error_set(err, m->source, 0, 0, "integrator '%s': out of memory", RB_MRKC_NAME);
        return NULL;
    }
    double *p = mr->ylast + ny;
    mr->ystart = p, p += ny;
    mr->y0 = p, p += ny;
    for (int k = 0; k < 3; k++)
        mr->yb[k] = p, p += ny;
    mr->F0 = p, p += ny;
    mr->Fj = p, p += ny;
    mr->tmp = p, p += ny;
    mr->work = p, p += 3 * ny;
    mr->f0 = p, p += 6 * (size_t)m->nbody;
    mr->jv_v = p, p += ny;
    mr->jv_fv = p;
    mr->m = m, mr->d = d;
    memcpy(mr->df->y, d->y, sizeof(double) * ny);
    sync_inputs(m, d, mr->df);
    const double safety = o->safety > 0 && o->safety <= 1 ? o->safety : 0.8;
    const int nsub = o->substeps > 0 ? o->substeps : 1;
    const double H = o->dt / nsub;
    mr->tfast = d->t;

    /* the estimates with the clearances closed, as stable_step does */
    int conv, fail = 0;
    d->gaps_closed = mr->df->gaps_closed = 1;
    double rho_full = 0;
    fail |= rb_power_radius(m->ny, d->y, pw_full, mr, mr->work, 1, &rho_full, &conv);
    if (!fail) fail |= refresh(mr, m, d);
    double latent = fail ? 0 : rb_tire_latent_root(m, d);
    /* candidates: bushing joints by their own rate, fastest first; a candidate set is every
     * joint at or above a rate (joints of equal rate, a left and right pair, go together) */
    int order[512], nb = 0;
    double rate[512], omega[512];
    for (int j = 0; j < m->njoint && nb < 512; j++)
        if (m->joint[j].model == RB_BUSHING) {
            double r = rb_bushing_rate(m, j, &omega[nb]), w = omega[nb];
            int i = nb++;
            while (i > 0 && rate[i - 1] < r)
                rate[i] = rate[i - 1], order[i] = order[i - 1], omega[i] = omega[i - 1], i--;
            rate[i] = r, order[i] = j, omega[i] = w;
        }
    /* MR2 (docs/performance.md): a slow bushing's spring is split from the kinematics
     * (leapfrog-like, stable to H omega < 2): its H omega must stay below MR_SLOW_H_OMEGA */
    double wslow_max = 0; /* the largest omega of the joints left slow */
    double best_cost = INFINITY;
    int best_k = -1, best_sS = 0, best_sF = 0, ncand = 0;
    double best_rS = 0, best_rF = 0, best_beta = 0;
    for (int k = 1; !fail && k <= nb && ncand < MR_MAX_FAST; k++) {
        if (k < nb && rate[k] >= rate[k - 1] * (1.0 - 1e-9)) continue; /* the group goes on */
        ncand++;
        wslow_max = 0;
        for (int i = k; i < nb; i++)
            wslow_max = fmax(wslow_max, omega[i]);
        if (H * wslow_max > MR_SLOW_H_OMEGA) continue;
        mr->nfast = k;
        for (int i = 0; i < k; i++)
            mr->fast[i] = order[i];
        capture_f0(mr, d->t, d->y);
        double rS = 0, rF = 0;
        if (rb_power_radius(m->ny, d->y, pw_fast, mr, mr->work, 1, &rF, &conv) ||
            rb_power_radius(m->ny, d->y, pw_slow, mr, mr->work, 1, &rS, &conv)) {
            fail = 1;
            break;
        }
        double need = fmax(H * rS, H * latent * safety);
        int sS = o->stages > 0 ? o->stages : rb_table_min_stages("rkc2", need, safety);
        if (sS > 0 && o->stages <= 0 && sS < o->min_stages) sS = o->min_stages;
        int nfr = 0;
        double beta = sS > 0 ? rkc2_beta(sS) : 0;
        /* configured stages: refused, as rb_integrator_init refuses rkc2, above the interval */
        if (sS < 0 || sS > MR_MAX_SLOW || H * rS > beta || fast_rhs(sS, H * rF, safety, &nfr))
            continue;
        double cost = sS * (1.0 + MR_FAST_COST) + nfr * MR_FAST_COST + 1.0;
        const int sF = nfr;
        if (cost < best_cost)
            best_cost = cost, best_k = k, best_sS = sS, best_sF = sF, best_rS = rS, best_rF = rF,
            best_beta = beta;
    }
    d->gaps_closed = mr->df->gaps_closed = 0;
    if (!fail) fail |= refresh(mr, m, d); /* outputs and the frozen operator at the state */
    if (fail || best_k < 0) {
        if (fail)
            rb_error_set(err, m->source, 0, 0,
                         "integrator '%s': no multirate estimate at the initial state "
                         "(non-finite right-hand side)",
                         RB_MRKC_NAME);
        else if (!nb)
            rb_error_set(err, m->source, 0, 0, "integrator '%s': the model has no bushing joint",
                         RB_MRKC_NAME);
        else if (o->stages > 0)
            rb_error_set(err, m->source, 0, 0,
                         "integrator '%s' with %d slow stages: step %g s exceeds the slow "
                         "partition's stable step for every fast partition tried (%d); raise "
                         "stages or set them to 0 (auto)",
                         RB_MRKC_NAME, o->stages, H, ncand);
        else
            rb_error_set(err, m->source, 0, 0,
                         "integrator '%s': no stable fast partition (step %g s: every candidate "
                         "leaves a bushing spring with h omega above %g in the slow part, or "
                         "needs more than %d fast stages x %d substeps)",
                         RB_MRKC_NAME, H, MR_SLOW_H_OMEGA, MR_FAST_STAGES, MR_MAX_FSUB);
        rb_mrkc_free(mr, d);
        return NULL;
    }
    mr->nfast = best_k;
    for (int i = 0; i < best_k; i++)
        mr->fast[i] = order[i];
    double beta = best_beta;
    if (mis_setup(mr, best_sS, H * best_rF, safety)) {
        rb_error_set(err, m->source, 0, 0, "integrator '%s': out of memory", RB_MRKC_NAME);
        rb_mrkc_free(mr, d);
        return NULL;
    }
    mr->info.nfast = best_k;
    mr->info.slow_stages = mr->info.peak_stages = best_sS;
    mr->info.max_stages = mr->plan[mr->nplan - 1].s;
    mr->H = H;
    mr->safety = safety;
    mr->info.rho_slow = best_rS;
    running_reset(mr);
    mr->info.fast_per_step = best_sF;
    mr->info.rho_full = rho_full;
    mr->info.rho_slow = best_rS;
    mr->info.rho_fast = best_rF;
    mr->info.nfast_rhs = 0;
    stab->rho = best_rS;
    stab->stages = best_sS;
    stab->substeps = nsub;
    stab->interval = beta;
    stab->h_stable = best_rS > 0 ? beta / best_rS : INFINITY;
    return mr;
}

/* The fast flow of stage interval i over h from time t, forced by g (in place on d->y). */
static int fast_flow(rb_mrkc *mr, int i, double t, double h)
{
    const mis_plan *P = &mr->plan[mr->cur];
    const double hf = h / P->mf[i];
    for (int k = 0; k < P->mf[i]; k++) {
        if (rkc_step(mr, &P->cf[i], forced_fn, t + k * hf, hf, mr->d->y)) return 1;
        rb_renormalise(mr->m, mr->d->y);
    }
    return 0;
}

/* One step of the multirate infinitesimal step (MIS) coupling (Wensch, Knoth & Galant 2009)
 * on the rkc2 table (A, b, c): stage i >= 1 is the fast flow from Y_i-1 over
 * (c_i - c_i-1) H, forced by sum_j (a_ij - a_i-1,j) / (c_i - c_i-1) f_S(Y_j); the last one runs
 * to c = 1 with the weights b. Without a fast part it is the rkc2 step itself (the slow
 * stability interval is rkc2's); the fast flows start from the slow stages, so the fast
 * variables follow the slow forcing (the quasi-static arm of a stiff bushing). */
static int mis_step(rb_mrkc *mr, double t0, double H)
{
    const mis_plan *P = &mr->plan[mr->cur];
    const int s = P->s, n = mr->m->ny;
    double *y = mr->d->y;
    if (slow_fn(mr, t0, y, mr->FS)) return 1;
    for (int i = 1; i <= s; i++) {
        const double ci = i < s ? P->c[i] : 1.0, di = ci - P->c[i - 1];
        const double *Ai = i < s ? P->A + i * s : P->b, *Ap = P->A + (i - 1) * s;
        for (int k = 0; k < n; k++)
            mr->g[k] = 0.0;
        for (int j = 0; j < i; j++) {
            const double w = (Ai[j] - Ap[j]) / di, *F = mr->FS + (size_t)j * n;
            for (int k = 0; k < n; k++)
                mr->g[k] += w * F[k];
        }
        if (fast_flow(mr, i, t0 + P->c[i - 1] * H, di * H)) return 1;
        if (i < s && slow_fn(mr, t0 + ci * H, y, mr->FS + (size_t)i * n)) return 1;
    }
    return 0;
}

int rb_mrkc_step(rb_mrkc *mr, const rb_model *m, rb_data *d, double h, int n)
{
    mr->m = m, mr->d = d;
    sync_inputs(m, d, mr->df);
    if (!mr->frozen_ok || d->t != mr->tlast ||
        memcmp(d->y, mr->ylast, sizeof(double) * (size_t)m->ny))
        if (refresh(mr, m, d)) {
            d->warning[RB_WARN_INTEGRATOR]++;
            return RB_STEP_FAILED;
        }
    const double hs = h / (n > 0 ? n : 1);
    if (mr->every > 0) decide_plan(mr, m, d);
    for (int i = 0; i < (n > 0 ? n : 1); i++) {
        const double t0 = d->t;
        memcpy(mr->ystart, d->y, sizeof(double) * (size_t)m->ny);
        capture_f0(mr, t0, d->y);
        double eps = 0;
        if (i == 0 && mr->every > 0) product_begin(mr, t0, d->y, &eps);
        int bad = mis_step(mr, t0, hs);
        if (!bad && eps > 0) product_end(mr, eps);
        if (!bad) {
            d->t = t0 + hs;
            d->nstep++;
            bad = refresh(mr, m, d); /* the published outputs, and the next step's operator */
        }
        if (bad) {
            memcpy(d->y, mr->ystart, sizeof(double) * (size_t)m->ny);
            d->t = t0;
            mr->frozen_ok = 0;
            d->warning[RB_WARN_INTEGRATOR]++;
            return RB_STEP_FAILED;
        }
    }
    return RB_STEP_OK;
}

/* ---- the names rb_integrator_init accepts (rb.h), for the loader's messages ------------------ */

int rb_integrator_table_known(const char *name)
{
    return name && (!strcmp(name, RB_MRKC_NAME) || rb_table_find(name));
}

const char *rb_integrator_table_names(void)
{
    static char buf[512];
    if (!buf[0]) {
        size_t n = 0;
        for (int i = 0; i < rb_table_count() && n < sizeof buf; i++)
            n += (size_t)snprintf(buf + n, sizeof buf - n, "%s, ", rb_table_get(i)->name);
        if (n < sizeof buf) snprintf(buf + n, sizeof buf - n, "%s", RB_MRKC_NAME);
    }
    return buf;
}
