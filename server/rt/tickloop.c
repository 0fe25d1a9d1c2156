/* tickloop.c: one pass of the server loop over callbacks (rb_tickloop.h). */
#include "rb_tickloop.h"

#include <errno.h>
#include <string.h>

int rb_tickloop_init(rb_tickloop *L, rb_clock *clock, const rb_policy_config *pc,
                     const rb_timing_config *tc, rb_error *err)
{
    memset(L, 0, sizeof *L);
    if (pc->period_ns != tc->period_ns)
        return rb_error_set(err, "loop", 0, 0,
                            "policy period %lld ns and timing period %lld ns differ",
                            (long long)pc->period_ns, (long long)tc->period_ns);
    int64_t now = rb_clock_now(clock);
    if (rb_policy_init(&L->policy, pc, now, err)) return -1;
    if (rb_timing_init(&L->timing, tc, err)) return -1;
    rb_timing_start(&L->timing, now, 0.0);
    L->clock = clock;
    L->slow.first = -1;
    L->dt = (double)pc->period_ns * 1e-9;
    L->wait_input_ns = 100000000;
    return 0;
}

void rb_tickloop_free(rb_tickloop *L)
{
    rb_timing_free(&L->timing);
    memset(L, 0, sizeof *L);
}

int rb_tickloop_once(rb_tickloop *L, const rb_tick_phases *ph)
{
    rb_tick_decision *d = &L->last;
    if (!L->resume) {
        rb_policy_decide(&L->policy, rb_clock_now(L->clock), d);
        L->events = d->events;
        rb_timing_skipped(&L->timing, d->skipped);
    }
    L->resume = 0;
    if (d->action == RB_TICK_WAIT_INPUT) {
        if (ph->wait_input) ph->wait_input(ph->user, &L->policy, L->wait_input_ns);
        return RB_LOOP_WAITED;
    }
    if (d->sleep && rb_clock_sleep_until(L->clock, d->release_ns) == EINTR) {
        L->resume = 1;
        return RB_LOOP_INTERRUPTED;
    }
    if (d->action == RB_TICK_FAULT) return RB_LOOP_FAULT;

    rb_timing_sample s;
    s.release_ns = d->release_ns;
    s.slept = d->sleep;
    s.catchup = d->action == RB_TICK_CATCHUP;
    s.woke_ns = rb_clock_now(L->clock);
    L->step_rc = ph->step ? ph->step(ph->user, d, L->ticks) : 0;
    if (L->step_rc) return RB_LOOP_STEP_FAILED;
    rb_clock_busy(L->clock, rb_slow_tick_extra(&L->slow, L->ticks));
    s.compute_end_ns = rb_clock_now(L->clock);
    if (ph->publish) ph->publish(ph->user, d, L->ticks);
    s.publish_end_ns = rb_clock_now(L->clock);
    L->ticks++;
    s.sim_time = (double)L->ticks * L->dt;
    L->timing_flags = rb_timing_record(&L->timing, &s);
    L->events |= rb_policy_end_tick(&L->policy, d, s.publish_end_ns,
                                    (L->timing_flags & RB_TIMING_OVERRUN) != 0);
    return RB_LOOP_TICKED;
}
