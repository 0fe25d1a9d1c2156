/* test_rt_timing.c: server/rt/timing.c, the log-scale histograms and the tick timing monitor.
 *
 * Everything runs on synthetic timestamps (integers in ns), so every figure is known exactly:
 * bucket bounds are checked over the whole range, percentiles against the exact nearest-rank
 * values of the sorted samples (the histogram may report at most one bucket width above the
 * true value, 2^-6 = 1.6 % relative, never below), counters and the real-time factor exactly.
 * Allocation counting: rb_alloc_count.h.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>
#include <jansson.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb_timing.h"
#include "rb_alloc_count.h"
#include "rb_test_util.h"

/* ---- helpers --------------------------------------------------------------------------------- */

/* reported within [exact, exact (1 + 2^-sub_bits)]: the histogram's documented resolution */
static void assert_within_bucket_at(int64_t reported, int64_t exact, int sub_bits, const char *what,
                                    const char *file, int line)
{
    double hi = (double)exact * (1.0 + ldexp(1.0, -sub_bits));
    if (reported >= exact && (double)reported <= hi) return;
    print_error("%s = %lld, exact %lld, allowed [%lld, %.1f]\n", what, (long long)reported,
                (long long)exact, (long long)exact, hi);
    _fail(file, line);
}
#define assert_within_bucket(reported, exact, sub_bits)                                            \
    assert_within_bucket_at((reported), (exact), (sub_bits), #reported, __FILE__, __LINE__)

static uint64_t rng_state = 0x2545F4914F6CDD1DULL;
static double uniform01(void)
{
    rng_state ^= rng_state << 13, rng_state ^= rng_state >> 7, rng_state ^= rng_state << 17;
    return (double)(rng_state >> 11) * 0x1.0p-53;
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* exact nearest-rank quantile: x[ceil(q n) - 1] of the sorted samples */
static int64_t exact_quantile(const int64_t *sorted, int64_t n, double q)
{
    int64_t k = (int64_t)ceil(q * (double)n - 1e-9);
    if (k < 1) k = 1;
    if (k > n) k = n;
    return sorted[k - 1];
}

static rb_timing make_timing(int64_t period_ns, int64_t window)
{
    rb_timing t;
    rb_error err;
    rb_timing_config c = rb_timing_config_default(period_ns);
    c.window_ticks = window;
    int rc = rb_timing_init(&t, &c, &err);
    if (rc) print_error("%s\n", err.msg);
    assert_int_equal(rc, 0);
    rb_timing_start(&t, 0, 0.0);
    return t;
}

/* A tick released at release with the given wake latency, compute and publish times (ns). */
static rb_timing_sample sample(int64_t release, int64_t wake, int64_t compute, int64_t publish,
                               double sim_time)
{
    rb_timing_sample s;
    s.release_ns = release;
    s.woke_ns = release + wake;
    s.compute_end_ns = s.woke_ns + compute;
    s.publish_end_ns = s.compute_end_ns + publish;
    s.sim_time = sim_time;
    s.slept = 1;
    s.catchup = 0;
    return s;
}

/* ---- histogram ------------------------------------------------------------------------------- */

/* Buckets tile [0, max] without gaps or overlaps; each bucket [lo, hi] maps back to itself at
 * both ends; widths: 1 below 2^(sub_bits+1), else at most lo / 2^sub_bits. Exact integers. */
static void test_hist_bucket_bounds(void **state)
{
    (void)state;
    for (int sub = 1; sub <= 8; sub++) {
        int64_t max_ns = 10000000000LL;
        int nb = rb_hist_buckets(max_ns, sub);
        int64_t *store = calloc((size_t)nb, sizeof *store);
        rb_hist h;
        rb_hist_setup(&h, store, max_ns, sub);
        int64_t expect_lo = 0;
        for (int b = 0; b < nb - 1; b++) {
            int64_t lo, hi;
            rb_hist_bounds(&h, b, &lo, &hi);
            assert_int_equal(lo, expect_lo); /* contiguous */
            assert_true(hi >= lo);
            assert_int_equal(rb_hist_index(&h, lo), b);
            assert_int_equal(rb_hist_index(&h, hi), b);
            if (lo < ((int64_t)2 << sub))
                assert_int_equal(hi, lo); /* exact below 2^(sub+1) */
            else
                assert_true((hi - lo + 1) * ((int64_t)1 << sub) <= lo);
            expect_lo = hi + 1;
        }
        assert_int_equal(expect_lo, max_ns + 1); /* the regular buckets end at max_ns */
        assert_int_equal(rb_hist_index(&h, max_ns + 1), nb - 1);
        assert_int_equal(rb_hist_index(&h, INT64_MAX), nb - 1);
        free(store);
    }
    /* 1 ns .. 10 s at 1.6 %: 1804 buckets (64 exact, then 28 octaves and a part of 64) */
    assert_int_equal(rb_hist_buckets(10000000000LL, 6), 1804);
}

/* 10007 log-uniform samples over 100 ns .. 50 ms and 20 outliers up to 2 s: every percentile
 * within one bucket above the exact nearest-rank value (relative 2^-6); min, max, n exact; the
 * mean to 1e-9 relative (a sum of doubles of integers below 2^53: exact but for the order). */
static void test_hist_percentiles_vs_sorted(void **state)
{
    (void)state;
    enum { N = 10027 };
    static int64_t x[N], sorted[N];
    int64_t max_ns = 10000000000LL;
    int nb = rb_hist_buckets(max_ns, 6);
    int64_t *store = calloc((size_t)nb, sizeof *store);
    rb_hist h;
    rb_hist_setup(&h, store, max_ns, 6);
    double sum = 0;
    for (int i = 0; i < N; i++) {
        if (i % 500 == 7)
            x[i] = (int64_t)(1e8 + 1.9e9 * uniform01());
        else
            x[i] = (int64_t)llround(100.0 * pow(5e5, uniform01()));
        rb_hist_add(&h, x[i]);
        sum += (double)x[i];
    }
    memcpy(sorted, x, sizeof x);
    qsort(sorted, N, sizeof sorted[0], cmp_i64);
    const double q[] = {1e-6, 0.001, 0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99, 0.999, 0.9999, 1.0};
    const int nq = (int)(sizeof q / sizeof q[0]);
    int64_t got[12];
    rb_hist_quantiles(&h, q, nq, got);
    for (int i = 0; i < nq; i++) {
        assert_within_bucket(got[i], exact_quantile(sorted, N, q[i]), 6);
        assert_int_equal(rb_hist_quantile(&h, q[i]), got[i]); /* one at a time: the same */
    }
    assert_int_equal(h.n, N);
    assert_int_equal(h.min, sorted[0]);
    assert_int_equal(h.max, sorted[N - 1]);
    assert_int_equal(rb_hist_quantile(&h, 1.0), sorted[N - 1]); /* p100 is the exact max */
    assert_near(h.sum / N, sum / N, 1e-9 * sum / N);
    free(store);
}

/* Below 2^(sub_bits+1) = 128 every value has its own bucket: 1..100 give p50 = 50, p99 = 99,
 * p99.9 = 100 exactly (nearest rank: ceil(0.5 100) = 50, ceil(0.99 100) = 99,
 * ceil(0.999 100) = 100). Negative samples count as 0 and are counted. Values beyond max_ns fall
 * in the overflow bucket, whose quantile is the exact max. */
static void test_hist_exact_small_negative_overflow(void **state)
{
    (void)state;
    int64_t store[512];
    rb_hist h;
    assert_int_equal(rb_hist_buckets(1000, 6), 319); /* 1000 = 125 << 3: bucket 3 64 + 125 */
    rb_hist_setup(&h, store, 1000, 6);
    for (int v = 1; v <= 100; v++)
        rb_hist_add(&h, v);
    assert_int_equal(rb_hist_quantile(&h, 0.5), 50);
    assert_int_equal(rb_hist_quantile(&h, 0.99), 99);
    assert_int_equal(rb_hist_quantile(&h, 0.999), 100);
    assert_int_equal(rb_hist_quantile(&h, 0.01), 1);
    rb_hist_add(&h, -5);
    assert_int_equal(h.negative, 1);
    assert_int_equal(h.min, 0);
    assert_int_equal(rb_hist_quantile(&h, 1e-6), 0);
    rb_hist_clear(&h);
    assert_int_equal(rb_hist_quantile(&h, 0.5), 0); /* empty: 0 */
    rb_hist_add(&h, 10);
    rb_hist_add(&h, 123456); /* > max_ns = 1000: overflow */
    assert_int_equal(rb_hist_quantile(&h, 1.0), 123456);
    assert_int_equal(rb_hist_quantile(&h, 0.5), 10);
    /* clearing touches only the used range (10 .. overflow): afterwards every bucket is 0 */
    rb_hist_clear(&h);
    int64_t total = 0;
    for (int b = 0; b < h.nbucket; b++)
        total += store[b];
    assert_int_equal(total, 0);
    assert_int_equal(h.n, 0);
}

/* ---- monitor ----------------------------------------------------------------------------------
 */

/* Window of 10 ticks over 25 ticks of compute time 1000 (k + 1) ns (k = 0..24): windows close
 * at ticks 10 and 20; the last window holds ticks 10..19 exactly (compute 11000..20000 ns, so
 * min 11000, max 20000, p50 = the 5th = 15000 within a bucket), the current one ticks 20..24,
 * the total all 25. */
static void test_window_reset(void **state)
{
    (void)state;
    rb_timing t = make_timing(1000000, 10);
    assert_null(rb_timing_last_window(&t));
    for (int k = 0; k < 25; k++) {
        rb_timing_sample s = sample(1000000LL * k, 2000, 1000 * (k + 1), 500, 1e-3 * (k + 1));
        unsigned f = rb_timing_record(&t, &s);
        assert_int_equal((f & RB_TIMING_WINDOW_CLOSED) != 0, k == 9 || k == 19);
    }
    const rb_timing_stats *w = rb_timing_last_window(&t);
    assert_non_null(w);
    assert_int_equal(t.nwindows, 2);
    assert_int_equal(w->c.ticks, 10);
    assert_int_equal(w->q[RB_TQ_COMPUTE].n, 10);
    assert_int_equal(w->q[RB_TQ_COMPUTE].min, 11000);
    assert_int_equal(w->q[RB_TQ_COMPUTE].max, 20000);
    assert_within_bucket(w->q[RB_TQ_COMPUTE].p50, 15000, 6);
    assert_near(w->q[RB_TQ_COMPUTE].mean, 15500.0, 1e-9);
    /* the window spans the publish ends of ticks 9 and 19: 10 periods plus the 10 us by which
     * the compute time grew (10 x 1 us), against 10 ms simulated (rounding only: 1e-15 s) */
    assert_near(w->wall_s, 0.01001, 1e-15);
    assert_near(w->sim_s, 0.010, 1e-15);
    assert_near(w->real_time_factor, 0.010 / 0.01001, 1e-12);
    rb_timing_stats cur, tot;
    rb_timing_window(&t, &cur);
    rb_timing_total(&t, &tot);
    assert_int_equal(cur.c.ticks, 5);
    assert_int_equal(cur.q[RB_TQ_COMPUTE].min, 21000);
    assert_int_equal(tot.c.ticks, 25);
    assert_int_equal(tot.q[RB_TQ_COMPUTE].min, 1000);
    assert_int_equal(tot.q[RB_TQ_COMPUTE].max, 25000);
    /* the whole tick = compute + publish, exactly */
    assert_int_equal(tot.q[RB_TQ_TICK].max, 25500);
    assert_int_equal(tot.q[RB_TQ_WAKE].max, 2000);
    rb_timing_free(&t);
}

/* Budget 80 % of 1 ms = 800000 ns; an overrun is work strictly above it: 799999 and 800000 are
 * not, 800001 is. A late publish ends after release + period: a tick that wakes 300 us late and
 * works 700 us ends at exactly the period (not late), 701 us is late. Wake latency is kept only
 * for ticks that slept. Skipped releases are counted where they are reported. */
static void test_overruns_late_skipped(void **state)
{
    (void)state;
    rb_timing t = make_timing(1000000, 1000);
    assert_int_equal(t.budget_ns, 800000);
    int64_t work[] = {799999, 800000, 800001, 100000, 900000};
    unsigned expect[] = {0, 0, RB_TIMING_OVERRUN, 0, RB_TIMING_OVERRUN | RB_TIMING_LATE_PUBLISH};
    for (int k = 0; k < 5; k++) {
        /* wake 150 us: 900 us of work ends at 1.05 ms, past the period */
        rb_timing_sample s = sample(1000000LL * k, 150000, work[k] - 1000, 1000, 1e-3 * (k + 1));
        assert_int_equal(rb_timing_record(&t, &s), expect[k]);
    }
    rb_timing_sample a = sample(5000000, 300000, 699000, 1000, 6e-3); /* ends at 6 ms: on time */
    rb_timing_sample b = sample(6000000, 300000, 700000, 1000, 7e-3); /* ends 1 us late */
    assert_int_equal(rb_timing_record(&t, &a), 0);
    assert_int_equal(rb_timing_record(&t, &b), RB_TIMING_LATE_PUBLISH);
    rb_timing_sample c = sample(7000000, 5000000, 1000, 1000, 8e-3);
    c.slept = 0; /* a catch-up tick: its lateness is no wake latency */
    c.catchup = 1;
    rb_timing_record(&t, &c);
    rb_timing_skipped(&t, 3);
    rb_timing_skipped(&t, 0);
    rb_timing_stats s;
    rb_timing_total(&t, &s);
    assert_int_equal(s.c.ticks, 8);
    assert_int_equal(s.c.overruns, 2);
    assert_int_equal(s.c.late_publishes, 3); /* ticks 4, b, and c (ends 5 ms after release) */
    assert_int_equal(s.c.skipped, 3);
    assert_int_equal(s.c.catchups, 1);
    assert_int_equal(s.q[RB_TQ_WAKE].n, 7);
    assert_int_equal(s.q[RB_TQ_WAKE].max, 300000);
    assert_int_equal(s.q[RB_TQ_TICK].n, 8);
    rb_timing_free(&t);
}

/* Simulated 1 ms per tick, wall 1.25 ms per tick (every tick 250 us late to the next): the
 * real-time factor is 0.8 (to rounding, 1e-12). Since start counts from the end of the first
 * tick: 399 ticks, 0.399 s simulated in 0.49875 s. */
static void test_real_time_factor(void **state)
{
    (void)state;
    rb_timing t = make_timing(1000000, 100);
    for (int k = 0; k < 400; k++) {
        rb_timing_sample s = sample(1250000LL * k, 0, 1249000, 1000, 1e-3 * (k + 1));
        rb_timing_record(&t, &s);
    }
    rb_timing_stats s;
    rb_timing_total(&t, &s);
    assert_near(s.sim_s, 0.399, 1e-12);
    assert_near(s.wall_s, 0.49875, 1e-12);
    assert_near(s.real_time_factor, 0.8, 1e-12);
    assert_near(rb_timing_last_window(&t)->real_time_factor, 0.8, 1e-12);
    rb_timing_free(&t);
}

/* The JSON report carries the exact counters and quantiles and is JSON: a JSON library wrote it
 * (jansson), one parses it back. The text summary names the counters. */
static void test_reports(void **state)
{
    (void)state;
    rb_timing t = make_timing(1000000, 10);
    for (int k = 0; k < 15; k++) {
        rb_timing_sample s =
            sample(1000000LL * k, 5000, k == 3 ? 900000 : 40000, 2000, 1e-3 * (k + 1));
        rb_timing_record(&t, &s);
    }
    rb_timing_skipped(&t, 2);
    char path[] = "/tmp/rb_timing_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    rb_error err;
    assert_int_equal(rb_timing_write_json_file(&t, path, &err), 0);
    FILE *f = fopen(path, "r");
    static char buf[65536];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = '\0';
    fclose(f);
    remove(path);
    /* parsed, not pattern-matched: a JSON library wrote it (jansson), one reads it back */
    json_error_t je;
    json_t *j = json_loads(buf, 0, &je);
    if (!j) fail_msg("the timing report is not JSON: line %d: %s", je.line, je.text);
    json_t *tot = json_object_get(j, "total");
    assert_int_equal(json_integer_value(json_object_get(tot, "overruns")), 1);
    assert_int_equal(json_integer_value(json_object_get(tot, "skipped")), 2);
    assert_int_equal(json_integer_value(json_object_get(tot, "ticks")), 15);
    json_t *c = json_object_get(tot, "compute_ns");
    assert_int_equal(json_integer_value(json_object_get(c, "n")), 15);
    assert_int_equal(json_integer_value(json_object_get(c, "max")), 900000);
    assert_true(json_is_object(json_object_get(j, "last_window")));
    assert_int_equal(json_integer_value(json_object_get(j, "budget_ns")), 800000);
    /* the compute histogram counts every sample once, the overflow bucket ends at the max */
    json_t *h = json_object_get(json_object_get(j, "histograms"), "compute_ns");
    long long cnt = 0, top = 0;
    for (size_t i = 0; i < json_array_size(h); i++) {
        cnt += json_integer_value(json_array_get(json_array_get(h, i), 2));
        top = json_integer_value(json_array_get(json_array_get(h, i), 1));
    }
    assert_int_equal(cnt, 15);
    assert_true(top >= 900000);
    json_decref(j);

    f = tmpfile();
    rb_timing_write_summary(&t, f);
    rewind(f);
    n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = '\0';
    fclose(f);
    assert_non_null(strstr(buf, "overruns 1, skipped 2"));
    assert_non_null(strstr(buf, "last window (10 ticks, 1 windows)"));
    assert_int_equal(rb_timing_write_json_file(&t, "/nonexistent-dir/x.json", &err), -1);
    assert_non_null(strstr(err.msg, "cannot write"));
    rb_timing_free(&t);
}

static void test_config_errors(void **state)
{
    (void)state;
    rb_timing t;
    rb_error err;
    rb_timing_config c = rb_timing_config_default(1000000);
    assert_int_equal(c.window_ticks, 1000); /* one second of ticks */
    c.period_ns = 0;
    assert_int_equal(rb_timing_init(&t, &c, &err), -1);
    assert_non_null(strstr(err.msg, "period"));
    c = rb_timing_config_default(1000000);
    c.budget_fraction = NAN;
    assert_int_equal(rb_timing_init(&t, &c, &err), -1);
    assert_non_null(strstr(err.msg, "budget"));
    c = rb_timing_config_default(1000000);
    c.hist_sub_bits = 0;
    assert_int_equal(rb_timing_init(&t, &c, &err), -1);
    c = rb_timing_config_default(1000000);
    c.window_ticks = 0;
    assert_int_equal(rb_timing_init(&t, &c, &err), -1);
}

/* Recording 5000 ticks (5 windows closing), skips and queries allocate nothing. */
static void test_no_allocation(void **state)
{
    RBT_COUNT_OR_SKIP();
    (void)state;
    rb_timing t = make_timing(1000000, 1000);
    rb_timing_stats s;
    rbt_count_start();
    for (int k = 0; k < 5000; k++) {
        rb_timing_sample x =
            sample(1000000LL * k, 1000 + k % 97, 50000 + 13 * (k % 1013), 3000, 1e-3 * (k + 1));
        rb_timing_record(&t, &x);
        if (k % 777 == 0) rb_timing_skipped(&t, 1);
    }
    rb_timing_total(&t, &s);
    rb_timing_window(&t, &s);
    assert_int_equal(rbt_count_stop(), 0);
    assert_int_equal(t.nwindows, 5);
    rb_timing_free(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hist_bucket_bounds),
        cmocka_unit_test(test_hist_percentiles_vs_sorted),
        cmocka_unit_test(test_hist_exact_small_negative_overflow),
        cmocka_unit_test(test_window_reset),
        cmocka_unit_test(test_overruns_late_skipped),
        cmocka_unit_test(test_real_time_factor),
        cmocka_unit_test(test_reports),
        cmocka_unit_test(test_config_errors),
        cmocka_unit_test(test_no_allocation),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
