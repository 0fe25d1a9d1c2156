/* test_load.c: the YAML model loader (server/load/load.c).
 *
 * Numbers parsed from the file are compared exactly: strtod and the C compiler both round a
 * decimal literal to the nearest double, so "1.976" in YAML and 1.976 here are the same value.
 * Values the loader computes (e0 from e, unit axes, carried references) are compared to the
 * formula within TOL = 1e-14, a few ulps of the O(1) results.
 *
 * Every error snippet asserts the exact line:col and a piece of the message. Snippets are
 * written to a temporary file; fixtures live in tests/data/load/. The source tree is found
 * through RB_SOURCE_DIR (set by ctest), else the current directory.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "rb_load.h"
#include "rb_math.h"
#include "rb_test_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define TOL 1e-14

static rb_spec *load_fixture(const char *rel)
{
    char msg[1024];
    rb_error err;
    rb_spec *s = rb_spec_load(rbt_path(rel), &err);
    if (!s) print_error("%s\n", rb_error_str(&err, msg, sizeof msg));
    assert_non_null(s);
    return s;
}

/* ---- snippets in temporary files ------------------------------------------------------------- */

static char tmp_path[64];

static rb_spec *load_text(const char *yaml, rb_error *err)
{
    snprintf(tmp_path, sizeof tmp_path, "/tmp/rb_test_load_XXXXXX");
    int fd = mkstemp(tmp_path);
    assert_true(fd >= 0);
    size_t n = strlen(yaml);
    assert_true(write(fd, yaml, n) == (ssize_t)n);
    close(fd);
    rb_spec *s = rb_spec_load(tmp_path, err);
    unlink(tmp_path);
    return s;
}

#define EXPECT_ERROR(yaml, line, col, substr) expect_error(yaml, line, col, substr, __LINE__)
static void expect_error(const char *yaml, int line, int col, const char *substr, int at)
{
    rb_error err;
    char msg[1024];
    rb_spec *s = load_text(yaml, &err);
    int ok = !s && err.line == line && err.col == col && strstr(err.msg, substr) &&
             !strcmp(err.file, tmp_path);
    if (!ok)
        print_error("test_load.c:%d: expected %d:%d \"%s\"\n  got %s\n", at, line, col, substr,
                    s ? "a spec (no error)" : rb_error_str(&err, msg, sizeof msg));
    rb_spec_free(s);
    assert_true(ok);
}

static rb_spec *expect_ok(const char *yaml)
{
    rb_error err;
    char msg[1024];
    rb_spec *s = load_text(yaml, &err);
    if (!s) print_error("%s\n", rb_error_str(&err, msg, sizeof msg));
    assert_non_null(s);
    return s;
}

/* A valid body, 4 lines: later lines of a snippet start at line 5. */
#define BODY                                                                                       \
    "bodies:\n"                                                                                    \
    "  - name: arm_l\n"                                                                            \
    "    mass: 2\n"                                                                                \
    "    inertia: [1, 1, 1]\n"

/* Lines 6 to 10 after BODY "joints:\n" (to 11 for the bushing): a joint j1 from ground to arm_l,
 * both points at the origin. */
#define J1(type_lines)                                                                             \
    "  - name: j1\n" type_lines "    bodies: [ground, arm_l]\n"                                    \
    "    point_i: [0, 0, 0]\n"                                                                     \
    "    point_j: [0, 0, 0]\n"
#define J1_SPHERICAL J1("    type: spherical\n")
#define J1_REVOLUTE  J1("    type: revolute\n")
#define J1_BUSHING                                                                                 \
    J1("    type: spherical\n"                                                                     \
       "    model: bushing\n")

/* ---- valid files ----------------------------------------------------------------------------- */

static void test_pendulum_numbers(void **state)
{
    (void)state;
    rb_spec *s = load_fixture("config/models/pendulum.yaml");
    assert_string_equal(s->source, rbt_path("config/models/pendulum.yaml"));
    assert_int_equal(s->nbody, 1);
    assert_int_equal(s->njoint, 1);
    assert_int_equal(s->nforce, 0);
    assert_int_equal(s->nlaw, 0);
    assert_int_equal(s->ninput, 0);

    assert_true(s->gravity[0] == 0 && s->gravity[1] == 0 && s->gravity[2] == -9.81);
    assert_true(s->baumgarte_alpha == 10 && s->baumgarte_beta == 10);
    assert_true(s->regularization == 1e-10);
    assert_true(s->drift_warn == 1e-3);
    assert_int_equal(s->refine, 1); /* the default: the dynamics' solve refines */
    assert_string_equal(s->integ.table, "zonneveld_5_3_4");
    assert_int_equal(s->integ.stages, 0);   /* auto */
    assert_int_equal(s->integ.substeps, 0); /* auto */
    assert_true(s->integ.dt == 0.001);
    assert_true(s->integ.safety == 0.8);
    assert_true(s->integ.rtol == 1e-8 && s->integ.atol == 1e-10);

    const rb_body *b = &s->body[0];
    assert_string_equal(b->name, "rod");
    assert_true(b->mass == 1.0);
    const double J[9] = {0.0208333, 0, 0, 0, 0.0208333, 0, 0, 0, 5.0e-5};
    for (int k = 0; k < 9; k++)
        assert_true(b->inertia[k] == J[k]);
    assert_true(b->r0[0] == -0.11985638 && b->r0[1] == 0 && b->r0[2] == -0.21939564);
    /* axis-angle: p = (cos(a/2), sin(a/2) u), a = 0.5 rad about +y */
    assert_near(b->p0[0], cos(0.25), TOL);
    assert_near(b->p0[1], 0.0, TOL);
    assert_near(b->p0[2], sin(0.25), TOL);
    assert_near(b->p0[3], 0.0, TOL);
    assert_vec(b->v0, 0, 0, 0, 0);
    assert_vec(b->w0, 0, 0, 0, 0);
    assert_int_equal(b->src_line, 24);
    assert_int_equal(b->src_col, 5);

    const rb_joint *j = &s->joint[0];
    assert_string_equal(j->name, "pivot");
    assert_int_equal(j->type, RB_JOINT_REVOLUTE);
    assert_int_equal(j->model, RB_IDEAL);
    assert_int_equal(j->bi, RB_GROUND);
    assert_int_equal(j->bj, 0);
    assert_vec(j->si, 0, 0, 0, 0);
    assert_vec(j->sj, 0, 0, 0.25, 0);
    assert_vec(j->ai, 0, 1, 0, 0);
    assert_vec(j->aj, 0, 1, 0, 0);
    /* no refs: h_i = x (least aligned with y); h_j = A_rod^T x = (cos 0.5, 0, sin 0.5) */
    assert_vec(j->hi, 1, 0, 0, TOL);
    assert_vec(j->hj, cos(0.5), 0, sin(0.5), TOL);
    assert_true(j->length == -1.0);
    assert_int_equal(j->drive.kind, RB_DRIVE_NONE);
    for (int k = 0; k < RB_DIR_COUNT; k++)
        assert_int_equal(j->law[k], -1);
    assert_int_equal(j->src_line, 31);
    assert_int_equal(j->src_col, 5);
    rb_spec_free(s);
}

static void test_pendulum_model_load(void **state)
{
    (void)state;
    char msg[1024];
    rb_error err;
    rb_model *m = rb_model_load(rbt_path("config/models/pendulum.yaml"), &err);
    if (!m) print_error("%s\n", rb_error_str(&err, msg, sizeof msg));
    assert_non_null(m);
    assert_int_equal(m->nbody, 1);
    assert_int_equal(m->njoint, 1);
    assert_int_equal(m->nconstr, 5); /* a revolute joint removes 5 of 6 freedoms */
    assert_int_equal(rb_model_find_joint(m, "pivot"), 0);
    rb_model_free(m);
}

/* A compile error comes back as the compiler filled it: the body's own line:col. */
static void test_model_load_compile_error(void **state)
{
    (void)state;
    rb_error err;
    snprintf(tmp_path, sizeof tmp_path, "/tmp/rb_test_load_XXXXXX");
    int fd = mkstemp(tmp_path);
    assert_true(fd >= 0);
    const char *yaml = "bodies:\n"
                       "  - name: bad\n"
                       "    mass: 1\n"
                       "    inertia: [1, 1, 1, 2, 0, 0]\n"; /* Ixy = 2 > sqrt(Ixx Iyy): not SPD */
    assert_true(write(fd, yaml, strlen(yaml)) == (ssize_t)strlen(yaml));
    close(fd);
    rb_model *m = rb_model_load(tmp_path, &err);
    unlink(tmp_path);
    assert_null(m);
    assert_string_equal(err.file, tmp_path);
    assert_int_equal(err.line, 2);
    assert_int_equal(err.col, 5);
    assert_non_null(strstr(err.msg, "positive definite"));
}

static void test_number_forms(void **state)
{
    (void)state;
    /* hex is not a decimal number */
    EXPECT_ERROR("bodies:\n"
                 "  - name: a\n"
                 "    mass: 2\n"
                 "    inertia: [1, 1, 1]\n"
                 "    velocity: [3, 0x0, 0]\n",
                 5, 19, "key 'velocity', item 2: expected a number (got '0x0')");
    /* ints, floats and exponent forms pass */
    rb_spec *s = expect_ok("bodies:\n"
                           "  - name: a\n"
                           "    mass: +2\n"
                           "    inertia: [.5, 5., 1E0]\n"
                           "    position: [-0, 1e-3, -2.5E+2]\n");
    assert_true(s->body[0].mass == 2.0);
    assert_true(s->body[0].inertia[0] == 0.5 && s->body[0].inertia[4] == 5.0 &&
                s->body[0].inertia[8] == 1.0);
    assert_true(s->body[0].r0[0] == 0.0 && s->body[0].r0[1] == 1e-3 && s->body[0].r0[2] == -250.0);
    rb_spec_free(s);
}

static void test_orientation_forms(void **state)
{
    (void)state;
    rb_spec *s = expect_ok(
        "bodies:\n"
        "  - {name: a, mass: 1, inertia: [1, 1, 1], orientation: {e: [0.1, -0.2, 0.3]}}\n"
        "  - {name: b, mass: 1, inertia: [1, 1, 1], orientation: {euler: [0.5, 0.5, 0.5, 0.5]}}\n"
        "  - {name: c, mass: 1, inertia: [1, 1, 1], orientation: {axis: [0, 0, 2], angle_deg: "
        "90}}\n"
        "  - {name: d, mass: 1, inertia: [1, 1, 1]}\n");
    assert_near(s->body[0].p0[0], sqrt(1 - 0.01 - 0.04 - 0.09), TOL); /* e0 = +sqrt(1 - |e|^2) */
    assert_true(s->body[0].p0[1] == 0.1 && s->body[0].p0[2] == -0.2 && s->body[0].p0[3] == 0.3);
    for (int k = 0; k < 4; k++)
        assert_true(s->body[1].p0[k] == 0.5);
    assert_near(s->body[2].p0[0], sqrt(0.5), TOL); /* 90 deg about z */
    assert_vec(s->body[2].p0 + 1, 0, 0, sqrt(0.5), TOL);
    assert_true(s->body[3].p0[0] == 1 && s->body[3].p0[1] == 0 && s->body[3].p0[2] == 0 &&
                s->body[3].p0[3] == 0);
    rb_spec_free(s);
}

/* ---- mirroring (S = diag(1, -1, 1), paper-data.md section 3) --------------------------------- */

static void test_mirror_bodies(void **state)
{
    (void)state;
    rb_spec *s = load_fixture("tests/data/load/mirror.yaml");
    assert_int_equal(s->nbody, 5);
    const char *names[] = {"chassis", "knuckle_l", "knuckle_r", "arm_l", "arm_r"};
    for (int k = 0; k < 5; k++)
        assert_string_equal(s->body[k].name, names[k]);
    const rb_body *l = &s->body[1], *r = &s->body[2];

    assert_true(r->mass == 8.897);
    assert_vec(l->r0, 1.0092, -0.6138, -0.1071, 0);
    assert_vec(r->r0, 1.0092, 0.6138, -0.1071, 0);
    /* e-form: e0 = +sqrt(1 - |e|^2); mirrored (e0, -e1, e2, -e3) */
    double e0 = sqrt(1 - 0.0443 * 0.0443 - 0.0436 * 0.0436 - 0.0019 * 0.0019);
    assert_near(l->p0[0], e0, TOL);
    assert_true(l->p0[1] == -0.0443 && l->p0[2] == -0.0436 && l->p0[3] == -0.0019);
    assert_near(r->p0[0], e0, TOL);
    assert_true(r->p0[1] == 0.0443 && r->p0[2] == -0.0436 && r->p0[3] == 0.0019);
    /* J -> S J S: Ixy and Iyz flip, Ixz stays */
    const double Jl[9] = {0.158, 0.001, 0.002, 0.001, 0.155, 0.003, 0.002, 0.003, 0.048};
    const double Jr[9] = {0.158, -0.001, 0.002, -0.001, 0.155, -0.003, 0.002, -0.003, 0.048};
    for (int k = 0; k < 9; k++) {
        assert_true(l->inertia[k] == Jl[k]);
        assert_true(r->inertia[k] == Jr[k]);
    }
    assert_vec(r->v0, 25, -0.5, -0.2, 0);  /* world velocity: S v */
    assert_vec(r->w0, -0.1, 0.2, -0.3, 0); /* pseudo-vector: (-wx, wy, -wz) */
    assert_int_equal(r->src_line, 25);     /* the copy points at its original */
    assert_int_equal(r->src_col, 5);
    /* A' = S A S holds for the parameters above: check one entry of the rotation matrices. */
    double Al[9], Ar[9];
    quat_to_mat(Al, l->p0);
    quat_to_mat(Ar, r->p0);
    static const double sg[3] = {1, -1, 1};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            assert_near(Ar[3 * i + j], sg[i] * sg[j] * Al[3 * i + j], TOL);
    rb_spec_free(s);
}

static void test_mirror_joints(void **state)
{
    (void)state;
    rb_spec *s = load_fixture("tests/data/load/mirror.yaml");
    assert_int_equal(s->njoint, 6);
    const char *names[] = {"j5_l", "j5_r", "kingpin_l", "kingpin_r", "tierod_l", "tierod_r"};
    for (int k = 0; k < 6; k++)
        assert_string_equal(s->joint[k].name, names[k]);

    /* bushing revolute: axis from q (Q - P = (0.231, 0, 0)); copy on chassis and arm_r */
    const rb_joint *l = &s->joint[0], *r = &s->joint[1];
    assert_int_equal(l->model, RB_BUSHING);
    assert_int_equal(l->bi, 0);
    assert_int_equal(l->bj, 3);
    assert_int_equal(r->bi, 0); /* chassis: no chassis_r, same body */
    assert_int_equal(r->bj, 4); /* arm_r */
    assert_vec(r->si, 0.8628, 0.3423, -0.2200, 0);
    assert_vec(r->sj, -0.1187, -0.1368, 0.0, 0);
    assert_vec(l->ai, 1, 0, 0, TOL);
    assert_vec(r->ai, 1, 0, 0, TOL);
    assert_vec(r->aj, 1, 0, 0, TOL);
    double n = sqrt(1.04); /* ref_i (0, 0.2, 1) is already perpendicular to x */
    assert_vec(l->hi, 0, 0.2 / n, 1 / n, TOL);
    assert_vec(l->hj, 0, 0.2 / n, 1 / n, TOL); /* carried: both frames are the identity */
    assert_vec(r->hi, 0, -0.2 / n, 1 / n, TOL);
    assert_vec(r->hj, 0, -0.2 / n, 1 / n, TOL);
    for (int k = 0; k < RB_DIR_COUNT; k++)
        assert_int_equal(r->law[k], l->law[k]); /* same laws */
    assert_int_equal(l->law[RB_DIR_RADIAL], 0);
    assert_int_equal(l->law[RB_DIR_AXIAL], 3); /* inline: "j5_l.axial" */
    assert_int_equal(l->law[RB_DIR_TILT], 1);
    assert_int_equal(l->law[RB_DIR_TORSION], -1);
    assert_int_equal(r->src_line, 40);

    /* revolute with an angle drive: axis normalised; drive values turn the other way */
    l = &s->joint[2], r = &s->joint[3];
    assert_int_equal(r->bj, 2); /* knuckle_r */
    assert_vec(l->ai, 0, 0, 1, 0);
    assert_vec(r->ai, 0, 0, 1, 0);
    assert_int_equal(l->drive_target, RB_DRIVE_ANGLE);
    assert_int_equal(l->drive.kind, RB_DRIVE_SINE);
    assert_true(l->drive.a[0] == 0.01 && l->drive.a[1] == 0.1 && l->drive.a[2] == 5 &&
                l->drive.a[3] == 0.2);
    assert_true(r->drive.a[0] == -0.01 && r->drive.a[1] == -0.1 && r->drive.a[2] == 5 &&
                r->drive.a[3] == 0.2);
    /* no refs: h_i = x; h_j = A_knuckle^T A_chassis h_i made perpendicular to a_j */
    assert_vec(l->hi, 1, 0, 0, TOL);
    double A[9], h[3];
    quat_to_mat(A, s->body[1].p0);
    m3_tmulv(h, A, l->hi);
    v3_axpy(h, -v3_dot(h, l->aj), l->aj);
    v3_normalize(h);
    assert_vec(l->hj, h[0], h[1], h[2], TOL);
    assert_vec(r->hi, 1, 0, 0, TOL);
    assert_vec(r->hj, h[0], -h[1], h[2], TOL);

    /* distance joint with a point drive following an input */
    l = &s->joint[4], r = &s->joint[5];
    assert_int_equal(l->type, RB_JOINT_DISTANCE);
    assert_true(l->length == -1.0 && r->length == -1.0);
    assert_int_equal(r->bj, 2);
    assert_int_equal(l->drive.kind, RB_DRIVE_INPUT);
    assert_int_equal(r->drive.channel, 0);
    assert_int_equal(r->drive_target, RB_DRIVE_POINT);
    assert_vec(l->drive_dir, 0, 1, 0, 0);
    assert_vec(r->drive_dir, 0, -1, 0, 0);
    assert_vec(r->si, 0.858, 0.250, -0.120, 0);
    assert_vec(r->sj, -0.1570, -0.0320, -0.0568, 0);
    rb_spec_free(s);
}

static void test_mirror_forces(void **state)
{
    (void)state;
    rb_spec *s = load_fixture("tests/data/load/mirror.yaml");
    assert_int_equal(s->nforce, 7);
    const char *names[] = {"spring1_l",  "spring1_r",  "bar_l",       "bar_r",
                           "traction_l", "traction_r", "chassis_load"};
    for (int k = 0; k < 7; k++)
        assert_string_equal(s->force[k].name, names[k]);

    const rb_force *l = &s->force[0], *r = &s->force[1];
    assert_int_equal(r->type, RB_FORCE_TSDA);
    assert_int_equal(r->bi, 2);
    assert_int_equal(r->bj, 0);
    assert_vec(r->si, -0.029, -0.071, 0.213, 0);
    assert_vec(r->sj, 0.9363, 0.4970, 0.3980, 0);
    assert_true(r->k == 59190 && r->c == 7919 && r->length0 == 0.33);
    assert_int_equal(l->damper_law, 2);
    assert_int_equal(r->damper_law, 2);
    assert_int_equal(r->spring_law, -1);

    /* rsda: angle0 and actuator are measured about the mirrored axis, so they change sign */
    l = &s->force[2], r = &s->force[3];
    assert_int_equal(r->bj, 4);
    assert_vec(r->ai, 1, 0, 0, 0);
    assert_vec(r->hi, 0, 0, 1, 0);
    assert_vec(r->hj, 0, 0, 1, 0);
    assert_true(l->k == 2000 && r->k == 2000);
    assert_true(l->angle0 == 0.05 && r->angle0 == -0.05);
    assert_true(l->actuator == 3 && r->actuator == -3);
    assert_int_equal(l->spring_law, 4); /* inline: "bar_l.spring" */
    assert_int_equal(r->spring_law, 4);
    assert_int_equal(r->drive.kind, RB_DRIVE_RAMP);
    assert_true(r->drive.a[0] == 1 && r->drive.a[1] == -2);

    /* point load in body frame: force a vector, torque a pseudo-vector */
    l = &s->force[4], r = &s->force[5];
    assert_int_equal(l->bi, 1);
    assert_int_equal(r->bi, 2);
    assert_int_equal(r->bj, RB_GROUND);
    assert_int_equal(r->body_frame, 1);
    assert_vec(r->si, 0.01, 0.02, 0.03, 0);
    assert_vec(l->force, 3, 4, 5, 0);
    assert_vec(r->force, 3, -4, 5, 0);
    assert_vec(l->torque, 1, 15, 2, 0);
    assert_vec(r->torque, -1, 15, -2, 0);

    l = &s->force[6];
    assert_int_equal(l->bi, 0);
    assert_int_equal(l->body_frame, 0);
    assert_vec(l->si, 0, 0, 0, 0);
    assert_vec(l->force, 0, 0, -100, 0);
    assert_int_equal(l->src_line, 103);
    rb_spec_free(s);
}

/* ---- laws ------------------------------------------------------------------------------------ */

static void test_laws_shared_and_inline(void **state)
{
    (void)state;
    rb_spec *s = load_fixture("tests/data/load/mirror.yaml");
    assert_int_equal(s->nlaw, 5);
    const rb_law *l = &s->law[0];
    assert_string_equal(l->name, "radial_rb");
    assert_int_equal(l->kind, RB_LAW_LINEAR);
    assert_true(l->k == 1.5e6);
    assert_int_equal(l->damping, RB_DAMP_PROPORTIONAL);
    assert_true(l->damp == 0.01 && l->gap == 0);
    assert_int_equal(l->src_line, 7);

    l = &s->law[2];
    assert_string_equal(l->name, "stop");
    assert_int_equal(l->kind, RB_LAW_POLY);
    assert_int_equal(l->ncoef, 3);
    assert_true(l->coef[0] == 0 && l->coef[1] == 1e5 && l->coef[2] == -2.5e6);
    assert_int_equal(l->damping, RB_DAMP_CONSTANT);
    assert_true(l->damp == 120);

    l = &s->law[3];
    assert_string_equal(l->name, "j5_l.axial");
    assert_int_equal(l->kind, RB_LAW_LINEAR);
    assert_true(l->k == 3.0e5 && l->damp == 0.01);
    assert_int_equal(l->src_line, 51);
    assert_int_equal(l->src_col, 14);

    l = &s->law[4];
    assert_string_equal(l->name, "bar_l.spring");
    assert_int_equal(l->kind, RB_LAW_PWL);
    assert_int_equal(l->npts, 3);
    assert_true(l->x[0] == -0.1 && l->x[1] == 0 && l->x[2] == 0.1);
    assert_true(l->y[0] == -50 && l->y[1] == 0 && l->y[2] == 80);
    assert_int_equal(l->src_line, 92);
    assert_int_equal(l->src_col, 17);
    assert_int_equal(l->damping, RB_DAMP_PROPORTIONAL); /* default: none (b = 0) */
    assert_true(l->damp == 0);
    rb_spec_free(s);
}

static void test_pchip_table(void **state)
{
    (void)state;
    rb_spec *s = load_fixture("tests/data/load/mirror.yaml");
    const rb_law *l = &s->law[1];
    assert_string_equal(l->name, "tilt_rb");
    assert_int_equal(l->kind, RB_LAW_PCHIP);
    assert_int_equal(l->npts, 3);
    const double x[3] = {0, 0.01, 0.05}, y[3] = {0, 2.1, 14.0};
    for (int k = 0; k < 3; k++)
        assert_true(l->x[k] == x[k] && l->y[k] == y[k]);
    assert_true(l->gap == 0.001);
    assert_null(l->slope); /* computed by rb_law_prepare at compile */
    rb_spec_free(s);
}

/* ---- error paths ----------------------------------------------------------------------------- */

static void test_error_syntax(void **state)
{
    (void)state;
    EXPECT_ERROR("bodies:\n"
                 "  - name: a\n"
                 "    mass: 1\n"
                 "   inertia: [1, 1, 1]\n",
                 4, 4, "YAML syntax error: did not find expected '-' indicator");
    EXPECT_ERROR("bodies:\n"
                 "  - name: a\n"
                 "    mass: [1, 2\n"
                 "    inertia: [1, 1, 1]\n",
                 4, 12,
                 "did not find expected ',' or ']' (while parsing a flow sequence at line 3");
    /* reader error: only a byte offset from libyaml, turned into line:col */
    EXPECT_ERROR("bodies: []\n\xff\n", 2, 1, "invalid leading UTF-8 octet");
    EXPECT_ERROR("bodies: *nope\n", 1, 9, "found undefined alias");
    EXPECT_ERROR("bodies: []\n---\nbodies: []\n", 3, 1, "one YAML document");
}

static void test_error_unknown_key(void **state)
{
    (void)state;
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    masss: 2\n"
                 "    inertia: [1, 1, 1]\n",
                 3, 5, "unknown key 'masss' in body (expected one of: name, mass, inertia,");
    EXPECT_ERROR("bodys: []\n", 1, 1, "unknown key 'bodys' at the top level (expected one of:");
    EXPECT_ERROR("model: {gravity: [0, 0, -9.81], baumgarte: {alpha: 1, gamma: 2}}\n", 1, 55,
                 "unknown key 'gamma' in baumgarte");
    EXPECT_ERROR(BODY "    orientation: {e: [0, 0, 0], angel: 1}\n", 5, 33,
                 "unknown key 'angel' in orientation");
    /* known to laws, not to this type */
    EXPECT_ERROR("laws:\n"
                 "  - name: a\n"
                 "    type: linear\n"
                 "    k: 1\n"
                 "    coef: [1]\n",
                 5, 5, "law 'a': key 'coef' is not used by a linear law");
    EXPECT_ERROR(BODY "joints:\n" J1_SPHERICAL "    axis_i: [0, 0, 1]\n", 11, 5,
                 "joint 'j1': key 'axis_i' is not used by a spherical joint");
    EXPECT_ERROR("bodies:\n"
                 "  - name: a\n"
                 "    mass: 2\n"
                 "    mass: 3\n",
                 4, 5, "duplicate key 'mass' (first at line 3, col 5)");
}

static void test_error_wrong_type(void **state)
{
    (void)state;
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    mass: [1, 2]\n"
                 "    inertia: [1, 1, 1]\n",
                 3, 11, "body 'arm_l': key 'mass': expected a number (got a list)");
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    mass: abc\n",
                 3, 11, "key 'mass': expected a number (got 'abc')");
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    mass: '2'\n",
                 3, 11, "key 'mass': expected a number (got the quoted string '2')");
    EXPECT_ERROR("bodies: {a: 1}\n", 1, 9, "key 'bodies': expected a list (got a mapping)");
    EXPECT_ERROR("bodies:\n  - arm_l\n", 2, 5, "bodies, item 1: expected a mapping (got 'arm_l')");
    EXPECT_ERROR("- a\n- b\n", 1, 1, "expected a mapping at the top level (got a list)");
    EXPECT_ERROR(BODY "    mirror: yes\n", 5, 13,
                 "key 'mirror': expected true or false (got 'yes')");
    EXPECT_ERROR("integrator: {stages: 2.5}\n", 1, 22,
                 "key 'stages': expected 'auto' or a positive integer (got '2.5')");
    EXPECT_ERROR(BODY "    orientation: [1, 0, 0, 0]\n", 5, 18,
                 "key 'orientation': expected a mapping");
}

static void test_error_vector_length(void **state)
{
    (void)state;
    EXPECT_ERROR(BODY "    position: [1, 2]\n", 5, 15,
                 "body 'arm_l': key 'position': expected 3 numbers (got 2)");
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    mass: 2\n"
                 "    inertia: [1, 1, 1, 0]\n",
                 4, 14, "key 'inertia': expected 3 or 6 numbers (got 4)");
    EXPECT_ERROR("model: {gravity: 9.81}\n", 1, 18,
                 "model: key 'gravity': expected a list of 3 numbers (got '9.81')");
    EXPECT_ERROR(BODY "    orientation: {euler: [1, 0, 0]}\n", 5, 26,
                 "key 'euler': expected 4 numbers (got 3)");
    EXPECT_ERROR("laws:\n  - {name: a, type: pwl, table: [[0, 0], [1, 2, 3]]}\n", 2, 42,
                 "key 'table', item 2: expected 2 numbers [x, f] (got 3)");
    EXPECT_ERROR("laws:\n  - {name: a, type: pchip, table: [[0, 0]]}\n", 2, 35,
                 "key 'table': expected at least 2 points [x, f] (got 1)");
}

static void test_error_bad_values(void **state)
{
    (void)state;
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    mass: -3\n"
                 "    inertia: [1, 1, 1]\n",
                 3, 11, "key 'mass': expected a positive number (got '-3')");
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    mass: 2\n"
                 "    inertia: [1, -1, 1]\n",
                 4, 18, "key 'inertia', item 2: expected a positive number (got '-1')");
    /* issue 14: mass 1e308 gave "assembly failed" (m g overflowed to inf) */
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    mass: 1e308\n"
                 "    inertia: [1, 1, 1]\n",
                 3, 11, "key 'mass': at most 1e+09 kg (got '1e308'");
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    mass: 2\n"
                 "    inertia: [1, 1e300, 1]\n",
                 4, 18, "key 'inertia', item 2: at most 1e+15 kg m^2 in magnitude (got '1e300')");
    EXPECT_ERROR(BODY "    orientation: {e: [1, 1, 0]}\n", 5, 22, "|e|^2 = 2 exceeds 1");
    EXPECT_ERROR(BODY "    orientation: {axis: [0, 0, 0], angle: 1}\n", 5, 25,
                 "key 'axis': expected a direction (got the zero vector)");
    EXPECT_ERROR("laws:\n"
                 "  - name: a\n"
                 "    type: pchip\n"
                 "    table: [[0, 0], [0.2, 1], [0.1, 2]]\n",
                 4, 31, "key 'table', item 3: x = 0.1 is not greater than the previous x = 0.2");
    EXPECT_ERROR("laws:\n  - {name: a, type: pwl, table: [[0, 1], [1, 2]]}\n", 2, 34,
                 "a table starting at x = 0 must have f = 0 there (got 1)");
    EXPECT_ERROR("laws:\n  - {name: a, type: linear, k: 1, damping: {b: 1, c: 2}}\n", 2, 51,
                 "give 'b' (stiffness-proportional) or 'c' (constant), not both");
    EXPECT_ERROR("laws:\n  - {name: a, type: linear, k: 1, clearance: -0.1}\n", 2, 46,
                 "key 'clearance': expected a non-negative number (got '-0.1')");
    EXPECT_ERROR("integrator: {safety: 1.5}\n", 1, 22,
                 "key 'safety': expected a number in (0, 1] (got '1.5')");
    EXPECT_ERROR("mirror: {from: _l, to: _l}\n", 1, 9, "'from' and 'to' must differ");
    EXPECT_ERROR(BODY "joints:\n" J1_REVOLUTE "    q_i: [0, 0, 0]\n"
                      "    axis_j: [0, 0, 1]\n",
                 11, 10, "key 'q_i': coincides with 'point_i', so the axis is undefined");
    EXPECT_ERROR(BODY "joints:\n" J1_REVOLUTE "    axis_i: [0, 0, 1]\n"
                      "    axis_j: [0, 0, 1]\n"
                      "    ref_i: [0, 0, -3]\n",
                 13, 12, "key 'ref_i': parallel to the axis");
    EXPECT_ERROR(BODY "bodies2: 1\n", 5, 1, "unknown key 'bodies2' at the top level");
    EXPECT_ERROR("bodies:\n  - {name: ground, mass: 1, inertia: [1, 1, 1]}\n", 2, 12,
                 "body name 'ground' is reserved");
    EXPECT_ERROR("bodies:\n  - {name: 'a b', mass: 1, inertia: [1, 1, 1]}\n", 2, 12,
                 "key 'name': name 'a b' contains a blank");
}

/* Issue 13 keys: the tire's relaxation and the integrator's running estimate. */
static void test_relaxation_and_recheck_keys(void **state)
{
    (void)state;
    rb_spec *s = expect_ok(BODY "forces:\n"
                                "  - name: t\n"
                                "    type: tire\n"
                                "    bodies: [arm_l]\n"
                                "    axis_i: [0, 1, 0]\n"
                                "    tire: {relaxation_length: 0.3, relaxation_damping: 0.002,\n"
                                "           rolling_resistance_length: 0.004}\n"
                                "integrator: {table: rkc2, max_stages: 40, recheck_every: 7}\n");
    assert_true(s->force[0].tire.relax == 0.3 && s->force[0].tire.relax_damping == 0.002 &&
                s->force[0].tire.rr_length == 0.004);
    assert_int_equal(s->integ.max_stages, 40);
    assert_int_equal(s->integ.recheck_every, 7);
    rb_spec_free(s);
    s = expect_ok("integrator: {recheck_every: off}\n");
    assert_int_equal(s->integ.recheck_every, -1);
    rb_spec_free(s);
    s = expect_ok(BODY "forces:\n  - {name: t, type: tire, bodies: [arm_l], axis_i: [0, 1, 0]}\n");
    assert_true(s->force[0].tire.relax == 0.0); /* the paper's steady-state tire by default */
    rb_spec_free(s);
    EXPECT_ERROR("integrator: {recheck_every: -3}\n", 1, 29,
                 "key 'recheck_every': expected 'auto' or a positive integer (got '-3')");
    EXPECT_ERROR(BODY "forces:\n  - {name: t, type: tire, bodies: [arm_l], axis_i: [0, 1, 0],\n"
                      "     tire: {relaxation_length: -1}}\n",
                 7, 32, "key 'relaxation_length': expected a non-negative number (got '-1')");
}

/* A snippet loaded as one of its variants (rb_spec_load_variant). */
static rb_spec *expect_ok_variant(const char *yaml, const char *variant)
{
    rb_error err;
    char msg[1024];
    snprintf(tmp_path, sizeof tmp_path, "/tmp/rb_test_load_XXXXXX");
    int fd = mkstemp(tmp_path);
    assert_true(fd >= 0);
    size_t n = strlen(yaml);
    assert_true(write(fd, yaml, n) == (ssize_t)n);
    close(fd);
    rb_spec *s = rb_spec_load_variant(tmp_path, variant, &err);
    unlink(tmp_path);
    if (!s) print_error("%s\n", rb_error_str(&err, msg, sizeof msg));
    assert_non_null(s);
    return s;
}

/* Issue 18: a variant's own integrator keys over the section's (`integrator.variants`), and the
 * table names checked at their line:col. */
#define VARIANTS_AB "variants: {names: [ideal, bushing], default: ideal}\n"
#define IV          VARIANTS_AB "integrator:\n  variants:\n" /* entries from line 4 */
static void test_integrator_variants(void **state)
{
    (void)state;
    const char *yaml = VARIANTS_AB "integrator:\n"
                                   "  table: rkc2\n"
                                   "  min_stages: 3\n"
                                   "  variants:\n"
                                   "    bushing: {table: mrkc2, recheck_every: 7}\n";
    rb_spec *s = expect_ok_variant(yaml, "ideal");
    assert_string_equal(s->integ.table, "rkc2");
    assert_int_equal(s->integ.min_stages, 3);
    assert_int_equal(s->integ.recheck_every, 0);
    rb_spec_free(s);
    s = expect_ok_variant(yaml, "bushing");
    assert_string_equal(s->integ.table, "mrkc2");
    assert_int_equal(s->integ.min_stages, 3); /* the section's, not overridden */
    assert_int_equal(s->integ.recheck_every, 7);
    assert_true(s->integ.dt == 0.001);
    rb_spec_free(s);
    s = expect_ok(yaml); /* the default variant, ideal */
    assert_string_equal(s->integ.table, "rkc2");
    rb_spec_free(s);

    /* refused, at line:col: the table name at the section and in a variant; an unknown variant,
     * or variants where the model declares none; bad values in every variant's entry, not only
     * the loaded one's; dt; a repeated variant (also in a joint's `models:`) */
    static const struct {
        const char *yaml;
        int line, col;
        const char *msg;
    } bad[] = {
        {"integrator: {table: rk5}\n", 1, 21,
         "integrator: key 'table': unknown integrator table 'rk5' (accepted: "},
        {IV "    bushing: {table: mrkc3}\n", 4, 22,
         "key 'table': unknown integrator table 'mrkc3' (accepted: "},
        {IV "    bushy: {table: mrkc2}\n", 4, 5,
         "unknown variant 'bushy' (declared variants: ideal, bushing)"},
        {"integrator:\n  variants: {bushing: {table: mrkc2}}\n", 2, 14,
         "unknown variant 'bushing' (declared variants: none)"},
        {IV "    bushing: {stages: 0}\n", 4, 23,
         "key 'stages': expected 'auto' or a positive integer (got '0')"},
        {IV "    bushing: {safety: 2}\n", 4, 23,
         "key 'safety': expected a number in (0, 1] (got '2')"},
        {IV "    bushing: {tabel: mrkc2}\n", 4, 15,
         "unknown key 'tabel' in integrator.variants.bushing"},
        {IV "    bushing: {dt: 0.002}\n", 4, 19,
         "variant 'bushing': key 'dt' is the run's tick, the same for every variant"},
        {IV "    bushing: mrkc2\n", 4, 14,
         "variant 'bushing': expected a mapping of integrator keys (got 'mrkc2')"},
        {VARIANTS_AB "integrator:\n  variants: [bushing]\n", 3, 13,
         "key 'variants': expected a mapping {variant: {table: ..., ...}}"},
        {VARIANTS_AB "integrator:\n  variants: {}\n", 3, 13,
         "key 'variants': expected a mapping {variant: {table: ..., ...}}"},
        {IV "    bushing: {table: mrkc2}\n"
            "    bushing: {table: rkc2}\n",
         5, 5, "duplicate variant 'bushing' (first at line 4, col 5)"},
        {VARIANTS_AB BODY "joints:\n" J1_SPHERICAL
                          "    models: {bushing: bushing, bushing: ideal}\n",
         12, 32, "joint 'j1': duplicate variant 'bushing' (first at line 12, col 14)"},
    };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++)
        EXPECT_ERROR(bad[k].yaml, bad[k].line, bad[k].col, bad[k].msg);
}

/* Issue 18: the paper's car runs its bushing variant on mrkc2 (-10 % instructions a tick, 0.74
 * against 2.30 mm lateral deviation from the reference: docs/performance.md), ideal and compliant
 * on rkc2; paper_car_mf61.yaml the same, eps_car.yaml all on rkc2 (mrkc2 there: 8.6 % more
 * instructions in the weave's first second, less accurate). rb_run_compile (what rtbush-batch,
 * the server, its variant switch and rtbush-closedloop build their runs with) takes the
 * variant's table, and an explicit table (rtbush-batch --table) wins. */
static void test_paper_car_variant_tables(void **state)
{
    (void)state;
    static const char *const files[] = {"config/vehicles/paper_car.yaml",
                                        "config/vehicles/eps_car.yaml",
                                        "config/vehicles/paper_car_mf61.yaml"};
    static const char *const variant[] = {"ideal", "bushing", "compliant"};
    static const char *const table[3][3] = {
        {"rkc2", "mrkc2", "rkc2"}, {"rkc2", "rkc2", "rkc2"}, {"rkc2", "mrkc2", "rkc2"}};
    char msg[1024];
    rb_error err;
    for (int f = 0; f < 3; f++)
        for (int v = 0; v < 3; v++) {
            rb_spec *s = rb_spec_load_variant(rbt_path(files[f]), variant[v], &err);
            if (!s) print_error("%s\n", rb_error_str(&err, msg, sizeof msg));
            assert_non_null(s);
            if (strcmp(s->integ.table, table[f][v]))
                print_error("%s, %s: table %s, expected %s\n", files[f], variant[v], s->integ.table,
                            table[f][v]);
            assert_string_equal(s->integ.table, table[f][v]);
            assert_int_equal(s->integ.min_stages, 3);
            assert_true(s->integ.dt == 0.001);
            rb_spec_free(s);
        }
    rb_spec *s = rb_spec_load(rbt_path(files[0]), &err); /* the default variant: bushing */
    assert_non_null(s);
    assert_string_equal(s->variant, "bushing");
    assert_string_equal(s->integ.table, "mrkc2");
    rb_spec_free(s);
    rb_run_opts o = rb_run_opts_default();
    for (int v = 0; v < 3; v++) {
        rb_model *m = rb_run_compile(rbt_path(files[0]), variant[v], NULL, &o, &err);
        assert_non_null(m);
        assert_string_equal(m->integ.table, table[0][v]);
        rb_model_free(m);
    }
    o.table = "rkc2";
    rb_model *m = rb_run_compile(rbt_path(files[0]), "bushing", NULL, &o, &err);
    assert_non_null(m);
    assert_string_equal(m->integ.table, "rkc2");
    rb_model_free(m);
}

static void test_error_nan(void **state)
{
    (void)state;
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    mass: .nan\n"
                 "    inertia: [1, 1, 1]\n",
                 3, 11, "key 'mass': expected a finite number (got '.nan')");
    EXPECT_ERROR(BODY "    position: [0, .inf, 0]\n", 5, 19,
                 "key 'position', item 2: expected a finite number (got '.inf')");
    EXPECT_ERROR(BODY "    velocity: [0, 0, -1e999]\n", 5, 22,
                 "key 'velocity', item 3: expected a finite number (got '-1e999')");
    EXPECT_ERROR("model: {drift_warn: NaN}\n", 1, 21, "expected a finite number (got 'NaN')");
    EXPECT_ERROR("model: {refine: maybe}\n", 1, 17, "refine");
}

static void test_error_unknown_body(void **state)
{
    (void)state;
    EXPECT_ERROR(BODY "joints:\n"
                      "  - name: j1\n"
                      "    type: spherical\n"
                      "    bodies: [ground, armm]\n"
                      "    point_i: [0, 0, 0]\n"
                      "    point_j: [0, 0, 0]\n",
                 8, 22, "joint 'j1': unknown body 'armm'");
    EXPECT_ERROR(BODY "forces:\n"
                      "  - {name: f, type: tsda, bodies: [arm_l, arm_l], point_i: [0, 0, 0], "
                      "point_j: [0, 0, 0], k: 1}\n",
                 6, 43, "force 'f': key 'bodies': both ends are 'arm_l'");
    EXPECT_ERROR(BODY "forces:\n"
                      "  - {name: f, type: point, bodies: [world], force: [0, 0, 1]}\n",
                 6, 37, "a point load needs a moving body (got 'world')");
}

static void test_error_unknown_law(void **state)
{
    (void)state;
    EXPECT_ERROR(BODY "laws:\n"
                      "  - {name: radial_rb, type: linear, k: 1}\n"
                      "joints:\n" J1_BUSHING "    laws: {radial: radial_rbb}\n",
                 14, 20, "joint 'j1': unknown law 'radial_rbb'");
    EXPECT_ERROR(BODY "forces:\n"
                      "  - {name: f, type: tsda, bodies: [ground, arm_l], point_i: [0, 0, 0], "
                      "point_j: [0, 0, 0], damper_law: nope}\n",
                 6, 104, "force 'f': unknown law 'nope'");
    /* inline laws are checked like shared ones, with their own name in the message */
    EXPECT_ERROR(BODY "joints:\n" J1_BUSHING "    laws: {radial: {type: linear, k: -5}}\n", 12, 38,
                 "law 'j1.radial': key 'k': expected a non-negative number (got '-5')");
    EXPECT_ERROR(BODY "joints:\n" J1_BUSHING "    laws: {radial: {name: x, type: linear, k: 5}}\n",
                 12, 21, "key 'name' is not allowed in an inline law (it is named 'j1.radial')");
    EXPECT_ERROR(BODY "joints:\n" J1_BUSHING "    laws: {axial: {type: linear, k: 5}}\n", 12, 12,
                 "bushing direction 'axial' is not used by a spherical joint (it uses: "
                 "radial)");
    EXPECT_ERROR(BODY "joints:\n" J1_SPHERICAL "    laws: {radial: {type: linear, k: 5}}\n", 11, 5,
                 "key 'laws' needs model: bushing");
}

static void test_error_duplicate_name(void **state)
{
    (void)state;
    EXPECT_ERROR(BODY "  - name: arm_l\n"
                      "    mass: 1\n"
                      "    inertia: [1, 1, 1]\n",
                 5, 11, "duplicate body name 'arm_l' (first defined at line 2, col 5)");
    EXPECT_ERROR("laws:\n"
                 "  - {name: a, type: linear, k: 1}\n"
                 "  - {name: a, type: linear, k: 2}\n",
                 3, 12, "duplicate law name 'a' (first defined at line 2, col 5)");
    /* an explicit body after a mirrored one of the same name */
    EXPECT_ERROR(BODY "    mirror: true\n"
                      "  - name: arm_r\n"
                      "    mass: 1\n"
                      "    inertia: [1, 1, 1]\n",
                 6, 11, "duplicate body name 'arm_r' (first defined at line 2, col 5)");
    /* a mirrored copy after an explicit one: reported at the mirror flag */
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_r\n"
                 "    mass: 2\n"
                 "    inertia: [1, 1, 1]\n"
                 "  - name: arm_l\n"
                 "    mass: 1\n"
                 "    inertia: [1, 1, 1]\n"
                 "    mirror: true\n",
                 8, 13,
                 "body 'arm_l': mirrored name 'arm_r' is already taken (first defined at "
                 "line 2, col 5)");
    EXPECT_ERROR("inputs: [steer, steer]\n", 1, 17, "duplicate input name 'steer'");
    /* a copy of a left-right element would join the right body to itself */
    EXPECT_ERROR(BODY "    mirror: true\n"
                      "forces:\n"
                      "  - {name: tie, type: tsda, bodies: [arm_l, arm_r], point_i: [0, 0, 0], "
                      "point_j: [0, 0, 0], k: 1, mirror: true}\n",
                 7, 107, "force 'tie': the mirrored copy would join 'arm_r' to itself");
    /* an inline law may not take a shared law's name */
    EXPECT_ERROR(BODY "laws:\n"
                      "  - {name: j1.radial, type: linear, k: 1}\n"
                      "joints:\n" J1_BUSHING "    laws: {radial: {type: linear, k: 5}}\n",
                 14, 20, "duplicate law name 'j1.radial' (first defined at line 6, col 5)");
}

static void test_error_missing_key(void **state)
{
    (void)state;
    EXPECT_ERROR("bodies:\n"
                 "  - name: arm_l\n"
                 "    mass: 2\n",
                 2, 5, "body 'arm_l': missing required key 'inertia'");
    EXPECT_ERROR("bodies:\n"
                 "  - mass: 2\n"
                 "    inertia: [1, 1, 1]\n",
                 2, 5, "bodies, item 1: missing required key 'name'");
    EXPECT_ERROR("laws:\n"
                 "  - name: a\n"
                 "    type: linear\n",
                 2, 5, "law 'a': missing required key 'k'");
    EXPECT_ERROR(BODY "joints:\n" J1_REVOLUTE "    axis_i: [0, 0, 1]\n", 6, 5,
                 "joint 'j1': missing required key 'axis_j' (or 'q_j')");
    EXPECT_ERROR(BODY "joints:\n"
                      "  - {name: j1, bodies: [ground, arm_l]}\n",
                 6, 5, "joint 'j1': missing required key 'type'");
    EXPECT_ERROR(BODY "joints:\n"
                      "  - {name: j1, type: spherical, model: bushing, bodies: [ground, arm_l], "
                      "point_i: [0, 0, 0], point_j: [0, 0, 0]}\n",
                 6, 5, "missing required key 'laws'");
    EXPECT_ERROR(BODY "forces:\n"
                      "  - {name: f, type: tsda, bodies: [ground, arm_l], point_i: [0, 0, 0], "
                      "point_j: [0, 0, 0]}\n",
                 6, 5, "a tsda force needs at least one of k, c, spring_law, damper_law, actuator");
    EXPECT_ERROR(BODY "forces:\n"
                      "  - {name: f, type: point, bodies: [arm_l]}\n",
                 6, 5, "missing required key 'force' (or 'torque')");
    EXPECT_ERROR(BODY "joints:\n"
                      "  - {name: j1, type: distance, bodies: [ground, arm_l], point_i: [0, 0, 0], "
                      "point_j: [0, 0, 1], drive: {target: point, type: sine, amplitude: 1}}\n",
                 6, 104, "joint 'j1': missing required key 'omega'");
}

static void test_error_bad_enum(void **state)
{
    (void)state;
    EXPECT_ERROR(BODY "joints:\n"
                      "  - name: j1\n"
                      "    type: revolut\n",
                 7, 11,
                 "key 'type': expected one of spherical, cylindrical, revolute, "
                 "translational, distance (got 'revolut')");
    EXPECT_ERROR("laws:\n  - {name: a, type: cubic}\n", 2, 21,
                 "key 'type': expected one of linear, polynomial, pchip, pwl (got 'cubic')");
    EXPECT_ERROR(BODY
                 "forces:\n"
                 "  - {name: f, type: point, bodies: [arm_l], torque: [0, 0, 1], frame: local}\n",
                 6, 71, "key 'frame': expected one of world, body (got 'local')");
    EXPECT_ERROR(BODY "joints:\n"
                      "  - {name: j1, type: distance, model: bushing}\n",
                 6, 39, "a distance joint is ideal only");
    EXPECT_ERROR(BODY
                 "joints:\n"
                 "  - {name: j1, type: spherical, bodies: [ground, arm_l], point_i: [0, 0, 0], "
                 "point_j: [0, 0, 0], drive: {target: angle, type: const, value: 1}}\n",
                 6, 114, "drive target 'angle' needs an ideal revolute or cylindrical joint");
    EXPECT_ERROR(BODY
                 "joints:\n"
                 "  - {name: j1, type: distance, bodies: [ground, arm_l], point_i: [0, 0, 0], "
                 "point_j: [0, 0, 1], drive: {target: length, type: const, value: 1, rate: 2}}\n",
                 6, 144, "key 'rate' is not used by a const drive");
    EXPECT_ERROR("inputs: [steer]\n" BODY "joints:\n"
                 "  - {name: j1, type: distance, bodies: [ground, arm_l], point_i: [0, 0, 0], "
                 "point_j: [0, 0, 1], drive: {target: length, type: input, input: stear}}\n",
                 7, 141, "unknown input 'stear' (declared inputs: steer)");
}

static void test_error_empty_and_missing_file(void **state)
{
    (void)state;
    EXPECT_ERROR("", 1, 1, "empty model file");
    EXPECT_ERROR("# only a comment\n", 1, 1, "empty model file");

    rb_error err;
    const char *path = "/nonexistent/rtbush/model.yaml";
    assert_null(rb_spec_load(path, &err));
    assert_string_equal(err.file, path);
    assert_int_equal(err.line, 0);
    assert_int_equal(err.col, 0);
    assert_non_null(strstr(err.msg, "cannot open the model file: No such file or directory"));
    assert_null(rb_model_load(path, &err));
    assert_int_equal(err.line, 0);

    assert_null(rb_spec_load("/tmp", &err));
    assert_non_null(strstr(err.msg, "it is a directory"));
    assert_null(rb_spec_load(NULL, &err));
    /* err may be NULL */
    assert_null(rb_spec_load(path, NULL));
    assert_null(load_text("bodies: [", NULL));
}

/* Empty sections are allowed (compile decides whether a model is usable). */
static void test_empty_sections(void **state)
{
    (void)state;
    rb_spec *s = expect_ok("model:\nbodies: []\njoints: ~\nforces:\n");
    assert_int_equal(s->nbody, 0);
    assert_true(s->gravity[2] == -9.81); /* rb_spec_new defaults stay */
    rb_spec_free(s);
}

/* ---- scenarios ------------------------------------------------------------------------------ */

#include "rb_car.h"

static int load_scenario_text(const char *yaml, rb_scenario *sc, rb_error *err)
{
    snprintf(tmp_path, sizeof tmp_path, "/tmp/rb_test_load_XXXXXX");
    int fd = mkstemp(tmp_path);
    assert_true(fd >= 0);
    assert_true(write(fd, yaml, strlen(yaml)) == (ssize_t)strlen(yaml));
    close(fd);
    int rc = rb_scenario_load(tmp_path, sc, err);
    unlink(tmp_path);
    return rc;
}

/* Issue 14: a settle of 2147484 s made the settling tick count overflow int (no settling at
 * all, then "front -nan %"); a duration of 3e6 s the run's (0 ticks, "completed": true). Both
 * are now refused at their node, with the documented maximum. */
static void test_scenario_time_limits(void **state)
{
    (void)state;
    const char *head = "scenario:\n  name: s\n  vehicle: v.yaml\n  road: r.yaml\n"
                       "  inputs: i.csv\n  speed_kmh: 90\n";
    char yaml[512];
    rb_scenario sc;
    rb_error err;
    snprintf(yaml, sizeof yaml, "%s  duration: 3.0\n  settle: 2147484\n", head);
    assert_int_equal(load_scenario_text(yaml, &sc, &err), -1);
    assert_int_equal(err.line, 8);
    assert_int_equal(err.col, 11);
    assert_non_null(strstr(err.msg, "key 'settle': at most 3600 s (got 2147484)"));
    snprintf(yaml, sizeof yaml, "%s  duration: 3e6\n", head);
    assert_int_equal(load_scenario_text(yaml, &sc, &err), -1);
    assert_int_equal(err.line, 7);
    assert_int_equal(err.col, 13);
    assert_non_null(strstr(err.msg, "key 'duration': at most 1e+06 s (got 3e6)"));
    /* a path that does not fit is refused, not cut (a cut path may name another file) */
    char longp[700];
    memset(longp, 'a', 600), longp[600] = 0;
    snprintf(yaml, sizeof yaml,
             "scenario:\n  name: s\n  vehicle: /tmp/%.*s\n  road: r.yaml\n"
             "  inputs: i.csv\n  speed_kmh: 90\n  duration: 3\n",
             400, longp);
    char *y2 = malloc(2048);
    snprintf(y2, 2048,
             "scenario:\n  name: s\n  vehicle: /tmp/%s\n  road: r.yaml\n"
             "  inputs: i.csv\n  speed_kmh: 90\n  duration: 3\n",
             longp);
    assert_int_equal(load_scenario_text(y2, &sc, &err), -1);
    free(y2);
    assert_int_equal(err.line, 3);
    assert_int_equal(err.col, 12);
    assert_non_null(strstr(err.msg, "key 'vehicle': the path is longer than 511 characters"));
    assert_int_equal(load_scenario_text(yaml, &sc, &err), 0); /* 405 characters fit */
    /* the limits themselves are accepted */
    snprintf(yaml, sizeof yaml, "%s  duration: 1e6\n  settle: 3600\n", head);
    assert_int_equal(load_scenario_text(yaml, &sc, &err), 0);
    assert_true(sc.duration == RB_MAX_DURATION_S && sc.settle == RB_MAX_SETTLE_S);
}

/* ---- the YAML front-end (rb_yaml.h) ------------------------------------------------------------
 */

#include <time.h>

static double cpu_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Writes text of n bytes made by gen into tmp_path. */
static void write_tmp(const char *text, size_t n)
{
    snprintf(tmp_path, sizeof tmp_path, "/tmp/rb_test_load_XXXXXX");
    int fd = mkstemp(tmp_path);
    assert_true(fd >= 0);
    assert_true(write(fd, text, n) == (ssize_t)n);
    close(fd);
}

/* 200 kB of [[[...]]] took 17.7 s before issue 14 (libyaml's scanner walks its stack of possible
 * simple keys, one per open flow collection, for every token). Now the 65th level is refused at
 * its position, and at once: the bound of 2 s of CPU is 9 times under the old figure and about
 * 500 times over the time it takes now (a few ms). */
static void test_yaml_nesting_limit(void **state)
{
    (void)state;
    size_t n = 100000;
    char *t = malloc(2 * n + 2);
    memset(t, '[', n), memset(t + n, ']', n), t[2 * n] = '\n';
    write_tmp(t, 2 * n + 1);
    rb_error err;
    double c0 = cpu_s();
    assert_null(rb_spec_load(tmp_path, &err));
    double used = cpu_s() - c0;
    unlink(tmp_path);
    assert_int_equal(err.line, 1);
    assert_int_equal(err.col, 65);
    assert_non_null(strstr(err.msg, "a list nested deeper than 64 levels"));
    assert_below(used, 2.0);
    /* block mappings count too; exactly 64 levels are accepted (then: an unknown key) */
    size_t k = 0;
    for (int d = 0; d < 65; d++)
        k += (size_t)sprintf(t + k, "%*sk%d:\n", 2 * d, "", d);
    write_tmp(t, k);
    assert_null(rb_spec_load(tmp_path, &err));
    unlink(tmp_path);
    assert_int_equal(err.line, 65);
    assert_non_null(strstr(err.msg, "a mapping nested deeper than 64 levels"));
    k = 0;
    for (int d = 0; d < 64; d++)
        k += (size_t)sprintf(t + k, "%*sk%d:\n", 2 * d, "", d);
    write_tmp(t, k);
    assert_null(rb_spec_load(tmp_path, &err));
    unlink(tmp_path);
    assert_non_null(strstr(err.msg, "unknown key 'k0'"));
    free(t);
}

/* A NUL byte (UTF-16 without a byte-order mark, a binary file) is named as such at its place;
 * a FIFO is refused without waiting for a writer. */
static void test_yaml_nul_and_fifo(void **state)
{
    (void)state;
    static const char u16[] = "b\0o\0d\0i\0e\0s\0:\0\n\0"; /* "bodies:" in UTF-16LE */
    write_tmp(u16, sizeof u16 - 1);
    rb_error err;
    assert_null(rb_spec_load(tmp_path, &err));
    unlink(tmp_path);
    assert_int_equal(err.line, 1);
    assert_int_equal(err.col, 2);
    assert_non_null(strstr(err.msg, "a NUL byte (byte 1): the model file is binary, or UTF-16"));
    /* with a byte-order mark libyaml reads UTF-16 itself */
    static const char bom[] = "\xff\xfem\0o\0d\0e\0l\0:\0\n\0";
    write_tmp(bom, sizeof bom - 1);
    rb_spec *s = rb_spec_load(tmp_path, &err);
    unlink(tmp_path);
    assert_non_null(s);
    rb_spec_free(s);
    char fifo[64];
    snprintf(fifo, sizeof fifo, "/tmp/rb_test_load_fifo.%d", (int)getpid());
    unlink(fifo);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    alarm(10); /* before: open() blocked until a writer came */
    assert_null(rb_spec_load(fifo, &err));
    rb_scenario sc;
    assert_int_equal(rb_scenario_load(fifo, &sc, &err), -1);
    alarm(0);
    unlink(fifo);
    assert_non_null(strstr(err.msg, "cannot open the scenario: it is a FIFO"));
}

/* n bodies in one flat list: the CPU time of rb_spec_load. */
static double load_bodies(int n)
{
    size_t cap = (size_t)n * 80 + 16, k = 0;
    char *t = malloc(cap);
    k += (size_t)sprintf(t, "bodies:\n");
    for (int i = 0; i < n; i++)
        k += (size_t)sprintf(
            t + k, "  - {name: b%d, mass: 1, inertia: [1, 1, 1], position: [%d, 0, 0]}\n", i, i);
    write_tmp(t, k);
    free(t);
    rb_error err;
    double c0 = cpu_s();
    rb_spec *s = rb_spec_load(tmp_path, &err);
    double used = cpu_s() - c0;
    unlink(tmp_path);
    assert_non_null(s);
    assert_int_equal(s->nbody, n);
    rb_spec_free(s);
    return used;
}

/* Loading grows linearly with a flat file: 8 times the bodies cost about 8 times the CPU time
 * (measured 8.4). Before issue 14 every new name was compared with every name before it: 49
 * times (1.6 s for 32000 bodies). The bound 16 sits between; CPU time, not wall time, so a busy
 * neighbour does not count. */
static void test_yaml_load_linear(void **state)
{
    (void)state;
    double t1 = load_bodies(4000), t8 = load_bodies(32000);
    print_message("4000 bodies: %.3f s, 32000 bodies: %.3f s CPU (ratio %.1f)\n", t1, t8, t8 / t1);
    assert_below(t8 / t1, 16.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pendulum_numbers),
        cmocka_unit_test(test_pendulum_model_load),
        cmocka_unit_test(test_model_load_compile_error),
        cmocka_unit_test(test_number_forms),
        cmocka_unit_test(test_orientation_forms),
        cmocka_unit_test(test_mirror_bodies),
        cmocka_unit_test(test_mirror_joints),
        cmocka_unit_test(test_mirror_forces),
        cmocka_unit_test(test_laws_shared_and_inline),
        cmocka_unit_test(test_pchip_table),
        cmocka_unit_test(test_error_syntax),
        cmocka_unit_test(test_error_unknown_key),
        cmocka_unit_test(test_error_wrong_type),
        cmocka_unit_test(test_error_vector_length),
        cmocka_unit_test(test_error_bad_values),
        cmocka_unit_test(test_relaxation_and_recheck_keys),
        cmocka_unit_test(test_integrator_variants),
        cmocka_unit_test(test_paper_car_variant_tables),
        cmocka_unit_test(test_error_nan),
        cmocka_unit_test(test_error_unknown_body),
        cmocka_unit_test(test_error_unknown_law),
        cmocka_unit_test(test_error_duplicate_name),
        cmocka_unit_test(test_error_missing_key),
        cmocka_unit_test(test_error_bad_enum),
        cmocka_unit_test(test_error_empty_and_missing_file),
        cmocka_unit_test(test_empty_sections),
        cmocka_unit_test(test_scenario_time_limits),
        cmocka_unit_test(test_yaml_nesting_limit),
        cmocka_unit_test(test_yaml_nul_and_fifo),
        cmocka_unit_test(test_yaml_load_linear),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
