/* test_force.c: the force elements (force.c): translational and rotational spring-damper-
 * actuators (TSDA, RSDA) and point loads.
 *
 * Hand values first (geometry chosen so every number can be checked on paper, including the
 * sign rule of force.c: springs and dampers resist their coordinate, a positive actuator pushes
 * a TSDA's points apart and turns an RSDA's body j about +axis relative to body i), then
 * dynamics with closed-form solutions (mass on a spring, torsion pendulum, spin-up), then
 * conservation laws for elements between two tumbling free bodies.
 * Gravity is off except where the test says otherwise, so d->frc and d->trq hold the element
 * forces alone.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb.h"
#include "rb_math.h"
#include "rb_test_util.h"

/* Round-off tolerance for hand values: O(100) N results from a handful of operations. */
#define HAND_TOL 1e-12

static const double SQRT_HALF = 0.70710678118654752440;

/* ---- TSDA: hand values ----------------------------------------------------------------------- */

/* Body i at the origin, unrotated, spinning at w = (0, 0, 2); P_i = (0, 0.1, 0) in it.
 * Body j at (0.3, 0.1, 0.3), turned 90 deg about x (body y -> world z), moving at (1, 0, 0);
 * P_j = (0, 0.1, 0) in it, i.e. (0, 0, 0.1) from its CoM in the world, so P_j = (0.3, 0.1, 0.4).
 *   d = P_j - P_i = (0.3, 0, 0.4), l = 0.5, n = (0.6, 0, 0.8)
 *   v(P_i) = w x (0, 0.1, 0) = (-0.2, 0, 0),  ldot = n . (v_j - v(P_i)) = 0.6 * 1.2 = 0.72
 * With l0 = 0.4, k = 1000, c = 50 and actuator a: tension F = 100 + 36 - a. */
static rb_spec *tsda_pair(void)
{
    rb_spec *s = rb_spec_new();
    v3_zero(s->gravity);
    rb_body *bi = rbt_body(s, "i", 2.0, 0.1, 0.2, 0.3, 0, 0, 0);
    v3_set(bi->w0, 0, 0, 2);
    rb_body *bj = rbt_body(s, "j", 4.0, 0.3, 0.2, 0.1, 0.3, 0.1, 0.3);
    bj->p0[0] = SQRT_HALF, bj->p0[1] = SQRT_HALF;
    v3_set(bj->v0, 1, 0, 0);
    return s;
}

static rb_force *tsda_add(rb_spec *s)
{
    rb_force *f = rb_spec_add_force(s, "strut", RB_FORCE_TSDA, 0, 1);
    v3_set(f->si, 0, 0.1, 0);
    v3_set(f->sj, 0, 0.1, 0);
    f->length0 = 0.4, f->k = 1000, f->c = 50;
    return f;
}

/* Checks the force on both bodies for tension F: on i F n (towards j), on j -F n, and the
 * torques about each CoM from the arms (0, 0.1, 0) and (0, 0, 0.1):
 *   n_i = (0, 0.1, 0) x F n = F (0.08, 0, -0.06),  n_j = (0, 0, 0.1) x (-F n) = F (0, -0.06, 0). */
static void check_tsda(const rb_model *m, const rb_data *d, double F)
{
    const double *fi = d->frc, *fj = d->frc + 3, *ni = d->trq, *nj = d->trq + 3;
    assert_vec(fi, 0.6 * F, 0, 0.8 * F, HAND_TOL);
    assert_vec(fj, -0.6 * F, 0, -0.8 * F, HAND_TOL);
    assert_vec(ni, 0.08 * F, 0, -0.06 * F, HAND_TOL);
    assert_vec(nj, 0, -0.06 * F, 0, HAND_TOL);
    /* and the accelerations: rddot = f / m */
    assert_near(d->acc[0], 0.6 * F / m->body[0].mass, HAND_TOL);
    assert_near(d->acc[6 + 2], -0.8 * F / m->body[1].mass, HAND_TOL);
}

static void test_tsda_hand_values(void **state)
{
    (void)state;
    rb_spec *s = tsda_pair();
    rb_force *f = tsda_add(s);
    f->actuator = 20;
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    assert_int_equal(rb_rhs(m, d, 0.0, d->y, d->ydot), 0);
    check_tsda(m, d, 100 + 36 - 20); /* 116 N */
    /* rb_force_tsda: the same force on body i, from the kinematics alone */
    double fq[3];
    assert_int_equal(rb_force_tsda(m, d, 0, 0.0, fq), 0);
    assert_vec(fq, 0.6 * 116, 0, 0.8 * 116, HAND_TOL);
    assert_int_equal(rb_force_tsda(m, d, 1, 0.0, fq), -1); /* no such TSDA */
    /* stored energy 1/2 k (l - l0)^2 = 5 J */
    rb_energy_t e;
    rb_energy(m, d, &e);
    assert_near(e.elastic, 5.0, HAND_TOL);
    rb_data_free(d);
    rb_model_free(m);

    /* the actuator alone pushes the points apart: tension -20 N */
    s = tsda_pair();
    f = tsda_add(s);
    f->k = f->c = 0, f->actuator = 20;
    m = rbt_compile(s);
    d = rb_data_make(m);
    assert_int_equal(rb_rhs(m, d, 0.0, d->y, d->ydot), 0);
    check_tsda(m, d, -20);
    rb_data_free(d);
    rb_model_free(m);
}

/* Laws add to k and c. Two piecewise-linear tables: a spring (0, 0), (0.05, 10), (0.2, 40) N
 * of x (m) gives 20 N at x = 0.1 and stores 0.25 + 0.75 = 1 J there; a damper (0, 0), (0.5, 10),
 * (1, 30) N of ldot (m/s) gives 10 + 0.44 * 20 = 18.8 N at 0.72 m/s.
 * Tension 116 + 20 + 18.8 = 154.8 N; energy 5 + 1 = 6 J (a damper stores none). */
static void test_tsda_laws_add(void **state)
{
    (void)state;
    rb_spec *s = tsda_pair();
    const double x[3] = {0, 0.05, 0.2}, y[3] = {0, 10, 40};
    const double xr[3] = {0, 0.5, 1.0}, yr[3] = {0, 10, 30};
    rb_law *l = rb_spec_add_law(s, "spring", RB_LAW_PWL);
    assert_int_equal(rb_law_set_table(l, 3, x, y), 0);
    l = rb_spec_add_law(s, "damper", RB_LAW_PWL);
    assert_int_equal(rb_law_set_table(l, 3, xr, yr), 0);
    int damper = 1;
    rb_force *f = tsda_add(s);
    f->actuator = 20, f->spring_law = 0, f->damper_law = damper;
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    assert_int_equal(rb_rhs(m, d, 0.0, d->y, d->ydot), 0);
    check_tsda(m, d, 154.8);
    rb_energy_t e;
    rb_energy(m, d, &e);
    assert_near(e.elastic, 6.0, HAND_TOL);
    rb_data_free(d);
    rb_model_free(m);
}

/* A driven actuator: a u(t) with u = 0.5 + 2 sin(3 t + 0.1), springs off; at t = 0.7
 * the tension is -20 u(0.7). */
static void test_tsda_drive_scales_actuator(void **state)
{
    (void)state;
    rb_spec *s = tsda_pair();
    rb_force *f = tsda_add(s);
    f->k = f->c = 0, f->actuator = 20;
    f->drive.kind = RB_DRIVE_SINE;
    f->drive.a[0] = 0.5, f->drive.a[1] = 2, f->drive.a[2] = 3, f->drive.a[3] = 0.1;
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    assert_int_equal(rb_rhs(m, d, 0.7, d->y, d->ydot), 0);
    check_tsda(m, d, -20 * (0.5 + 2 * sin(2.2)));
    rb_data_free(d);
    rb_model_free(m);
}

/* ---- TSDA: the mass on a spring -------------------------------------------------------------- */

#define OSC_M  2.0
#define OSC_K  800.0
#define OSC_L0 1.0
#define OSC_G  9.81

/* A mass hanging from the ground point (0, 0, 0) on a vertical TSDA of free length 1 m, released
 * at z0 with zero velocity. */
static rb_model *hanging_mass(double z0, double c)
{
    rb_spec *s = rb_spec_new();
    v3_set(s->gravity, 0, 0, -OSC_G);
    rbt_body(s, "mass", OSC_M, 0.01, 0.01, 0.01, 0, 0, z0);
    rb_force *f = rb_spec_add_force(s, "spring", RB_FORCE_TSDA, RB_GROUND, 0);
    f->k = OSC_K, f->c = c, f->length0 = OSC_L0;
    return rbt_compile(s);
}

/* At z = -(l0 + m g / k) the spring carries the weight: zero acceleration (round-off of
 * k x ~ 20 N divided by m: 1e-13 m/s^2). */
static void test_tsda_static_deflection(void **state)
{
    (void)state;
    rb_model *m = hanging_mass(-(OSC_L0 + OSC_M * OSC_G / OSC_K), 0);
    rb_data *d = rb_data_make(m);
    assert_int_equal(rb_rhs(m, d, 0.0, d->y, d->ydot), 0);
    assert_vec(d->acc, 0, 0, 0, 1e-13);
    rb_data_free(d);
    rb_model_free(m);
}

/* Released at the free length: z(t) = z_eq + (m g / k) cos(w t), w = sqrt(k / m) = 20 rad/s,
 * period 2 pi sqrt(m / k) = 0.314 s. RK4, h = 2e-4 s (w h = 0.004), over 5 s (~16 periods):
 *   - the period from upward zero crossings of zdot (linearly interpolated: error
 *     ~ h^2 w / 8 ~ 1e-7 s per crossing) to 0.1 % (the brief);
 *   - z(t) against the closed form to 1e-8 m (RK4 phase error ~ (w h)^4 w t / 120 ~ 1e-10);
 *   - total energy (kinetic + m g z + 1/2 k x^2) to 1e-6 relative to the oscillation energy
 *     1/2 k A^2 = 0.24 J (stricter than relative to the total, whose zero is arbitrary). */
static void test_tsda_oscillator(void **state)
{
    (void)state;
    const double A = OSC_M * OSC_G / OSC_K, zeq = -OSC_L0 - A, w = sqrt(OSC_K / OSC_M);
    rb_model *m = hanging_mass(-OSC_L0, 0);
    rb_data *d = rb_data_make(m);
    double E0 = rbt_total_energy(m, d), Eosc = 0.5 * OSC_K * A * A, eE = 0, ez = 0;
    double tc[32], vz_prev = 0, h = 2e-4;
    int nc = 0;
    for (int k = 0; k < 25000; k++) {
        rbt_rk4(m, d, h, 1);
        double vz = d->y[m->nq + 2];
        if (vz_prev < 0 && vz >= 0 && nc < 32) tc[nc++] = d->t - h * vz / (vz - vz_prev);
        vz_prev = vz;
        ez = fmax(ez, fabs(d->y[2] - (zeq + A * cos(w * d->t))));
        if (k % 100 == 99) eE = fmax(eE, fabs(rbt_total_energy(m, d) - E0) / Eosc);
        assert_true(d->y[0] == 0.0 && d->y[1] == 0.0); /* stays on the vertical exactly */
    }
    double T = (tc[nc - 1] - tc[0]) / (nc - 1), Tx = 2 * M_PI * sqrt(OSC_M / OSC_K);
    print_message("mass on TSDA: period %.9f s vs %.9f (rel %.1e, %d crossings), "
                  "|z - exact| %.1e m, energy %.1e of 1/2 k A^2\n",
                  T, Tx, fabs(T - Tx) / Tx, nc, ez, eE);
    assert_true(nc >= 10);
    assert_below(fabs(T - Tx) / Tx, 1e-3);
    assert_below(ez, 1e-8);
    assert_below(eE, 1e-6);
    rb_data_free(d);
    rb_model_free(m);
}

/* With damping c (zeta = c / (2 sqrt(k m)) = 0.1): x = z - z_eq obeys
 * x'' + 2 zeta w x' + w^2 x = 0, x(0) = A, x'(0) = 0, so
 *   x(t) = A e^(-zeta w t) (cos(wd t) + zeta w / wd sin(wd t)),  wd = w sqrt(1 - zeta^2).
 * RK4, h = 2e-4 s, 2 s: to 1e-8 m (as above). */
static void test_tsda_damped_oscillator(void **state)
{
    (void)state;
    const double A = OSC_M * OSC_G / OSC_K, zeq = -OSC_L0 - A, w = sqrt(OSC_K / OSC_M);
    const double zeta = 0.1, c = 2 * zeta * sqrt(OSC_K * OSC_M), wd = w * sqrt(1 - zeta * zeta);
    rb_model *m = hanging_mass(-OSC_L0, c);
    rb_data *d = rb_data_make(m);
    double ez = 0;
    for (int k = 0; k < 10000; k++) {
        rbt_rk4(m, d, 2e-4, 1);
        double t = d->t;
        double x = A * exp(-zeta * w * t) * (cos(wd * t) + zeta * w / wd * sin(wd * t));
        ez = fmax(ez, fabs(d->y[2] - (zeq + x)));
    }
    print_message("damped mass on TSDA: |z - exact| %.1e m over 2 s\n", ez);
    assert_below(ez, 1e-8);
    rb_data_free(d);
    rb_model_free(m);
}

/* ---- RSDA ------------------------------------------------------------------------------------ */

/* Ground to a body about z. Compiled at the identity (the reference h_j is taken from the
 * initial pose, so the angle is 0 there), then set to theta = 0.3 rad, thetadot = 1.5 rad/s.
 * k = 40, c = 2, theta0 = 0.1, actuator 5: T = 40 (0.2) + 2 (1.5) - 5 = 6 N m resisting, so the
 * torque on the body (j) is -6 z and on the ground +6 z; stored energy 1/2 k 0.2^2 = 0.8 J.
 * The actuator alone (springs off) turns the body about +z: +5 z. */
static void test_rsda_hand_values(void **state)
{
    (void)state;
    for (int only_actuator = 0; only_actuator < 2; only_actuator++) {
        rb_spec *s = rb_spec_new();
        v3_zero(s->gravity);
        rbt_body(s, "disc", 1.0, 0.25, 0.25, 0.5, 0, 0, 0);
        rb_force *f = rb_spec_add_force(s, "torsion", RB_FORCE_RSDA, RB_GROUND, 0);
        f->k = only_actuator ? 0 : 40, f->c = only_actuator ? 0 : 2;
        f->angle0 = 0.1, f->actuator = 5;
        rb_model *m = rbt_compile(s);
        rb_data *d = rb_data_make(m);
        double *y = d->y;
        y[3] = cos(0.15), y[6] = sin(0.15);
        y[m->nq + 5] = 1.5;
        assert_int_equal(rb_rhs(m, d, 0.0, y, d->ydot), 0);
        double T = only_actuator ? -5 : 6;
        assert_vec(d->trq, 0, 0, -T, HAND_TOL);
        assert_vec(d->trq + 3, 0, 0, T, HAND_TOL); /* the ground's entry */
        assert_vec(d->frc, 0, 0, 0, 0);
        assert_near(d->acc[5], -T / 0.5, HAND_TOL); /* w'dot_z = n_z / Izz */
        if (!only_actuator) {
            rb_energy_t e;
            rb_energy(m, d, &e);
            assert_near(e.elastic, 0.8, HAND_TOL);
        }
        rb_data_free(d);
        rb_model_free(m);
    }
}

/* Between two free bodies about a general axis a' = (1, 2, 2) / 3 of body i (and the same
 * body-frame axis on j), at random orientations: A_i random, A_j = A_i R(a', theta) with
 * theta = 0.7, and w_j = w_i + thetadot A_i a' + 0.4 A_i b' (b' perpendicular to a': a relative
 * rotation across the axis, which must not count as thetadot). k = 30, c = 3, theta0 = -0.2,
 * actuator 2: T = 30 (0.9) + 3 (-1.1) - 2 = 21.7 N m; on j -T A_i a', on i +T A_i a'
 * (round-off of the random rotations: 1e-12). */
static void test_rsda_general_axis(void **state)
{
    (void)state;
    const double ax[3] = {1.0 / 3, 2.0 / 3, 2.0 / 3}, bx[3] = {2.0 / 3, 1.0 / 3, -2.0 / 3};
    for (int trial = 0; trial < 10; trial++) {
        rb_spec *s = rb_spec_new();
        v3_zero(s->gravity);
        rbt_body(s, "i", 1.0, 0.1, 0.2, 0.3, 0, 0, 0);
        rbt_body(s, "j", 2.0, 0.3, 0.2, 0.1, 1, 0, 0);
        rb_force *f = rb_spec_add_force(s, "torsion", RB_FORCE_RSDA, 0, 1);
        v3_copy(f->ai, ax), v3_copy(f->aj, ax);
        v3_set(f->hi, 0.3, -0.5, 0.7); /* made perpendicular to a' by the compiler */
        f->k = 30, f->c = 3, f->angle0 = -0.2, f->actuator = 2;
        rb_model *m = rbt_compile(s);
        rb_data *d = rb_data_make(m);
        double *y = d->y, *v = d->y + m->nq;
        double pi[4], pj[4], q[4], rv[3], Ai[9], Aj[9], a[3], b[3], wi[3], wj[3];
        for (int k = 0; k < 4; k++)
            pi[k] = rbt_rand();
        quat_normalize(pi);
        v3_scale(rv, ax, 0.7);
        quat_from_rotvec(q, rv);
        quat_mul(pj, pi, q);
        memcpy(y + 3, pi, sizeof pi), memcpy(y + 10, pj, sizeof pj);
        quat_to_mat(Ai, pi), quat_to_mat(Aj, pj);
        m3_mulv(a, Ai, ax), m3_mulv(b, Ai, bx);
        v3_set(v + 3, rbt_rand(), rbt_rand(), rbt_rand());
        m3_mulv(wi, Ai, v + 3);
        v3_copy(wj, wi), v3_axpy(wj, -1.1, a), v3_axpy(wj, 0.4, b);
        m3_tmulv(v + 9, Aj, wj);
        assert_int_equal(rb_rhs(m, d, 0.0, y, d->ydot), 0);
        double T = 30 * 0.9 - 3 * 1.1 - 2;
        assert_vec(d->trq, T * a[0], T * a[1], T * a[2], 1e-12);
        assert_vec(d->trq + 3, -T * a[0], -T * a[1], -T * a[2], 1e-12);
        rb_energy_t e;
        rb_energy(m, d, &e);
        assert_near(e.elastic, 0.5 * 30 * 0.81, 1e-12);
        rb_data_free(d);
        rb_model_free(m);
    }
}

/* A free disc (J = 0.5 about z) on an RSDA to ground, k = 20, released at theta = 0 with
 * w'z = 1 rad/s: theta(t) = (1 / wn) sin(wn t), wn = sqrt(k / J), period 2 pi sqrt(J / k)
 * = 0.993 s, amplitude 0.158 rad (well inside the atan2 range). RK4, h = 1e-3 (wn h = 0.006),
 * 5 s: the period from zero crossings of w'z to 0.1 % (the brief), theta to 1e-8 rad
 * (RK4 phase error ~ (wn h)^4 wn t / 120 ~ 3e-10), and the motion stays about z exactly. */
static void test_rsda_torsion_pendulum(void **state)
{
    (void)state;
    const double J = 0.5, k = 20, wn = sqrt(k / J), h = 1e-3;
    rb_spec *s = rb_spec_new();
    v3_zero(s->gravity);
    rb_body *b = rbt_body(s, "disc", 3.0, 0.3, 0.3, J, 0, 0, 0);
    v3_set(b->w0, 0, 0, 1);
    rb_force *f = rb_spec_add_force(s, "torsion", RB_FORCE_RSDA, RB_GROUND, 0);
    f->k = k;
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    double tc[16], w_prev = 1, eth = 0;
    int nc = 0;
    for (int n = 0; n < 5000; n++) {
        rbt_rk4(m, d, h, 1);
        const double *p = d->y + 3, *wb = d->y + m->nq + 3;
        double wz = wb[2];
        if (w_prev > 0 && wz <= 0 && nc < 16) tc[nc++] = d->t - h * wz / (wz - w_prev);
        w_prev = wz;
        double th = 2 * atan2(p[3], p[0]);
        eth = fmax(eth, fabs(th - sin(wn * d->t) / wn));
        assert_true(wb[0] == 0.0 && wb[1] == 0.0 && p[1] == 0.0 && p[2] == 0.0);
    }
    double T = (tc[nc - 1] - tc[0]) / (nc - 1), Tx = 2 * M_PI * sqrt(J / k);
    print_message("torsion pendulum: period %.9f s vs %.9f (rel %.1e), |theta - exact| %.1e\n", T,
                  Tx, fabs(T - Tx) / Tx, eth);
    assert_true(nc >= 4);
    assert_below(fabs(T - Tx) / Tx, 1e-3);
    assert_below(eth, 1e-8);
    rb_data_free(d);
    rb_model_free(m);
}

/* A constant actuator torque T = 2 N m about the wheel's y axis (J = 0.8): w'y = (T / J) t and
 * the spin angle (T / 2J) t^2, 5 rad after 2 s (past the +-pi of the angle's atan2: with
 * k = c = 0 the wrap must not matter). RK4 is exact for this quadratic: 1e-9. With the ground
 * as body j instead, the wheel (now body i) turns the other way. */
static void test_rsda_actuator_spin_up(void **state)
{
    (void)state;
    const double Tq = 2, J = 0.8, h = 1e-3;
    for (int wheel_is_i = 0; wheel_is_i < 2; wheel_is_i++) {
        rb_spec *s = rb_spec_new();
        v3_zero(s->gravity);
        rbt_body(s, "wheel", 15.0, 0.5, J, 0.5, 0, 0, 0.3);
        rb_force *f = rb_spec_add_force(s, "motor", RB_FORCE_RSDA, wheel_is_i ? 0 : RB_GROUND,
                                        wheel_is_i ? RB_GROUND : 0);
        v3_set(f->ai, 0, 1, 0), v3_set(f->aj, 0, 1, 0);
        f->actuator = Tq;
        rb_model *m = rbt_compile(s);
        rb_data *d = rb_data_make(m);
        double sg = wheel_is_i ? -1 : 1, ew = 0, ep = 0;
        for (int n = 0; n < 20; n++) {
            rbt_rk4(m, d, h, 100);
            double t = d->t, th = sg * Tq / (2 * J) * t * t;
            const double *p = d->y + 3, *wb = d->y + m->nq + 3;
            ew = fmax(ew, fabs(wb[1] - sg * Tq / J * t) + fabs(wb[0]) + fabs(wb[2]));
            /* the quaternion of a rotation th about y (sign fixed by continuity from p0) */
            ep = fmax(ep, fabs(p[0] - cos(th / 2)) + fabs(p[2] - sin(th / 2)));
        }
        print_message("spin-up (wheel is body %s): |w' - T t / J| %.1e, |p - exact| %.1e\n",
                      wheel_is_i ? "i" : "j", ew, ep);
        assert_below(ew, 1e-9);
        assert_below(ep, 1e-9);
        rb_data_free(d);
        rb_model_free(m);
    }
}

/* ---- point loads ----------------------------------------------------------------------------- */

/* A body at (1, 2, 3) turned 90 deg about z (body x -> world y, body y -> world -x), loaded at
 * P' = (0.5, 0, 0), i.e. the world arm (0, 0.5, 0).
 *   world frame: F = (0, 0, 10), n = (1, 0, 0): torque (0, 0.5, 0) x F + n = (6, 0, 0);
 *   body frame:  F' = (0, 10, 0) -> (-10, 0, 0), n' = (1, 0, 0) -> (0, 1, 0):
 *                torque (0, 0.5, 0) x (-10, 0, 0) + (0, 1, 0) = (0, 1, 5),
 *                body-frame torque (1, 0, 5): w'dot = (1 / Ixx, 0, 5 / Izz) (at rest);
 *   driven:      the world load times u = 0.5 + 2 sin(3 t + 0.1) at t = 0.7. */
static rb_model *loaded_body(int body_frame, int driven)
{
    rb_spec *s = rb_spec_new();
    v3_zero(s->gravity);
    rb_body *b = rbt_body(s, "b", 2.0, 0.1, 0.2, 0.4, 1, 2, 3);
    b->p0[0] = SQRT_HALF, b->p0[3] = SQRT_HALF;
    rb_force *f = rb_spec_add_force(s, "load", RB_FORCE_POINT, 0, RB_GROUND);
    v3_set(f->si, 0.5, 0, 0);
    f->body_frame = body_frame;
    if (body_frame)
        v3_set(f->force, 0, 10, 0);
    else
        v3_set(f->force, 0, 0, 10);
    v3_set(f->torque, 1, 0, 0);
    if (driven) {
        f->drive.kind = RB_DRIVE_SINE;
        f->drive.a[0] = 0.5, f->drive.a[1] = 2, f->drive.a[2] = 3, f->drive.a[3] = 0.1;
    }
    return rbt_compile(s);
}

static void test_point_loads(void **state)
{
    (void)state;
    rb_model *m = loaded_body(0, 0);
    rb_data *d = rb_data_make(m);
    assert_int_equal(rb_rhs(m, d, 0.0, d->y, d->ydot), 0);
    assert_vec(d->frc, 0, 0, 10, HAND_TOL);
    assert_vec(d->trq, 6, 0, 0, HAND_TOL);
    assert_vec(d->acc, 0, 0, 5, HAND_TOL);
    rb_data_free(d);
    rb_model_free(m);

    m = loaded_body(1, 0);
    d = rb_data_make(m);
    assert_int_equal(rb_rhs(m, d, 0.0, d->y, d->ydot), 0);
    assert_vec(d->frc, -10, 0, 0, HAND_TOL);
    assert_vec(d->trq, 0, 1, 5, HAND_TOL);
    assert_vec(d->acc + 3, 1 / 0.1, 0, 5 / 0.4, HAND_TOL);
    rb_data_free(d);
    rb_model_free(m);

    m = loaded_body(0, 1);
    d = rb_data_make(m);
    double u = 0.5 + 2 * sin(3 * 0.7 + 0.1);
    assert_int_equal(rb_rhs(m, d, 0.7, d->y, d->ydot), 0);
    assert_vec(d->frc, 0, 0, 10 * u, HAND_TOL);
    assert_vec(d->trq, 6 * u, 0, 0, HAND_TOL);
    rb_data_free(d);
    rb_model_free(m);
}

/* ---- conservation between two tumbling bodies ------------------------------------------------ */

/* Two free bodies, no gravity, joined by an undamped TSDA at off-CoM points and an undamped
 * RSDA, with general initial velocities. Internal forces in equal and opposite pairs along the
 * line (TSDA) or as opposite pure torques (RSDA), derived from a potential: energy, linear and
 * angular momentum are conserved. This checks the torques r x F from the attachment arms and
 * the RSDA torque direction in 3D, where the hand values above cannot reach. RK4, h = 1e-4 s,
 * 2 s; energy relative 1e-8 and momenta 1e-10 relative (RK4 error ~ (w h)^4 with |w| ~ 10 rad/s
 * gives ~1e-12 per step; measured in the report). */
static void test_two_body_conservation(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    v3_zero(s->gravity);
    rb_body *a = rbt_body(s, "a", 2.0, 0.1, 0.2, 0.3, 0, 0, 0);
    v3_set(a->v0, 0.3, -0.2, 0.1), v3_set(a->w0, 1.0, -2.0, 3.0);
    rb_body *b = rbt_body(s, "b", 3.0, 0.3, 0.1, 0.2, 0.8, 0.2, -0.1);
    double pb[4] = {0.8, 0.2, -0.4, 0.1};
    memcpy(b->p0, pb, sizeof pb);
    v3_set(b->v0, -0.5, 0.4, 0.2);
    rb_force *f = rb_spec_add_force(s, "spring", RB_FORCE_TSDA, 0, 1);
    v3_set(f->si, 0.1, 0.2, -0.1), v3_set(f->sj, -0.2, 0.1, 0.15);
    f->k = 3000, f->length0 = 0.4;
    f = rb_spec_add_force(s, "torsion", RB_FORCE_RSDA, 0, 1);
    v3_set(f->ai, 0, 0, 1), v3_set(f->aj, 0.2, 0.1, 1);
    f->k = 5, f->angle0 = 0.4;
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    /* b turns relative to a at only (0.3, -0.2, 0.5) rad/s (world), so the RSDA angle stays
     * well inside (-pi, pi) and its axes never become parallel to the references */
    double wa[3], wb[3], Ab[9];
    m3_mulv(wa, d->R, d->y + m->nq + 3);
    v3_set(wb, wa[0] + 0.3, wa[1] - 0.2, wa[2] + 0.5);
    memcpy(Ab, d->R + 9, sizeof Ab);
    m3_tmulv(d->y + m->nq + 9, Ab, wb);
    rb_energy_t e0, e;
    rb_energy(m, d, &e0);
    double E0 = e0.kinetic + e0.elastic, eE = 0, eP = 0, eH = 0;
    double Pn = v3_norm(e0.momentum), Hn = v3_norm(e0.angular);
    for (int n = 0; n < 200; n++) {
        rbt_rk4(m, d, 1e-4, 100);
        rb_energy(m, d, &e);
        eE = fmax(eE, fabs(e.kinetic + e.elastic - E0) / E0);
        eP = fmax(eP, rbt_dist3(e.momentum, e0.momentum) / Pn);
        eH = fmax(eH, rbt_dist3(e.angular, e0.angular) / Hn);
    }
    print_message("two bodies, TSDA + RSDA, 2 s: energy %.1e, |dP|/|P| %.1e, |dH|/|H| %.1e "
                  "(elastic share at the start %.2f, at the end %.2f)\n",
                  eE, eP, eH, e0.elastic / E0, e.elastic / E0);
    assert_below(eE, 1e-8);
    assert_below(eP, 1e-10);
    assert_below(eH, 1e-10);
    rb_data_free(d);
    rb_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tsda_hand_values),
        cmocka_unit_test(test_tsda_laws_add),
        cmocka_unit_test(test_tsda_drive_scales_actuator),
        cmocka_unit_test(test_tsda_static_deflection),
        cmocka_unit_test(test_tsda_oscillator),
        cmocka_unit_test(test_tsda_damped_oscillator),
        cmocka_unit_test(test_rsda_hand_values),
        cmocka_unit_test(test_rsda_general_axis),
        cmocka_unit_test(test_rsda_torsion_pendulum),
        cmocka_unit_test(test_rsda_actuator_spin_up),
        cmocka_unit_test(test_point_loads),
        cmocka_unit_test(test_two_body_conservation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
