/* clock.c: monotonic and synthetic clocks, absolute sleeps, the slow-tick hook (rb_clock.h). */
#include "rb_clock.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

int64_t rb_monotonic_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

void rb_clock_monotonic(rb_clock *c)
{
    memset(c, 0, sizeof *c);
    c->kind = RB_CLOCK_MONOTONIC;
}

void rb_clock_synthetic(rb_clock *c, int64_t start_ns, int64_t wake_latency_ns)
{
    memset(c, 0, sizeof *c);
    c->kind = RB_CLOCK_SYNTHETIC;
    c->now_ns = start_ns;
    c->wake_latency_ns = wake_latency_ns;
}

int64_t rb_clock_now(rb_clock *c)
{
    return c->kind == RB_CLOCK_SYNTHETIC ? c->now_ns : rb_monotonic_ns();
}

int rb_clock_sleep_until(rb_clock *c, int64_t t_ns)
{
    if (c->kind == RB_CLOCK_SYNTHETIC) {
        if (t_ns > c->now_ns) c->now_ns = t_ns + c->wake_latency_ns, c->sleeps++;
        return 0;
    }
    if (t_ns < 0) return 0;
    struct timespec ts = {(time_t)(t_ns / 1000000000), (long)(t_ns % 1000000000)};
    c->sleeps++;
    int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
    return rc == EINTR ? EINTR : 0;
}

void rb_clock_busy(rb_clock *c, int64_t ns)
{
    if (ns <= 0) return;
    if (c->kind == RB_CLOCK_SYNTHETIC) {
        c->now_ns += ns;
        return;
    }
    int64_t end = rb_monotonic_ns() + ns;
    while (rb_monotonic_ns() < end) {
    }
}

int64_t rb_slow_tick_extra(const rb_slow_tick *h, int64_t tick)
{
    if (h->first < 0 || h->extra_ns <= 0 || tick < h->first) return 0;
    int64_t k = tick - h->first;
    if (h->every <= 0) return k == 0 ? h->extra_ns : 0;
    if (k % h->every) return 0;
    if (h->count > 0 && k / h->every >= h->count) return 0;
    return h->extra_ns;
}

static int parse_field(const char **s, int64_t *v, int last)
{
    char *end;
    errno = 0;
    long long x = strtoll(*s, &end, 10);
    if (errno || end == *s || x < 0) return -1;
    if (*end == ':' && !last && end[1] != '\0')
        end++;
    else if (*end != '\0')
        return -1;
    *s = end;
    *v = x;
    return 0;
}

int rb_slow_tick_parse(const char *spec, rb_slow_tick *h)
{
    rb_slow_tick r = {-1, 0, 0, 0};
    const char *s = spec;
    int64_t us = 0;
    int ok = parse_field(&s, &r.first, 0) == 0 && parse_field(&s, &us, 0) == 0;
    if (ok && *s) ok = parse_field(&s, &r.every, 0) == 0;
    if (ok && *s) ok = parse_field(&s, &r.count, 1) == 0;
    if (!ok || us <= 0 || us > INT64_MAX / 1000) {
        h->first = -1, h->every = h->count = h->extra_ns = 0;
        return -1;
    }
    r.extra_ns = us * 1000;
    *h = r;
    return 0;
}
