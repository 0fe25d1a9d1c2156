/* test_bushing.c: the four bushing families of bushing.c (spherical, cylindrical, revolute,
 * translational) against analytic statics, the power balance of their damping, clearance bands,
 * free directions, finite-difference gradients of their stored energy and the conservation laws
 * of a free pair (tech-reference b).
 *
 * Numbers are the paper defaults (tech-reference d.1, paper-data A6): K_radial 1.5e6 N/m,
 * K_axial 3e5 N/m, K_tilt 210 N m/rad, K_torsion 70.7 N m/rad, stiffness-proportional damping
 * b = 0.01 s (c = b f'). The nonlinear laws harden: a cubic f = K x (1 + x^2 / x0^2) and a PCHIP
 * table through (x0 X_k, K x0 Y_k), with x0 a typical deformation of the direction.
 * Every model is built inline; gravity is off unless a test says otherwise.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb.h"
#include "rb_integrator.h"
#include "rb_math.h"
#include "rb_test_util.h"

#define NDIR  RB_DIR_COUNT
#define B_DEF 0.01 /* s, the paper's stiffness-proportional factor */

static const char *TYPE_NAME[] = {"spherical", "cylindrical", "revolute", "translational"};

/* Stiffness and a typical deformation of each direction (N/m or N m/rad; m or rad). */
static const double KDIR[NDIR] = {1.5e6, 3e5, 210.0, 70.7};
static const double XDIR[NDIR] = {2e-3, 5e-3, 0.05, 0.1};
/* Clearance half-widths used by the clearance tests. */
static const double GAP[NDIR] = {0.5e-3, 1e-3, 0.01, 0.02};
/* Hardening table in units of (x0, K x0); node 2 is (1, 1.1): the load 1.1 K x0 gives x0. */
#define TAB_N 6
static const double TAB_X[TAB_N] = {0.0, 0.5, 1.0, 1.5, 2.0, 3.0};
static const double TAB_Y[TAB_N] = {0.0, 0.5, 1.1, 1.9, 3.0, 6.0};

enum law_shape { LAW_LINEAR, LAW_CUBIC, LAW_TABLE };

/* ---- small vector and rotation helpers, independent of the engine's rb_math.h ---------------- */

static double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static double norm3(const double *a)
{
    return sqrt(dot3(a, a));
}
static void set3(double *r, double x, double y, double z)
{
    r[0] = x, r[1] = y, r[2] = z;
}
static void copy3(double *r, const double *a)
{
    memcpy(r, a, 3 * sizeof(double));
}
static void scale3(double *r, const double *a, double s)
{
    set3(r, s * a[0], s * a[1], s * a[2]);
}
static void axpy3(double *r, double s, const double *a)
{
    r[0] += s * a[0], r[1] += s * a[1], r[2] += s * a[2];
}
static void sub3(double *r, const double *a, const double *b)
{
    set3(r, a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}
static void cross3(double *r, const double *a, const double *b)
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    set3(r, x, y, z);
}
static double dist3(const double *a, const double *b)
{
    double t[3];
    sub3(t, a, b);
    return norm3(t);
}
static void unit3(double *a)
{
    scale3(a, a, 1.0 / norm3(a));
}
static void rand3(double *r, double s)
{
    set3(r, s * rbt_rand(), s * rbt_rand(), s * rbt_rand());
}
/* A random unit vector perpendicular to the unit vector a. */
static void rand_perp(double *r, const double *a)
{
    double t[3];
    rand3(t, 1.0);
    axpy3(t, -dot3(t, a), a);
    unit3(t);
    copy3(r, t);
}

/* Unit quaternion (e0, e) of the rotation vector phi. */
static void quat_rotvec(double *q, const double *phi)
{
    double a = norm3(phi), s = a > 0 ? sin(0.5 * a) / a : 0.5;
    q[0] = cos(0.5 * a), q[1] = s * phi[0], q[2] = s * phi[1], q[3] = s * phi[2];
}
/* Hamilton product q = a b: A(q) = A(a) A(b). */
static void quat_prod(double *q, const double *a, const double *b)
{
    double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    q[0] = w, q[1] = x, q[2] = y, q[3] = z;
}
static void quat_conj(double *q, const double *a)
{
    q[0] = a[0], q[1] = -a[1], q[2] = -a[2], q[3] = -a[3];
}
/* Rotation matrix (row-major) of the Euler parameters p/|p| (tech-reference a.1). */
static void rot_of(double *A, const double *p)
{
    double n = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3];
    double e0 = p[0] / sqrt(n), e1 = p[1] / sqrt(n), e2 = p[2] / sqrt(n), e3 = p[3] / sqrt(n);
    A[0] = 2 * (e0 * e0 + e1 * e1) - 1, A[1] = 2 * (e1 * e2 - e0 * e3);
    A[2] = 2 * (e1 * e3 + e0 * e2), A[3] = 2 * (e1 * e2 + e0 * e3);
    A[4] = 2 * (e0 * e0 + e2 * e2) - 1, A[5] = 2 * (e2 * e3 - e0 * e1);
    A[6] = 2 * (e1 * e3 - e0 * e2), A[7] = 2 * (e2 * e3 + e0 * e1);
    A[8] = 2 * (e0 * e0 + e3 * e3) - 1;
}
static void matvec(double *r, const double *A, const double *a)
{
    set3(r, A[0] * a[0] + A[1] * a[1] + A[2] * a[2], A[3] * a[0] + A[4] * a[1] + A[5] * a[2],
         A[6] * a[0] + A[7] * a[1] + A[8] * a[2]);
}
static void mattvec(double *r, const double *A, const double *a)
{
    set3(r, A[0] * a[0] + A[3] * a[1] + A[6] * a[2], A[1] * a[0] + A[4] * a[1] + A[7] * a[2],
         A[2] * a[0] + A[5] * a[1] + A[8] * a[2]);
}

/* ---- laws ------------------------------------------------------------------------------------ */

/* Add a law of the given shape for direction dir; damping b (proportional) or c (constant). */
static int add_law(rb_spec *s, int dir, int shape, double b, double gap, int constant)
{
    char name[32];
    snprintf(name, sizeof name, "law%d", s->nlaw);
    double K = KDIR[dir], x0 = XDIR[dir];
    int kind = shape == LAW_TABLE ? RB_LAW_PCHIP : shape == LAW_CUBIC ? RB_LAW_POLY : RB_LAW_LINEAR;
    rb_law *l = rb_spec_add_law(s, name, kind);
    if (shape == LAW_LINEAR) {
        l->k = K;
    } else if (shape == LAW_CUBIC) {
        l->ncoef = 3;
        l->coef[0] = K, l->coef[1] = 0.0, l->coef[2] = K / (x0 * x0);
    } else {
        double x[TAB_N], y[TAB_N];
        for (int i = 0; i < TAB_N; i++)
            x[i] = x0 * TAB_X[i], y[i] = K * x0 * TAB_Y[i];
        assert_int_equal(rb_law_set_table(l, TAB_N, x, y), 0);
    }
    l->damping = constant ? RB_DAMP_CONSTANT : RB_DAMP_PROPORTIONAL;
    l->damp = b;
    l->gap = gap;
    return s->nlaw - 1;
}

/* f' of the analytic shapes (linear, cubic) at x. */
static double law_slope(int dir, int shape, double x)
{
    double K = KDIR[dir], x0 = XDIR[dir];
    return shape == LAW_CUBIC ? K * (1.0 + 3.0 * x * x / (x0 * x0)) : K;
}

/* The deformation x >= 0 with f(x) = F >= 0: linear and cubic exactly (Newton from the linear
 * estimate, monotone for the convex cubic), the table only at its node load 1.1 K x0. */
static double law_inverse(int dir, int shape, double F)
{
    double K = KDIR[dir], x0 = XDIR[dir];
    if (shape == LAW_LINEAR) return F / K;
    if (shape == LAW_TABLE) {
        assert_true(fabs(F - K * x0 * TAB_Y[2]) <= 1e-12 * F);
        return x0 * TAB_X[2];
    }
    double x = F / K;
    for (int it = 0; it < 100; it++) {
        double g = K * x * (1.0 + x * x / (x0 * x0)) - F, dg = law_slope(dir, shape, x);
        double dx = g / dg;
        x -= dx;
        if (fabs(dx) <= 1e-17 * x) break;
    }
    return x;
}

/* The directions a bushing type has (tech-reference b.1-b.4). */
static int has_dir(int type, int dir)
{
    switch (type) {
    case RB_JOINT_SPHERICAL:
        return dir == RB_DIR_RADIAL;
    case RB_JOINT_CYLINDRICAL:
        return dir == RB_DIR_RADIAL || dir == RB_DIR_TILT;
    case RB_JOINT_REVOLUTE:
        return dir != RB_DIR_TORSION;
    case RB_JOINT_TRANSLATIONAL:
        return dir != RB_DIR_AXIAL;
    }
    return 0;
}

/* Laws for every direction of `type`: shape[dir] (or none when shape[dir] < 0), damping b,
 * gap gap[dir] (NULL: none). */
static void add_laws(rb_spec *s, int type, const int *shape, double b, const double *gap,
                     int constant, int *law)
{
    for (int q = 0; q < NDIR; q++) {
        law[q] = -1;
        if (has_dir(type, q) && shape[q] >= 0)
            law[q] =
                add_law(s, q, shape[q], constant ? b * KDIR[q] : b, gap ? gap[q] : 0.0, constant);
    }
}

/* shape[] with `shape_dir` for direction dir (all directions when dir < 0), linear elsewhere. */
static void shapes_one(int dir, int shape_dir, int *shape)
{
    for (int q = 0; q < NDIR; q++)
        shape[q] = (dir < 0 || q == dir) ? shape_dir : LAW_LINEAR;
}

/* ---- state access ------------------------------------------------------------------------------
 */

static double *st_r(rb_data *d, int b)
{
    return d->y + 7 * b;
}
static double *st_p(rb_data *d, int b)
{
    return d->y + 7 * b + 3;
}
static double *st_v(const rb_model *m, rb_data *d, int b)
{
    return d->y + m->nq + 6 * b;
}
static double *st_w(const rb_model *m, rb_data *d, int b)
{
    return d->y + m->nq + 6 * b + 3;
}

/* Body b with Euler parameters p, placed so that its body point s is at the world point X. */
static void place(rb_data *d, int b, const double *p, const double *s, const double *X)
{
    double A[9], As[3];
    memcpy(st_p(d, b), p, 4 * sizeof(double));
    rot_of(A, p);
    matvec(As, A, s);
    sub3(st_r(d, b), X, As);
}

/* Velocities of body b: world angular velocity w, body point s moving at vP. */
static void move(const rb_model *m, rb_data *d, int b, const double *w, const double *s,
                 const double *vP)
{
    double A[9], As[3], wx[3];
    rot_of(A, st_p(d, b));
    matvec(As, A, s);
    cross3(wx, w, As);
    sub3(st_v(m, d, b), vP, wx);
    mattvec(st_w(m, d, b), A, w);
}

/* World vector of a body-frame vector a of body b. */
static void world_of(rb_data *d, int b, const double *a, double *r)
{
    double A[9];
    rot_of(A, st_p(d, b));
    matvec(r, A, a);
}

static void eval(const rb_model *m, rb_data *d)
{
    assert_int_equal(rb_rhs(m, d, d->t, d->y, d->ydot), 0);
    for (int k = 0; k < m->ny; k++)
        assert_true(isfinite(d->ydot[k]));
}

static double elastic_energy(const rb_model *m, rb_data *d)
{
    rb_energy_t e;
    rb_energy(m, d, &e);
    return e.elastic;
}

/* dE/dt of kinetic + elastic energy along the motion, from ydot of the last eval: the kinetic
 * part exactly, sum m v.a + w'.J w'dot, the elastic part by a central difference of rb_energy
 * along the position rates (step h; error O(h^2)). Overwrites the outputs in d. */
static double energy_rate(const rb_model *m, rb_data *d, double h)
{
    double dT = 0.0;
    for (int k = 0; k < m->nbody; k++) {
        const rb_body *b = &m->body[k];
        const double *v = d->y + m->nq + 6 * k, *a = d->ydot + m->nq + 6 * k;
        double Jwd[3];
        matvec(Jwd, b->inertia, a + 3);
        dT += b->mass * dot3(v, a) + dot3(v + 3, Jwd);
    }
    double *y0 = malloc(sizeof(double) * (size_t)m->nq);
    memcpy(y0, d->y, sizeof(double) * (size_t)m->nq);
    for (int i = 0; i < m->nq; i++)
        d->y[i] = y0[i] + h * d->ydot[i];
    double vp = elastic_energy(m, d);
    for (int i = 0; i < m->nq; i++)
        d->y[i] = y0[i] - h * d->ydot[i];
    double vm = elastic_energy(m, d);
    memcpy(d->y, y0, sizeof(double) * (size_t)m->nq);
    free(y0);
    return dT + (vp - vm) / (2.0 * h);
}

/* ---- one body on the ground -------------------------------------------------------------------
 * Body 0 ("arm", the bushing's body i) with its CoM at r0; the bushing's body j is the ground,
 * with P_j = r0, so P_i = P_j (undeformed) at the compiled pose; axes along world z. */
static rb_spec *ground_spec(int type, const int *shape, double b, const double *gap, int constant,
                            double mass, double Jxy, double Jz, const double *r0)
{
    rb_spec *s = rb_spec_new();
    s->gravity[2] = 0.0;
    rbt_body(s, "arm", mass, Jxy, Jxy, Jz, r0[0], r0[1], r0[2]);
    int law[NDIR];
    add_laws(s, type, shape, b, gap, constant, law);
    rb_joint *j = rb_spec_add_joint(s, "bush", type, RB_BUSHING, 0, RB_GROUND);
    memcpy(j->law, law, sizeof law);
    copy3(j->sj, r0);
    return s;
}

/* ---- static loads ------------------------------------------------------------------------------
 */

static double deformation_of(const rb_bushing_out *o, int dir)
{
    switch (dir) {
    case RB_DIR_RADIAL:
        return o->radial;
    case RB_DIR_AXIAL:
        return fabs(o->axial);
    case RB_DIR_TILT:
        return o->tilt;
    default:
        return fabs(o->torsion);
    }
}

/* A 5 kg body hung on the ground by the bushing (P at its CoM), loaded by a constant point force
 * (radial, axial) or torque (tilt, torsion) of 1.1 K x0 and, optionally, gravity. Integrated with
 * damping until static; the deformation must be f^-1(|load|).
 * Slowest decays: radial/axial overdamped with the slow root -1/b = -100 1/s; tilt and torsion
 * (J = 0.01 kg m^2) underdamped with envelopes e^(-bK/2J t), 105 and 35 1/s. After 1 s the
 * transient is below 1e-15 of the load: what remains is the roundoff of the equilibrium and of
 * f^-1 (~1e-15 relative). Tolerance 1e-10 relative. RK4 step 2e-4 s: the fastest root,
 * b f'(x)/m <= 9000 1/s for the hardened laws, gives h|lambda| <= 1.8 < 2.78. */
static double static_case(int type, int dir, int shape, int gravity)
{
    const double mass = 5.0, g = 9.81, r0[3] = {0.2, -0.1, 0.4};
    const double e[3] = {0.6, 0.8, 0.0}, z[3] = {0.0, 0.0, 1.0};
    int shp[NDIR];
    shapes_one(dir, shape, shp);
    rb_spec *s = ground_spec(type, shp, B_DEF, NULL, 0, mass, 0.01, 0.01, r0);
    if (gravity) s->gravity[2] = -g;
    rb_force *f = rb_spec_add_force(s, "load", RB_FORCE_POINT, 0, RB_GROUND);
    double load = 1.1 * KDIR[dir] * XDIR[dir], total[3] = {0, 0, 0};
    switch (dir) {
    case RB_DIR_RADIAL:
        scale3(f->force, e, load);
        break;
    case RB_DIR_AXIAL:
        scale3(f->force, z, -load);
        break;
    case RB_DIR_TILT:
        scale3(f->torque, e, load);
        break;
    default:
        scale3(f->torque, z, load);
        break;
    }
    copy3(total, dir <= RB_DIR_AXIAL ? f->force : f->torque);
    if (gravity) total[2] -= mass * g;
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);
    rbt_rk4(m, d, 2e-4, 5000);
    eval(m, d);
    const rb_bushing_out *o = &d->bushing[0];
    double expected = law_inverse(dir, shape, norm3(total));
    double err = fabs(deformation_of(o, dir) - expected) / expected;
    assert_near(deformation_of(o, dir), expected, 1e-10 * expected);
    /* the load reaches the ground: force on body j (world), or its couple (bushing frame =
     * world axes for the ground) */
    assert_vec_near(dir <= RB_DIR_AXIAL ? o->force_world : o->moment, total, 1e-10 * norm3(total));
    assert_int_equal(d->warning[RB_WARN_LAW_RANGE], 0);
    rb_data_free(d);
    rb_model_free(m);
    return err;
}

static void static_type(int type)
{
    double worst = 0.0;
    for (int dir = 0; dir < NDIR; dir++) {
        if (!has_dir(type, dir)) continue;
        for (int shape = LAW_LINEAR; shape <= LAW_TABLE; shape++)
            worst = fmax(worst, static_case(type, dir, shape, 0));
    }
    /* with gravity: the bushing carries load + weight */
    if (type == RB_JOINT_SPHERICAL)
        worst = fmax(worst, static_case(type, RB_DIR_RADIAL, LAW_CUBIC, 1));
    if (type == RB_JOINT_REVOLUTE)
        worst = fmax(worst, static_case(type, RB_DIR_AXIAL, LAW_CUBIC, 1));
    print_message("static %s: worst relative deformation error %.2e (tol 1e-10)\n", TYPE_NAME[type],
                  worst);
}

static void test_static_spherical(void **state)
{
    static_type(RB_JOINT_SPHERICAL);
}
static void test_static_cylindrical(void **state)
{
    static_type(RB_JOINT_CYLINDRICAL);
}
static void test_static_revolute(void **state)
{
    static_type(RB_JOINT_REVOLUTE);
}
static void test_static_translational(void **state)
{
    static_type(RB_JOINT_TRANSLATIONAL);
}

/* ---- damping power ----------------------------------------------------------------------------
 */

/* Pure motion along one direction at 0.7 x0 of deformation, cubic law there (f' != f/x):
 * rb_bushing_out.power must be -b f'(x) rate^2 (roundoff: 1e-12 relative), and the energy rate
 * from ydot must equal it. The elastic part of dE/dt is a central difference with step
 * h = 1e-7 s (displacements 3e-8 m, 2e-7 rad): truncation (h rate / x0)^2 < 1e-10, roundoff
 * eps V / (h |dV/dt|) ~ 1e-11, both relative to the elastic power, which is of the order of
 * the damping power here. Tolerance 1e-7 relative.
 * The tilt is about x = h_i: about an axis e off h_i and k_i the translational bushing's twist
 * alpha picks up (1 - cos th) e_x e_y, and its damping would add to the power. */
static double power_case(int type, int dir)
{
    const double r0[3] = {0.2, -0.1, 0.4}, zero[3] = {0, 0, 0};
    const double e[3] = {0.6, 0.8, 0.0}, z[3] = {0.0, 0.0, 1.0}, ex[3] = {1.0, 0.0, 0.0};
    int shp[NDIR];
    shapes_one(dir, LAW_CUBIC, shp);
    rb_model *m = rbt_compile(ground_spec(type, shp, B_DEF, NULL, 0, 5.0, 0.02, 0.03, r0));
    rb_data *d = rb_data_make(m);
    double delta = 0.7 * XDIR[dir], rate = dir <= RB_DIR_AXIAL ? 0.3 : 2.0;
    double p[4] = {1, 0, 0, 0}, X[3], w[3] = {0, 0, 0}, vP[3] = {0, 0, 0}, phi[3];
    copy3(X, r0);
    switch (dir) {
    case RB_DIR_RADIAL:
        axpy3(X, delta, e), scale3(vP, e, rate);
        break;
    case RB_DIR_AXIAL:
        axpy3(X, delta, z), scale3(vP, z, rate);
        break;
    case RB_DIR_TILT:
        scale3(phi, ex, delta), quat_rotvec(p, phi), scale3(w, ex, rate);
        break;
    default:
        scale3(phi, z, delta), quat_rotvec(p, phi), scale3(w, z, rate);
        break;
    }
    place(d, 0, p, zero, X);
    move(m, d, 0, w, zero, vP);
    eval(m, d);
    const rb_bushing_out *o = &d->bushing[0];
    double power = o->power;
    assert_near(deformation_of(o, dir), delta, 1e-12 * delta);
    double analytic = -B_DEF * law_slope(dir, LAW_CUBIC, delta) * rate * rate;
    assert_near(power, analytic, 1e-12 * fabs(analytic));
    double dEdt = energy_rate(m, d, 1e-7);
    assert_near(dEdt, power, 1e-7 * fabs(power));
    rb_data_free(d);
    rb_model_free(m);
    return fabs(dEdt - power) / fabs(power);
}

static void power_type(int type)
{
    double worst = 0.0;
    for (int dir = 0; dir < NDIR; dir++)
        if (has_dir(type, dir)) worst = fmax(worst, power_case(type, dir));
    print_message("damping power %s, pure motions: worst |dE/dt - power|/|power| %.2e (tol 1e-7)\n",
                  TYPE_NAME[type], worst);
}

static void test_damping_power_spherical(void **state)
{
    power_type(RB_JOINT_SPHERICAL);
}
static void test_damping_power_cylindrical(void **state)
{
    power_type(RB_JOINT_CYLINDRICAL);
}
static void test_damping_power_revolute(void **state)
{
    power_type(RB_JOINT_REVOLUTE);
}
static void test_damping_power_translational(void **state)
{
    power_type(RB_JOINT_TRANSLATIONAL);
}

/* ---- a free pair --------------------------------------------------------------------------------
 * Body 0 (6 kg) and body 1 (14 kg), both free, joined by the bushing at arms si, sj off their
 * CoMs; axis ai on body 0, aj on body 1, aligned at the compiled pose (undeformed there). */
static const double PAIR_SI[3] = {0.1, 0.05, -0.08}, PAIR_SJ[3] = {-0.12, 0.03, 0.1};
static const double PAIR_AI[3] = {0.0, 0.6, 0.8}, PAIR_HI[3] = {1.0, 0.0, 0.0};
static const double PAIR_ROT0[3] = {0.3, -0.2, 0.5}, PAIR_ROT1[3] = {-0.4, 0.1, 0.2};

static rb_model *pair_model(int type, const int *shape, double b)
{
    rb_spec *s = rb_spec_new();
    s->gravity[2] = 0.0;
    double p0[4], p1[4], A0[9], A1[9], r0[3] = {0.1, 0.2, 0.3}, r1[3], t[3], aw[3];
    quat_rotvec(p0, PAIR_ROT0);
    quat_rotvec(p1, PAIR_ROT1);
    rot_of(A0, p0);
    rot_of(A1, p1);
    rb_body *b0 = rbt_body(s, "b0", 6.0, 0.05, 0.08, 0.06, r0[0], r0[1], r0[2]);
    memcpy(b0->p0, p0, sizeof p0);
    /* r1 = r0 + A0 si - A1 sj: P_i = P_j */
    matvec(t, A0, PAIR_SI);
    copy3(r1, r0);
    axpy3(r1, 1.0, t);
    matvec(t, A1, PAIR_SJ);
    axpy3(r1, -1.0, t);
    rb_body *b1 = rbt_body(s, "b1", 14.0, 0.3, 0.2, 0.25, r1[0], r1[1], r1[2]);
    memcpy(b1->p0, p1, sizeof p1);
    int law[NDIR];
    add_laws(s, type, shape, b, NULL, 0, law);
    rb_joint *j = rb_spec_add_joint(s, "bush", type, RB_BUSHING, 0, 1);
    memcpy(j->law, law, sizeof law);
    copy3(j->si, PAIR_SI);
    copy3(j->sj, PAIR_SJ);
    copy3(j->ai, PAIR_AI);
    matvec(aw, A0, PAIR_AI);
    mattvec(j->aj, A1, aw);
    copy3(j->hi, PAIR_HI);
    return rbt_compile(s);
}

/* A random deformed state of the pair: body 0 at a random pose, body 1 rotated from the aligned
 * relative orientation by a random rotation of size ~rot about P_j, with P_j = P_i + dvec
 * (|dvec| ~ dscale). Velocities random (0.5 m/s, 5 rad/s) or zero. */
static void pair_state(const rb_model *m, rb_data *d, double dscale, double rot, int moving)
{
    double p0c[4], p1c[4], prel[4], c0[4], q[4], p0[4], p1[4], phi[3], Pi[3], Pj[3], dv[3];
    quat_rotvec(p0c, PAIR_ROT0);
    quat_rotvec(p1c, PAIR_ROT1);
    quat_conj(c0, p0c);
    quat_prod(prel, c0, p1c); /* p1 = p0 prel at the compiled pose */
    rand3(phi, 1.0);
    quat_rotvec(p0, phi);
    double r0[3];
    rand3(r0, 0.3);
    memcpy(st_p(d, 0), p0, sizeof p0);
    copy3(st_r(d, 0), r0);
    world_of(d, 0, PAIR_SI, Pi);
    axpy3(Pi, 1.0, r0);
    rand3(dv, dscale);
    copy3(Pj, Pi);
    axpy3(Pj, 1.0, dv);
    rand3(phi, rot);
    quat_rotvec(q, phi);
    quat_prod(p1, p0, prel);
    quat_prod(c0, q, p1); /* world rotation q after the aligned pose */
    place(d, 1, c0, PAIR_SJ, Pj);
    for (int b = 0; b < 2; b++) {
        double v[3] = {0, 0, 0}, w[3] = {0, 0, 0};
        if (moving) rand3(v, 0.5), rand3(w, 5.0);
        copy3(st_v(m, d, b), v);
        copy3(st_w(m, d, b), w);
    }
}

/* Random deformed states, random velocities, damping in every direction (cubic radial/tilt,
 * table axial/torsion): dE/dt from ydot equals the bushing's damping power and is negative.
 * Same difference step and error budget as power_case, but the elastic power here can exceed the
 * damping power several times: tolerance 1e-6 relative to the damping power. */
static void power_random_type(int type)
{
    const int shape[NDIR] = {LAW_CUBIC, LAW_TABLE, LAW_CUBIC, LAW_TABLE};
    rb_model *m = pair_model(type, shape, B_DEF);
    rb_data *d = rb_data_make(m);
    double worst = 0.0;
    for (int trial = 0; trial < 8; trial++) {
        pair_state(m, d, 2e-3, 0.05, 1);
        eval(m, d);
        double power = d->bushing[0].power;
        assert_true(power < 0.0);
        double dEdt = energy_rate(m, d, 1e-7);
        assert_near(dEdt, power, 1e-6 * fabs(power));
        worst = fmax(worst, fabs(dEdt - power) / fabs(power));
    }
    assert_int_equal(d->warning[RB_WARN_LAW_RANGE], 0);
    print_message("damping power %s, random states: worst relative error %.2e (tol 1e-6)\n",
                  TYPE_NAME[type], worst);
    rb_data_free(d);
    rb_model_free(m);
}

static void test_damping_power_random(void **state)
{
    for (int type = 0; type <= RB_JOINT_TRANSLATIONAL; type++)
        power_random_type(type);
}

/* ---- clearance ---------------------------------------------------------------------------------
 */

/* Linear laws with a clearance band in every direction (body at the origin, P at its CoM, so
 * the deformations are set without roundoff from large coordinates).
 * Inside every band at once, with large velocities: force, moment and power exactly 0.
 * At each edge, alone and at rest: 0 at gap (1 - 1e-6), K (x - gap) at gap (1 + 1e-6) (which
 * tends to 0 with the distance to the edge: no jump) and K 2 gap at 3 gap. Tolerance 1e-6
 * relative: the deformation is recovered with roundoff ~1e-18 m or rad against x - gap >= 5e-10.
 * (At rest: the damping coefficient b f'(x - gap) of law.c steps from 0 to b f'(0) at the edge,
 * so with a rate the force steps by b f'(0) rate there.) */
static void clearance_type(int type)
{
    const double r0[3] = {0, 0, 0}, zero[3] = {0, 0, 0}, z[3] = {0, 0, 1};
    const int shape[NDIR] = {LAW_LINEAR, LAW_LINEAR, LAW_LINEAR, LAW_LINEAR};
    rb_model *m = rbt_compile(ground_spec(type, shape, B_DEF, GAP, 0, 5.0, 0.02, 0.03, r0));
    rb_data *d = rb_data_make(m);
    for (int trial = 0; trial < 10; trial++) {
        double dv[3], t[3], e[3], p[4], q1[4], q2[4], w[3], v[3];
        if (type == RB_JOINT_SPHERICAL) {
            rand3(dv, 1.0);
            unit3(dv);
            scale3(dv, dv, 0.9 * GAP[RB_DIR_RADIAL]);
        } else {
            rand_perp(dv, z);
            scale3(dv, dv, 0.9 * GAP[RB_DIR_RADIAL]);
            /* axial: inside the band for the revolute, a free 5 mm slide otherwise */
            dv[2] = type == RB_JOINT_REVOLUTE ? 0.9 * GAP[RB_DIR_AXIAL] : 5e-3;
        }
        rand_perp(e, z);
        scale3(t, e, type == RB_JOINT_SPHERICAL ? 1.0 : 0.9 * GAP[RB_DIR_TILT]);
        quat_rotvec(q1, t);
        /* torsion: inside the band for the translational, a free 0.5 rad spin otherwise */
        scale3(t, z, type == RB_JOINT_TRANSLATIONAL ? 0.9 * GAP[RB_DIR_TORSION] : 0.5);
        quat_rotvec(q2, t);
        quat_prod(p, q1, q2);
        scale3(dv, dv, -1.0); /* P_i = P_j - d */
        place(d, 0, p, zero, dv);
        rand3(v, 0.5), rand3(w, 5.0);
        move(m, d, 0, w, zero, v);
        eval(m, d);
        for (int k = 0; k < 3; k++) {
            assert_true(d->frc[k] == 0.0);
            assert_true(d->trq[k] == 0.0);
        }
        assert_true(d->bushing[0].power == 0.0);
    }
    const double e[3] = {0.6, 0.8, 0.0}, ex[3] = {1, 0, 0};
    double worst = 0.0;
    for (int dir = 0; dir < NDIR; dir++) {
        if (!has_dir(type, dir)) continue;
        const double fr[3] = {1.0 - 1e-6, 1.0 + 1e-6, 3.0};
        for (int k = 0; k < 3; k++) {
            double x = fr[k] * GAP[dir], p[4] = {1, 0, 0, 0}, X[3] = {0, 0, 0}, phi[3];
            switch (dir) {
            case RB_DIR_RADIAL:
                scale3(X, e, x);
                break;
            case RB_DIR_AXIAL:
                scale3(X, z, x);
                break;
            case RB_DIR_TILT:
                scale3(phi, ex, x), quat_rotvec(p, phi);
                break;
            default:
                scale3(phi, z, x), quat_rotvec(p, phi);
                break;
            }
            place(d, 0, p, zero, X);
            move(m, d, 0, zero, zero, zero);
            eval(m, d);
            double mag = dir <= RB_DIR_AXIAL ? norm3(d->frc) : norm3(d->trq);
            double expected = k == 0 ? 0.0 : KDIR[dir] * (x - GAP[dir]);
            assert_near(mag, expected, 1e-6 * expected);
            if (k) worst = fmax(worst, fabs(mag - expected) / expected);
        }
    }
    print_message("clearance %s: exactly 0 inside; edge and beyond, worst relative error %.2e "
                  "(tol 1e-6)\n",
                  TYPE_NAME[type], worst);
    rb_data_free(d);
    rb_model_free(m);
}

static void test_clearance_spherical(void **state)
{
    clearance_type(RB_JOINT_SPHERICAL);
}
static void test_clearance_cylindrical(void **state)
{
    clearance_type(RB_JOINT_CYLINDRICAL);
}
static void test_clearance_revolute(void **state)
{
    clearance_type(RB_JOINT_REVOLUTE);
}
static void test_clearance_translational(void **state)
{
    clearance_type(RB_JOINT_TRANSLATIONAL);
}

/* ---- a body hung from the ground at an arm (body j), generic axis -------------------------------
 * The ground is body i: P_i = r0 + sj fixed, axis AX in the world; the body (8 kg) is body j with
 * P_j at the arm sj from its CoM and the same axis in its frame (identity at the compiled pose). */
static const double HANG_R0[3] = {0.3, 0.1, -0.2}, HANG_SJ[3] = {0.1, -0.05, 0.08};
static const double HANG_AX[3] = {2.0 / 3.0, -1.0 / 3.0, 2.0 / 3.0};
static const double HANG_H[3] = {0.8944271909999159, 0.4472135954999579, 0.0}; /* (2,1,0)/sqrt5 */

static rb_model *hang_model(int type, const int *shape, double b, int constant)
{
    rb_spec *s = rb_spec_new();
    s->gravity[2] = 0.0;
    rbt_body(s, "hub", 8.0, 0.1, 0.12, 0.09, HANG_R0[0], HANG_R0[1], HANG_R0[2]);
    int law[NDIR];
    add_laws(s, type, shape, b, NULL, constant, law);
    rb_joint *j = rb_spec_add_joint(s, "bush", type, RB_BUSHING, RB_GROUND, 0);
    memcpy(j->law, law, sizeof law);
    copy3(j->si, HANG_R0);
    axpy3(j->si, 1.0, HANG_SJ);
    copy3(j->sj, HANG_SJ);
    copy3(j->ai, HANG_AX);
    copy3(j->aj, HANG_AX);
    copy3(j->hi, HANG_H);
    return rbt_compile(s);
}

/* ---- free directions ---------------------------------------------------------------------------
 */

/* From the undeformed pose, body j moves along the free directions of the bushing (damped in
 * every direction it has): spherical any rotation about P_j; cylindrical a 30 mm slide and a
 * 0.7 rad spin about the axis with 0.5 m/s and 20 rad/s; revolute the spin; translational the
 * slide. Force and moment must vanish up to roundoff: d = P_j - P_i is formed from coordinates of
 * ~0.5 m (error ~1e-16 m) and the point velocity from spins of 20 rad/s (~1e-15 m/s), which the
 * stiffness 1.5e6 N/m and damping 1.5e4 N s/m turn into ~1e-10 N: tolerance 1e-9 N and
 * 1e-9 N m (arms 0.14 m). */
static double free_undeformed_case(int type)
{
    const int shape[NDIR] = {LAW_LINEAR, LAW_LINEAR, LAW_LINEAR, LAW_LINEAR};
    rb_model *m = hang_model(type, shape, B_DEF, 0);
    rb_data *d = rb_data_make(m);
    double Pi[3], p[4], phi[3], w[3] = {0, 0, 0}, X[3], vP[3] = {0, 0, 0};
    copy3(Pi, HANG_R0);
    axpy3(Pi, 1.0, HANG_SJ);
    double slide = 0.0, u = 0.0, spin = 0.0, omega = 0.0;
    if (type == RB_JOINT_CYLINDRICAL || type == RB_JOINT_TRANSLATIONAL) slide = 0.03, u = 0.5;
    if (type == RB_JOINT_CYLINDRICAL || type == RB_JOINT_REVOLUTE) spin = 0.7, omega = 20.0;
    if (type == RB_JOINT_SPHERICAL) {
        set3(phi, 0.5, -0.3, 0.6);
        set3(w, 3.0, -2.0, 4.0);
    } else {
        scale3(phi, HANG_AX, spin);
        scale3(w, HANG_AX, omega);
    }
    quat_rotvec(p, phi);
    copy3(X, Pi);
    axpy3(X, slide, HANG_AX);
    scale3(vP, HANG_AX, u);
    place(d, 0, p, HANG_SJ, X);
    move(m, d, 0, w, HANG_SJ, vP);
    eval(m, d);
    double worst = fmax(norm3(d->frc), norm3(d->trq));
    assert_true(norm3(d->frc) <= 1e-9);
    assert_true(norm3(d->trq) <= 1e-9);
    rb_data_free(d);
    rb_model_free(m);
    return worst;
}

/* Free directions at a deformed state (radial 1.5 mm, axial 2 mm, tilt 0.03 rad, torsion
 * 0.05 rad), now with the moving body as body i (the ground is body j): the free motions are
 * those that leave every deformation unchanged: spherical any rotation about P_i; cylindrical a
 * slide along s_j and a spin about s_i through P_i; revolute the spin; translational the slide.
 * 1. The elastic generalised force along the free motion vanishes: |F.v + N.w| at rest, relative
 *    to |F||v| + |N||w|, below 1e-12 (roundoff).
 * 2. Damping adds nothing along it: force and moment with the free velocities equal those at
 *    rest, to 1e-12 of their size. */
static double free_deformed_case(int type)
{
    const int shape[NDIR] = {LAW_CUBIC, LAW_CUBIC, LAW_CUBIC, LAW_CUBIC};
    const double si[3] = {0.1, -0.05, 0.08}, r0[3] = {0.3, 0.1, -0.2}, zero[3] = {0, 0, 0};
    rb_spec *s = rb_spec_new();
    s->gravity[2] = 0.0;
    rbt_body(s, "arm", 8.0, 0.1, 0.12, 0.09, r0[0], r0[1], r0[2]);
    int law[NDIR];
    add_laws(s, type, shape, B_DEF, NULL, 0, law);
    rb_joint *j = rb_spec_add_joint(s, "bush", type, RB_BUSHING, 0, RB_GROUND);
    memcpy(j->law, law, sizeof law);
    copy3(j->si, si);
    copy3(j->sj, r0);
    axpy3(j->sj, 1.0, si);
    copy3(j->ai, HANG_AX);
    copy3(j->aj, HANG_AX);
    copy3(j->hi, HANG_H);
    rb_model *m = rbt_compile(s);
    rb_data *d = rb_data_make(m);

    double Pj[3], dv[3], rad[3], phi[3], q1[4], q2[4], p[4], Pi[3];
    copy3(Pj, r0);
    axpy3(Pj, 1.0, si);
    rand_perp(rad, HANG_AX);
    scale3(dv, rad, 1.5e-3);
    axpy3(dv, 2e-3, HANG_AX);
    rand_perp(phi, HANG_AX);
    scale3(phi, phi, 0.03);
    quat_rotvec(q1, phi);
    scale3(phi, HANG_AX, 0.05);
    quat_rotvec(q2, phi);
    quat_prod(p, q1, q2);
    sub3(Pi, Pj, dv);
    place(d, 0, p, si, Pi);
    double w[3] = {0, 0, 0}, vP[3] = {0, 0, 0}, ai[3];
    world_of(d, 0, HANG_AX, ai);
    if (type == RB_JOINT_SPHERICAL) set3(w, 3.0, -2.0, 4.0);
    if (type == RB_JOINT_CYLINDRICAL || type == RB_JOINT_REVOLUTE) scale3(w, ai, 20.0);
    if (type == RB_JOINT_CYLINDRICAL || type == RB_JOINT_TRANSLATIONAL) scale3(vP, HANG_AX, 0.5);

    move(m, d, 0, zero, si, zero);
    eval(m, d);
    double F0[3], N0[3], v[3];
    copy3(F0, d->frc);
    copy3(N0, d->trq);
    move(m, d, 0, w, si, vP);
    copy3(v, st_v(m, d, 0));
    double gen = fabs(dot3(F0, v) + dot3(N0, w)) / (norm3(F0) * norm3(v) + norm3(N0) * norm3(w));
    assert_true(gen <= 1e-12);
    eval(m, d);
    assert_vec_near(d->frc, F0, 1e-12 * norm3(F0));
    assert_vec_near(d->trq, N0, 1e-12 * norm3(N0));
    double worst = fmax(gen, fmax(dist3(d->frc, F0) / norm3(F0), dist3(d->trq, N0) / norm3(N0)));
    rb_data_free(d);
    rb_model_free(m);
    return worst;
}

static void free_type(int type)
{
    double a = free_undeformed_case(type), b = free_deformed_case(type);
    print_message("free directions %s: undeformed |f|,|n| <= %.2e (tol 1e-9), deformed relative "
                  "%.2e (tol 1e-12)\n",
                  TYPE_NAME[type], a, b);
}

static void test_free_spherical(void **state)
{
    free_type(RB_JOINT_SPHERICAL);
}
static void test_free_cylindrical(void **state)
{
    free_type(RB_JOINT_CYLINDRICAL);
}
static void test_free_revolute(void **state)
{
    free_type(RB_JOINT_REVOLUTE);
}
static void test_free_translational(void **state)
{
    free_type(RB_JOINT_TRANSLATIONAL);
}

/* ---- misalignment returns to alignment --------------------------------------------------------
 * A body (J_x = 0.02 kg m^2) on the ground, P at its CoM, tilted 0.1 rad about x and released.
 * Its tilt obeys J th'' + b K th' + K th = 0 exactly (the moment is -[f(th) + c th'] x), so
 * th(t) = th0 e^(-z w0 t) (cos wd t + z/sqrt(1-z^2) sin wd t), w0 = 102 rad/s, z = 0.51.
 * RK4 with h = 1e-4 s (h w0 = 0.01): global error ~ (h w0)^4 th0 ~ 1e-9 rad; tolerance 1e-8 th0.
 * The energy must not increase at any step: the per-step damping loss is at least
 * ~b K th'^2 h, except near the turning points where it vanishes quadratically; RK4's own
 * energy error for a damped linear oscillator is a loss, so only roundoff of E (~1e-16 E0) may
 * show: tolerance 1e-14 E0. */
static void misaligned_type(int type)
{
    const double r0[3] = {0.2, -0.1, 0.4}, zero[3] = {0, 0, 0}, ex[3] = {1, 0, 0};
    const double J = 0.02, K = KDIR[RB_DIR_TILT], th0 = 0.1, h = 1e-4;
    const int shape[NDIR] = {LAW_LINEAR, LAW_LINEAR, LAW_LINEAR, LAW_LINEAR};
    rb_model *m = rbt_compile(ground_spec(type, shape, B_DEF, NULL, 0, 5.0, J, 0.03, r0));
    rb_data *d = rb_data_make(m);
    double p[4], phi[3];
    scale3(phi, ex, th0);
    quat_rotvec(p, phi);
    place(d, 0, p, zero, r0);
    double w0 = sqrt(K / J), zeta = B_DEF * K / (2.0 * sqrt(K * J)),
           wd = w0 * sqrt(1 - zeta * zeta);
    double E = rbt_total_energy(m, d), E0 = E, worst_th = 0.0, worst_up = 0.0;
    int nstep = 3000;
    for (int k = 1; k <= nstep; k++) {
        rbt_rk4(m, d, h, 1);
        double En = rbt_total_energy(m, d);
        worst_up = fmax(worst_up, (En - E) / E0);
        assert_true(En <= E + 1e-14 * E0);
        E = En;
        double t = k * h, *q = st_p(d, 0);
        double th = 2.0 * atan2(q[1], q[0]);
        double an =
            th0 * exp(-zeta * w0 * t) * (cos(wd * t) + zeta / sqrt(1 - zeta * zeta) * sin(wd * t));
        worst_th = fmax(worst_th, fabs(th - an) / th0);
        assert_near(th, an, 1e-8 * th0);
        assert_near(q[2], 0.0, 1e-15); /* the motion stays a rotation about x */
        assert_near(q[3], 0.0, 1e-15);
    }
    /* back to alignment: after 0.3 s the envelope is e^(-15.7) ~ 1.5e-7 */
    rb_energy_t en;
    rb_energy(m, d, &en);
    assert_true(d->bushing[0].tilt < 2e-7 * th0);
    assert_true(E < 1e-12 * E0);
    print_message("misaligned %s: |th - analytic| <= %.2e th0 (tol 1e-8), max energy rise "
                  "%.2e E0 (tol 1e-14), final tilt %.2e rad\n",
                  TYPE_NAME[type], worst_th, worst_up, d->bushing[0].tilt);
    rb_data_free(d);
    rb_model_free(m);
}

static void test_misaligned_cylindrical(void **state)
{
    misaligned_type(RB_JOINT_CYLINDRICAL);
}
static void test_misaligned_revolute(void **state)
{
    misaligned_type(RB_JOINT_REVOLUTE);
}
static void test_misaligned_translational(void **state)
{
    misaligned_type(RB_JOINT_TRANSLATIONAL);
}

/* ---- zero deformation -------------------------------------------------------------------------
 * Every bushing starts at d = 0, theta = 0, alpha = 0, where d/|d| and u/|u| are 0/0. With
 * velocities v = (0.3, -0.2, 0.4) m/s, w = (3, -2, 4) rad/s of body j, the forces must be finite
 * and equal the limit of the damping law: with c = b f'(0) (cubic laws, f'(0) = K) or a constant
 * c, and dr = v_Pj (P_i fixed, d = 0):
 *   f_i = c_r dr (spherical) or c_r (I - a a^T) dr + c_a (a.dr) a (revolute axial),
 *   n_i = c_th (I - a a^T) w + c_tor (a.w) a (translational torsion),
 * on body j: f_j = -f_i at P, n_j = -n_i. Tolerance 1e-12 relative (roundoff only).
 * Limit: at a deformation of 1e-9 m / 1e-9 rad the forces differ from these by the elastic part
 * (<= K_r 1e-9 = 1.5e-3 N, arm x that and K_th 1e-9 in moment) plus a relative O(1e-9) change of
 * the damping: bounded by 2 x (elastic) + 1e-6 x |f_j|. */
static void zero_case(int type, int constant)
{
    const int shape[NDIR] = {constant ? LAW_LINEAR : LAW_CUBIC, constant ? LAW_LINEAR : LAW_CUBIC,
                             constant ? LAW_LINEAR : LAW_CUBIC, constant ? LAW_LINEAR : LAW_CUBIC};
    rb_model *m = hang_model(type, shape, B_DEF, constant);
    rb_data *d = rb_data_make(m);
    double v[3] = {0.3, -0.2, 0.4}, w[3] = {3.0, -2.0, 4.0}, vP[3], t[3];
    cross3(t, w, HANG_SJ);
    copy3(vP, v);
    axpy3(vP, 1.0, t);
    move(m, d, 0, w, HANG_SJ, vP);
    eval(m, d);
    /* c per direction: b K (proportional, f'(0) = K) or the constant b K given to add_law */
    double c[NDIR];
    for (int q = 0; q < NDIR; q++)
        c[q] = has_dir(type, q) ? B_DEF * KDIR[q] : 0.0;
    const double *a = HANG_AX;
    double fi[3] = {0, 0, 0}, ni[3] = {0, 0, 0};
    if (type == RB_JOINT_SPHERICAL) {
        scale3(fi, vP, c[RB_DIR_RADIAL]);
    } else {
        copy3(t, vP);
        axpy3(t, -dot3(a, vP), a);
        scale3(fi, t, c[RB_DIR_RADIAL]);
        axpy3(fi, c[RB_DIR_AXIAL] * dot3(a, vP), a);
        copy3(t, w);
        axpy3(t, -dot3(a, w), a);
        scale3(ni, t, c[RB_DIR_TILT]);
        axpy3(ni, c[RB_DIR_TORSION] * dot3(a, w), a);
    }
    double fj[3], nj[3];
    scale3(fj, fi, -1.0);
    cross3(nj, HANG_SJ, fj); /* f_j acts at P = CoM + sj (identity pose) */
    axpy3(nj, -1.0, ni);
    assert_vec_near(d->frc, fj, 1e-12 * norm3(fj));
    assert_vec_near(d->trq, nj, 1e-12 * norm3(nj));

    /* the limit: a tiny deformation, same velocities */
    double F0[3], N0[3], Pi[3], dv[3], phi[3], p[4];
    copy3(F0, d->frc);
    copy3(N0, d->trq);
    copy3(Pi, HANG_R0);
    axpy3(Pi, 1.0, HANG_SJ);
    rand3(dv, 1.0);
    unit3(dv);
    axpy3(Pi, 1e-9, dv);
    rand3(phi, 1.0);
    unit3(phi);
    scale3(phi, phi, 1e-9);
    quat_rotvec(p, phi);
    place(d, 0, p, HANG_SJ, Pi);
    move(m, d, 0, w, HANG_SJ, vP);
    eval(m, d);
    double el_f = KDIR[RB_DIR_RADIAL] * 1e-9,
           el_n = el_f * norm3(HANG_SJ) + KDIR[RB_DIR_TILT] * 1e-9;
    assert_vec_near(d->frc, F0, 2.0 * el_f + 1e-6 * norm3(F0));
    assert_vec_near(d->trq, N0, 2.0 * el_n + 1e-6 * norm3(N0));
    rb_data_free(d);
    rb_model_free(m);
}

static void zero_type(int type)
{
    zero_case(type, 0);
    zero_case(type, 1);
}

static void test_zero_deformation_spherical(void **state)
{
    zero_type(RB_JOINT_SPHERICAL);
}
static void test_zero_deformation_cylindrical(void **state)
{
    zero_type(RB_JOINT_CYLINDRICAL);
}
static void test_zero_deformation_revolute(void **state)
{
    zero_type(RB_JOINT_REVOLUTE);
}
static void test_zero_deformation_translational(void **state)
{
    zero_type(RB_JOINT_TRANSLATIONAL);
}

/* ---- elastic forces are -grad V ---------------------------------------------------------------
 * The pair at random deformed states (|d| ~ 2-3 mm, relative rotations ~0.06 rad), at rest.
 * Central differences of rb_energy's elastic energy with steps 1e-7 m (positions) and 1e-7 rad
 * (world-frame rotations p <- q(dpi) p) against the bushing's forces and moments about the CoMs:
 * truncation (h/x)^2 ~ 1e-9, roundoff eps V / (h |F|) ~ 1e-11. Tolerance 1e-6 relative to each
 * body's force or moment vector. Run with all laws (cubic radial/tilt, table axial/torsion), and
 * with the angular laws alone so that they are not hidden under the moments of the radial force. */
static double gradient_case(int type, int angular_only)
{
    int shape[NDIR] = {LAW_CUBIC, LAW_TABLE, LAW_CUBIC, LAW_TABLE};
    if (angular_only) shape[RB_DIR_RADIAL] = shape[RB_DIR_AXIAL] = -1;
    rb_model *m = pair_model(type, shape, 0.0);
    rb_data *d = rb_data_make(m);
    const double h = 1e-7;
    double worst = 0.0;
    for (int trial = 0; trial < 4; trial++) {
        pair_state(m, d, 2e-3, 0.06, 0);
        eval(m, d);
        double F[2][3], N[2][3];
        for (int b = 0; b < 2; b++)
            copy3(F[b], d->frc + 3 * b), copy3(N[b], d->trq + 3 * b);
        /* outputs on body j agree with what it receives (single bushing, no gravity) */
        assert_vec_near(d->bushing[0].force_world, F[1], 1e-13 * norm3(F[1]));
        assert_vec_near(d->bushing[0].moment_world, N[1], 1e-13 * norm3(N[1]));
        for (int b = 0; b < 2; b++) {
            double gF[3], gN[3], p0[4], *r = st_r(d, b), *p = st_p(d, b);
            memcpy(p0, p, sizeof p0);
            for (int c = 0; c < 3; c++) {
                double r0 = r[c];
                r[c] = r0 + h;
                double vp = elastic_energy(m, d);
                r[c] = r0 - h;
                double vm = elastic_energy(m, d);
                r[c] = r0;
                gF[c] = -(vp - vm) / (2.0 * h);
                double phi[3] = {0, 0, 0}, q[4];
                phi[c] = h;
                quat_rotvec(q, phi);
                quat_prod(p, q, p0);
                vp = elastic_energy(m, d);
                phi[c] = -h;
                quat_rotvec(q, phi);
                quat_prod(p, q, p0);
                vm = elastic_energy(m, d);
                memcpy(p, p0, sizeof p0);
                gN[c] = -(vp - vm) / (2.0 * h);
            }
            if (!angular_only) {
                assert_vec_near(F[b], gF, 1e-6 * norm3(F[b]));
                worst = fmax(worst, dist3(F[b], gF) / norm3(F[b]));
            } else {
                assert_true(norm3(F[b]) == 0.0 && norm3(gF) == 0.0);
            }
            assert_vec_near(N[b], gN, 1e-6 * norm3(N[b]));
            worst = fmax(worst, dist3(N[b], gN) / norm3(N[b]));
        }
    }
    assert_int_equal(d->warning[RB_WARN_LAW_RANGE], 0);
    rb_data_free(d);
    rb_model_free(m);
    return worst;
}

static void gradient_type(int type)
{
    double w = gradient_case(type, 0);
    if (type != RB_JOINT_SPHERICAL) w = fmax(w, gradient_case(type, 1));
    print_message("gradient %s: worst |F + grad V|/|F| %.2e (tol 1e-6)\n", TYPE_NAME[type], w);
}

static void test_gradient_spherical(void **state)
{
    gradient_type(RB_JOINT_SPHERICAL);
}
static void test_gradient_cylindrical(void **state)
{
    gradient_type(RB_JOINT_CYLINDRICAL);
}
static void test_gradient_revolute(void **state)
{
    gradient_type(RB_JOINT_REVOLUTE);
}
static void test_gradient_translational(void **state)
{
    gradient_type(RB_JOINT_TRANSLATIONAL);
}

/* ---- conservation in a free pair --------------------------------------------------------------
 */

/* Momentum scales: sum m|v| and sum (|r x m v| + |J w'|), so that a small total does not inflate
 * the relative error. */
static void momentum_scales(const rb_model *m, rb_data *d, double *sp, double *sl)
{
    *sp = *sl = 0.0;
    for (int b = 0; b < m->nbody; b++) {
        double mv[3], rx[3], Jw[3];
        scale3(mv, st_v(m, d, b), m->body[b].mass);
        cross3(rx, st_r(d, b), mv);
        matvec(Jw, m->body[b].inertia, st_w(m, d, b));
        *sp += norm3(mv);
        *sl += norm3(rx) + norm3(Jw);
    }
}

/* Undamped: 1 s of RK4 at h = 1e-5 s from a deformed start (|d| ~ 1 mm, relative rotation
 * ~0.03 rad) with random velocities. The fastest modes (radial through the arms, hardened by
 * the cubic law) are below ~1500 rad/s (1.0e3-1.25e3 measured by rb_stable_step): h w <= 0.015, and
 * RK4's energy error per step, (h w)^6 / 72 ~ 2e-13 relative, accumulates to ~2e-8 over 1e5 steps.
 * Tolerance 1e-6 relative for the energy, and for linear and angular momentum (linear momentum is a
 * linear invariant: RK4 keeps it to roundoff; angular momentum drifts as O(h^4)). Damped (b = 0.01
 * in every direction): 0.5 s at h = 5e-6 s. The spectral radius is then 1.1e4-1.4e4 1/s (measured
 * by power iteration, rb_stable_step), h|lambda| <= 0.07. The energy, sampled after every step,
 * must never increase beyond roundoff, 1e-13 E0, and the energy lost must be the time integral of
 * the bushing's damping power (composite Simpson over pairs of steps; with RK4's own error both are
 * O(h^4): 3e-6 relative measured, 5e-5 at twice the step; tolerance 1e-4). What is not lost, the
 * motion of the CoM, the free spins and the rigid rotation of the pair, is kept. */
static void conservation_type(int type)
{
    const int shape[NDIR] = {LAW_CUBIC, LAW_TABLE, LAW_CUBIC, LAW_TABLE};
    double werr[3] = {0, 0, 0}, wup = 0.0, wint = 0.0;
    for (int damped = 0; damped < 2; damped++) {
        rb_model *m = pair_model(type, shape, damped ? B_DEF : 0.0);
        rb_data *d = rb_data_make(m);
        pair_state(m, d, 1e-3, 0.03, 1);
        rb_energy_t e0, e;
        rb_energy(m, d, &e0);
        double E0 = e0.kinetic + e0.elastic, Eprev = E0, sp, sl;
        double P0 = d->bushing[0].power, Pmid = 0.0, dissipated = 0.0;
        momentum_scales(m, d, &sp, &sl);
        /* undamped: the variable-step reference (adaptive Dormand-Prince, rtol 1e-10) over 1 s
         * in 100 segments; damped: RK4 at 5 us, so that the reported power can be integrated
         * step by step (Simpson) */
        const double h = damped ? 5e-6 : 1e-2;
        int nstep = damped ? 100000 : 100, every = 1;
        for (int k = 1; k <= nstep; k++) {
            if (damped)
                rbt_rk4(m, d, h, 1);
            else
                assert_int_equal(rb_reference_integrate_method(m, d, d->t + h, 1e-10, 1e-12,
                                                               RB_REF_DORMAND_PRINCE),
                                 0);
            if (k % every) continue;
            rb_energy(m, d, &e);
            double E = e.kinetic + e.elastic;
            if (damped) {
                double P1 = d->bushing[0].power; /* Simpson over pairs of steps */
                if (k % 2) {
                    Pmid = P1;
                } else {
                    dissipated -= h / 3.0 * (P0 + 4.0 * Pmid + P1);
                    P0 = P1;
                }
                wup = fmax(wup, (E - Eprev) / E0);
                assert_true(E <= Eprev + 1e-13 * E0);
                Eprev = E;
                continue;
            }
            werr[0] = fmax(werr[0], fabs(E - E0) / E0);
            assert_near(E, E0, 1e-6 * E0);
            double dp[3], dl[3];
            sub3(dp, e.momentum, e0.momentum);
            sub3(dl, e.angular, e0.angular);
            werr[1] = fmax(werr[1], norm3(dp) / sp);
            werr[2] = fmax(werr[2], norm3(dl) / sl);
            assert_true(norm3(dp) <= 1e-6 * sp);
            assert_true(norm3(dl) <= 1e-6 * sl);
        }
        if (damped) {
            double lost = E0 - Eprev;
            wint = fmax(wint, fabs(lost - dissipated) / lost);
            assert_near(lost, dissipated, 1e-4 * lost);
        }
        assert_int_equal(d->warning[RB_WARN_LAW_RANGE], 0);
        assert_int_equal(d->warning[RB_WARN_NONFINITE], 0);
        rb_data_free(d);
        rb_model_free(m);
    }
    print_message(
        "conservation %s: energy %.2e, momentum %.2e, angular momentum %.2e (tol 1e-6); "
        "damped: max energy rise %.2e E0 (tol 1e-13), |lost - int power| %.2e (tol 1e-4)\n",
        TYPE_NAME[type], werr[0], werr[1], werr[2], wup, wint);
}

static void test_conservation_spherical(void **state)
{
    conservation_type(RB_JOINT_SPHERICAL);
}
static void test_conservation_cylindrical(void **state)
{
    conservation_type(RB_JOINT_CYLINDRICAL);
}
static void test_conservation_revolute(void **state)
{
    conservation_type(RB_JOINT_REVOLUTE);
}
static void test_conservation_translational(void **state)
{
    conservation_type(RB_JOINT_TRANSLATIONAL);
}

/* rb_atan2 (the tilt and rotational-spring angles) and rb_hypot (the tire's slips) against libm:
 * within 2 ulp over the series' range, its edge and beyond it (libm's own there), signs and 0;
 * the series' worst relative error printed. */
static void test_fast_atan2_hypot(void **state)
{
    (void)state;
    double worst = 0.0;
    for (int k = 0; k <= 20000; k++) {
        double x = 0.5 + 1.5 * (k % 97) / 97.0, r = -0.14 + 0.28 * k / 20000.0, y = r * x;
        double a = rb_atan2(y, x), b = atan2(y, x);
        double e = b != 0.0 ? fabs(a - b) / fabs(b) : fabs(a);
        if (e > worst) worst = e;
        assert_true(fabs(a - b) <= 2.0 * DBL_EPSILON * fabs(b) + 1e-300);
        double h = rb_hypot(y, x), g = hypot(y, x);
        assert_true(fabs(h - g) <= 2.0 * DBL_EPSILON * g);
    }
    assert_true(rb_atan2(0.0, 1.0) == 0.0);
    assert_true(rb_atan2(1.0, 0.0) == atan2(1.0, 0.0));
    assert_true(rb_atan2(0.5, -1.0) == atan2(0.5, -1.0));
    assert_true(rb_atan2(-0.1, 1.0) == -rb_atan2(0.1, 1.0));
    assert_true(rb_hypot(0.0, 0.0) == 0.0);
    printf("[ info     ] rb_atan2 against atan2 for |y/x| <= 0.14: worst relative difference "
           "%.2e (%.2f ulp)\n",
           worst, worst / DBL_EPSILON);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fast_atan2_hypot),
        cmocka_unit_test(test_static_spherical),
        cmocka_unit_test(test_static_cylindrical),
        cmocka_unit_test(test_static_revolute),
        cmocka_unit_test(test_static_translational),
        cmocka_unit_test(test_damping_power_spherical),
        cmocka_unit_test(test_damping_power_cylindrical),
        cmocka_unit_test(test_damping_power_revolute),
        cmocka_unit_test(test_damping_power_translational),
        cmocka_unit_test(test_damping_power_random),
        cmocka_unit_test(test_clearance_spherical),
        cmocka_unit_test(test_clearance_cylindrical),
        cmocka_unit_test(test_clearance_revolute),
        cmocka_unit_test(test_clearance_translational),
        cmocka_unit_test(test_free_spherical),
        cmocka_unit_test(test_free_cylindrical),
        cmocka_unit_test(test_free_revolute),
        cmocka_unit_test(test_free_translational),
        cmocka_unit_test(test_misaligned_cylindrical),
        cmocka_unit_test(test_misaligned_revolute),
        cmocka_unit_test(test_misaligned_translational),
        cmocka_unit_test(test_zero_deformation_spherical),
        cmocka_unit_test(test_zero_deformation_cylindrical),
        cmocka_unit_test(test_zero_deformation_revolute),
        cmocka_unit_test(test_zero_deformation_translational),
        cmocka_unit_test(test_gradient_spherical),
        cmocka_unit_test(test_gradient_cylindrical),
        cmocka_unit_test(test_gradient_revolute),
        cmocka_unit_test(test_gradient_translational),
        cmocka_unit_test(test_conservation_spherical),
        cmocka_unit_test(test_conservation_cylindrical),
        cmocka_unit_test(test_conservation_revolute),
        cmocka_unit_test(test_conservation_translational),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
