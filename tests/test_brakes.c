/* test_brakes.c: the brake system (server/vehicle/rb_brakes.h) alone and in the car
 * (config/scenarios/braking_100_abs.yaml, config/vehicles/family_car_brakes.yaml; docs/vehicle.md
 * "Brakes"): pedal to pressure to torque, the proportioning valve and the lag; ABS from 100 km/h
 * (no wheel locked longer than 0.1 s, stopping distance no longer than with locked wheels); the
 * ABS switch; ESC's reference and wheel choice. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "rb.h"
#include "rb_brakes.h"
#include "rb_car.h"
#include "rb_test_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define SCEN   "config/scenarios/braking_100_abs.yaml"
#define BRFILE "config/vehicles/family_car_brakes.yaml"

static void load(rb_brake_params *p)
{
    rb_error err;
    char buf[600];
    if (rb_brakes_load(rbt_path(BRFILE), p, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        fail();
    }
}

/* Pedal 0.5: 50 bar in the master cylinder and the front circuit, 30 + 0.3 x 20 = 36 bar at the
 * rear (the valve's knee at 30 bar); torques 2 mu A r p: 21.07 and 7.26 N m/bar; the wheel
 * pressure reaches 1 - 1/e of a step in one time constant (40 ms). */
static void test_hydraulics(void **state)
{
    (void)state;
    rb_brake_params p;
    load(&p);
    const double pi = 3.14159265358979323846, A_f = pi * 0.25 * 0.054 * 0.054,
                 A_r = pi * 0.25 * 0.034 * 0.034;
    assert_near(p.gain[0], 2 * 0.4 * A_f * 0.115, 1e-15);
    assert_near(p.gain[1], 2 * 0.4 * A_r * 0.100, 1e-15);
    assert_near(p.gain[0] * 1e5, 21.07, 0.01);
    assert_near(p.gain[1] * 1e5, 7.26, 0.01);
    assert_near(rb_brake_circuit(&p, 0, 50e5), 50e5, 0);
    assert_near(rb_brake_circuit(&p, 2, 50e5), 36e5, 1e-6);
    assert_near(rb_brake_circuit(&p, 3, 20e5), 20e5, 0);
    rb_brake_state s;
    rb_brake_reset(&p, &s);
    rb_brake_input in = {0.5, {50, 50, 50, 50}, 50 * 0.29, 0, 0, 0.29, 0, {0, 0, 0, 0}};
    for (int k = 0; k < 40; k++)
        rb_brake_step(&p, &s, &in, 1e-3);
    assert_near(s.p[0], 50e5 * (1 - exp(-1.0)), 1e-3);
    for (int k = 0; k < 1000; k++)
        rb_brake_step(&p, &s, &in, 1e-3);
    printf("pedal 0.5: front %.1f bar %.1f N m, rear %.1f bar %.1f N m\n", s.p[0] / 1e5,
           s.torque[0], s.p[2] / 1e5, s.torque[2]);
    assert_near(s.torque[0], 50e5 * p.gain[0], 1e-6);
    assert_near(s.torque[2], 36e5 * p.gain[1], 1e-6);
    assert_int_equal(s.abs_active, 0);
    /* a locking wheel (slip 0.5): ABS dumps it, the others keep the pressure */
    in.w[1] = 25;
    rb_brake_step(&p, &s, &in, 1e-3);
    assert_true(s.p[1] < s.p[0] - 1e5);
    assert_int_equal(s.abs_active, 1 << 1);
    /* switched off: the wheel gets the circuit's pressure whatever its slip */
    s.abs_on = 0;
    for (int k = 0; k < 500; k++)
        rb_brake_step(&p, &s, &in, 1e-3);
    assert_near(s.p[1], 50e5, 1.0);
    assert_int_equal(s.abs_active, 0);
}

/* A full stop from 100 km/h, brake from t = 0, on a road of friction mu: distance (m), the
 * longest time any wheel was locked (spin below 1 rad/s while the car moves faster than
 * 1 m/s), ABS active ticks, and the reference-speed estimate's largest and mean absolute error
 * against the chassis's forward speed while ABS works (above its 1 m/s) */
typedef struct stop_out {
    double dist, lock_max, ref_max, ref_mean, t_max, v_at_max;
    int nabs;
} stop_out;

static stop_out stop(int abs_on, int ref_source, double mu)
{
    rb_run r;
    stop_out o = {0, 0, 0, 0, 0, 0, 0};
    rbt_run_open(&r, SCEN, NULL);
    assert_true(r.br_on);
    rb_run_set_abs_esc(&r, abs_on, -1);
    r.br.ref_source = ref_source;
    r.m->road.mu_scale = mu;
    int c = r.car.chassis, n = 0;
    double x0 = r.d->y[7 * c], dt = r.m->integ.dt, locked[4] = {0, 0, 0, 0};
    for (int k = 0; k < 12000; k++) {
        double vx0 = r.d->y[r.m->nq + 6 * c]; /* the speed the ECU estimates at this tick */
        rbt_run_tick(&r, 0, 0, 1.0);
        if (vx0 > 1.0) {
            double e = fabs(r.brs.v_ref - vx0);
            if (e > o.ref_max) o.t_max = k * dt, o.v_at_max = vx0;
            o.ref_max = fmax(o.ref_max, e), o.ref_mean += e, n++;
        }
        double vx = r.d->y[r.m->nq + 6 * c];
        if (r.brs.abs_active) o.nabs++;
        for (int q = 0; q < 4; q++) {
            double w = r.d->y[r.m->nq + 6 * r.car.wheel[q] + 4];
            locked[q] = (fabs(w) < 1.0 && vx > 1.0) ? locked[q] + dt : 0;
            if (locked[q] > o.lock_max) o.lock_max = locked[q];
        }
        if (vx < 0.05) break;
    }
    o.ref_mean /= n > 0 ? n : 1;
    o.dist = r.d->y[7 * c] - x0;
    rb_run_close(&r);
    return o;
}

/* ABS from 100 km/h on mu = 1 (the criterion): no wheel locked longer than 0.1 s, a
 * stopping distance no longer than the locked wheels' (ABS off). ABS works from its own
 * reference-speed estimate (the wheel speeds and the accelerometer); the estimate tracks the
 * chassis speed within 0.3 m/s at worst and 0.1 m/s on average (measured 0.207 and 0.065; the
 * wheels run at 8-15 % slip, 1-4 m/s below the car, while modulated: a reference that followed
 * the fastest wheel alone would be off by that much). With the true chassis speed as the
 * reference the stop is within 0.5 m of the estimate's (42.64 against 42.68 m). On mu = 0.3
 * the same holds, the estimate within 0.4 m/s (measured 0.311). */
static void test_abs_stop(void **state)
{
    (void)state;
    stop_out a = stop(1, RB_BRAKE_REF_ESTIMATE, 1.0), l = stop(0, RB_BRAKE_REF_ESTIMATE, 1.0);
    stop_out t = stop(1, RB_BRAKE_REF_CHASSIS, 1.0);
    printf("100 km/h to rest, mu 1: ABS %.2f m (longest lock %.3f s, %d ticks modulating; "
           "reference speed off by %.3f m/s at worst, %.3f m/s on average); with the chassis "
           "speed as the reference %.2f m; ABS off %.2f m (longest lock %.3f s)\n",
           a.dist, a.lock_max, a.nabs, a.ref_max, a.ref_mean, t.dist, l.dist, l.lock_max);
    assert_true(l.lock_max > 1.0); /* the reference really locks */
    assert_int_equal(l.nabs, 0);
    assert_true(a.lock_max <= 0.1);
    assert_true(a.nabs > 500);
    assert_true(a.dist <= l.dist);
    assert_true(a.ref_max < 0.3 && a.ref_mean < 0.1);
    assert_near(a.dist, t.dist, 0.5);
    stop_out ai = stop(1, RB_BRAKE_REF_ESTIMATE, 0.3), li = stop(0, RB_BRAKE_REF_ESTIMATE, 0.3);
    printf("mu 0.3: ABS %.2f m (longest lock %.3f s; reference off by %.3f m/s at worst (t %.3f s, "
           "%.2f m/s), %.3f on average); ABS off %.2f m\n",
           ai.dist, ai.lock_max, ai.ref_max, ai.t_max, ai.v_at_max, ai.ref_mean, li.dist);
    assert_true(ai.lock_max <= 0.1);
    assert_true(ai.dist <= li.dist);
    assert_true(ai.ref_max < 0.4);
}

/* The reference-speed estimator alone (B9): (1) a steady left turn, 20 m/s and 0.5 rad/s, each
 * wheel rolling at its own ground speed v - r y_k: moved to the centre of mass they agree and
 * the estimate is 20 m/s exactly. (2) All four wheels locked at 20 m/s under 3 m/s^2 of
 * deceleration: the estimate follows the accelerometer, pulled towards the wheels only with
 * ref_down_time and at most ref_down_rate (0.5 m/s^2), to rounding; after 0.1 s it is within
 * 0.06 m/s of the truth 19.7 while the wheels say 0. (3) Braked, one wheel faster than the
 * prediction: the estimate jumps to it (a braked wheel cannot run faster than the car). */
static void test_ref_unit(void **state)
{
    (void)state;
    rb_brake_params p;
    load(&p);
    rb_brake_state s;
    rb_brake_reset(&p, &s);
    const double v = 20, yaw = 0.5, R = 0.29, y[4] = {0.70, -0.70, 0.69, -0.69};
    rb_brake_input in = {0, {0, 0, 0, 0}, v, yaw, 0, R, 0, {y[0], y[1], y[2], y[3]}};
    for (int k = 0; k < 4; k++)
        in.w[k] = (v - yaw * y[k]) / R;
    for (int n = 0; n < 10; n++)
        rb_brake_step(&p, &s, &in, 1e-3);
    assert_near(s.v_ref, v, 1e-12);
    for (int k = 0; k < 4; k++)
        assert_near(s.slip[k], 0.0, 1e-12);
    /* (2) locked wheels */
    rb_brake_reset(&p, &s);
    s.have_ref = 1, s.v_ref = v;
    rb_brake_input lk = {1.0, {0, 0, 0, 0}, v, 0, 0, R, -3.0, {y[0], y[1], y[2], y[3]}};
    const double dt = 1e-3, g = dt / (p.ref_down_time + dt);
    double expect = v;
    for (int n = 0; n < 100; n++) {
        rb_brake_step(&p, &s, &lk, dt);
        double pred = expect - 3.0 * dt;
        expect = pred + fmax(-pred * g, -p.ref_down_rate * dt);
    }
    printf("locked wheels, 0.1 s: reference %.4f m/s (truth 19.7, wheels 0)\n", s.v_ref);
    assert_near(s.v_ref, expect, 1e-9);
    assert_near(s.v_ref, 19.7, 0.06);
    /* (3) one wheel recovers above the prediction */
    lk.w[2] = 19.68 / R; /* above the prediction 19.647 */
    rb_brake_step(&p, &s, &lk, dt);
    assert_near(s.v_ref, 19.68, 1e-12);
}

/* ESC's reference: v delta / (L (1 + K v^2)), limited to mu g / v; the wheel it brakes */
static void test_esc_unit(void **state)
{
    (void)state;
    rb_brake_params p;
    load(&p);
    rb_brake_state s;
    rb_brake_reset(&p, &s);
    double v = 20, steer = 0.8; /* a left turn */
    rb_brake_input in = {
        0, {v / 0.29, v / 0.29, v / 0.29, v / 0.29}, v, 0, steer, 0.29, 0, {0, 0, 0, 0}};
    rb_brake_step(&p, &s, &in, 1e-3);
    double ref = v * (steer / 16) / (2.47 * (1 + 0.0025 * v * v));
    assert_near(s.yaw_ref, ref, 1e-12);
    assert_int_equal(s.esc_active, 1 << 2); /* no yaw in a left turn: understeer, inner rear */
    (void)ref;
}

/* Bad brake files are refused at file:line:col with the section named */
static void test_bad_yaml(void **state)
{
    (void)state;
    FILE *f = fopen(rbt_path(BRFILE), "r");
    assert_non_null(f);
    static char good[8192], text[8300];
    size_t n = fread(good, 1, sizeof good - 1, f);
    fclose(f);
    good[n] = 0;
    static const struct {
        const char *from, *to, *want;
    } cases[] = {
        {"slip_rise: 0.08", "slip_rise: 0.2", ":22:16: brakes abs: key 'slip_rise': must be below"},
        {"pad_mu: 0.4", "pad_mu: 4", ":13:13: brakes front: key 'pad_mu'"},
        {"lag: 0.04", "lagg: 0.04", ":7:3: unknown key 'lagg' in brakes"},
        {"  esc:", "  esk:", ":26:3: unknown key 'esk' in brakes"},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        const char *at = strstr(good, cases[c].from);
        assert_non_null(at);
        snprintf(text, sizeof text, "%.*s%s%s", (int)(at - good), good, cases[c].to,
                 at + strlen(cases[c].from));
        char path[] = "/tmp/rb_br_XXXXXX";
        int fd = mkstemp(path);
        assert_true(fd >= 0);
        FILE *w = fdopen(fd, "w");
        fputs(text, w);
        fclose(w);
        rb_brake_params p;
        rb_error err;
        char buf[800];
        assert_int_equal(rb_brakes_load(path, &p, &err), -1);
        rb_error_str(&err, buf, sizeof buf);
        printf("%s\n", buf);
        assert_non_null(strstr(buf, path));
        assert_non_null(strstr(buf, cases[c].want));
        unlink(path);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hydraulics), cmocka_unit_test(test_abs_stop),
        cmocka_unit_test(test_ref_unit),   cmocka_unit_test(test_esc_unit),
        cmocka_unit_test(test_bad_yaml),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
