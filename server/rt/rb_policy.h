/* rb_policy.h: loop modes and overrun policies, as a pure decision function (no clock reads).
 *
 * The schedule: tick i is released at t0 + i period (absolute, CLOCK_MONOTONIC). Before each
 * tick the loop asks rb_policy_decide(now) what to do; after it, it reports the tick's end and
 * whether the timing monitor saw an overrun (work over the budget) with rb_policy_end_tick.
 * The simulated step is fixed (one period per tick run); the policies only choose which
 * releases run, so a late tick is a late tick and a skipped release is simulated time lost
 * against the wall clock (a real-time factor below 1), never a longer step.
 *
 * Modes (rb_policy_config.mode):
 *   realtime  the loop sleeps until each release (clock_nanosleep TIMER_ABSTIME);
 *   asfast    no schedule: every tick runs at once (release = now), never late;
 *   lockstep  one tick per input event (rb_policy_input_event): with none pending the decision
 *             is WAIT_INPUT and the loop blocks on its input source. The receiver must hand the
 *             filter one input per tick, so equal inputs give equal runs.
 *
 * Late releases (realtime): a release is "missed" when a whole period has passed since it
 * without its tick starting, i.e. now >= release + period. With late = ...
 *   WARN     every missed release still runs, back to back (CATCHUP ticks), none dropped;
 *   CATCHUP  at most catchup_max (N, default 3) CATCHUP ticks in a row; after them the missed
 *            releases left are dropped (SKIP, counted) and the newest passed one runs at once;
 *   SKIP     every missed release is dropped at once and the newest passed one runs.
 * A tick started after its release but less than a period late runs at once (event LATE).
 * On top, optional responses to overruns:
 *   degrade  each overrun raises the degrade level (max degrade_max_level, default 2): level 1
 *            lowers the publication rates (rb_publish_due), level 2 also drops the bushing
 *            loads; after degrade_quiet_ns without an overrun the level steps down by one;
 *   fault    a leaky bucket: each overrun adds 1, one leaks out per fault_leak_ns (of tick-end
 *            time); when it holds more than fault_capacity the policy faults: every decision
 *            is FAULT (no stepping; the loop keeps the last state and paces itself on the
 *            schedule) until rb_policy_reset_fault.
 * Default: catchup (N = 3), no degrade, no fault; every late, catch-up and skip is an event
 * for the loop to count and publish (warnings).
 */
#ifndef RB_POLICY_H
#define RB_POLICY_H

#include <stdint.h>

#include "rb_base.h"

#ifdef __cplusplus
extern "C" {
#endif

enum rb_loop_mode { RB_MODE_REALTIME = 0, RB_MODE_ASFAST, RB_MODE_LOCKSTEP };
enum rb_late_policy { RB_LATE_WARN = 0, RB_LATE_CATCHUP, RB_LATE_SKIP };

typedef struct rb_policy_config {
    int mode;                 /* RB_MODE_* (default realtime) */
    int64_t period_ns;        /* tick period (ns) */
    int late;                 /* RB_LATE_* (default catchup) */
    int catchup_max;          /* N: catch-up ticks in a row before skipping (default 3) */
    int degrade;              /* 1: shed optional work on overruns (default 0) */
    int degrade_max_level;    /* 1 or 2 (default 2) */
    int64_t degrade_quiet_ns; /* recover one level after this long without an overrun (1 s) */
    int fault;                /* 1: fault when the overrun bucket overflows (default 0) */
    int fault_capacity;       /* overruns the bucket holds (default 20) */
    int64_t fault_leak_ns;    /* one overrun leaks out per this interval (default 100 ms) */
} rb_policy_config;
rb_policy_config rb_policy_config_default(int64_t period_ns);
/* Apply one named policy of the configuration's list: "warn", "catchup", "skip" set late;
 * "degrade" and "fault" switch their response on. 0, or -1 for an unknown name. */
int rb_policy_config_add(rb_policy_config *c, const char *name);
/* "realtime", "asfast", "lockstep" -> RB_MODE_*, or -1. */
int rb_loop_mode_from_name(const char *name);
const char *rb_loop_mode_name(int mode);
int rb_policy_config_check(const rb_policy_config *c, rb_error *err);

enum rb_tick_action {
    RB_TICK_RUN = 0,    /* run the tick (realtime: after sleeping until release_ns) */
    RB_TICK_CATCHUP,    /* run a missed release at once */
    RB_TICK_WAIT_INPUT, /* lockstep: no input event yet; wait for one, then decide again */
    RB_TICK_FAULT       /* do not step (the overrun bucket overflowed) */
};
/* events (bits) of a decision or a tick end */
enum {
    RB_EV_LATE = 1,          /* the tick starts after its release (less than a period) */
    RB_EV_CATCHUP = 2,       /* a catch-up tick */
    RB_EV_SKIP = 4,          /* releases dropped before this tick */
    RB_EV_DEGRADE_UP = 8,    /* degrade level raised */
    RB_EV_DEGRADE_DOWN = 16, /* degrade level lowered */
    RB_EV_FAULT = 32         /* the overrun bucket overflowed */
};

typedef struct rb_tick_decision {
    int action;         /* RB_TICK_* */
    int64_t index;      /* schedule index of the release served */
    int64_t release_ns; /* its release (asfast, lockstep: now) */
    int sleep;          /* 1: release_ns is in the future, sleep until it */
    int64_t skipped;    /* releases dropped just before this one */
    int degrade_level;  /* 0: everything; 1: lower publication rates; 2: also no bushing loads */
    unsigned events;    /* RB_EV_* */
} rb_tick_decision;

typedef struct rb_policy_counts {
    int64_t decisions; /* ticks decided to run (RUN or CATCHUP) */
    int64_t late;      /* started late (less than a period) */
    int64_t catchups;  /* catch-up ticks */
    int64_t skipped;   /* releases dropped */
    int64_t overruns;  /* overruns reported by rb_policy_end_tick */
    int64_t degrade_ups, degrade_downs;
    int64_t faults; /* bucket overflows */
} rb_policy_counts;

typedef struct rb_policy {
    rb_policy_config cfg;
    int64_t t0_ns;          /* release of index 0 */
    int64_t next;           /* index of the next release to serve */
    int64_t streak;         /* catch-up ticks in a row */
    int64_t inputs_pending; /* lockstep input events not yet used */
    int degrade_level;
    int64_t degrade_mark_ns; /* last overrun or level change */
    int64_t bucket;          /* overruns in the leaky bucket */
    int64_t leak_mark_ns;    /* bucket leaked up to here */
    int faulted;
    rb_policy_counts n;
} rb_policy;

/* First release at t0_ns. 0, or -1 with err. */
int rb_policy_init(rb_policy *p, const rb_policy_config *cfg, int64_t t0_ns, rb_error *err);
/* What the loop does next, at time now_ns. Updates the schedule (the release is consumed). */
void rb_policy_decide(rb_policy *p, int64_t now_ns, rb_tick_decision *d);
/* A tick decided by d ended at end_ns; overrun: the timing monitor's verdict. Returns the events
 * (RB_EV_DEGRADE_*, RB_EV_FAULT). */
unsigned rb_policy_end_tick(rb_policy *p, const rb_tick_decision *d, int64_t end_ns, int overrun);
/* Lockstep: an input arrived (one tick each). */
void rb_policy_input_event(rb_policy *p);
/* Leave the fault (SIM_CONTROL reset): empty bucket, level 0, the schedule re-anchored so the
 * next release is now_ns. */
void rb_policy_reset_fault(rb_policy *p, int64_t now_ns);

/* Publication decimation: a channel of channel_hz on a loop of tick_hz publishes every k-th
 * tick, k = max(1, round(tick_hz / channel_hz)); 0 when channel_hz <= 0 (never). */
int rb_publish_decimation(double tick_hz, double channel_hz);
/* Whether a channel of decimation decim publishes on tick (ticks run, from 0) at degrade level
 * level: at level >= 1 the decimation is multiplied by factor (>= 1); a channel with
 * drop_level > 0 is not published at all at level >= drop_level (bushing loads: 2). */
int rb_publish_due(int64_t tick, int decim, int level, int factor, int drop_level);

#ifdef __cplusplus
}
#endif
#endif
