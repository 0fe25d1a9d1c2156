/* bench_suite: the engine's and the car's figures of make bench (issue 6, "The suite"). Prints
 * them and writes them as one JSON object (--json FILE). Every figure is a percentile of
 * samples or a ratio between samples taken in this one run; nothing here passes or fails.
 *
 *   rhs       right-hand side of each variant of config/vehicles/paper_car.yaml (opened through
 *             rb_run_open like the server: lane_change_90, substeps and stages auto), whole and
 *             split into the stages of rhs.c (rb_kinematics, rb_forces_applied incl. tires,
 *             rb_bushings, rb_constraints_solve incl. the mass solve; "rest" = whole - stages:
 *             the free-body Newton-Euler of bushing models, packing ydot, the finite check)
 *   tick      1 kHz tick as the server steps it (inputs held with rb_run_set_inputs, rb_step with
 *             the auto substeps, each variant on its own table), interleaved tick by tick with
 *             the same right-hand side stepped by a plain loop of the same Butcher table
 *             (rb_table_create of the chosen table and stages; stages no later stage or b uses
 *             are skipped): SUNDIALS' own share; none for mrkc2. Then the bushing variant on
 *             mrkc2 and rkc2, alternated tick by tick (issue 18)
 *   rate      highest sustainable tick rate: tick cost measured at each rate with the server's
 *             substeps for it (ceil(period / chosen substep)), asfast; the rate where p99 of the
 *             tick reaches 80 % of the period (log-interpolated between the bracketing rates)
 *   systems   the car's systems (docs/vehicle.md): the powertrain's and the brakes' ECU steps
 *             alone (rb_pt_step, rb_brake_step), and the 1 kHz tick (rb_run_set_inputs +
 *             rb_step) of acceleration_full_throttle with its powertrain, with the brake system
 *             of braking_100_abs, with both and with neither (the paper's elements); the engine
 *             rotor's share of the powertrain run's right-hand side
 *   scaling   cost per simulated second at 1 kHz against model size: chains of 17..340 links
 *             (ideal revolute joints with zonneveld_5_3_4, revolute bushings with rkc2, auto
 *             substeps/stages) and 1, 2, 4, 8 paper cars in one model (specs merged with name
 *             prefixes, 4 m apart on the scenario's road, each started from the settled state)
 *
 * Usage: bench_suite [ROOT] [--quick] [--json FILE] [--only rhs,tick,rate,scaling,steering]. The
 * JSON is written through jansson. */
#define _GNU_SOURCE /* RUSAGE_THREAD */
#include "rb.h"
#include "rb_car.h"
#include "rb_cli.h"
#include "rb_file.h"
#include "rb_json_file.h"
#include "rb_integrator.h"
#include "rb_internal.h"
#include "rb_load.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "rb_opt.h"

static int g_quick;
static json_t *g_json; /* the figures (--json FILE), written at the end */
static const char *g_root = ".";

/* ---- samples and statistics ------------------------------------------------------------------ */
typedef struct stats {
    int n;
    double p50, p99, p999, max, mean; /* seconds */
} stats;

/* Sorts v. */
static stats stats_of(double *v, int n)
{
    stats s = {n, 0, 0, 0, 0, 0};
    if (n <= 0) return s;
    double sum = 0;
    for (int k = 0; k < n; k++)
        sum += v[k];
    qsort(v, (size_t)n, sizeof *v, rb_cli_cmp_double);
    s.p50 = rb_cli_percentile(v, n, 0.5);
    s.p99 = rb_cli_percentile(v, n, 0.99);
    s.p999 = rb_cli_percentile(v, n, 0.999);
    s.max = v[n - 1];
    s.mean = sum / n;
    return s;
}

/* x as a JSON number with the precision fmt prints ("%.4f", "%.3e"): the figures keep the
 * digits they had; null when not finite (jansson refuses NaN and infinities) */
static json_t *num(double x, const char *fmt)
{
    if (!isfinite(x)) return json_null();
    char b[64];
    snprintf(b, sizeof b, fmt, x);
    return json_real(strtod(b, NULL));
}

static void set(json_t *o, const char *key, json_t *v)
{
    json_object_set_new(o, key, v);
}

static void set_stats(json_t *o, const char *key, stats s)
{
    set(o, key,
        json_pack("{si so so so so so}", "n", s.n, "p50_us", num(1e6 * s.p50, "%.4f"), "p99_us",
                  num(1e6 * s.p99, "%.4f"), "p999_us", num(1e6 * s.p999, "%.4f"), "max_us",
                  num(1e6 * s.max, "%.4f"), "mean_us", num(1e6 * s.mean, "%.4f")));
}

static double *alloc_d(size_t n)
{
    double *p = calloc(n ? n : 1, sizeof *p);
    if (!p) {
        fprintf(stderr, "bench_suite: out of memory\n");
        exit(1);
    }
    return p;
}

static void die_err(const char *what, const rb_error *e)
{
    char buf[1200];
    fprintf(stderr, "bench_suite: %s: %s\n", what, rb_error_str(e, buf, sizeof buf));
    exit(1);
}

/* The calling thread's CPU time (s): a tick's CPU time below its wall time is time the thread
 * was not running (preempted by another process on a busy machine). */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Involuntary context switches of this thread so far (preemptions). */
static long preemptions(void)
{
    struct rusage ru;
    return getrusage(RUSAGE_THREAD, &ru) ? -1 : ru.ru_nivcsw;
}

/* Median cost of one clock read (subtracted nowhere, reported so small stages can be judged). */
static double clock_cost(void)
{
    enum { N = 20001 };
    static double v[N];
    for (int k = 0; k < N; k++) {
        double a = rb_cli_now();
        v[k] = rb_cli_now() - a;
    }
    return stats_of(v, N).p50;
}

/* ---- opening the car like the server (rb_server_open: substeps auto, stages as the file) ---- */
static const char *g_variants[3] = {"ideal", "bushing", "compliant"};

static void open_car_table(rb_run *r, const char *variant, int stages, const char *table)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/config/scenarios/lane_change_90.yaml", g_root);
    rb_run_opts o = rb_run_opts_default();
    o.variant = variant;
    o.substeps = 0;
    o.stages = stages;
    o.table = table; /* NULL: the variant's own (paper_car.yaml integrator.variants) */
    rb_error e;
    if (rb_run_open(r, path, &o, &e)) die_err(variant, &e);
}

static void open_car(rb_run *r, const char *variant, int stages)
{
    open_car_table(r, variant, stages, NULL);
}

/* The server's tick: inputs sampled at the exact tick time and held, then rb_step. */
static void hold_inputs(rb_run *r, rb_data *d, double t)
{
    double v[4], rate[4];
    rb_inputs_at(&r->in, t, v, rate);
    rb_data *keep = r->d;
    r->d = d; /* rb_run_set_inputs works on r->d; without an integrator it only sets inputs */
    d->t = t;
    rb_run_set_inputs(r, v, rate);
    r->d = keep;
}

/* ---- a plain fixed-step loop of a Butcher table ---------------------------------------------- */
typedef struct plain_rk {
    ARKodeButcherTable B;
    int s, nused;
    int *used;     /* (s) 1: stage i feeds b or a later stage */
    double *K, *Y; /* (s ny), (ny) */
} plain_rk;

static void plain_make(plain_rk *p, const rb_model *m, const char *table, int stages)
{
    rb_error e;
    if (rb_table_create(table, stages, &p->B, &e)) die_err("table", &e);
    p->s = p->B->stages;
    p->used = calloc((size_t)p->s, sizeof *p->used);
    p->K = alloc_d((size_t)p->s * (size_t)m->ny);
    p->Y = alloc_d((size_t)m->ny);
    p->nused = 0;
    for (int i = 0; i < p->s; i++) {
        int u = p->B->b[i] != 0.0 || i == 0;
        for (int k = i + 1; k < p->s; k++)
            if (p->B->A[k][i] != 0.0) u = 1;
        p->used[i] = u;
        p->nused += u;
    }
}

static void plain_free(plain_rk *p)
{
    ARKodeButcherTable_Free(p->B);
    free(p->used), free(p->K), free(p->Y);
}

/* n substeps of h from (d->t, d->y), Euler parameters renormalised after each (as rb_step). */
static void plain_tick(plain_rk *p, const rb_model *m, rb_data *d, double h, int n)
{
    const int ny = m->ny, s = p->s;
    double *y = d->y;
    for (int st = 0; st < n; st++) {
        double t = d->t;
        for (int i = 0; i < s; i++) {
            if (!p->used[i]) continue;
            const double *Yi = y;
            if (i > 0) {
                memcpy(p->Y, y, sizeof(double) * (size_t)ny);
                for (int j = 0; j < i; j++) {
                    double a = h * p->B->A[i][j];
                    if (a == 0.0) continue;
                    const double *Kj = p->K + (size_t)j * ny;
                    for (int k = 0; k < ny; k++)
                        p->Y[k] += a * Kj[k];
                }
                Yi = p->Y;
            }
            rb_rhs(m, d, t + p->B->c[i] * h, Yi, p->K + (size_t)i * ny);
        }
        for (int i = 0; i < s; i++) {
            double bh = h * p->B->b[i];
            if (bh == 0.0) continue;
            const double *Ki = p->K + (size_t)i * ny;
            for (int k = 0; k < ny; k++)
                y[k] += bh * Ki[k];
        }
        for (int b = 0; b < m->nbody; b++) {
            double *q = y + 7 * b + 3;
            double nq = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
            for (int c = 0; c < 4; c++)
                q[c] /= nq;
        }
        d->t = t + h;
    }
}

/* ---- 1. right-hand side, whole and by stage -------------------------------------------------- */
enum { ST_KIN = 0, ST_FORCES, ST_BUSH, ST_SOLVE, ST_SUM, ST_WHOLE, ST_REUSE, ST_COUNT };
static const char *g_stage_names[ST_COUNT] = {"kinematics",       "applied_forces", "bushings",
                                              "constraint_solve", "stages_sum",     "whole",
                                              "solve_reused"};

static void bench_rhs(double tclock)
{
    int n = g_quick ? 3000 : 20000;
    printf("\n== right-hand side per variant (us; %d samples at the settled 90 km/h state; "
           "clock read %.3f us)\n",
           n, 1e6 * tclock);
    printf("%-10s %-17s %9s %9s %9s\n", "variant", "stage", "p50", "p99", "max");
    json_t *J = json_pack("{si ss so}", "samples", n, "state", "lane_change_90 settled, t = 0",
                          "clock_read_us", num(1e6 * tclock, "%.4f"));
    for (int v = 0; v < 3; v++) {
        rb_run r;
        open_car(&r, g_variants[v], -1);
        const rb_model *m = r.m;
        rb_data *d = r.d;
        double *ydot = alloc_d((size_t)m->ny);
        double *y = alloc_d((size_t)m->ny);
        memcpy(y, d->y, sizeof(double) * (size_t)m->ny);
        double t = d->t;
        double *smp[ST_COUNT];
        for (int k = 0; k < ST_COUNT; k++)
            smp[k] = alloc_d((size_t)n);
        for (int k = 0; k < 200; k++)
            rb_rhs(m, d, t, y, ydot);
        for (int k = 0; k < n; k++) {
            double t0 = rb_cli_now();
            rb_kinematics(m, d, y);
            double t1 = rb_cli_now();
            rb_forces_applied(m, d, t);
            double t2 = rb_cli_now();
            rb_bushings(m, d, t);
            /* at one state the solve would reuse its factor (constraint.c): forgotten, so that
             * each sample is a stage's solve, which factors; the reused one is timed apart */
            if (m->nconstr) rb_kkt_forget(d);
            double t3 = rb_cli_now();
            if (m->nconstr) rb_constraints_solve(m, d, t);
            double t4 = rb_cli_now();
            if (m->nconstr) rb_kkt_forget(d);
            double t4b = rb_cli_now();
            rb_rhs(m, d, t, y, ydot);
            double t5 = rb_cli_now();
            if (m->nconstr) rb_constraints_solve(m, d, t);
            double t6 = rb_cli_now();
            smp[ST_KIN][k] = t1 - t0, smp[ST_FORCES][k] = t2 - t1, smp[ST_BUSH][k] = t3 - t2;
            smp[ST_SOLVE][k] = t4 - t3, smp[ST_SUM][k] = (t4 - t3) + (t3 - t0);
            smp[ST_WHOLE][k] = t5 - t4b, smp[ST_REUSE][k] = t6 - t5;
        }
        stats st[ST_COUNT];
        for (int k = 0; k < ST_COUNT; k++)
            st[k] = stats_of(smp[k], n);
        json_t *V =
            json_pack("{si si si si si}", "bodies", m->nbody, "ny", m->ny, "constraint_rows",
                      m->nconstr, "bushings", m->nbushing, "tires", m->ntire);
        for (int k = 0; k < ST_COUNT; k++) {
            printf("%-10s %-17s %9.3f %9.3f %9.3f\n", k ? "" : g_variants[v], g_stage_names[k],
                   1e6 * st[k].p50, 1e6 * st[k].p99, 1e6 * st[k].max);
            set_stats(V, g_stage_names[k], st[k]);
        }
        double rest = st[ST_WHOLE].p50 - st[ST_SUM].p50;
        printf("%-10s %-17s %9.3f   (whole p50 - stages p50: free-body Newton-Euler, ydot, "
               "checks)\n",
               "", "rest", 1e6 * rest);
        set(V, "rest_p50_us", num(1e6 * rest, "%.4f"));
        set(J, g_variants[v], V);
        for (int k = 0; k < ST_COUNT; k++)
            free(smp[k]);
        free(ydot), free(y);
        rb_run_close(&r);
    }
    set(g_json, "rhs", J);
}

/* ---- 2. tick at 1 kHz: rb_step (SUNDIALS) against the plain loop ----------------------------- */
/* The bushing variant on its own table (mrkc2, paper_car.yaml) and on the other of rkc2 and
 * mrkc2, two runs from the same settled start stepped tick by tick in alternation (which goes
 * first swaps every tick), so the machine's load falls on both alike (issue 18). */
static void bench_tick_pair(int n, json_t *J)
{
    rb_run a, b;
    open_car(&a, "bushing", -1);
    const char *other = strcmp(a.m->integ.table, RB_MRKC_NAME) ? RB_MRKC_NAME : "rkc2";
    open_car_table(&b, "bushing", -1, other);
    rb_run *run[2] = {&a, &b};
    const double dt = a.m->integ.dt;
    double *tw[2] = {alloc_d((size_t)n), alloc_d((size_t)n)};
    double *tc[2] = {alloc_d((size_t)n), alloc_d((size_t)n)};
    long rhs[2] = {0, 0}, pre0 = 0;
    for (int k = -50; k < n; k++) { /* 50 warm-up ticks */
        if (k == 0) pre0 = preemptions();
        double t = dt * k + 50 * dt;
        for (int q = 0; q < 2; q++) {
            int i = (k & 1) ? 1 - q : q;
            rb_run *r = run[i];
            long r0 = r->d->nrhs;
            double ca = cpu_now(), wa = rb_cli_now();
            hold_inputs(r, r->d, t);
            int rc = rb_step(r->m, r->d, dt, 0);
            double wb = rb_cli_now(), cb = cpu_now();
            if (rc)
                fprintf(stderr, "bench_suite: bushing on %s: rb_step failed at t = %g\n",
                        r->m->integ.table, t);
            if (k < 0) continue;
            tw[i][k] = wb - wa, tc[i][k] = cb - ca, rhs[i] += r->d->nrhs - r0;
        }
    }
    long npre = preemptions() - pre0;
    printf("bushing on mrkc2 and rkc2 side by side (%d ticks each, alternated tick by tick; %ld "
           "preemptions):\n",
           n, npre);
    json_t *P = json_pack("{ss si}", "method",
                          "the bushing variant on its own table and on the other of rkc2 and "
                          "mrkc2, two runs stepped tick by tick in alternation, first swapped "
                          "every tick",
                          "preemptions", (json_int_t)npre);
    stats S[2];
    for (int i = 0; i < 2; i++) {
        rb_integ_status st;
        rb_integrator_status(run[i]->d, &st);
        S[i] = stats_of(tw[i], n);
        stats C = stats_of(tc[i], n);
        printf("%-10s %-6s %6d %5d %8.2f %8.1f %8.1f %8.1f %8.1f   x real time %.1f (p50), %.1f "
               "(p99)%s\n",
               "bushing", run[i]->m->integ.table, st.stages, 1, (double)rhs[i] / n, 1e6 * S[i].p50,
               1e6 * S[i].p99, 1e6 * S[i].max, 1e6 * C.p99, dt / S[i].p50, dt / S[i].p99,
               i ? "" : "  (the file's)");
        json_t *V = json_pack("{ss si so so so}", "table", run[i]->m->integ.table, "stages",
                              st.stages, "rhs_per_tick", num((double)rhs[i] / n, "%.3f"),
                              "real_time_factor_p50", num(dt / S[i].p50, "%.3f"),
                              "real_time_factor_p99", num(dt / S[i].p99, "%.3f"));
        set_stats(V, "tick", S[i]);
        set_stats(V, "tick_cpu", C);
        set(P, i ? "other" : "own", V);
    }
    printf("%-10s   %s/%s p50 %.3f, p99 %.3f\n", "", a.m->integ.table, b.m->integ.table,
           S[0].p50 / S[1].p50, S[0].p99 / S[1].p99);
    set(P, "own_over_other_p50", num(S[0].p50 / S[1].p50, "%.4f"));
    set(P, "own_over_other_p99", num(S[0].p99 / S[1].p99, "%.4f"));
    set(J, "bushing_pair", P);
    for (int i = 0; i < 2; i++)
        free(tw[i]), free(tc[i]);
    rb_run_close(&a);
    rb_run_close(&b);
}

static void bench_tick(void)
{
    int n = g_quick ? 2000 : 8000;
    printf("\n== 1 kHz tick per variant on its own table (the vehicle file's, per variant): the "
           "server's rb_step (SUNDIALS ERKStep, or mrkc2's multirate step) and a plain loop of "
           "the same Butcher table, interleaved, %d ticks from the settled start (us; cpu = the "
           "thread's CPU time in the tick, wall minus cpu = preempted; stages: mrkc2's slow "
           "ones)\n",
           n);
    printf("%-10s %-6s %6s %5s %8s %8s %8s %8s %8s %8s %8s %8s\n", "variant", "table", "stages",
           "subst", "rhs/tick", "p50", "p99", "max", "cpu p99", "plainp50", "plainp99", "plainrhs");
    json_t *J = json_pack("{si ss}", "ticks", n, "method",
                          "rb_run_set_inputs + rb_step at 1 ms, auto substeps, asfast; plain = "
                          "hand-written loop of the same Butcher table on a second rb_data, "
                          "interleaved tick by tick; rhs_p50 = one rb_rhs per tick at the tick's "
                          "state, interleaved too; cpu = CLOCK_THREAD_CPUTIME_ID over the tick");
    for (int v = 0; v < 3; v++) {
        rb_run r;
        open_car(&r, g_variants[v], -1);
        const rb_model *m = r.m;
        rb_data *d = r.d;
        rb_stability chosen;
        rb_integrator_chosen(d, &chosen);
        /* the plain loop needs a Butcher table: none for mrkc2 (the multirate coupling) */
        const int has_plain = rb_table_find(m->integ.table) != NULL;
        plain_rk p;
        memset(&p, 0, sizeof p);
        if (has_plain) plain_make(&p, m, m->integ.table, chosen.stages);
        rb_data *d2 = rb_data_make(m), *d3 = rb_data_make(m);
        memcpy(d2->y, d->y, sizeof(double) * (size_t)m->ny);
        const double dt = m->integ.dt;
        double *ts = alloc_d((size_t)n), *tp = alloc_d((size_t)n), *tc = alloc_d((size_t)n);
        double *tpc = alloc_d((size_t)n), *tr = alloc_d((size_t)n), *ydot3 = alloc_d((size_t)m->ny);
        long rs = 0, rp = 0, pre0 = 0;
        for (int k = -50; k < n; k++) { /* 50 warm-up ticks */
            if (k == 0) pre0 = preemptions();
            double t = dt * k + 50 * dt;
            long r0 = d->nrhs;
            double ca = cpu_now(), a = rb_cli_now();
            hold_inputs(&r, d, t);
            int rc = rb_step(m, d, dt, 0);
            double b = rb_cli_now(), cb = cpu_now();
            long r1 = d2->nrhs;
            double b2 = rb_cli_now();
            hold_inputs(&r, d2, t);
            if (has_plain) plain_tick(&p, m, d2, dt / chosen.substeps, chosen.substeps);
            double c = rb_cli_now(), cc = cpu_now();
            /* one right-hand side at the tick's state, under the same conditions */
            memcpy(d3->y, d->y, sizeof(double) * (size_t)m->ny);
            hold_inputs(&r, d3, d->t);
            double ra = rb_cli_now();
            rb_rhs(m, d3, d3->t, d3->y, ydot3);
            double rr = rb_cli_now() - ra;
            if (rc)
                fprintf(stderr, "bench_suite: %s: rb_step failed at t = %g\n", g_variants[v], t);
            if (k < 0) continue;
            ts[k] = b - a, tp[k] = c - b2, tc[k] = cb - ca, tpc[k] = cc - cb, tr[k] = rr;
            rs += d->nrhs - r0, rp += d2->nrhs - r1;
        }
        long npre = preemptions() - pre0;
        /* the same method: the two trajectories agree to roundoff (checked, reported) */
        double dev = 0, scale = 0;
        for (int k = 0; k < m->nq; k++) {
            dev = fmax(dev, fabs(d->y[k] - d2->y[k]));
            scale = fmax(scale, fabs(d->y[k]));
        }
        if (has_plain && !(dev <= 1e-8 * fmax(1.0, scale)))
            printf("WARNING: %s: the plain loop and rb_step end %.3e m apart: not the same method "
                   "(the integrator's share below compares different things)\n",
                   g_variants[v], dev);
        stats S = stats_of(ts, n), P = stats_of(tp, n), C = stats_of(tc, n), PC = stats_of(tpc, n);
        double rhs_p50 = stats_of(tr, n).p50;
        double rpt = (double)rs / n, ppt = (double)rp / n;
        double over_s = S.p50 - rpt * rhs_p50, over_p = P.p50 - ppt * rhs_p50;
        if (has_plain) {
            printf("%-10s %-6s %6d %5d %8.2f %8.1f %8.1f %8.1f %8.1f %8.1f %8.1f %8.2f\n",
                   g_variants[v], m->integ.table, chosen.stages, chosen.substeps, rpt, 1e6 * S.p50,
                   1e6 * S.p99, 1e6 * S.max, 1e6 * C.p99, 1e6 * P.p50, 1e6 * P.p99, ppt);
            printf("%-10s   rb_step/plain %.3f (p50); beyond rhs/tick x rhs p50 (%.2f us): "
                   "SUNDIALS %.1f us, plain %.1f us; x real time %.1f (p50); |y - y_plain| %.1e m "
                   "after %.2f s; %ld preemptions\n",
                   "", S.p50 / P.p50, 1e6 * rhs_p50, 1e6 * over_s, 1e6 * over_p, dt / S.p50, dev,
                   n * dt + 50 * dt, npre);
        } else {
            printf("%-10s %-6s %6d %5d %8.2f %8.1f %8.1f %8.1f %8.1f %8s %8s %8s\n", g_variants[v],
                   m->integ.table, chosen.stages, chosen.substeps, rpt, 1e6 * S.p50, 1e6 * S.p99,
                   1e6 * S.max, 1e6 * C.p99, "-", "-", "-");
            printf("%-10s   multirate (slow stages above; full rhs/tick counted): no plain loop; "
                   "x real time %.1f (p50); %ld preemptions\n",
                   "", dt / S.p50, npre);
        }
        json_t *V = json_pack(
            "{ss si si si si so so so so}", "table", m->integ.table, "stages", chosen.stages,
            "table_stages", p.s, "plain_stages_used", p.nused, "substeps", chosen.substeps,
            "h_stable_s", num(chosen.h_stable, "%.4e"), "spectral_radius", num(chosen.rho, "%.4e"),
            "rhs_per_tick", num(rpt, "%.3f"), "plain_rhs_per_tick", num(ppt, "%.3f"));
        set_stats(V, "tick", S);
        set_stats(V, "tick_cpu", C);
        if (has_plain) {
            set_stats(V, "plain_tick", P);
            set_stats(V, "plain_tick_cpu", PC);
        }
        set(V, "preemptions", json_integer(npre));
        set(V, "rhs_p50_us", num(1e6 * rhs_p50, "%.4f"));
        set(V, "real_time_factor_p50", num(dt / S.p50, "%.3f"));
        set(V, "real_time_factor_mean", num(dt / S.mean, "%.3f"));
        if (has_plain) {
            set(V, "tick_over_plain_p50", num(S.p50 / P.p50, "%.4f"));
            set(V, "sundials_overhead_p50_us", num(1e6 * over_s, "%.3f"));
            set(V, "plain_overhead_p50_us", num(1e6 * over_p, "%.3f"));
            set(V, "plain_real_time_factor_p50", num(dt / P.p50, "%.3f"));
            set(V, "max_position_deviation_m", num(dev, "%.3e"));
        }
        set(V, "position_scale_m", num(scale, "%.3e"));
        set(J, g_variants[v], V);
        free(ts), free(tp), free(tc), free(tpc), free(tr), free(ydot3);
        rb_data_free(d3);
        if (has_plain) plain_free(&p);
        rb_data_free(d2);
        rb_run_close(&r);
    }
    bench_tick_pair(n, J);
    set(g_json, "tick_1khz", J);
}

/* ---- 3. highest sustainable rate ---------------------------------------------------------------
 */
static const int g_rates[] = {500,  630,  800,  1000,  1250,  1600,  2000,  2500,  3150,  4000,
                              5000, 6300, 8000, 10000, 12500, 16000, 20000, 25000, 31500, 40000};
enum { NRATES = sizeof g_rates / sizeof g_rates[0] };

/* The rate where f(rate) = p99 / (0.8 period) crosses 1, log-interpolated between the last
 * rate below and the first above; -rate when never crossed (bounded below), 0 when the first
 * rate is already above (bounded above by it). */
typedef struct crossing {
    int prev_r, done;
    double prev_f, rate;
} crossing;

static void crossing_add(crossing *c, int R, double f)
{
    if (c->done) return;
    if (f > 1.0) {
        c->done = 1;
        c->rate = c->prev_r
                      ? exp(log(c->prev_r) + (log(R) - log(c->prev_r)) * (0 - log(c->prev_f)) /
                                                 (log(f) - log(c->prev_f)))
                      : 0.0;
        return;
    }
    c->prev_r = R, c->prev_f = f, c->rate = -R;
}

static void crossing_print(const char *what, const crossing *c)
{
    if (c->rate > 0)
        printf("%s %.0f Hz", what, c->rate);
    else if (c->rate < 0)
        printf("%s >= %.0f Hz (the last rate tried)", what, -c->rate);
    else
        printf("%s < %d Hz (the lowest rate tried)", what, g_rates[0]);
}

/* Tick cost at rate R with sub substeps: n ticks of run r from its time *t (advanced). */
static void rate_point(rb_run *r, int R, int sub, int n, double *ts, double *tc, double *t,
                       stats *S, stats *C)
{
    double dt = 1.0 / R;
    for (int k = -20; k < n; k++) {
        double ca = cpu_now(), a = rb_cli_now();
        hold_inputs(r, r->d, *t);
        rb_step(r->m, r->d, dt, sub);
        double b = rb_cli_now(), cb = cpu_now();
        *t += dt;
        if (k >= 0) ts[k] = b - a, tc[k] = cb - ca;
    }
    *S = stats_of(ts, n), *C = stats_of(tc, n);
}

static int server_substeps(const rb_run *r, double dt)
{
    rb_stability st;
    rb_integrator_chosen(r->d, &st);
    int sub = (int)ceil(dt / (r->m->integ.dt / st.substeps) - 1e-9);
    return sub < 1 ? 1 : sub;
}

static void crossing_json(json_t *o, const char *key, const crossing *c)
{
    char k[64];
    snprintf(k, sizeof k, "%s_hz", key);
    set(o, k, json_integer(llround(c->rate != 0 ? fabs(c->rate) : g_rates[0])));
    snprintf(k, sizeof k, "%s_bound", key);
    set(o, k, json_string(c->rate > 0 ? "crossing" : c->rate < 0 ? "at_least" : "below"));
}

static void bench_rate(void)
{
    int n = g_quick ? 1000 : 4000;
    printf("\n== highest sustainable tick rate: p99 of the tick (server substeps at each rate, "
           "asfast, %d ticks per rate) against 80 %% of the period; rate:p99/budget (wall, cpu)\n",
           n);
    json_t *J = json_pack(
        "{si sf ss}", "ticks_per_rate", n, "budget_fraction", 0.8, "method",
        "asfast; substeps = ceil(period / chosen substep) as rb_server; stages as chosen at 1 "
        "kHz; criterion p99(tick) <= 0.8 period, crossing log-interpolated; cpu: the same with "
        "the thread's CPU time (what a quiet machine would give); tuned: RKC stages re-chosen "
        "for each rate's step (rb_table_min_stages at h = period, safety as the model, one "
        "substep, run reopened), which the server does not do today");
    for (int v = 0; v < 3; v++) {
        rb_run r;
        open_car(&r, g_variants[v], -1);
        rb_stability chosen;
        rb_integrator_chosen(r.d, &chosen);
        const rb_table_info *info = rb_table_find(r.m->integ.table);
        int tune = info && info->stabilized;
        double safety = r.m->integ.safety > 0 ? r.m->integ.safety : 0.8;
        double *ts = alloc_d((size_t)n), *tc = alloc_d((size_t)n);
        crossing cw = {0, 0, 0, 0}, cc = {0, 0, 0, 0}, tw = {0, 0, 0, 0}, tcpu = {0, 0, 0, 0};
        int tuned_stages = -1;
        double t = 0, tt = 0;
        rb_run rt; /* the run with stages tuned for the current rate */
        memset(&rt, 0, sizeof rt);
        printf("%-10s", g_variants[v]);
        json_t *pts = json_array();
        for (int i = 0; i < NRATES && !(cw.done && cc.done && (!tune || (tw.done && tcpu.done)));
             i++) {
            int R = g_rates[i];
            double dt = 1.0 / R;
            int sub = server_substeps(&r, dt);
            stats S, C, TS = {0}, TC = {0};
            rate_point(&r, R, sub, n, ts, tc, &t, &S, &C);
            double fw = S.p99 / (0.8 * dt), fc = C.p99 / (0.8 * dt);
            crossing_add(&cw, R, fw);
            crossing_add(&cc, R, fc);
            printf(" %d:%.2f,%.2f", R, fw, fc);
            json_t *pt = json_pack("{si si so so so so so so}", "rate_hz", R, "substeps", sub,
                                   "p50_us", num(1e6 * S.p50, "%.3f"), "p99_us",
                                   num(1e6 * S.p99, "%.3f"), "cpu_p50_us", num(1e6 * C.p50, "%.3f"),
                                   "cpu_p99_us", num(1e6 * C.p99, "%.3f"), "p99_over_budget",
                                   num(fw, "%.4f"), "cpu_p99_over_budget", num(fc, "%.4f"));
            if (tune && !(tw.done && tcpu.done)) {
                int sR = rb_table_min_stages(r.m->integ.table, dt * chosen.rho, safety);
                if (sR > 0 && sR != tuned_stages) {
                    if (rt.m) rb_run_close(&rt);
                    open_car(&rt, g_variants[v], sR);
                    tuned_stages = sR, tt = 0;
                }
                if (rt.m) {
                    /* sR stages are stable at h = period by construction: one substep (the
                     * server's formula would derive them from the 1 ms choice instead) */
                    int tsub = 1;
                    rate_point(&rt, R, tsub, n, ts, tc, &tt, &TS, &TC);
                    double gw = TS.p99 / (0.8 * dt), gc = TC.p99 / (0.8 * dt);
                    crossing_add(&tw, R, gw);
                    crossing_add(&tcpu, R, gc);
                    set(pt, "tuned_stages", json_integer(sR));
                    set(pt, "tuned_substeps", json_integer(tsub));
                    set(pt, "tuned_p50_us", num(1e6 * TS.p50, "%.3f"));
                    set(pt, "tuned_p99_us", num(1e6 * TS.p99, "%.3f"));
                    set(pt, "tuned_cpu_p99_us", num(1e6 * TC.p99, "%.3f"));
                    set(pt, "tuned_p99_over_budget", num(gw, "%.4f"));
                    set(pt, "tuned_cpu_p99_over_budget", num(gc, "%.4f"));
                }
            }
            json_array_append_new(pts, pt);
        }
        if (rt.m) rb_run_close(&rt);
        printf("\n%-10s ", "");
        crossing_print("highest sustainable rate (wall p99)", &cw);
        crossing_print("; from CPU time p99", &cc);
        if (tune) {
            crossing_print(";\n           stages tuned per rate: wall p99", &tw);
            crossing_print(", CPU time p99", &tcpu);
        }
        printf("\n");
        json_t *V = json_object();
        set(V, "points", pts);
        crossing_json(V, "max_rate", &cw);
        crossing_json(V, "max_rate_cpu", &cc);
        if (tune) {
            crossing_json(V, "tuned_max_rate", &tw);
            crossing_json(V, "tuned_max_rate_cpu", &tcpu);
        }
        set(J, g_variants[v], V);
        free(ts), free(tc);
        rb_run_close(&r);
    }
    set(g_json, "sustainable_rate", J);
}

/* ---- 4. scaling -------------------------------------------------------------------------------
 */
/* A chain of n links (1 kg, 0.2 m) hanging from the ground, tilted 0.3 rad, joined by revolute
 * joints: ideal, or bushings (radial 1.5e6 N/m, axial 3e5 N/m, tilt 210 N m/rad, b = 0.01 s). */
static rb_model *chain(int n, int model, const char *table)
{
    rb_spec *s = rb_spec_new();
    double L = 0.2, th = 0.3;
    int lr = -1, la = -1, lt = -1;
    if (model == RB_BUSHING) {
        rb_law *l = rb_spec_add_law(s, "radial", RB_LAW_LINEAR);
        l->k = 1.5e6, l->damp = 0.01;
        l = rb_spec_add_law(s, "axial", RB_LAW_LINEAR);
        l->k = 3e5, l->damp = 0.01;
        l = rb_spec_add_law(s, "tilt", RB_LAW_LINEAR);
        l->k = 210;
        lr = 0, la = 1, lt = 2;
    }
    for (int k = 0; k < n; k++) {
        char name[32];
        snprintf(name, sizeof name, "link%d", k);
        rb_body *b = rb_spec_add_body(s, name);
        b->mass = 1.0;
        b->inertia[0] = b->inertia[8] = 1.0 / 12.0 * L * L + 1e-3;
        b->inertia[4] = 1e-3 + 1.0 / 12.0 * L * L;
        b->r0[0] = (k + 0.5) * L * sin(th);
        b->r0[2] = -(k + 0.5) * L * cos(th);
        b->p0[0] = cos(th / 2), b->p0[2] = -sin(th / 2);
        snprintf(name, sizeof name, "j%d", k);
        rb_joint *j = rb_spec_add_joint(s, name, RB_JOINT_REVOLUTE, model, k - 1, k);
        j->si[2] = k == 0 ? 0.0 : -0.5 * L;
        j->sj[2] = 0.5 * L;
        j->ai[0] = 0, j->ai[1] = 1, j->ai[2] = 0;
        j->aj[0] = 0, j->aj[1] = 1, j->aj[2] = 0;
        j->law[RB_DIR_RADIAL] = lr, j->law[RB_DIR_AXIAL] = la, j->law[RB_DIR_TILT] = lt;
    }
    snprintf(s->integ.table, sizeof s->integ.table, "%s", table);
    s->integ.dt = 1e-3;
    s->integ.substeps = 0;
    s->integ.stages = 0;
    rb_error err;
    rb_model *m = rb_model_compile(s, &err);
    rb_spec_free(s);
    if (!m) die_err("chain", &err);
    return m;
}

/* Append copy number c of the car spec src to dst: names prefixed, indices shifted. */
static void spec_append(rb_spec *dst, const rb_spec *src, int c)
{
    int b0 = dst->nbody, l0 = dst->nlaw, i0 = dst->ninput;
    char name[RB_NAME_MAX];
#define PREFIXED(n) (snprintf(name, sizeof name, "c%d.%.50s", c & 1023, (n)), name)
    for (int k = 0; k < src->nlaw; k++) {
        rb_law *l = rb_spec_add_law(dst, "", src->law[k].kind);
        if (!l || rb_law_copy(l, &src->law[k])) exit(1);
        memcpy(l->name, PREFIXED(src->law[k].name), RB_NAME_MAX);
    }
    for (int k = 0; k < src->ninput; k++)
        rb_spec_add_input(dst, PREFIXED(src->input_name[k]));
    for (int k = 0; k < src->nbody; k++) {
        rb_body *b = rb_spec_add_body(dst, "");
        *b = src->body[k];
        memcpy(b->name, PREFIXED(src->body[k].name), RB_NAME_MAX);
        b->r0[1] += 4.0 * c;
    }
#define SHIFT_BODY(x) ((x) >= 0 ? (x) + b0 : (x))
#define SHIFT_LAW(x)  ((x) >= 0 ? (x) + l0 : (x))
#define SHIFT_DRIVE(dr)                                                                            \
    if ((dr).kind == RB_DRIVE_INPUT) (dr).channel += i0
    for (int k = 0; k < src->njoint; k++) {
        const rb_joint *sj = &src->joint[k];
        rb_joint *j = rb_spec_add_joint(dst, "", sj->type, sj->model, 0, 0);
        *j = *sj;
        memcpy(j->name, PREFIXED(sj->name), RB_NAME_MAX);
        j->bi = SHIFT_BODY(j->bi), j->bj = SHIFT_BODY(j->bj);
        for (int q = 0; q < RB_DIR_COUNT; q++)
            j->law[q] = SHIFT_LAW(j->law[q]);
        SHIFT_DRIVE(j->drive);
    }
    for (int k = 0; k < src->nforce; k++) {
        const rb_force *sf = &src->force[k];
        rb_force *f = rb_spec_add_force(dst, "", sf->type, 0, 0);
        *f = *sf;
        memcpy(f->name, PREFIXED(sf->name), RB_NAME_MAX);
        f->bi = SHIFT_BODY(f->bi), f->bj = SHIFT_BODY(f->bj);
        f->spring_law = SHIFT_LAW(f->spring_law), f->damper_law = SHIFT_LAW(f->damper_law);
        SHIFT_DRIVE(f->drive);
        SHIFT_DRIVE(f->point_drive);
    }
#undef PREFIXED
#undef SHIFT_BODY
#undef SHIFT_LAW
#undef SHIFT_DRIVE
}

/* ncar paper cars (variant) in one model, each started from the settled state of r. */
static rb_model *cars_model(const rb_run *r, const char *variant, int ncar)
{
    rb_error e;
    rb_spec *one = rb_spec_load_variant(r->sc.vehicle, variant, &e);
    if (!one) die_err("vehicle", &e);
    rb_spec *s = rb_spec_new();
    for (int c = 0; c < ncar; c++)
        spec_append(s, one, c);
    memcpy(s->gravity, one->gravity, sizeof s->gravity);
    s->baumgarte_alpha = one->baumgarte_alpha, s->baumgarte_beta = one->baumgarte_beta;
    s->regularization = one->regularization, s->drift_warn = one->drift_warn;
    s->integ = one->integ;
    s->integ.substeps = 0;
    snprintf(s->name, sizeof s->name, "%d_paper_cars", ncar);
    snprintf(s->variant, sizeof s->variant, "%s", variant);
    if (rb_spec_set_road(s, &r->m->road)) exit(1);
    rb_model *m = rb_model_compile(s, &e);
    rb_spec_free(s);
    rb_spec_free(one);
    if (!m) die_err("cars", &e);
    return m;
}

typedef struct scale_pt {
    int size, nbody, stages, substeps;
    double rhs_p50, rhs_per_tick, tick_p50, tick_p99, cost_per_sim_s, wall_per_sim_s;
} scale_pt;

/* rhs and tick figures of (m, d), integrator initialised; inputs(u, d, t) holds inputs. */
static void measure(const rb_model *m, rb_data *d, int nrhs, int nticks,
                    void (*inputs)(void *, rb_data *, double), void *u, scale_pt *p)
{
    double *ydot = alloc_d((size_t)m->ny), *v = alloc_d((size_t)(nrhs > nticks ? nrhs : nticks));
    for (int k = 0; k < 20; k++)
        rb_rhs(m, d, d->t, d->y, ydot);
    for (int k = 0; k < nrhs; k++) {
        double a = rb_cli_now();
        rb_rhs(m, d, d->t, d->y, ydot);
        v[k] = rb_cli_now() - a;
    }
    p->rhs_p50 = stats_of(v, nrhs).p50;
    rb_stability st;
    rb_integrator_chosen(d, &st);
    p->stages = st.stages, p->substeps = st.substeps, p->nbody = m->nbody;
    const double dt = m->integ.dt;
    double t0 = d->t;
    long r0 = 0;
    double w = 0;
    for (int k = -5; k < nticks; k++) {
        if (k == 0) r0 = d->nrhs;
        double t = t0 + (k + 5) * dt;
        double a = rb_cli_now();
        if (inputs) inputs(u, d, t);
        rb_step(m, d, dt, 0);
        double b = rb_cli_now();
        if (k >= 0) v[k] = b - a, w += b - a;
    }
    p->rhs_per_tick = (double)(d->nrhs - r0) / nticks;
    stats S = stats_of(v, nticks);
    p->tick_p50 = S.p50, p->tick_p99 = S.p99;
    p->cost_per_sim_s = S.p50 / dt; /* a percentile: robust against preemption */
    p->wall_per_sim_s = w / (nticks * dt);
    free(ydot), free(v);
}

/* Least squares y = a + b x; R^2. */
static void fit(const scale_pt *p, int n, double *a, double *b, double *r2)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
    for (int k = 0; k < n; k++) {
        double x = p[k].nbody, y = p[k].cost_per_sim_s;
        sx += x, sy += y, sxx += x * x, sxy += x * y, syy += y * y;
    }
    double den = n * sxx - sx * sx;
    *b = den != 0 ? (n * sxy - sx * sy) / den : 0;
    *a = (sy - *b * sx) / n;
    double ss_tot = syy - sy * sy / n, ss_res = 0;
    for (int k = 0; k < n; k++) {
        double e = p[k].cost_per_sim_s - (*a + *b * p[k].nbody);
        ss_res += e * e;
    }
    *r2 = ss_tot > 0 ? 1 - ss_res / ss_tot : 1;
}

static void report_series(json_t *J, const char *key, const char *label, scale_pt *p, int n)
{
    double a, b, r2;
    fit(p, n, &a, &b, &r2);
    double first = p[0].cost_per_sim_s / p[0].nbody,
           lastpb = p[n - 1].cost_per_sim_s / p[n - 1].nbody;
    printf("%-28s fit: cost/sim s = %.4g + %.4g x bodies (s), R^2 %.4f; per body: %.3g s "
           "(%d bodies) .. %.3g s (%d bodies), ratio %.2f\n",
           label, a, b, r2, first, p[0].nbody, lastpb, p[n - 1].nbody, lastpb / first);
    json_t *pts = json_array();
    for (int k = 0; k < n; k++)
        json_array_append_new(
            pts, json_pack("{si si si si so so so so so so so so}", "size", p[k].size, "bodies",
                           p[k].nbody, "stages", p[k].stages, "substeps", p[k].substeps,
                           "rhs_p50_us", num(1e6 * p[k].rhs_p50, "%.3f"), "rhs_per_tick",
                           num(p[k].rhs_per_tick, "%.2f"), "tick_p50_us",
                           num(1e6 * p[k].tick_p50, "%.3f"), "tick_p99_us",
                           num(1e6 * p[k].tick_p99, "%.3f"), "cost_per_sim_s",
                           num(p[k].cost_per_sim_s, "%.5f"), "wall_per_sim_s",
                           num(p[k].wall_per_sim_s, "%.5f"), "real_time_factor",
                           num(1.0 / p[k].cost_per_sim_s, "%.3f"), "rhs_p50_per_body_us",
                           num(1e6 * p[k].rhs_p50 / p[k].nbody, "%.4f")));
    set(J, key,
        json_pack("{so so so so so so so}", "points", pts, "fit_intercept_s", num(a, "%.6g"),
                  "fit_slope_s_per_body", num(b, "%.6g"), "fit_r2", num(r2, "%.5f"),
                  "cost_per_body_first_s", num(first, "%.6g"), "cost_per_body_last_s",
                  num(lastpb, "%.6g"), "cost_per_body_ratio_last_first",
                  num(lastpb / first, "%.4f")));
}

typedef struct cars_in {
    const rb_model *m;
    rb_run *r;
    int ncar, ninput_car;
} cars_in;

/* Every car gets the scenario's inputs at t (the car's channels shifted per copy). */
static void cars_inputs(void *u, rb_data *d, double t)
{
    cars_in *ci = u;
    rb_run *r = ci->r;
    double v[4], rate[4];
    rb_inputs_at(&r->in, t, v, rate);
    d->t = t;
    d->input_t0 = t;
    const rb_car *c = &r->car;
    for (int k = 0; k < ci->ncar; k++) {
        int o = k * ci->ninput_car;
        if (c->steer >= 0) d->input[o + c->steer] = v[0], d->input_rate[o + c->steer] = rate[0];
        if (c->drive >= 0) {
            d->input[o + c->drive] = v[3] + r->sc.max_drive_torque * v[1];
            d->input_rate[o + c->drive] = rate[3] + r->sc.max_drive_torque * rate[1];
        }
        if (c->brake >= 0) d->input[o + c->brake] = v[2], d->input_rate[o + c->brake] = rate[2];
    }
    rb_integrator_inputs_changed(ci->m, d);
}

static void bench_scaling(void)
{
    const int sizes[] = {17, 34, 85, 170, 340};
    const int ncars[] = {1, 2, 4, 8};
    int nrhs = g_quick ? 200 : 1000;
    double sim = g_quick ? 0.1 : 0.5; /* simulated seconds per point */
    printf("\n== scaling: cost per simulated second at 1 kHz = tick p50 x 1000 (asfast, %.2f s "
           "simulated per point, auto substeps/stages)\n",
           sim);
    printf("%-28s %6s %6s %5s %9s %8s %10s %10s %11s %8s\n", "model", "bodies", "stages", "subst",
           "rhs p50", "rhs/tick", "tick p50", "tick p99", "s / sim s", "x real");
    json_t *J =
        json_pack("{so si}", "simulated_s_per_point", num(sim, "%.3f"), "rhs_samples", nrhs);
    scale_pt pts[5];
    const char *labels[2] = {"chain, ideal revolute", "chain, revolute bushings"};
    const char *keys[2] = {"chain_ideal", "chain_bushing"};
    for (int c = 0; c < 2; c++) {
        for (int i = 0; i < 5; i++) {
            rb_model *m =
                chain(sizes[i], c ? RB_BUSHING : RB_IDEAL, c ? "rkc2" : "zonneveld_5_3_4");
            rb_data *d = rb_data_make(m);
            rb_error e;
            if (m->nconstr) rb_assemble(m, d, 1e-12, 20);
            if (rb_integrator_init(m, d, &e)) die_err("chain integrator", &e);
            pts[i].size = sizes[i];
            measure(m, d, nrhs, (int)lround(sim / m->integ.dt), NULL, NULL, &pts[i]);
            printf("%-28s %6d %6d %5d %9.2f %8.1f %10.1f %10.1f %11.4f %8.2f\n", labels[c],
                   pts[i].nbody, pts[i].stages, pts[i].substeps, 1e6 * pts[i].rhs_p50,
                   pts[i].rhs_per_tick, 1e6 * pts[i].tick_p50, 1e6 * pts[i].tick_p99,
                   pts[i].cost_per_sim_s, 1.0 / pts[i].cost_per_sim_s);
            rb_data_free(d);
            rb_model_free(m);
        }
        report_series(J, keys[c], labels[c], pts, 5);
    }
    int nv = g_quick ? 1 : 3;
    for (int v = 0; v < nv; v++) {
        const char *var = g_quick ? "bushing" : g_variants[v];
        rb_run r;
        open_car(&r, var, -1);
        for (int i = 0; i < 4; i++) {
            rb_model *m = cars_model(&r, var, ncars[i]);
            rb_data *d = rb_data_make(m);
            int nb = r.m->nbody;
            if (m->nbody != nb * ncars[i] || m->ny != r.m->ny * ncars[i]) {
                fprintf(stderr, "bench_suite: merged model has %d bodies, expected %d\n", m->nbody,
                        nb * ncars[i]);
                exit(1);
            }
            for (int k = 0; k < ncars[i]; k++)
                for (int b = 0; b < nb; b++) {
                    int B = k * nb + b;
                    memcpy(d->y + 7 * B, r.d->y + 7 * b, 7 * sizeof(double));
                    d->y[7 * B + 1] += 4.0 * k;
                    memcpy(d->y + m->nq + 6 * B, r.d->y + r.m->nq + 6 * b, 6 * sizeof(double));
                }
            rb_error e;
            if (m->nconstr && rb_assemble(m, d, 1e-10, 30) < 0)
                fprintf(stderr, "bench_suite: %d cars: assembly did not converge\n", ncars[i]);
            if (rb_integrator_init(m, d, &e)) die_err("cars integrator", &e);
            cars_in ci = {m, &r, ncars[i], r.m->ninput};
            pts[i].size = ncars[i];
            measure(m, d, nrhs, (int)lround(sim / m->integ.dt), cars_inputs, &ci, &pts[i]);
            char label[64];
            snprintf(label, sizeof label, "%d x paper car, %s", ncars[i], var);
            printf("%-28s %6d %6d %5d %9.2f %8.1f %10.1f %10.1f %11.4f %8.2f\n", label,
                   pts[i].nbody, pts[i].stages, pts[i].substeps, 1e6 * pts[i].rhs_p50,
                   pts[i].rhs_per_tick, 1e6 * pts[i].tick_p50, 1e6 * pts[i].tick_p99,
                   pts[i].cost_per_sim_s, 1.0 / pts[i].cost_per_sim_s);
            rb_data_free(d);
            rb_model_free(m);
        }
        char key[64], label[64];
        snprintf(key, sizeof key, "cars_%s", var);
        snprintf(label, sizeof label, "cars, %s", var);
        report_series(J, key, label, pts, 4);
        rb_run_close(&r);
    }
    set(g_json, "scaling", J);
}

/* ---- systems: the powertrain's cost per tick ---- */
static void ticks_of(rb_run *r, int n, double *ts)
{
    double dt = r->m->integ.dt;
    for (int k = 0; k < n; k++) {
        double t0 = rb_cli_now();
        const double v[4] = {0, 1.0, 0, 0}, rate[4] = {0, 0, 0, 0};
        r->d->t = (double)llround(r->d->t / dt) * dt;
        rb_run_set_inputs(r, v, rate);
        if (rb_step(r->m, r->d, dt, 0)) break;
        ts[k] = rb_cli_now() - t0;
    }
}

static void bench_systems(void)
{
    json_t *J = json_object();
    char path[1024];
    snprintf(path, sizeof path, "%s/config/scenarios/acceleration_full_throttle.yaml", g_root);
    rb_scenario sc;
    rb_error err;
    if (rb_scenario_load(path, &sc, &err)) die_err("systems", &err);
    /* the brake system of the braking scenario, added to this one for the tick with systems */
    snprintf(path, sizeof path, "%s/config/scenarios/braking_100_abs.yaml", g_root);
    rb_scenario sb_;
    if (rb_scenario_load(path, &sb_, &err)) die_err("systems", &err);
    snprintf(sc.brakes, sizeof sc.brakes, "%s", sb_.brakes);
    /* the ECU alone, wheels at a 2nd-gear speed, full throttle */
    rb_pt_params p;
    if (rb_powertrain_load(sc.powertrain, &p, &err)) die_err("systems", &err);
    rb_pt_state st;
    rb_pt_reset(&p, &st);
    st.gear = 2, st.locked = 1;
    int nb = g_quick ? 200 : 1000, per = 1000;
    double *tb = alloc_d((size_t)nb);
    for (int b = 0; b < nb; b++) {
        double t0 = rb_cli_now();
        for (int k = 0; k < per; k++) {
            double ww = 40.0 + 1e-3 * k;
            rb_pt_input in = {1.0, 0.0, RB_PT_GEAR_AUTO, {ww, ww * 1.01}, ww * 0.29};
            rb_pt_step(&p, &st, &in, 1e-3);
        }
        tb[b] = (rb_cli_now() - t0) / per;
    }
    stats se = stats_of(tb, nb);
    printf("\n== systems ==\npowertrain ECU step (rb_pt_step): p50 %.1f ns, p99 %.1f ns\n",
           se.p50 * 1e9, se.p99 * 1e9);
    set_stats(J, "powertrain_ecu_step", se);
    /* the brake system's ECU alone: ABS modulating one wheel, ESC braking */
    if (sc.brakes[0]) {
        rb_brake_params bp;
        if (rb_brakes_load(sc.brakes, &bp, &err)) die_err("systems", &err);
        rb_brake_state bs;
        rb_brake_reset(&bp, &bs);
        for (int b = 0; b < nb; b++) {
            double t0 = rb_cli_now();
            for (int k = 0; k < per; k++) {
                double w = 80.0 - 1e-3 * k;
                rb_brake_input in = {0.8,  {w, w * 0.7, w, w},    80 * 0.29, 0.3, 1.0, 0.29,
                                     -8.0, {0.7, -0.7, 0.7, -0.7}};
                rb_brake_step(&bp, &bs, &in, 1e-3);
            }
            tb[b] = (rb_cli_now() - t0) / per;
        }
        stats sb = stats_of(tb, nb);
        printf("brake ECU step (rb_brake_step, ABS and ESC active): p50 %.1f ns, p99 %.1f ns\n",
               sb.p50 * 1e9, sb.p99 * 1e9);
        set_stats(J, "brake_ecu_step", sb);
    }
    /* the tick with both systems, none, the powertrain alone and the brakes alone, interleaved
     * in blocks of 100 ticks */
    int n = g_quick ? 1000 : 5000;
    enum { NRUN = 4 };
    static const char *const rname[NRUN] = {"tick_systems", "tick_no_systems", "tick_powertrain",
                                            "tick_brakes"};
    rb_run r[NRUN];
    double *tq[NRUN];
    for (int q = 0; q < NRUN; q++) {
        rb_scenario s2 = sc;
        if (q == 1 || q == 3) s2.powertrain[0] = 0;
        if (q == 1 || q == 2) s2.brakes[0] = 0;
        rb_run_opts o = rb_run_opts_default();
        o.speed = 60 / 3.6;
        if (rb_run_open_scenario(&r[q], &s2, &o, &err)) die_err("systems", &err);
        tq[q] = alloc_d((size_t)n);
    }
    for (int b = 0; b < n; b += 100)
        for (int q = 0; q < NRUN; q++)
            ticks_of(&r[q], 100, tq[q] + b);
    stats sq[NRUN];
    for (int q = 0; q < NRUN; q++)
        sq[q] = stats_of(tq[q], n), set_stats(J, rname[q], sq[q]);
    const double base = sq[1].p50;
    printf("1 kHz tick, acceleration_full_throttle from 60 km/h, p50 (p99) us: none %.2f (%.2f); "
           "powertrain %.2f (%.2f), +%.2f us (%.1f %%); brakes %.2f (%.2f), +%.2f us (%.1f %%); "
           "both %.2f (%.2f), +%.2f us (%.1f %%)\n",
           1e6 * base, 1e6 * sq[1].p99, 1e6 * sq[2].p50, 1e6 * sq[2].p99, 1e6 * (sq[2].p50 - base),
           100 * (sq[2].p50 - base) / base, 1e6 * sq[3].p50, 1e6 * sq[3].p99,
           1e6 * (sq[3].p50 - base), 100 * (sq[3].p50 - base) / base, 1e6 * sq[0].p50,
           1e6 * sq[0].p99, 1e6 * (sq[0].p50 - base), 100 * (sq[0].p50 - base) / base);
    /* the engine's rotor on the front spins (rb_spin_coupling): one right-hand side of the
     * powertrain run with its inertia on and off, interleaved */
    {
        rb_run *R = &r[2];
        int ch = R->m->spin.input, nr = g_quick ? 2000 : 10000;
        double *ya = alloc_d((size_t)R->m->ny), *yd = alloc_d((size_t)R->m->ny);
        double *ton = alloc_d((size_t)nr), *toff = alloc_d((size_t)nr);
        memcpy(ya, R->d->y, sizeof(double) * (size_t)R->m->ny);
        for (int k = 0; k < nr; k++) {
            for (int q = 0; q < 2; q++) {
                R->d->input[ch] = q ? 0.0 : 8.4; /* first gear's I_e (i_g i_f)^2 / 4 */
                double a = rb_cli_now();
                rb_rhs(R->m, R->d, R->d->t, ya, yd);
                (q ? toff : ton)[k] = rb_cli_now() - a;
            }
        }
        stats son = stats_of(ton, nr), soff = stats_of(toff, nr);
        printf("right-hand side of the powertrain run, the engine's rotor on / off: p50 %.2f / "
               "%.2f us (+%.2f us, %.1f %%)\n",
               1e6 * son.p50, 1e6 * soff.p50, 1e6 * (son.p50 - soff.p50),
               100 * (son.p50 - soff.p50) / soff.p50);
        set_stats(J, "rhs_rotor_on", son);
        set_stats(J, "rhs_rotor_off", soff);
        free(ya), free(yd), free(ton), free(toff);
    }
    for (int q = 0; q < NRUN; q++)
        rb_run_close(&r[q]), free(tq[q]);
    free(tb);
    set(g_json, "systems", J);
}

/* ---- 5. the steering system (issue 15): the bushing car with and without it ---------------- */
/* The paper's bushing car (lane_change_90) against config/vehicles/eps_car.yaml (eps_weave_100:
 * rack body, translational joint, torsion bar and rack TSDAs, the driver's side per tick): the
 * start-up stable step and stages, the rhs stages, the 1 kHz tick and the steering tick itself
 * (rb_run_set_inputs, which runs the hand wheel and the assist). */
static void bench_steering(void)
{
    int n = g_quick ? 2000 : 8000, nr = g_quick ? 3000 : 20000;
    static const char *const scen[2] = {"lane_change_90", "eps_weave_100"};
    static const char *const label[2] = {"paper bushing", "eps_car bushing"};
    printf("\n== steering system: the bushing car without (paper_car) and with it (eps_car), "
           "%d ticks of 1 ms from the settled start, %d rhs samples (us)\n",
           n, nr);
    printf("%-16s %6s %6s %10s %9s %8s %8s %8s %8s %8s %9s\n", "car", "bodies", "rows", "rho 1/s",
           "h_stab ms", "stages", "rhs p50", "rhs/tick", "tick p50", "tick p99", "inputs p50");
    json_t *J = json_object();
    for (int v = 0; v < 2; v++) {
        char path[1200];
        snprintf(path, sizeof path, "%s/config/scenarios/%s.yaml", g_root, scen[v]);
        rb_run_opts o = rb_run_opts_default();
        o.variant = "bushing";
        o.substeps = 0;
        rb_run r;
        rb_error e;
        if (rb_run_open(&r, path, &o, &e)) die_err(scen[v], &e);
        const rb_model *m = r.m;
        rb_data *d = r.d;
        rb_stability st;
        rb_integrator_chosen(d, &st);
        double *ydot = alloc_d((size_t)m->ny), *y = alloc_d((size_t)m->ny);
        memcpy(y, d->y, sizeof(double) * (size_t)m->ny);
        double *tr = alloc_d((size_t)nr), *tt = alloc_d((size_t)n), *ti = alloc_d((size_t)n);
        for (int k = 0; k < 200; k++)
            rb_rhs(m, d, d->t, y, ydot);
        for (int k = 0; k < nr; k++) {
            double a = rb_cli_now();
            rb_rhs(m, d, d->t, y, ydot);
            tr[k] = rb_cli_now() - a;
        }
        long r0 = d->nrhs;
        for (int k = -50; k < n; k++) {
            double a = rb_cli_now();
            rb_run_apply_inputs(&r);
            double b = rb_cli_now();
            if (rb_step(m, d, m->integ.dt, 0))
                fprintf(stderr, "bench_suite: %s: rb_step failed at t = %g\n", scen[v], d->t);
            double c = rb_cli_now();
            if (k == -1) r0 = d->nrhs;
            if (k >= 0) tt[k] = c - a, ti[k] = b - a;
        }
        stats R = stats_of(tr, nr), T = stats_of(tt, n), I = stats_of(ti, n);
        double rpt = (double)(d->nrhs - r0) / n;
        rb_integ_status is;
        rb_integrator_status(d, &is);
        printf("%-16s %6d %6d %10.4g %9.3f %4d/%-3d %8.2f %8.2f %8.1f %8.1f %9.3f\n", label[v],
               m->nbody, m->nconstr, st.rho, 1e3 * st.h_stable, st.stages, is.peak_stages,
               1e6 * R.p50, rpt, 1e6 * T.p50, 1e6 * T.p99, 1e6 * I.p50);
        json_t *V =
            json_pack("{ss si si si so so si si so}", "scenario", scen[v], "bodies", m->nbody,
                      "constraint_rows", m->nconstr, "ny", m->ny, "spectral_radius",
                      num(st.rho, "%.4e"), "h_stable_s", num(st.h_stable, "%.4e"), "stages",
                      st.stages, "peak_stages", is.peak_stages, "rhs_per_tick", num(rpt, "%.3f"));
        set_stats(V, "rhs", R);
        set_stats(V, "tick", T);
        set_stats(V, "inputs", I);
        set(J, v ? "eps_car_bushing" : "paper_bushing", V);
        free(ydot), free(y), free(tr), free(tt), free(ti);
        rb_run_close(&r);
    }
    printf("(stages: start/peak; inputs: rb_run_apply_inputs, with the steering system's tick on "
           "eps_car)\n");
    set(g_json, "steering", J);
}

/* --only: every listed part must be one of rhs, tick, rate, scaling, systems, steering */
static int opt_only(const char *v, void *dest, char *err, size_t n)
{
    static const char *const parts[] = {"rhs", "tick", "rate", "scaling", "systems", "steering"};
    for (const char *p = v; *p;) {
        size_t l = strcspn(p, ",");
        int ok = 0;
        for (int i = 0; i < 6; i++)
            ok |= l == strlen(parts[i]) && !strncmp(p, parts[i], l);
        if (!ok)
            return snprintf(err, n,
                            "'%.*s' is not one of rhs, tick, rate, scaling, systems, steering",
                            (int)l, p),
                   -1;
        p += l;
        if (*p) p++;
    }
    *(const char **)dest = v;
    return 0;
}

static void loadavg(double la[3])
{
    la[0] = la[1] = la[2] = -1;
    FILE *f = fopen("/proc/loadavg", "r");
    if (f) {
        if (fscanf(f, "%lf %lf %lf", &la[0], &la[1], &la[2]) != 3) la[0] = la[1] = la[2] = -1;
        fclose(f);
    }
}

int main(int argc, char **argv)
{
    const char *json = NULL, *only = "rhs,tick,rate,scaling,systems,steering";
    const rb_opt opts[] = {
        RB_FLAG("quick", 0, &g_quick,
                "fewer samples: the suite in about a minute (also "
                "BENCH_QUICK=1)"),
        RB_STR("json", 0, &json, "FILE", "write the figures as one JSON object"),
        RB_CALL("only", 0, &only, "LIST",
                "comma-separated parts: rhs, tick, rate, scaling, systems, steering (default "
                "all)",
                opt_only),
        RB_OPT_END};
    const rb_opt_prog prog = {
        .name = "bench_suite",
        .usage = "[options] [ROOT]",
        .about = "The engine's and the car's figures of make bench: right-hand side by stage, 1 "
                 "kHz tick,\nhighest sustainable rate, scaling. ROOT: the source tree (default .).",
        .footer = "Exit status: 0 done, 1 a run or the JSON failed, 2 bad options.",
        .min_pos = 0,
        .max_pos = 1};
    int k = rb_opt_parse(&prog, opts, argc, argv);
    if (k < 0) return RB_OPT_EXIT(k);
    if (k < argc) g_root = argv[k];
    const char *q = getenv("BENCH_QUICK");
    if (q && *q && strcmp(q, "0")) g_quick = 1;
    FILE *out = NULL;
    if (json && !(out = rb_file_open_write("bench_suite", json))) return 1;
    g_json = json_object();
    double la0[3], la1[3];
    loadavg(la0);
    double w0 = rb_cli_now();
    double tclock = clock_cost();
    printf("bench_suite (%s mode); load average %.2f %.2f %.2f\n", g_quick ? "quick" : "full",
           la0[0], la0[1], la0[2]);
    set(g_json, "mode", json_string(g_quick ? "quick" : "full"));
    if (strstr(only, "rhs")) bench_rhs(tclock);
    if (strstr(only, "tick")) bench_tick();
    if (strstr(only, "rate")) bench_rate();
    if (strstr(only, "scaling")) bench_scaling();
    if (strstr(only, "systems")) bench_systems();
    if (strstr(only, "steering")) bench_steering();
    loadavg(la1);
    set(g_json, "loadavg_start",
        json_pack("[ooo]", num(la0[0], "%.2f"), num(la0[1], "%.2f"), num(la0[2], "%.2f")));
    set(g_json, "loadavg_end",
        json_pack("[ooo]", num(la1[0], "%.2f"), num(la1[1], "%.2f"), num(la1[2], "%.2f")));
    set(g_json, "wall_s", num(rb_cli_now() - w0, "%.1f"));
    if (out && rb_json_write_file(out, g_json, "bench_suite", json)) {
        json_decref(g_json);
        return 1;
    }
    json_decref(g_json);
    printf("\nbench_suite: %.1f s wall; load average %.2f %.2f %.2f at end\n", rb_cli_now() - w0,
           la1[0], la1[1], la1[2]);
    return 0;
}
