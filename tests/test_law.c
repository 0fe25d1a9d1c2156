/* test_law.c: constitutive laws (law.c) against analytic values, finite differences, quadrature
 * and exact PCHIP reference values.
 *
 * Reference values (PCHIP_*_REF) were computed in exact rational arithmetic (python3 fractions)
 * from MATLAB pchip's own formulas, written independently of law.c: interior slopes in the
 * dmin / (w1 del_k/dmax + w2 del_k+1/dmax) form, the pchipend end formula, values from the
 * Hermite basis h00..h11 and integrals by Simpson's rule on each node interval (exact for cubics),
 * then rounded to 17 digits.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rb.h"
#include "rb_test_util.h"

#define EPS DBL_EPSILON

static double law_f(const rb_law *law, double x)
{
    double f;
    rb_law_eval(law, x, &f, NULL);
    return f;
}

static double law_df(const rb_law *law, double x)
{
    double df;
    rb_law_eval(law, x, NULL, &df);
    return df;
}

/* A prepared table law; free with rb_law_free_table. */
static rb_law table_law(const char *name, int kind, int n, const double *x, const double *y)
{
    rb_law law;
    memset(&law, 0, sizeof law);
    snprintf(law.name, sizeof law.name, "%s", name);
    law.kind = kind;
    assert_int_equal(rb_law_set_table(&law, n, x, y), 0);
    rb_error err;
    assert_int_equal(rb_law_prepare(&law, &err), 0);
    return law;
}

/* Monotone hardening curve starting at the origin (odd), uneven spacing. */
static const double MONO_X[] = {0.0, 0.5, 1.0, 2.0, 3.0, 3.5};
static const double MONO_Y[] = {0.0, 400.0, 700.0, 1100.0, 2200.0, 3600.0};
#define MONO_N 6
static const double PCHIP_MONO_SLOPES[MONO_N] = {900,
                                                 685.71428571428567,
                                                 490.90909090909093,
                                                 586.66666666666663,
                                                 1659.8802395209582,
                                                 3366.6666666666665};
/* {x, f, f', V} */
static const double PCHIP_MONO_REF[][4] = {
    {0.25, 213.39285714285714, 803.57142857142856, 27.176339285714285},
    {0.75, 562.17532467532465, 605.84415584415581, 225.15219155844156},
    {1.5, 888.030303030303, 330.60606060606062, 783.86994949494954},
    {2.5, 1515.8483033932137, 1088.3632734530938, 1919.0529924998489},
    {3.25, 2793.3258483033933, 2943.3632734530938, 3453.5893884579327},
    {3.5, 3600, 3366.6666666666665, 4250.5504143228691},
    {4, 5283.333333333333, 3366.6666666666665, 6471.383747656203},
};

/* Non-monotone table through a node at the origin, x[0] < 0 (not odd). Exercises every slope
 * rule: interior sign change (d = 0 at x = 1) and the right end clamp d = 3 del (-1.5). */
static const double WAVY_X[] = {-2.0, -1.0, 0.0, 1.0, 3.0};
static const double WAVY_Y[] = {-3.0, -1.0, 0.0, 2.0, 1.0};
#define WAVY_N 5
static const double PCHIP_WAVY_SLOPES[WAVY_N] = {2.5, 1.3333333333333333, 1.3333333333333333, 0,
                                                 -1.5};
static const double PCHIP_WAVY_REF[][4] = {
    {-3, -5.5, 2.5, 6.6527777777777777},
    {-2, -3, 2.5, 2.4027777777777777},
    {-1.5, -1.8541666666666667, 2.0416666666666665, 1.1987847222222223},
    {-0.5, -0.5, 0.83333333333333337, 0.13541666666666666},
    {0.5, 1.1666666666666667, 2.6666666666666665, 0.2638888888888889},
    {2, 1.875, -0.375, 3.0798611111111112},
    {3, 1, -1.5, 4.6111111111111107},
    {4, -0.5, -1.5, 4.8611111111111107},
};

/* Odd table whose end formula gives the wrong sign, so f'(0) = 0 (pchipend's first rule). */
static const double FLAT_X[] = {0.0, 1.0, 2.0};
static const double FLAT_Y[] = {0.0, 1.0, 10.0};
static const double PCHIP_FLAT_SLOPES[3] = {0.0, 1.8, 13.0};
static const double PCHIP_FLAT_REF[][4] = {
    {0.5, 0.27500000000000002, 1.05, 0.046875},
    {1.5, 4.0999999999999996, 9.8000000000000007, 1.4583333333333333},
    {3, 23, 13, 21.416666666666668},
};

/* Composite Simpson of f over [a, b] with n (even) panels. */
static double simpson(const rb_law *law, double a, double b, int n)
{
    double h = (b - a) / n, sum = law_f(law, a) + law_f(law, b);
    for (int i = 1; i < n; i++)
        sum += (i % 2 ? 4.0 : 2.0) * law_f(law, a + i * h);
    return sum * h / 3.0;
}

/* ---- linear and polynomial --------------------------------------------------------------- */

static void test_linear_values(void **state)
{
    (void)state;
    rb_law law = {.name = "lin", .kind = RB_LAW_LINEAR, .k = 2.5e5};
    rb_error err;
    assert_int_equal(rb_law_prepare(&law, &err), 0);
    const double xs[] = {-0.01, 0.0, 0.003, 0.2};
    for (int i = 0; i < 4; i++) {
        double x = xs[i], f, df;
        assert_int_equal(rb_law_eval(&law, x, &f, &df), 0);
        /* One product each: exact to one rounding, 2 eps relative. */
        assert_near(f, 2.5e5 * x, 2 * EPS * fabs(2.5e5 * x));
        assert_near(df, 2.5e5, 0.0);
        assert_near(rb_law_secant(&law, x), 2.5e5, 0.0);
        assert_near(rb_law_energy(&law, x), 0.5 * 2.5e5 * x * x, 4 * EPS * 0.5 * 2.5e5 * x * x);
    }
}

/* f = sgn(x) (1e4 |x| - 2e5 x^2 + 3e7 |x|^3): at |x| = 0.01, f = 100 - 20 + 30 = 110,
 * f' = 1e4 - 4e3 + 9e3 = 15000, V = 0.5 - 1/15 + 0.075 = 0.508333... */
static rb_law poly_law(void)
{
    rb_law law = {.name = "poly", .kind = RB_LAW_POLY, .ncoef = 3, .coef = {1e4, -2e5, 3e7}};
    rb_error err;
    assert_int_equal(rb_law_prepare(&law, &err), 0);
    return law;
}

static void test_poly_values(void **state)
{
    (void)state;
    rb_law law = poly_law();
    double f, df;
    /* Horner on three terms of mixed sign: a few roundings of terms up to 100, so 1e-13. */
    assert_int_equal(rb_law_eval(&law, 0.01, &f, &df), 0);
    assert_near(f, 110.0, 1e-13);
    assert_near(df, 15000.0, 1e-11);
    assert_int_equal(rb_law_eval(&law, -0.01, &f, &df), 0);
    assert_near(f, -110.0, 1e-13);
    assert_near(df, 15000.0, 1e-11); /* f' is even */
    assert_near(rb_law_energy(&law, 0.01), 0.5 - 2.0 / 30.0 + 0.075, 1e-15);
    assert_near(rb_law_energy(&law, -0.01), 0.5 - 2.0 / 30.0 + 0.075, 1e-15);
    assert_near(rb_law_secant(&law, 0.01), 11000.0, 1e-11);
}

static void test_poly_derivative_fd(void **state)
{
    (void)state;
    rb_law law = poly_law();
    const double xs[] = {-0.02, -0.005, 0.004, 0.015};
    const double h = 1e-6;
    for (int i = 0; i < 4; i++) {
        double fd = (law_f(&law, xs[i] + h) - law_f(&law, xs[i] - h)) / (2 * h);
        /* Truncation h^2/6 |f'''| = 1e-12/6 * 1.8e8 = 3e-5; rounding eps |f| / h < 1e-7. */
        assert_near(law_df(&law, xs[i]), fd, 5e-5);
    }
}

/* ---- PCHIP --------------------------------------------------------------------------------- */

static void check_reference(int kind, int n, const double *x, const double *y, const double *slopes,
                            const double (*ref)[4], int nref)
{
    rb_law law = table_law("ref", kind, n, x, y);
    /* A handful of flops per value, each within eps: 1e-13 relative is a wide margin. */
    for (int i = 0; i < n; i++)
        assert_near(law.slope[i], slopes[i], 1e-13 * fabs(slopes[i]));
    for (int i = 0; i < nref; i++) {
        double f, df;
        rb_law_eval(&law, ref[i][0], &f, &df);
        assert_near(f, ref[i][1], 1e-13 * fabs(ref[i][1]));
        assert_near(df, ref[i][2], 1e-13 * fabs(ref[i][2]));
        assert_near(rb_law_energy(&law, ref[i][0]), ref[i][3], 1e-13 * fabs(ref[i][3]));
    }
    rb_law_free_table(&law);
}

static void test_pchip_reference_values(void **state)
{
    (void)state;
    check_reference(RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y, PCHIP_MONO_SLOPES, PCHIP_MONO_REF, 7);
    check_reference(RB_LAW_PCHIP, WAVY_N, WAVY_X, WAVY_Y, PCHIP_WAVY_SLOPES, PCHIP_WAVY_REF, 8);
    check_reference(RB_LAW_PCHIP, 3, FLAT_X, FLAT_Y, PCHIP_FLAT_SLOPES, PCHIP_FLAT_REF, 3);
}

static void test_pchip_nodes_exact(void **state)
{
    (void)state;
    rb_law mono = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    rb_law wavy = table_law("wavy", RB_LAW_PCHIP, WAVY_N, WAVY_X, WAVY_Y);
    /* A node is the base of its piece (s = 0): y[i] and d[i] come out with no arithmetic. */
    for (int i = 0; i < MONO_N; i++) {
        assert_near(law_f(&mono, MONO_X[i]), MONO_Y[i], 0.0);
        assert_near(law_df(&mono, MONO_X[i]), mono.slope[i], 0.0);
    }
    for (int i = 0; i < WAVY_N; i++) {
        assert_near(law_f(&wavy, WAVY_X[i]), WAVY_Y[i], 0.0);
        assert_near(law_df(&wavy, WAVY_X[i]), wavy.slope[i], 0.0);
    }
    rb_law_free_table(&mono);
    rb_law_free_table(&wavy);
}

static void test_pchip_monotone_dense(void **state)
{
    (void)state;
    rb_law mono = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    /* 1e5 samples over [-4, 4] (mirror and both extrapolations): steps of 8e-5 times a slope of
     * at least ~300 raise f by >= 0.02, far above rounding (~1e-12), so any decrease is real. */
    const int n = 100000;
    double prev = law_f(&mono, -4.0);
    for (int i = 1; i <= n; i++) {
        double f = law_f(&mono, -4.0 + 8.0 * i / n);
        assert_true(f > prev);
        prev = f;
    }
    /* Shape preservation on non-monotone data: between two nodes f stays between their values
     * (up to rounding, 1e-14 on values of order 1). */
    rb_law wavy = table_law("wavy", RB_LAW_PCHIP, WAVY_N, WAVY_X, WAVY_Y);
    for (int i = 0; i + 1 < WAVY_N; i++) {
        double lo = fmin(WAVY_Y[i], WAVY_Y[i + 1]), hi = fmax(WAVY_Y[i], WAVY_Y[i + 1]);
        for (int k = 0; k <= 1000; k++) {
            double f = law_f(&wavy, WAVY_X[i] + (WAVY_X[i + 1] - WAVY_X[i]) * k / 1000.0);
            assert_true(f >= lo - 1e-14 && f <= hi + 1e-14);
        }
    }
    rb_law_free_table(&mono);
    rb_law_free_table(&wavy);
}

static void test_pchip_derivative_fd(void **state)
{
    (void)state;
    rb_law mono = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    const double xs[] = {-3.9, -3.25, -1.5, -0.2, 0.1, 0.25, 0.8, 1.5, 2.5, 3.2, 3.9};
    const double h = 1e-5; /* every point is farther than h from a node */
    for (int i = 0; i < 11; i++) {
        double fd = (law_f(&mono, xs[i] + h) - law_f(&mono, xs[i] - h)) / (2 * h);
        /* Truncation h^2/6 |f'''| with |f'''| = 6|c3| <= 6 (|d_i| + 2|del| + |d_i+1|)/h_i^2
         * < 3.3e5 gives 5.5e-6; rounding eps |f| / h < 1.2e-7. */
        assert_near(law_df(&mono, xs[i]), fd, 1e-5);
    }
    rb_law_free_table(&mono);
}

static void test_pchip_energy_simpson(void **state)
{
    (void)state;
    rb_law mono = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    rb_law wavy = table_law("wavy", RB_LAW_PCHIP, WAVY_N, WAVY_X, WAVY_Y);
    /* Simpson is exact on cubics; with 1e4 panels over [0, +-4] every node (multiples of 0.5)
     * is a panel edge, so what is left is rounding: ~1e4 terms of size |f| h, relative 1e-12. */
    const double ends[] = {-4.0, -2.7, 4.0};
    for (int i = 0; i < 3; i++) {
        double q = simpson(&mono, 0.0, ends[i], 10000);
        assert_near(rb_law_energy(&mono, ends[i]), q, 1e-12 * fabs(q));
        q = simpson(&wavy, 0.0, ends[i], 10000);
        assert_near(rb_law_energy(&wavy, ends[i]), q, 1e-12 * fabs(q));
    }
    /* 1e4 steps h = 3.3e-4 over [0, 3.3]: nodes fall inside Simpson panels [-h, h] + m, where a
     * jump J in f'' at m + c leaves the error J c (h - |c|)^2 / 6 <= |J| h^3 / 40. The jumps at
     * x = 0.5, 1, 2, 3 (from the cubics) sum to 6.12e3 in |J|: bound 5.5e-9 (V ~ 4e3). */
    double q = simpson(&mono, 0.0, 3.3, 10000);
    assert_near(rb_law_energy(&mono, 3.3), q, 1e-8);
    rb_law_free_table(&mono);
    rb_law_free_table(&wavy);
}

/* ---- PWL ------------------------------------------------------------------------------------ */

static void test_pwl_values(void **state)
{
    (void)state;
    rb_law law = table_law("pwl", RB_LAW_PWL, WAVY_N, WAVY_X, WAVY_Y);
    /* V(x[i]) by hand: trapezoids from 0 (V(-2) = -(-2 - 0.5), V(3) = 1 + 3). */
    const double energy_nodes[WAVY_N] = {2.5, 0.5, 0.0, 1.0, 4.0};
    for (int i = 0; i < WAVY_N; i++) {
        /* Nodes are piece bases: exact. Node energies are sums of trapezoids with halves and
         * small integers: exact in binary up to one rounding (4 eps). */
        assert_near(law_f(&law, WAVY_X[i]), WAVY_Y[i], 0.0);
        assert_near(rb_law_energy(&law, WAVY_X[i]), energy_nodes[i], 4 * EPS * 4.0);
    }
    for (int i = 0; i + 1 < WAVY_N; i++) {
        double xm = 0.5 * (WAVY_X[i] + WAVY_X[i + 1]);
        double slope = (WAVY_Y[i + 1] - WAVY_Y[i]) / (WAVY_X[i + 1] - WAVY_X[i]);
        double f, df;
        assert_int_equal(rb_law_eval(&law, xm, &f, &df), 0);
        /* Midpoint of a line: the mean, to one rounding on values <= 3. */
        assert_near(f, 0.5 * (WAVY_Y[i] + WAVY_Y[i + 1]), 4 * EPS * 3.0);
        assert_near(df, slope, 0.0);
        /* f is monotone on each segment: 1e3 samples between the nodes never leave them. */
        double lo = fmin(WAVY_Y[i], WAVY_Y[i + 1]), hi = fmax(WAVY_Y[i], WAVY_Y[i + 1]);
        for (int k = 0; k <= 1000; k++) {
            double fk = law_f(&law, WAVY_X[i] + (WAVY_X[i + 1] - WAVY_X[i]) * k / 1000.0);
            assert_true(fk >= lo - 1e-14 && fk <= hi + 1e-14);
        }
    }
    /* Simpson is exact on each line and nodes are panel edges (as for PCHIP): rounding only. */
    double q = simpson(&law, 0.0, -4.0, 10000);
    assert_near(rb_law_energy(&law, -4.0), q, 1e-12 * fabs(q));
    q = simpson(&law, 0.0, 4.0, 10000);
    assert_near(rb_law_energy(&law, 4.0), q, 1e-12 * fabs(q));
    /* FD of a line inside a segment: exact up to rounding eps |f| / h = 1e-10. */
    double h = 1e-6, fd = (law_f(&law, 2.2 + h) - law_f(&law, 2.2 - h)) / (2 * h);
    assert_near(law_df(&law, 2.2), fd, 1e-9);
    rb_law_free_table(&law);
}

/* ---- extrapolation, oddness, clearance ------------------------------------------------------ */

static void test_extrapolation_both_ends(void **state)
{
    (void)state;
    rb_law pchip = table_law("pchip", RB_LAW_PCHIP, WAVY_N, WAVY_X, WAVY_Y);
    rb_law pwl = table_law("pwl", RB_LAW_PWL, WAVY_N, WAVY_X, WAVY_Y);
    /* Lines with the end slopes: PCHIP d[0] = 2.5, d[4] = -1.5; PWL segments 2 and -0.5.
     * Values with halves and small integers: exact to one rounding. */
    double f, df;
    assert_int_equal(rb_law_eval(&pchip, -3.0, &f, &df), 1);
    assert_near(f, -3.0 - 2.5, 4 * EPS * 5.5);
    assert_near(df, 2.5, 0.0);
    assert_int_equal(rb_law_eval(&pchip, 5.0, &f, &df), 1);
    assert_near(f, 1.0 - 1.5 * 2.0, 4 * EPS * 2.0);
    assert_near(df, -1.5, 0.0);
    assert_int_equal(rb_law_eval(&pwl, -3.0, &f, &df), 1);
    assert_near(f, -5.0, 4 * EPS * 5.0);
    assert_near(df, 2.0, 0.0);
    assert_int_equal(rb_law_eval(&pwl, 5.0, &f, &df), 1);
    assert_near(f, 0.0, 4 * EPS * 1.0);
    assert_near(df, -0.5, 0.0);
    /* Energy of the extrapolated line: V(x[4]) + int_3^5 (1 - 1.5 (s - 3)) ds = V(3) + 2 - 3. */
    assert_near(rb_law_energy(&pchip, 5.0), rb_law_energy(&pchip, 3.0) - 1.0, 1e-14);
    /* Odd table: the mirror image extrapolates too, with the same slope. */
    rb_law mono = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    double end_slope = PCHIP_MONO_SLOPES[MONO_N - 1];
    assert_int_equal(rb_law_eval(&mono, -4.5, &f, &df), 1);
    assert_near(f, -(3600.0 + end_slope), 1e-12 * 7000.0);
    assert_near(df, end_slope, 1e-12 * end_slope);
    rb_law_free_table(&pchip);
    rb_law_free_table(&pwl);
    rb_law_free_table(&mono);
}

static void test_odd_tables(void **state)
{
    (void)state;
    rb_law mono = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    assert_int_equal(mono.odd, 1);
    const double xs[] = {0.1, 0.5, 1.7, 3.5, 4.2};
    for (int i = 0; i < 5; i++) {
        /* Evaluated at |x| and negated: symmetric to the bit. */
        assert_near(law_f(&mono, -xs[i]), -law_f(&mono, xs[i]), 0.0);
        assert_near(law_df(&mono, -xs[i]), law_df(&mono, xs[i]), 0.0);
        assert_near(rb_law_energy(&mono, -xs[i]), rb_law_energy(&mono, xs[i]), 0.0);
    }
    /* C1 through the origin: f' -> d[0] = 900 from both sides; off by 2 |c2| 1e-9 = 3.4e-7. */
    assert_near(law_df(&mono, -1e-9), 900.0, 4e-7);
    assert_near(law_df(&mono, 1e-9), 900.0, 4e-7);
    rb_law wavy = table_law("wavy", RB_LAW_PCHIP, WAVY_N, WAVY_X, WAVY_Y);
    assert_int_equal(wavy.odd, 0);

    /* First point off the origin: the line from (0, 0) to (x[0], y[0]), inside the range. */
    const double x[] = {0.001, 0.002, 0.004}, y[] = {100.0, 300.0, 1000.0};
    rb_law off = table_law("off", RB_LAW_PWL, 3, x, y);
    double f, df;
    assert_int_equal(rb_law_eval(&off, 0.0005, &f, &df), 0);
    assert_near(f, 50.0, 1e-12);       /* 1e5 * 5e-4, a couple of roundings */
    assert_near(df, 1e5, 1e-12 * 1e5); /* y[0] / x[0] */
    assert_int_equal(rb_law_eval(&off, -0.0005, &f, &df), 0);
    assert_near(f, -50.0, 1e-12);
    /* V(x[0]) = 100 * 1e-3 / 2; V(1.5e-3) adds the trapezoid 5e-4 (100 + 200) / 2. */
    assert_near(rb_law_energy(&off, -0.001), 0.05, 1e-15);
    assert_near(rb_law_energy(&off, 0.0015), 0.125, 1e-15);
    assert_near(law_f(&off, 0.001), 100.0, 0.0);
    rb_law_free_table(&mono);
    rb_law_free_table(&wavy);
    rb_law_free_table(&off);
}

static void test_clearance(void **state)
{
    (void)state;
    const double gap = 1e-3;
    rb_law lin = {.name = "lin", .kind = RB_LAW_LINEAR, .k = 1e5, .gap = gap, .damp = 0.01};
    rb_law mono = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    rb_law mono_gap = table_law("mono_gap", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    mono_gap.gap = 0.2;
    mono_gap.damp = 0.01;
    rb_error err;
    assert_int_equal(rb_law_prepare(&lin, &err), 0);
    assert_int_equal(rb_law_prepare(&mono_gap, &err), 0);

    /* Inside the band (edges included): exactly nothing. */
    const double inside[] = {0.0, 0.5, -0.5, 1.0, -1.0};
    for (int i = 0; i < 5; i++) {
        double f = 1, df = 1;
        assert_int_equal(rb_law_eval(&lin, inside[i] * gap, &f, &df), 0);
        assert_near(f, 0.0, 0.0);
        assert_near(df, 0.0, 0.0);
        assert_near(rb_law_damping(&lin, inside[i] * gap), 0.0, 0.0);
        assert_near(rb_law_energy(&lin, inside[i] * gap), 0.0, 0.0);
        assert_near(rb_law_secant(&lin, inside[i] * gap), 0.0, 0.0);
        assert_near(law_f(&mono_gap, inside[i] * 0.2), 0.0, 0.0);
    }
    /* Continuity at the edge: just outside, f ~ k (x - gap) = 1e5 * 1e-12. */
    assert_near(law_f(&lin, gap + 1e-12), 1e-7, 1e-7 * 1e-3);
    assert_near(law_f(&lin, -gap - 1e-12), -1e-7, 1e-7 * 1e-3);
    assert_near(rb_law_energy(&lin, gap + 1e-12), 0.5e5 * 1e-24, 1e-3 * 0.5e5 * 1e-24);
    /* Outside: the law shifted by the gap; xe is the same subtraction law.c does: bit-identical. */
    const double outside[] = {0.25, 0.7, 1.9, 3.0, 4.4};
    for (int i = 0; i < 5; i++) {
        double xo = outside[i], xe = xo - 0.2, f, df, f0, df0;
        rb_law_eval(&mono_gap, xo, &f, &df);
        rb_law_eval(&mono, xe, &f0, &df0);
        assert_near(f, f0, 0.0);
        assert_near(df, df0, 0.0);
        rb_law_eval(&mono_gap, -xo, &f, &df);
        assert_near(f, -f0, 0.0);
        assert_near(rb_law_energy(&mono_gap, -xo), rb_law_energy(&mono, xe), 0.0);
        /* f(x)/x through the shifted law: a few roundings on terms of the size of f/x. */
        assert_near(rb_law_secant(&mono_gap, xo), f0 / xo, 16 * EPS * f0 / xo);
    }
    /* Damping just outside the band: b k. */
    assert_near(rb_law_damping(&lin, 2 * gap), 0.01 * 1e5, 0.0);
    rb_law_free_table(&mono);
    rb_law_free_table(&mono_gap);
}

/* ---- secant, damping, range flag ------------------------------------------------------------- */

static void test_secant_near_zero(void **state)
{
    (void)state;
    rb_law lin = {.name = "lin", .kind = RB_LAW_LINEAR, .k = 3e4};
    rb_law poly = poly_law();
    rb_law mono = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    rb_law flat = table_law("flat", RB_LAW_PCHIP, 3, FLAT_X, FLAT_Y);
    rb_law wavy = table_law("wavy", RB_LAW_PCHIP, WAVY_N, WAVY_X, WAVY_Y);
    const double line_x[] = {-2.0, 2.0}, line_y[] = {-4.0, 4.0}; /* 0 inside a segment */
    rb_law line = table_law("line", RB_LAW_PWL, 2, line_x, line_y);
    /* bound on |f''| / 2 near 0 per law: |secant(x) - f'(0)| <= bound |x| + rounding */
    struct {
        const rb_law *law;
        double df0, curvature;
    } cases[] = {
        {&lin, 3e4, 0.0},        {&poly, 1e4, 2e5 + 3e7 * 1e-8}, /* |coef[1]| + |coef[2]| |x| */
        {&mono, 900.0, 172.0},   /* |c2| = |3 del - 2 d0 - d1| / h = 171.4 */
        {&flat, 0.0, 1.2},       /* c2 = (3 - 0 - 1.8) / 1 */
        {&wavy, 4.0 / 3.0, 3.5}, /* c2 about 0: 1 on [-1, 0], 10/3 on [0, 1] */
        {&line, 2.0, 0.0},
    };
    const double xs[] = {0.0, 1e-12, -1e-12, 1e-8, -1e-8};
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        for (int i = 0; i < 5; i++) {
            double x = xs[i];
            /* No cancellation: the error is the curvature term plus a few eps of f'(0). */
            double tol = cases[c].curvature * fabs(x) + 8 * EPS * fabs(cases[c].df0);
            assert_near(rb_law_secant(cases[c].law, x), cases[c].df0, tol);
            assert_near(law_df(cases[c].law, x), cases[c].df0, 3 * tol);
            /* V = f'(0) x^2 / 2 + O(x^3): relative accuracy kept at x = 1e-12. */
            assert_near(rb_law_energy(cases[c].law, x), 0.5 * cases[c].df0 * x * x,
                        x * x * (cases[c].curvature * fabs(x) + 8 * EPS * fabs(cases[c].df0)));
        }
    }
    /* PWL kink at a node at 0: each side gives its own segment slope (1 left, 2 right). */
    rb_law pwl = table_law("pwl", RB_LAW_PWL, WAVY_N, WAVY_X, WAVY_Y);
    assert_near(rb_law_secant(&pwl, -1e-12), 1.0, 8 * EPS);
    assert_near(rb_law_secant(&pwl, 1e-12), 2.0, 8 * EPS);
    assert_near(rb_law_secant(&pwl, 0.0), 2.0, 8 * EPS);
    rb_law_free_table(&mono);
    rb_law_free_table(&flat);
    rb_law_free_table(&wavy);
    rb_law_free_table(&line);
    rb_law_free_table(&pwl);
}

static void test_damping(void **state)
{
    (void)state;
    rb_law mono = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    mono.damping = RB_DAMP_PROPORTIONAL;
    mono.damp = 0.01;
    const double xs[] = {-3.9, -1.2, 0.0, 0.3, 2.2, 3.7};
    for (int i = 0; i < 6; i++) {
        /* One product: b f' to one rounding. */
        double c = 0.01 * law_df(&mono, xs[i]);
        assert_near(rb_law_damping(&mono, xs[i]), c, 2 * EPS * c);
    }
    rb_law con = {.name = "con",
                  .kind = RB_LAW_LINEAR,
                  .k = 1e5,
                  .damping = RB_DAMP_CONSTANT,
                  .damp = 300.0,
                  .gap = 1e-3};
    rb_error err;
    assert_int_equal(rb_law_prepare(&con, &err), 0);
    assert_near(rb_law_damping(&con, 2e-3), 300.0, 0.0);
    assert_near(rb_law_damping(&con, -2e-3), 300.0, 0.0);
    assert_near(rb_law_damping(&con, 0.5e-3), 0.0, 0.0);
    rb_law_free_table(&mono);
}

static void test_out_of_range_flag(void **state)
{
    (void)state;
    rb_law lin = {.name = "lin", .kind = RB_LAW_LINEAR, .k = 1.0};
    rb_law poly = poly_law();
    assert_int_equal(rb_law_eval(&lin, 1e3, NULL, NULL), 0);
    assert_int_equal(rb_law_eval(&poly, -1e3, NULL, NULL), 0);
    rb_law wavy = table_law("wavy", RB_LAW_PCHIP, WAVY_N, WAVY_X, WAVY_Y);
    for (int i = 0; i < WAVY_N; i++)
        assert_int_equal(rb_law_eval(&wavy, WAVY_X[i], NULL, NULL), 0);
    assert_int_equal(rb_law_eval(&wavy, 0.7, NULL, NULL), 0);
    assert_int_equal(rb_law_eval(&wavy, -2.0 - 1e-12, NULL, NULL), 1);
    assert_int_equal(rb_law_eval(&wavy, 3.0 + 1e-12, NULL, NULL), 1);
    rb_law mono = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    assert_int_equal(rb_law_eval(&mono, -3.5, NULL, NULL), 0);
    assert_int_equal(rb_law_eval(&mono, -3.6, NULL, NULL), 1);
    assert_int_equal(rb_law_eval(&mono, 3.6, NULL, NULL), 1);
    /* With a gap the range applies to x - gap: 3.6 - 0.2 is inside. */
    mono.gap = 0.2;
    assert_int_equal(rb_law_eval(&mono, 3.6, NULL, NULL), 0);
    assert_int_equal(rb_law_eval(&mono, 3.8, NULL, NULL), 1);
    rb_law_free_table(&wavy);
    rb_law_free_table(&mono);
}

/* ---- prepare, set_table, copy ------------------------------------------------------------------
 */

static void test_prepare_rejects_nonincreasing(void **state)
{
    (void)state;
    double x[] = {0.0, 2.0, 1.0}, y[] = {0.0, 1.0, 2.0};
    rb_law law = {.name = "bush_rear", .kind = RB_LAW_PCHIP, .npts = 3, .x = x, .y = y};
    rb_error err = {0};
    assert_int_equal(rb_law_prepare(&law, &err), -1);
    assert_non_null(strstr(err.msg, "law 'bush_rear'"));
    assert_non_null(strstr(err.msg, "increasing"));
    assert_null(law.slope);
    /* A repeated abscissa is not strictly increasing either. */
    x[2] = 2.0;
    assert_int_equal(rb_law_prepare(&law, &err), -1);
    assert_non_null(strstr(err.msg, "bush_rear"));
}

static void test_prepare_rejects_negative_gap(void **state)
{
    (void)state;
    rb_law law = {.name = "stop_front", .kind = RB_LAW_LINEAR, .k = 1e5, .gap = -1e-3};
    rb_error err = {0};
    assert_int_equal(rb_law_prepare(&law, &err), -1);
    assert_non_null(strstr(err.msg, "law 'stop_front'"));
    assert_non_null(strstr(err.msg, "gap"));
}

static void test_prepare_rejects_nan_stiffness(void **state)
{
    (void)state;
    rb_law law = {.name = "lca_front", .kind = RB_LAW_LINEAR, .k = NAN};
    rb_error err = {0};
    assert_int_equal(rb_law_prepare(&law, &err), -1);
    assert_non_null(strstr(err.msg, "law 'lca_front'"));
    assert_non_null(strstr(err.msg, "stiffness"));
}

static void test_prepare_rejects_bad_laws(void **state)
{
    (void)state;
    rb_error err = {0};
    rb_law poly = {.name = "p0", .kind = RB_LAW_POLY, .ncoef = 0};
    assert_int_equal(rb_law_prepare(&poly, &err), -1);
    assert_non_null(strstr(err.msg, "law 'p0'"));
    poly.ncoef = RB_LAW_POLY_MAX + 1;
    assert_int_equal(rb_law_prepare(&poly, &err), -1);
    poly.ncoef = 2;
    poly.coef[1] = INFINITY;
    assert_int_equal(rb_law_prepare(&poly, &err), -1);
    rb_law damp = {.name = "d", .kind = RB_LAW_LINEAR, .k = 1.0, .damp = -1.0};
    assert_int_equal(rb_law_prepare(&damp, &err), -1);
    assert_non_null(strstr(err.msg, "law 'd'"));
    /* Odd by its start at 0, so y[0] must be 0: f would jump there. */
    double x[] = {0.0, 1.0}, y[] = {5.0, 6.0};
    rb_law jump = {.name = "jump", .kind = RB_LAW_PWL, .npts = 2, .x = x, .y = y};
    assert_int_equal(rb_law_prepare(&jump, &err), -1);
    assert_non_null(strstr(err.msg, "law 'jump'"));
    rb_law kind = {.name = "k", .kind = 42};
    assert_int_equal(rb_law_prepare(&kind, &err), -1);
}

static void test_set_table_rejects(void **state)
{
    (void)state;
    rb_law law;
    memset(&law, 0, sizeof law);
    const double x[] = {0.0, 1.0, 1.0}, y[] = {0.0, 1.0, 2.0}, ynan[] = {0.0, NAN, 2.0};
    const double xgood[] = {0.0, 1.0, 2.0};
    assert_int_equal(rb_law_set_table(&law, 1, xgood, y), -1);
    assert_int_equal(rb_law_set_table(&law, 3, x, y), -1);
    assert_int_equal(rb_law_set_table(&law, 3, xgood, ynan), -1);
    assert_null(law.x);
    assert_int_equal(rb_law_set_table(&law, 3, xgood, y), 0);
    assert_int_equal(law.npts, 3);
    assert_true(law.x != xgood); /* copied, owned by the law */
    /* A failed replacement leaves the old table. */
    assert_int_equal(rb_law_set_table(&law, 3, x, y), -1);
    assert_int_equal(law.npts, 3);
    rb_law_free_table(&law);
    assert_null(law.x);
    assert_null(law.slope);
}

static void test_copy_is_deep(void **state)
{
    (void)state;
    rb_law src = table_law("mono", RB_LAW_PCHIP, MONO_N, MONO_X, MONO_Y);
    rb_law dst;
    assert_int_equal(rb_law_copy(&dst, &src), 0);
    assert_true(dst.x != src.x && dst.y != src.y && dst.slope != src.slope);
    double f_src = law_f(&src, 2.5), v_src = rb_law_energy(&src, -3.9);
    rb_law_free_table(&src);
    /* Same numbers from the copy, bit for bit. */
    assert_near(law_f(&dst, 2.5), f_src, 0.0);
    assert_near(rb_law_energy(&dst, -3.9), v_src, 0.0);
    assert_string_equal(dst.name, "mono");
    rb_law_free_table(&dst);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_values),
        cmocka_unit_test(test_poly_values),
        cmocka_unit_test(test_poly_derivative_fd),
        cmocka_unit_test(test_pchip_reference_values),
        cmocka_unit_test(test_pchip_nodes_exact),
        cmocka_unit_test(test_pchip_monotone_dense),
        cmocka_unit_test(test_pchip_derivative_fd),
        cmocka_unit_test(test_pchip_energy_simpson),
        cmocka_unit_test(test_pwl_values),
        cmocka_unit_test(test_extrapolation_both_ends),
        cmocka_unit_test(test_odd_tables),
        cmocka_unit_test(test_clearance),
        cmocka_unit_test(test_secant_near_zero),
        cmocka_unit_test(test_damping),
        cmocka_unit_test(test_out_of_range_flag),
        cmocka_unit_test(test_prepare_rejects_nonincreasing),
        cmocka_unit_test(test_prepare_rejects_negative_gap),
        cmocka_unit_test(test_prepare_rejects_nan_stiffness),
        cmocka_unit_test(test_prepare_rejects_bad_laws),
        cmocka_unit_test(test_set_table_rejects),
        cmocka_unit_test(test_copy_is_deep),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
