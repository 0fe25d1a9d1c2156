/* rb_server_test.h: the server's test hooks, apart from its public interface (rb_server.h).
 *
 * For tests/ and for rtbush-server's `test:` keys (tests/reliability drives the real program with
 * --set test.KEY=VALUE and --slow-tick). A program that does not include this header has no
 * hooks: rb_server_config.hooks stays NULL, and a non-empty test.* key is refused when loaded.
 * The hooks live in server_hooks.c (server/app by concern: docs/architecture.md).
 */
#ifndef RB_SERVER_TEST_H
#define RB_SERVER_TEST_H

#include <stdint.h>

#include "rb_server.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The `test:` section of config/server.yaml (each key documented there). "" is off. */
typedef struct rb_server_hooks {
    char slow_tick[64];                         /* "FIRST:EXTRA_US[:EVERY[:COUNT]]" busy work */
    char inject_nonfinite[64];                  /* "TICK[:ENTRY]": NaN into y[ENTRY] once */
    char accounting_report[RB_SERVER_PATH_MAX]; /* "" none: tick accounting JSON at exit */
} rb_server_hooks;

/* Every hook off. */
void rb_server_hooks_default(rb_server_hooks *h);
/* Their syntax (rb_server_config_check calls it when c->hooks is set). 0, or -1 with err. */
int rb_server_hooks_check(const rb_server_hooks *h, rb_error *err);
/* test.inject_nonfinite "TICK[:ENTRY]" (ENTRY default 0): 0 with *tick, *entry, -1 if bad. */
int rb_server_parse_inject(const char *spec, int64_t *tick, int *entry);

/* Change the fault limits of a running server (the config's faults: keys). */
void rb_server_set_fault_limits(rb_server *s, double drift, double translation, double rotation);
/* 1 when a SET_SCENARIO preparation has ended (loaded or failed) and waits for the next
 * rb_server_tick to take it, else 0 (the switch itself, apart from the preparation). */
int rb_server_prepared(rb_server *s);
/* Signed messages (DRIVER_INPUT, SIM_CONTROL) whose MAC was checked inside the tick's timed
 * phases (step, publish) since open: 0 with the receive thread (udpm://, the receiver checks
 * them) and in lockstep (messages are handled only while the loop waits for its input); the
 * in-process memq:// modes without a receive thread check them in the tick (server_receive.c
 * says why). */
int64_t rb_server_verified_in_tick(const rb_server *s);

#ifdef __cplusplus
}
#endif
#endif
