/* test_road.c: road surface (road.c): bump heights and slopes against the closed forms of
 * tech-reference e.3 and central differences, lateral edges, the paper's ten-bump layout
 * (paper-data M5) and the PCHIP profile table.
 *
 * PCHIP reference values are the in-range rows of tests/test_law.c (WAVY and MONO tables), which
 * were computed in exact rational arithmetic from MATLAB pchip's formulas independently of both
 * law.c and road.c, then rounded to 17 digits.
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

#include "rb_tire.h"
#include "rb_test_util.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define EPS DBL_EPSILON

static double road_z(const rb_road *r, double x, double y)
{
    double z;
    rb_road_height(r, x, y, &z, NULL, NULL);
    return z;
}

/* Central differences of z. With step 1e-6 m the truncation error is step^2/6 |z'''| <= 1e-12
 * (|z'''| <= (2 pi/L)^3 h/2 ~ 25 m^-2 for the bumps below) and the rounding error is
 * eps |z| / step ~ 1e-10 (|z| ~ 0.5 m with z0): 1e-8 covers both with a wide margin. */
#define FD_STEP 1e-6
#define FD_TOL  1e-8
static double fd_dzdx(const rb_road *r, double x, double y)
{
    return (road_z(r, x + FD_STEP, y) - road_z(r, x - FD_STEP, y)) / (2 * FD_STEP);
}
static double fd_dzdy(const rb_road *r, double x, double y)
{
    return (road_z(r, x, y + FD_STEP) - road_z(r, x, y - FD_STEP)) / (2 * FD_STEP);
}

static rb_road one_bump_road(int shape, double z0, double width)
{
    rb_road r;
    rb_road_init(&r, z0);
    rb_bump b = {
        .shape = shape, .x0 = 2.0, .length = 1.0, .height = 0.1, .y_center = 0.7, .width = width};
    assert_int_equal(rb_road_add_bump(&r, &b), 0);
    assert_int_equal(rb_road_check(&r, NULL, 0), 0);
    return r;
}

/* ---- bumps --------------------------------------------------------------------------------- */

static void test_one_minus_cos_height_and_slope(void **state)
{
    (void)state;
    const double z0 = -0.4904, h = 0.1, L = 1.0, x0 = 2.0;
    rb_road r = one_bump_road(RB_BUMP_ONE_MINUS_COS, z0, 0.6);
    for (int i = 1; i < 40; i++) {
        double s = L * i / 40.0, x = x0 + s, z, zx, zy;
        rb_road_height(&r, x, 0.7, &z, &zx, &zy);
        /* A handful of roundings on numbers of size <= 0.5 (z0 included): 1e-15 absolute. */
        assert_near(z, z0 + 0.5 * h * (1 - cos(2 * M_PI * s / L)), 1e-15);
        assert_near(zx, M_PI * h / L * sin(2 * M_PI * s / L), 1e-15);
        assert_near(zx, fd_dzdx(&r, x, 0.7), FD_TOL);
        assert_near(zy, 0.0, 0.0); /* inside the full-height width the bump is 2-D */
    }
    /* Crest: h at x0 + L/2, slope sin(pi) pi h/L ~ 4e-17. */
    double z, zx;
    rb_road_height(&r, x0 + 0.5 * L, 0.7, &z, &zx, NULL);
    assert_near(z, z0 + h, 1e-15);
    assert_near(zx, 0.0, 1e-15);
    /* Steepest point at s = L/4: slope pi h/L. */
    rb_road_height(&r, x0 + 0.25 * L, 0.7, NULL, &zx, NULL);
    assert_near(zx, M_PI * h / L, 1e-15);
    rb_road_free(&r);
}

static void test_bump_zero_outside(void **state)
{
    (void)state;
    const double z0 = 0.25;
    rb_road r = one_bump_road(RB_BUMP_ONE_MINUS_COS, z0, 0.6);
    /* Outside 0 < s < L and outside the lateral footprint |y - 0.7| < 0.3 + RB_BUMP_EDGE the
     * road is exactly the base plane: nothing is added (exact comparisons). */
    const double xs[] = {-5.0, 1.999, 2.0, 3.0, 3.001, 40.0};
    for (int i = 0; i < 6; i++) {
        double z, zx, zy;
        rb_road_height(&r, xs[i], 0.7, &z, &zx, &zy);
        assert_near(z, z0, 0.0);
        assert_near(zx, 0.0, 0.0);
        assert_near(zy, 0.0, 0.0);
    }
    const double ys[] = {0.7 - 0.3 - RB_BUMP_EDGE - 1e-9, 0.7 + 0.3 + RB_BUMP_EDGE + 1e-9, -0.7,
                         0.0, 3.0};
    for (int i = 0; i < 5; i++) {
        double z, zx, zy;
        rb_road_height(&r, 2.5, ys[i], &z, &zx, &zy);
        assert_near(z, z0, 0.0);
        assert_near(zx, 0.0, 0.0);
        assert_near(zy, 0.0, 0.0);
    }
    /* 1 - cos: value and slope both tend to 0 at the ends (slope continuous): within 1e-9 m of
     * an end z ~ (h/2)(2 pi s/L)^2/2 ~ 1e-18 and the slope ~ 2 pi^2 h s / L^2 ~ 2e-9. */
    double z, zx;
    rb_road_height(&r, 2.0 + 1e-9, 0.7, &z, &zx, NULL);
    assert_near(z, z0, 1e-15);
    assert_near(zx, 0.0, 3e-9);
    rb_road_height(&r, 3.0 - 1e-9, 0.7, &z, &zx, NULL);
    assert_near(z, z0, 1e-15);
    assert_near(zx, 0.0, 3e-9);
    rb_road_free(&r);
}

static void test_half_sine(void **state)
{
    (void)state;
    const double h = 0.1, L = 1.0, x0 = 2.0;
    rb_road r = one_bump_road(RB_BUMP_HALF_SINE, 0.0, 0.0); /* width 0: spans all y */
    for (int i = 1; i < 20; i++) {
        double s = L * i / 20.0, z, zx, zy;
        rb_road_height(&r, x0 + s, -12.0, &z, &zx, &zy);
        assert_near(z, h * sin(M_PI * s / L), 1e-16);
        assert_near(zx, M_PI * h / L * cos(M_PI * s / L), 1e-15);
        assert_near(zx, fd_dzdx(&r, x0 + s, -12.0), FD_TOL);
        assert_near(zy, 0.0, 0.0);
    }
    double z, zx;
    rb_road_height(&r, x0 + 0.5 * L, 5.0, &z, &zx, NULL);
    assert_near(z, h, 1e-16);
    /* The slope jumps at the ends (e.3): pi h/L just inside, 0 just outside. 1e-9 m inside the
     * slope differs from pi h/L by pi h/L (1 - cos(pi 1e-9)) ~ 1e-18. */
    rb_road_height(&r, x0 + 1e-9, 0.0, NULL, &zx, NULL);
    assert_near(zx, M_PI * h / L, 1e-15);
    rb_road_height(&r, x0 - 1e-9, 0.0, NULL, &zx, NULL);
    assert_near(zx, 0.0, 0.0);
    rb_road_height(&r, x0 + L - 1e-9, 0.0, NULL, &zx, NULL);
    assert_near(zx, -M_PI * h / L, 1e-15);
    rb_road_free(&r);
}

static void test_lateral_edge(void **state)
{
    (void)state;
    const double yc = 0.7, w = 0.6, e = RB_BUMP_EDGE, x = 2.5; /* crest: f = h = 0.1 */
    const double f = 0.1;
    rb_road r = one_bump_road(RB_BUMP_ONE_MINUS_COS, 0.0, w);
    for (int side = -1; side <= 1; side += 2) {
        /* Full height up to |y - yc| = w/2. */
        assert_near(road_z(&r, x, yc + side * 0.5 * w), f, 1e-16);
        /* Ramp: g(u) = (1 + cos(pi u/e))/2, dg/dy = -(pi/2e) sin(pi u/e) sgn(y - yc). */
        for (int i = 1; i < 10; i++) {
            double u = e * i / 10.0, y = yc + side * (0.5 * w + u), z, zx, zy;
            rb_road_height(&r, x, y, &z, &zx, &zy);
            assert_near(z, f * 0.5 * (1 + cos(M_PI * u / e)), 1e-15);
            /* y = yc + side (w/2 + u) rounds u by ~1e-16 m; |d2z/dy2| <= (pi/e)^2 f/2 = 197. */
            assert_near(zy, -side * f * 0.5 * M_PI / e * sin(M_PI * u / e), 1e-13);
            assert_near(zy, fd_dzdy(&r, x, y), FD_TOL * 10); /* |z'''| ~ (pi/e)^3 f/2 = 1.2e4 */
            assert_near(zx, 0.0, 1e-15);                     /* crest slope ~ 0 */
        }
        /* Steepest lateral slope, half-way up the ramp: (pi/2e) f. */
        double zy;
        rb_road_height(&r, x, yc + side * (0.5 * w + 0.5 * e), NULL, NULL, &zy);
        assert_near(fabs(zy), 0.5 * M_PI / e * f, 1e-14);
        /* Continuity of z and dz/dy at both ramp ends: eta = 1e-9 m either side. z can change by
         * at most eta max|dz/dy| = 3e-9; dz/dy starts from 0 with slope |d2z/dy2| <=
         * (pi/e)^2 f/2 = 197, so |dz/dy| <= 2e-7 there. */
        const double eta = 1e-9;
        const double ends[2] = {0.5 * w, 0.5 * w + e};
        for (int k = 0; k < 2; k++) {
            double y_in = yc + side * (ends[k] - eta), y_out = yc + side * (ends[k] + eta);
            double zi, zo, zyi, zyo;
            rb_road_height(&r, x, y_in, &zi, NULL, &zyi);
            rb_road_height(&r, x, y_out, &zo, NULL, &zyo);
            assert_near(zi - zo, 0.0, 4e-9);
            assert_near(zyi, 0.0, 2e-7);
            assert_near(zyo, 0.0, 2e-7);
        }
    }
    rb_road_free(&r);
}

static void test_overlapping_bumps_add(void **state)
{
    (void)state;
    rb_road r;
    rb_road_init(&r, 0.1);
    rb_bump a = {.shape = RB_BUMP_ONE_MINUS_COS, .x0 = 0.0, .length = 2.0, .height = 0.05};
    rb_bump b = {.shape = RB_BUMP_HALF_SINE,
                 .x0 = 1.0,
                 .length = 1.5,
                 .height = 0.02,
                 .y_center = 0.0,
                 .width = 1.0};
    assert_int_equal(rb_road_add_bump(&r, &a), 0);
    assert_int_equal(rb_road_add_bump(&r, &b), 0);
    for (int i = 0; i <= 30; i++) {
        double x = -0.2 + 3.0 * i / 30.0, y = 0.55, z, zx, zy;
        rb_road_height(&r, x, y, &z, &zx, &zy);
        double sa = x - a.x0, sb = x - b.x0;
        double za =
            (sa > 0 && sa < a.length) ? 0.5 * a.height * (1 - cos(2 * M_PI * sa / a.length)) : 0.0;
        double zax = (sa > 0 && sa < a.length)
                         ? M_PI * a.height / a.length * sin(2 * M_PI * sa / a.length)
                         : 0.0;
        double fb = (sb > 0 && sb < b.length) ? b.height * sin(M_PI * sb / b.length) : 0.0;
        double fbx = (sb > 0 && sb < b.length)
                         ? M_PI * b.height / b.length * cos(M_PI * sb / b.length)
                         : 0.0;
        double u = 0.05, g = 0.5 * (1 + cos(M_PI * u / RB_BUMP_EDGE)); /* |y| - w/2 = 0.05 */
        double gy = -0.5 * M_PI / RB_BUMP_EDGE * sin(M_PI * u / RB_BUMP_EDGE);
        /* The sum of the two closed forms, to a few roundings. */
        assert_near(z, 0.1 + za + g * fb, 1e-15);
        assert_near(zx, zax + g * fbx, 1e-15);
        assert_near(zy, gy * fb, 1e-15);
    }
    rb_road_free(&r);
}

/* ---- the paper's layout (M5) ---------------------------------------------------------------- */

static void test_paper_layout(void **state)
{
    (void)state;
    rb_road r;
    rb_road_init(&r, -0.4904);
    assert_int_equal(rb_road_paper_bumps(&r), 0);
    assert_int_equal(rb_road_check(&r, NULL, 0), 0);
    assert_int_equal(r.nbump, 10);
    for (int k = 0; k < 10; k++) {
        const rb_bump *b = &r.bump[k];
        double track = k % 2 ? 0.70 : -0.70;
        assert_int_equal(b->shape, RB_BUMP_ONE_MINUS_COS);
        /* One multiply-add from the literals: a few ulps of ~15 m. */
        assert_near(b->x0, 6.74 + 1.25 * k, 1e-14);
        assert_near(b->length, 1.0, 0.0);
        assert_near(b->height, 0.10, 0.0);
        assert_near(b->width, 0.6, 0.0);
        assert_near(b->y_center, track, 0.0);
        /* Crest 7.24 + 1.25 k on its own track; s = 0.5 up to ~4e-15 from rounding of the crest
         * abscissa, and z is flat there (z'' ds^2 ~ 1e-29): h above the ground to 1e-15. */
        double crest = 7.24 + 1.25 * k, z, zx;
        rb_road_height(&r, crest, track, &z, &zx, NULL);
        assert_near(z, -0.4904 + 0.10, 1e-15);
        assert_near(zx, 0.0, 2e-15);
        /* Full height across the track width, nothing on the other track or mid-car. */
        assert_near(road_z(&r, crest, track - 0.3), -0.4904 + 0.10, 1e-15);
        assert_near(road_z(&r, crest, track + 0.3), -0.4904 + 0.10, 1e-15);
        assert_near(road_z(&r, crest, -track), -0.4904, 0.0);
        assert_near(road_z(&r, crest, 0.0), -0.4904, 0.0);
        /* Flat ground between bumps: [x0 + 1.0, x0 + 1.25] has no bump. */
        assert_near(road_z(&r, b->x0 + 1.125, track), -0.4904, 0.0);
    }
    assert_near(r.bump[0].x0 + 0.5, 7.24, 1e-15);
    assert_near(r.bump[9].x0 + 0.5, 18.49, 1e-14);
    /* Replacing the layout does not leak or duplicate. */
    assert_int_equal(rb_road_paper_bumps(&r), 0);
    assert_int_equal(r.nbump, 10);
    rb_road_free(&r);
    assert_int_equal(r.nbump, 0);
    assert_null(r.bump);
}

/* ---- profile table ------------------------------------------------------------------------- */

static const double WAVY_X[] = {-2.0, -1.0, 0.0, 1.0, 3.0};
static const double WAVY_Y[] = {-3.0, -1.0, 0.0, 2.0, 1.0};
/* {x, z, z'} from test_law.c PCHIP_WAVY_REF (rows strictly inside the table) */
static const double WAVY_REF[][3] = {
    {-1.5, -1.8541666666666667, 2.0416666666666665},
    {-0.5, -0.5, 0.83333333333333337},
    {0.5, 1.1666666666666667, 2.6666666666666665},
    {2, 1.875, -0.375},
};
static const double MONO_X[] = {0.0, 0.5, 1.0, 2.0, 3.0, 3.5};
static const double MONO_Y[] = {0.0, 400.0, 700.0, 1100.0, 2200.0, 3600.0};
static const double MONO_REF[][3] = {
    {0.25, 213.39285714285714, 803.57142857142856}, {0.75, 562.17532467532465, 605.84415584415581},
    {1.5, 888.030303030303, 330.60606060606062},    {2.5, 1515.8483033932137, 1088.3632734530938},
    {3.25, 2793.3258483033933, 2943.3632734530938},
};

static void check_profile(const double *x, const double *y, int n, const double (*ref)[3], int nref,
                          double z0)
{
    rb_road r;
    rb_road_init(&r, z0);
    assert_int_equal(rb_road_set_profile(&r, n, x, y), 0);
    assert_int_equal(rb_road_check(&r, NULL, 0), 0);
    double scale = 0.0;
    for (int i = 0; i < n; i++)
        scale = fmax(scale, fabs(y[i]));
    for (int i = 0; i < nref; i++) {
        double z, zx;
        rb_road_height(&r, ref[i][0], 3.0, &z, &zx, NULL);
        /* Reference rounded to 17 digits; the Hermite evaluation takes ~20 roundings on values
         * of size `scale`: 50 eps scale (absolute). Slopes: the same over the node spacing. */
        assert_near(z, z0 + ref[i][1], 50 * EPS * (scale + fabs(z0)));
        assert_near(zx, ref[i][2], 50 * EPS * scale / 0.5);
    }
    /* Nodes are interpolated. */
    for (int i = 0; i < n; i++)
        assert_near(road_z(&r, x[i], 0.0), z0 + y[i], 4 * EPS * scale);
    /* Slope against central differences inside intervals (step 1e-6 of unit-size spacing;
     * |z'''| <= 6 |c3| ~ 1e4 for MONO: truncation 2e-9, rounding eps 3600/1e-6 = 1e-6). */
    for (int i = 0; i + 1 < n; i++) {
        double xm = 0.37 * x[i] + 0.63 * x[i + 1], zx;
        rb_road_height(&r, xm, 0.0, NULL, &zx, NULL);
        double fd = (road_z(&r, xm + 1e-6, 0) - road_z(&r, xm - 1e-6, 0)) / 2e-6;
        assert_near(zx, fd, 1e-5 * fmax(1.0, scale / 100));
    }
    /* Held constant beyond the ends. */
    double z, zx;
    rb_road_height(&r, x[0] - 1.0, 0.0, &z, &zx, NULL);
    assert_near(z, z0 + y[0], 0.0);
    assert_near(zx, 0.0, 0.0);
    rb_road_height(&r, x[n - 1] + 7.0, 0.0, &z, &zx, NULL);
    assert_near(z, z0 + y[n - 1], 0.0);
    assert_near(zx, 0.0, 0.0);
    rb_road_free(&r);
}

static void test_profile_pchip(void **state)
{
    (void)state;
    check_profile(WAVY_X, WAVY_Y, 5, WAVY_REF, 4, 0.0);
    check_profile(WAVY_X, WAVY_Y, 5, WAVY_REF, 4, -0.4904);
    check_profile(MONO_X, MONO_Y, 6, MONO_REF, 5, 0.0);
}

static void test_profile_special_cases(void **state)
{
    (void)state;
    rb_road r;
    rb_road_init(&r, 0.0);
    /* Collinear points: every PCHIP slope equals the line's, so the line is reproduced (a few
     * roundings on values <= 0.3: 1e-16). */
    const double lx[] = {0.0, 1.0, 2.5, 4.0}, lz[] = {0.0, 0.02, 0.05, 0.08};
    assert_int_equal(rb_road_set_profile(&r, 4, lx, lz), 0);
    for (int i = 0; i <= 40; i++) {
        double x = 0.1 * i, z, zx;
        rb_road_height(&r, x, 0.0, &z, &zx, NULL);
        assert_near(z, 0.02 * x, 1e-16);
        if (x > 0.0 && x < 4.0) assert_near(zx, 0.02, 1e-15);
    }
    /* Two points: the straight segment. */
    const double tx[] = {1.0, 3.0}, tz[] = {0.0, 0.1};
    assert_int_equal(rb_road_set_profile(&r, 2, tx, tz), 0);
    assert_near(road_z(&r, 2.5, 0.0), 0.075, 1e-16);
    /* One point: a constant; profile + bumps + z0 add. */
    const double ox[] = {5.0}, oz[] = {0.03};
    assert_int_equal(rb_road_set_profile(&r, 1, ox, oz), 0);
    r.z0 = 0.5;
    rb_bump b = {.shape = RB_BUMP_ONE_MINUS_COS, .x0 = 0.0, .length = 1.0, .height = 0.1};
    assert_int_equal(rb_road_add_bump(&r, &b), 0);
    assert_near(road_z(&r, 0.5, 0.0), 0.5 + 0.03 + 0.1, 1e-15);
    assert_near(road_z(&r, -3.0, 0.0), 0.53, 1e-16);
    assert_int_equal(rb_road_set_profile(&r, 0, NULL, NULL), 0);
    assert_near(road_z(&r, -3.0, 0.0), 0.5, 0.0);
    rb_road_free(&r);
}

static void test_road_check(void **state)
{
    (void)state;
    char msg[128];
    rb_road r;
    rb_road_init(&r, 0.0);
    assert_int_equal(rb_road_check(&r, msg, sizeof msg), 0);
    const double bx[] = {0.0, 1.0, 1.0}, bz[] = {0.0, 0.1, 0.2};
    assert_int_equal(rb_road_set_profile(&r, 3, bx, bz), 0);
    assert_int_equal(rb_road_check(&r, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "strictly increasing"));
    assert_int_equal(rb_road_set_profile(&r, 0, NULL, NULL), 0);
    rb_bump b = {.shape = RB_BUMP_HALF_SINE, .x0 = 0.0, .length = 0.0, .height = 0.1};
    assert_int_equal(rb_road_add_bump(&r, &b), 0);
    assert_int_equal(rb_road_check(&r, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "length"));
    r.bump[0].length = 1.0;
    r.bump[0].shape = 7;
    assert_int_equal(rb_road_check(&r, msg, sizeof msg), -1);
    assert_non_null(strstr(msg, "got 7"));
    rb_road_free(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_one_minus_cos_height_and_slope),
        cmocka_unit_test(test_bump_zero_outside),
        cmocka_unit_test(test_half_sine),
        cmocka_unit_test(test_lateral_edge),
        cmocka_unit_test(test_overlapping_bumps_add),
        cmocka_unit_test(test_paper_layout),
        cmocka_unit_test(test_profile_pchip),
        cmocka_unit_test(test_profile_special_cases),
        cmocka_unit_test(test_road_check),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
