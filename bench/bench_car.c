/* bench_car: the paper's car in its three variants: microseconds per right-hand side (median,
 * p99) and wall time per simulated second on the 90 km/h lane change with the fixed-step
 * integrator the server uses (stable stages/substeps chosen at start-up). Prints figures. */
#include "rb.h"
#include "rb_cli.h"
#include "rb_car.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

int main(int argc, char **argv)
{
    const char *root = argc > 1 ? argv[1] : ".";
    const char *variants[3] = {"ideal", "bushing", "compliant"};
    char path[1024];
    snprintf(path, sizeof path, "%s/config/scenarios/lane_change_90.yaml", root);
    printf("%-10s %8s %8s %6s %8s %9s %9s %9s %8s\n", "variant", "rhs p50", "rhs p99", "stages",
           "substeps", "rhs/tick", "tick p50", "tick p99", "x real");
    for (int v = 0; v < 3; v++) {
        rb_run r;
        rb_error err;
        rb_run_opts o = rb_run_opts_default();
        o.variant = variants[v];
        if (rb_run_open(&r, path, &o, &err)) {
            char buf[1200];
            fprintf(stderr, "bench_car: %s\n", rb_error_str(&err, buf, sizeof buf));
            return 1;
        }
        enum { NRHS = 5000 };
        static double sm[NRHS];
        double *ydot = malloc(sizeof(double) * (size_t)r.m->ny);
        for (int k = 0; k < 100; k++)
            rb_rhs(r.m, r.d, r.d->t, r.d->y, ydot);
        for (int k = 0; k < NRHS; k++) {
            double t0 = rb_cli_now();
            rb_rhs(r.m, r.d, r.d->t, r.d->y, ydot);
            sm[k] = rb_cli_now() - t0;
        }
        qsort(sm, NRHS, sizeof(double), rb_cli_cmp_double);
        double rhs50 = sm[NRHS / 2], rhs99 = sm[(int)(0.99 * NRHS)];
        int n = (int)lround(2.0 / r.m->integ.dt);
        double *tick = malloc(sizeof(double) * (size_t)n);
        long r0 = r.d->nrhs;
        double w0 = rb_cli_now();
        for (int k = 0; k < n; k++) {
            double t0 = rb_cli_now();
            rb_run_apply_inputs(&r);
            rb_step(r.m, r.d, r.m->integ.dt, 0);
            tick[k] = rb_cli_now() - t0;
        }
        double wall = rb_cli_now() - w0;
        qsort(tick, (size_t)n, sizeof(double), rb_cli_cmp_double);
        rb_stability st;
        rb_integrator_chosen(r.d, &st);
        printf("%-10s %6.2fus %6.2fus %6d %8d %9.1f %7.1fus %7.1fus %8.1f\n", variants[v],
               1e6 * rhs50, 1e6 * rhs99, st.stages, st.substeps, (double)(r.d->nrhs - r0) / n,
               1e6 * tick[n / 2], 1e6 * tick[(int)(0.99 * n)], 2.0 / wall);
        free(tick);
        free(ydot);
        rb_run_close(&r);
    }
    return 0;
}
