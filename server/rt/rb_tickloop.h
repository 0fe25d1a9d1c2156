/* rb_tickloop.h: one pass of the server loop, LCM-free: decide (policy), wait (clock), run the
 * tick's phases through callbacks, account the time (timing monitor), report to the policy.
 *
 * Per tick, in order: rb_policy_decide; skipped releases to the monitor; realtime: sleep until
 * the release; step (receive, validate and apply the input, advance the model); the slow-tick
 * hook's busy work; publish; rb_timing_record; rb_policy_end_tick with the monitor's overrun
 * verdict. The simulated time after tick k is (k + 1) period: the step never depends on the
 * wall clock. No allocation after rb_tickloop_init.
 */
#ifndef RB_TICKLOOP_H
#define RB_TICKLOOP_H

#include "rb_clock.h"
#include "rb_policy.h"
#include "rb_timing.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct rb_tick_phases {
    void *user;
    /* Receive, validate and apply the input, advance the model by one tick (ticks run before
     * this one: tick). 0, or a fault code (> 0): the tick stops unpublished and unaccounted. */
    int (*step)(void *user, const rb_tick_decision *d, int64_t tick);
    /* Publish what is due; d->degrade_level says what to shed. May be NULL. */
    void (*publish)(void *user, const rb_tick_decision *d, int64_t tick);
    /* Lockstep: wait up to timeout_ns for inputs, calling rb_policy_input_event(p) for each one
     * accepted. May be NULL (returns at once). */
    void (*wait_input)(void *user, rb_policy *p, int64_t timeout_ns);
} rb_tick_phases;

enum rb_loop_result {
    RB_LOOP_TICKED = 0,  /* a tick ran */
    RB_LOOP_WAITED,      /* lockstep: waited for an input, no tick */
    RB_LOOP_FAULT,       /* the policy faulted: no tick. realtime: paced on the schedule (one
                          * period per pass); asfast, lockstep: at once, the caller waits on its
                          * control channel for a reset */
    RB_LOOP_INTERRUPTED, /* a signal interrupted the sleep; the next pass resumes the same tick */
    RB_LOOP_STEP_FAILED  /* the step phase returned a fault code (rb_tickloop.step_rc) */
};

typedef struct rb_tickloop {
    rb_clock *clock; /* not owned */
    rb_policy policy;
    rb_timing timing;
    rb_slow_tick slow;     /* off after init */
    double dt;             /* simulated step per tick (s): the period */
    int64_t ticks;         /* ticks run */
    int64_t wait_input_ns; /* lockstep: longest wait per pass (default 100 ms) */
    rb_tick_decision last; /* the last decision */
    unsigned events;       /* RB_EV_* of the last pass (decision and tick end) */
    unsigned timing_flags; /* RB_TIMING_* of the last tick */
    int step_rc;           /* the last step phase's result */
    int resume;            /* 1: last was interrupted while sleeping and is still to run */
} rb_tickloop;

/* The policy's and the monitor's periods must agree. Starts the schedule and the monitor at
 * the clock's current time. 0, or -1 with err. */
int rb_tickloop_init(rb_tickloop *L, rb_clock *clock, const rb_policy_config *pc,
                     const rb_timing_config *tc, rb_error *err);
void rb_tickloop_free(rb_tickloop *L);
/* One pass; returns RB_LOOP_*. */
int rb_tickloop_once(rb_tickloop *L, const rb_tick_phases *ph);

#ifdef __cplusplus
}
#endif
#endif
