/* test_rhs.c: the staged right-hand side (rhs.c) on free bodies: Newton-Euler and the
 * Euler-parameter kinematics (tech-reference a.3, a.5).
 *
 * - Torque-free tumbling of an asymmetric body, integrated by the reference integrators:
 *   kinetic energy, world angular momentum and linear momentum are integrals of the motion.
 * - The symmetric top (I1 = I2): w'3 constant and (w'1, w'2) turning at (I3 - I1) / I1 w'3,
 *   the closed-form solution of Euler's equations.
 * - Free fall: r(t) = r0 + v0 t + g t^2 / 2, which RK4 integrates exactly (degree <= 4).
 * - The quaternion rate 1/2 L(p)^T w' against a central difference of p along a known motion.
 * - rb_data_reset, and the non-finite guard of rb_rhs.
 * - The driveline rotor on two spins (rb_spin_coupling), free and on revolute joints: the
 *   common and differential modes' closed forms.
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
#include "rb_integrator.h"
#include "rb_math.h"
#include "rb_test_util.h"

/* ---- the tumbling body ----------------------------------------------------------------------- */

#define TUMBLE_MASS 2.5

/* One free body, no gravity, diagonal inertia, a general initial pose and velocity. */
static rb_model *tumbler(double I1, double I2, double I3, const double *w0)
{
    rb_spec *s = rb_spec_new();
    v3_zero(s->gravity);
    rb_body *b = rbt_body(s, "top", TUMBLE_MASS, I1, I2, I3, 0.1, -0.2, 0.3);
    double p0[4] = {0.9, 0.1, -0.3, 0.2}; /* normalised by the compiler */
    memcpy(b->p0, p0, sizeof p0);
    v3_set(b->v0, 0.5, -0.3, 0.2);
    v3_copy(b->w0, w0);
    return rbt_compile(s);
}

/* Newton-Euler itself, before any integration: with w' = (1, 0.1, -2) and J' = diag(1, 2, 3),
 * J' w'dot = -w' x J' w' gives by hand
 *   w'dot1 = (I2 - I3) w2 w3 / I1 = (-1)(0.1)(-2) / 1 = 0.2
 *   w'dot2 = (I3 - I1) w3 w1 / I2 = (2)(-2)(1) / 2   = -2
 *   w'dot3 = (I1 - I2) w1 w2 / I3 = (-1)(1)(0.1) / 3 = -1/30
 * and rddot = 0 exactly (no force). Tolerance: a few ulps of O(1) numbers. */
static void test_euler_equations_hand_values(void **state)
{
    (void)state;
    const double w0[3] = {1.0, 0.1, -2.0};
    rb_model *m = tumbler(1, 2, 3, w0);
    rb_data *d = rb_data_make(m);
    assert_int_equal(rb_rhs(m, d, 0.0, d->y, d->ydot), 0);
    const double *vd = d->ydot + m->nq;
    for (int k = 0; k < 3; k++)
        assert_true(vd[k] == 0.0);
    assert_near(vd[3], 0.2, 1e-15);
    assert_near(vd[4], -2.0, 1e-15);
    assert_near(vd[5], -1.0 / 30.0, 1e-15);
    /* rdot = v exactly */
    for (int k = 0; k < 3; k++)
        assert_true(d->ydot[k] == m->body[0].v0[k]);
    rb_data_free(d);
    rb_model_free(m);
}

typedef struct invariants {
    double T;    /* kinetic energy */
    double H[3]; /* angular momentum about the world origin */
    double P[3]; /* linear momentum */
} invariants;

static invariants invariants_of(const rb_model *m, rb_data *d)
{
    rb_energy_t e;
    rb_energy(m, d, &e);
    invariants iv;
    iv.T = e.kinetic;
    v3_copy(iv.H, e.angular);
    v3_copy(iv.P, e.momentum);
    return iv;
}

/* Torque-free asymmetric body over 10 s, checked every second. Tolerances:
 *   energy and |H| relative 1e-6 (the brief; the integrators at rtol 1e-10 reach ~1e-9, see
 *   the measured values in the report), |p| = 1 to 1e-12 (the output is renormalised),
 *   linear momentum: rddot is exactly 0, so every stage derivative of v is 0 and v never
 *   changes: exact for Dormand-Prince (explicit stages), 1 ulp of |P| allowed for BDF, whose
 *   pivoted dense Newton solve may mix in round-off (measured exact as well).
 *   Position r = r0 + v0 t: limited by the integrators' error, 1e-8 m. */
static void tumble_run(int method, const char *name, double ptol)
{
    const double w0[3] = {1.0, 0.1, -2.0};
    rb_model *m = tumbler(1, 2, 3, w0);
    rb_data *d = rb_data_make(m);
    invariants i0 = invariants_of(m, d);
    double P0n = v3_norm(i0.P), H0n = v3_norm(i0.H);
    double eT = 0, eH = 0, eP = 0, er = 0;
    for (int s = 1; s <= 10; s++) {
        assert_int_equal(rb_reference_integrate_method(m, d, (double)s, 1e-10, 1e-12, method), 0);
        const double *p = d->y + 3;
        assert_near(sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]), 1.0, 1e-12);
        invariants iv = invariants_of(m, d);
        eT = fmax(eT, fabs(iv.T - i0.T) / i0.T);
        eH = fmax(eH, rbt_dist3(iv.H, i0.H) / H0n);
        eP = fmax(eP, rbt_dist3(iv.P, i0.P) / P0n);
        double rx[3];
        for (int k = 0; k < 3; k++)
            rx[k] = m->body[0].r0[k] + m->body[0].v0[k] * d->t;
        er = fmax(er, rbt_dist3(d->y, rx));
    }
    print_message("%s tumbling 10 s: energy %.2e, |dH|/|H| %.2e, |dP|/|P| %.2e, r %.2e m, "
                  "%ld rhs\n",
                  name, eT, eH, eP, er, d->nrhs);
    assert_below(eT, 1e-6);
    assert_below(eH, 1e-6);
    assert_below(eP, ptol);
    assert_below(er, 1e-8);
    rb_data_free(d);
    rb_model_free(m);
}

static void test_tumbling_invariants_bdf(void **state)
{
    (void)state;
    tumble_run(RB_REF_BDF, "BDF", 2.3e-16);
}

static void test_tumbling_invariants_dopri(void **state)
{
    (void)state;
    tumble_run(RB_REF_DORMAND_PRINCE, "Dormand-Prince", 0.0);
}

/* Symmetric top, J' = diag(1.5, 1.5, 0.8), w'(0) = (1, 0.1, -2). Euler's equations give
 * w'3 = const and, with W = (I3 - I1) / I1 w'3,
 *   w'1 = w1(0) cos Wt - w2(0) sin Wt,   w'2 = w1(0) sin Wt + w2(0) cos Wt.
 * Compared every second over 10 s (W t up to 9.3 rad) to 1e-6 rad/s (the brief); Dormand-Prince
 * at rtol 1e-10. */
static void test_symmetric_top_closed_form(void **state)
{
    (void)state;
    const double I1 = 1.5, I3 = 0.8, w0[3] = {1.0, 0.1, -2.0};
    rb_model *m = tumbler(I1, I1, I3, w0);
    rb_data *d = rb_data_make(m);
    double W = (I3 - I1) / I1 * w0[2], err = 0;
    for (int s = 1; s <= 10; s++) {
        assert_int_equal(
            rb_reference_integrate_method(m, d, (double)s, 1e-10, 1e-12, RB_REF_DORMAND_PRINCE), 0);
        double t = d->t, c = cos(W * t), sn = sin(W * t);
        double wx[3] = {w0[0] * c - w0[1] * sn, w0[0] * sn + w0[1] * c, w0[2]};
        err = fmax(err, rbt_dist3(d->y + m->nq + 3, wx));
        /* w'dot3 = (I1 - I2) w1 w2 / I3 is zero up to the rounding of I1 w1 w2 - I2 w2 w1 */
        assert_near(d->y[m->nq + 5], w0[2], 1e-14);
    }
    print_message("symmetric top: max |w' - closed form| = %.2e rad/s over 10 s\n", err);
    assert_below(err, 1e-6);
    rb_data_free(d);
    rb_model_free(m);
}

/* ---- gravity --------------------------------------------------------------------------------- */

/* A spinning body in free fall under a general gravity vector: r(t) = r0 + v0 t + g t^2 / 2 and
 * v(t) = v0 + g t. RK4 is exact for polynomials of degree <= 4, so only round-off remains:
 * 1e-9 m (the brief) over 2 s with h = 0.01 s; measured ~1e-14. The spin must not couple. */
static void test_free_fall(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    v3_set(s->gravity, 0.3, -0.2, -9.81);
    rb_body *b = rbt_body(s, "stone", 3.0, 0.2, 0.3, 0.4, 1.0, 2.0, 3.0);
    v3_set(b->v0, 4.0, -1.0, 6.0);
    v3_set(b->w0, 2.0, -1.0, 3.0);
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    const double *g = m->gravity, *r0 = m->body[0].r0, *v0 = m->body[0].v0;
    double er = 0, ev = 0;
    for (int k = 0; k < 20; k++) {
        rbt_rk4(m, d, 0.01, 10);
        double t = d->t, rx[3], vx[3];
        for (int i = 0; i < 3; i++) {
            rx[i] = r0[i] + v0[i] * t + 0.5 * g[i] * t * t;
            vx[i] = v0[i] + g[i] * t;
        }
        er = fmax(er, rbt_dist3(d->y, rx));
        ev = fmax(ev, rbt_dist3(d->y + m->nq, vx));
    }
    print_message("free fall, RK4 2 s: |r - exact| %.2e m, |v - exact| %.2e m/s\n", er, ev);
    assert_near(d->t, 2.0, 1e-12);
    assert_below(er, 1e-9);
    assert_below(ev, 1e-9);
    rb_data_free(d);
    rb_model_free(m);
}

/* ---- quaternion kinematics ------------------------------------------------------------------- */

/* p(t) = p0 * q(w' t) (Hamilton product; a rotation about the body-fixed axis w') is the exact
 * motion with constant body angular velocity w', since A(p0 * q) = A(p0) A(q). Its derivative
 * at t = 0 from a fourth-order central difference with h = 1e-3 (truncation ~ h^4 |w'|^5 / 30
 * ~ 1e-12, round-off ~ 1e-16 / h) must equal the rate rb_rhs writes, 1/2 L(p0)^T w', to 1e-10.
 * Also the inverse maps of a.1: w' = 2 L pdot and w = 2 G pdot = A w' (d->omega). */
static void motion_at(double *p, const double *p0, const double *w, double t)
{
    double phi[3], q[4];
    v3_scale(phi, w, t);
    quat_from_rotvec(q, phi);
    quat_mul(p, p0, q);
}

static void test_quaternion_rate(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    rbt_body(s, "b", 1.0, 1, 2, 3, 0, 0, 0);
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    double *y = malloc(sizeof(double) * (size_t)m->ny), *yd = malloc(sizeof(double) * 13);
    for (int trial = 0; trial < 20; trial++) {
        double p0[4], w[3];
        for (int k = 0; k < 4; k++)
            p0[k] = rbt_rand();
        quat_normalize(p0);
        v3_set(w, 2 * rbt_rand(), 2 * rbt_rand(), 2 * rbt_rand());
        memset(y, 0, sizeof(double) * (size_t)m->ny);
        memcpy(y + 3, p0, sizeof p0);
        v3_copy(y + m->nq + 3, w);
        assert_int_equal(rb_rhs(m, d, 0.0, y, yd), 0);
        const double h = 1e-3;
        double pp1[4], pm1[4], pp2[4], pm2[4];
        motion_at(pp1, p0, w, h), motion_at(pm1, p0, w, -h);
        motion_at(pp2, p0, w, 2 * h), motion_at(pm2, p0, w, -2 * h);
        for (int k = 0; k < 4; k++) {
            double fd = (8 * (pp1[k] - pm1[k]) - (pp2[k] - pm2[k])) / (12 * h);
            assert_near(yd[3 + k], fd, 1e-10);
        }
        /* w' = 2 L pdot and w = 2 G pdot, L and G of a.1 written out */
        const double *pd = yd + 3, e0 = p0[0], e1 = p0[1], e2 = p0[2], e3 = p0[3];
        double L[12] = {-e1, e0, e3, -e2, -e2, -e3, e0, e1, -e3, e2, -e1, e0};
        double G[12] = {-e1, e0, -e3, e2, -e2, e3, e0, -e1, -e3, -e2, e1, e0};
        for (int r = 0; r < 3; r++) {
            double wl = 0, wg = 0;
            for (int c = 0; c < 4; c++)
                wl += 2 * L[4 * r + c] * pd[c], wg += 2 * G[4 * r + c] * pd[c];
            assert_near(wl, w[r], 1e-14);
            assert_near(wg, d->omega[r], 1e-14);
        }
        /* a non-unit p: the rate is linear in p (L(c p) = c L(p)) and p . pdot = 0, so the exact
         * flow keeps |p|, and the rotation used (A(p/|p|)) is unchanged */
        double R0[9];
        memcpy(R0, d->R, sizeof R0);
        double yd1[4];
        memcpy(yd1, yd + 3, sizeof yd1);
        for (int k = 0; k < 4; k++)
            y[3 + k] = 1.7 * p0[k];
        assert_int_equal(rb_rhs(m, d, 0.0, y, yd), 0);
        double dot = 0;
        for (int k = 0; k < 4; k++) {
            assert_near(yd[3 + k], 1.7 * yd1[k], 1e-15);
            dot += y[3 + k] * yd[3 + k];
        }
        assert_near(dot, 0.0, 1e-15);
        for (int k = 0; k < 9; k++)
            assert_near(d->R[k], R0[k], 1e-15);
    }
    free(y), free(yd);
    rb_data_free(d);
    rb_model_free(m);
}

/* ---- reset and the non-finite guard ---------------------------------------------------------- */

/* Two bodies joined by a spring, in gravity, one with an input-driven actuator. After stepping,
 * changing inputs and provoking a warning, rb_data_reset gives back the state of rb_data_make
 * bit for bit (t, y, inputs, counters), and the same run from it repeats bit for bit. */
static void test_reset_restores_initial_state(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    int in = rb_spec_add_input(s, "push");
    rb_body *a = rbt_body(s, "a", 2.0, 0.1, 0.2, 0.3, 0, 0, 0);
    double pa[4] = {2.0, 0.4, 0.0, -0.2}; /* not unit: the compiler normalises */
    memcpy(a->p0, pa, sizeof pa);
    v3_set(a->v0, 0.1, 0.2, 0.3);
    v3_set(a->w0, 1.0, -2.0, 0.5);
    rbt_body(s, "b", 1.0, 0.1, 0.1, 0.1, 0.5, 0, 0);
    rb_force *f = rb_spec_add_force(s, "spring", RB_FORCE_TSDA, 0, 1);
    f->k = 100, f->c = 2, f->actuator = 5;
    f->drive.kind = RB_DRIVE_INPUT, f->drive.a[1] = 1.0, f->drive.channel = in;
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    size_t ny = (size_t)m->ny;
    double *y0 = malloc(sizeof(double) * ny), *y1 = malloc(sizeof(double) * ny);
    memcpy(y0, d->y, sizeof(double) * ny);
    /* the initial state is the spec's, with p0 normalised */
    double n = sqrt(4.0 + 0.16 + 0.04);
    for (int k = 0; k < 4; k++)
        assert_near(y0[3 + k], pa[k] / n, 1e-16);
    for (int k = 0; k < 3; k++) {
        assert_true(y0[k] == m->body[0].r0[k]);
        assert_true(y0[m->nq + k] == m->body[0].v0[k]);
        assert_true(y0[m->nq + 3 + k] == m->body[0].w0[k]);
    }
    rbt_rk4(m, d, 1e-3, 50);
    d->input[in] = 3.0, d->input_rate[in] = 1.0, d->input_t0 = 0.05;
    rbt_rk4(m, d, 1e-3, 50);
    memcpy(y1, d->y, sizeof(double) * ny);
    d->y[0] = NAN;
    assert_true(rb_rhs(m, d, d->t, d->y, d->ydot) > 0);
    assert_true(d->warning[RB_WARN_NONFINITE] > 0);

    rb_data_reset(m, d);
    assert_true(d->t == 0.0 && d->input_t0 == 0.0);
    assert_memory_equal(d->y, y0, sizeof(double) * ny);
    /* the outputs too are those of a fresh rb_data_make */
    rb_data *fresh = rb_data_make(m);
    size_t nb1 = (size_t)m->nbody + 1;
    assert_memory_equal(d->R, fresh->R, 9 * nb1 * sizeof(double));
    assert_memory_equal(d->omega, fresh->omega, 3 * nb1 * sizeof(double));
    assert_memory_equal(d->frc, fresh->frc, 3 * nb1 * sizeof(double));
    assert_memory_equal(d->trq, fresh->trq, 3 * nb1 * sizeof(double));
    assert_memory_equal(d->acc, fresh->acc, 6 * nb1 * sizeof(double));
    assert_memory_equal(d->ydot, fresh->ydot, ny * sizeof(double));
    rb_data_free(fresh);
    assert_true(d->input[in] == 0.0 && d->input_rate[in] == 0.0);
    assert_int_equal(d->nrhs, 0);
    assert_int_equal(d->nstep, 0);
    for (int w = 0; w < RB_WARN_COUNT; w++)
        assert_int_equal(d->warning[w], 0);
    /* the same run again */
    rbt_rk4(m, d, 1e-3, 50);
    d->input[in] = 3.0, d->input_rate[in] = 1.0, d->input_t0 = 0.05;
    rbt_rk4(m, d, 1e-3, 50);
    assert_memory_equal(d->y, y1, sizeof(double) * ny);
    free(y0), free(y1);
    rb_data_free(d);
    rb_model_free(m);
}

/* The same for a pendulum on an ideal revolute joint (the constraint solve and its workspace):
 * after reset, the run repeats bit for bit, multipliers included. */
static void test_reset_ideal_joint_repeats(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    rb_body *b = rbt_body(s, "arm", 1.0, 0.1, 0.1, 0.01, 0.5, 0, 0);
    v3_set(b->w0, 0, 2, 0), v3_set(b->v0, 0, 0, -1);
    rb_joint *j = rb_spec_add_joint(s, "pin", RB_JOINT_REVOLUTE, RB_IDEAL, RB_GROUND, 0);
    v3_set(j->ai, 0, 1, 0), v3_set(j->aj, 0, 1, 0);
    v3_set(j->sj, -0.5, 0, 0);
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    size_t ny = (size_t)m->ny, nc = (size_t)m->nconstr;
    double *y1 = malloc(sizeof(double) * ny), *l1 = malloc(sizeof(double) * nc);
    rbt_rk4(m, d, 1e-3, 200);
    memcpy(y1, d->y, sizeof(double) * ny);
    memcpy(l1, d->lambda, sizeof(double) * nc);
    rb_data_reset(m, d);
    for (size_t k = 0; k < nc; k++)
        assert_true(d->lambda[k] == 0.0 && d->phi[k] == 0.0);
    rbt_rk4(m, d, 1e-3, 200);
    assert_memory_equal(d->y, y1, sizeof(double) * ny);
    assert_memory_equal(d->lambda, l1, sizeof(double) * nc);
    free(y1), free(l1);
    rb_data_free(d);
    rb_model_free(m);
}

/* A NaN or Inf anywhere in the state: rb_rhs returns > 0, counts one RB_WARN_NONFINITE per call,
 * and does not crash; a finite state afterwards returns 0 and counts nothing. Free bodies
 * (Newton-Euler) and an ideal-joint model (the constraint solve). */
static void nonfinite_run(rb_model *m)
{
    rb_data *d = rb_data_make(m);
    size_t ny = (size_t)m->ny;
    double *y = malloc(sizeof(double) * ny), *yd = malloc(sizeof(double) * ny);
    assert_int_equal(rb_rhs(m, d, 0.0, d->y, yd), 0);
    assert_int_equal(d->warning[RB_WARN_NONFINITE], 0);
    const int where[] = {0, 4, m->nq + 1, m->nq + 5};
    const double bad[] = {NAN, INFINITY, NAN, -INFINITY};
    for (int k = 0; k < 4; k++) {
        memcpy(y, d->y, sizeof(double) * ny);
        y[where[k]] = bad[k];
        assert_true(rb_rhs(m, d, 0.0, y, yd) > 0);
        assert_int_equal(d->warning[RB_WARN_NONFINITE], k + 1);
    }
    assert_int_equal(rb_rhs(m, d, 0.0, d->y, yd), 0);
    assert_int_equal(d->warning[RB_WARN_NONFINITE], 4);
    free(y), free(yd);
    rb_data_free(d);
    rb_model_free(m);
}

static void test_nonfinite_state(void **state)
{
    (void)state;
    const double w0[3] = {1.0, 0.1, -2.0};
    nonfinite_run(tumbler(1, 2, 3, w0));

    rb_spec *s = rb_spec_new();
    rbt_body(s, "arm", 1.0, 0.1, 0.1, 0.01, 0.5, 0, 0);
    rb_joint *j = rb_spec_add_joint(s, "pin", RB_JOINT_REVOLUTE, RB_IDEAL, RB_GROUND, 0);
    v3_set(j->ai, 0, 1, 0), v3_set(j->aj, 0, 1, 0);
    v3_set(j->sj, -0.5, 0, 0);
    nonfinite_run(rbt_compile(s));
}

#define SPIN_I  1.1   /* the wheels' spin inertia (kg m^2) */
#define SPIN_T0 300.0 /* axle torques (N m) */
#define SPIN_T1 120.0

/* The two wheels, axle torques T0 and T1, the rotor a, and one right-hand side; joints: 0 free,
 * 1 each on a revolute joint about its axle, 2 the same but wheel 0's about its x axis (its
 * spin locked). Wheel 1 is turned 90 deg about z (its axle along the world's -x) when rotate. */
static rb_model *spin_pair(int joints, int rotate, double a, rb_data **out)
{
    rb_spec *s = rb_spec_new();
    v3_zero(s->gravity);
    rbt_body(s, "wl", 10.0, 0.6, SPIN_I, 0.6, 0, 0.8, 0);
    rb_body *b1 = rbt_body(s, "wr", 10.0, 0.6, SPIN_I, 0.6, 0, -0.8, 0);
    const double q90[4] = {sqrt(0.5), 0, 0, sqrt(0.5)};
    if (rotate) memcpy(b1->p0, q90, sizeof q90);
    for (int k = 0; k < 2; k++) {
        rb_force *f = rb_spec_add_force(s, k ? "t1" : "t0", RB_FORCE_POINT, k, -1);
        f->body_frame = 1, f->torque[1] = k ? SPIN_T1 : SPIN_T0;
        if (!joints) continue;
        rb_joint *j =
            rb_spec_add_joint(s, k ? "p1" : "p0", RB_JOINT_REVOLUTE, RB_IDEAL, RB_GROUND, k);
        v3_set(j->ai, 0, 1, 0), v3_set(j->aj, 0, 1, 0);
        if (k && rotate) v3_set(j->ai, -1, 0, 0); /* ground's axis: body 1's y in the world */
        if (!k && joints == 2) v3_set(j->ai, 1, 0, 0), v3_set(j->aj, 1, 0, 0);
        v3_set(j->si, 0, k ? -0.8 : 0.8, 0);
    }
    int ch = rb_spec_add_input(s, "rotor");
    s->spin.body[0] = 0, s->spin.body[1] = 1, s->spin.input = ch;
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    d->input[ch] = a;
    assert_int_equal(rb_rhs(m, d, 0.0, d->y, d->ydot), 0);
    *out = d;
    return m;
}

/* Two wheels of spin inertia I with a rotor a on (w'_0 + w'_1): the mass matrix on the spins is
 * [I + a, a; a, I + a], so under axle torques T0, T1 the common mode is
 * alpha_0 + alpha_1 = (T0 + T1) / (I + 2 a) and the differential one alpha_0 - alpha_1 =
 * (T0 - T1) / I (an open differential's: the engine does not turn). Free (Newton-Euler) or on
 * revolute joints about the axles (the constraint solve's closed form). Tolerance: rounding of
 * O(100) numbers (1e-12), 1e-9 through the regularised KKT solve. */
static void spin_pair_check(int joints, double a)
{
    const double I = SPIN_I, T0 = SPIN_T0, T1 = SPIN_T1;
    rb_data *d;
    rb_model *m = spin_pair(joints, 1, a, &d);
    const double *vd = d->ydot + m->nq, tol = joints ? 1e-9 : 1e-12;
    double sum = vd[4] + vd[6 + 4], dif = vd[4] - vd[6 + 4];
    printf("spin pair (%s, a = %g): alpha %.9f %.9f, sum %.9f (expect %.9f), diff %.9f (%.9f)\n",
           joints ? "revolute joints" : "free", a, vd[4], vd[10], sum, (T0 + T1) / (I + 2 * a), dif,
           (T0 - T1) / I);
    assert_near(sum, (T0 + T1) / (I + 2 * a), tol * 100);
    assert_near(dif, (T0 - T1) / I, tol * 100);
    for (int k = 0; k < 2; k++) /* nothing but the spins moves */
        assert_near(vd[6 * k + 3], 0.0, tol), assert_near(vd[6 * k + 5], 0.0, tol);
    rb_data_free(d);
    rb_model_free(m);
}

/* The constraint solve's general path: wheel 0's joint is a revolute about its x axis, so it
 * cannot spin (the closed form does not apply); wheel 1 spins with the rotor alone,
 * alpha_1 = T1 / (I + a), and wheel 0's axle acceleration is 0. */
static void spin_locked_check(double a)
{
    rb_data *d;
    rb_model *m = spin_pair(2, 0, a, &d);
    const double *vd = d->ydot + m->nq;
    printf("spin pair, wheel 0 locked (a = %g): alpha %.3g %.9f (expect 0, %.9f)\n", a, vd[4],
           vd[10], SPIN_T1 / (SPIN_I + a));
    assert_near(vd[4], 0.0, 1e-7);
    assert_near(vd[10], SPIN_T1 / (SPIN_I + a), 1e-7);
    rb_data_free(d);
    rb_model_free(m);
}

static void test_spin_coupling(void **state)
{
    (void)state;
    spin_locked_check(8.4);
    spin_pair_check(0, 0.0);
    spin_pair_check(0, 8.4); /* I_e (i_g i_f)^2 / 4 of the family car in first gear */
    spin_pair_check(1, 0.0);
    spin_pair_check(1, 8.4);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_euler_equations_hand_values),
        cmocka_unit_test(test_tumbling_invariants_bdf),
        cmocka_unit_test(test_tumbling_invariants_dopri),
        cmocka_unit_test(test_symmetric_top_closed_form),
        cmocka_unit_test(test_free_fall),
        cmocka_unit_test(test_quaternion_rate),
        cmocka_unit_test(test_reset_restores_initial_state),
        cmocka_unit_test(test_reset_ideal_joint_repeats),
        cmocka_unit_test(test_nonfinite_state),
        cmocka_unit_test(test_spin_coupling),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
