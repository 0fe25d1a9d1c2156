/* test_handling.c: the handling primitives (server/car/handling.c) and CI's quick subset of the
 * handling suite (issue 13 items 2 and 3).
 *
 *   test_handling                       the fits on synthetic signals, the test-file loader,
 *                                       and the quick subset on the ideal car, with the ideal
 *                                       car's measured values as hard limits
 *   test_handling VARIANT...            the quick subset's variant-independent assertions
 *                                       (straight-line stable to 160 km/h, straight with no
 *                                       input, lane changes settle, understeer sign and range)
 *                                       on those variants: ctest handling_quick_bushing runs
 *                                       it on bushing and compliant
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "rb_handling.h"
#include "rb_test_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
static const double d2r = M_PI / 180.0;

static void car_for(rb_hdl_car *c, const char *variant)
{
    rb_hdl_car_default(c, rbt_path("config/vehicles/paper_car.yaml"), variant);
}

static void fail_err(const rb_error *err)
{
    char buf[1200];
    fprintf(stderr, "%s\n", rb_error_str(err, buf, sizeof buf));
    fail();
}

/* ---- analysis on synthetic signals ---------------------------------------------------------- */

/* A line with a known slope: the fit is exact to roundoff; samples outside the range ignored. */
static void test_linfit(void **state)
{
    (void)state;
    double x[50], y[50], a, b, rms;
    for (int k = 0; k < 50; k++)
        x[k] = 0.1 * k, y[k] = x[k] < 4.0 ? 0.5 + 2.0 * x[k] : 100.0;
    assert_int_equal(rb_hdl_linfit(x, y, 50, 1.0, 3.95, &a, &b, &rms), 30);
    assert_true(fabs(b - 2.0) < 1e-12 && fabs(a - 0.5) < 1e-12 && rms < 1e-12);
}

/* A damped sine of known frequency and damping with an offset: recovered to 1e-4 relative (the
 * pattern search stops at steps of 1e-7; 1 ms samples of an exact model). */
static void test_fit_damped(void **state)
{
    (void)state;
    const double fn = 1.7, zeta = 0.23, wn = 2 * M_PI * fn, wd = wn * sqrt(1 - zeta * zeta);
    int n = 3000;
    double *t = malloc(sizeof(double) * n), *y = malloc(sizeof(double) * n), f, z;
    for (int k = 0; k < n; k++) {
        t[k] = 0.001 * k;
        y[k] = 0.03 + 0.01 * exp(-zeta * wn * t[k]) * cos(wd * t[k] + 0.4);
    }
    double res = rb_hdl_fit_damped(t, y, n, &f, &z);
    printf("damped-sine fit: f %.6f Hz (1.7), zeta %.6f (0.23), residual %.2e\n", f, z, res);
    assert_true(fabs(f - fn) < 1e-4 * fn && fabs(z - zeta) < 1e-4 * zeta && res < 1e-4);
    free(t), free(y);
}

/* Amplitude and phase of a sine with an offset and a drift, over two periods: exact to 1e-9. */
static void test_sine_fit(void **state)
{
    (void)state;
    double t[2000], y[2000], a, p;
    for (int k = 0; k < 2000; k++)
        t[k] = 3.0 + 0.001 * k, y[k] = 0.2 + 0.05 * t[k] + 1.5 * cos(2 * M_PI * 1.0 * t[k] - 0.7);
    rb_hdl_sine_fit(t, y, 2000, 1.0, &a, &p);
    assert_true(fabs(a - 1.5) < 1e-9 && fabs(p + 0.7) < 1e-9);
}

/* ---- test files ------------------------------------------------------------------------------ */

/* Every file of config/handling loads; a bad one names the line and column and the key. */
static void test_load(void **state)
{
    (void)state;
    static const char *files[] = {
        "straight_stability",    "constant_radius_100", "constant_speed_90", "step_steer_90",
        "frequency_response_90", "braking_100",         "braking_in_turn",   "ride"};
    rb_hdl_test t;
    rb_error err;
    for (int k = 0; k < 8; k++) {
        char rel[128];
        snprintf(rel, sizeof rel, "config/handling/%s.yaml", files[k]);
        if (rb_handling_load(rbt_path(rel), &t, &err)) fail_err(&err);
    }
    assert_int_equal(rb_handling_load(rbt_path("config/handling/step_steer_90.yaml"), &t, &err), 0);
    assert_int_equal(t.kind, RB_HDL_STEP_STEER);
    assert_true(fabs(t.speed - 25.0) < 1e-12 && fabs(t.amplitude - 15 * d2r) < 1e-15);
    assert_int_equal(t.ncrit, 2);
    assert_non_null(strstr(t.car.vehicle, "config/handling/../vehicles/paper_car.yaml"));
    static const struct {
        const char *file;
        int line, col;
        const char *msg;
    } bad[] = {
        {"tests/data/handling/bad_key.yaml", 6, 3, "unknown key 'radius' in a step_steer test"},
        {"tests/data/handling/bad_kind.yaml", 3, 9, "key 'test': expected one of"},
        {"tests/data/handling/bad_number.yaml", 5, 14, "key 'speed_kmh': expected a number"},
        {"tests/data/handling/bad_criterion.yaml", 7, 36, "criterion 'yaw_rate_overshoot'"},
        {"tests/data/handling/bad_brake.yaml", 6, 10, "the pedal is 0..1"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        assert_int_equal(rb_handling_load(rbt_path(bad[k].file), &t, &err), -1);
        char buf[1200];
        printf("%s\n", rb_error_str(&err, buf, sizeof buf));
        assert_int_equal(err.line, bad[k].line);
        assert_int_equal(err.col, bad[k].col);
        assert_non_null(strstr(err.msg, bad[k].msg));
    }
}

/* ---- the quick subset --------------------------------------------------------------------------
 */

static int is_ideal(void **state)
{
    return !strcmp((const char *)*state, "ideal");
}

/* Item 2: after a steering pulse (0.5 deg at the steering wheel for 0.2 s, as
 * config/handling/straight_stability.yaml) the yaw rate decays to zero at 60, 120, 160 km/h. The
 * ideal car: decay rate -5.16 .. -5.27 1/s measured from 60 to 160 km/h (-4.3 at 40; returns
 * to straight in about 1 s, issue 13); asserted below -2 1/s, a margin of 2x against the fit and
 * well away from 0 (a car near its critical speed). Every variant: decaying (sigma < 0) and the
 * yaw rate after 4 s below 1 % of the pulse's peak (no steady turn). */
static void test_pulse_decays(void **state)
{
    const char *variant = *state;
    rb_hdl_car car;
    car_for(&car, variant);
    const double V[3] = {60 / 3.6, 120 / 3.6, 160 / 3.6};
    for (int k = 0; k < 3; k++) {
        rb_hdl_pulse_result p;
        rb_error err;
        if (rb_hdl_pulse(&car, V[k], 0.5 * d2r, 0.2, 4.0, NULL, &p, &err)) fail_err(&err);
        printf("%s %.0f km/h: growth rate %+.3f 1/s, peak %.4f, end %.2e rad/s, mean of the last "
               "second %.2e rad/s\n",
               variant, V[k] * 3.6, p.sigma, p.r_peak, p.r_end, p.r_end_mean);
        assert_false(p.fault);
        assert_true(p.sigma < 0);
        assert_true(p.r_end < 0.01 * p.r_peak);
        assert_true(fabs(p.r_end_mean) < 0.01 * p.r_peak);
        if (is_ideal(state)) assert_true(p.sigma < -2.0);
    }
}

/* Item 2: with no input the car drives straight: 5 s at 120 km/h, the speed held. The model is
 * mirror-symmetric; only roundoff can start a turn. A stable car keeps it at roundoff level:
 * heading below 1e-6 rad and lateral drift below 1 mm (a car with a steady turn from roundoff
 * reaches 0.07 rad/s in seconds, issue 13). */
static void test_no_input_straight(void **state)
{
    const char *variant = *state;
    rb_hdl_car car;
    car_for(&car, variant);
    rb_hdl_session s;
    rb_error err;
    if (rb_hdl_open(&s, &car, 120 / 3.6, &err)) fail_err(&err);
    double y0 = s.sig.y, yaw0 = s.sig.yaw, rmax = 0;
    for (int k = 0; k < 5000; k++) {
        assert_int_equal(rb_hdl_tick(&s, 0, 0, 0), 0);
        rmax = fmax(rmax, fabs(s.sig.r));
    }
    printf("%s, no input 5 s at 120 km/h: lateral %.2e m, heading %.2e rad, max yaw rate %.2e "
           "rad/s, speed %.3f m/s\n",
           variant, s.sig.y - y0, s.sig.yaw - yaw0, rmax, s.sig.V);
    assert_true(fabs(s.sig.y - y0) < 1e-3);
    assert_true(fabs(s.sig.yaw - yaw0) < 1e-6);
    /* the PI holds 33.3 m/s to 1 %: the speed hold itself works */
    assert_true(fabs(s.sig.V - 120 / 3.6) < 0.01 * 120 / 3.6);
    rb_hdl_close(&s);
}

/* Item 2: after each of the paper's lane changes the yaw rate is below 0.005 rad/s within 3 s
 * of the steering returning to zero (run 5 s past it, the speed held by the PI). */
static void test_lane_changes_settle(void **state)
{
    const char *variant = *state;
    rb_hdl_car car;
    car_for(&car, variant);
    static const char *sc[3] = {"lane_change_60", "lane_change_90", "lane_change_120"};
    for (int k = 0; k < 3; k++) {
        char rel[128];
        snprintf(rel, sizeof rel, "config/scenarios/%s.yaml", sc[k]);
        rb_hdl_settle_result r;
        rb_error err;
        if (rb_hdl_scenario_steer(&car, rbt_path(rel), 5.0, NULL, &r, &err)) fail_err(&err);
        printf("%s %s: steering zero from %.2f s, yaw rate peak %.4f, below 0.005 rad/s %.3f s "
               "later, last second max %.2e rad/s, end y %.3f m, speed %.2f -> %.2f m/s\n",
               variant, sc[k], r.t_zero, r.r_peak, r.t_below, r.r_settled, r.y_end, r.speed0,
               r.speed_end);
        assert_true(r.t_zero > 1.0);   /* the history was read: M2's steering ends at 1.3 s */
        assert_true(r.r_peak > 0.05);  /* and the car did change lane */
        assert_true(r.t_below <= 3.0); /* issue 13 item 2 */
        assert_true(r.r_settled < 0.005);
        if (is_ideal(state)) assert_true(r.t_below < 1.5); /* "about 1 s" (issue 13) */
    }
}

/* Item 3, CI's understeer check: ISO 4138 constant speed (90 km/h, steering ramp 2 deg/s),
 * gradients over 1-4 m/s^2. Every variant: understeer (K > 0 at the road wheel) and below the
 * 4 deg/g upper end of a family car (docs/handling.md). The ideal car, hard: road-wheel K
 * 0.408 deg/g here and 0.445 on the 100 m constant radius (issue 13: 0.39-0.44), asserted
 * within 0.35-0.50; steering wheel 6.04 (issue: 6.5 on the constant radius), 5.5-7.2; roll
 * gradient 2.335 (issue: 2.3-2.4), 2.25-2.45; the kinematic ratio 15.20 (issue: 15.13), within
 * 1 %; no compliance in the ideal car: front and rear steer gradients below 0.05 deg/g. */
static void test_understeer(void **state)
{
    const char *variant = *state;
    rb_hdl_car car;
    car_for(&car, variant);
    rb_hdl_steady_result s;
    rb_error err;
    if (rb_hdl_constant_speed(&car, 25.0, 2 * d2r, M_PI, 5.0, 1.0, 4.0, &s, &err)) fail_err(&err);
    printf("%s constant speed 90 km/h: K %+.3f deg/g road wheel, %+.3f steering wheel (ratio "
           "%.3f), roll %.3f deg/g, sideslip %+.3f deg/g, compliance steer front %+.3f rear %+.3f "
           "deg/g, %d samples, %s\n",
           variant, s.K_rw, s.K_sw, s.ratio0, s.roll_gradient, s.beta_gradient,
           s.front_compliance_steer, s.rear_compliance_steer, s.nfit, s.stop_reason);
    assert_true(s.nfit > 50); /* 1-4 m/s^2 at ~0.25 m/s^2 per s, a sample every 0.05 s */
    assert_true(s.K_rw > 0.0 && s.K_rw < 4.0);
    if (is_ideal(state)) {
        assert_true(s.K_rw > 0.35 && s.K_rw < 0.50);
        assert_true(s.K_sw > 5.5 && s.K_sw < 7.2);
        assert_true(s.roll_gradient > 2.25 && s.roll_gradient < 2.45);
        assert_true(fabs(s.ratio0 - 15.13) < 0.01 * 15.13);
        assert_true(fabs(s.front_compliance_steer) < 0.05);
        assert_true(fabs(s.rear_compliance_steer) < 0.05);
    }
    rb_hdl_steady_free(&s);
}

/* Item 3: ISO 4138 constant radius on the ideal car, the path follower in the loop: 100 m,
 * 30 km/h rising at 0.2 m/s^2 (config/handling/constant_radius_100.yaml) to 4.5 m/s^2. The
 * driver holds the circle within 0.2 m (measured 0.20; asserted 0.5 m, a tenth of a lane);
 * road-wheel K 0.445 deg/g (issue 13: 0.39-0.44; 0.446 at 0.1 m/s^2, so the ramp is slow
 * enough; 0.489 at 0.4 m/s^2), asserted within 0.40-0.50; steering wheel 6.66 (issue: 6.5),
 * within 6.0-7.3; roll 2.38 (issue: 2.3-2.4), within 2.25-2.50. */
static void test_constant_radius(void **state)
{
    (void)state;
    rb_hdl_car car;
    car_for(&car, "ideal");
    rb_hdl_steady_result s;
    rb_error err;
    if (rb_hdl_constant_radius(&car, 100, 30 / 3.6, 150 / 3.6, 0.2, 4.5, 1.0, 4.0, &s, &err))
        fail_err(&err);
    printf("ideal constant radius 100 m: K %+.3f deg/g road wheel, %+.3f steering wheel, roll "
           "%.3f deg/g, sideslip %+.3f deg/g, path error max %.3f m, %d samples, %s\n",
           s.K_rw, s.K_sw, s.roll_gradient, s.beta_gradient, s.path_error_max, s.nfit,
           s.stop_reason);
    assert_string_equal(s.stop_reason, "lateral acceleration limit reached");
    assert_true(s.nfit > 500); /* 1-4 m/s^2 over ~55 s, a sample every 0.05 s */
    assert_true(s.path_error_max < 0.5);
    assert_true(s.K_rw > 0.40 && s.K_rw < 0.50);
    assert_true(s.K_sw > 6.0 && s.K_sw < 7.3);
    assert_true(s.roll_gradient > 2.25 && s.roll_gradient < 2.50);
    rb_hdl_steady_free(&s);
}

/* Item 3: ISO 7401 step steer at 90 km/h to 4 m/s^2 on the ideal car: 90 % of the yaw rate
 * 0.156 s after the 50 % steering point, 1.3 % overshoot; asserted to +-10 ms (ten ticks) and
 * +-1 point. (Issue 13 measured 0.145 s and 5 %: the road wheels then lagged the rack by 15-20
 * ms and overshot it, a Baumgarte artefact of the steering ramp's rate step, which the velocity
 * projection of rb_kkt_drive_rates_changed removed in issue 18.) Steady lateral acceleration
 * within 1 % of the target after the one rescaling (the response is slightly non-linear). */
static void test_step_steer(void **state)
{
    (void)state;
    rb_hdl_car car;
    car_for(&car, "ideal");
    rb_hdl_step_result s;
    rb_error err;
    if (rb_hdl_step_steer(&car, 25.0, 15 * d2r, 0.1, 3.0, 4.0, NULL, &s, &err)) fail_err(&err);
    printf("ideal step steer: %.2f deg, ay %.3f, 90 %% in %.4f s, peak %.4f s, overshoot %.2f %%, "
           "gain %.4f 1/s\n",
           s.sw / d2r, s.ay_ss, s.t_response, s.t_peak, 100 * s.overshoot, s.yaw_gain);
    assert_true(fabs(s.ay_ss - 4.0) < 0.04);
    assert_true(fabs(s.t_response - 0.156) < 0.010);
    assert_true(fabs(s.overshoot - 0.013) < 0.01);
    assert_true(s.t_peak > s.t_response);
}

int main(int argc, char **argv)
{
    if (argc > 1) { /* the variant-independent assertions on the variants named */
        int failed = 0;
        for (int a = 1; a < argc; a++) {
            const struct CMUnitTest tests[] = {
                cmocka_unit_test_prestate(test_no_input_straight, argv[a]),
                cmocka_unit_test_prestate(test_pulse_decays, argv[a]),
                cmocka_unit_test_prestate(test_lane_changes_settle, argv[a]),
                cmocka_unit_test_prestate(test_understeer, argv[a]),
            };
            failed += cmocka_run_group_tests_name(argv[a], tests, NULL, NULL);
        }
        return failed;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linfit),
        cmocka_unit_test(test_fit_damped),
        cmocka_unit_test(test_sine_fit),
        cmocka_unit_test(test_load),
        cmocka_unit_test_prestate(test_no_input_straight, "ideal"),
        cmocka_unit_test_prestate(test_pulse_decays, "ideal"),
        cmocka_unit_test_prestate(test_lane_changes_settle, "ideal"),
        cmocka_unit_test_prestate(test_understeer, "ideal"),
        cmocka_unit_test(test_constant_radius),
        cmocka_unit_test(test_step_steer),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
