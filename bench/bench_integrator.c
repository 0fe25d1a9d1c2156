/* bench_integrator.c: cost of a 1 ms tick with each integrator on the stiff bushing of
 * tech-reference (f): a 2 kg arm on a spherical bushing (K = 3.09e6 N/m, b = 0.01 s, fast
 * eigenvalue -1.5e4 1/s) under gravity, substeps or stages chosen by the stable-step estimate.
 * Prints the chosen substeps/stages, right-hand sides per tick and wall time per tick.
 * Usage: bench_integrator [--ticks N | TICKS] (default 20000). */
#include "rb.h"
#include "rb_integrator.h"
#include "rb_opt.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static rb_model *arm_model(const char *table, double b)
{
    rb_spec *s = rb_spec_new();
    rb_body *bd = rb_spec_add_body(s, "arm");
    bd->mass = 2.0;
    bd->inertia[0] = bd->inertia[4] = bd->inertia[8] = 0.02;
    rb_law *l = rb_spec_add_law(s, "bush", RB_LAW_LINEAR);
    l->k = 3.09e6;
    l->damping = RB_DAMP_PROPORTIONAL;
    l->damp = b;
    rb_joint *j = rb_spec_add_joint(s, "pivot", RB_JOINT_SPHERICAL, RB_BUSHING, RB_GROUND, 0);
    j->law[RB_DIR_RADIAL] = 0;
    snprintf(s->integ.table, sizeof s->integ.table, "%s", table);
    s->integ.dt = 1e-3;
    s->integ.substeps = 0;
    s->integ.stages = 0;
    rb_error err;
    rb_model *m = rb_model_compile(s, &err);
    if (!m) fprintf(stderr, "compile: %s\n", err.msg);
    rb_spec_free(s);
    return m;
}

int main(int argc, char **argv)
{
    int ticks = 20000;
    const rb_opt opts[] = {
        RB_INT("ticks", 0, &ticks, "N", "1 ms ticks timed per table (default 20000)", 1, 100000000),
        RB_OPT_END};
    const rb_opt_prog prog = {
        .name = "bench_integrator",
        .usage = "[options] [TICKS]",
        .about = "Cost of a 1 ms tick with each integrator table on the stiff arm bushing of "
                 "tech-reference (f).\nTICKS: the same as --ticks.",
        .footer = "Exit status: 0 done, 1 a table failed, 2 bad options.",
        .min_pos = 0,
        .max_pos = 1};
    int pos = rb_opt_parse(&prog, opts, argc, argv);
    if (pos < 0) return RB_OPT_EXIT(pos);
    if (pos < argc) {
        char *end;
        long t = strtol(argv[pos], &end, 10);
        if (end == argv[pos] || *end || t < 1 || t > 100000000)
            return rb_opt_usage_error(&prog, "TICKS expects an integer from 1 to 1e+08 (got '%s')",
                                      argv[pos]),
                   RB_EXIT_USAGE;
        ticks = (int)t;
    }
    const char *tables[] = {"zonneveld_5_3_4", "rk4", "dormand_prince", "rkc1", "rkc2"};
    double damping[] = {0.01, 0.05};
    printf("%-16s %6s %9s %7s %7s %10s %10s\n", "table", "b (s)", "substeps", "stages", "rhs/tk",
           "us/tick", "z (m)");
    for (int c = 0; c < 2; c++)
        for (size_t k = 0; k < sizeof tables / sizeof tables[0]; k++) {
            rb_model *m = arm_model(tables[k], damping[c]);
            if (!m) return 1;
            rb_data *d = rb_data_make(m);
            rb_error err;
            if (rb_integrator_init(m, d, &err)) {
                fprintf(stderr, "%s: %s\n", tables[k], err.msg);
                return 1;
            }
            const rb_integ *in = d->integ;
            rb_step(m, d, m->integ.dt, 0); /* warm-up */
            long r0 = d->nrhs;
            double t0 = now();
            for (int i = 0; i < ticks; i++)
                if (rb_step(m, d, m->integ.dt, 0)) return 1;
            double us = (now() - t0) / ticks * 1e6;
            printf("%-16s %6.2f %9d %7d %7.1f %10.3f %10.3e\n", tables[k], damping[c], in->substeps,
                   in->stages, (double)(d->nrhs - r0) / ticks, us, d->y[2]);
            rb_data_free(d);
            rb_model_free(m);
        }
    return 0;
}
