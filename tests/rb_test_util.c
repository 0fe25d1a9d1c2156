/* rb_test_util.c is linked into every test program: it must not include rb_alloc_count.h. */
#define RB_TEST_UTIL_C

#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb_math.h"
#include "rb_test_util.h"

void rbt_run_open(rb_run *r, const char *rel, const rb_run_opts *o)
{
    rb_error err;
    char path[1024], buf[1200];
    snprintf(path, sizeof path, "%s", rbt_path(rel));
    if (rb_run_open(r, path, o, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        fail();
    }
}

void rbt_run_tick(rb_run *r, double steer, double throttle, double brake)
{
    const double v[4] = {steer, throttle, brake, 0}, rate[4] = {0, 0, 0, 0};
    rb_run_set_inputs(r, v, rate);
    assert_int_equal(rb_step(r->m, r->d, r->m->integ.dt, 0), 0);
}

rb_model *rbt_compile(rb_spec *s)
{
    rb_error err;
    rb_model *m = rb_model_compile(s, &err);
    if (!m) {
        char buf[1024];
        fprintf(stderr, "compile failed: %s\n", rb_error_str(&err, buf, sizeof buf));
        abort();
    }
    rb_spec_free(s);
    return m;
}

rb_body *rbt_body(rb_spec *s, const char *name, double mass, double Ixx, double Iyy, double Izz,
                  double x, double y, double z)
{
    rb_body *b = rb_spec_add_body(s, name);
    b->mass = mass;
    memset(b->inertia, 0, sizeof b->inertia);
    b->inertia[0] = Ixx, b->inertia[4] = Iyy, b->inertia[8] = Izz;
    b->r0[0] = x, b->r0[1] = y, b->r0[2] = z;
    return b;
}

int rbt_linear_law(rb_spec *s, const char *name, double k, double b)
{
    rb_law *l = rb_spec_add_law(s, name, RB_LAW_LINEAR);
    l->k = k;
    l->damping = RB_DAMP_PROPORTIONAL;
    l->damp = b;
    return s->nlaw - 1;
}

void rbt_rk4(const rb_model *m, rb_data *d, double h, int nsteps)
{
    int n = m->ny;
    double *y0 = malloc(sizeof(double) * (size_t)n * 6);
    double *k1 = y0 + n, *k2 = k1 + n, *k3 = k2 + n, *k4 = k3 + n, *yt = k4 + n;
    for (int s = 0; s < nsteps; s++) {
        double t = d->t;
        memcpy(y0, d->y, sizeof(double) * (size_t)n);
        rb_rhs(m, d, t, y0, k1);
        for (int i = 0; i < n; i++)
            yt[i] = y0[i] + 0.5 * h * k1[i];
        rb_rhs(m, d, t + 0.5 * h, yt, k2);
        for (int i = 0; i < n; i++)
            yt[i] = y0[i] + 0.5 * h * k2[i];
        rb_rhs(m, d, t + 0.5 * h, yt, k3);
        for (int i = 0; i < n; i++)
            yt[i] = y0[i] + h * k3[i];
        rb_rhs(m, d, t + h, yt, k4);
        for (int i = 0; i < n; i++)
            d->y[i] = y0[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        for (int b = 0; b < m->nbody; b++) {
            double *p = d->y + 7 * b + 3;
            double nn = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]);
            for (int q = 0; q < 4; q++)
                p[q] /= nn;
        }
        d->t = t + h;
    }
    free(y0);
}

double rbt_total_energy(const rb_model *m, rb_data *d)
{
    rb_energy_t e;
    rb_energy(m, d, &e);
    return e.kinetic + e.gravity + e.elastic;
}

const char *rbt_path(const char *rel)
{
    static char buf[1024];
    const char *root = getenv("RB_SOURCE_DIR");
    snprintf(buf, sizeof buf, "%s/%s", root && *root ? root : ".", rel);
    return buf;
}

double rbt_rand(void)
{
    static uint64_t s = 0x9E3779B97F4A7C15ull;
    s ^= s << 13, s ^= s >> 7, s ^= s << 17;
    return (double)(s >> 11) / (double)(1ull << 52) - 1.0;
}

void rbt_rand_unit(double *a)
{
    do {
        v3_set(a, rbt_rand(), rbt_rand(), rbt_rand());
    } while (v3_norm(a) < 0.2);
    v3_normalize(a);
}

void rbt_rand_quat(double *p)
{
    for (int k = 0; k < 4; k++)
        p[k] = rbt_rand();
    quat_normalize(p);
}

void rbt_spec_pose(const rb_spec *s, int b, double *r, double *A)
{
    if (b < 0) {
        v3_zero(r);
        m3_identity(A);
        return;
    }
    v3_copy(r, s->body[b].r0);
    quat_to_mat(A, s->body[b].p0);
}

double rbt_dist3(const double *a, const double *b)
{
    double d[3];
    v3_sub(d, a, b);
    return v3_norm(d);
}

/* ---- numeric assertions ---------------------------------------------------------------------- */

void rbt_assert_near_at(double actual, double expected, double tol, const char *what,
                        const char *file, int line)
{
    if (fabs(actual - expected) <= tol) return;
    print_error("%s = %.17g, expected %.17g +- %.3g (off by %.3g)\n", what, actual, expected, tol,
                actual - expected);
    _fail(file, line);
}

void rbt_assert_vec_near_at(const double *a, const double *e, double tol, const char *what,
                            const char *file, int line)
{
    double d0 = a[0] - e[0], d1 = a[1] - e[1], d2 = a[2] - e[2];
    double err = sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    if (err <= tol) return;
    print_error("%s = (%.12g, %.12g, %.12g), expected (%.12g, %.12g, %.12g) +- %.3g (off by "
                "%.3g)\n",
                what, a[0], a[1], a[2], e[0], e[1], e[2], tol, err);
    _fail(file, line);
}

void rbt_assert_below_at(double value, double bound, const char *what, const char *file, int line)
{
    if (value <= bound) return;
    print_error("%s = %.3g, above its bound %.3g\n", what, value, bound);
    _fail(file, line);
}
