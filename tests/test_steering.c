/* test_steering.c: the steering system (server/vehicle/steering.c, server/car/steering_car.c;
 * issue 15) on config/vehicles/eps_car.yaml: the boost curves, the on-centre torque gradient and
 * the torque at 0.4 g against the published bands (docs/vehicle.md "Steering system"), the
 * assist's ratio, angle mode against torque mode, the rack force against the tie rods' loads,
 * and the section's errors with file:line:col. */
#define _DEFAULT_SOURCE /* mkstemps */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "rb_handling.h"
#include "rb_math.h"
#include "rb_steering.h"
#include "rb_test_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
static const double d2r = M_PI / 180.0, G = 9.81;

static void fail_err(const rb_error *err)
{
    char buf[1200];
    fprintf(stderr, "%s\n", rb_error_str(err, buf, sizeof buf));
    fail();
}

static void open_car(rb_hdl_session *s, const char *variant, double V)
{
    rb_hdl_car car;
    rb_error err;
    rb_hdl_car_default(&car, rbt_path("config/vehicles/eps_car.yaml"), variant);
    if (rb_hdl_open(s, &car, V, &err)) fail_err(&err);
    assert_true(s->run.steer.on && s->run.steer.live);
}

/* ---- the boost curves ---------------------------------------------------------------------- */

/* At the nodes the table's values, odd in the torque, linear between speeds, held beyond. */
static void test_boost_curve(void **state)
{
    (void)state;
    rb_steer_params p;
    rb_steer_params_default(&p);
    assert_string_equal(rb_steer_params_check(&p), "");
    assert_near(rb_steer_boost(&p, 3.0, 0.0), 18.0, 1e-12);
    assert_near(rb_steer_boost(&p, -3.0, 0.0), -18.0, 1e-12);
    assert_near(rb_steer_boost(&p, 2.5, 0.0), 13.0, 1e-12);
    /* halfway between 0 and 30 km/h at 4 N m: (30 + 19) / 2 */
    assert_near(rb_steer_boost(&p, 4.0, 0.5 * 8.33), 24.5, 1e-12);
    assert_near(rb_steer_boost(&p, 20.0, 100.0), 27.0, 1e-12);
    assert_near(rb_steer_boost(&p, 0.0, 10.0), 0.0, 0.0);
}

/* ---- a slow ramp at 100 km/h ----------------------------------------------------------------- */

typedef struct ramp_rec {
    int n;
    double ay[1000], thw[1000], ttb[1000], assist[1000], force[1000], x[1000];
} ramp_rec;

/* Hand wheel from 0 at rate (rad/s) for dur seconds at 100 km/h, every 10 ms recorded. Quasi-
 * steady: at 2 deg/s the lateral acceleration rises 0.06 g/s, against the car's yaw response
 * time of about 0.15 s (lane_change_90): a lag of 0.01 g. */
static void ramp_variant(const char *variant, int assist_on, double rate, double dur, ramp_rec *r)
{
    rb_hdl_session s;
    open_car(&s, variant, 100 / 3.6);
    s.run.steer.p.assist_on = assist_on;
    double dt = s.run.m->integ.dt;
    int n = (int)lround(dur / dt);
    r->n = 0;
    for (int k = 0; k < n; k++) {
        assert_int_equal(rb_hdl_tick(&s, rate * k * dt, rate, 0.0), 0);
        const rb_steer_out *o = &s.run.steer.out;
        if (k % 10 == 9 && r->n < 1000) {
            int i = r->n++;
            r->ay[i] = s.sig.ay / G, r->thw[i] = o->hw_torque, r->ttb[i] = o->tb_torque;
            r->assist[i] = o->assist_torque, r->force[i] = o->rack_force, r->x[i] = o->rack_pos;
        }
    }
    rb_hdl_close(&s);
}

static void ramp(int assist_on, double rate, double dur, ramp_rec *r)
{
    ramp_variant("bushing", assist_on, rate, dur, r);
}

/* y at x = x0 along a monotonic record (linear between samples) */
static double at(const double *x, const double *y, int n, double x0)
{
    for (int k = 1; k < n; k++)
        if ((x[k - 1] - x0) * (x[k] - x0) <= 0 && x[k] != x[k - 1])
            return y[k - 1] + (x0 - x[k - 1]) / (x[k] - x[k - 1]) * (y[k] - y[k - 1]);
    return NAN;
}

static ramp_rec rec_on, rec_off;

/* The on-centre torque gradient (least squares over 0.05-0.15 g) and the torque at 0.4 g in
 * the bands of docs/vehicle.md S12: 8-15 N m/g and 2-5 N m for a small car with EPS. */
static void test_torque_gradient(void **state)
{
    (void)state;
    ramp(1, 2.0 * d2r, 7.5, &rec_on);
    double a, b, rms;
    int used = rb_hdl_linfit(rec_on.ay, rec_on.thw, rec_on.n, 0.05, 0.15, &a, &b, &rms);
    double t04 = at(rec_on.ay, rec_on.thw, rec_on.n, 0.4);
    printf("on-centre gradient %.2f N m/g (%d samples, rms %.3f N m), %.2f N m at 0.4 g, rack "
           "force %.0f N at 0.4 g\n",
           b, used, rms, t04, at(rec_on.ay, rec_on.force, rec_on.n, 0.4));
    assert_true(used > 100);
    assert_true(b >= 8.0 && b <= 15.0);
    assert_true(t04 >= 2.0 && t04 <= 5.0);
}

/* Assist off: the driver carries the whole pinion torque. At the same rack force the torsion
 * bar carries T_tb + A(T_tb) of the assisted run (the boost ratio); the friction and damping
 * are the same at the same rack rate (the two ramps move the rack alike within 10 %). 3 %: the
 * assist's 5 ms lag and the rack's acceleration at a 10 ms sample. */
static void test_assist_ratio(void **state)
{
    (void)state;
    ramp(0, 2.0 * d2r, 7.5, &rec_off);
    const double F[] = {300.0, 600.0, 900.0};
    for (int k = 0; k < 3; k++) {
        double tb_on = at(rec_on.force, rec_on.ttb, rec_on.n, F[k]);
        double as_on = at(rec_on.force, rec_on.assist, rec_on.n, F[k]);
        double tb_off = at(rec_off.force, rec_off.ttb, rec_off.n, F[k]);
        double hw_on = at(rec_on.force, rec_on.thw, rec_on.n, F[k]);
        double hw_off = at(rec_off.force, rec_off.thw, rec_off.n, F[k]);
        printf("rack force %.0f N: torsion bar %.3f N m + assist %.3f (boost ratio %.2f), assist "
               "off %.3f N m; hand wheel %.3f vs %.3f N m\n",
               F[k], tb_on, as_on, (tb_on + as_on) / tb_on, tb_off, hw_on, hw_off);
        assert_true(as_on > 0.2 * tb_on); /* the assist is there */
        assert_near(tb_off, tb_on + as_on, 0.03 * tb_off);
        assert_true(hw_off > hw_on * 1.2);
    }
}

/* ---- angle mode against torque mode ------------------------------------------------------- */

/* A hand-wheel sine of 10 deg at 0.5 Hz at 100 km/h in angle mode, the driver's torque recorded;
 * the same torque then applied in torque mode: the same hand-wheel angle. The two differ by the
 * angle mode's hand-wheel acceleration (a backward difference of the tick rates, one tick late)
 * and the torque held per tick: O(dt) in the phase, 2 pi 0.5 Hz x 1 ms = 0.3 % of the amplitude
 * (measured 0.022 deg, 0.2 %); the limit is 0.5 % (0.05 deg). Before the torsion bar's damping
 * was counted once in the torque mode's hand wheel, the difference was 1.78 deg. */
static void test_angle_torque_modes(void **state)
{
    (void)state;
    enum { N = 3000 };
    double *T = malloc(sizeof(double) * N), *th = malloc(sizeof(double) * N);
    assert_non_null(T), assert_non_null(th);
    const double A = 10 * d2r, w = 2 * M_PI * 0.5;
    rb_hdl_session s;
    open_car(&s, "bushing", 100 / 3.6);
    double dt = s.run.m->integ.dt;
    for (int k = 0; k < N; k++) {
        double t = k * dt, sw = A * sin(w * t), sw1 = A * sin(w * (t + dt));
        assert_int_equal(rb_hdl_tick(&s, sw, (sw1 - sw) / dt, 0.0), 0);
        T[k] = s.run.steer.out.hw_torque, th[k] = s.run.steer.out.hw_angle;
    }
    rb_hdl_close(&s);
    open_car(&s, "bushing", 100 / 3.6);
    s.run.steer.p.mode = RB_STEER_TORQUE;
    memset(&s.run.steer.s, 0, sizeof s.run.steer.s);
    double emax = 0, tmax = 0;
    for (int k = 0; k < N; k++) {
        /* the torque the angle mode reported over tick k (it starts the tick's step) */
        rb_run_set_steer_torque(&s.run, T[k]);
        assert_int_equal(rb_hdl_tick(&s, 0.0, 0.0, 0.0), 0);
        double e = fabs(s.run.steer.out.hw_angle - th[k]);
        if (getenv("RB_STEER_TRACE") && k % 50 == 0)
            printf("t %.3f angle %.4f torque-mode %.4f deg, torque %.3f N m\n", k * dt, th[k] / d2r,
                   s.run.steer.out.hw_angle / d2r, T[k]);
        if (e > emax) emax = e, tmax = k * dt;
    }
    rb_hdl_close(&s);
    printf("torque mode against angle mode: max |angle difference| %.4f deg at t = %.3f s "
           "(amplitude 10 deg)\n",
           emax / d2r, tmax);
    assert_true(emax < 0.005 * A);
    free(T), free(th);
}

/* ---- the rack force ------------------------------------------------------------------------ */

/* The rack force (the tie rods' constraint reactions on the rack) against the rack's own
 * equation of motion from the engine's accelerations and applied forces: m a = F_tie + F_applied
 * along the rack axis (the translational joint's reaction is normal to it). At standstill with
 * the hand wheel turned 90 deg and held (the wheels' weight on the kingpin's caster and
 * inclination pushes back), and in a turn at 100 km/h. Agreement to 1e-6 relative: the two
 * come from one constraint solve (its regularisation is 1e-9 m/s^2, rb.h). */
static void check_rack(rb_hdl_session *s, const char *what, double min_force)
{
    const rb_car_steering *st = &s->run.steer;
    const rb_model *m = s->run.m;
    rb_data *d = s->run.d;
    rb_steer_rack rk;
    rb_car_steering_rack(m, st, d, &rk);
    double ax[3];
    m3_mulv(ax, d->R + 9 * st->chassis_body, st->axis);
    int b = st->rack_body;
    double ma = m->body[b].mass * v3_dot(d->acc + 6 * b, ax);
    double F_newton = ma - v3_dot(d->frc + 3 * b, ax);
    /* the torsion bar and the assist as the steering system holds them */
    double F_steer = st->out.tb_torque / st->p.ratio + st->out.pinion_extra;
    printf("%s: rack force %.2f N (reactions), %.2f N (m a - applied), steering side %.2f N, "
           "m a %.3f N\n",
           what, rk.force, F_newton, F_steer, ma);
    assert_true(fabs(rk.force) > min_force);
    assert_near(rk.force, F_newton, 1e-6 * fabs(rk.force) + 1e-6);
    /* the torsion bar and assist balance the tie rods but for the rack's friction (its 100 N
     * at most), damping and m a */
    double damp = st->p.c_rack * fabs(rk.v);
    assert_true(fabs(rk.force + F_steer - ma) <= st->p.fric_rack + damp + 1.0);
}

static void test_rack_force(void **state)
{
    (void)state;
    rb_hdl_session s;
    open_car(&s, "bushing", 0.0);
    s.speed_hold = 0;
    double dt = s.run.m->integ.dt, rate = 90 * d2r; /* 90 deg in 1 s, then held 1 s */
    for (int k = 0; k < 2000; k++) {
        double sw = k < 1000 ? rate * k * dt : 90 * d2r;
        assert_int_equal(rb_hdl_tick(&s, sw, k < 1000 ? rate : 0.0, 1.0), 0);
    }
    /* the paper car's kingpin geometry lifts the car little: about 10 N at the rack */
    check_rack(&s, "standstill, 90 deg", 5.0);
    /* statics: nothing moves, the rack's applied forces balance the tie rods */
    const rb_steer_out *o = &s.run.steer.out;
    double F_steer = o->tb_torque / s.run.steer.p.ratio + o->pinion_extra;
    printf("standstill: rack %.2f mm, rate %.2e m/s, tie rods %.2f N, torsion bar + assist "
           "%.2f N\n",
           1e3 * o->rack_pos, o->rack_vel, o->rack_force, F_steer);
    /* the friction holds what the two do not balance: |sum| <= its 100 N */
    assert_true(fabs(o->rack_force + F_steer) <= s.run.steer.p.fric_rack + 1.0);
    rb_hdl_close(&s);
    open_car(&s, "bushing", 100 / 3.6);
    for (int k = 0; k < 2000; k++)
        assert_int_equal(rb_hdl_tick(&s, 10 * d2r * fmin(1.0, k / 500.0), 0.0, 0.0), 0);
    check_rack(&s, "100 km/h, 10 deg", 500.0);
    rb_hdl_close(&s);
}

/* eps_car.yaml copied to path (a mkstemps template ending in ".yaml") with the first line
 * holding `from` replaced by `to` (NULL: the line dropped); returns that line's number. */
static int eps_copy(char *path, const char *from, const char *to)
{
    int fd = mkstemps(path, 5);
    assert_true(fd >= 0);
    FILE *in = fopen(rbt_path("config/vehicles/eps_car.yaml"), "r"), *out = fdopen(fd, "w");
    assert_non_null(in), assert_non_null(out);
    char line[1024];
    int ln = 0, hit = 0;
    while (fgets(line, sizeof line, in)) {
        ln++;
        if (!hit && strstr(line, from)) {
            hit = ln;
            if (to) fputs(to, out);
        } else {
            fputs(line, out);
        }
    }
    fclose(in), fclose(out);
    assert_true(hit > 0);
    return hit;
}

/* The run's model of the vehicle file at path in variant: refused (the message printed and
 * left in err); the file is removed. */
static void compile_refused(const char *path, const char *variant, rb_error *err)
{
    rb_run_opts o = rb_run_opts_default();
    rb_model *m = rb_run_compile(path, variant, NULL, &o, err);
    char buf[1200];
    printf("%s\n", rb_error_str(err, buf, sizeof buf));
    unlink(path);
    assert_null(m);
}

/* The compliant variant, whose tie rods are TSDA springs (M1: 1e7 N/m) instead of ideal
 * joints (steering.rack.tie_rod_springs): the rack force is the springs' force on the rack.
 * Checked: at 100 km/h and 10 deg the rack's balance (the springs' force, the torsion bar and
 * the assist against m a, within the rack's friction and damping); the on-centre gradient and
 * the torque at 0.4 g in the same S12 bands as the bushing car's, and within 10 % of its
 * (rec_on: test_torque_gradient runs first); and without tie_rod_springs the compliant variant
 * is refused with the reason. */
static void test_compliant(void **state)
{
    (void)state;
    rb_hdl_session s;
    open_car(&s, "compliant", 100 / 3.6);
    assert_true(s.run.steer.tie_joint[0] < 0 && s.run.steer.tie_force[0] >= 0);
    for (int k = 0; k < 2000; k++)
        assert_int_equal(rb_hdl_tick(&s, 10 * d2r * fmin(1.0, k / 500.0), 0.0, 0.0), 0);
    const rb_car_steering *st = &s.run.steer;
    rb_steer_rack rk;
    rb_car_steering_rack(s.run.m, st, s.run.d, &rk);
    double ax[3];
    m3_mulv(ax, s.run.d->R + 9 * st->chassis_body, st->axis);
    double ma = s.run.m->body[st->rack_body].mass * v3_dot(s.run.d->acc + 6 * st->rack_body, ax);
    double F_steer = st->out.tb_torque / st->p.ratio + st->out.pinion_extra;
    printf("compliant, 100 km/h, 10 deg: rack force %.2f N (springs), steering side %.2f N, "
           "m a %.3f N\n",
           rk.force, F_steer, ma);
    assert_true(fabs(rk.force) > 500.0);
    assert_true(fabs(rk.force + F_steer - ma) <= st->p.fric_rack + st->p.c_rack * fabs(rk.v) + 1.0);
    rb_hdl_close(&s);
    static ramp_rec rec_c;
    ramp_variant("compliant", 1, 2.0 * d2r, 7.5, &rec_c);
    double a, b, rms, a0, b0, rms0;
    int used = rb_hdl_linfit(rec_c.ay, rec_c.thw, rec_c.n, 0.05, 0.15, &a, &b, &rms);
    rb_hdl_linfit(rec_on.ay, rec_on.thw, rec_on.n, 0.05, 0.15, &a0, &b0, &rms0);
    double t04 = at(rec_c.ay, rec_c.thw, rec_c.n, 0.4);
    printf("compliant: on-centre gradient %.2f N m/g (bushing %.2f), %.2f N m at 0.4 g (bushing "
           "%.2f)\n",
           b, b0, t04, at(rec_on.ay, rec_on.thw, rec_on.n, 0.4));
    assert_true(used > 100);
    assert_true(b >= 8.0 && b <= 15.0);
    assert_true(t04 >= 2.0 && t04 <= 5.0);
    assert_near(b / b0, 1.0, 0.1);
    /* without the springs named: refused, saying why */
    char path[] = "/tmp/rb_steering_XXXXXX.yaml";
    eps_copy(path, "tie_rod_springs:", NULL);
    rb_error err;
    compile_refused(path, "compliant", &err);
    assert_non_null(strstr(err.msg, "tie_rod_springs"));
    assert_non_null(strstr(err.msg, "variant compliant"));
}

/* ---- errors in the section ----------------------------------------------------------------- */

/* eps_car.yaml with the line holding `from` replaced by `to`; the error names the line and
 * column of the fault. */
static void bad_yaml(const char *from, const char *to, int line_delta, const char *expect)
{
    char path[] = "/tmp/rb_steering_XXXXXX.yaml";
    int hit = eps_copy(path, from, to);
    rb_car_steering st;
    rb_error err;
    memset(&err, 0, sizeof err);
    int rc = rb_car_steering_read(path, &st, &err);
    char buf[1200];
    printf("%s\n", rb_error_str(&err, buf, sizeof buf));
    unlink(path);
    assert_int_equal(rc, -1);
    assert_int_equal(err.line, hit + line_delta);
    assert_true(err.col > 0);
    assert_non_null(strstr(err.msg, expect));
}

static void test_bad_yaml(void **state)
{
    (void)state;
    bad_yaml("  mode: angle", "  mode: sideways\n", 0, "mode");
    bad_yaml("  ratio: -0.0081875", "  ratio: 0.5\n", 0, "ratio");
    bad_yaml("  torsion_bar:", "  torsion_bar: {stiffness: -3}\n", 0, "stiffness");
    bad_yaml("    damping: 2000", "    dampnig: 2000\n", 0, "dampnig");
    bad_yaml("      - {speed_kmh: 30,", "      - {speed_kmh: 30, assist: [0, 1, 2]}\n", 0,
             "assist");
    bad_yaml("      - {speed_kmh: 60,",
             "      - {speed_kmh: 20, assist: [0, 0.2, 0.8, 3.5, 8.0, 13, 19, 26, 40]}\n", 0,
             "increase");
    bad_yaml("    tie_rods:", "    tie_rods: [tie_rod_l]\n", 0, "tie_rods");
    bad_yaml("    tie_rod_springs:", "    tie_rod_springs: tie_rod_spring_l\n", 0,
             "tie_rod_springs");
}

/* A tie rod that is not a joint of the model: refused when the run's model is compiled, at the
 * section's line. */
static void test_bad_tie_rod(void **state)
{
    (void)state;
    char path[] = "/tmp/rb_steering_XXXXXX.yaml";
    eps_copy(path, "tie_rods: [", "    tie_rods: [tie_rod_l, track_rod_r]\n");
    rb_error err;
    compile_refused(path, "bushing", &err);
    assert_non_null(strstr(err.msg, "track_rod_r"));
    assert_true(err.line > 400);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_boost_curve),  cmocka_unit_test(test_torque_gradient),
        cmocka_unit_test(test_assist_ratio), cmocka_unit_test(test_angle_torque_modes),
        cmocka_unit_test(test_rack_force),   cmocka_unit_test(test_bad_yaml),
        cmocka_unit_test(test_bad_tie_rod),  cmocka_unit_test(test_compliant),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
