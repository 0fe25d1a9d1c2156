/* bench_rhs.c: a micro-benchmark of the right-hand side alone, for A/B comparisons of engine
 * changes on a busy machine (issue 6).
 *
 * The car of config/vehicles/paper_car.yaml in each variant, opened on lane_change_90 as the
 * server opens it (bench_suite's rhs figure), evaluated at the settled 90 km/h state. The time
 * is taken per block of B right-hand sides (one clock read per block, not per call), as thread
 * CPU time and as wall time; the figure is the median over R blocks, with the 10th and 90th
 * percentiles as its spread. Thread CPU time leaves out the time the thread was preempted;
 * both still carry the caches a neighbour evicted, so compare two builds by alternating their
 * runs, never across minutes.
 *
 * --count N runs exactly N right-hand sides per variant and no clock: for
 *   valgrind --tool=callgrind --toggle-collect=bench_rhs_count build/bench_rhs . --count 1000
 * whose instruction count (Ir) per call does not depend on the load.
 * --dump prints ydot of the first evaluation (%.17g), to check that a change moves results by
 * roundoff only.
 *
 * Usage: bench_rhs [ROOT] [--variant ideal|bushing|compliant] [--reps R] [--block B]
 *                  [--count N] [--dump] */
#include "rb.h"
#include "rb_car.h"
#include "rb_cli.h"
#include "rb_opt.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The --count loop, apart so that callgrind can collect it alone (rb_run_open settles the car
 * with right-hand sides of its own). */
__attribute__((noinline)) void bench_rhs_count(const rb_model *m, rb_data *d, double t,
                                               const double *y, double *ydot, int count)
{
    for (int k = 0; k < count; k++)
        rb_rhs(m, d, t, y, ydot);
}

static double pct(double *v, int n, double q)
{
    qsort(v, (size_t)n, sizeof *v, rb_cli_cmp_double);
    return rb_cli_percentile(v, n, q);
}

int main(int argc, char **argv)
{
    const char *root = ".";
    int reps = 200, block = 100, count = 0, dump = 0, only = -1;
    static const char *const variant_names[] = {"ideal", "bushing", "compliant", NULL};
    const rb_opt opts[] = {
        RB_CHOICE("variant", 0, &only, "NAME", "ideal, bushing or compliant (default all three)",
                  variant_names),
        RB_INT("reps", 0, &reps, "R", "blocks timed, the median taken (default 200)", 1, 100000000),
        RB_INT("block", 0, &block, "B", "right-hand sides per clock read (default 100)", 1,
               100000000),
        RB_INT("count", 0, &count, "N",
               "exactly N right-hand sides per variant, no clock (for callgrind)", 1, 2000000000),
        RB_FLAG("dump", 0, &dump, "print ydot of the first evaluation (%.17g)"),
        RB_OPT_END};
    const rb_opt_prog prog = {
        .name = "bench_rhs",
        .usage = "[options] [ROOT]",
        .about = "The right-hand side alone, per variant, at the settled 90 km/h state of "
                 "lane_change_90\n(thread CPU and wall time per block). ROOT: the source tree "
                 "(default .).",
        .footer = "Exit status: 0 done, 1 the car could not be opened, 2 bad options.",
        .min_pos = 0,
        .max_pos = 1};
    int pos = rb_opt_parse(&prog, opts, argc, argv);
    if (pos < 0) return RB_OPT_EXIT(pos);
    if (pos < argc) root = argv[pos];
    static const char *variants[3] = {"ideal", "bushing", "compliant"};
    char path[1200];
    snprintf(path, sizeof path, "%s/config/scenarios/lane_change_90.yaml", root);
    for (int v = 0; v < 3; v++) {
        if (only >= 0 && only != v) continue;
        rb_run r;
        rb_run_opts o = rb_run_opts_default();
        o.variant = variants[v];
        o.substeps = 0;
        rb_error e;
        if (rb_run_open(&r, path, &o, &e)) {
            char buf[1200];
            fprintf(stderr, "bench_rhs: %s: %s\n", variants[v], rb_error_str(&e, buf, sizeof buf));
            return 1;
        }
        const rb_model *m = r.m;
        rb_data *d = r.d;
        double *y = malloc(sizeof(double) * (size_t)m->ny);
        double *ydot = malloc(sizeof(double) * (size_t)m->ny);
        double *tc = malloc(sizeof(double) * (size_t)reps);
        double *tw = malloc(sizeof(double) * (size_t)reps);
        if (!y || !ydot || !tc || !tw) return 1;
        memcpy(y, d->y, sizeof(double) * (size_t)m->ny);
        double t = d->t;
        rb_rhs(m, d, t, y, ydot);
        if (dump) {
            printf("%s ydot:", variants[v]);
            for (int k = 0; k < m->ny; k++)
                printf(" %.17g", ydot[k]);
            printf("\n");
        }
        if (count > 0) {
            bench_rhs_count(m, d, t, y, ydot, count);
            printf("%-10s %d right-hand sides\n", variants[v], count);
        } else if (!dump) {
            for (int k = 0; k < 2000; k++) /* warm-up */
                rb_rhs(m, d, t, y, ydot);
            for (int q = 0; q < reps; q++) {
                double w0 = rb_cli_now(), c0 = cpu_now();
                for (int k = 0; k < block; k++)
                    rb_rhs(m, d, t, y, ydot);
                tc[q] = (cpu_now() - c0) / block, tw[q] = (rb_cli_now() - w0) / block;
            }
            double c50 = pct(tc, reps, 0.5), c10 = pct(tc, reps, 0.1), c90 = pct(tc, reps, 0.9);
            double w50 = pct(tw, reps, 0.5), w10 = pct(tw, reps, 0.1), w90 = pct(tw, reps, 0.9);
            printf("%-10s cpu p50 %7.3f us [p10 %7.3f, p90 %7.3f]   wall p50 %7.3f us [p10 %7.3f, "
                   "p90 %7.3f]\n",
                   variants[v], 1e6 * c50, 1e6 * c10, 1e6 * c90, 1e6 * w50, 1e6 * w10, 1e6 * w90);
        }
        fflush(stdout);
        free(y), free(ydot), free(tc), free(tw);
        rb_run_close(&r);
    }
    return 0;
}
