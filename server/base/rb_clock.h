/* rb_clock.h: the loop's clock (CLOCK_MONOTONIC or a synthetic clock for tests) and the
 * slow-tick test hook.
 *
 * Every time the server loop reads or waits goes through an rb_clock, so a test can run the
 * whole tick sequence on a synthetic clock: reading returns its value, sleeping until t moves
 * it to t (plus an optional fixed wake latency), busy work of length w moves it by w.
 */
#ifndef RB_CLOCK_H
#define RB_CLOCK_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum rb_clock_kind { RB_CLOCK_MONOTONIC = 0, RB_CLOCK_SYNTHETIC };

typedef struct rb_clock {
    int kind;                /* RB_CLOCK_* */
    int64_t now_ns;          /* synthetic: the current time */
    int64_t wake_latency_ns; /* synthetic: added to every sleep that has to wait */
    int64_t sleeps;          /* monotonic: sleeps asked for; synthetic: sleeps that waited */
} rb_clock;

/* CLOCK_MONOTONIC in ns. */
int64_t rb_monotonic_ns(void);
void rb_clock_monotonic(rb_clock *c);
void rb_clock_synthetic(rb_clock *c, int64_t start_ns, int64_t wake_latency_ns);
int64_t rb_clock_now(rb_clock *c);
/* Sleep until the absolute time t_ns (clock_nanosleep, CLOCK_MONOTONIC, TIMER_ABSTIME; returns
 * at once when t_ns has passed). 0, or EINTR when a signal interrupted the sleep (the caller
 * checks its stop flag and sleeps again). */
int rb_clock_sleep_until(rb_clock *c, int64_t t_ns);
/* Busy work of length ns: spins on the clock (monotonic), or advances it (synthetic). */
void rb_clock_busy(rb_clock *c, int64_t ns);

/* Slow-tick test hook: busy work added to chosen ticks (counted in ticks run, from 0):
 * first, first + every, first + 2 every, ... (every = 0: only first), count of them in all
 * (0: no limit). first < 0 or extra_ns <= 0: off. */
typedef struct rb_slow_tick {
    int64_t first;
    int64_t every;
    int64_t count;
    int64_t extra_ns;
} rb_slow_tick;
/* The hook's busy work for tick (ns), 0 for an ordinary tick. */
int64_t rb_slow_tick_extra(const rb_slow_tick *h, int64_t tick);
/* "FIRST:EXTRA_US[:EVERY[:COUNT]]" (the --slow-tick option) -> h. 0, or -1 (h off). */
int rb_slow_tick_parse(const char *spec, rb_slow_tick *h);

#ifdef __cplusplus
}
#endif
#endif
