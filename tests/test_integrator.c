/* test_integrator.c: integrator.c.
 *
 * Generic part (any right-hand side, real ERKStep fixed steps): the order of every accepted
 * Butcher table on problems with exact solutions, with and without a postprocess-step function;
 * the SUNDIALS 6.4.1 first-same-as-last defect (issue 311) as a negative control, and its
 * repair; real stability intervals against known values; the RKC stage choice on a stiff decay;
 * restarts, failures, and no allocation after the first step.
 *
 * Engine part (rb_rhs): the stable-step estimate against the eigenvalues of a spring-mass-damper,
 * the substeps and stages chosen from it, refusal of an unstable configured step, the order of
 * the engine path, the reference integrators against exact solutions, and no allocation over
 * 100 ticks after a warm-up tick.
 *
 * Allocation counting (rb_alloc_count.h): malloc, calloc, realloc, free (and the aligned variants)
 * are replaced in this executable and forward to glibc's __libc_* entry points; the shared SUNDIALS
 * libraries bind to them too. A positive control (the first ERKStep step allocates its stage
 * vectors) shows the counter sees SUNDIALS' allocations.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sundials/sundials_config.h>

#include "rb.h"
#include "rb_integrator.h"
#include "rb_alloc_count.h"
#include "rb_test_util.h"

#define PI 3.14159265358979323846

/* ---- helpers --------------------------------------------------------------------------------- */

/* SUNDIALS before 6.7.0 has the issue-311 defect (fixed by sundials PR 324). */
#define DEFECT_311                                                                                 \
    (SUNDIALS_VERSION_MAJOR < 6 || (SUNDIALS_VERSION_MAJOR == 6 && SUNDIALS_VERSION_MINOR < 7))

static ARKodeButcherTable table(const char *name, int stages, int repaired)
{
    ARKodeButcherTable B = NULL;
    rb_error err;
    int r = repaired ? rb_table_create(name, stages, &B, &err)
                     : rb_table_create_unrepaired(name, stages, &B, &err);
    if (r) print_error("%s\n", err.msg);
    assert_int_equal(r, 0);
    return B;
}

/* ---- the test problem ------------------------------------------------------------------------ */
/* Nonlinear, with a non-autonomous part.
 * y0..y3: Kepler two-body problem, eccentricity 0.5, from the pericentre (GM = a = 1): exact from
 *         Kepler's equation E - e sin E = t. Nonlinear and vector-valued: it exercises all the
 *         order conditions (elementary differentials), not only the stability polynomial.
 * y4:     u' = u^2 cos t, u(0) = 0.5: u = 1 / (2 - sin t) (nonlinear, non-autonomous).
 * y5:     w' = -w + sin t, w(0) = 1: w = (sin t - cos t) / 2 + 1.5 e^-t.
 * The non-autonomous parts test the nodes c (stage times), where the defect also shows. */
#define ECC 0.5
#define NY  6

static int kepler_rhs(double t, const double *y, double *yd, void *user)
{
    (void)user;
    double r2 = y[0] * y[0] + y[1] * y[1], r3 = r2 * sqrt(r2);
    yd[0] = y[2], yd[1] = y[3];
    yd[2] = -y[0] / r3, yd[3] = -y[1] / r3;
    yd[4] = y[4] * y[4] * cos(t);
    yd[5] = -y[5] + sin(t);
    return 0;
}

static void kepler_exact(double t, double *y)
{
    double E = t;
    for (int i = 0; i < 50; i++)
        E -= (E - ECC * sin(E) - t) / (1 - ECC * cos(E));
    double b = sqrt(1 - ECC * ECC), Ed = 1 / (1 - ECC * cos(E));
    y[0] = cos(E) - ECC, y[1] = b * sin(E);
    y[2] = -sin(E) * Ed, y[3] = b * cos(E) * Ed;
    y[4] = 1 / (2 - sin(t));
    y[5] = (sin(t) - cos(t)) / 2 + 1.5 * exp(-t);
}

static void count_post(double t, double *y, void *user)
{
    (void)t, (void)y;
    long *calls = user;
    (*calls)++;
}

/* Errors at T = pi with h_k = pi / (4 2^k), k = 0..NH-1: Kepler part (eK) and scalar part (eF). */
#define NH 9
typedef struct grid {
    double eK[NH], eF[NH];
    int ok;
} grid;

static grid run_grid(ARKodeButcherTable B, int post)
{
    grid g;
    g.ok = 1;
    for (int k = 0; k < NH; k++) {
        int n = 4 << k;
        double h = PI / n, y[NY], x[NY], t = 0;
        long calls = 0;
        kepler_exact(0, y);
        rb_error err;
        rb_erk *e = rb_erk_create_table(NY, y, 0.0, B, h, kepler_rhs, post ? count_post : NULL,
                                        &calls, &err);
        assert_non_null(e);
        for (int i = 0; i < n; i++)
            assert_int_equal(rb_erk_step(e, h, &t), 0);
        /* right-hand sides: n steps at the cost claimed, plus one (the first step's f(y0), or
         * the evaluation at the end of the last step) */
        long rhs = rb_erk_nrhs(e), expect = (long)n * rb_table_rhs_per_step(B, post) + 1;
        if (rhs != expect) {
            print_error("h = pi/%d: %ld right-hand sides, expected %ld\n", n, rhs, expect);
            g.ok = 0;
        }
        if (post && calls != n) g.ok = 0; /* the postprocess hook ran once per step */
        rb_erk_free(e);
        assert_near(t, PI, 1e-12);
        kepler_exact(t, x);
        g.eK[k] = g.eF[k] = 0;
        for (int i = 0; i < 4; i++)
            g.eK[k] = fmax(g.eK[k], fabs(y[i] - x[i]));
        for (int i = 4; i < NY; i++)
            g.eF[k] = fmax(g.eF[k], fabs(y[i] - x[i]));
    }
    return g;
}

/* Observed orders on the finest triple h, h/2, h/4 whose smallest error is >= 2e-13: twenty
 * times the round-off floor (~1e-14 here at 1000 steps), so round-off moves an observed order
 * by < 0.1. Returns the first index, -1 if none. */
static int orders(const double *e, double *p1, double *p2)
{
    *p1 = *p2 = NAN;
    for (int k = NH - 3; k >= 0; k--)
        if (e[k + 2] >= 2e-13) {
            *p1 = log2(e[k] / e[k + 1]);
            *p2 = log2(e[k + 1] / e[k + 2]);
            return k;
        }
    return -1;
}

/* ---- registry -------------------------------------------------------------------------------- */
static void test_table_registry(void **state)
{
    (void)state;
    const char *wanted[] = {
        "euler",        "heun_euler",      "ralston",         "midpoint",       "bogacki_shampine",
        "rk4",          "zonneveld_5_3_4", "ark324",          "ark436",         "ark437",
        "sayfy_aburub", "cash_karp",       "fehlberg",        "dormand_prince", "ark548",
        "ark548b",      "verner",          "fehlberg_13_7_8", "knoth_wolke",    "rkc1",
        "rkc2"};
    int nw = (int)(sizeof wanted / sizeof wanted[0]);
    assert_int_equal(rb_table_count(), nw);
    for (int i = 0; i < nw; i++)
        assert_non_null(rb_table_find(wanted[i]));
    for (int i = 0; i < rb_table_count(); i++) {
        const rb_table_info *in = rb_table_get(i);
        int s = in->stabilized ? 5 : 0;
        ARKodeButcherTable B = table(in->name, s, 1), U = table(in->name, s, 0);
        assert_int_equal(B->q, in->order);
        /* after the repair no table is "last node 1 but not FSAL" */
        assert_true(!rb_table_last_node_one(B) || rb_table_is_fsal(B));
        /* the repair adds exactly one stage, and only where needed */
        int needs = rb_table_last_node_one(U) && !rb_table_is_fsal(U);
        assert_int_equal(B->stages, U->stages + needs);
        ARKodeButcherTable_Free(B);
        ARKodeButcherTable_Free(U);
    }
    ARKodeButcherTable B;
    rb_error err;
    assert_int_equal(rb_table_create("rk5", 0, &B, &err), -1);
    assert_non_null(strstr(err.msg, "unknown integrator table 'rk5'"));
    assert_non_null(strstr(err.msg, "zonneveld_5_3_4"));
    assert_int_equal(rb_table_create("rkc2", 1, &B, &err), -1); /* RKC2 needs s >= 2 */
    assert_int_equal(rb_table_create("rkc1", RB_RKC_MAX_STAGES + 1, &B, &err), -1);
}

/* ---- convergence order of every accepted table ----------------------------------------------- */
static void check_table_order(const char *name, int stages, int q, int post)
{
    ARKodeButcherTable B = table(name, stages, 1);
    grid g = run_grid(B, post);
    double pk1, pk2, pf1, pf2;
    int kk = orders(g.eK, &pk1, &pk2), kf = orders(g.eF, &pf1, &pf2);
    print_message("  %-16s s=%-2d %s  stages %2d  rhs/step %2d  order Kepler %.2f %.2f (h=pi/%d) "
                  "scalar %.2f %.2f\n",
                  name, stages, post ? "hook" : "    ", B->stages, rb_table_rhs_per_step(B, post),
                  pk1, pk2, 4 << kk, pf1, pf2);
    assert_true(g.ok);
    assert_true(kk >= 0 && kf >= 0);
    /* Kepler: the table's order within +-0.3 on both halvings */
    assert_near(pk1, q, 0.3);
    assert_near(pk2, q, 0.3);
    /* Scalar part: at least q - 0.3. verner and fehlberg_13_7_8 show q + 1 there: the leading
     * error term vanishes on this scalar problem (superconvergence), which is no defect. */
    assert_true(pf1 >= q - 0.3 && pf2 >= q - 0.3);
    ARKodeButcherTable_Free(B);
}

static void test_convergence_order_all_tables(void **state)
{
    (void)state;
    for (int post = 0; post <= 1; post++)
        for (int i = 0; i < rb_table_count(); i++) {
            const rb_table_info *in = rb_table_get(i);
            if (!in->stabilized) {
                check_table_order(in->name, 0, in->order, post);
                continue;
            }
            int ss[] = {in->min_stages, 3, 7, 20};
            for (int k = 0; k < 4; k++)
                check_table_order(in->name, ss[k], in->order, post);
        }
}

/* Negative control: the unrepaired tables whose last node is 1 without being FSAL, stepped by
 * 6.4.1 with the last stage reused. Classical RK4 drops to order 3. */
static void test_fsal_defect_negative_control(void **state)
{
    (void)state;
    const char *loses[] = {"ark324", "rk4",    "ark436",         "sayfy_aburub",
                           "ark548", "verner", "fehlberg_13_7_8"};
    for (int i = 0; i < rb_table_count(); i++) {
        const rb_table_info *in = rb_table_get(i);
        ARKodeButcherTable U = table(in->name, in->stabilized ? 5 : 0, 0);
        if (!rb_table_last_node_one(U) || rb_table_is_fsal(U)) {
            ARKodeButcherTable_Free(U);
            continue;
        }
        grid g = run_grid(U, 0);
        double pk1, pk2, pf1, pf2;
        orders(g.eK, &pk1, &pk2);
        orders(g.eF, &pf1, &pf2);
        double worst = fmin(fmin(pk1, pk2), fmin(pf1, pf2));
        print_message("  unrepaired %-16s order %d: observed Kepler %.2f %.2f scalar %.2f %.2f, "
                      "%d rhs/step for %d stages\n",
                      in->name, in->order, pk1, pk2, pf1, pf2, rb_table_rhs_per_step(U, 0),
                      U->stages);
        /* the cost claimed (stages - 1: the last stage is reused) is what ERKStep spent */
        assert_true(g.ok);
        int listed = 0;
        for (size_t k = 0; k < sizeof loses / sizeof loses[0]; k++)
            listed |= !strcmp(loses[k], in->name);
        if (DEFECT_311 && listed)
            assert_true(worst <= in->order - 0.7); /* a lost order, far outside +-0.3 */
        if (DEFECT_311 && !strcmp(in->name, "rk4")) {
            assert_near(pk2, 3.0, 0.3);
            assert_near(pf2, 3.0, 0.3);
        }
        if (!DEFECT_311) assert_true(worst >= in->order - 0.3); /* fixed in SUNDIALS >= 6.7 */
        ARKodeButcherTable_Free(U);
    }
}

/* With a postprocess-step function 6.4.1 evaluates f at the processed y(n+1) instead of reusing
 * the last stage: the unrepaired RK4 is then correct, at 4 right-hand sides per step, and the
 * repaired one costs 5. This is why the engine (which renormalises in that hook) pays one
 * right-hand side per step for the repair on the tables it touches. */
static void test_postprocess_disables_reuse(void **state)
{
    (void)state;
    ARKodeButcherTable U = table("rk4", 0, 0), B = table("rk4", 0, 1);
    grid g = run_grid(U, 1);
    double p1, p2;
    orders(g.eK, &p1, &p2);
    assert_true(g.ok);
    assert_near(p2, 4.0, 0.3);
    assert_int_equal(rb_table_rhs_per_step(U, 1), 4);
    assert_int_equal(rb_table_rhs_per_step(B, 1), 5);
    assert_int_equal(rb_table_rhs_per_step(B, 0), 4);
    ARKodeButcherTable_Free(U);
    ARKodeButcherTable_Free(B);
}

/* ---- stability ------------------------------------------------------------------------------- */
static double cheb(int s, double w)
{
    double t0 = 1, t1 = w;
    if (s == 0) return 1;
    for (int j = 2; j <= s; j++) {
        double t2 = 2 * w * t1 - t0;
        t0 = t1, t1 = t2;
    }
    return t1;
}

static void test_real_stability_intervals(void **state)
{
    (void)state;
    ARKodeButcherTable B = table("euler", 0, 1);
    assert_near(rb_table_real_stability(B), 2.0, 1e-9); /* R = 1 + z */
    ARKodeButcherTable_Free(B);
    /* RK4: R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24; R(-2.78529356) = 1 (Hairer & Wanner IV.2) */
    B = table("rk4", 0, 1);
    for (double z = -3; z <= 0; z += 0.25)
        assert_near(rb_table_stability_function(B, z),
                    1 + z + z * z / 2 + z * z * z / 6 + z * z * z * z / 24, 1e-14);
    assert_near(rb_table_real_stability(B), 2.785293563, 1e-3);
    ARKodeButcherTable_Free(B);
    for (int i = 0; i < rb_table_count(); i++) {
        const rb_table_info *in = rb_table_get(i);
        if (in->stabilized) continue;
        B = table(in->name, 0, 1);
        print_message("  %-16s beta = %.4f\n", in->name, rb_table_real_stability(B));
        ARKodeButcherTable_Free(B);
    }
    int ss[] = {2, 3, 5, 7, 10, 20, 50, 100};
    for (int k = 0; k < 8; k++) {
        int s = ss[k];
        /* RKC1: R(z) = T_s(w0 + w1 z) / T_s(w0) exactly (Verwer et al. 1990) */
        double eps = 0.05, w0 = 1 + eps / (s * s);
        double t0 = 1, t1 = w0, d0 = 0, d1 = 1;
        for (int j = 2; j <= s; j++) {
            double t2 = 2 * w0 * t1 - t0, d2 = 2 * t1 + 2 * w0 * d1 - d0;
            t0 = t1, t1 = t2, d0 = d1, d1 = d2;
        }
        double w1 = t1 / d1;
        B = table("rkc1", s, 1);
        for (double z = -2.0 * s * s; z <= 0; z += 0.37 * s * s) {
            double R = cheb(s, w0 + w1 * z) / cheb(s, w0);
            /* round-off relative to max(1, |R|) grows like s^3 eps (T_s is ill-conditioned
             * near w0 = 1 + eps/s^2, dT_s/dw ~ s^2): measured against long double, 8e-13 at
             * s = 10 and 3e-10 at s = 100; allowed 4e-15 s^3 */
            assert_near(rb_table_stability_function(B, z), R,
                        4e-15 * s * s * s * fmax(1.0, fabs(R)));
        }
        double b1 = rb_table_real_stability(B), p1 = (2 - 4 * eps / 3) * s * s;
        ARKodeButcherTable_Free(B);
        B = table("rkc2", s, 1);
        double b2 = rb_table_real_stability(B);
        ARKodeButcherTable_Free(B);
        print_message("  s = %3d  rkc1 beta %10.3f = %.4f (2 - 4eps/3) s^2   rkc2 beta %9.3f = "
                      "%.4f x 0.65 s^2\n",
                      s, b1, b1 / p1, b2, b2 / (0.65 * s * s));
        /* (2 - 4eps/3) s^2 is asymptotic: measured within 1% from s = 2, 0.3% from s = 7 (the
         * ratio tends to 1.0013) */
        assert_near(b1 / p1, 1.0, s >= 7 ? 0.003 : 0.01);
        /* ~0.65 s^2 (Sommeijer et al. 1998): 2/3 (s^2 - 1) (1 + eps / ...); s = 2 is the exact
         * interval 2 of a 2-stage order-2 method; from s = 3 within 6%, from s = 7 within 1.5% */
        if (s == 2)
            assert_near(b2, 2.0, 1e-6);
        else
            assert_near(b2 / (0.65 * s * s), 1.0, s >= 7 ? 0.015 : 0.06);
    }
}

static int decay_rhs(double t, const double *y, double *yd, void *user)
{
    (void)t;
    yd[0] = *(const double *)user * y[0];
    return 0;
}

/* |y| after 100 steps of y' = lambda y from y = 1 with s stages. */
static double decay(const char *name, int s, double lambda, double h)
{
    double y = 1, t;
    rb_error err;
    rb_erk *e = rb_erk_create(1, &y, 0, name, s, h, decay_rhs, NULL, &lambda, &err);
    assert_non_null(e);
    for (int i = 0; i < 100; i++)
        assert_int_equal(rb_erk_step(e, h, &t), 0);
    rb_erk_free(e);
    return fabs(y);
}

/* The numbers of tech-reference (f): lambda = -7.7e4, h = 1 ms, h |lambda| = 77. */
static void test_rkc_stages_on_stiff_decay(void **state)
{
    (void)state;
    double lambda = -7.7e4, h = 1e-3;
    int s2 = rb_table_min_stages("rkc2", h * -lambda, 1.0);
    int s1 = rb_table_min_stages("rkc1", h * -lambda, 1.0);
    /* s >= sqrt(77 / 0.65) = 10.9 and s >= sqrt(77 / 1.933) = 6.3 */
    assert_int_equal(s2, 11);
    assert_int_equal(s1, 7);
    /* stable: |R(-77)| < 0.96 (damped Chebyshev), so 100 steps shrink |y| below 0.96^100 = 0.017 */
    double y2 = decay("rkc2", s2, lambda, h), y1 = decay("rkc1", s1, lambda, h);
    double y2m = decay("rkc2", s2 - 1, lambda, h), y1m = decay("rkc1", s1 - 1, lambda, h);
    print_message("  |y(0.1 s)|: rkc2 s=%d %.3g, s=%d %.3g; rkc1 s=%d %.3g, s=%d %.3g\n", s2, y2,
                  s2 - 1, y2m, s1, y1, s1 - 1, y1m);
    assert_true(y2 < 0.017 && y1 < 0.017);
    /* one stage fewer: -77 lies outside [-beta, 0] (beta = 64.7 and 69.8), |R| > 20: blow-up */
    assert_true(y2m > 1e100 && y1m > 1e100);
}

/* ---- the stage sums ----------------------------------------------------------------------------
 */
/* y' = A y, n = 37 (not a multiple of the fused operation's block of 8), A fixed and dense. */
enum { LC_N = 37 };
static int lin_rhs(double t, const double *y, double *yd, void *user)
{
    (void)t;
    const double *A = user;
    for (int i = 0; i < LC_N; i++) {
        double a = 0;
        for (int j = 0; j < LC_N; j++)
            a += A[LC_N * i + j] * y[j];
        yd[i] = a;
    }
    return 0;
}

/* ERKStep forms its stages with the project's fused linear combination (integrator.c). The same
 * table stepped by a plain loop, summing in ARKODE's order (h a_ij F_j over j, then + y_n), must
 * give the same numbers to the last bit: 20 steps of rkc2 with 15 stages (O(s^2) sums of up to
 * 16 vectors), of rk4, and of rkc2 with the most stages a table may have (sums of 201 vectors:
 * the fused operation once refused more than 64, failing such steps). Any slip in the blocking,
 * the remainder loop or the order of the sums shows as a difference. */
static void test_fused_stage_sums_bitwise(void **state)
{
    (void)state;
    static double A[LC_N * LC_N];
    uint64_t seed = 12345;
    for (int i = 0; i < LC_N * LC_N; i++) {
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        A[i] = ((double)(seed >> 11) / 9007199254740992.0 - 0.5) * 40.0;
    }
    for (int i = 0; i < LC_N; i++)
        A[LC_N * i + i] -= 400.0; /* decaying: rho ~ 500, h rho ~ 0.5 */
    /* and rkc2 at the largest stage count accepted: sums of up to 201 vectors */
    const char *tables[3] = {"rkc2", "rk4", "rkc2"};
    const int stages[3] = {15, 0, RB_RKC_MAX_STAGES};
    for (int tb = 0; tb < 3; tb++) {
        const double h = 1e-3;
        double y[LC_N], yr[LC_N], t;
        for (int i = 0; i < LC_N; i++)
            y[i] = yr[i] = cos(0.7 * i);
        rb_error err;
        ARKodeButcherTable B;
        assert_int_equal(rb_table_create(tables[tb], stages[tb], &B, &err), 0);
        rb_erk *e = rb_erk_create(LC_N, y, 0, tables[tb], stages[tb], h, lin_rhs, NULL, A, &err);
        assert_non_null(e);
        const int S = B->stages;
        double(*F)[LC_N] = malloc(sizeof(double) * LC_N * (size_t)S);
        double z[LC_N];
        assert_non_null(F);
        for (int step = 0; step < 20; step++) {
            assert_int_equal(rb_erk_step(e, h, &t), 0);
            lin_rhs(0, yr, F[0], A);
            for (int is = 1; is < S; is++) {
                for (int i = 0; i < LC_N; i++) {
                    double a = (h * B->A[is][0]) * F[0][i];
                    for (int js = 1; js < is; js++)
                        a = a + (h * B->A[is][js]) * F[js][i];
                    z[i] = a + 1.0 * yr[i];
                }
                lin_rhs(0, z, F[is], A);
            }
            for (int i = 0; i < LC_N; i++) {
                double a = (h * B->b[0]) * F[0][i];
                for (int js = 1; js < S; js++)
                    a = a + (h * B->b[js]) * F[js][i];
                yr[i] = a + 1.0 * yr[i];
            }
        }
        int same = 0;
        for (int i = 0; i < LC_N; i++)
            same += memcmp(&y[i], &yr[i], sizeof(double)) == 0;
        print_message(
            "  %s (%d stages): %d of %d entries bitwise equal to the plain loop, |y| %.3g\n",
            tables[tb], S, same, LC_N, fabs(y[0]) + fabs(y[LC_N - 1]));
        assert_int_equal(same, LC_N);
        free(F);
        rb_erk_free(e);
        ARKodeButcherTable_Free(B);
    }
}

/* ---- restarts, failures, allocation ---------------------------------------------------------- */
typedef struct held {
    double a, u; /* y' = -a y + u, u held between steps */
    int fail_at; /* make the call with this index fail (recoverable), -1: never */
    long calls;
} held;

static int held_rhs(double t, const double *y, double *yd, void *user)
{
    (void)t;
    held *p = user;
    if (p->calls++ == p->fail_at) return 1;
    yd[0] = -p->a * y[0] + p->u;
    yd[1] = y[0];
    return 0;
}

/* The first stage after an input change must be recomputed: with a reset the run equals a
 * fresh start from the same state; without it the reused stage is stale. */
static void test_reset_recomputes_first_stage(void **state)
{
    (void)state;
    double h = 0.01, ta = 0, tb = 0, ya[2] = {1, 0}, yb[2] = {1, 0}, yc[2];
    held pa = {3.0, 0.0, -1, 0}, pb = pa, pc = pa;
    rb_erk *a = rb_erk_create(2, ya, 0, "rk4", 0, h, held_rhs, NULL, &pa, NULL);
    rb_erk *b = rb_erk_create(2, yb, 0, "rk4", 0, h, held_rhs, NULL, &pb, NULL);
    assert_non_null(a);
    assert_non_null(b);
    for (int i = 0; i < 10; i++) {
        assert_int_equal(rb_erk_step(a, h, &ta), 0);
        assert_int_equal(rb_erk_step(b, h, &tb), 0);
    }
    /* the input changes at ta: a restarts, b does not, c starts afresh from the same state */
    pa.u = pb.u = pc.u = 1.0;
    memcpy(yc, ya, sizeof ya);
    double tc = ta;
    rb_erk *c = rb_erk_create(2, yc, tc, "rk4", 0, h, held_rhs, NULL, &pc, NULL);
    assert_non_null(c);
    long before = rb_erk_nrhs(a);
    assert_int_equal(rb_erk_reset(a, ta), 0);
    for (int i = 0; i < 10; i++) {
        assert_int_equal(rb_erk_step(a, h, &ta), 0);
        assert_int_equal(rb_erk_step(b, h, &tb), 0);
        assert_int_equal(rb_erk_step(c, h, &tc), 0);
    }
    /* restarted run == fresh run from the same state (same operations: equal to round-off) */
    assert_near(ya[0], yc[0], 1e-15);
    assert_near(ya[1], yc[1], 1e-15);
    /* without the restart the first stage of the next step still had u = 0: b_1 h u = h / 6 =
     * 1.7e-3 in that step, 1.2e-3 after decaying by e^(-0.3); the method's error is ~1e-10 */
    print_message("  stale first stage: |y - y_restarted| = %.3g\n", fabs(yb[0] - yc[0]));
    assert_true(fabs(yb[0] - yc[0]) > 1e-4);
    /* the restart costs one right-hand side: 10 steps of 4 plus f at the restart point */
    assert_int_equal(rb_erk_nrhs(a) - before, 10 * 4 + 1);
    rb_erk_free(a);
    rb_erk_free(b);
    rb_erk_free(c);
}

static void test_failure_leaves_state(void **state)
{
    (void)state;
    double h = 0.01, t = 0, y[2] = {1, 0};
    held p = {3.0, 0.0, -1, 0};
    rb_erk *e = rb_erk_create(2, y, 0, "zonneveld_5_3_4", 0, h, held_rhs, NULL, &p, NULL);
    for (int i = 0; i < 5; i++)
        assert_int_equal(rb_erk_step(e, h, &t), 0);
    double y0 = y[0], y1 = y[1], t0 = t;
    p.fail_at = p.calls + 2; /* a stage of the next step fails */
    assert_true(rb_erk_step(e, h, &t) < 0);
    assert_true(y[0] == y0 && y[1] == y1 && t == t0); /* nothing changed */
    assert_int_equal(rb_erk_reset(e, t), 0);
    assert_int_equal(rb_erk_step(e, h, &t), 0);
    assert_near(t, t0 + h, 1e-15);
    rb_erk_free(e);
}

static void post_normalise(double t, double *y, void *user)
{
    (void)t, (void)user;
    double n = hypot(y[0], y[1]);
    y[0] /= n, y[1] /= n;
}

static int rot_rhs(double t, const double *y, double *yd, void *user)
{
    (void)t, (void)user;
    yd[0] = -y[1], yd[1] = y[0];
    return 0;
}

static void test_no_allocation_after_first_step(void **state)
{
    RBT_COUNT_OR_SKIP();
    (void)state;
    const char *names[] = {"rk4", "zonneveld_5_3_4", "dormand_prince", "rkc2"};
    for (int k = 0; k < 4; k++) {
        double y[2] = {1, 0}, t = 0, h = 1e-3;
        rb_erk *e = rb_erk_create(2, y, 0, names[k], 5, h, rot_rhs, post_normalise, NULL, NULL);
        assert_non_null(e);
        rbt_count_start();
        int r = rb_erk_step(e, h, &t); /* warm-up: ERKStep allocates its stage vectors */
        long warm = rbt_count_stop();
        assert_int_equal(r, 0);
        assert_true(warm > 0); /* positive control: the counter sees SUNDIALS' allocations */
        int bad = 0;
        rbt_count_start();
        for (int i = 0; i < 1000; i++) {
            bad |= rb_erk_step(e, i % 2 ? h : h / 2, &t); /* changing the fixed step */
            if (i % 100 == 0) bad |= rb_erk_reset(e, t);  /* input changes */
        }
        long n = rbt_count_stop();
        print_message("  %-16s warm-up %ld allocations, next 1000 steps + 10 resets: %ld\n",
                      names[k], warm, n);
        assert_int_equal(bad, 0);
        assert_int_equal(n, 0);
        assert_near(hypot(y[0], y[1]), 1.0, 1e-15); /* the postprocess hook ran */
        rb_erk_free(e);
    }
}

/* ---- engine ---------------------------------------------------------------------------------- */

/* One body of mass mb on a linear spherical bushing to ground at its centre of mass, no gravity:
 * per axis mb x'' + b k x' + k x = 0, eigenvalues of mb s^2 + b k s + k = 0. */
static rb_model *spring_model_dt(double mb, double k, double b, const char *name, int stages,
                                 int substeps, double x0, double dt)
{
    rb_spec *s = rb_spec_new();
    s->gravity[2] = 0;
    rbt_body(s, "mass", mb, 0.1, 0.1, 0.1, x0, 0, 0);
    rbt_linear_law(s, "k", k, b);
    rb_joint *j = rb_spec_add_joint(s, "bush", RB_JOINT_SPHERICAL, RB_BUSHING, RB_GROUND, 0);
    j->law[RB_DIR_RADIAL] = 0;
    snprintf(s->integ.table, sizeof s->integ.table, "%s", name);
    s->integ.stages = stages;
    s->integ.substeps = substeps;
    s->integ.dt = dt;
    s->integ.safety = 0.8;
    return rbt_compile(s);
}

static rb_model *spring_model(double mb, double k, double b, const char *name, int stages,
                              int substeps, double x0)
{
    return spring_model_dt(mb, k, b, name, stages, substeps, x0, 1e-3);
}

static double fast_eigenvalue(double mb, double k, double b)
{
    double disc = b * b * k * k - 4 * mb * k;
    return disc >= 0 ? (b * k + sqrt(disc)) / (2 * mb) : sqrt(k / mb); /* |lambda| max */
}

static void test_engine_stable_step_estimate(void **state)
{
    (void)state;
    /* (k, b): the finite-length default bush, the tech-reference stiff case (5x damping), the
     * long bush; last an underdamped one (zeta 0.035): a complex pair |lambda| = sqrt(k/m),
     * where the ratios cycle and their geometric mean is used */
    double cases[][2] = {{1.5e6, 0.01}, {3.09e6, 0.05}, {3.09e6, 0.01}, {1e6, 1e-4}};
    for (int c = 0; c < 4; c++) {
        double mb = 2, k = cases[c][0], b = cases[c][1], lam = fast_eigenvalue(mb, k, b);
        rb_model *m = spring_model(mb, k, b, "zonneveld_5_3_4", 0, 0, 0.0);
        rb_data *d = rb_data_make(m);
        rb_stability st;
        assert_int_equal(rb_stable_step(m, d, &st), 0);
        print_message("  k %.3g b %.3g: rho %.5g, max|lambda| %.5g (%+.2f%%), h_stable %.3g s, "
                      "%d substeps\n",
                      k, b, st.rho, lam, 100 * (st.rho / lam - 1), st.h_stable, st.substeps);
        /* real, well separated eigenvalues (ratio > 70): power iteration converges; the
         * complex pair: ||J^k v||^(1/k) over 20 iterations; within 5% */
        assert_near(st.rho / lam, 1.0, 0.05);
        assert_near(st.h_stable, st.interval / st.rho, 1e-12 * st.h_stable);
        /* init tells the real (overdamped) cases from the complex pair */
        rb_error err;
        assert_int_equal(rb_integrator_init(m, d, &err), 0);
        assert_int_equal(((rb_integ *)d->integ)->oscillatory, c == 3);
        rb_data_free(d);
        rb_model_free(m);
    }
}

/* A bushing with a clearance starts inside its gap, where it has no stiffness: the estimate
 * must still see the contact stiffness (the laws are evaluated with the gaps closed), or the
 * stages chosen there go unstable at the first contact (found by rtbush-sweep: any clearance made
 * the car's settling fail with auto stages). The same spring with a 1 mm gap gets the gap-free
 * spectral radius and stages, and a run through the gap into contact stays bounded. */
static void test_engine_stable_step_with_clearance(void **state)
{
    (void)state;
    const double mb = 2, k = 3.09e6, b = 0.01;
    rb_model *m0 = spring_model(mb, k, b, "rkc2", 0, 1, 0.0);
    rb_data *d0 = rb_data_make(m0);
    rb_error err;
    assert_int_equal(rb_integrator_init(m0, d0, &err), 0);
    rb_stability s0, s1;
    rb_integrator_chosen(d0, &s0);
    rb_model *m1 = spring_model(mb, k, b, "rkc2", 0, 1, 0.0);
    ((rb_law *)&m1->law[0])->gap = 1e-3; /* test only: the compiled law, before any data */
    rb_data *d1 = rb_data_make(m1);
    d1->y[m1->nq] = 2.0; /* 2 m/s into the gap: contact after 0.5 ms */
    assert_int_equal(rb_integrator_init(m1, d1, &err), 0);
    rb_integrator_chosen(d1, &s1);
    print_message("  rho without gap %.5g, with a 1 mm gap (inside it) %.5g; stages %d, %d\n",
                  s0.rho, s1.rho, s0.stages, s1.stages);
    assert_near(s1.rho / s0.rho, 1.0, 0.02);
    assert_int_equal(s1.stages, s0.stages);
    double xmax = 0;
    for (int i = 0; i < 200; i++) {
        assert_int_equal(rb_step(m1, d1, 1e-3, 0), RB_STEP_OK);
        xmax = fmax(xmax, fabs(d1->y[0]));
    }
    /* energy bound: 1/2 m v^2 = 4 J = 1/2 k (x - gap)^2 -> x - gap <= 1.6 mm */
    print_message("  through the gap into contact: |x| <= %.3g mm\n", 1e3 * xmax);
    assert_true(xmax < 1e-3 + 1.7e-3 && isfinite(d1->y[0]));
    rb_data_free(d1), rb_model_free(m1), rb_data_free(d0), rb_model_free(m0);
}

/* The clearances are closed per data (rb_data.gaps_closed), not per thread: two data of the
 * spring with a 1 mm gap, both 0.5 mm into it. With gaps_closed set on one, its bushing pushes
 * back with k x (the law as if in contact: what the stable-step estimate sees), while the other,
 * evaluated in between, has no force at all; the estimate (rb_integrator_init) sets the flag and
 * leaves it down. Before issue 19's item 5 a _Thread_local flag in law.c closed the gaps of every
 * data of the thread at once. Tolerance: one linear law, k x / m computed in a few roundings. */
static void test_engine_gaps_closed_per_data(void **state)
{
    (void)state;
    const double mb = 2, k = 3.09e6, x = 0.5e-3, a = k * x / mb; /* 772.5 m/s^2 */
    rb_model *m = spring_model(mb, k, 0.01, "rkc2", 0, 1, x);
    m->law[0].gap = 1e-3; /* test only: the compiled law, before any data */
    rb_data *closed = rb_data_make(m), *open = rb_data_make(m);
    double *yc = malloc(sizeof(double) * (size_t)m->ny),
           *yo = malloc(sizeof(double) * (size_t)m->ny);
    closed->gaps_closed = 1;
    assert_int_equal(rb_rhs(m, closed, 0.0, closed->y, yc), 0);
    assert_int_equal(rb_rhs(m, open, 0.0, open->y, yo), 0);
    print_message("  0.5 mm into a 1 mm gap: xddot %.6g m/s^2 with the gaps closed, %.6g open\n",
                  yc[m->nq], yo[m->nq]);
    assert_near(yc[m->nq], -a, 1e-12 * a);
    assert_true(yo[m->nq] == 0.0);
    assert_int_equal(rb_rhs(m, closed, 0.0, closed->y, yc), 0); /* after the open one's */
    assert_near(yc[m->nq], -a, 1e-12 * a);
    closed->gaps_closed = 0;
    rb_error err;
    assert_int_equal(rb_integrator_init(m, closed, &err), 0); /* the estimate closes them */
    assert_int_equal(closed->gaps_closed, 0);
    assert_int_equal(open->gaps_closed, 0);
    assert_int_equal(rb_rhs(m, closed, 0.0, closed->y, yc), 0);
    assert_true(yc[m->nq] == 0.0);
    free(yc), free(yo);
    rb_data_free(closed), rb_data_free(open), rb_model_free(m);
}

static void test_engine_auto_substeps_and_stages(void **state)
{
    (void)state;
    double mb = 2, dt = 1e-3;
    double cases[][2] = {{1.5e6, 0.01}, {3.09e6, 0.05}};
    for (int c = 0; c < 2; c++) {
        double k = cases[c][0], b = cases[c][1], lam = fast_eigenvalue(mb, k, b);
        /* classical table, substeps auto: n = ceil(dt |lambda| / (0.8 beta)) */
        rb_model *m = spring_model(mb, k, b, "zonneveld_5_3_4", 0, 0, 0.0);
        rb_data *d = rb_data_make(m);
        rb_error err;
        assert_int_equal(rb_integrator_init(m, d, &err), 0);
        const rb_integ *in = d->integ;
        int n_exact = (int)ceil(dt * lam / (0.8 * 2.785293563));
        /* 3.32 and 16.4 with the exact lambda: a 5% error in rho cannot change the ceiling */
        assert_int_equal(in->substeps, n_exact);
        assert_int_equal(rb_step(m, d, dt, 0), RB_STEP_OK);
        assert_int_equal(d->nstep, n_exact);
        rb_data_free(d);
        rb_model_free(m);
        /* RKC2, stages auto, one step per tick */
        m = spring_model(mb, k, b, "rkc2", 0, 1, 0.0);
        d = rb_data_make(m);
        assert_int_equal(rb_integrator_init(m, d, &err), 0);
        in = d->integ;
        int s_exact = rb_table_min_stages("rkc2", dt * lam, 0.8);
        rb_stability ch;
        assert_int_equal(rb_integrator_chosen(d, &ch), 0);
        assert_int_equal(ch.stages, in->stages);
        assert_int_equal(ch.substeps, 1);
        print_message("  k %.3g b %.3g: zonneveld %d substeps, rkc2 %d stages (exact lambda: "
                      "%d, %d)\n",
                      k, b, n_exact, in->stages, n_exact, s_exact);
        /* 4 and 9: beta(s) * 0.8 brackets dt |lambda| with > 5% margin on both sides */
        assert_int_equal(in->stages, s_exact);
        assert_int_equal(in->substeps, 1);
        rb_data_free(d);
        rb_model_free(m);
    }
}

static void test_engine_refuses_unstable_step(void **state)
{
    (void)state;
    double mb = 2, k = 1.5e6, b = 0.01; /* |lambda| = 7399: h |lambda| = 7.4 at 1 ms */
    rb_model *m = spring_model(mb, k, b, "zonneveld_5_3_4", 0, 1, 0.0);
    rb_data *d = rb_data_make(m);
    rb_error err;
    assert_int_equal(rb_integrator_init(m, d, &err), -1);
    print_message("  %s\n", err.msg);
    assert_non_null(strstr(err.msg, "zonneveld_5_3_4"));
    assert_non_null(strstr(err.msg, "exceeds the stable step"));
    assert_null(d->integ);
    assert_int_equal(rb_step(m, d, 1e-3, 0), RB_STEP_NOT_READY);
    rb_data_free(d);
    rb_model_free(m);
    /* 3 substeps: h |lambda| = 2.47, inside beta = 2.785 but above 0.8 beta: accepted (warned) */
    m = spring_model(mb, k, b, "zonneveld_5_3_4", 0, 3, 0.0);
    d = rb_data_make(m);
    assert_int_equal(rb_integrator_init(m, d, &err), 0);
    rb_data_free(d);
    rb_model_free(m);
    /* RKC2 with 3 configured stages: beta = 6.18 < 7.4 */
    m = spring_model(mb, k, b, "rkc2", 3, 1, 0.0);
    d = rb_data_make(m);
    assert_int_equal(rb_integrator_init(m, d, &err), -1);
    assert_non_null(strstr(err.msg, "rkc2"));
    rb_data_free(d);
    rb_model_free(m);
    /* the same with substeps auto: n = ceil(7.4 / (0.8 x 6.18)) = 2 */
    m = spring_model(mb, k, b, "rkc2", 3, 0, 0.0);
    d = rb_data_make(m);
    assert_int_equal(rb_integrator_init(m, d, &err), 0);
    assert_int_equal(((rb_integ *)d->integ)->substeps, 2);
    assert_int_equal(((rb_integ *)d->integ)->stages, 3);
    rb_data_free(d);
    rb_model_free(m);
}

/* Underdamped spring (k 1e4, b 1e-3: omega0 70.7 rad/s, zeta 0.035) from x0 = 1 cm at rest:
 * x = e^(-zeta w0 t) (x0 cos wd t + zeta w0 x0 / wd sin wd t). */
static double spring_exact(double mb, double k, double b, double x0, double t)
{
    double w0 = sqrt(k / mb), z = b * w0 / 2, wd = w0 * sqrt(1 - z * z);
    return exp(-z * w0 * t) * (x0 * cos(wd * t) + z * w0 * x0 / wd * sin(wd * t));
}

static void test_engine_order_and_reference(void **state)
{
    (void)state;
    double mb = 2, k = 1e4, b = 1e-3, x0 = 0.01, T = 0.5;
    double xe = spring_exact(mb, k, b, x0, T), err[3];
    for (int i = 0; i < 3; i++) {
        double dt = 4e-3 / (1 << i);
        rb_model *m = spring_model_dt(mb, k, b, "zonneveld_5_3_4", 0, 1, x0, dt);
        rb_data *d = rb_data_make(m);
        rb_error e;
        assert_int_equal(rb_integrator_init(m, d, &e), 0);
        int n = (int)lround(T / dt);
        for (int s = 0; s < n; s++)
            assert_int_equal(rb_step(m, d, dt, 0), RB_STEP_OK);
        assert_near(d->t, T, 1e-12);
        err[i] = fabs(d->y[0] - xe);
        assert_near(hypot(hypot(d->y[3], d->y[4]), hypot(d->y[5], d->y[6])), 1.0, 1e-15);
        rb_data_free(d);
        rb_model_free(m);
    }
    double p1 = log2(err[0] / err[1]), p2 = log2(err[1] / err[2]);
    print_message("  engine zonneveld_5_3_4: errors %.3g %.3g %.3g m, orders %.2f %.2f\n", err[0],
                  err[1], err[2], p1, p2);
    /* the engine path (rb_rhs, Euler-parameter hook) keeps order 4 */
    assert_near(p1, 4.0, 0.3);
    assert_near(p2, 4.0, 0.3);
    /* reference integrators at rtol 1e-10, atol 1e-12 */
    for (int method = RB_REF_BDF; method <= RB_REF_DORMAND_PRINCE; method++) {
        rb_model *m = spring_model(mb, k, b, "zonneveld_5_3_4", 0, 1, x0);
        rb_data *d = rb_data_make(m);
        assert_int_equal(rb_reference_integrate_method(m, d, T, 1e-10, 1e-12, method), 0);
        double e = fabs(d->y[0] - xe);
        print_message("  reference %s: error %.3g m\n", method ? "dormand_prince" : "BDF", e);
        assert_near(d->t, T, 0);
        /* 1e-10 relative per unit time over 35 radians of phase: <= 1e-9 m on 1 cm */
        assert_true(e < 1e-9);
        rb_data_free(d);
        rb_model_free(m);
    }
}

/* Torque-free symmetric body (I1 = I2 = 0.2, I3 = 0.5) under gravity: w'3 = 10 rad/s constant,
 * (w'1, w'2) = (cos W t, sin W t) with W = (I3 - I1) / I1 w'3 = 15 rad/s; the centre of mass
 * follows r0 + v0 t + g t^2 / 2. */
static void test_engine_free_body(void **state)
{
    (void)state;
    for (int ref = 0; ref <= 1; ref++) {
        rb_spec *s = rb_spec_new();
        rb_body *bd = rbt_body(s, "top", 3.0, 0.2, 0.2, 0.5, 1, 2, 3);
        bd->v0[0] = 1, bd->v0[1] = -2, bd->v0[2] = 5;
        bd->w0[0] = 1, bd->w0[2] = 10;
        strcpy(s->integ.table, "rk4");
        rb_model *m = rbt_compile(s);
        rb_data *d = rb_data_make(m);
        double T = 1.0;
        if (ref) {
            assert_int_equal(rb_reference_integrate(m, d, T, 1e-11, 1e-12), 0);
        } else {
            rb_error e;
            assert_int_equal(rb_integrator_init(m, d, &e), 0);
            for (int i = 0; i < 1000; i++)
                assert_int_equal(rb_step(m, d, 1e-3, 0), RB_STEP_OK);
        }
        const double *w = d->y + m->nq + 3, *r = d->y, *p = d->y + 3;
        double W = 15.0,
               ew = fmax(fmax(fabs(w[0] - cos(W * T)), fabs(w[1] - sin(W * T))), fabs(w[2] - 10.0));
        double er = fmax(fmax(fabs(r[0] - (1 + T)), fabs(r[1] - (2 - 2 * T))),
                         fabs(r[2] - (3 + 5 * T - 9.81 * T * T / 2)));
        print_message("  free body %s: |w' - exact| %.3g rad/s, |r - exact| %.3g m\n",
                      ref ? "reference BDF" : "rk4 1 ms", ew, er);
        /* rk4 at h W = 0.015: global error ~ (h W)^4 W T / 120 ~ 6e-9; BDF at rtol 1e-11 */
        assert_true(ew < 1e-7);
        /* gravity is a polynomial of degree 2: exact for either method up to round-off */
        assert_true(er < 1e-9);
        assert_near(sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]), 1.0, 1e-15);
        rb_data_free(d);
        rb_model_free(m);
    }
}

/* Pendulum on an ideal spherical joint (the constraint solve in the right-hand side). */
static rb_model *pendulum_model(const char *name)
{
    rb_spec *s = rb_spec_new();
    rbt_body(s, "bob", 1.0, 0.01, 0.01, 0.01, 0.5, 0, -0.8);
    rb_joint *j = rb_spec_add_joint(s, "pivot", RB_JOINT_SPHERICAL, RB_IDEAL, RB_GROUND, 0);
    j->sj[0] = -0.5, j->sj[2] = 0.8; /* the pivot at the world origin */
    strcpy(s->integ.table, name);
    s->integ.substeps = 0;
    return rbt_compile(s);
}

static void test_engine_no_allocation_over_100_ticks(void **state)
{
    RBT_COUNT_OR_SKIP();
    (void)state;
    rb_model *models[4] = {spring_model(2, 1.5e6, 0.01, "zonneveld_5_3_4", 0, 0, 1e-3),
                           spring_model(2, 3.09e6, 0.05, "rkc2", 0, 1, 1e-3),
                           spring_model(2, 1.5e6, 0.01, "rk4", 0, 0, 1e-3),
                           pendulum_model("zonneveld_5_3_4")};
    for (int k = 0; k < 4; k++) {
        rb_model *m = models[k];
        rb_data *d = rb_data_make(m);
        rb_error e;
        if (rb_integrator_init(m, d, &e)) print_error("%s\n", e.msg);
        assert_non_null(d->integ);
        rbt_count_start();
        int r = rb_step(m, d, m->integ.dt, 0); /* warm-up tick */
        long warm = rbt_count_stop();
        assert_int_equal(r, RB_STEP_OK);
        int bad = 0;
        rbt_count_start();
        for (int i = 0; i < 100; i++) {
            if (i % 10 == 0) rb_integrator_inputs_changed(m, d);
            bad |= rb_step(m, d, m->integ.dt, 0);
        }
        long n = rbt_count_stop();
        print_message("  model %d (%s, %d substeps): warm-up %ld allocations, 100 ticks %ld\n", k,
                      m->integ.table, ((rb_integ *)d->integ)->substeps, warm, n);
        assert_int_equal(bad, 0);
        assert_int_equal(n, 0);
        rb_data_free(d);
        rb_model_free(m);
    }
}

static void test_engine_restart_and_fault(void **state)
{
    (void)state;
    rb_model *m = spring_model(2, 1e4, 1e-3, "rk4", 0, 1, 0.01);
    rb_data *a = rb_data_make(m), *b = rb_data_make(m);
    rb_error e;
    assert_int_equal(rb_integrator_init(m, a, &e), 0);
    assert_int_equal(rb_integrator_init(m, b, &e), 0);
    for (int i = 0; i < 50; i++)
        assert_int_equal(rb_step(m, a, 1e-3, 0), RB_STEP_OK);
    rb_data_reset(m, a); /* changes t and y behind the integrator: rb_step must restart */
    for (int i = 0; i < 50; i++) {
        assert_int_equal(rb_step(m, a, 1e-3, 0), RB_STEP_OK);
        assert_int_equal(rb_step(m, b, 1e-3, 0), RB_STEP_OK);
    }
    /* identical histories from the same state: equal to round-off */
    assert_near(a->t, b->t, 1e-15);
    for (int i = 0; i < m->ny; i++)
        assert_near(a->y[i], b->y[i], 1e-15);
    /* a non-finite state: the step fails, is counted, and leaves t and y */
    double t0 = a->t;
    a->y[m->nq] = NAN;
    long w = a->warning[RB_WARN_INTEGRATOR];
    assert_int_equal(rb_step(m, a, 1e-3, 0), RB_STEP_FAILED);
    assert_int_equal(a->warning[RB_WARN_INTEGRATOR], w + 1);
    assert_true(a->warning[RB_WARN_NONFINITE] > 0);
    assert_true(a->t == t0);
    rb_data_free(a);
    rb_data_free(b);
    rb_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table_registry),
        cmocka_unit_test(test_convergence_order_all_tables),
        cmocka_unit_test(test_fsal_defect_negative_control),
        cmocka_unit_test(test_postprocess_disables_reuse),
        cmocka_unit_test(test_real_stability_intervals),
        cmocka_unit_test(test_rkc_stages_on_stiff_decay),
        cmocka_unit_test(test_fused_stage_sums_bitwise),
        cmocka_unit_test(test_reset_recomputes_first_stage),
        cmocka_unit_test(test_failure_leaves_state),
        cmocka_unit_test(test_no_allocation_after_first_step),
        cmocka_unit_test(test_engine_stable_step_estimate),
        cmocka_unit_test(test_engine_stable_step_with_clearance),
        cmocka_unit_test(test_engine_gaps_closed_per_data),
        cmocka_unit_test(test_engine_auto_substeps_and_stages),
        cmocka_unit_test(test_engine_refuses_unstable_step),
        cmocka_unit_test(test_engine_order_and_reference),
        cmocka_unit_test(test_engine_free_body),
        cmocka_unit_test(test_engine_no_allocation_over_100_ticks),
        cmocka_unit_test(test_engine_restart_and_fault),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
