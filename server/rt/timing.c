/* timing.c: log-scale histograms and the tick timing monitor (see rb_timing.h). */
#include "rb_timing.h"

#include <jansson.h>

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* ---- histogram ------------------------------------------------------------------------------- */

static int floor_log2(uint64_t v) /* v > 0 */
{
    return 63 - __builtin_clzll(v);
}

static int index_of(int sub_bits, int64_t v) /* 0 <= v */
{
    int64_t S = (int64_t)1 << sub_bits;
    if (v < S) return (int)v;
    int shift = floor_log2((uint64_t)v) - sub_bits;
    return (int)((int64_t)shift * S + (v >> shift)); /* (v >> shift) in [S, 2S) */
}

int rb_hist_buckets(int64_t max_ns, int sub_bits)
{
    return index_of(sub_bits, max_ns) + 2;
}

void rb_hist_setup(rb_hist *h, int64_t *count, int64_t max_ns, int sub_bits)
{
    memset(h, 0, sizeof *h);
    h->sub_bits = sub_bits;
    h->max_ns = max_ns;
    h->nbucket = rb_hist_buckets(max_ns, sub_bits);
    h->count = count;
    memset(h->count, 0, sizeof(int64_t) * (size_t)h->nbucket);
}

/* Only the buckets between the lowest and highest used are cleared (and scanned): a window of
 * ticks spans a few hundred buckets, not all of them. */
void rb_hist_clear(rb_hist *h)
{
    if (h->n > 0) memset(h->count + h->bmin, 0, sizeof(int64_t) * (size_t)(h->bmax - h->bmin + 1));
    h->n = h->min = h->max = h->negative = 0;
    h->bmin = h->bmax = 0;
    h->sum = 0;
}

int rb_hist_index(const rb_hist *h, int64_t v)
{
    if (v < 0) v = 0;
    if (v > h->max_ns) return h->nbucket - 1;
    return index_of(h->sub_bits, v);
}

void rb_hist_add(rb_hist *h, int64_t v)
{
    if (v < 0) h->negative++, v = 0;
    int b = rb_hist_index(h, v);
    h->count[b]++;
    if (h->n == 0 || v < h->min) h->min = v, h->bmin = b;
    if (h->n == 0 || v > h->max) h->max = v, h->bmax = b;
    h->n++;
    h->sum += (double)v;
}

void rb_hist_bounds(const rb_hist *h, int b, int64_t *lo, int64_t *hi)
{
    int64_t S = (int64_t)1 << h->sub_bits;
    if (b >= h->nbucket - 1) {
        *lo = h->max_ns + 1, *hi = INT64_MAX;
        return;
    }
    if (b < S) {
        *lo = *hi = b;
        return;
    }
    int shift = (int)(b / S) - 1;
    int64_t m = b - (int64_t)shift * S; /* mantissa in [S, 2S) */
    *lo = m << shift;
    *hi = ((m + 1) << shift) - 1;
    if (*hi > h->max_ns) *hi = h->max_ns; /* the last regular bucket stops at max_ns */
}

/* ceil(ppm n / 1e6), at least 1 */
static int64_t rank_of(double q, int64_t n)
{
    double qc = q < 0 ? 0 : (q > 1 ? 1 : q);
    int64_t ppm = (int64_t)llround(qc * 1e6), k;
    if (n <= INT64_MAX / 1000000)
        k = (ppm * n + 999999) / 1000000;
    else
        k = (int64_t)ceil((double)ppm * 1e-6 * (double)n);
    return k < 1 ? 1 : (k > n ? n : k);
}

void rb_hist_quantiles(const rb_hist *h, const double *q, int nq, int64_t *out)
{
    int i = 0;
    if (h->n == 0) {
        for (; i < nq; i++)
            out[i] = 0;
        return;
    }
    int64_t cum = 0;
    for (int b = h->bmin; b <= h->bmax && i < nq; b++) {
        cum += h->count[b];
        while (i < nq && cum >= rank_of(q[i], h->n)) {
            int64_t lo, hi;
            rb_hist_bounds(h, b, &lo, &hi);
            out[i++] = hi < h->max ? hi : h->max;
        }
    }
    for (; i < nq; i++)
        out[i] = h->max; /* unreachable when the counts add up to n */
}

int64_t rb_hist_quantile(const rb_hist *h, double q)
{
    int64_t v;
    rb_hist_quantiles(h, &q, 1, &v);
    return v;
}

/* ---- monitor --------------------------------------------------------------------------------- */

rb_timing_config rb_timing_config_default(int64_t period_ns)
{
    rb_timing_config c;
    c.period_ns = period_ns;
    c.budget_fraction = 0.8;
    c.window_ticks = period_ns > 0 ? (1000000000 + period_ns / 2) / period_ns : 1000;
    if (c.window_ticks < 1) c.window_ticks = 1;
    c.hist_max_ns = 10000000000LL;
    c.hist_sub_bits = 6;
    return c;
}

const char *rb_timing_quantity_name(int q)
{
    static const char *names[RB_TQ_COUNT] = {"wake", "compute", "publish", "tick"};
    return q >= 0 && q < RB_TQ_COUNT ? names[q] : "?";
}

int rb_timing_init(rb_timing *t, const rb_timing_config *cfg, rb_error *err)
{
    memset(t, 0, sizeof *t);
    const char *what = "timing";
    if (cfg->period_ns <= 0)
        return rb_error_set(err, what, 0, 0, "period must be positive (got %lld ns)",
                            (long long)cfg->period_ns);
    if (!(cfg->budget_fraction > 0 && cfg->budget_fraction <= 10))
        return rb_error_set(err, what, 0, 0, "budget fraction must be in (0, 10] (got %g)",
                            cfg->budget_fraction);
    if (cfg->window_ticks < 1)
        return rb_error_set(err, what, 0, 0, "window must hold at least one tick (got %lld)",
                            (long long)cfg->window_ticks);
    if (cfg->hist_sub_bits < 1 || cfg->hist_sub_bits > 10)
        return rb_error_set(err, what, 0, 0, "histogram sub_bits must be 1..10 (got %d)",
                            cfg->hist_sub_bits);
    if (cfg->hist_max_ns < ((int64_t)2 << cfg->hist_sub_bits) ||
        cfg->hist_max_ns > ((int64_t)1 << 52))
        return rb_error_set(err, what, 0, 0,
                            "histogram range must be 2^(sub_bits+1)..2^52 ns (got %lld ns)",
                            (long long)cfg->hist_max_ns);
    int nb = rb_hist_buckets(cfg->hist_max_ns, cfg->hist_sub_bits);
    t->storage = calloc((size_t)nb * 2 * RB_TQ_COUNT, sizeof(int64_t));
    if (!t->storage) return rb_error_set(err, what, 0, 0, "out of memory");
    t->cfg = *cfg;
    t->budget_ns = llround(cfg->budget_fraction * (double)cfg->period_ns);
    for (int q = 0; q < RB_TQ_COUNT; q++) {
        rb_hist_setup(&t->win[q], t->storage + (size_t)nb * (2 * q), cfg->hist_max_ns,
                      cfg->hist_sub_bits);
        rb_hist_setup(&t->all[q], t->storage + (size_t)nb * (2 * q + 1), cfg->hist_max_ns,
                      cfg->hist_sub_bits);
    }
    return 0;
}

void rb_timing_free(rb_timing *t)
{
    free(t->storage);
    memset(t, 0, sizeof *t);
}

void rb_timing_start(rb_timing *t, int64_t wall_ns, double sim_time)
{
    for (int q = 0; q < RB_TQ_COUNT; q++)
        rb_hist_clear(&t->win[q]), rb_hist_clear(&t->all[q]);
    memset(&t->win_c, 0, sizeof t->win_c);
    memset(&t->all_c, 0, sizeof t->all_c);
    memset(&t->last_window, 0, sizeof t->last_window);
    t->nwindows = 0;
    t->start_wall_ns = t->win_wall0 = t->last_wall_ns = wall_ns;
    t->start_sim = t->win_sim0 = t->last_sim = sim_time;
}

static void qstats(const rb_hist *h, rb_timing_qstats *s)
{
    static const double q[3] = {0.5, 0.99, 0.999};
    int64_t v[3];
    rb_hist_quantiles(h, q, 3, v);
    s->n = h->n, s->min = h->min, s->max = h->max;
    s->p50 = v[0], s->p99 = v[1], s->p999 = v[2];
    s->mean = h->n ? h->sum / (double)h->n : 0;
}

static void stats_of(const rb_hist *h, const rb_timing_counts *c, double sim_s, int64_t wall_ns,
                     rb_timing_stats *out)
{
    for (int q = 0; q < RB_TQ_COUNT; q++)
        qstats(&h[q], &out->q[q]);
    out->c = *c;
    out->sim_s = sim_s;
    out->wall_s = (double)wall_ns * 1e-9;
    out->real_time_factor = wall_ns > 0 ? sim_s / out->wall_s : 0;
}

static void add_counts(rb_timing *t, int64_t ticks, int64_t overruns, int64_t late, int64_t skipped,
                       int64_t catchups)
{
    rb_timing_counts *c[2] = {&t->win_c, &t->all_c};
    for (int k = 0; k < 2; k++) {
        c[k]->ticks += ticks, c[k]->overruns += overruns, c[k]->late_publishes += late;
        c[k]->skipped += skipped, c[k]->catchups += catchups;
    }
}

unsigned rb_timing_record(rb_timing *t, const rb_timing_sample *s)
{
    int64_t d[RB_TQ_COUNT] = {s->woke_ns - s->release_ns, s->compute_end_ns - s->woke_ns,
                              s->publish_end_ns - s->compute_end_ns,
                              s->publish_end_ns - s->woke_ns};
    for (int q = 0; q < RB_TQ_COUNT; q++) {
        if (q == RB_TQ_WAKE && !s->slept) continue;
        rb_hist_add(&t->win[q], d[q]);
        rb_hist_add(&t->all[q], d[q]);
    }
    unsigned flags = 0;
    if (d[RB_TQ_TICK] > t->budget_ns) flags |= RB_TIMING_OVERRUN;
    if (s->publish_end_ns > s->release_ns + t->cfg.period_ns) flags |= RB_TIMING_LATE_PUBLISH;
    add_counts(t, 1, (flags & RB_TIMING_OVERRUN) != 0, (flags & RB_TIMING_LATE_PUBLISH) != 0, 0,
               s->catchup != 0);
    t->last_wall_ns = s->publish_end_ns;
    t->last_sim = s->sim_time;
    if (t->all_c.ticks == 1) { /* the real-time factor counts from the end of the first tick */
        t->start_wall_ns = t->win_wall0 = t->last_wall_ns;
        t->start_sim = t->win_sim0 = t->last_sim;
    }
    if (t->win_c.ticks >= t->cfg.window_ticks) {
        stats_of(t->win, &t->win_c, t->last_sim - t->win_sim0, t->last_wall_ns - t->win_wall0,
                 &t->last_window);
        t->nwindows++;
        for (int q = 0; q < RB_TQ_COUNT; q++)
            rb_hist_clear(&t->win[q]);
        memset(&t->win_c, 0, sizeof t->win_c);
        t->win_wall0 = t->last_wall_ns;
        t->win_sim0 = t->last_sim;
        flags |= RB_TIMING_WINDOW_CLOSED;
    }
    return flags;
}

void rb_timing_skipped(rb_timing *t, int64_t n)
{
    if (n > 0) add_counts(t, 0, 0, 0, n, 0);
}

void rb_timing_total(const rb_timing *t, rb_timing_stats *out)
{
    stats_of(t->all, &t->all_c, t->last_sim - t->start_sim, t->last_wall_ns - t->start_wall_ns,
             out);
}

void rb_timing_window(const rb_timing *t, rb_timing_stats *out)
{
    stats_of(t->win, &t->win_c, t->last_sim - t->win_sim0, t->last_wall_ns - t->win_wall0, out);
}

const rb_timing_stats *rb_timing_last_window(const rb_timing *t)
{
    return t->nwindows > 0 ? &t->last_window : NULL;
}

/* ---- reports --------------------------------------------------------------------------------- */

/* JSON through jansson (Debian libjansson-dev): the keys in insertion order, every value a real
 * number or an integer (a value that is not finite would be refused by jansson: null instead). */
static json_t *jreal(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}

static json_t *json_stats(const rb_timing_stats *s)
{
    json_t *o = json_object();
    json_object_set_new(o, "ticks", json_integer(s->c.ticks));
    json_object_set_new(o, "overruns", json_integer(s->c.overruns));
    json_object_set_new(o, "late_publishes", json_integer(s->c.late_publishes));
    json_object_set_new(o, "skipped", json_integer(s->c.skipped));
    json_object_set_new(o, "catchups", json_integer(s->c.catchups));
    json_object_set_new(o, "sim_s", jreal(s->sim_s));
    json_object_set_new(o, "wall_s", jreal(s->wall_s));
    json_object_set_new(o, "real_time_factor", jreal(s->real_time_factor));
    for (int q = 0; q < RB_TQ_COUNT; q++) {
        const rb_timing_qstats *x = &s->q[q];
        char key[64];
        snprintf(key, sizeof key, "%s_ns", rb_timing_quantity_name(q));
        json_object_set_new(o, key,
                            json_pack("{sI sI sI sI sI sI so}", "n", (json_int_t)x->n, "min",
                                      (json_int_t)x->min, "p50", (json_int_t)x->p50, "p99",
                                      (json_int_t)x->p99, "p999", (json_int_t)x->p999, "max",
                                      (json_int_t)x->max, "mean", jreal(x->mean)));
    }
    return o;
}

static json_t *timing_json(const rb_timing *t)
{
    rb_timing_stats total, win;
    rb_timing_total(t, &total);
    rb_timing_window(t, &win);
    json_t *o = json_object();
    json_object_set_new(o, "period_ns", json_integer(t->cfg.period_ns));
    json_object_set_new(o, "budget_ns", json_integer(t->budget_ns));
    json_object_set_new(o, "window_ticks", json_integer(t->cfg.window_ticks));
    json_object_set_new(o, "resolution", json_real(ldexp(1.0, -t->cfg.hist_sub_bits)));
    json_object_set_new(o, "histogram_max_ns", json_integer(t->cfg.hist_max_ns));
    json_object_set_new(o, "windows_completed", json_integer(t->nwindows));
    json_object_set_new(o, "total", json_stats(&total));
    json_object_set_new(o, "last_window",
                        t->nwindows > 0 ? json_stats(&t->last_window) : json_null());
    json_object_set_new(o, "current_window", json_stats(&win));
    json_t *hs = json_object();
    for (int q = 0; q < RB_TQ_COUNT; q++) {
        const rb_hist *h = &t->all[q];
        json_t *a = json_array();
        for (int b = 0; b < h->nbucket; b++) {
            if (!h->count[b]) continue;
            int64_t lo, hi;
            rb_hist_bounds(h, b, &lo, &hi);
            if (b == h->nbucket - 1) hi = h->max; /* overflow: up to the largest sample */
            json_array_append_new(
                a, json_pack("[III]", (json_int_t)lo, (json_int_t)hi, (json_int_t)h->count[b]));
        }
        char key[64];
        snprintf(key, sizeof key, "%s_ns", rb_timing_quantity_name(q));
        json_object_set_new(hs, key, a);
    }
    json_object_set_new(o, "histograms", hs);
    return o;
}

int rb_timing_write_json(const rb_timing *t, FILE *f)
{
    json_t *j = timing_json(t);
    char *txt =
        j ? json_dumps(j, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(12)) : NULL;
    json_decref(j);
    if (!txt) return -1;
    size_t n = strlen(txt);
    int rc = fwrite(txt, 1, n, f) != n || fputc('\n', f) == EOF ? -1 : 0;
    free(txt);
    return rc || ferror(f) ? -1 : 0;
}

int rb_timing_write_json_file(const rb_timing *t, const char *path, rb_error *err)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return rb_error_set(err, path, 0, 0, "cannot write the timing report (%s)",
                            strerror(errno));
    /* every write checked, the reason named (rt may not use server/io's rb_file.h) */
    int rc = rb_timing_write_json(t, f), e = 0;
    errno = 0;
    if (fflush(f) != 0) e = errno;
    if (ferror(f)) rc = -1;
    errno = 0;
    if (fclose(f) != 0 && !e) e = errno;
    if (rc || e)
        return rb_error_set(err, path, 0, 0, "writing the timing report failed: %s",
                            e ? strerror(e) : "an earlier write to it failed");
    return 0;
}

static void summary_block(FILE *f, const rb_timing_stats *s)
{
    fprintf(f, "  %-8s %10s %10s %10s %10s %10s %10s  (us)\n", "", "n", "p50", "p99", "p99.9",
            "max", "mean");
    for (int q = 0; q < RB_TQ_COUNT; q++) {
        const rb_timing_qstats *x = &s->q[q];
        fprintf(f, "  %-8s %10lld %10.1f %10.1f %10.1f %10.1f %10.1f\n", rb_timing_quantity_name(q),
                (long long)x->n, (double)x->p50 * 1e-3, (double)x->p99 * 1e-3,
                (double)x->p999 * 1e-3, (double)x->max * 1e-3, x->mean * 1e-3);
    }
    fprintf(f,
            "  overruns %lld, skipped %lld, catch-up %lld, late publishes %lld; real-time factor "
            "%.4f (%.3f s simulated in %.3f s)\n",
            (long long)s->c.overruns, (long long)s->c.skipped, (long long)s->c.catchups,
            (long long)s->c.late_publishes, s->real_time_factor, s->sim_s, s->wall_s);
}

void rb_timing_write_summary(const rb_timing *t, FILE *f)
{
    rb_timing_stats total;
    rb_timing_total(t, &total);
    fprintf(f, "timing: %lld ticks, period %.1f us, budget %.1f us (%.0f %%), resolution %.1f %%\n",
            (long long)total.c.ticks, (double)t->cfg.period_ns * 1e-3, (double)t->budget_ns * 1e-3,
            100 * t->cfg.budget_fraction, 100 * ldexp(1.0, -t->cfg.hist_sub_bits));
    fprintf(f, "since start:\n");
    summary_block(f, &total);
    if (t->nwindows > 0) {
        fprintf(f, "last window (%lld ticks, %lld windows):\n", (long long)t->cfg.window_ticks,
                (long long)t->nwindows);
        summary_block(f, &t->last_window);
    }
}
