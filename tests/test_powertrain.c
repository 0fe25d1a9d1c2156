/* test_powertrain.c: the powertrain (server/vehicle/rb_powertrain.h) alone and in the car
 * (config/scenarios/acceleration_full_throttle.yaml, config/vehicles/family_car_powertrain.yaml;
 * docs/vehicle.md "Powertrain"): 0-100 km/h and top speed in their bands, shifts at the
 * schedule's engine speeds, engine speed = wheel speed x ratios with the clutch locked, engine
 * braking, idle at standstill with the clutch open, the LSD's torque split, file:line:col errors.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "rb.h"
#include "rb_car.h"
#include "rb_powertrain.h"
#include "rb_test_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define SCEN   "config/scenarios/acceleration_full_throttle.yaml"
#define PTFILE "config/vehicles/family_car_powertrain.yaml"
#define RPM    (3.14159265358979323846 / 30.0)

static void open_at(rb_run *r, double speed)
{
    rb_run_opts o = rb_run_opts_default();
    o.speed = speed;
    rbt_run_open(r, SCEN, &o);
    assert_true(r->pt_on);
}

#define tick rbt_run_tick

static double vx(const rb_run *r)
{
    return r->d->y[r->m->nq + 6 * r->car.chassis];
}

static double wheel(const rb_run *r, int k)
{
    return r->d->y[r->m->nq + 6 * r->car.wheel[k] + 4];
}

/* Full throttle from rest in D: 0-100 km/h in 10-14 s; every upshift at the schedule's
 * full-throttle engine speed (6200 rpm, within one tick's rise); the clutch locked most of the
 * run. */
static void test_full_throttle(void **state)
{
    (void)state;
    rb_run r;
    open_at(&r, 0.0);
    double dt = r.m->integ.dt, t100 = -1, up_rpm[8] = {0};
    int last_gear = 0, nup = 0, nlocked = 0;
    for (int k = 0; k < 15000 && t100 < 0; k++) {
        double we_before = r.pts.w_engine;
        int g_before = r.pts.gear;
        tick(&r, 0, 1.0, 0);
        if (r.pts.shift_left > 0 && g_before > 0 && g_before >= last_gear) {
            /* an upshift started this tick: the engine speed that triggered it */
            if (nup < 8 && g_before > last_gear - 1) up_rpm[nup++] = we_before / RPM;
            last_gear = g_before + 1;
        }
        if (r.pts.locked && r.pts.gear > 0) nlocked++;
        if (vx(&r) >= 100 / 3.6) t100 = (k + 1) * dt;
    }
    printf("0-100 km/h: %.2f s; upshifts at", t100);
    for (int q = 0; q < nup; q++)
        printf(" %.0f", up_rpm[q]);
    printf(" rpm; %d ticks locked\n", nlocked);
    assert_true(t100 >= 10.0 && t100 <= 14.0);
    assert_true(nup >= 2);
    for (int q = 0; q < nup; q++)
        assert_near(up_rpm[q], 6200.0, 60.0);
    assert_true(nlocked > 5000);
    rb_run_close(&r);
}

/* Engine speed = wheel speed x ratios when the clutch is locked: at each tick's start the
 * powertrain reads the wheels and sets the engine speed; checked on every locked tick of 3 s in
 * 3rd gear (manual) from 60 km/h, part throttle. */
static void test_locked_speed(void **state)
{
    (void)state;
    rb_run r;
    open_at(&r, 60 / 3.6);
    rb_run_set_driver(&r, 0.0, 3);
    int n = 0;
    for (int k = 0; k < 3000; k++) {
        double wl = wheel(&r, RB_FL), wr = wheel(&r, RB_FR);
        tick(&r, 0, 0.5, 0);
        if (r.pts.locked && r.pts.gear == 3) {
            double expect = 0.5 * (wl + wr) * 1.28 * 4.06;
            assert_near(r.pts.w_engine, expect, 1e-9 * expect);
            n++;
        }
    }
    printf("locked ticks in 3rd: %d of 3000, engine %.0f rpm at %.1f km/h\n", n,
           r.pts.w_engine / RPM, vx(&r) * 3.6);
    assert_true(n > 2000);
    rb_run_close(&r);
}

/* Mean acceleration over t in [1, 3] s at full throttle from v0 */
static double accel_at(double v0)
{
    rb_run r;
    open_at(&r, v0);
    double v1 = 0;
    for (int k = 0; k < 3000; k++) {
        tick(&r, 0, 1.0, 0);
        if (k == 999) v1 = vx(&r);
    }
    double a = (vx(&r) - v1) / 2.0;
    printf("full throttle at %.0f km/h: gear %d, %.0f rpm, a = %.4f m/s^2, drag %.0f N\n", v0 * 3.6,
           r.pts.gear, r.pts.w_engine / RPM, a, r.pts.drag);
    rb_run_close(&r);
    return a;
}

/* Top speed 170-185 km/h: still accelerating at 170, decelerating at 185 (two 3 s runs instead
 * of a 60 s run; docs/vehicle.md "Powertrain" has the force balance). */
static void test_top_speed(void **state)
{
    (void)state;
    assert_true(accel_at(170 / 3.6) > 0.0);
    assert_true(accel_at(185 / 3.6) < 0.0);
}

/* Engine braking: from 80 km/h with the throttle closed, 3rd gear decelerates the car faster
 * than neutral (the motored torque through the ratios), by more than 0.3 m/s^2. */
static void test_engine_braking(void **state)
{
    (void)state;
    double dec[2];
    for (int q = 0; q < 2; q++) {
        rb_run r;
        open_at(&r, 80 / 3.6);
        rb_run_set_driver(&r, 0.0, q ? 0 : 3);
        for (int k = 0; k < 500; k++)
            tick(&r, 0, 0, 0); /* the shift into 3rd */
        double v1 = vx(&r);
        for (int k = 0; k < 2000; k++)
            tick(&r, 0, 0, 0);
        dec[q] = (v1 - vx(&r)) / 2.0;
        printf("%s: deceleration %.3f m/s^2, engine %.0f rpm, torque %.1f N m\n",
               q ? "neutral" : "3rd, closed throttle", dec[q], r.pts.w_engine / RPM,
               r.pts.t_engine);
        if (!q) assert_true(r.pts.t_engine < -10.0);
        rb_run_close(&r);
    }
    assert_true(dec[1] > 0.0); /* drag and rolling resistance */
    assert_true(dec[0] > dec[1] + 0.3);
}

/* Idle: standing in D with the throttle closed, the launch clutch stays open and the idle
 * controller holds 800 rpm; the car does not creep. */
static void test_idle(void **state)
{
    (void)state;
    rb_run r;
    open_at(&r, 0.0);
    r.pts.w_engine = 1200 * RPM; /* from a blip: the controller brings it back */
    for (int k = 0; k < 4000; k++)
        tick(&r, 0, 0, 0);
    printf("idle: %.1f rpm, gear %d, engagement %.3f, speed %.4f m/s\n", r.pts.w_engine / RPM,
           r.pts.gear, r.pts.engagement, vx(&r));
    assert_near(r.pts.w_engine / RPM, 800.0, 25.0);
    assert_int_equal(r.pts.gear, 1);
    assert_near(r.pts.engagement, 0.0, 1e-12);
    assert_near(vx(&r), 0.0, 0.05);
    rb_run_close(&r);
}

/* The LSD in a turn: driving through a left turn the inner (left) wheel FL runs slower than the
 * outer FR; the open differential splits the torque equally, the speed-sensing LSD sends torque
 * from the faster outer wheel to the slower inner one (and the car turns less: the LSD's
 * understeer). */
static void test_lsd_turn(void **state)
{
    (void)state;
    double split[2], dw[2], yaw[2];
    for (int q = 0; q < 2; q++) {
        rb_run r;
        open_at(&r, 40 / 3.6);
        rb_run_set_driver(&r, 0.0, 2);
        if (q)
            r.pt.diff = RB_PT_DIFF_LSD, r.pt.lsd_preload = 20, r.pt.lsd_bias = 0.3,
            r.pt.lsd_visc = 100;
        double sum = 0, sdw = 0;
        int n = 0;
        for (int k = 0; k < 4000; k++) {
            tick(&r, 3.0, 0.6, 0); /* 3 rad at the hand wheel: ~11 deg at the road wheels */
            if (k >= 2000) {
                sum += r.pts.wheel_torque[1] - r.pts.wheel_torque[0];
                sdw += wheel(&r, RB_FL) - wheel(&r, RB_FR);
                n++;
            }
        }
        split[q] = sum / n, dw[q] = sdw / n, yaw[q] = r.d->y[r.m->nq + 6 * r.car.chassis + 5];
        printf("%s: T_FR - T_FL %.2f N m, w_FL - w_FR %.3f rad/s, yaw rate %.3f rad/s\n",
               q ? "LSD" : "open", split[q], dw[q], r.d->y[r.m->nq + 6 * r.car.chassis + 5]);
        rb_run_close(&r);
    }
    assert_near(split[0], 0.0, 1e-9);
    assert_true(dw[0] < -0.5);     /* the inner (left) wheel turns slower */
    assert_true(split[1] < -50.0); /* the LSD sends torque to it */
    assert_true(yaw[1] < yaw[0]);
}

/* Wheel spin-up on ice: first gear, clutch locked, full throttle, the road's friction scaled
 * to 1e-4 so the tires hardly resist. With the engine's rotor on the driven spins the wheels
 * accelerate at alpha = (T + M_tire) / (I_w + I_e (i_g i_f)^2 / 2) (T the ECU's torque per
 * wheel; the open differential's share 1/2 of the rotor's common mode per wheel; M_tire the
 * tire's moment about the axle, here its rolling resistance, about -10 N m of ~800); with a
 * near-zero engine inertia at T / I_w. Measured: the mean front spin's change over each of the
 * ticks 20..40 of the throttle step, against the tick's torques. Tolerance 1e-4: M_tire is
 * taken at the step's last right-hand side, not averaged over the tick, and the suspension's
 * pitch rides in the body-frame spin. Before the rotor the engine inertia did not load the
 * wheels (alpha = T / I_w with I_e = 0.16: 17 times the first). */
static double ice_spin_up(double inertia)
{
    rb_run r;
    open_at(&r, 15 / 3.6);
    rb_run_set_driver(&r, 0.0, 1);
    assert_int_equal(r.pts.gear, 1);
    r.pt.inertia = inertia;
    r.m->road.mu_scale = 1e-4;
    const double Iw = r.m->body[r.car.wheel[RB_FL]].inertia[4], ratio = rb_pt_ratio(&r.pt, 1);
    const double dt = r.m->integ.dt;
    double worst = 0, alpha_sum = 0, mt_sum = 0, worst_body = 0;
    int n = 0;
    for (int k = 0; k < 40; k++) {
        double w0 = 0.5 * (wheel(&r, RB_FL) + wheel(&r, RB_FR));
        int cut_before = r.pts.fuel_cut;
        tick(&r, 0, 1.0, 0);
        double w1 = 0.5 * (wheel(&r, RB_FL) + wheel(&r, RB_FR));
        if (k < 20) continue; /* the throttle's first ticks */
        assert_true(r.pts.locked);
        double mt = 0; /* the tires' moment about their axles (mean of the two) */
        for (int q = RB_FL; q <= RB_FR; q++) {
            const double *R = r.d->R + 9 * r.car.wheel[q], *M = r.d->tire[r.car.tire[q]].moment;
            mt += 0.5 * (M[0] * R[1] + M[1] * R[4] + M[2] * R[7]);
        }
        double T = 0.5 * (r.pts.wheel_torque[0] + r.pts.wheel_torque[1]);
        double expect = (T + mt) / (Iw + 0.5 * inertia * ratio * ratio), got = (w1 - w0) / dt;
        worst = fmax(worst, fabs(got / expect - 1));
        /* the housing's reaction about the axles: the drive elements' -2 T plus the rotor's
         * correction against -(what the wheels got, 2 (I_w alpha - M)) - I_e alpha_e, with
         * alpha_e = i alpha; the correction lags one tick (the driven side's last change) */
        double body = -2 * T + r.pts.rotor_reaction;
        double truth = -2 * (Iw * got - mt) - inertia * ratio * got;
        if (!r.pts.fuel_cut && !cut_before) /* the limiter's cuts change alpha within a tick */
            worst_body = fmax(worst_body, fabs(body / truth - 1));
        alpha_sum += got, mt_sum += mt, n++;
    }
    printf("ice, I_e %.3g kg m^2 (rotor %.2f kg m^2 per wheel, I_w %.3f, tire %.1f N m): wheel "
           "alpha %.1f rad/s^2, off (T + M) / (I_w + I_e i^2 / 2) by %.3f %% at worst, "
           "engine %.0f rpm\n",
           inertia, 0.5 * inertia * ratio * ratio, Iw, mt_sum / n, alpha_sum / n, 100 * worst,
           r.pts.w_engine / RPM);
    printf("  the body's reaction about the axles against the housing's: off by %.3f %% at worst\n",
           100 * worst_body);
    assert_true(worst < 1e-4);
    assert_true(worst_body < 0.01);
    rb_run_close(&r);
    return alpha_sum / n;
}

static void test_ice_spin_up(void **state)
{
    (void)state;
    double with = ice_spin_up(0.16), without = ice_spin_up(1e-3);
    assert_true(without > 5 * with);
}

/* Clutch launch with the pedal, first gear, from rest (the launch clutch's automatic
 * engagement off): the driver revs the engine with the pedal pressed (throttle 0.35, 1 s), then
 * lets the pedal up over 0.1 s at throttle 0.4. The clutch's capacity (230 N m) is above the
 * engine's torque, so the clutch drags the engine down; the clutch locks when the driven side
 * catches up. On the dry road the front wheels spin up first, lock the clutch at 2189 rpm, and
 * drag the engine down to 896 rpm as they regain grip; the engine then recovers with the car.
 * Checked on both: while slipping the engine's own state obeys I_e dw_e / dt = T_e - T_c
 * (explicit Euler at the tick, to rounding) and the clutch dissipates (T_c slip >= 0); the
 * lock at the driven side's speed. Dry: the dip (more than 1000 rpm below the revs) and the
 * recovery (more than 800 rpm above the dip after 2 s). Ice (friction x 1e-4): the torque balance
 * of the driven wheels from the release, across the slip, the lock and the locked phase:
 * the impulse of the drive and the tire torques about the axles = I_w sum dw + I_e (i_g i_f)
 * dw_e over the locked part (the rotor), within 0.05 % (the tire's moment is taken at each
 * step's last right-hand side; the engine speed snaps to the driven side's at the lock). */
static void clutch_launch(int ice)
{
    rb_run r;
    open_at(&r, 0.0);
    r.pt.auto_launch = 0;
    if (ice) r.m->road.mu_scale = 1e-4;
    const double dt = r.m->integ.dt, ratio = rb_pt_ratio(&r.pt, 1);
    const double Iw = r.m->body[r.car.wheel[RB_FL]].inertia[4];
    double revs = 0, dip = 1e9, heat = 0, worst_euler = 0, impulse = 0, we_lock = 0, v_lock = 0;
    int k_lock = -1, k_dip = -1;
    const int k_release = 1000, k_end = ice ? 1300 : 3000;
    double spin0 = 0;
    for (int k = 0; k < k_end; k++) {
        double pedal = k < k_release ? 1.0 : fmax(0.0, 1.0 - (k - k_release) * dt / 0.1);
        rb_run_set_driver(&r, pedal, 1);
        if (k == k_release) {
            revs = r.pts.w_engine;
            spin0 = wheel(&r, RB_FL) + wheel(&r, RB_FR);
        }
        double we0 = r.pts.w_engine;
        tick(&r, 0, k < k_release ? 0.35 : 0.4, 0);
        const rb_pt_state *s = &r.pts;
        if (k < k_release) continue;
        double mt = 0; /* the tires' moments about the axles */
        for (int q = RB_FL; q <= RB_FR; q++) {
            const double *R = r.d->R + 9 * r.car.wheel[q], *M = r.d->tire[r.car.tire[q]].moment;
            mt += M[0] * R[1] + M[1] * R[4] + M[2] * R[7];
        }
        impulse += (s->wheel_torque[0] + s->wheel_torque[1] + mt) * dt;
        if (s->locked && k_lock < 0) {
            k_lock = k, we_lock = s->w_engine, v_lock = vx(&r);
            assert_true(s->w_engine == s->w_c_prev); /* the driven side at the tick's start */
        }
        if (!s->locked) {
            double slip = we0 - s->w_c_prev; /* at the tick's start, as the ECU saw it */
            heat += s->t_clutch * slip * dt;
            assert_true(s->t_clutch * slip >= 0);
            double res = r.pt.inertia * (s->w_engine - we0) / dt - (s->t_engine - s->t_clutch);
            worst_euler = fmax(worst_euler, fabs(res));
        }
        if (s->w_engine < dip) dip = s->w_engine, k_dip = k;
    }
    assert_true(k_lock > 0 && r.pts.locked);
    double spin = wheel(&r, RB_FL) + wheel(&r, RB_FR), we_end = 0.5 * spin * ratio;
    double momentum = Iw * (spin - spin0) + r.pt.inertia * ratio * (we_end - we_lock);
    printf("pedal launch (%s): revs %.0f rpm, lowest %.0f rpm at %.3f s after the release, lock "
           "at %.3f s (%.0f rpm, %.1f km/h), %.0f rpm at %.1f s; clutch heat %.0f J; Euler "
           "residual %.2g N m; axle impulse %.3f N m s, spin momentum %.3f (%+.3f %%)\n",
           ice ? "ice" : "dry", revs / RPM, dip / RPM, (k_dip - k_release) * dt,
           (k_lock - k_release) * dt, we_lock / RPM, v_lock * 3.6, r.pts.w_engine / RPM,
           (k_end - k_release) * dt, heat, worst_euler, impulse, momentum,
           100 * (impulse / momentum - 1));
    assert_true(heat > 0);
    assert_true(worst_euler < 1e-6);
    if (ice) {
        assert_near(impulse / momentum, 1.0, 5e-4);
    } else {
        assert_true(revs - dip > 1000 * RPM);
        assert_true(r.pts.w_engine > dip + 800 * RPM);
    }
    rb_run_close(&r);
}

static void test_clutch_launch(void **state)
{
    (void)state;
    clutch_launch(0);
    clutch_launch(1);
}

/* The ECU alone: the map's corners, ratios, and the schedule's hysteresis (no hunting between
 * gears at a speed between the up- and downshift thresholds). */
static void test_unit(void **state)
{
    (void)state;
    rb_pt_params p;
    rb_error err;
    char buf[600];
    if (rb_powertrain_load(rbt_path(PTFILE), &p, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        fail();
    }
    assert_near(rb_pt_engine_torque(&p, 4000 * RPM, 1.0), 141.0, 1e-9);
    assert_near(rb_pt_engine_torque(&p, 4250 * RPM, 1.0), 139.0, 1e-9);
    assert_near(rb_pt_engine_torque(&p, 6000 * RPM, 0.0), -33.0, 1e-9);
    assert_near(rb_pt_ratio(&p, 1), 3.58 * 4.06, 1e-12);
    assert_near(rb_pt_ratio(&p, -1), -3.62 * 4.06, 1e-12);
    assert_near(rb_pt_ratio(&p, 0), 0.0, 0);
    /* 72.9 kW at 6000 rpm, the peak power (assumption P1) */
    assert_near(rb_pt_engine_torque(&p, 6000 * RPM, 1.0) * 6000 * RPM / 1000, 72.9, 0.1);
    /* hold the wheels at a speed that puts 2nd at 4000 rpm at half throttle: no shift in 10 s */
    rb_pt_state s;
    rb_pt_reset(&p, &s);
    s.gear = 2, s.locked = 1;
    double ww = 4000 * RPM / rb_pt_ratio(&p, 2);
    rb_pt_input in = {0.5, 0, RB_PT_GEAR_AUTO, {ww, ww}, ww * 0.29};
    for (int k = 0; k < 10000; k++)
        rb_pt_step(&p, &s, &in, 1e-3);
    assert_int_equal(s.gear, 2);
    assert_int_equal((int)s.shifts, 0);
    /* faster: one upshift (4200 rpm at half throttle, 2nd to 3rd), and no downshift back */
    in.w_wheel[0] = in.w_wheel[1] = 4500 * RPM / rb_pt_ratio(&p, 2);
    for (int k = 0; k < 10000; k++)
        rb_pt_step(&p, &s, &in, 1e-3);
    assert_int_equal(s.gear, 3);
    assert_int_equal((int)s.shifts, 1);
    /* the open differential halves the torque; the LSD moves torque to the slower wheel */
    in.w_wheel[0] = ww * 1.05, in.w_wheel[1] = ww * 0.95;
    rb_pt_step(&p, &s, &in, 1e-3);
    assert_near(s.wheel_torque[0], s.wheel_torque[1], 1e-12);
    p.diff = RB_PT_DIFF_LSD, p.lsd_preload = 20, p.lsd_bias = 0.3, p.lsd_visc = 100;
    rb_pt_step(&p, &s, &in, 1e-3);
    assert_true(s.wheel_torque[1] > s.wheel_torque[0] + 10);
}

static void expect_error(const char *text, const char *want)
{
    char path[] = "/tmp/rb_pt_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, text, strlen(text)), (long)strlen(text));
    close(fd);
    rb_pt_params p;
    rb_error err;
    char buf[800];
    assert_int_equal(rb_powertrain_load(path, &p, &err), -1);
    rb_error_str(&err, buf, sizeof buf);
    printf("%s\n", buf);
    assert_non_null(strstr(buf, path));
    assert_non_null(strstr(buf, want));
    unlink(path);
}

/* Bad files are refused at file:line:col */
static void test_bad_yaml(void **state)
{
    (void)state;
    /* the shipped file with one change each */
    FILE *f = fopen(rbt_path(PTFILE), "r");
    assert_non_null(f);
    static char good[16384];
    size_t n = fread(good, 1, sizeof good - 1, f);
    fclose(f);
    good[n] = 0;
    static const struct {
        const char *from, *to, *want;
    } cases[] = {
        {"ratios: [3.58, 1.93,", "ratios: [3.58, 3.93,",
         ":34:20: powertrain gearbox: key 'ratios': item 2"},
        {"idle_rpm: 800", "idle_rpm: -800", ":22:15: powertrain engine: key 'idle_rpm'"},
        {"limit_rpm: 6500", "limit_rpm: 700",
         ":26:16: powertrain engine: key 'limit_rpm': must be above"},
        {"type: open", "type: locked", ":43:11: powertrain differential: key 'type'"},
        {"    max_torque: 230", "    max_torq: 230", ":29:5: unknown key 'max_torq' in clutch"},
        {"throttle:  [0, 0.1,", "throttle:  [0.1, 0.2,",
         ":13:16: powertrain engine: key 'throttle': the nodes"},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        static char text[16400];
        const char *at = strstr(good, cases[c].from);
        assert_non_null(at);
        size_t pre = (size_t)(at - good);
        snprintf(text, sizeof text, "%.*s%s%s", (int)pre, good, cases[c].to,
                 at + strlen(cases[c].from));
        expect_error(text, cases[c].want);
    }
    expect_error("powertrain:\n  engine: 3\n", ":2:11: key 'engine': expected a mapping");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unit),          cmocka_unit_test(test_bad_yaml),
        cmocka_unit_test(test_full_throttle), cmocka_unit_test(test_locked_speed),
        cmocka_unit_test(test_top_speed),     cmocka_unit_test(test_engine_braking),
        cmocka_unit_test(test_idle),          cmocka_unit_test(test_lsd_turn),
        cmocka_unit_test(test_ice_spin_up),   cmocka_unit_test(test_clutch_launch),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
