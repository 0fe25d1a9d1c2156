/* test_constraint.c: the constrained dynamics (constraint.c): the sparse regularised KKT solve,
 * Baumgarte stabilisation, reactions, redundant constraints and assembly.
 *
 * References: conservation of energy and Phi = 0 along free motions; the analytic period of a
 * physical pendulum; statics of a determinate beam; the same mechanism without its redundant
 * rows; a dense Gaussian elimination of the same KKT system in w' form, built from
 * rb_constraint_eval in the test. All runs use the plain RK4 of rb_test_util (not integrator.c)
 * with the default Baumgarte alpha = beta = 10 s^-1.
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
#include "rb_internal.h" /* rb_kkt_row_eps, rb_kkt_plan_regularize: the plan, white-box */
#include "rb_math.h"
#include "rb_test_util.h"

#define INFO(...) printf("[ info     ] " __VA_ARGS__)

/* ---- helpers ----------------------------------------------------------------------------------
 */

/* Inertia Q diag(a, b, c) Q^T with random principal axes Q. */
static void set_inertia(rb_body *b, double a, double bb, double c)
{
    double p[4], Q[9], D[3] = {a, bb, c};
    rbt_rand_quat(p);
    quat_to_mat(Q, p);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double s = 0;
            for (int k = 0; k < 3; k++)
                s += Q[3 * i + k] * D[k] * Q[3 * j + k];
            b->inertia[3 * i + j] = s;
        }
}

/* Joint geometry from world data at the spec's initial poses: P_i = Pi, P_j = Pj, both axes
 * along the world axis a, reference h (made perpendicular by the compiler). */
static void place_joint(const rb_spec *s, rb_joint *j, const double *Pi, const double *Pj,
                        const double *a, const double *h)
{
    double ri[3], rj[3], Ai[9], Aj[9], x[3];
    rbt_spec_pose(s, j->bi, ri, Ai);
    rbt_spec_pose(s, j->bj, rj, Aj);
    v3_sub(x, Pi, ri), m3_tmulv(j->si, Ai, x);
    v3_sub(x, Pj, rj), m3_tmulv(j->sj, Aj, x);
    m3_tmulv(j->ai, Ai, a);
    m3_tmulv(j->aj, Aj, a);
    m3_tmulv(j->hi, Ai, h);
}

/* max |Phi| and max |D v + Phi_t| at the state in d. */
static void residuals(const rb_model *m, rb_data *d, double *phimax, double *velmax)
{
    int nc = m->nconstr, nv = m->nv;
    double *phi = malloc(sizeof(double) * (size_t)nc), *phit = malloc(sizeof(double) * (size_t)nc);
    double *D = malloc(sizeof(double) * (size_t)(nc * nv));
    rb_kinematics(m, d, d->y);
    rb_constraint_eval(m, d, d->t, phi, D, NULL, phit);
    const double *v = d->y + m->nq;
    *phimax = *velmax = 0.0;
    for (int r = 0; r < nc; r++) {
        double pd = phit[r];
        for (int c = 0; c < nv; c++)
            pd += D[r * nv + c] * v[c];
        if (fabs(phi[r]) > *phimax) *phimax = fabs(phi[r]);
        if (fabs(pd) > *velmax) *velmax = fabs(pd);
    }
    free(phi), free(phit), free(D);
}

/* Accelerations [rddot, w'dot] from rb_rhs at the state in d; returns rb_rhs's code. */
static int rhs_acc(const rb_model *m, rb_data *d, double *acc)
{
    double *ydot = malloc(sizeof(double) * (size_t)m->ny);
    int rc = rb_rhs(m, d, d->t, d->y, ydot);
    memcpy(acc, ydot + m->nq, sizeof(double) * (size_t)m->nv);
    free(ydot);
    return rc;
}

static double max_abs(const double *a, int n)
{
    double s = 0;
    for (int k = 0; k < n; k++)
        if (fabs(a[k]) > s) s = fabs(a[k]);
    return s;
}

static double max_diff(const double *a, const double *b, int n)
{
    double s = 0;
    for (int k = 0; k < n; k++)
        if (fabs(a[k] - b[k]) > s) s = fabs(a[k] - b[k]);
    return s;
}

/* Solve A x = b (n x n, row-major, destroyed) by Gaussian elimination with partial pivoting. */
static void gauss_solve(double *A, double *b, int n)
{
    for (int k = 0; k < n; k++) {
        int p = k;
        for (int i = k + 1; i < n; i++)
            if (fabs(A[i * n + k]) > fabs(A[p * n + k])) p = i;
        assert_true(A[p * n + k] != 0.0);
        if (p != k) {
            for (int c = 0; c < n; c++) {
                double t = A[k * n + c];
                A[k * n + c] = A[p * n + c], A[p * n + c] = t;
            }
            double t = b[k];
            b[k] = b[p], b[p] = t;
        }
        for (int i = k + 1; i < n; i++) {
            double f = A[i * n + k] / A[k * n + k];
            if (f == 0.0) continue;
            for (int c = k; c < n; c++)
                A[i * n + c] -= f * A[k * n + c];
            b[i] -= f * b[k];
        }
    }
    for (int k = n - 1; k >= 0; k--) {
        double s = b[k];
        for (int c = k + 1; c < n; c++)
            s -= A[k * n + c] * b[c];
        b[k] = s / A[k * n + k];
    }
}

/* The KKT system in w' form, unregularised, built and solved densely: gravity the only load,
 *   | M  D^T | | vdot   |   | f ; n' - w' x J' w'                   |
 *   | D  0   | | lambda | = | gamma - 2 alpha (D v + Phi_t) - beta^2 Phi |
 * with M = diag(m I, J'). Returns the accelerations. */
static void dense_acc(const rb_model *m, rb_data *d, double *acc)
{
    int nv = m->nv, nc = m->nconstr, n = nv + nc;
    double *K = calloc((size_t)(n * n), sizeof(double)), *x = calloc((size_t)n, sizeof(double));
    double *phi = malloc(sizeof(double) * (size_t)nc), *gam = malloc(sizeof(double) * (size_t)nc);
    double *phit = malloc(sizeof(double) * (size_t)nc);
    double *D = malloc(sizeof(double) * (size_t)(nc * nv));
    rb_kinematics(m, d, d->y);
    rb_constraint_eval(m, d, d->t, phi, D, gam, phit);
    const double *v = d->y + m->nq;
    for (int b = 0; b < m->nbody; b++) {
        const rb_body *bd = &m->body[b];
        const double *w = v + 6 * b + 3;
        double h[3], c[3];
        for (int q = 0; q < 3; q++) {
            K[(6 * b + q) * n + 6 * b + q] = bd->mass;
            x[6 * b + q] = bd->mass * m->gravity[q];
            for (int r = 0; r < 3; r++)
                K[(6 * b + 3 + q) * n + 6 * b + 3 + r] = bd->inertia[3 * q + r];
        }
        m3_mulv(h, bd->inertia, w);
        v3_cross(c, w, h);
        v3_scale(x + 6 * b + 3, c, -1.0);
    }
    double a = m->baumgarte_alpha, be = m->baumgarte_beta;
    for (int r = 0; r < nc; r++) {
        double pd = phit[r];
        for (int c = 0; c < nv; c++) {
            K[(nv + r) * n + c] = K[c * n + nv + r] = D[r * nv + c];
            pd += D[r * nv + c] * v[c];
        }
        x[nv + r] = gam[r] - 2.0 * a * pd - be * be * phi[r];
    }
    gauss_solve(K, x, n);
    memcpy(acc, x, sizeof(double) * (size_t)nv);
    free(K), free(x), free(phi), free(gam), free(phit), free(D);
}

/* Rank of the constraint Jacobian D at the state in d (Gaussian elimination with complete
 * pivoting; pivots below 1e-9 of the largest entry count as zero: the redundant rows of the
 * tests give exact dependencies, O(1e-16) after rounding). */
static int jacobian_rank(const rb_model *m, rb_data *d)
{
    int nc = m->nconstr, nv = m->nv, rank = 0;
    double *D = malloc(sizeof(double) * (size_t)(nc * nv));
    rb_kinematics(m, d, d->y);
    rb_constraint_eval(m, d, d->t, NULL, D, NULL, NULL);
    double tol = 1e-9 * max_abs(D, nc * nv);
    for (int k = 0; k < nc && k < nv; k++) {
        int pr = k, pc = k;
        for (int r = k; r < nc; r++)
            for (int c = k; c < nv; c++)
                if (fabs(D[r * nv + c]) > fabs(D[pr * nv + pc])) pr = r, pc = c;
        if (fabs(D[pr * nv + pc]) <= tol) break;
        for (int c = 0; c < nv; c++) {
            double t = D[k * nv + c];
            D[k * nv + c] = D[pr * nv + c], D[pr * nv + c] = t;
        }
        for (int r = 0; r < nc; r++) {
            double t = D[r * nv + k];
            D[r * nv + k] = D[r * nv + pc], D[r * nv + pc] = t;
        }
        for (int r = k + 1; r < nc; r++) {
            double f = D[r * nv + k] / D[k * nv + k];
            for (int c = k; c < nv; c++)
                D[r * nv + c] -= f * D[k * nv + c];
        }
        rank++;
    }
    free(D);
    return rank;
}

/* Random velocities of every body (|v| ~ 0.5 m/s, |w'| ~ 1 rad/s). */
static void random_velocities(const rb_model *m, rb_data *d)
{
    double *v = d->y + m->nq;
    for (int k = 0; k < m->nv; k++)
        v[k] = (k % 6 < 3 ? 0.5 : 1.0) * rbt_rand();
}

/* ---- models ------------------------------------------------------------------------------------
 */

/* A chain of n links hanging from the ground on revolute joints with random axes: link k runs
 * 0.3 m from joint point J_k to J_k+1 in a random downward direction, CoM near its middle,
 * random orientation and inertia. Assembled at t = 0. The first joint may be angle-driven. */
static rb_model *chain(int n, int driven)
{
    rb_spec *s = rb_spec_new();
    double J[3] = {0, 0, 0};
    for (int k = 0; k < n; k++) {
        char name[32];
        double dir[3] = {0.5 * rbt_rand(), 0.5 * rbt_rand(), -1.0}, Jn[3], r[3], a[3], h[3];
        v3_normalize(dir);
        v3_copy(Jn, J), v3_axpy(Jn, 0.3, dir);
        for (int q = 0; q < 3; q++)
            r[q] = 0.5 * (J[q] + Jn[q]) + 0.02 * rbt_rand();
        snprintf(name, sizeof name, "link%d", k);
        rb_body *b = rbt_body(s, name, 1.0 + 0.5 * rbt_rand(), 1, 1, 1, r[0], r[1], r[2]);
        rbt_rand_quat(b->p0);
        set_inertia(b, 0.01, 0.008, 0.003);
        snprintf(name, sizeof name, "rev%d", k);
        rb_joint *j = rb_spec_add_joint(s, name, RB_JOINT_REVOLUTE, RB_IDEAL, k - 1, k);
        rbt_rand_unit(a), rbt_rand_unit(h);
        place_joint(s, j, J, J, a, h);
        if (driven && k == 0) {
            j->drive = (rb_drive){RB_DRIVE_SINE, {0, 0.3, 1.5, 0}, 0}; /* u(0) = 0 */
            j->drive_target = RB_DRIVE_ANGLE;
        }
        v3_copy(J, Jn);
    }
    return rbt_compile(s);
}

/* Slender link from P to Q: CoM in the middle, inertia m l^2/12 (I - e e^T) + 1e-3 I (axisymmetric
 * about e = (Q - P)/l), identity orientation. */
static void link_body(rb_spec *s, const char *name, double mass, const double *P, const double *Q)
{
    double e[3], l;
    v3_sub(e, Q, P);
    l = v3_normalize(e);
    rb_body *b = rbt_body(s, name, mass, 1, 1, 1, 0.5 * (P[0] + Q[0]), 0.5 * (P[1] + Q[1]),
                          0.5 * (P[2] + Q[2]));
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            b->inertia[3 * i + j] =
                mass * l * l / 12.0 * ((i == j) - e[i] * e[j]) + 1e-3 * (i == j);
}

/* The planar four-bar in the x-z plane (axes along y): ground pivots A = 0 and D = (2, 0, 0),
 * crank AB 0.5 m at 60 deg, rocker DC 1.2 m at 100 deg, coupler BC. coupler_spherical: the
 * coupler ends are spherical joints (RSSR: 16 rows, no redundancy, an idle coupler spin);
 * otherwise four revolutes (20 rows, rank 17: 3 redundant). driven: the crank angle is driven
 * (one more row). */
static rb_model *four_bar(int coupler_spherical, int driven)
{
    rb_spec *s = rb_spec_new();
    const double A[3] = {0, 0, 0}, D[3] = {2, 0, 0}, y[3] = {0, 1, 0}, x[3] = {1, 0, 0};
    const double B[3] = {0.5 * cos(M_PI / 3), 0, 0.5 * sin(M_PI / 3)};
    const double C[3] = {2 + 1.2 * cos(M_PI * 100 / 180), 0, 1.2 * sin(M_PI * 100 / 180)};
    link_body(s, "crank", 1.0, A, B);
    link_body(s, "coupler", 2.0, B, C);
    link_body(s, "rocker", 1.5, D, C);
    const int cj = coupler_spherical ? RB_JOINT_SPHERICAL : RB_JOINT_REVOLUTE;
    rb_joint *j = rb_spec_add_joint(s, "A", RB_JOINT_REVOLUTE, RB_IDEAL, RB_GROUND, 0);
    place_joint(s, j, A, A, y, x);
    if (driven) {
        j->drive = (rb_drive){RB_DRIVE_SINE, {0, 0.3, 1.5, 0}, 0};
        j->drive_target = RB_DRIVE_ANGLE;
    }
    place_joint(s, rb_spec_add_joint(s, "B", cj, RB_IDEAL, 0, 1), B, B, y, x);
    place_joint(s, rb_spec_add_joint(s, "C", cj, RB_IDEAL, 1, 2), C, C, y, x);
    place_joint(s, rb_spec_add_joint(s, "D", RB_JOINT_REVOLUTE, RB_IDEAL, 2, RB_GROUND), D, D, y,
                x);
    return rbt_compile(s);
}

/* ---- drift and energy of every ideal joint under gravity ------------------------------------ */

enum { NSINGLE = 9 };

/* Case k: one body (case 8: two) under gravity on one joint to the ground; cylindrical and
 * translational cases get a spring along the axis so that they oscillate instead of sliding
 * away. Cases 5-7 are driven (energy not conserved). */
static rb_model *single_joint(int k, const char **label, int *conservative)
{
    static const char *names[NSINGLE] = {"spherical",
                                         "cylindrical",
                                         "revolute",
                                         "translational",
                                         "distance",
                                         "revolute + angle drive",
                                         "distance + point drive (rack)",
                                         "distance + length drive",
                                         "spherical + revolute (two bodies)"};
    *label = names[k];
    *conservative = k < 5 || k == 8;
    rb_spec *s = rb_spec_new();
    double r0[3] = {0.3, 0.1, -0.4}, O[3] = {0, 0, 0}, a[3], h[3] = {1, 0, 0}, P[3];
    rb_body *b = rbt_body(s, "b0", 1.2, 1, 1, 1, r0[0], r0[1], r0[2]);
    rbt_rand_quat(b->p0);
    set_inertia(b, 0.02, 0.03, 0.04);
    v3_set(b->w0, 1.0, -2.0, 3.0);
    v3_set(b->v0, 0.3, -0.2, 0.1); /* made consistent by rb_assemble */
    int type = k == 0 || k == 8   ? RB_JOINT_SPHERICAL
               : k == 1           ? RB_JOINT_CYLINDRICAL
               : k == 2 || k == 5 ? RB_JOINT_REVOLUTE
               : k == 3           ? RB_JOINT_TRANSLATIONAL
                                  : RB_JOINT_DISTANCE;
    if (k == 1 || k == 3)
        v3_set(a, 1, 0, 0.5);
    else
        v3_set(a, 0.3, 1, 0.2);
    v3_normalize(a);
    rb_joint *j = rb_spec_add_joint(s, "j", type, RB_IDEAL, RB_GROUND, 0);
    if (type == RB_JOINT_CYLINDRICAL || type == RB_JOINT_TRANSLATIONAL) {
        v3_scale(P, a, v3_dot(a, r0)); /* P_j: the CoM projected on the axis through O */
        place_joint(s, j, P, P, a, h);
    } else if (type == RB_JOINT_DISTANCE) {
        double Pi[3] = {0, 0, 0.5}, Pj[3] = {0.4, 0.1, -0.3};
        place_joint(s, j, Pi, Pj, a, h);
        if (k == 6) {
            j->drive = (rb_drive){RB_DRIVE_SINE, {0, 0.1, 3.0, 0}, 0};
            j->drive_target = RB_DRIVE_POINT;
            v3_set(j->drive_dir, 0, 1, 0);
        } else if (k == 7) {
            j->drive = (rb_drive){RB_DRIVE_SINE, {0, 0.1, 2.0, 0}, 0};
            j->drive_target = RB_DRIVE_LENGTH;
        }
    } else {
        place_joint(s, j, O, O, a, h);
        if (k == 5) {
            j->drive = (rb_drive){RB_DRIVE_SINE, {0, 0.5, 2.0, 0}, 0};
            j->drive_target = RB_DRIVE_ANGLE;
        }
    }
    if (type == RB_JOINT_CYLINDRICAL || type == RB_JOINT_TRANSLATIONAL) {
        rb_force *f = rb_spec_add_force(s, "spring", RB_FORCE_TSDA, RB_GROUND, 0);
        double Q[3], x[3], A0[9];
        v3_scale(Q, a, -1.0); /* a ground point on the axis, 1 m before O */
        v3_copy(f->si, Q);
        quat_to_mat(A0, s->body[0].p0);
        v3_sub(x, P, r0), m3_tmulv(f->sj, A0, x);
        f->k = 40.0;
    }
    if (k == 8) {
        double Pj[3] = {0.5, 0.1, -0.7}, ax[3] = {1, 0.2, 0.1};
        v3_normalize(ax);
        rb_body *b1 = rbt_body(s, "b1", 0.8, 1, 1, 1, 0.6, 0.0, -0.9);
        rbt_rand_quat(b1->p0);
        set_inertia(b1, 0.01, 0.02, 0.015);
        v3_set(b1->w0, -1.0, 0.5, 2.0);
        rb_joint *j2 = rb_spec_add_joint(s, "j2", RB_JOINT_REVOLUTE, RB_IDEAL, 0, 1);
        place_joint(s, j2, Pj, Pj, ax, h);
    }
    return rbt_compile(s);
}

/* 10 s under gravity, RK4 h = 1e-3: max |Phi| at the step ends below 1e-6 m or rad (Baumgarte
 * holds it near the RK4 local error, measured 1e-15 to 5e-10) and, for conservative cases, the
 * energy within 1e-6 of the largest kinetic energy (measured up to 8e-10). */
static void test_joint_drift_energy(void **state)
{
    (void)state;
    for (int k = 0; k < NSINGLE; k++) {
        const char *label;
        int conservative;
        rb_model *m = single_joint(k, &label, &conservative);
        rb_data *d = rb_data_make(m);
        assert_true(rb_assemble(m, d, 1e-12, 20) >= 0);
        double E0 = rbt_total_energy(m, d), dE = 0, Kmax = 0, drift = 0, pm, vm;
        for (int step = 0; step < 10000; step++) {
            rbt_rk4(m, d, 1e-3, 1);
            residuals(m, d, &pm, &vm);
            if (pm > drift) drift = pm;
            rb_energy_t e;
            rb_energy(m, d, &e);
            if (fabs(e.kinetic + e.gravity + e.elastic - E0) > dE)
                dE = fabs(e.kinetic + e.gravity + e.elastic - E0);
            if (e.kinetic > Kmax) Kmax = e.kinetic;
        }
        INFO("%-34s max|Phi| %.2e, |dE|/Kmax %.2e%s\n", label, drift, dE / Kmax,
             conservative ? "" : " (driven: not conserved)");
        assert_below(drift, 1e-6);
        if (conservative) assert_below(dE / Kmax, 1e-6);
        assert_int_equal(d->warning[RB_WARN_NONFINITE], 0);
        assert_int_equal(d->warning[RB_WARN_SOLVE], 0);
        assert_int_equal(d->warning[RB_WARN_CONSTRAINT_DRIFT], 0);
        rb_data_free(d);
        rb_model_free(m);
    }
}

/* ---- the pendulum: ideal spherical joint and stiff spherical bushings ------------------------ */

#define PEND_M   1.0
#define PEND_I   0.1 /* isotropic, about the CoM */
#define PEND_L   1.0
#define PEND_TH0 0.1

/* Root in [0, 1] of the cubic Hermite interpolant of x (values x0, x1, slopes h v0, h v1). */
static double hermite_root(double x0, double v0, double x1, double v1, double h)
{
    double s = x0 / (x0 - x1);
    for (int it = 0; it < 20; it++) {
        double s2 = s * s, s3 = s2 * s;
        double f = (2 * s3 - 3 * s2 + 1) * x0 + (s3 - 2 * s2 + s) * h * v0 +
                   (-2 * s3 + 3 * s2) * x1 + (s3 - s2) * h * v1;
        double df = (6 * s2 - 6 * s) * x0 + (3 * s2 - 4 * s + 1) * h * v0 + (-6 * s2 + 6 * s) * x1 +
                    (3 * s2 - 2 * s) * h * v1;
        s -= f / df;
    }
    return s;
}

/* Period of the pendulum released at rest from PEND_TH0 (10 s, RK4 h = 2e-4, from the zero
 * crossings of the bob's x). K = 0: ideal spherical joint; else a spherical bushing of
 * stiffness K with damping ratio 0.2 on its fast mode (it only damps the pivot's vibration). */
static double pendulum_period(double K)
{
    rb_spec *s = rb_spec_new();
    rbt_body(s, "bob", PEND_M, PEND_I, PEND_I, PEND_I, PEND_L * sin(PEND_TH0), 0,
             -PEND_L * cos(PEND_TH0));
    rb_joint *j = rb_spec_add_joint(s, "pivot", RB_JOINT_SPHERICAL, K > 0 ? RB_BUSHING : RB_IDEAL,
                                    RB_GROUND, 0);
    v3_set(j->sj, -PEND_L * sin(PEND_TH0), 0, PEND_L * cos(PEND_TH0));
    if (K > 0) {
        double meff = PEND_M * PEND_I / (PEND_I + PEND_M * PEND_L * PEND_L);
        j->law[RB_DIR_RADIAL] = rbt_linear_law(s, "k", K, 0.4 / sqrt(K / meff));
    }
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    const double h = 2e-4;
    double t0 = -1, t1 = -1;
    int n = 0;
    for (int step = 0; step < 50000; step++) {
        double x0 = d->y[0], v0 = d->y[m->nq], t = d->t;
        rbt_rk4(m, d, h, 1);
        double x1 = d->y[0], v1 = d->y[m->nq];
        if ((x0 > 0) != (x1 > 0)) {
            double tc = t + h * hermite_root(x0, v0, x1, v1, h);
            if (n == 0) t0 = tc;
            t1 = tc;
            n++;
        }
    }
    assert_true(n >= 5);
    rb_data_free(d);
    rb_model_free(m);
    return 2.0 * (t1 - t0) / (n - 1);
}

static void test_pendulum_period(void **state)
{
    (void)state;
    const double g = 9.81, mL2 = PEND_M * PEND_L * PEND_L;
    const double T0 = 2 * M_PI * sqrt((mL2 + PEND_I) / (PEND_M * g * PEND_L));
    const double th2 = PEND_TH0 * PEND_TH0;
    /* large-amplitude series; the next term (~ th0^8 / 1e3) is 1e-11 */
    const double Tamp =
        T0 * (1 + th2 / 16 + 11 * th2 * th2 / 3072 + 173 * th2 * th2 * th2 / 737280);
    double Ti = pendulum_period(0);
    INFO("ideal: T = %.9f s; small-angle %.9f (rel %.2e), amplitude-corrected %.9f (rel %.2e)\n",
         Ti, T0, Ti / T0 - 1, Tamp, Ti / Tamp - 1);
    assert_below(fabs(Ti / T0 - 1), 5e-3); /* 0.5% of small-angle (the amplitude term: 6e-4) */
    /* against the amplitude-corrected value: RK4 phase error (h w)^4 ~ 1e-12 and the Hermite
     * crossings O(h^4): 1e-8 leaves room for the Baumgarte terms */
    assert_below(fabs(Ti / Tamp - 1), 1e-8);
    const double Ks[3] = {1e4, 1e5, 1e6};
    double prev = INFINITY;
    for (int k = 0; k < 3; k++) {
        double Tk = pendulum_period(Ks[k]), diff = fabs(Tk - Ti);
        INFO("bushing K = %.0e N/m: T = %.9f s, |T - T_ideal|/T = %.2e, vs small-angle %.2e\n",
             Ks[k], Tk, diff / Ti, Tk / T0 - 1);
        assert_below(fabs(Tk / T0 - 1), 5e-3);
        assert_true(diff < prev); /* converges monotonically to the ideal joint */
        /* and as 1/K (the pivot's compliance lengthens the pendulum by ~ m g / K): each tenfold
         * K divides the difference by 10 +- 20% */
        if (k > 0) assert_below(fabs(prev / diff / 10 - 1), 0.2);
        prev = diff;
    }
}

/* ---- reactions: ideal joint vs stiff bushing at rest ----------------------------------------- */

/* A beam (2 kg, CoM (1, 0.2, 0)) hinged to the ground at the origin about y, held level by a
 * vertical rod of length 1 from (2, 0, 1) to its point (2, 0, 0): statically determinate. The
 * hinge is ideal, or a revolute bushing (radial and axial K, tilt K/10, damping b = 1e-3 s). */
static rb_model *beam(double K)
{
    rb_spec *s = rb_spec_new();
    rbt_body(s, "beam", 2.0, 0.1, 0.7, 0.7, 1.0, 0.2, 0.0);
    rb_joint *j = rb_spec_add_joint(s, "hinge", RB_JOINT_REVOLUTE, K > 0 ? RB_BUSHING : RB_IDEAL,
                                    RB_GROUND, 0);
    v3_set(j->sj, -1.0, -0.2, 0.0);
    v3_set(j->ai, 0, 1, 0), v3_set(j->aj, 0, 1, 0);
    if (K > 0) {
        j->law[RB_DIR_RADIAL] = rbt_linear_law(s, "radial", K, 1e-3);
        j->law[RB_DIR_AXIAL] = rbt_linear_law(s, "axial", K, 1e-3);
        j->law[RB_DIR_TILT] = rbt_linear_law(s, "tilt", 0.1 * K, 1e-3);
    }
    rb_joint *r = rb_spec_add_joint(s, "rod", RB_JOINT_DISTANCE, RB_IDEAL, RB_GROUND, 0);
    v3_set(r->si, 2.0, 0.0, 1.0);
    v3_set(r->sj, 1.0, -0.2, 0.0);
    return rbt_compile(s);
}

static void test_reaction_vs_stiff_bushing(void **state)
{
    (void)state;
    const double W = 2.0 * 9.81;
    /* statics: rod tension W/2 (moments about y), hinge force W/2 up and a couple 0.2 W about x
     * (the CoM is 0.2 m off the rod's plane); about the beam's CoM the hinge moment is
     * (-1, -0.2, 0) x (0, 0, W/2) + (0.2 W, 0, 0) = (0.1 W, 0.5 W, 0) */
    const double f_ref[3] = {0, 0, 0.5 * W}, n_ref[3] = {0.1 * W, 0.5 * W, 0};
    rb_model *mi = beam(0);
    rb_data *di = rb_data_make(mi);
    double acc[6];
    assert_int_equal(rhs_acc(mi, di, acc), 0);
    const double *ri = di->reaction; /* hinge, on the beam: [f, n about its CoM] */
    INFO("ideal beam at rest: max|acc| %.1e, hinge reaction off the statics by %.1e N, %.1e N m\n",
         max_abs(acc, 6), max_diff(ri, f_ref, 3), max_diff(ri + 3, n_ref, 3));
    /* in equilibrium and equal to the statics, to the rounding of W ~ 20 N (1e-12 relative) */
    assert_below(max_abs(acc, 6), 1e-12);
    assert_below(max_diff(ri, f_ref, 3), 1e-12 * W);
    assert_below(max_diff(ri + 3, n_ref, 3), 1e-12 * W);
    assert_below(max_diff(di->reaction + 6, f_ref, 3), 1e-12 * W); /* the rod: W/2 up */

    /* the stiff bushing settles (damped, 2 s at h = 1e-4) to its static deflection ~ W/K */
    rb_model *mb = beam(1e6);
    rb_data *db = rb_data_make(mb);
    rbt_rk4(mb, db, 1e-4, 20000);
    assert_below(max_abs(db->y + mb->nq, 6), 1e-8); /* at rest */
    assert_int_equal(rhs_acc(mb, db, acc), 0);      /* outputs at that state */
    const rb_bushing_out *o = &db->bushing[0];
    double ef = max_diff(o->force_world, ri, 3) / v3_norm(ri);
    double en = max_diff(o->moment_world, ri + 3, 3) / v3_norm(ri + 3);
    double er = max_diff(db->reaction + 6, di->reaction + 6, 3) / v3_norm(di->reaction + 6);
    INFO("bushing K = 1e6 at rest vs ideal reaction: force rel %.2e, moment rel %.2e, rod %.2e "
         "(deflection %.2e m)\n",
         ef, en, er, o->radial);
    /* the difference is the geometry change, at most deflection / arm ~ 1e-5 (second order
     * here: the rod stays vertical); 1e-3 is the acceptance bound for "equal in the limit" */
    assert_below(ef, 1e-3);
    assert_below(en, 1e-3);
    assert_below(er, 1e-3);
    rb_data_free(di), rb_model_free(mi);
    rb_data_free(db), rb_model_free(mb);
}

/* ---- redundant constraints ----------------------------------------------------------------- */

/* A body on two coaxial revolute joints to the ground (10 rows, rank 5: 5 redundant) against
 * the same body on one of them. */
static rb_model *coaxial(int two)
{
    rb_spec *s = rb_spec_new();
    rb_body *b = rbt_body(s, "door", 2.0, 1, 1, 1, 0.3, 0.05, -0.4);
    const double I[9] = {0.07, 0.01, -0.02, 0.01, 0.08, 0.015, -0.02, 0.015, 0.09}; /* SPD */
    memcpy(b->inertia, I, sizeof I); /* fixed: both models get the same body */
    double w[3] = {0, 1.5, 0}, r[3] = {0.3, 0.05, -0.4}, y[3] = {0, 1, 0}, x[3] = {1, 0, 0};
    v3_copy(b->w0, w); /* identity orientation: w' = w */
    v3_cross(b->v0, w, r);
    double P1[3] = {0, -0.2, 0}, P2[3] = {0, 0.25, 0};
    place_joint(s, rb_spec_add_joint(s, "hinge1", RB_JOINT_REVOLUTE, RB_IDEAL, RB_GROUND, 0), P1,
                P1, y, x);
    if (two)
        place_joint(s, rb_spec_add_joint(s, "hinge2", RB_JOINT_REVOLUTE, RB_IDEAL, RB_GROUND, 0),
                    P2, P2, y, x);
    return rbt_compile(s);
}

/* Run a redundant model and its non-redundant equivalent side by side for 5 s (RK4 h = 1e-3):
 * accelerations equal to 1e-6 relative (without the refinement step of constraint.c the
 * tiny pivots of the redundant rows leave ~ u / regularization = 1e-6; with it, rounding), the
 * redundant model's drift (all rows) below 1e-6. */
static void compare_redundant(const rb_model *mr, rb_data *dr, const rb_model *mn, rb_data *dn,
                              const char *label)
{
    int nv = mr->nv;
    double *ar = malloc(sizeof(double) * (size_t)nv), *an = malloc(sizeof(double) * (size_t)nv);
    double worst = 0, drift = 0, pm, vm;
    for (int step = 0; step <= 5000; step++) {
        if (step % 500 == 0) {
            assert_int_equal(rhs_acc(mr, dr, ar), 0);
            assert_int_equal(rhs_acc(mn, dn, an), 0);
            for (int k = 0; k < nv; k++)
                assert_true(isfinite(ar[k]));
            double e = max_diff(ar, an, nv) / max_abs(an, nv);
            if (e > worst) worst = e;
        }
        if (step == 5000) break;
        rbt_rk4(mr, dr, 1e-3, 1);
        rbt_rk4(mn, dn, 1e-3, 1);
        residuals(mr, dr, &pm, &vm);
        if (pm > drift) drift = pm;
    }
    double dq = max_diff(dr->y, dn->y, mr->nq);
    INFO("%s: accelerations rel %.2e, drift %.2e, final pose difference %.2e\n", label, worst,
         drift, dq);
    assert_below(worst, 1e-6);
    assert_below(drift, 1e-6);
    assert_below(dq, 1e-6); /* both integrate the same motion */
    assert_int_equal(dr->warning[RB_WARN_NONFINITE], 0);
    assert_int_equal(dr->warning[RB_WARN_SOLVE], 0);
    free(ar), free(an);
}

static void test_redundant_coaxial_revolutes(void **state)
{
    (void)state;
    rb_model *mr = coaxial(1), *mn = coaxial(0);
    rb_data *dr = rb_data_make(mr), *dn = rb_data_make(mn);
    assert_int_equal(mr->nconstr, 10);
    assert_int_equal(jacobian_rank(mr, dr), 5); /* 5 redundant rows: one hinge is enough */
    compare_redundant(mr, dr, mn, dn, "two coaxial revolutes vs one");
    rb_data_free(dr), rb_data_free(dn);
    rb_model_free(mr), rb_model_free(mn);
}

/* The all-revolute four-bar (3 redundant rows) against the RSSR four-bar: with the coupler
 * axisymmetric about BC and not spinning about it, both move alike (the spin stays zero:
 * no moment about BC acts on the coupler). Also: its energy is conserved. */
static void test_redundant_four_bar(void **state)
{
    (void)state;
    rb_model *mr = four_bar(0, 0), *mn = four_bar(1, 0);
    rb_data *dr = rb_data_make(mr), *dn = rb_data_make(mn);
    assert_int_equal(mr->nconstr, 20);
    assert_int_equal(jacobian_rank(mr, dr), 17); /* 3 redundant rows (mobility 1) */
    assert_int_equal(mn->nconstr, 16);
    assert_int_equal(jacobian_rank(mn, dn), 16); /* none (mobility 2: crank, coupler spin) */
    random_velocities(mr, dr);
    assert_true(rb_assemble(mr, dr, 1e-12, 20) >= 0); /* velocities made consistent */
    memcpy(dn->y, dr->y, sizeof(double) * (size_t)mr->ny);
    rb_energy_t e0, e;
    rb_energy(mr, dr, &e0);
    compare_redundant(mr, dr, mn, dn, "four revolutes vs RSSR four-bar");
    rb_energy(mr, dr, &e);
    double dE = fabs(e.kinetic + e.gravity - e0.kinetic - e0.gravity);
    double scale = e0.kinetic + fabs(e.gravity - e0.gravity); /* energy exchanged */
    INFO("four-bar energy after 5 s: |dE| %.2e J of %.3f J exchanged\n", dE, scale);
    assert_below(dE, 1e-6 * scale);
    rb_data_free(dr), rb_data_free(dn);
    rb_model_free(mr), rb_model_free(mn);
}

/* ---- assembly ------------------------------------------------------------------------------ */

/* Positions off by ~1 cm, orientations by ~3 degrees, random velocities. */
static void perturb(const rb_model *m, rb_data *d)
{
    for (int b = 0; b < m->nbody; b++) {
        double *q = d->y + 7 * b, rv[3], dq[4], p[4];
        for (int k = 0; k < 3; k++)
            q[k] += 0.01 * rbt_rand(), rv[k] = 0.05 * rbt_rand();
        quat_from_rotvec(dq, rv);
        quat_mul(p, dq, q + 3);
        memcpy(q + 3, p, sizeof p);
    }
    random_velocities(m, d);
}

static void check_assembly(const rb_model *m, rb_data *d, const char *label)
{
    double p0, v0, pm, vm, *a = malloc(sizeof(double) * (size_t)m->nv);
    residuals(m, d, &p0, &v0);
    /* the drift warning: counted once per rhs while |Phi| > drift_warn (1e-3 m) */
    long w0 = d->warning[RB_WARN_CONSTRAINT_DRIFT];
    assert_int_equal(rhs_acc(m, d, a), 0);
    assert_int_equal(d->warning[RB_WARN_CONSTRAINT_DRIFT], w0 + 1);
    int it = rb_assemble(m, d, 1e-12, 20);
    residuals(m, d, &pm, &vm);
    assert_int_equal(rhs_acc(m, d, a), 0);
    assert_int_equal(d->warning[RB_WARN_CONSTRAINT_DRIFT], w0 + 1);
    free(a);
    INFO("%s: |Phi| %.1e -> %.1e in %d Newton iterations, |D v + Phi_t| %.1e -> %.1e\n", label, p0,
         pm, it, v0, vm);
    assert_true(p0 > 1e-3 && v0 > 1e-2); /* really perturbed */
    assert_true(it >= 1 && it <= 6);     /* Newton: quadratic convergence */
    assert_below(pm, 1e-10);
    assert_below(vm, 1e-10);
}

static void test_assemble(void **state)
{
    (void)state;
    rb_model *m = chain(4, 1);
    rb_data *d = rb_data_make(m);
    d->t = 0.37; /* the driven angle is then 0.16 rad away from the initial pose */
    perturb(m, d);
    check_assembly(m, d, "4-link spatial chain, driven first joint");
    rb_data_free(d), rb_model_free(m);

    m = four_bar(0, 1);
    d = rb_data_make(m);
    d->t = 0.37;
    perturb(m, d);
    check_assembly(m, d, "four-bar (redundant), driven crank");
    rb_data_free(d), rb_model_free(m);
}

/* ---- the 17-body chain against a dense solve ----------------------------------------------- */

/* ---- ownership: the plan is the model's, the workspace each data's ------------------------- */

/* Two data of one model: a busy one runs 1 s from a perturbed, reassembled pose (other rows,
 * other pivots), an idle one stays at the initial state. The model's plan (each row's eps_r and
 * whether E is used, decided at compile) is bitwise what it was, and the idle data's right-hand
 * side and multipliers are bitwise those it gave before and those of a data made afterwards.
 * Fails if a solve wrote into the model (as rb_kkt_set_regularization did through a const
 * rb_model * before issue 19's item 5) or two data shared a workspace. Positive control at the
 * end: deciding the regularisation again at the busy data's pose, the write the old signature
 * allowed any holder of a const model to make, does change the plan, so the check can see it. */
static void check_plan_read_only(rb_model *m, int want_regularize, const char *label)
{
    const int nc = m->nconstr, ny = m->ny;
    int reg0, reg;
    double *eps0 = malloc(sizeof(double) * (size_t)nc), *eps = malloc(sizeof(double) * (size_t)nc);
    double *yd0 = malloc(sizeof(double) * (size_t)ny), *yd1 = malloc(sizeof(double) * (size_t)ny);
    double *yd2 = malloc(sizeof(double) * (size_t)ny), *lam0 = malloc(sizeof(double) * (size_t)nc);
    for (int r = 0; r < nc; r++)
        eps0[r] = rb_kkt_row_eps(m, r, &reg0);
    assert_int_equal(reg0, want_regularize);
    rb_data *busy = rb_data_make(m), *idle = rb_data_make(m);
    assert_int_equal(rb_rhs(m, idle, 0.0, idle->y, yd0), 0);
    memcpy(lam0, idle->lambda, sizeof(double) * (size_t)nc);
    perturb(m, busy);
    assert_true(rb_assemble(m, busy, 1e-12, 20) >= 0);
    rbt_rk4(m, busy, 1e-3, 1000);
    for (int r = 0; r < nc; r++) {
        eps[r] = rb_kkt_row_eps(m, r, &reg);
        assert_int_equal(reg, reg0);
    }
    assert_memory_equal(eps, eps0, sizeof(double) * (size_t)nc);
    assert_int_equal(rb_rhs(m, idle, 0.0, idle->y, yd1), 0);
    assert_memory_equal(yd1, yd0, sizeof(double) * (size_t)ny);
    assert_memory_equal(idle->lambda, lam0, sizeof(double) * (size_t)nc);
    rb_data *fresh = rb_data_make(m);
    assert_int_equal(rb_rhs(m, fresh, 0.0, fresh->y, yd2), 0);
    assert_memory_equal(yd2, yd0, sizeof(double) * (size_t)ny);
    assert_memory_equal(fresh->lambda, lam0, sizeof(double) * (size_t)nc);
    /* the positive control: the plan decided again at the busy pose differs */
    rb_kinematics(m, busy, busy->y);
    rb_kkt_plan_regularize(m, busy);
    int changed = 0;
    for (int r = 0; r < nc; r++)
        changed += rb_kkt_row_eps(m, r, NULL) != eps0[r];
    INFO("%s: %d rows, E %s; plan unchanged after the busy data's run; re-deciding it at that "
         "pose changes %d rows' eps\n",
         label, nc, reg0 ? "on every row" : "= 0", changed);
    assert_true(changed > 0);
    rb_data_free(busy), rb_data_free(idle), rb_data_free(fresh);
    free(eps0), free(eps), free(yd0), free(yd1), free(yd2), free(lam0);
    rb_model_free(m);
}

static void test_plan_read_only_across_data(void **state)
{
    (void)state;
    check_plan_read_only(chain(6, 0), 0, "chain of 6 revolutes");     /* no dependent rows */
    check_plan_read_only(four_bar(0, 0), 1, "all-revolute four-bar"); /* 3 redundant rows */
}

/* Accelerations of rb_rhs (sparse, regularised, world form) equal to those of the dense,
 * unregularised w'-form KKT to 1e-8 of the largest: at the assembled pose with random
 * velocities, and off it (perturbed pose, Baumgarte terms active). */
static void test_chain17_dense(void **state)
{
    (void)state;
    rb_model *m = chain(17, 0);
    assert_int_equal(m->nconstr, 85);
    rb_data *d = rb_data_make(m);
    double *a = malloc(sizeof(double) * (size_t)m->nv),
           *ad = malloc(sizeof(double) * (size_t)m->nv);
    for (int trial = 0; trial < 2; trial++) {
        if (trial == 0)
            random_velocities(m, d);
        else
            perturb(m, d);
        assert_int_equal(rhs_acc(m, d, a), 0);
        dense_acc(m, d, ad);
        double e = max_diff(a, ad, m->nv) / max_abs(ad, m->nv);
        INFO("17-link chain (%s): max|acc| %.3g, rel. difference to the dense solve %.2e\n",
             trial ? "perturbed pose" : "assembled pose", max_abs(ad, m->nv), e);
        assert_below(e, 1e-8);
    }
    /* and it moves: 1 s of RK4 keeps it on the manifold */
    assert_true(rb_assemble(m, d, 1e-12, 20) >= 0);
    rbt_rk4(m, d, 1e-3, 1000);
    double pm, vm;
    residuals(m, d, &pm, &vm);
    assert_below(pm, 1e-6);
    assert_int_equal(d->warning[RB_WARN_NONFINITE], 0);
    free(a), free(ad);
    rb_data_free(d), rb_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_joint_drift_energy),
        cmocka_unit_test(test_pendulum_period),
        cmocka_unit_test(test_reaction_vs_stiff_bushing),
        cmocka_unit_test(test_redundant_coaxial_revolutes),
        cmocka_unit_test(test_redundant_four_bar),
        cmocka_unit_test(test_assemble),
        cmocka_unit_test(test_chain17_dense),
        cmocka_unit_test(test_plan_read_only_across_data),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
