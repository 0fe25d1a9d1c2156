/* rb_timing.h: the server's timing monitor (no LCM, no clock reads).
 *
 * The loop measures every tick on CLOCK_MONOTONIC and hands the monitor four timestamps; the
 * monitor keeps log-scale histograms of
 *   wake     woke - release              (only ticks that slept until their release)
 *   compute  compute_end - woke          (receive, input, step)
 *   publish  publish_end - compute_end
 *   tick     publish_end - woke          (the tick's work; over the budget = an overrun)
 * for the current window (the last window_ticks ticks, reset at each window's end) and since
 * start, with counts of overruns, late publishes (publication done after release + period),
 * skipped and catch-up ticks, and the real-time factor (simulated time / wall time, both
 * between tick ends: from the end of the first tick, or of the window before, to the end of the
 * last; so a loop keeping its schedule has a factor of 1 however long it waited to start).
 *
 * Histograms are sized at init (the only allocation); recording is O(1) and allocation-free.
 * Closing a window (every window_ticks ticks, inside rb_timing_record) scans the window's
 * buckets once per quantity and clears them: a few microseconds, once per window.
 */
#ifndef RB_TIMING_H
#define RB_TIMING_H

#include <stdint.h>
#include <stdio.h>

#include "rb_base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- log-scale histogram of non-negative integers (ns) ------------------------------------------
 * Values below 2^sub_bits have a bucket each; above, every octave [2^e, 2^(e+1)) is cut into
 * 2^sub_bits equal buckets, so a bucket [lo, hi] has hi - lo + 1 <= lo / 2^sub_bits: 1.6 %
 * resolution at sub_bits = 6. Values above max_ns fall in one overflow bucket. min, max, n and
 * the mean are exact. */
typedef struct rb_hist {
    int sub_bits;     /* buckets per octave = 2^sub_bits */
    int nbucket;      /* buckets, the last being the overflow (> max_ns) */
    int64_t max_ns;   /* largest value with its own bucket */
    int64_t *count;   /* (nbucket), storage owned by whoever sized it (rb_timing) */
    int64_t n;        /* samples */
    int64_t min;      /* smallest sample (ns), 0 when n = 0 */
    int64_t max;      /* largest sample (ns), 0 when n = 0 */
    int64_t negative; /* samples below 0 (a clock going backwards), recorded as 0 */
    int bmin, bmax;   /* buckets of min and max (the used range), 0 when n = 0 */
    double sum;       /* sum of samples (ns), for the mean */
} rb_hist;

/* Buckets needed for (max_ns, sub_bits), overflow included. */
int rb_hist_buckets(int64_t max_ns, int sub_bits);
/* Use count[rb_hist_buckets(max_ns, sub_bits)] (zeroed here) as the histogram's storage. */
void rb_hist_setup(rb_hist *h, int64_t *count, int64_t max_ns, int sub_bits);
void rb_hist_clear(rb_hist *h);
void rb_hist_add(rb_hist *h, int64_t v);
int rb_hist_index(const rb_hist *h, int64_t v);
/* Bucket b covers the integers [lo, hi] (the overflow bucket: [max_ns + 1, INT64_MAX]). */
void rb_hist_bounds(const rb_hist *h, int b, int64_t *lo, int64_t *hi);
/* Nearest-rank quantiles: for q (0 < q <= 1, rounded to parts per million) the k-th smallest
 * sample, k = ceil(q n), is x_k; the value returned is the upper end of x_k's bucket capped at
 * the exact max, so x_k <= value <= x_k (1 + 2^-sub_bits): never below the true quantile.
 * q ascending, one pass over the buckets. out[i] = 0 when n = 0. */
void rb_hist_quantiles(const rb_hist *h, const double *q, int nq, int64_t *out);
int64_t rb_hist_quantile(const rb_hist *h, double q);

/* ---- the monitor --------------------------------------------------------------------------- */
enum rb_timing_quantity { RB_TQ_WAKE = 0, RB_TQ_COMPUTE, RB_TQ_PUBLISH, RB_TQ_TICK, RB_TQ_COUNT };

typedef struct rb_timing_config {
    int64_t period_ns;      /* tick period (ns) */
    double budget_fraction; /* budget = fraction x period (default 0.8) */
    int64_t window_ticks;   /* ticks per window (default: one second of ticks) */
    int64_t hist_max_ns;    /* largest value resolved (default 10 s) */
    int hist_sub_bits;      /* resolution 2^-sub_bits (default 6: 1.6 %), 1..10 */
} rb_timing_config;
rb_timing_config rb_timing_config_default(int64_t period_ns);

typedef struct rb_timing_counts {
    int64_t ticks;          /* ticks recorded */
    int64_t overruns;       /* ticks whose work (tick) exceeded the budget */
    int64_t late_publishes; /* publication finished after release + period */
    int64_t skipped;        /* releases dropped by the policy (never run) */
    int64_t catchups;       /* ticks run back to back more than a period after their release */
} rb_timing_counts;

typedef struct rb_timing_qstats {
    int64_t n, min, p50, p99, p999, max; /* ns; percentiles as rb_hist_quantiles */
    double mean;                         /* ns */
} rb_timing_qstats;

typedef struct rb_timing_stats {
    rb_timing_qstats q[RB_TQ_COUNT];
    rb_timing_counts c;
    double sim_s, wall_s;    /* simulated and wall time covered (s) */
    double real_time_factor; /* sim_s / wall_s, 0 when wall_s = 0 */
} rb_timing_stats;

/* One tick, all from CLOCK_MONOTONIC (ns). A negative difference (a clock read out of order) is
 * recorded as 0 and counted in rb_hist.negative. */
typedef struct rb_timing_sample {
    int64_t release_ns;     /* scheduled release of the tick (absolute) */
    int64_t woke_ns;        /* the tick's work began */
    int64_t compute_end_ns; /* receive + input + step done */
    int64_t publish_end_ns; /* publication done */
    double sim_time;        /* simulated time after the tick (s) */
    int slept;              /* 1: the loop slept until release_ns (wake latency recorded) */
    int catchup;            /* 1: a catch-up tick */
} rb_timing_sample;

/* rb_timing_record result bits */
enum { RB_TIMING_OVERRUN = 1, RB_TIMING_LATE_PUBLISH = 2, RB_TIMING_WINDOW_CLOSED = 4 };

typedef struct rb_timing {
    rb_timing_config cfg;
    int64_t budget_ns;             /* budget_fraction x period_ns, rounded */
    rb_hist win[RB_TQ_COUNT];      /* current window */
    rb_hist all[RB_TQ_COUNT];      /* since start */
    rb_timing_counts win_c, all_c; /* current window, since start */
    int64_t start_wall_ns;         /* wall origin: rb_timing_start, then the first tick's end */
    double start_sim;              /* simulated-time origin (s), likewise */
    int64_t win_wall0;             /* wall time at the current window's start */
    double win_sim0;               /* simulated time at the current window's start */
    int64_t last_wall_ns;          /* publish_end of the last tick */
    double last_sim;               /* sim_time of the last tick */
    int64_t nwindows;              /* windows completed */
    rb_timing_stats last_window;   /* the last completed window (valid when nwindows > 0) */
    int64_t *storage;              /* every histogram's buckets (the one allocation) */
} rb_timing;

/* 0, or -1 with err (bad configuration, out of memory). t is zeroed first. */
int rb_timing_init(rb_timing *t, const rb_timing_config *cfg, rb_error *err);
void rb_timing_free(rb_timing *t);
/* Clear everything and set the origins (wall clock, simulated time) until the first tick. */
void rb_timing_start(rb_timing *t, int64_t wall_ns, double sim_time);
/* Record one tick; returns RB_TIMING_* bits. No allocation. */
unsigned rb_timing_record(rb_timing *t, const rb_timing_sample *s);
/* n releases dropped (counted in the current window and since start). */
void rb_timing_skipped(rb_timing *t, int64_t n);
/* Figures since start, and of the current (partial) window. */
void rb_timing_total(const rb_timing *t, rb_timing_stats *out);
void rb_timing_window(const rb_timing *t, rb_timing_stats *out);
/* The last completed window, or NULL before the first one closes. */
const rb_timing_stats *rb_timing_last_window(const rb_timing *t);
const char *rb_timing_quantity_name(int q); /* "wake", "compute", "publish", "tick" */

/* JSON report: configuration, since-start and last-window figures, and the since-start
 * histograms (non-empty buckets as [lo_ns, hi_ns, count]). 0, or -1 on a write error. */
int rb_timing_write_json(const rb_timing *t, FILE *f);
/* The same into a file (--timing-report); 0, or -1 with err. */
int rb_timing_write_json_file(const rb_timing *t, const char *path, rb_error *err);
/* A one-screen text summary (microseconds). */
void rb_timing_write_summary(const rb_timing *t, FILE *f);

#ifdef __cplusplus
}
#endif
#endif
