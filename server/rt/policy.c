/* policy.c: the loop's decision per tick: run, catch up, skip, degrade, fault (rb_policy.h). */
#include "rb_policy.h"

#include <math.h>
#include <string.h>

rb_policy_config rb_policy_config_default(int64_t period_ns)
{
    rb_policy_config c;
    memset(&c, 0, sizeof c);
    c.mode = RB_MODE_REALTIME;
    c.period_ns = period_ns;
    c.late = RB_LATE_CATCHUP;
    c.catchup_max = 3;
    c.degrade = 0;
    c.degrade_max_level = 2;
    c.degrade_quiet_ns = 1000000000;
    c.fault = 0;
    c.fault_capacity = 20;
    c.fault_leak_ns = 100000000;
    return c;
}

int rb_policy_config_add(rb_policy_config *c, const char *name)
{
    if (!strcmp(name, "warn"))
        c->late = RB_LATE_WARN;
    else if (!strcmp(name, "catchup"))
        c->late = RB_LATE_CATCHUP;
    else if (!strcmp(name, "skip"))
        c->late = RB_LATE_SKIP;
    else if (!strcmp(name, "degrade"))
        c->degrade = 1;
    else if (!strcmp(name, "fault"))
        c->fault = 1;
    else
        return -1;
    return 0;
}

int rb_loop_mode_from_name(const char *name)
{
    if (!strcmp(name, "realtime")) return RB_MODE_REALTIME;
    if (!strcmp(name, "asfast")) return RB_MODE_ASFAST;
    if (!strcmp(name, "lockstep")) return RB_MODE_LOCKSTEP;
    return -1;
}

const char *rb_loop_mode_name(int mode)
{
    switch (mode) {
    case RB_MODE_REALTIME:
        return "realtime";
    case RB_MODE_ASFAST:
        return "asfast";
    case RB_MODE_LOCKSTEP:
        return "lockstep";
    default:
        return "?";
    }
}

int rb_policy_config_check(const rb_policy_config *c, rb_error *err)
{
    const char *w = "policy";
    if (c->mode < RB_MODE_REALTIME || c->mode > RB_MODE_LOCKSTEP)
        return rb_error_set(err, w, 0, 0, "unknown loop mode %d", c->mode);
    if (c->period_ns <= 0)
        return rb_error_set(err, w, 0, 0, "period must be positive (got %lld ns)",
                            (long long)c->period_ns);
    if (c->late < RB_LATE_WARN || c->late > RB_LATE_SKIP)
        return rb_error_set(err, w, 0, 0, "unknown late policy %d", c->late);
    if (c->catchup_max < 0)
        return rb_error_set(err, w, 0, 0, "catchup_max must be >= 0 (got %d)", c->catchup_max);
    if (c->degrade && (c->degrade_max_level < 1 || c->degrade_max_level > 2))
        return rb_error_set(err, w, 0, 0, "degrade max_level must be 1 or 2 (got %d)",
                            c->degrade_max_level);
    if (c->degrade && c->degrade_quiet_ns <= 0)
        return rb_error_set(err, w, 0, 0, "degrade quiet time must be positive (got %lld ns)",
                            (long long)c->degrade_quiet_ns);
    if (c->fault && c->fault_capacity < 0)
        return rb_error_set(err, w, 0, 0, "fault capacity must be >= 0 (got %d)",
                            c->fault_capacity);
    if (c->fault && c->fault_leak_ns <= 0)
        return rb_error_set(err, w, 0, 0, "fault leak interval must be positive (got %lld ns)",
                            (long long)c->fault_leak_ns);
    return 0;
}

int rb_policy_init(rb_policy *p, const rb_policy_config *cfg, int64_t t0_ns, rb_error *err)
{
    memset(p, 0, sizeof *p);
    if (rb_policy_config_check(cfg, err)) return -1;
    p->cfg = *cfg;
    p->t0_ns = t0_ns;
    p->degrade_mark_ns = p->leak_mark_ns = t0_ns;
    return 0;
}

void rb_policy_input_event(rb_policy *p)
{
    p->inputs_pending++;
}

static void serve(rb_policy *p, rb_tick_decision *d)
{
    d->index = p->next;
    d->release_ns = p->t0_ns + p->next * p->cfg.period_ns;
    p->next++;
}

static void decide_realtime(rb_policy *p, int64_t now, rb_tick_decision *d)
{
    const int64_t P = p->cfg.period_ns;
    int64_t r = p->t0_ns + p->next * P;
    d->action = RB_TICK_RUN;
    if (now < r) {
        d->sleep = 1;
        p->streak = 0;
    } else {
        int64_t missed = (now - r) / P;
        int catch_up =
            missed > 0 && (p->cfg.late == RB_LATE_WARN ||
                           (p->cfg.late == RB_LATE_CATCHUP && p->streak < p->cfg.catchup_max));
        if (catch_up) {
            d->action = RB_TICK_CATCHUP;
            d->events |= RB_EV_CATCHUP;
            p->streak++;
            p->n.catchups++;
        } else {
            if (missed > 0) {
                p->next += missed;
                d->skipped = missed;
                d->events |= RB_EV_SKIP;
                p->n.skipped += missed;
            }
            p->streak = 0;
            if (now > p->t0_ns + p->next * P) d->events |= RB_EV_LATE, p->n.late++;
        }
    }
    serve(p, d);
}

void rb_policy_decide(rb_policy *p, int64_t now_ns, rb_tick_decision *d)
{
    memset(d, 0, sizeof *d);
    d->degrade_level = p->degrade_level;
    if (p->faulted) {
        d->action = RB_TICK_FAULT;
        if (p->cfg.mode == RB_MODE_REALTIME) { /* pace on the schedule; passed releases drop */
            const int64_t P = p->cfg.period_ns;
            if (now_ns >= p->t0_ns + p->next * P) p->next = (now_ns - p->t0_ns) / P + 1;
            serve(p, d);
            d->sleep = 1;
        } else {
            d->index = p->next;
            d->release_ns = now_ns;
        }
        return;
    }
    switch (p->cfg.mode) {
    case RB_MODE_LOCKSTEP:
        if (p->inputs_pending <= 0) {
            d->action = RB_TICK_WAIT_INPUT;
            d->index = p->next;
            d->release_ns = now_ns;
            return;
        }
        p->inputs_pending--;
        /* fall through */
    case RB_MODE_ASFAST:
        d->action = RB_TICK_RUN;
        d->index = p->next++;
        d->release_ns = now_ns;
        break;
    default:
        decide_realtime(p, now_ns, d);
        break;
    }
    p->n.decisions++;
}

unsigned rb_policy_end_tick(rb_policy *p, const rb_tick_decision *d, int64_t end_ns, int overrun)
{
    unsigned ev = 0;
    if (d->action != RB_TICK_RUN && d->action != RB_TICK_CATCHUP) return 0;
    if (overrun) p->n.overruns++;
    if (p->cfg.degrade) {
        if (overrun) {
            if (p->degrade_level < p->cfg.degrade_max_level)
                p->degrade_level++, p->n.degrade_ups++, ev |= RB_EV_DEGRADE_UP;
            p->degrade_mark_ns = end_ns;
        } else if (p->degrade_level > 0 && end_ns - p->degrade_mark_ns >= p->cfg.degrade_quiet_ns) {
            p->degrade_level--, p->n.degrade_downs++, ev |= RB_EV_DEGRADE_DOWN;
            p->degrade_mark_ns = end_ns;
        }
    }
    if (p->cfg.fault && !p->faulted) {
        if (end_ns > p->leak_mark_ns) {
            int64_t k = (end_ns - p->leak_mark_ns) / p->cfg.fault_leak_ns;
            p->bucket = p->bucket > k ? p->bucket - k : 0;
            p->leak_mark_ns += k * p->cfg.fault_leak_ns;
        }
        if (overrun && ++p->bucket > p->cfg.fault_capacity)
            p->faulted = 1, p->n.faults++, ev |= RB_EV_FAULT;
    }
    return ev;
}

void rb_policy_reset_fault(rb_policy *p, int64_t now_ns)
{
    p->faulted = 0;
    p->bucket = 0;
    p->leak_mark_ns = now_ns;
    p->degrade_level = 0;
    p->degrade_mark_ns = now_ns;
    p->streak = 0;
    p->t0_ns = now_ns - p->next * p->cfg.period_ns;
}

int rb_publish_decimation(double tick_hz, double channel_hz)
{
    if (!(channel_hz > 0) || !(tick_hz > 0)) return 0;
    double k = tick_hz / channel_hz;
    if (k > 1e9) return 0;
    long r = lround(k);
    return r < 1 ? 1 : (int)r;
}

int rb_publish_due(int64_t tick, int decim, int level, int factor, int drop_level)
{
    if (decim <= 0) return 0;
    if (drop_level > 0 && level >= drop_level) return 0;
    int64_t m = (int64_t)decim * (level >= 1 && factor > 1 ? factor : 1);
    return tick % m == 0;
}
