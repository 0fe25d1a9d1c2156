/* rb_cli.h: small helpers shared by the command-line programs and benchmarks: the monotonic
 * clock, percentiles of sorted samples. (Options and their values: server/base/rb_opt.h.) */
#ifndef RB_CLI_H
#define RB_CLI_H

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Seconds on CLOCK_MONOTONIC. */
static inline double rb_cli_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static inline int rb_cli_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The p-quantile (0..1) of n sorted samples (nearest rank). */
static inline double rb_cli_percentile(const double *sorted, int n, double p)
{
    if (n <= 0) return 0.0;
    int k = (int)ceil(p * n) - 1;
    return sorted[k < 0 ? 0 : (k >= n ? n - 1 : k)];
}

#endif
