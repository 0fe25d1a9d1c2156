/* test_motion.c: the motion-cue outputs (rb.h rb_point_motion_eval, rb_car.h rb_car_motion_eval;
 * MOTION_CUE, docs/motion.md).
 *
 *   free body     a spinning body in free fall: the specific force at a point off its centre of
 *                 mass is the centripetal acceleration alone, -w^2 rho (gravity cancels: an
 *                 accelerometer in free fall reads no gravity), to 1e-12
 *   car at rest   the paper's car settled at 90 km/h: travel exactly 0 at the start, the
 *                 specific force at the driver's head about (0, 0, g) (the car cruises)
 *   lane change   over the paper's 90 km/h lane change (ideal variant): the reference point's
 *                 acceleration against the finite difference of its velocity over each tick
 *                 (the mean of the two ends; a second-order difference, the error is the third
 *                 derivative times dt^2: 0.05 m/s^2 covers it, where dropping the alpha x r term
 *                 alone would miss by ~1 m/s^2), the front steer angles against
 *                 the tires' headings (the same angle by another construction: 2e-3 rad, the
 *                 camber's share), each wheel's spin angle advancing by its spin rate times dt
 *                 (the chassis' pitch rate makes the difference: 2e-3 rad), and the outer
 *                 wheels in bump when the car turns (roll) */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rb_car.h"
#include "rb_internal.h" /* rb_kkt_projections: the drive impulses, white-box */
#include "rb_math.h"
#include "rb_test_util.h"

static void test_free_body(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    v3_set(s->gravity, 0.0, 0.0, -9.81);
    rb_body *b = rbt_body(s, "spinner", 2.0, 0.5, 0.5, 0.8, 1.0, 2.0, 3.0);
    v3_set(b->v0, 3.0, 0.0, 1.0);
    v3_set(b->w0, 0.0, 0.0, 4.0); /* about a principal axis: no angular acceleration */
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    rbt_rk4(m, d, 0.001, 50); /* somewhere along the way: turned by 0.2 rad */
    assert_int_equal(rb_rhs(m, d, d->t, d->y, d->ydot), 0);
    const double rho[3] = {0.5, -0.3, 0.2};
    rb_point_motion pm;
    rb_point_motion_eval(m, d, 0, rho, &pm);
    /* the point turns about the body's z with the body: a = g - w^2 (rho_x, rho_y, 0) */
    const double w = 4.0;
    double want_b[3] = {-w * w * rho[0], -w * w * rho[1], 0.0};
    print_message("free body: specific force %.6f %.6f %.6f m/s^2 (want %.6f %.6f 0)\n",
                  pm.specific_force_b[0], pm.specific_force_b[1], pm.specific_force_b[2], want_b[0],
                  want_b[1]);
    assert_vec_near(pm.specific_force_b, want_b, 1e-12);
    /* the world acceleration holds gravity */
    double R[9];
    memcpy(R, d->R, sizeof R);
    double aw[3];
    m3_mulv(aw, R, want_b);
    aw[2] -= 9.81;
    assert_vec_near(pm.acc, aw, 1e-12);
    /* position and velocity of the point: r + R rho, v + w x (R rho) */
    double arm[3], x[3], v[3];
    m3_mulv(arm, R, rho);
    v3_add(x, d->y, arm);
    v3_cross(v, d->omega, arm);
    v3_add(v, v, d->y + m->nq);
    assert_vec_near(pm.pos, x, 1e-12);
    assert_vec_near(pm.vel, v, 1e-12);
    rb_data_free(d);
    rb_model_free(m);
}

static const double HEAD[3] = {-0.45, 0.37, 0.65}; /* MC1, docs/motion.md */

static void test_car(void **state)
{
    (void)state;
    rb_run r;
    rb_error err;
    char buf[1200];
    rb_run_opts o = rb_run_opts_default();
    o.variant = "ideal";
    if (rb_run_open(&r, rbt_path("config/scenarios/lane_change_90.yaml"), &o, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        fail();
    }
    const rb_model *m = r.m;
    rb_data *d = r.d;
    rb_car_motion mo, prev;
    rb_car_out co;
    rb_car_motion_eval(m, &r.car, d, HEAD, &mo);
    for (int k = 0; k < 4; k++)
        assert_true(mo.susp_travel[k] == 0.0);
    const double g_up[3] = {0, 0, 9.81};
    print_message("settled at 90 km/h: specific force at the head %.3f %.3f %.3f m/s^2\n",
                  mo.p.specific_force_b[0], mo.p.specific_force_b[1], mo.p.specific_force_b[2]);
    assert_vec_near(mo.p.specific_force_b, g_up, 0.3);
    const double dt = m->integ.dt;
    const int n = (int)lround(r.sc.duration / dt);
    double e_acc = 0, e_steer = 0, e_spin = 0, ay_max = 0, roll_travel = 0;
    int compared = 0, quiet_from = 10;
    double rate_last = 0.0;
    for (int k = 0; k < n; k++) {
        prev = mo;
        double spin0[4];
        rb_car_outputs(m, &r.car, d, &co);
        memcpy(spin0, co.wheel_spin, sizeof spin0);
        const long np = rb_kkt_projections(d);
        rb_run_apply_inputs(&r);
        /* a new steering rate moves the bodies' velocities at once (the tie rods' drive,
         * rb_kkt_drive_rates_changed): dv/dt then holds that impulse, which no acceleration
         * carries; such ticks (one in ten: the input CSV's 10 ms rows) are not compared */
        const int impulse = rb_kkt_projections(d) != np;
        /* and a kink of the steering ramp (its start and end, 2.27 rad/s at the wheel) is a
         * tire transient as fast as the first ticks': 10 ticks are left out after it too */
        const double rate = d->input_rate[r.car.steer];
        if (fabs(rate - rate_last) > 0.5) quiet_from = k + 10;
        rate_last = rate;
        assert_int_equal(rb_step(m, d, dt, 0), 0);
        rb_car_motion_eval(m, &r.car, d, HEAD, &mo);
        rb_car_outputs(m, &r.car, d, &co);
        for (int i = 0; i < 3; i++) {
            double fd = (mo.p.vel[i] - prev.p.vel[i]) / dt,
                   mean = 0.5 * (mo.p.acc[i] + prev.p.acc[i]);
            /* from 10 ms on: the first ticks carry the step from the settling's speed hold to
             * the scenario's drive torque, a tire transient faster than the difference sees
             * (0.12 m/s^2 at tick 0, 0.02 at tick 10) */
            if (k >= quiet_from && !impulse) e_acc = fmax(e_acc, fabs(fd - mean));
        }
        compared += k >= quiet_from && !impulse;
        for (int w = 0; w < 2; w++)
            e_steer = fmax(e_steer, fabs(mo.steer_angle[w] - co.road_wheel_angle[w]));
        for (int w = 0; w < 4; w++) {
            double adv = remainder(mo.wheel_angle[w] - prev.wheel_angle[w], 2 * M_PI);
            e_spin = fmax(e_spin, fabs(adv - 0.5 * (spin0[w] + co.wheel_spin[w]) * dt));
        }
        /* turning left (a_y > 0) the body rolls right: the right wheels (FR, 1) in bump */
        double ay = co.acc_b[1];
        if (fabs(ay) > fabs(ay_max))
            ay_max = ay, roll_travel = mo.susp_travel[1] - mo.susp_travel[0];
    }
    print_message(
        "lane change (%d ticks): |a - dv/dt| %.2e m/s^2, |steer - tire heading| %.2e "
        "rad, |spin angle - spin dt| %.2e rad; at a_y %.2f m/s^2 FR - FL travel %.1f mm\n",
        n, e_acc, e_steer, e_spin, ay_max, 1e3 * roll_travel);
    print_message("  accelerations compared on %d of %d ticks\n", compared, n);
    assert_true(compared > n / 2);
    assert_below(e_acc, 0.05);
    assert_below(e_steer, 2e-3);
    assert_below(e_spin, 2e-3);
    assert_true(fabs(ay_max) > 3.0);
    assert_true(roll_travel * ay_max > 0);
    assert_true(fabs(roll_travel) > 5e-3); /* a few degrees of roll over a 1.4 m track */
    rb_run_close(&r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_free_body),
                                       cmocka_unit_test(test_car)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
