#include "rb_test_util.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
        for (int i = 0; i < n; i++) yt[i] = y0[i] + 0.5 * h * k1[i];
        rb_rhs(m, d, t + 0.5 * h, yt, k2);
        for (int i = 0; i < n; i++) yt[i] = y0[i] + 0.5 * h * k2[i];
        rb_rhs(m, d, t + 0.5 * h, yt, k3);
        for (int i = 0; i < n; i++) yt[i] = y0[i] + h * k3[i];
        rb_rhs(m, d, t + h, yt, k4);
        for (int i = 0; i < n; i++)
            d->y[i] = y0[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        for (int b = 0; b < m->nbody; b++) {
            double *p = d->y + 7 * b + 3;
            double nn = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]);
            for (int q = 0; q < 4; q++) p[q] /= nn;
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
    snprintf(buf, sizeof buf, "%s/%s", root ? root : ".", rel);
    return buf;
}

double rbt_rand(void)
{
    static uint64_t s = 0x9E3779B97F4A7C15ull;
    s ^= s << 13, s ^= s >> 7, s ^= s << 17;
    return (double)(s >> 11) / (double)(1ull << 52) - 1.0;
}
