/* rb_server.h: the real-time server (rtbush-server) as a library: configuration, LCM I/O and
 * the state machine around the LCM-free core of server/rt.
 *
 * A program (or a test) fills an rb_server_config (defaults, config/server.yaml, command-line
 * overrides), opens a server on an lcm_t of its own (udpm://...?ttl=0 in a private namespace,
 * memq:// in tests), and calls rb_server_tick until it returns RB_SERVER_STOPPED. Everything the
 * tick path needs is sized in rb_server_open: encode buffers, bushing-load rows, strings; a tick
 * allocates nothing (the memq:// provider itself copies each published message).
 *
 * States (rtbush_sim_status_t constants): INIT while opening, then READY (waiting for START)
 * or RUNNING (autostart); RUNNING <-> PAUSED (PAUSE, RESUME); FAULT on a numeric fault (step
 * failure, non-finite state, constraint drift or bushing deformation beyond the limits) or an
 * overflowing overrun bucket, with the cause in SIM_STATUS.message and the last good
 * VEHICLE_STATE kept; RESET (from any state but STOPPED) restores the initial state and goes
 * to READY; SET_SCENARIO hands the path to a worker thread that opens another scenario of the
 * same model shape (confined to control.scenario_dirs, regular files within the size limits,
 * settling included) while the loop runs on in its state; the prepared run is taken at a tick
 * boundary (no allocation) and the server goes to READY, or keeps the old one and names the
 * cause (a loader's error as FILE:LINE:COL only: no file content on the bus); one past
 * control.prepare_timeout_s is abandoned;
 * STOP (or the configured duration, or rb_server_stop) -> STOPPED after a final SIM_STATUS.
 * The state machine has its own states and commands (server_int.h); the SIM_STATUS and
 * SIM_CONTROL constants appear only where messages are read and written, and here:
 * rb_server_state returns the SIM_STATUS constant.
 *
 * Made of one file per concern (docs/architecture.md, "server/app by concern"): rb_server.c
 * (open, tick, close), server_control.c (the state machine), server_publish.c,
 * server_receive.c, server_prepare.c (SET_SCENARIO's worker), server_hooks.c (the test hooks,
 * rb_server_test.h), server_config.c, rx.c (the receive thread).
 */
#ifndef RB_SERVER_H
#define RB_SERVER_H

#include <stdint.h>
#include <stdio.h>

#include <lcm/lcm.h>

#include "rb.h"
#include "rb_car.h"
#include "rtbush_vehicle_state_t.h"
#include "rb_input.h"
#include "rb_policy.h"
#include "rb_rtpriv.h"
#include "rb_timing.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RB_SERVER_PATH_MAX 1024
#define RB_SERVER_MSG_MAX  512
#define RB_SERVER_DIRS_MAX 4 /* control.scenario_dirs */

/* Everything config/server.yaml holds (the file documents each key), plus run options. */
typedef struct rb_server_config {
    /* server: */
    int rate_hz;                       /* tick rate (Hz), 1..100000 */
    int substeps;                      /* integrator substeps per tick, 0: auto */
    int stages;                        /* stabilized-table stages, 0: auto */
    int mode;                          /* RB_MODE_* */
    char scenario[RB_SERVER_PATH_MAX]; /* scenario file (as the process sees it) */
    char variant[RB_NAME_MAX];         /* "" = the scenario's */
    char switch_variants[256];         /* SET_VARIANT targets, comma-separated ("" none) */
    double initial_speed_kmh;          /* < 0: the scenario's own */
    double tire_relaxation_m;          /* > 0: every tire relaxed with this length (m,
                                          rb_tire.h); < 0 (null): the vehicle file's */
    double lockstep_wait_s;            /* lockstep: longest wait for an input per pass (s) */
    int autostart;     /* 1: READY -> RUNNING at once (default); 0: wait for START */
    double duration_s; /* > 0: stop after this much simulated time (s) */
    /* lcm: */
    char lcm_url[512];
    char prefix[64];
    char receive_thread[8]; /* "auto" (on in realtime mode unless memq://), "on" or "off" */
    /* publish: (Hz; 0 never) */
    double pub_state_hz, pub_bushing_hz, pub_timing_hz, pub_status_hz;
    double pub_steering_hz; /* STEERING_FEEDBACK (a car with a steering system) */
    double pub_motion_hz;   /* MOTION_CUE (docs/motion.md) */
    double pub_road_hz;     /* ROAD_STATE (a scenario on an OpenDRIVE road, docs/roads.md) */
    /* motion: the motion-cue outputs (MOTION_CUE and the UDP packet of docs/motion.md) */
    double motion_ref[3]; /* cueing reference point, chassis frame from its CoM (m) */
    char motion_udp[128]; /* "HOST:PORT" (IPv4): the MOTION_CUE packet by UDP too; "" off */
    /* timing: (period_ns filled at open) */
    rb_timing_config timing;
    char timing_report[RB_SERVER_PATH_MAX]; /* "" none */
    /* overrun: (period_ns and mode filled at open) */
    rb_policy_config policy;
    int degrade_rate_divisor;
    /* input: */
    rb_input_config input;
    /* faults: */
    double max_constraint_drift;    /* m */
    double max_bushing_translation; /* m */
    double max_bushing_rotation;    /* rad */
    /* auth: (authenticated control, server/auth/rb_auth.h; docs/security.md) */
    char auth_key_file[RB_SERVER_PATH_MAX]; /* "" off (the default) */
    double auth_max_age_s;                  /* signed utime within this of the clock (s) */
    /* realtime: */
    rb_rt_request rt;
    int rx_fifo_priority; /* receive thread's SCHED_FIFO priority when the loop has SCHED_FIFO */
    /* control: (SET_SCENARIO; docs/security.md) */
    char scenario_dirs[RB_SERVER_DIRS_MAX][RB_SERVER_PATH_MAX]; /* where SET_SCENARIO may load */
    int nscenario_dirs;
    int absolute_paths;             /* 1: absolute SET_SCENARIO paths (still inside the dirs) */
    double prepare_timeout_s;       /* a preparation longer than this is abandoned (s) */
    int64_t max_yaml_bytes;         /* largest scenario, vehicle, road file SET_SCENARIO opens */
    int64_t max_csv_bytes;          /* largest input CSV SET_SCENARIO opens */
    double max_failed_verify_per_s; /* with a key: SIM_CONTROL MAC failures checked per s */
    /* test: the hooks (slow tick, NaN injection, accounting) are not part of this interface:
     * NULL (the default) none; rb_server_test.h for tests and rtbush-server's test.* keys. Read
     * by rb_server_config_load/set (test.* keys) and copied by rb_server_open. */
    struct rb_server_hooks *hooks;
} rb_server_config;

/* Whether the server receives LCM on a thread of its own (lcm.receive_thread, rb_rx.h). */
int rb_server_receive_thread(const rb_server_config *c);
/* Every key at its config/server.yaml default; scenario "" (it must be set). */
void rb_server_config_default(rb_server_config *c);
/* Read a config file over c (keys absent from the file keep their value). Relative paths in the
 * file (scenario, report) are resolved against the file's directory. 0, or -1 with err:
 * file:line:col: what is wrong (got X). */
int rb_server_config_load(const char *path, rb_server_config *c, rb_error *err);
/* Set one key as in the file, "section.key" = value (a YAML-like scalar; overrun.policies takes
 * a comma-separated list). 0, or -1 with err (file "<command line>"). */
int rb_server_config_set(rb_server_config *c, const char *dotted_key, const char *value,
                         rb_error *err);
/* Cross-field checks (scenario given, limits positive, ...). 0, or -1 with err. */
int rb_server_config_check(const rb_server_config *c, rb_error *err);
/* The list of keys with a line of help each, for --help. */
void rb_server_config_print_keys(FILE *f);

typedef struct rb_server rb_server;

/* Open the scenario, settle, size every buffer, subscribe on lcm (not owned; its lifetime
 * covers the server's). NULL with err. Publishes the first SIM_STATUS. */
rb_server *rb_server_open(const rb_server_config *c, lcm_t *lcm, rb_error *err);
/* The state-derived fields of a VEHICLE_STATE from a run (all but utime, tick, input_seq), as
 * the server publishes them; tests compare runs through it. */
void rb_server_fill_vehicle_state(const rb_run *r, double steer_applied, rtbush_vehicle_state_t *v);
/* Final SIM_STATUS, timing report, release. Returns 1 when the run entered FAULT or the
 * timing report could not be written, else 0. */
int rb_server_close(rb_server *s);

enum rb_server_pass {
    RB_SERVER_TICKED = 0, /* a tick ran */
    RB_SERVER_IDLE,       /* no tick (READY, PAUSED, FAULT, lockstep waiting, interrupted) */
    RB_SERVER_STOPPED     /* STOPPED: stop calling */
};
/* One pass of the loop: receive, decide, step, publish. RB_SERVER_*. */
int rb_server_tick(rb_server *s);
/* Ask for a clean stop (signal handlers set a flag; the caller calls this outside them). */
void rb_server_stop(rb_server *s, const char *why);

/* "rtbush VERSION (git COMMIT)", from the build (cmake/rb_version.cmake): --version and
 * SIM_STATUS.server_version. */
const char *rb_server_version(void);

/* ---- introspection (tests, the program's summary) ---- */
int rb_server_state(const rb_server *s);           /* RTBUSH_SIM_STATUS_T_* */
const char *rb_server_state_name(int state);       /* "init", "ready", ... */
const char *rb_server_message(const rb_server *s); /* last warning or fault */
/* 1 while a SIM_STATUS is owed to a rejection or an ignored command (it goes out at most
 * 100 ms after the last one), else 0 */
int rb_server_status_owed(const rb_server *s);
int64_t rb_server_statuses(const rb_server *s);           /* SIM_STATUS published since open */
int64_t rb_server_ticks(const rb_server *s);              /* ticks since start or reset */
const rb_input_held *rb_server_input(const rb_server *s); /* the last tick's input */
const rb_input_filter *rb_server_filter(const rb_server *s);
const rb_timing *rb_server_timing(const rb_server *s);
const rb_data *rb_server_data(const rb_server *s);
const rb_model *rb_server_model(const rb_server *s);
int rb_server_substeps(const rb_server *s);
/* With a key: SIM_CONTROL envelopes dropped unchecked past control.max_failed_verify_per_s. */
int64_t rb_server_control_rate_limited(const rb_server *s);
/* Authenticated control: the verifier (its counters by rb_auth_reason), NULL when off. */
const struct rb_auth_verifier *rb_server_auth(const rb_server *s);

#ifdef __cplusplus
}
#endif
#endif
