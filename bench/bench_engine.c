/* bench_engine: microseconds per right-hand side and per step of a 17-body chain, once with
 * ideal revolute joints (sparse constraint solve) and once with revolute bushings (no
 * constraints), median and p99 over many calls. Prints figures; it is not a test. */
#include "rb.h"
#include "rb_cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* A chain of n links (1 kg, 0.2 m, hanging from the ground, tilted 0.3 rad). */
static rb_model *chain(int n, int model, const char *table)
{
    rb_spec *s = rb_spec_new();
    double L = 0.2, th = 0.3;
    int lr = -1, la = -1, lt = -1;
    if (model == RB_BUSHING) {
        rb_law *l = rb_spec_add_law(s, "radial", RB_LAW_LINEAR);
        l->k = 1.5e6, l->damp = 0.01;
        l = rb_spec_add_law(s, "axial", RB_LAW_LINEAR);
        l->k = 3e5, l->damp = 0.01;
        l = rb_spec_add_law(s, "tilt", RB_LAW_LINEAR);
        l->k = 210;
        lr = 0, la = 1, lt = 2;
    }
    for (int k = 0; k < n; k++) {
        char name[32];
        snprintf(name, sizeof name, "link%d", k);
        rb_body *b = rb_spec_add_body(s, name);
        b->mass = 1.0;
        b->inertia[0] = b->inertia[8] = 1.0 / 12.0 * L * L + 1e-3;
        b->inertia[4] = 1e-3 + 1.0 / 12.0 * L * L;
        b->r0[0] = (k + 0.5) * L * sin(th);
        b->r0[2] = -(k + 0.5) * L * cos(th);
        b->p0[0] = cos(th / 2), b->p0[2] = -sin(th / 2); /* body z up along the link */
        snprintf(name, sizeof name, "j%d", k);
        rb_joint *j = rb_spec_add_joint(s, name, RB_JOINT_REVOLUTE, model, k - 1, k);
        j->si[2] = k == 0 ? 0.0 : -0.5 * L; /* the ground pivot is the world origin */
        j->sj[2] = 0.5 * L;
        j->ai[0] = 0, j->ai[1] = 1, j->ai[2] = 0;
        j->aj[0] = 0, j->aj[1] = 1, j->aj[2] = 0;
        j->law[RB_DIR_RADIAL] = lr, j->law[RB_DIR_AXIAL] = la, j->law[RB_DIR_TILT] = lt;
    }
    snprintf(s->integ.table, sizeof s->integ.table, "%s", table);
    s->integ.dt = 1e-3;
    s->integ.substeps = 0;
    s->integ.stages = 0;
    rb_error err;
    rb_model *m = rb_model_compile(s, &err);
    rb_spec_free(s);
    if (!m) {
        char buf[1024];
        fprintf(stderr, "bench: %s\n", rb_error_str(&err, buf, sizeof buf));
        exit(1);
    }
    return m;
}

static void run(const char *label, int model, const char *table)
{
    rb_model *m = chain(17, model, table);
    rb_data *d = rb_data_make(m);
    if (m->nconstr) rb_assemble(m, d, 1e-12, 20);
    enum { NRHS = 20000, NSTEP = 2000 };
    double *sm = malloc(sizeof(double) * NRHS);
    double *ydot = malloc(sizeof(double) * (size_t)m->ny);
    for (int k = 0; k < 200; k++)
        rb_rhs(m, d, 0.0, d->y, ydot); /* warm-up */
    for (int k = 0; k < NRHS; k++) {
        double t0 = rb_cli_now();
        rb_rhs(m, d, 0.0, d->y, ydot);
        sm[k] = rb_cli_now() - t0;
    }
    qsort(sm, NRHS, sizeof(double), rb_cli_cmp_double);
    printf("%-28s rhs:  median %6.2f us  p99 %6.2f us  (%d bodies, %d constraint rows)\n", label,
           1e6 * sm[NRHS / 2], 1e6 * sm[(int)(0.99 * NRHS)], m->nbody, m->nconstr);
    rb_error err;
    if (rb_integrator_init(m, d, &err)) {
        char buf[1024];
        printf("%-28s step: integrator refused: %s\n", label, rb_error_str(&err, buf, sizeof buf));
    } else {
        rb_stability st;
        rb_integrator_chosen(d, &st);
        rb_step(m, d, m->integ.dt, 0);
        long r0 = d->nrhs;
        for (int k = 0; k < NSTEP; k++) {
            double t0 = rb_cli_now();
            rb_step(m, d, m->integ.dt, 0);
            sm[k] = rb_cli_now() - t0;
        }
        qsort(sm, NSTEP, sizeof(double), rb_cli_cmp_double);
        printf("%-28s tick: median %6.1f us  p99 %6.1f us  (1 ms tick, %s, %d substeps, %d "
               "stages, %.1f rhs/tick)\n",
               label, 1e6 * sm[NSTEP / 2], 1e6 * sm[(int)(0.99 * NSTEP)], table, st.substeps,
               st.stages, (double)(d->nrhs - r0) / NSTEP);
    }
    free(sm);
    free(ydot);
    rb_data_free(d);
    rb_model_free(m);
}

int main(void)
{
    run("17-body ideal-joint chain", RB_IDEAL, "zonneveld_5_3_4");
    run("17-body bushing chain", RB_BUSHING, "rkc2");
    run("17-body bushing chain", RB_BUSHING, "zonneveld_5_3_4");
    return 0;
}
