/* test_model.c: the model compiler and the data (model.c).
 *
 * - Every error path of rb_model_compile, each on a spec built inline from a valid one with a
 *   single bad element: NULL, a message naming the element, and the element's src_line/src_col
 *   (12:3) and the spec's source file passed through to the error.
 * - Sizes (nq, nv, ny, constraint rows per joint type, bushings), look-ups, and what the
 *   compiler computes from the initial pose (TSDA free length, distance, unit frames).
 * - No allocation in the real-time path: after a warm-up rb_rhs, further rb_rhs calls do not
 *   allocate, for free bodies with force elements, for bushings and for ideal joints (the
 *   constraint solve). malloc, calloc, realloc, free and the aligned variants are replaced in
 *   this executable and forward to glibc's __libc_* entry points (rb_alloc_count.h).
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
#include "rb_alloc_count.h"
#include "rb_test_util.h"

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/asan_interface.h>
#endif

/* ---- helpers --------------------------------------------------------------------------------- */

/* Values the compiler computes from O(1) inputs in a few operations: a few ulps. */
#define TOL 1e-14

#define SRC_LINE 12
#define SRC_COL  3

/* A valid model: two bodies, an ideal revolute to the ground, a revolute bushing with a law,
 * a TSDA, an RSDA and a point load, one input. Every error test breaks one thing in it. */
static rb_spec *base_spec(void)
{
    rb_spec *s = rb_spec_new();
    snprintf(s->source, sizeof s->source, "model.yaml");
    rb_spec_add_input(s, "steer");
    int lin = rbt_linear_law(s, "rubber", 1e5, 1e-3);
    rbt_body(s, "chassis", 100, 10, 20, 30, 0, 0, 0.5);
    rbt_body(s, "wheel", 10, 0.5, 0.8, 0.5, 1, 0.8, 0.3);
    rb_joint *j = rb_spec_add_joint(s, "pivot", RB_JOINT_REVOLUTE, RB_IDEAL, RB_GROUND, 0);
    v3_set(j->si, 0, 0, 0.5);
    j = rb_spec_add_joint(s, "hub", RB_JOINT_REVOLUTE, RB_BUSHING, 0, 1);
    v3_set(j->si, 1, 0.8, -0.2);
    v3_set(j->ai, 0, 1, 0), v3_set(j->aj, 0, 1, 0);
    j->law[RB_DIR_RADIAL] = lin;
    rb_force *f = rb_spec_add_force(s, "strut", RB_FORCE_TSDA, 0, 1);
    f->k = 2e4, f->c = 1e3;
    f = rb_spec_add_force(s, "antiroll", RB_FORCE_RSDA, 0, 1);
    f->k = 1e3;
    f = rb_spec_add_force(s, "push", RB_FORCE_POINT, 1, RB_GROUND);
    v3_set(f->force, 0, 0, 100);
    return s;
}

static rb_body *body_named(rb_spec *s, const char *name)
{
    int k = rb_spec_find_body(s, name);
    assert_true(k >= 0);
    s->body[k].src_line = SRC_LINE, s->body[k].src_col = SRC_COL;
    return &s->body[k];
}
static rb_joint *joint_named(rb_spec *s, const char *name)
{
    for (int k = 0; k < s->njoint; k++)
        if (!strcmp(s->joint[k].name, name)) {
            s->joint[k].src_line = SRC_LINE, s->joint[k].src_col = SRC_COL;
            return &s->joint[k];
        }
    fail_msg("no joint %s", name);
    return NULL;
}
static rb_force *force_named(rb_spec *s, const char *name)
{
    for (int k = 0; k < s->nforce; k++)
        if (!strcmp(s->force[k].name, name)) {
            s->force[k].src_line = SRC_LINE, s->force[k].src_col = SRC_COL;
            return &s->force[k];
        }
    fail_msg("no force %s", name);
    return NULL;
}

/* Compile must fail with a message containing `name` and `what`, at line:col (0:0 for model
 * settings, which have no element), in the spec's file. Frees the spec. */
static void expect_error_at(rb_spec *s, const char *name, const char *what, int line, int col,
                            const char *file, int src_line)
{
    rb_error err;
    memset(&err, 0, sizeof err);
    rb_model *m = rb_model_compile(s, &err);
    char buf[1024];
    rb_error_str(&err, buf, sizeof buf);
    if (m || !strstr(err.msg, name) || !strstr(err.msg, what) || err.line != line ||
        err.col != col || strcmp(err.file, "model.yaml")) {
        print_error("%s:%d: expected an error naming '%s' ('%s') at %d:%d, got %s: \"%s\"\n", file,
                    src_line, name, what, line, col, m ? "a model" : "NULL", buf);
        rb_model_free(m);
        rb_spec_free(s);
        _fail(file, src_line);
    }
    rb_spec_free(s);
}
#define expect_error(s, name, what)                                                                \
    expect_error_at((s), (name), (what), SRC_LINE, SRC_COL, __FILE__, __LINE__)
#define expect_model_error(s, what) expect_error_at((s), "", (what), 0, 0, __FILE__, __LINE__)

/* ---- compile errors -------------------------------------------------------------------------- */

static void test_base_spec_compiles(void **state)
{
    (void)state;
    rb_model *m = rbt_compile(base_spec());
    assert_int_equal(m->nbody, 2);
    assert_int_equal(m->nconstr, 5);
    assert_int_equal(m->nbushing, 1);
    rb_model_free(m);
}

static void test_errors_bodies(void **state)
{
    (void)state;
    const double bad_mass[] = {0.0, -1.0, NAN, INFINITY};
    for (int k = 0; k < 4; k++) {
        rb_spec *s = base_spec();
        body_named(s, "wheel")->mass = bad_mass[k];
        expect_error(s, "'wheel'", "mass");
    }
    /* inertia: indefinite, asymmetric, singular, non-finite, indefinite through the
     * off-diagonal terms only (eigenvalues -1, 3, 1 of [[1 2 0] [2 1 0] [0 0 1]]) */
    const double bad_inertia[5][9] = {{1, 0, 0, 0, -1, 0, 0, 0, 1},
                                      {1, 0.5, 0, 0, 1, 0, 0, 0, 1},
                                      {1, 0, 0, 0, 1, 0, 0, 0, 0},
                                      {1, 0, 0, 0, NAN, 0, 0, 0, 1},
                                      {1, 2, 0, 2, 1, 0, 0, 0, 1}};
    for (int k = 0; k < 5; k++) {
        rb_spec *s = base_spec();
        memcpy(body_named(s, "wheel")->inertia, bad_inertia[k], sizeof bad_inertia[k]);
        expect_error(s, "'wheel'", "inertia");
    }
    rb_spec *s = base_spec();
    memset(body_named(s, "chassis")->p0, 0, 4 * sizeof(double));
    expect_error(s, "'chassis'", "Euler parameters are zero");

    s = base_spec();
    body_named(s, "chassis")->w0[1] = NAN;
    expect_error(s, "'chassis'", "non-finite");

    s = base_spec();
    rb_body *b = rbt_body(s, "wheel", 1, 1, 1, 1, 0, 0, 0);
    b->src_line = SRC_LINE, b->src_col = SRC_COL;
    expect_error(s, "'wheel'", "defined twice");

    /* the look-ups resolve these names to the ground: a body so named could not be referred to */
    const char *reserved[2] = {"ground", "world"};
    for (int k = 0; k < 2; k++) {
        s = base_spec();
        b = rbt_body(s, reserved[k], 1, 1, 1, 1, 0, 0, 0);
        b->src_line = SRC_LINE, b->src_col = SRC_COL;
        expect_error(s, reserved[k], "reserved");
    }
}

static void test_errors_joints(void **state)
{
    (void)state;
    rb_spec *s = base_spec();
    joint_named(s, "hub")->bj = 0; /* chassis to chassis */
    expect_error(s, "'hub'", "itself");

    s = base_spec();
    rb_joint *j = joint_named(s, "pivot");
    j->bi = j->bj = RB_GROUND;
    expect_error(s, "'pivot'", "itself");

    const int bad_index[4][2] = {{0, 5}, {2, 0}, {-3, 0}, {0, -2}};
    for (int k = 0; k < 4; k++) {
        s = base_spec();
        j = joint_named(s, "hub");
        j->bi = bad_index[k][0], j->bj = bad_index[k][1];
        expect_error(s, "'hub'", "body index out of range");
    }

    s = base_spec();
    v3_zero(joint_named(s, "pivot")->ai);
    expect_error(s, "'pivot'", "zero axis");
    s = base_spec();
    v3_zero(joint_named(s, "hub")->aj);
    expect_error(s, "'hub'", "zero axis");

    s = base_spec();
    joint_named(s, "hub")->law[RB_DIR_RADIAL] = -1;
    expect_error(s, "'hub'", "needs at least one law");

    s = base_spec();
    j = joint_named(s, "hub");
    j->type = RB_JOINT_DISTANCE;
    expect_error(s, "'hub'", "ideal only");

    s = base_spec();
    j = joint_named(s, "pivot");
    j->drive.kind = RB_DRIVE_CONST, j->drive_target = RB_DRIVE_LENGTH;
    expect_error(s, "'pivot'", "length drive needs a distance joint");

    s = base_spec();
    j = joint_named(s, "pivot");
    j->type = RB_JOINT_SPHERICAL;
    j->drive.kind = RB_DRIVE_RAMP, j->drive_target = RB_DRIVE_ANGLE;
    expect_error(s, "'pivot'", "angle drive needs a revolute or cylindrical joint");

    const int bad_channel[2] = {1, -1}; /* one input: channel 0 only */
    for (int k = 0; k < 2; k++) {
        s = base_spec();
        j = joint_named(s, "pivot");
        j->drive.kind = RB_DRIVE_INPUT, j->drive.channel = bad_channel[k];
        j->drive_target = RB_DRIVE_ANGLE;
        expect_error(s, "'pivot'", "input channel");
    }

    s = base_spec();
    j = rb_spec_add_joint(s, "pivot", RB_JOINT_SPHERICAL, RB_IDEAL, RB_GROUND, 1);
    j->src_line = SRC_LINE, j->src_col = SRC_COL;
    expect_error(s, "'pivot'", "defined twice");

    /* the remaining joint checks */
    s = base_spec();
    joint_named(s, "pivot")->type = RB_JOINT_TYPE_COUNT;
    expect_error(s, "'pivot'", "unknown type");
    s = base_spec();
    joint_named(s, "pivot")->model = 7;
    expect_error(s, "'pivot'", "unknown model");
    s = base_spec();
    joint_named(s, "hub")->law[RB_DIR_TILT] = 4;
    expect_error(s, "'hub'", "law index out of range");
    s = base_spec();
    joint_named(s, "pivot")->sj[2] = NAN;
    expect_error(s, "'pivot'", "non-finite geometry");
    s = base_spec();
    j = joint_named(s, "pivot");
    j->drive.kind = RB_DRIVE_SINE, j->drive_target = RB_DRIVE_POINT;
    v3_zero(j->drive_dir);
    expect_error(s, "'pivot'", "zero drive direction");
    s = base_spec();
    j = joint_named(s, "hub");
    j->drive.kind = RB_DRIVE_CONST, j->drive_target = RB_DRIVE_ANGLE;
    expect_error(s, "'hub'", "a bushing can only have a point drive");
    s = base_spec();
    j = joint_named(s, "pivot");
    j->drive.kind = 9;
    expect_error(s, "'pivot'", "unknown drive kind");
    s = base_spec();
    j = joint_named(s, "pivot");
    j->drive.kind = RB_DRIVE_SINE, j->drive.a[2] = NAN, j->drive_target = RB_DRIVE_ANGLE;
    expect_error(s, "'pivot'", "non-finite drive coefficients");
    s = base_spec();
    j = joint_named(s, "pivot");
    j->drive.kind = RB_DRIVE_CONST, j->drive_target = 5;
    expect_error(s, "'pivot'", "unknown drive target");
    /* a distance joint whose points coincide at the initial pose, or a given bad length */
    const double bad_length[3] = {-1.0, 0.0, INFINITY};
    for (int k = 0; k < 3; k++) {
        s = base_spec();
        j = rb_spec_add_joint(s, "rod", RB_JOINT_DISTANCE, RB_IDEAL, 0, 1);
        v3_set(j->si, 1, 0.8, -0.2); /* the wheel's CoM */
        j->length = bad_length[k];
        j->src_line = SRC_LINE, j->src_col = SRC_COL;
        expect_error(s, "'rod'", "distance must be positive");
    }
}

static void test_errors_forces(void **state)
{
    (void)state;
    rb_spec *s = base_spec();
    force_named(s, "strut")->bj = 0;
    expect_error(s, "'strut'", "itself");

    s = base_spec();
    force_named(s, "antiroll")->bi = 2;
    expect_error(s, "'antiroll'", "body index out of range");
    s = base_spec();
    force_named(s, "push")->bi = 2;
    expect_error(s, "'push'", "body index out of range");
    s = base_spec();
    force_named(s, "push")->bi = RB_GROUND;
    expect_error(s, "'push'", "point load needs a body");

    s = base_spec();
    force_named(s, "strut")->type = RB_FORCE_TYPE_COUNT;
    expect_error(s, "'strut'", "unknown type");

    s = base_spec();
    v3_zero(force_named(s, "antiroll")->aj);
    expect_error(s, "'antiroll'", "zero axis");

    /* non-finite parameters, one at a time */
    for (int k = 0; k < 7; k++) {
        s = base_spec();
        rb_force *f = force_named(s, k < 4 ? "strut" : "antiroll");
        switch (k) {
        case 0:
            f->k = NAN;
            break;
        case 1:
            f->c = INFINITY;
            break;
        case 2:
            f->sj[1] = NAN;
            break;
        case 3:
            f->length0 = NAN;
            break;
        case 4:
            f->actuator = NAN;
            break;
        case 5:
            f->ai[0] = NAN;
            break;
        case 6:
            f->angle0 = INFINITY;
            break;
        }
        expect_error(s, f->name, "non-finite parameter");
    }
    s = base_spec();
    rb_force *f = force_named(s, "antiroll");
    f->drive.kind = RB_DRIVE_CONST, f->drive.a[0] = NAN;
    expect_error(s, "'antiroll'", "non-finite drive coefficients");
    s = base_spec();
    force_named(s, "push")->drive.kind = -1;
    expect_error(s, "'push'", "unknown drive kind");

    s = base_spec();
    force_named(s, "strut")->length0 = INFINITY;
    expect_error(s, "'strut'", "free length must be finite");

    s = base_spec();
    force_named(s, "strut")->spring_law = 1;
    expect_error(s, "'strut'", "law index out of range");
    s = base_spec();
    force_named(s, "antiroll")->damper_law = -2;
    expect_error(s, "'antiroll'", "law index out of range");

    s = base_spec();
    f = force_named(s, "push");
    f->drive.kind = RB_DRIVE_INPUT, f->drive.channel = 3;
    expect_error(s, "'push'", "input channel out of range");

    s = base_spec();
    f = rb_spec_add_force(s, "strut", RB_FORCE_POINT, 0, RB_GROUND);
    f->src_line = SRC_LINE, f->src_col = SRC_COL;
    expect_error(s, "'strut'", "defined twice");
}

/* A bad law is reported by law.c with its name, at the law's line and column. */
static void test_errors_laws(void **state)
{
    (void)state;
    rb_spec *s = base_spec();
    rb_law *l = rb_spec_add_law(s, "bump_stop", RB_LAW_PWL);
    const double x[3] = {0, 0.01, 0.02}, y[3] = {0, 100, 300};
    assert_int_equal(rb_law_set_table(l, 3, x, y), 0);
    l->gap = -0.005;
    l->src_line = SRC_LINE, l->src_col = SRC_COL;
    expect_error(s, "'bump_stop'", "gap");

    s = base_spec();
    l = rb_spec_add_law(s, "soft", RB_LAW_LINEAR);
    l->k = NAN;
    l->src_line = SRC_LINE, l->src_col = SRC_COL;
    expect_error(s, "'soft'", "stiffness");
}

static void test_errors_model_settings(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    snprintf(s->source, sizeof s->source, "model.yaml");
    expect_model_error(s, "no bodies");

    const double bad_g[2] = {NAN, -INFINITY};
    for (int k = 0; k < 2; k++) {
        s = base_spec();
        s->gravity[k] = bad_g[k];
        expect_model_error(s, "gravity");
    }
    const double bad_reg[3] = {0.0, -1e-8, NAN};
    for (int k = 0; k < 3; k++) {
        s = base_spec();
        s->regularization = bad_reg[k];
        expect_model_error(s, "regularization");
    }
    s = base_spec();
    s->baumgarte_alpha = -1;
    expect_model_error(s, "baumgarte");
    s = base_spec();
    s->baumgarte_beta = NAN;
    expect_model_error(s, "baumgarte");
}

/* ---- sizes, look-ups, computed values -------------------------------------------------------- */

/* Seven bodies, each on one joint to the ground (so no joint sees another's rows):
 * spherical 3, cylindrical 4, revolute 5, translational 5, distance 1, revolute with a driven
 * angle 5 + 1, and a spherical bushing (no rows). nq = 49, nv = 42, ny = 91, 24 rows. */
static void test_sizes(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    int lin = rbt_linear_law(s, "k", 1e4, 0);
    const int type[7] = {RB_JOINT_SPHERICAL,     RB_JOINT_CYLINDRICAL, RB_JOINT_REVOLUTE,
                         RB_JOINT_TRANSLATIONAL, RB_JOINT_DISTANCE,    RB_JOINT_REVOLUTE,
                         RB_JOINT_SPHERICAL};
    const int rows[7] = {3, 4, 5, 5, 1, 6, 0};
    const char *names[7] = {"sph", "cyl", "rev", "tra", "dis", "steer", "bush"};
    for (int k = 0; k < 7; k++) {
        char bn[16];
        snprintf(bn, sizeof bn, "b%d", k);
        rbt_body(s, bn, 1, 1, 1, 1, k, 0, 1);
        rb_joint *j =
            rb_spec_add_joint(s, names[k], type[k], k == 6 ? RB_BUSHING : RB_IDEAL, RB_GROUND, k);
        v3_set(j->si, k, 0, 0.5);
        if (k == 5) j->drive.kind = RB_DRIVE_SINE, j->drive_target = RB_DRIVE_ANGLE;
        if (k == 6) j->law[RB_DIR_RADIAL] = lin;
    }
    rb_model *m = rbt_compile(s);
    assert_int_equal(m->nbody, 7);
    assert_int_equal(m->nq, 49);
    assert_int_equal(m->nv, 42);
    assert_int_equal(m->ny, 91);
    assert_int_equal(m->nconstr, 24);
    assert_int_equal(m->nbushing, 1);
    int row0 = 0;
    for (int k = 0; k < 7; k++) {
        const rb_joint *j = &m->joint[k];
        assert_int_equal(j->nrow, rows[k]);
        if (k < 6) {
            assert_int_equal(j->row0, row0);
            assert_int_equal(j->bushing, -1);
        } else {
            assert_int_equal(j->bushing, 0);
        }
        row0 += rows[k];
        assert_int_equal(rb_model_find_joint(m, names[k]), k);
        char bn[16];
        snprintf(bn, sizeof bn, "b%d", k);
        assert_int_equal(rb_model_find_body(m, bn), k);
    }
    assert_int_equal(rb_model_find_body(m, "ground"), RB_GROUND);
    assert_int_equal(rb_model_find_body(m, "world"), RB_GROUND);
    assert_int_equal(rb_model_find_body(m, "b7"), -2);
    assert_int_equal(rb_model_find_joint(m, "nope"), -1);
    /* the data is sized from the model */
    rb_data *d = rb_data_make(m);
    assert_non_null(d);
    rb_data_free(d);
    rb_model_free(m);
}

/* Body a at (1, 0, 0) turned 90 deg about z, body b at (0, 0, 2) unrotated.
 *   TSDA a (0.5, 0, 0) -> b (0, 0, -0.5): world points (1, 0.5, 0) and (0, 0, 1.5),
 *     length0 = |(-1, -0.5, 1.5)| = sqrt(3.5);
 *   TSDA ground (1, 1, 1) -> a (0, 0, 0): length0 = |(0, -1, -1)| = sqrt(2);
 *   distance a (0, 0.3, 0) -> b (0.2, 0, 0): (0.7, 0, 0) and (0.2, 0, 2), length sqrt(4.25);
 *   a given length (0.7) and a given free length (0.25) are kept.
 * The spec is not modified (its length0 stays -1, its p0 unnormalised). */
static void test_computed_from_initial_pose(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    rb_body *a = rbt_body(s, "a", 1, 1, 1, 1, 1, 0, 0);
    a->p0[0] = 3, a->p0[3] = 3; /* 90 deg about z, normalised by the compiler */
    rbt_body(s, "b", 1, 1, 1, 1, 0, 0, 2);
    rb_force *f = rb_spec_add_force(s, "t1", RB_FORCE_TSDA, 0, 1);
    v3_set(f->si, 0.5, 0, 0), v3_set(f->sj, 0, 0, -0.5);
    f = rb_spec_add_force(s, "t2", RB_FORCE_TSDA, RB_GROUND, 0);
    v3_set(f->si, 1, 1, 1);
    f = rb_spec_add_force(s, "t3", RB_FORCE_TSDA, 0, 1);
    f->length0 = 0.25;
    f = rb_spec_add_force(s, "twist", RB_FORCE_RSDA, 0, 1);
    v3_set(f->ai, 0, 0, 2), v3_set(f->aj, 0, 0, 5), v3_set(f->hi, 1, 0, 1);
    rb_joint *j = rb_spec_add_joint(s, "rod", RB_JOINT_DISTANCE, RB_IDEAL, 0, 1);
    v3_set(j->si, 0, 0.3, 0), v3_set(j->sj, 0.2, 0, 0);
    j = rb_spec_add_joint(s, "rod2", RB_JOINT_DISTANCE, RB_IDEAL, 0, 1);
    j->length = 0.7;
    rb_error err;
    rb_model *m = rb_model_compile(s, &err);
    assert_non_null(m);
    assert_near(m->force[0].length0, sqrt(3.5), TOL);
    assert_near(m->force[1].length0, sqrt(2.0), TOL);
    assert_true(m->force[2].length0 == 0.25);
    assert_near(m->joint[0].length, sqrt(4.25), TOL);
    assert_true(m->joint[1].length == 0.7);
    /* Euler parameters normalised; the inverse inertia */
    assert_near(m->body[0].p0[0], sqrt(0.5), TOL);
    assert_near(m->body[0].p0[3], sqrt(0.5), TOL);
    for (int k = 0; k < 9; k++)
        assert_near(m->body[0].inv_inertia[k], k % 4 == 0, TOL);
    /* RSDA frame: unit axis, h_i made unit and perpendicular ((1, 0, 1) -> (1, 0, 0)), and
     * h_j (body b) equal to h_i in the world at the initial pose: A_a (1, 0, 0) = (0, 1, 0) */
    const rb_force *r = &m->force[3];
    assert_near(r->ai[2], 1.0, TOL), assert_near(r->aj[2], 1.0, TOL);
    assert_near(r->hi[0], 1.0, TOL), assert_near(r->hi[2], 0.0, TOL);
    assert_near(r->hj[0], 0.0, TOL), assert_near(r->hj[1], 1.0, TOL);
    assert_near(r->hj[2], 0.0, TOL);
    /* the spec is untouched */
    assert_true(s->force[0].length0 == -1.0 && s->joint[0].length == -1.0);
    assert_true(s->body[0].p0[0] == 3.0);
    assert_true(s->force[3].ai[2] == 2.0);
    rb_spec_free(s);
    rb_model_free(m);
}

/* Joint frames: unit axes, h made perpendicular, k = a x h, h_j carried from h_i (the frames
 * agree at the initial pose). Joint ground -> body turned 90 deg about x; axis (0, 0, 3) on the
 * ground and (0, 2, 0) on the body (world (0, 0, 2), the same direction); h_i = (1, 1, 0). */
static void test_joint_frames(void **state)
{
    (void)state;
    rb_spec *s = rb_spec_new();
    rb_body *b = rbt_body(s, "b", 1, 1, 1, 1, 0, 0, 0);
    b->p0[0] = 1, b->p0[1] = 1; /* 90 deg about x: body y -> world z, body z -> world -y */
    rb_joint *j = rb_spec_add_joint(s, "pin", RB_JOINT_REVOLUTE, RB_IDEAL, RB_GROUND, 0);
    v3_set(j->ai, 0, 0, 3), v3_set(j->aj, 0, 2, 0), v3_set(j->hi, 1, 1, 0);
    rb_model *m = rbt_compile(s);
    const rb_joint *c = &m->joint[0];
    const double h = sqrt(0.5);
    assert_near(c->ai[2], 1, TOL), assert_near(c->aj[1], 1, TOL);
    /* h_i: (1, 1, 0) is already perpendicular to z: unit (h, h, 0); k_i = z x h_i = (-h, h, 0) */
    assert_near(c->hi[0], h, TOL), assert_near(c->hi[1], h, TOL), assert_near(c->hi[2], 0, TOL);
    assert_near(c->ki[0], -h, TOL), assert_near(c->ki[1], h, TOL);
    /* h_j: world (h, h, 0) in the body frame is (h, 0, -h) (A^T maps world y to -body z);
     * perpendicular to a_j = body y already. k_j = a_j x h_j = y x (h, 0, -h) = (-h, 0, -h). */
    assert_near(c->hj[0], h, TOL), assert_near(c->hj[1], 0, TOL), assert_near(c->hj[2], -h, TOL);
    assert_near(c->kj[0], -h, TOL), assert_near(c->kj[2], -h, TOL);
    rb_model_free(m);
}

/* ---- no allocation in the real-time path ----------------------------------------------------- */

/* rb_rhs 100 times after one warm-up call, then rb_energy and rb_data_reset: no allocation.
 * The positive control (rb_data_make, counted) shows the counter sees the engine's calloc. */
static void expect_no_allocation(rb_model *m, const char *what)
{
    rbt_count_start();
    rb_data *d = rb_data_make(m);
    long made = rbt_count_stop();
    assert_non_null(d);
    assert_true(made > 0);
    double *y = malloc(sizeof(double) * (size_t)m->ny),
           *yd = malloc(sizeof(double) * (size_t)m->ny);
    memcpy(y, d->y, sizeof(double) * (size_t)m->ny);
    int r0 = rb_rhs(m, d, 0.0, y, yd);
    long nrhs = 0, nother = 0;
    int bad = 0;
    rbt_count_start();
    for (int k = 0; k < 100; k++) {
        for (int i = 0; i < m->ny; i++)
            y[i] = d->y[i] + 1e-3 * (k % 7) * yd[i];
        bad |= rb_rhs(m, d, 1e-3 * k, y, yd);
    }
    nrhs = rbt_count_stop();
    rb_energy_t e;
    rbt_count_start();
    rb_energy(m, d, &e);
    rb_data_reset(m, d);
    nother = rbt_count_stop();
    print_message("%s: rb_data_make %ld allocations; 100 rb_rhs %ld; rb_energy + reset %ld\n", what,
                  made, nrhs, nother);
    assert_int_equal(r0, 0);
    assert_int_equal(bad, 0);
    assert_int_equal(nrhs, 0);
    assert_int_equal(nother, 0);
    free(y), free(yd);
    rb_data_free(d);
    rb_model_free(m);
}

/* rb_data_make makes one allocation and rb_data_free one free: before issue 19's item 5 one
 * calloc per buffer (about twenty, each named in three places, and a field 'scratch' that was
 * never allocated). Every buffer of RB_DATA_BUFFERS is 64-byte aligned, lies past the rb_data
 * itself and apart from every other: each filled with its own byte reads it back whole. */
static void test_data_one_block(void **state)
{
    RBT_COUNT_OR_SKIP();
    (void)state;
    rb_model *m = rbt_compile(base_spec());
    assert_true(m->nconstr > 0 && m->nbushing > 0); /* the KKT workspace is in the block too */
    rbt_count_start();
    rb_data *d = rb_data_make(m);
    long made = rbt_count_stop();
    assert_non_null(d);
    assert_int_equal(made, 1);
    const char *end = (const char *)(d + 1);
    unsigned char tag = 0;
    int nbuf = 0;
#define FILL(type, name, count, reset)                                                             \
    tag++, nbuf++;                                                                                 \
    assert_int_equal((uintptr_t)d->name % 64, 0);                                                  \
    assert_true((const char *)d->name >= end);                                                     \
    memset(d->name, tag, sizeof(type) * (size_t)(count));
    RB_DATA_BUFFERS(FILL)
#undef FILL
    tag = 0;
#define CHECK(type, name, count, reset)                                                            \
    tag++;                                                                                         \
    for (size_t i = 0; i < sizeof(type) * (size_t)(count); i++)                                    \
        if (((const unsigned char *)d->name)[i] != tag)                                            \
            fail_msg("%s: byte %zu overwritten", #name, i);
    RB_DATA_BUFFERS(CHECK)
#undef CHECK
    print_message("rb_data_make: %ld allocation for %d buffers and the KKT workspace\n", made,
                  nbuf);
    assert_true(nbuf >= 20);
    rbt_count_start();
    rb_data_free(d);
    long freed = rbt_count_stop();
    assert_int_equal(freed, 1);
    rb_model_free(m);
}

/* Under AddressSanitizer (make test-sanitize) every buffer of the one block is followed by a
 * poisoned red zone (rb_arena_take), so that an overrun of one buffer into the next is caught
 * as when each was its own calloc: the byte past each buffer's end is poisoned, its last byte
 * is not. Skipped in the plain build, which has no red zones. */
static void test_data_red_zones(void **state)
{
    (void)state;
#if defined(__SANITIZE_ADDRESS__)
    rb_model *m = rbt_compile(base_spec());
    rb_data *d = rb_data_make(m);
    int nbuf = 0;
#define ZONE(type, name, count, reset)                                                             \
    {                                                                                              \
        const char *end = (const char *)(d->name + (count));                                       \
        if (__asan_address_is_poisoned(end - 1) || !__asan_address_is_poisoned(end))               \
            fail_msg("%s: no red zone at its end", #name);                                         \
        nbuf++;                                                                                    \
    }
    RB_DATA_BUFFERS(ZONE)
#undef ZONE
    print_message("red zones after all %d buffers\n", nbuf);
    rb_data_free(d);
    rb_model_free(m);
#else
    print_message("  no red zones without AddressSanitizer: skipped\n");
    skip();
#endif
}

static void test_no_allocation_free_bodies(void **state)
{
    RBT_COUNT_OR_SKIP();
    (void)state;
    rb_spec *s = base_spec();
    s->njoint = 0; /* free bodies: the force elements only */
    rb_model *m = rbt_compile(s);
    assert_int_equal(m->nconstr, 0);
    expect_no_allocation(m, "free bodies");
}

static void test_no_allocation_bushing(void **state)
{
    RBT_COUNT_OR_SKIP();
    (void)state;
    rb_spec *s = base_spec();
    rb_joint *j = joint_named(s, "pivot");
    j->model = RB_BUSHING, j->law[RB_DIR_RADIAL] = j->law[RB_DIR_TILT] = 0;
    j = rb_spec_add_joint(s, "ball", RB_JOINT_SPHERICAL, RB_BUSHING, 0, 1);
    j->law[RB_DIR_RADIAL] = j->law[RB_DIR_TILT] = 0;
    rb_model *m = rbt_compile(s);
    assert_int_equal(m->nconstr, 0);
    assert_int_equal(m->nbushing, 3);
    expect_no_allocation(m, "bushings");
}

static void test_no_allocation_ideal_joints(void **state)
{
    RBT_COUNT_OR_SKIP();
    (void)state;
    rb_spec *s = base_spec(); /* an ideal revolute to the ground and a revolute bushing */
    rb_joint *j = rb_spec_add_joint(s, "link", RB_JOINT_DISTANCE, RB_IDEAL, RB_GROUND, 1);
    v3_set(j->si, 1, 2, 0.3);
    j->drive.kind = RB_DRIVE_SINE, j->drive.a[1] = 0.01, j->drive.a[2] = 3;
    j->drive_target = RB_DRIVE_LENGTH;
    j = rb_spec_add_joint(s, "slide", RB_JOINT_TRANSLATIONAL, RB_IDEAL, RB_GROUND, 1);
    v3_set(j->si, 1, 0.8, 0.3);
    rb_model *m = rbt_compile(s);
    assert_int_equal(m->nconstr, 5 + 1 + 5);
    expect_no_allocation(m, "ideal joints");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_base_spec_compiles),
        cmocka_unit_test(test_errors_bodies),
        cmocka_unit_test(test_errors_joints),
        cmocka_unit_test(test_errors_forces),
        cmocka_unit_test(test_errors_laws),
        cmocka_unit_test(test_errors_model_settings),
        cmocka_unit_test(test_sizes),
        cmocka_unit_test(test_computed_from_initial_pose),
        cmocka_unit_test(test_joint_frames),
        cmocka_unit_test(test_data_one_block),
        cmocka_unit_test(test_data_red_zones),
        cmocka_unit_test(test_no_allocation_free_bodies),
        cmocka_unit_test(test_no_allocation_bushing),
        cmocka_unit_test(test_no_allocation_ideal_joints),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
