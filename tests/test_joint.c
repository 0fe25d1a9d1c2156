/* test_joint.c: the ideal joints (joint.c) through rb_constraint_eval (dense D in w' form).
 *
 * For every joint type, with the ground as body i, as body j, or between two bodies, and with
 * every drive the compiler accepts (a moving point P_i, the rack of a tie rod; a driven length;
 * a driven angle), the bodies follow a prescribed smooth motion: r(t) sines, and
 * A(t) = A0 R(u1, th1) R(u2, th2) R(u3, th3) with analytic w' and w'dot. Along it,
 *     Phi_dot  = D v + Phi_t          (v = [rdot, w'])
 *     Phi_ddot = D vdot - gamma       (vdot = [rddot, w'dot])
 * are checked against fourth-order central differences of Phi(t). The motions are arbitrary,
 * so the check holds off the constraint manifold (as gamma must, for Baumgarte); it is also run
 * through an assembled pose (Phi = 0, velocities off the manifold), and along exact motions of
 * the driven joints (Phi = 0 for all t) where Phi_dot and Phi_ddot must vanish outright.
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

/* ---- prescribed motions -------------------------------------------------------------------- */

/* r(t) = r0 + ra sin(rw t + rph); A(t) = A(p0) R(u1, th1) R(u2, th2) R(u3, th3) with
 * th_k = tb t + ta sin(tw t + tph). */
typedef struct motion {
    double r0[3], ra[3], rw[3], rph[3];
    double p0[4];
    double u[3][3];
    double tb[3], ta[3], tw[3], tph[3];
} motion;

static void motion_random(motion *mo)
{
    for (int k = 0; k < 3; k++) {
        mo->r0[k] = rbt_rand();
        mo->ra[k] = 0.5 * rbt_rand();
        mo->rw[k] = 2.0 + rbt_rand();
        mo->rph[k] = 3.0 * rbt_rand();
        rbt_rand_unit(mo->u[k]);
        mo->tb[k] = 0.8 * rbt_rand();
        mo->ta[k] = rbt_rand();
        mo->tw[k] = 2.0 + rbt_rand();
        mo->tph[k] = 3.0 * rbt_rand();
    }
    rbt_rand_quat(mo->p0);
}

/* A motion at rest in the given pose (velocities and accelerations zero). */
static void motion_still(motion *mo, const double *r, const double *p)
{
    memset(mo, 0, sizeof *mo);
    v3_copy(mo->r0, r);
    memcpy(mo->p0, p, 4 * sizeof(double));
    for (int k = 0; k < 3; k++)
        mo->u[k][k] = 1.0, mo->rw[k] = mo->tw[k] = 1.0;
}

/* Pose, velocities [rdot, w'] and accelerations [rddot, w'dot] at t (any output may be NULL).
 * w' = sum_k th_k' c_k with c_k = (R_k+1 ... R_3)^T u_k; c_k' = -W_k x c_k where
 * W_k = sum_{m>k} th_m' c_m is the body-frame rate of R_k+1 ... R_3. */
static void motion_eval(const motion *mo, double t, double *r, double *p, double *v, double *vdot)
{
    double th[3], thd[3], thdd[3], R[3][9], q[4], qk[4], tmp[4];
    for (int k = 0; k < 3; k++) {
        double s = sin(mo->rw[k] * t + mo->rph[k]), c = cos(mo->rw[k] * t + mo->rph[k]);
        if (r) r[k] = mo->r0[k] + mo->ra[k] * s;
        if (v) v[k] = mo->ra[k] * mo->rw[k] * c;
        if (vdot) vdot[k] = -mo->ra[k] * mo->rw[k] * mo->rw[k] * s;
        s = sin(mo->tw[k] * t + mo->tph[k]), c = cos(mo->tw[k] * t + mo->tph[k]);
        th[k] = mo->tb[k] * t + mo->ta[k] * s;
        thd[k] = mo->tb[k] + mo->ta[k] * mo->tw[k] * c;
        thdd[k] = -mo->ta[k] * mo->tw[k] * mo->tw[k] * s;
    }
    memcpy(q, mo->p0, sizeof q);
    for (int k = 0; k < 3; k++) {
        double rv[3];
        v3_scale(rv, mo->u[k], th[k]);
        quat_from_rotvec(qk, rv);
        quat_to_mat(R[k], qk);
        quat_mul(tmp, q, qk);
        memcpy(q, tmp, sizeof q);
    }
    if (p) memcpy(p, q, sizeof q);
    double c[3][3], W[3][3], w[3] = {0, 0, 0}, wd[3] = {0, 0, 0};
    v3_copy(c[2], mo->u[2]);
    m3_tmulv(c[1], R[2], mo->u[1]);
    m3_tmulv(c[0], R[1], mo->u[0]);
    m3_tmulv(c[0], R[2], c[0]);
    v3_zero(W[2]);
    v3_scale(W[1], c[2], thd[2]);
    v3_copy(W[0], W[1]);
    v3_axpy(W[0], thd[1], c[1]);
    for (int k = 0; k < 3; k++) {
        double x[3];
        v3_axpy(w, thd[k], c[k]);
        v3_axpy(wd, thdd[k], c[k]);
        v3_cross(x, W[k], c[k]);
        v3_axpy(wd, -thd[k], x);
    }
    if (v) v3_copy(v + 3, w);
    if (vdot) v3_copy(vdot + 3, wd);
}

/* Shift the motion so that it passes through the pose (r, p) at time t0. */
static void motion_anchor(motion *mo, double t0, const double *r, const double *p)
{
    double r1[3], p1[4], pc[4], p0[4];
    memcpy(p0, mo->p0, sizeof p0);
    v3_zero(mo->r0);
    mo->p0[0] = 1, mo->p0[1] = mo->p0[2] = mo->p0[3] = 0;
    motion_eval(mo, t0, r1, p1, NULL, NULL);
    v3_sub(mo->r0, r, r1);
    pc[0] = p1[0], pc[1] = -p1[1], pc[2] = -p1[2], pc[3] = -p1[3];
    quat_mul(mo->p0, p, pc);
    (void)p0;
}

/* State y and vdot of the model's bodies at t. */
static void set_state(const rb_model *m, rb_data *d, const motion *mo, double t, double *vdot)
{
    for (int b = 0; b < m->nbody; b++)
        motion_eval(&mo[b], t, d->y + 7 * b, d->y + 7 * b + 3, d->y + m->nq + 6 * b,
                    vdot ? vdot + 6 * b : NULL);
    d->t = t;
    rb_kinematics(m, d, d->y);
}

/* ---- joint models --------------------------------------------------------------------------- */

enum { SIDE_GROUND_I = 0, SIDE_GROUND_J, SIDE_BODIES, SIDE_COUNT };
enum { DRIVE_NONE = -1 };

static const char *type_name[] = {"spherical", "cylindrical", "revolute", "translational",
                                  "distance"};
static const char *drive_name[] = {"point", "length", "angle"};
static const char *side_name[] = {"ground-body", "body-ground", "body-body"};

/* One joint of the given type between randomly posed bodies, assembled at t = 0: P_i and P_j
 * coincide (offset along the axis for cylindrical and translational, by a random vector for
 * distance), the axes agree, and every drive starts at u(0) = 0. */
static rb_model *joint_model(int type, int side, int target)
{
    rb_spec *s = rb_spec_new();
    int nb = side == SIDE_BODIES ? 2 : 1;
    for (int k = 0; k < nb; k++) {
        rb_body *b = rbt_body(s, k ? "b1" : "b0", 1.5 + k, 0.1, 0.2, 0.3, rbt_rand(), rbt_rand(),
                              rbt_rand());
        rbt_rand_quat(b->p0);
    }
    int bi = side == SIDE_GROUND_I ? RB_GROUND : 0;
    int bj = side == SIDE_GROUND_J ? RB_GROUND : (side == SIDE_GROUND_I ? 0 : 1);
    double ri[3], rj[3], Ai[9], Aj[9], P[3], Pj[3], a[3], h[3], off[3];
    rbt_spec_pose(s, bi, ri, Ai);
    rbt_spec_pose(s, bj, rj, Aj);
    v3_set(P, rbt_rand(), rbt_rand(), rbt_rand());
    rbt_rand_unit(a);
    rbt_rand_unit(h);
    v3_zero(off);
    if (type == RB_JOINT_CYLINDRICAL || type == RB_JOINT_TRANSLATIONAL) v3_scale(off, a, 0.3);
    if (type == RB_JOINT_DISTANCE) rbt_rand_unit(off), v3_scale(off, off, 0.7);
    v3_add(Pj, P, off);
    rb_joint *j = rb_spec_add_joint(s, "j", type, RB_IDEAL, bi, bj);
    double x[3];
    v3_sub(x, P, ri), m3_tmulv(j->si, Ai, x);
    v3_sub(x, Pj, rj), m3_tmulv(j->sj, Aj, x);
    m3_tmulv(j->ai, Ai, a);
    m3_tmulv(j->aj, Aj, a);
    m3_tmulv(j->hi, Ai, h);
    if (target != DRIVE_NONE) {
        double a1 = target == RB_DRIVE_ANGLE ? 0.6 : 0.2, a3 = 0.4;
        j->drive = (rb_drive){RB_DRIVE_SINE, {-a1 * sin(a3), a1, 2.3, a3}, 0};
        j->drive_target = target;
        rbt_rand_unit(j->drive_dir);
    }
    return rbt_compile(s);
}

/* Every (type, drive) pair the compiler accepts, with its expected row count. */
typedef struct jcase {
    int type, target, nrow;
} jcase;
static const jcase CASES[] = {
    {RB_JOINT_SPHERICAL, DRIVE_NONE, 3},
    {RB_JOINT_CYLINDRICAL, DRIVE_NONE, 4},
    {RB_JOINT_REVOLUTE, DRIVE_NONE, 5},
    {RB_JOINT_TRANSLATIONAL, DRIVE_NONE, 5},
    {RB_JOINT_DISTANCE, DRIVE_NONE, 1},
    {RB_JOINT_SPHERICAL, RB_DRIVE_POINT, 3},
    {RB_JOINT_CYLINDRICAL, RB_DRIVE_POINT, 4},
    {RB_JOINT_REVOLUTE, RB_DRIVE_POINT, 5},
    {RB_JOINT_TRANSLATIONAL, RB_DRIVE_POINT, 5},
    {RB_JOINT_DISTANCE, RB_DRIVE_POINT, 1}, /* the rack-driven tie rod (paper-data M1) */
    {RB_JOINT_DISTANCE, RB_DRIVE_LENGTH, 1},
    {RB_JOINT_REVOLUTE, RB_DRIVE_ANGLE, 6},
    {RB_JOINT_CYLINDRICAL, RB_DRIVE_ANGLE, 5},
};
#define NCASE ((int)(sizeof CASES / sizeof CASES[0]))

static void case_label(char *buf, size_t n, const jcase *c, int side)
{
    snprintf(buf, n, "%s%s%s, %s", type_name[c->type], c->target == DRIVE_NONE ? "" : " + ",
             c->target == DRIVE_NONE ? "" : drive_name[c->target], side_name[side]);
}

/* ---- the rate identities --------------------------------------------------------------------- */

#define NMAX 12 /* rows of one joint, at most 6 */

static void phi_at(const rb_model *m, rb_data *d, const motion *mo, double t, double *phi)
{
    set_state(m, d, mo, t, NULL);
    rb_constraint_eval(m, d, t, phi, NULL, NULL, NULL);
}

/* Largest relative errors of Phi_dot = D v + Phi_t and Phi_ddot = D vdot - gamma at time t,
 * each row against its own scale (the sum of the magnitudes of its terms). */
static void rate_errors(const rb_model *m, rb_data *d, const motion *mo, double t, double *err_v,
                        double *err_a)
{
    int nc = m->nconstr, nv = m->nv;
    double f[5][NMAX], phi[NMAX], gamma[NMAX], phit[NMAX], D[NMAX * 12], vdot[12];
    RB_ASSERT(nc <= NMAX && nv <= 12);
    /* fourth-order central differences, h = 1e-3: truncation h^4 Phi^(5)/30 ~ 1e-11 and
     * h^4 Phi^(6)/90 ~ 1e-10, rounding 1e-16/h ~ 1e-13 and 1e-16/h^2 ~ 1e-9 (|Phi| ~ 1) */
    const double h = 1e-3;
    for (int k = -2; k <= 2; k++)
        phi_at(m, d, mo, t + k * h, f[k + 2]);
    set_state(m, d, mo, t, vdot);
    rb_constraint_eval(m, d, t, phi, D, gamma, phit);
    const double *v = d->y + m->nq;
    *err_v = *err_a = 0.0;
    for (int r = 0; r < nc; r++) {
        double fd1 = (8.0 * (f[3][r] - f[1][r]) - (f[4][r] - f[0][r])) / (12.0 * h);
        double fd2 = (-f[4][r] + 16.0 * f[3][r] - 30.0 * f[2][r] + 16.0 * f[1][r] - f[0][r]) /
                     (12.0 * h * h);
        double dv = 0, sv = 0, da = 0, sa = 0;
        for (int c = 0; c < nv; c++) {
            dv += D[r * nv + c] * v[c], sv += fabs(D[r * nv + c] * v[c]);
            da += D[r * nv + c] * vdot[c], sa += fabs(D[r * nv + c] * vdot[c]);
        }
        assert_true(fabs(phi[r] - f[2][r]) == 0.0); /* the same evaluation twice */
        double ev = fabs(fd1 - (dv + phit[r])) / (sv + fabs(phit[r]) + 1e-12);
        double ea = fabs(fd2 - (da - gamma[r])) / (sa + fabs(gamma[r]) + fabs(fd2) + 1e-12);
        if (ev > *err_v) *err_v = ev;
        if (ea > *err_a) *err_a = ea;
    }
}

/* Rates at an assembled pose (t = 0, Phi = 0) and along random off-manifold motions. */
static void check_case(const jcase *c, int side, double *worst_v, double *worst_a)
{
    char label[128];
    case_label(label, sizeof label, c, side);
    rb_model *m = joint_model(c->type, side, c->target);
    rb_data *d = rb_data_make(m);
    motion mo[2];
    for (int trial = 0; trial < 4; trial++) {
        double t = trial == 0 ? 0.0 : 0.37 * trial;
        for (int b = 0; b < m->nbody; b++) {
            motion_random(&mo[b]);
            if (trial == 0) motion_anchor(&mo[b], 0.0, m->body[b].r0, m->body[b].p0);
        }
        if (trial == 0) { /* the anchored motion really passes through the assembled pose */
            double phi[NMAX];
            phi_at(m, d, mo, 0.0, phi);
            for (int r = 0; r < m->nconstr; r++)
                assert_below(fabs(phi[r]), 1e-12);
        }
        double ev, ea;
        rate_errors(m, d, mo, t, &ev, &ea);
        if (ev > 1e-6 || ea > 1e-5)
            print_error("%s, trial %d: rel. error Phi_dot %.2e, Phi_ddot %.2e\n", label, trial, ev,
                        ea);
        /* tolerances: 1e-6 and 1e-5 are 1000x above the difference error estimated above; a
         * missing term of gamma or Phi_t is O(1) relative */
        assert_below(ev, 1e-6);
        assert_below(ea, 1e-5);
        if (ev > *worst_v) *worst_v = ev;
        if (ea > *worst_a) *worst_a = ea;
    }
    rb_data_free(d);
    rb_model_free(m);
}

/* ---- tests ------------------------------------------------------------------------------------
 */

/* The test's own kinematics: p_dot = 1/2 L(p)^T w' and d(w')/dt against differences. */
static void test_motion_generator(void **state)
{
    (void)state;
    motion mo;
    motion_random(&mo);
    const double t = 0.8, h = 1e-4;
    double p[4], v[6], a[6], pp[4], pm[4], vp[6], vm[6], pd[4];
    motion_eval(&mo, t, NULL, p, v, a);
    motion_eval(&mo, t + h, NULL, pp, vp, NULL);
    motion_eval(&mo, t - h, NULL, pm, vm, NULL);
    quat_rate(pd, p, v + 3);
    /* second-order central differences, h = 1e-4: error ~ h^2 f'''/6 ~ 1e-8 * O(10) */
    for (int k = 0; k < 4; k++)
        assert_below(fabs((pp[k] - pm[k]) / (2 * h) - pd[k]), 1e-6);
    for (int k = 0; k < 6; k++)
        assert_below(fabs((vp[k] - vm[k]) / (2 * h) - a[k]), 1e-6);
}

/* Row counts (and row offsets of consecutive joints) for every joint type and drive. */
static void test_row_counts(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    rbt_body(s, "b", 1, 1, 1, 1, 0, 0, 0);
    int total = 0;
    for (int c = 0; c < NCASE; c++) {
        char name[32];
        snprintf(name, sizeof name, "j%d", c);
        rb_joint *j = rb_spec_add_joint(s, name, CASES[c].type, RB_IDEAL, RB_GROUND, 0);
        j->length = 1.0;
        if (CASES[c].target != DRIVE_NONE) {
            j->drive = (rb_drive){RB_DRIVE_SINE, {0, 0.1, 1, 0}, 0};
            j->drive_target = CASES[c].target;
        }
        total += CASES[c].nrow;
    }
    rb_joint *bj = rb_spec_add_joint(s, "bush", RB_JOINT_REVOLUTE, RB_BUSHING, RB_GROUND, 0);
    bj->law[RB_DIR_RADIAL] = rbt_linear_law(s, "k", 1e5, 0);
    rb_model *m = rbt_compile(s);
    int row = 0;
    for (int c = 0; c < NCASE; c++) {
        assert_int_equal(m->joint[c].nrow, CASES[c].nrow);
        assert_int_equal(m->joint[c].row0, row);
        row += CASES[c].nrow;
    }
    assert_int_equal(m->joint[NCASE].nrow, 0); /* a bushing has no rows */
    assert_int_equal(m->nconstr, total);
    assert_int_equal(total, 3 + 4 + 5 + 5 + 1 + 3 + 4 + 5 + 5 + 1 + 1 + 6 + 5);
    rb_model_free(m);
}

/* Phi = 0 at the assembled initial pose of every case (h_j derived at compile time makes the
 * translational and angle rows vanish too); rounding of O(1) geometry: 1e-12. */
static void test_phi_zero_assembled(void **state)
{
    (void)state;
    for (int c = 0; c < NCASE; c++)
        for (int side = 0; side < SIDE_COUNT; side++) {
            rb_model *m = joint_model(CASES[c].type, side, CASES[c].target);
            rb_data *d = rb_data_make(m);
            double phi[NMAX];
            assert_int_equal(m->nconstr, CASES[c].nrow);
            rb_kinematics(m, d, d->y);
            rb_constraint_eval(m, d, 0.0, phi, NULL, NULL, NULL);
            for (int r = 0; r < m->nconstr; r++)
                assert_below(fabs(phi[r]), 1e-12);
            rb_data_free(d);
            rb_model_free(m);
        }
}

/* Phi_dot = D v + Phi_t (rel 1e-6) and Phi_ddot = D vdot - gamma (rel 1e-5) for every case. */
static void test_rates(void **state)
{
    (void)state;
    double wv = 0, wa = 0;
    for (int c = 0; c < NCASE; c++)
        for (int side = 0; side < SIDE_COUNT; side++)
            check_case(&CASES[c], side, &wv, &wa);
    printf("[ info     ] %d cases x 4 motions: max rel. error Phi_dot %.2e (tol 1e-6), "
           "Phi_ddot %.2e (tol 1e-5)\n",
           NCASE * SIDE_COUNT, wv, wa);
}

/* Exact motions of the driven joints (Phi = 0 for all t): D v + Phi_t and D vdot - gamma must
 * vanish to rounding (1e-12 of the O(1) terms), with no differencing:
 *   rack   the body translates with the driven point P_i = P_i0 + u(t) e (ground as body i);
 *   length the body translates along d with |d| = l0 + u(t);
 *   angle  the body turns about the revolute axis by u(t). */
static void test_exact_driven_motions(void **state)
{
    (void)state;
    const int targets[3] = {RB_DRIVE_POINT, RB_DRIVE_LENGTH, RB_DRIVE_ANGLE};
    const int types[3] = {RB_JOINT_DISTANCE, RB_JOINT_DISTANCE, RB_JOINT_REVOLUTE};
    for (int c = 0; c < 3; c++) {
        rb_model *m = joint_model(types[c], SIDE_GROUND_I, targets[c]);
        rb_data *d = rb_data_make(m);
        const rb_joint *j = &m->joint[0];
        const rb_body *b = &m->body[0];
        double A0[9], dir[3] = {0, 0, 0}, axis[3];
        quat_to_mat(A0, b->p0);
        m3_mulv(axis, A0, j->aj);
        if (targets[c] == RB_DRIVE_POINT) v3_copy(dir, j->drive_dir); /* ground frame = world */
        if (targets[c] == RB_DRIVE_LENGTH) {
            double Pj[3];
            m3_mulv(Pj, A0, j->sj);
            v3_add(Pj, Pj, b->r0);
            v3_sub(dir, Pj, j->si);
            v3_normalize(dir);
        }
        for (int q = 0; q < 5; q++) {
            double t = 0.21 * q, u, ud, udd, phi[6], D[6 * 6], gamma[6], phit[6], vdot[6];
            rb_drive_eval(&j->drive, d, t, &u, &ud, &udd);
            double *y = d->y, *v = d->y + m->nq;
            if (targets[c] == RB_DRIVE_ANGLE) {
                /* rotation by u about the world axis through P: r = P + R (r0 - P) */
                double rv[3], qu[4], Ru[9], arm[3], P[3], wa[3];
                v3_copy(P, j->si);
                v3_scale(rv, axis, u);
                quat_from_rotvec(qu, rv);
                quat_to_mat(Ru, qu);
                quat_mul(y + 3, qu, b->p0);
                v3_sub(arm, b->r0, P);
                m3_mulv(arm, Ru, arm);
                v3_add(y, P, arm);
                double w[3], al[3], Anew[9];
                v3_scale(w, axis, ud);
                v3_scale(al, axis, udd);
                v3_cross(v, w, arm);
                quat_to_mat(Anew, y + 3);
                m3_tmulv(v + 3, Anew, w);
                v3_cross(vdot, al, arm); /* a = al x arm + w x (w x arm) */
                v3_cross(wa, w, v);
                v3_add(vdot, vdot, wa);
                m3_tmulv(vdot + 3, Anew, al); /* w'dot = A^T alpha (axis fixed) */
            } else {
                memcpy(y + 3, b->p0, 4 * sizeof(double));
                for (int k = 0; k < 3; k++) {
                    y[k] = b->r0[k] + u * dir[k];
                    v[k] = ud * dir[k];
                    vdot[k] = udd * dir[k];
                }
                v3_zero(v + 3);
                v3_zero(vdot + 3);
            }
            rb_kinematics(m, d, d->y);
            rb_constraint_eval(m, d, t, phi, D, gamma, phit);
            for (int r = 0; r < m->nconstr; r++) {
                double dv = phit[r], da = -gamma[r];
                for (int k = 0; k < 6; k++)
                    dv += D[6 * r + k] * v[k], da += D[6 * r + k] * vdot[k];
                assert_below(fabs(phi[r]), 1e-12);
                assert_below(fabs(dv), 1e-12);
                assert_below(fabs(da), 1e-12);
            }
        }
        rb_data_free(d);
        rb_model_free(m);
    }
}

/* Bodies at rest: gamma = 0 and Phi_t = 0 without drives (every term of gamma is quadratic in
 * the velocities); with a drive, a body at rest still sees Phi_t != 0. Exact zeros. */
static void test_rest_terms(void **state)
{
    (void)state;
    for (int c = 0; c < NCASE; c++) {
        rb_model *m = joint_model(CASES[c].type, SIDE_BODIES, CASES[c].target);
        rb_data *d = rb_data_make(m);
        motion mo[2];
        for (int b = 0; b < 2; b++)
            motion_still(&mo[b], m->body[b].r0, m->body[b].p0);
        double phi[NMAX], gamma[NMAX], phit[NMAX], D[NMAX * 12];
        set_state(m, d, mo, 0.3, NULL);
        rb_constraint_eval(m, d, 0.3, phi, D, gamma, phit);
        double sphit = 0;
        for (int r = 0; r < m->nconstr; r++) {
            if (CASES[c].target == DRIVE_NONE) {
                assert_true(gamma[r] == 0.0);
                assert_true(phit[r] == 0.0);
            }
            sphit += fabs(phit[r]);
        }
        if (CASES[c].target != DRIVE_NONE) assert_true(sphit > 1e-3);
        rb_data_free(d);
        rb_model_free(m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_motion_generator),     cmocka_unit_test(test_row_counts),
        cmocka_unit_test(test_phi_zero_assembled),   cmocka_unit_test(test_rates),
        cmocka_unit_test(test_exact_driven_motions), cmocka_unit_test(test_rest_terms),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
