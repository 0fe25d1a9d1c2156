/* server_hooks.c: the server's test hooks behind rb_server_test.h (server/app by concern:
 * server_int.h).
 *
 * Owns srv_hooks: test.slow_tick (busy work in chosen ticks, handed to the tick loop at open),
 * test.inject_nonfinite (a NaN forced into the state once, after a step), test.accounting_report
 * (every release of the running segments accounted, written at close; tests/reliability). None
 * is reachable through rb_server.h: a caller sets rb_server_config.hooks to an rb_server_hooks of
 * its own, or has none.
 */
#include "server_int.h"

#include "rb_json_file.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb_file.h"

void rb_server_hooks_default(rb_server_hooks *h)
{
    memset(h, 0, sizeof *h);
}

int rb_server_parse_inject(const char *spec, int64_t *tick, int *entry)
{
    char *end;
    errno = 0;
    long long t = strtoll(spec, &end, 10);
    long e = 0;
    if (errno || end == spec || t < 0) return -1;
    if (*end == ':') {
        const char *p = end + 1;
        e = strtol(p, &end, 10);
        if (errno || end == p || e < 0 || e > 1000000000) return -1;
    }
    if (*end) return -1;
    *tick = t, *entry = (int)e;
    return 0;
}

int rb_server_hooks_check(const rb_server_hooks *h, rb_error *err)
{
    rb_slow_tick st;
    if (h->slow_tick[0] && rb_slow_tick_parse(h->slow_tick, &st))
        return rb_error_set(err, "configuration", 0, 0,
                            "test.slow_tick: expected FIRST:EXTRA_US[:EVERY[:COUNT]] (got \"%s\")",
                            h->slow_tick);
    int64_t it;
    int ie;
    if (h->inject_nonfinite[0] && rb_server_parse_inject(h->inject_nonfinite, &it, &ie))
        return rb_error_set(err, "configuration", 0, 0,
                            "test.inject_nonfinite: expected TICK[:ENTRY], both >= 0 (got \"%s\")",
                            h->inject_nonfinite);
    return 0;
}

int srv_hooks_open(rb_server *s, const rb_server_hooks *h, rb_error *err)
{
    srv_hooks *k = &s->hooks;
    k->inject_tick = -1;
    if (!h) return 0;
    k->cfg = *h;
    if (h->slow_tick[0]) rb_slow_tick_parse(h->slow_tick, &s->sim.loop.slow);
    if (h->inject_nonfinite[0] &&
        rb_server_parse_inject(h->inject_nonfinite, &k->inject_tick, &k->inject_entry) == 0 &&
        k->inject_entry >= s->sim.run.m->ny)
        return rb_error_set(err, "configuration", 0, 0,
                            "test.inject_nonfinite: entry %d outside the state (%d entries)",
                            k->inject_entry, s->sim.run.m->ny);
    return 0;
}

void srv_hooks_after_step(rb_server *s, rb_data *d, int64_t looptick)
{
    srv_hooks *k = &s->hooks;
    if (k->inject_tick >= 0 && !k->injected && looptick >= k->inject_tick)
        d->y[k->inject_entry] = NAN, k->injected = 1;
}

/* ---- tick accounting (see srv_hooks.acct) ---- */
void srv_acct_enter(rb_server *s)
{
    const rb_policy *p = &s->sim.loop.policy;
    s->hooks.acct.open = 1;
    s->hooks.acct.first_ns = p->t0_ns + p->next * p->cfg.period_ns;
}

void srv_acct_leave(rb_server *s)
{
    if (!s->hooks.acct.open) return;
    const rb_policy *p = &s->sim.loop.policy;
    const int64_t P = p->cfg.period_ns, now = rb_clock_now(&s->sim.clock);
    srv_acct *a = &s->hooks.acct;
    a->open = 0;
    a->segments++;
    if (s->sim.loop.resume) a->left++; /* a release taken, its sleep cut short */
    if (now < a->first_ns) return;
    a->running_ns += now - a->first_ns;
    a->elapsed += (now - a->first_ns) / P + 1;
    a->pending += (now - p->t0_ns) / P + 1 - p->next;
}

void srv_acct_left(rb_server *s)
{
    s->hooks.acct.left++;
}

static void acct_write(rb_server *s)
{
    const char *path = s->hooks.cfg.accounting_report;
    rb_timing_stats all;
    rb_timing_total(&s->sim.loop.timing, &all);
    const srv_acct *a = &s->hooks.acct;
    json_t *j = json_pack(
        "{ss sI sI so sI sI sI sI sI sI}", "mode", rb_loop_mode_name(s->cfg.mode), "period_ns",
        (json_int_t)s->sim.period_ns, "segments", (json_int_t)a->segments, "running_s",
        rb_json_num((double)a->running_ns * 1e-9), "elapsed_periods", (json_int_t)a->elapsed,
        "ticks", (json_int_t)all.c.ticks, "skipped", (json_int_t)all.c.skipped, "left",
        (json_int_t)a->left, "pending", (json_int_t)a->pending, "accounted",
        (json_int_t)(all.c.ticks + all.c.skipped + a->left + a->pending));
    if (!j || rb_json_write_path(j, "rtbush-server", path)) /* names a failed write */
        fprintf(stderr, "rtbush-server: %s: the accounting report was not written\n", path);
    json_decref(j);
}

void srv_hooks_close(rb_server *s)
{
    srv_acct_leave(s); /* close the running segment */
    if (s->hooks.cfg.accounting_report[0] && s->sim.loop.timing.storage) acct_write(s);
}

void rb_server_set_fault_limits(rb_server *s, double drift, double translation, double rotation)
{
    s->sim.fault_drift = drift, s->sim.fault_trans = translation, s->sim.fault_rot = rotation;
}
