/* server_int.h: the inside of rb_server, shared by the files that make it (private: nothing
 * outside them includes it).
 *
 * server/app by concern (docs/architecture.md): each file owns one sub-struct of rb_server and
 * is the only one to write it, but for the few fields noted below.
 *   rb_server.c       srv_sim: the run, its variants, the tick loop and its phases; open in
 *                     short steps (unwound by rb_server_close), the tick, close, introspection
 *   server_control.c  srv_control: the state machine with its own states and commands
 *                     (srv_state, srv_cmd), translated from and to the LCM constants only at
 *                     the edge (srv_cmd_from_msg, srv_state_to_msg); reset, SET_VARIANT, FAULT
 *   server_publish.c  srv_publish: VEHICLE_STATE, BUSHING_LOADS, TIMING, SIM_STATUS, their
 *                     buffers (sized at open), decimation, the status-event rate
 *   server_receive.c  srv_receive: DRIVER_INPUT and SIM_CONTROL decoded, verified (auth),
 *                     sequence-checked and rate-limited, on the receive thread (rx.c) or in the
 *                     tick; the command ring; the lock
 *   server_prepare.c  srv_prepare: SET_SCENARIO's worker thread and the switch at a tick
 *   server_hooks.c    srv_hooks: the test hooks (rb_server_test.h)
 *   server_config.c   rb_server_config from config/server.yaml and --set
 *   rx.c              the receive thread (rb_rx.h)
 */
#ifndef RB_SERVER_INT_H
#define RB_SERVER_INT_H

#include <pthread.h>
#include <stdatomic.h>

#include "rb_auth.h"
#include "rb_car_road.h"
#include "rb_clock.h"
#include "rb_rx.h"
#include "rb_server.h"
#include "rb_server_test.h"
#include "rb_switch.h"
#include "rb_tickloop.h"
#include "rtbush_bushing_loads_t.h"
#include "rtbush_sim_status_t.h"
#include "rtbush_timing_t.h"
#include "rtbush_vehicle_state_t.h"
#include "rtbush_steering_feedback_t.h"
#include "rtbush_motion_cue_t.h"
#include "rtbush_road_state_t.h"
#include <netinet/in.h>

enum {
    CH_INPUT = 0,
    CH_CONTROL,
    CH_STATE,
    CH_LOADS,
    CH_TIMING,
    CH_STATUS,
    CH_STEER,
    CH_MOTION,
    CH_ROAD,
    CH_COUNT
};

/* The MOTION_CUE packet by UDP (server_motion.c, docs/motion.md): little-endian, this size. */
#define RB_MOTION_PACKET_SIZE    328
#define RB_MOTION_PACKET_VERSION 1
/* Encode m into buf (RB_MOTION_PACKET_SIZE bytes). */
void rb_motion_packet(const rtbush_motion_cue_t *m, uint8_t *buf);

/* ---- server_control.c: the state machine's own vocabulary ---- */
typedef enum srv_state {
    SRV_INIT = 0, /* while opening */
    SRV_READY,    /* waiting for START */
    SRV_RUNNING,
    SRV_PAUSED,
    SRV_FAULT, /* a numeric fault or an overflowing overrun bucket; RESET leaves it */
    SRV_STOPPED
} srv_state;
typedef enum srv_cmd {
    SRV_START = 0,
    SRV_PAUSE,
    SRV_RESUME,
    SRV_RESET,
    SRV_STOP,
    SRV_SET_SCENARIO,
    SRV_SET_VARIANT,
    SRV_SET_ABS,
    SRV_SET_ESC
} srv_cmd;
/* The edge: SIM_CONTROL.command -> srv_cmd (0, or -1 when out of range); srv_state ->
 * SIM_STATUS.state. */
int srv_cmd_from_msg(int command, srv_cmd *out);
int srv_state_to_msg(srv_state st);

typedef struct srv_control {
    srv_state state;
    char message[RB_SERVER_MSG_MAX]; /* the last warning, rejection or note (every file writes
                                        it, under the lock with a receive thread) */
    /* FAULT: its cause, latched from entering FAULT until the state changes (reset, a new
     * scenario, stop): later rejections and ignored commands are appended, never replace it */
    char fault_cause[RB_SERVER_MSG_MAX];
    int faulted; /* entered FAULT at least once (the exit status says so) */
} srv_control;

/* ---- rb_server.c: the run and the loop ---- */
typedef struct srv_sim {
    rb_run run;
    rb_run_opts opts;    /* how the run was opened (SET_SCENARIO opens the same way) */
    rb_variant_set vset; /* the variants SET_VARIANT switches between (server.switch_variants) */
    double *y0;          /* the initial (settled) state, for reset (ny) */
    rb_clock clock;
    rb_tickloop loop;
    rb_tick_phases phases;
    rb_input_held held; /* the last tick's input */
    int64_t tick;       /* ticks since start or reset */
    int64_t period_ns;
    double dt;
    int substeps;
    long stage_saturated; /* the integrator's saturated decisions already reported */
    double fault_drift, fault_trans, fault_rot;
    char model_name[RB_NAME_MAX], variant_name[RB_NAME_MAX]; /* SIM_STATUS's strings */
    int loop_cpu; /* the CPU the loop thread is pinned to at open, -1 none */
} srv_sim;

/* ---- server_publish.c ---- */
typedef struct srv_publish {
    char ch[CH_COUNT][128];    /* channel names, prefix included (receive uses the first two) */
    rtbush_vehicle_state_t vs; /* the last good state */
    rtbush_bushing_loads_t bl;
    rtbush_timing_t tm;
    rtbush_sim_status_t st;
    rtbush_steering_feedback_t sf; /* the steering system's last tick (run.steer.on) */
    int bl_max;                    /* BUSHING_LOADS rows sized for the largest variant */
    double *bl_rows;               /* deformation (6 n), force (3 n), moment (3 n), peak (n) */
    double **bl_ptr;               /* row pointers (3 n) */
    char **bl_names;               /* (n), pointing into the model's joint names */
    uint8_t *buf[CH_COUNT];
    int buf_size[CH_COUNT]; /* (SET_SCENARIO's switch may replace buf[CH_LOADS]) */
    int decim[CH_COUNT];
    int stopped_published;
    int64_t last_reject_count;           /* to notice new input rejections */
    int64_t idle_status_ns;              /* wall time of the last SIM_STATUS while idle */
    int64_t status_ns;                   /* wall time of the last SIM_STATUS */
    int status_pending;                  /* an event SIM_STATUS is owed (srv_status_event) */
    int64_t status_count;                /* SIM_STATUS published since open */
    char pub_message[RB_SERVER_MSG_MAX]; /* what SIM_STATUS.message carries */
    char version[96];                    /* SIM_STATUS.server_version */
    /* MOTION_CUE (server_motion.c) */
    rtbush_motion_cue_t mc;
    int udp, udp_on;                        /* motion.udp's socket, when udp_on */
    struct sockaddr_in udp_to;              /* where the packets go */
    uint8_t udp_pkt[RB_MOTION_PACKET_SIZE]; /* the packet, encoded in place */
    int64_t udp_sent, udp_errors;           /* packets sent, sendto failures */
    /* ROAD_STATE (a scenario on an OpenDRIVE road: run.odr) */
    rtbush_road_state_t rs;
    rb_lane_tracker lt;
} srv_publish;

/* ---- server_receive.c ---- */
enum { CTL_RING = 16, CTL_SENDERS = 16 };
typedef struct srv_ctl_sender {
    uint64_t src; /* rb_rx_source */
    int64_t seq, ok_ns;
} srv_ctl_sender;
typedef struct srv_ctl_cmd {
    srv_cmd command;
    char arg[RB_SERVER_MSG_MAX];
} srv_ctl_cmd;
typedef struct srv_receive {
    lcm_subscription_t *sub[2];
    rb_rx *rx; /* lcm.receive_thread: reception on a thread, NULL: in the tick (memq, lockstep) */
    /* With rx: DRIVER_INPUT is decoded, verified and offered to the input filter on the
     * receiver thread (so that a flood costs the tick nothing per message), under mu; the tick
     * thread holds mu wherever it touches what the receiver does (the filter, the verifier, the
     * message, SIM_STATUS): drain and the input sample, the end of the step, publication, the
     * idle pass. Recursive, priority-inheriting (a real-time tick never waits on a preempted
     * receiver). Unused (never locked) without rx. */
    pthread_mutex_t mu;
    int mu_made;
    rb_input_filter in;
    int input_accepted; /* lockstep: inputs accepted during this wait */
    /* authenticated control (auth.key_file): auth points at auth_v when on, else NULL */
    rb_auth_verifier auth_v, *auth;
    /* SIM_CONTROL */
    int have_ctl_seq;
    int64_t ctl_seq, ctl_ok_ns;
    int64_t ctl_rej[RB_INPUT_NREASON + 1]; /* by rb_input_reason, [NREASON]: other */
    /* with rx: commands checked on the receiver, a single-producer single-consumer ring the
     * tick drains (no allocation, no MAC on the tick) */
    srv_ctl_cmd ctl_q[CTL_RING];
    _Atomic uint64_t ctl_head, ctl_tail;
    int64_t ctl_dropped;
    /* with a key: SIM_CONTROL MAC failures checked per second (a forged flood is dropped
     * unverified beyond it, counted in rate_limited), the same in every mode */
    int64_t verify_window_ns, verify_failures, rate_limited;
    srv_ctl_sender senders[CTL_SENDERS]; /* SIM_CONTROL's sequence per sender */
    int nsenders;
    pthread_t loop_thread;    /* the thread that opened the server (and runs its ticks) */
    int in_tick;              /* the loop thread is in its step phase (rb_server.c sets it) */
    int64_t verified_in_tick; /* MACs checked there while in_tick (rb_server_test.h) */
} srv_receive;

/* ---- server_prepare.c ----
 * SET_SCENARIO is prepared on a worker thread (load, compile, settle, variants: it allocates and
 * may take seconds) while the loop ticks on; the tick thread takes the prepared run at a tick
 * boundary (rb_server_tick's start) by swapping pointers, allocating nothing. Everything below
 * `mu` is shared under it; the worker holds it only to take a request or hand a result over,
 * and the tick thread only ever try-locks it. */
typedef struct srv_prepare {
    pthread_t thread;
    int made;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int quit;
    /* the request (tick thread -> worker) */
    int pending;
    uint64_t gen;                 /* of the newest request; a result of another is discarded */
    char path[RB_SERVER_MSG_MAX]; /* as sent on SIM_CONTROL */
    int ny, nbushing;             /* the running model's shape (its first variant's) */
    int loads_size;               /* the BUSHING_LOADS buffer's size */
    /* the worker's state and result (worker -> tick thread) */
    int busy;
    int done, ok;
    uint64_t done_gen;
    rb_run run;
    rb_variant_set vset;
    int substeps;
    uint8_t *loads_buf; /* NULL: the current BUSHING_LOADS buffer is large enough */
    int loads_buf_size;
    char msg[RB_SERVER_MSG_MAX]; /* what SIM_STATUS says (no file content) */
    /* what the switch replaced, freed by the worker before its next request or at close */
    int retired;
    rb_run old_run;
    rb_variant_set old_vset;
    uint8_t *old_buf;
    _Atomic int cancel; /* set on abandon or close: rb_run_open stops (rb_run_opts.cancel) */
    /* tick thread only */
    int active; /* a request of ours is being prepared */
    int64_t start_ns;
    char active_path[RB_SERVER_MSG_MAX];
} srv_prepare;

/* ---- server_hooks.c (rb_server_test.h) ---- */
typedef struct srv_acct {
    int open;
    int64_t first_ns, segments, elapsed, left, pending, running_ns;
} srv_acct;
typedef struct srv_hooks {
    rb_server_hooks cfg; /* copied at open ("" off) */
    int64_t inject_tick; /* test.inject_nonfinite: loop tick of the NaN, -1 off */
    int inject_entry, injected;
    /* Tick accounting (realtime; test.accounting_report). A running segment goes from entering
     * RUNNING (the schedule re-anchored: its first release is then) to leaving it; elapsed
     * counts the releases due in each segment on CLOCK_MONOTONIC, floor((leave - first) /
     * period) + 1. They are accounted as ticks run + skipped (the timing monitor) + left
     * (releases the loop had taken but did not run: a control command or a fault during the
     * tick, a sleep cut by a stop) + pending (releases due at the leave but not yet taken;
     * -1 for a taken one not yet due). */
    srv_acct acct;
} srv_hooks;

struct rb_server {
    rb_server_config cfg; /* as opened; cfg.scenario follows SET_SCENARIO; cfg.hooks NULL */
    lcm_t *lcm;
    srv_sim sim;
    srv_control ctl;
    srv_publish pub;
    srv_receive recv;
    srv_prepare prep;
    srv_hooks hooks;
};

/* the lock shared with the receive thread (a no-op without one) */
static inline void srv_lock(rb_server *s)
{
    if (s->recv.rx) pthread_mutex_lock(&s->recv.mu);
}
static inline void srv_unlock(rb_server *s)
{
    if (s->recv.rx) pthread_mutex_unlock(&s->recv.mu);
}

/* rb_server.c */
int64_t srv_wd_now(const rb_server *s); /* the watchdog's clock (monotonic, or simulated) */
int srv_compute_substeps(const rb_server_config *c, double dt, const rb_run *run, int *out,
                         rb_error *err);
int srv_choose_substeps(rb_server *s, rb_error *err);
int srv_open_variants_of(const rb_server_config *c, const rb_run_opts *o, rb_run *run,
                         rb_variant_set *vs, rb_error *err);

/* server_control.c */
void srv_set_message(rb_server *s, const char *msg);
/* Enter st and publish SIM_STATUS; nothing when already in st unless always. */
void srv_set_state(rb_server *s, srv_state st, int always);
void srv_command(rb_server *s, srv_cmd cmd, const char *arg); /* one accepted command */
void srv_reset(rb_server *s);       /* the initial state of the configured variant */
void srv_enter_fault(rb_server *s); /* the cause already in the message */

/* server_publish.c */
int srv_publish_open(rb_server *s, rb_error *err); /* sizes every buffer */
void srv_publish_close(rb_server *s);
void srv_publish_status(rb_server *s);
void srv_status_event(rb_server *s); /* a SIM_STATUS owed to an event (rate-limited) */
void srv_status_flush(rb_server *s);
void srv_publish_state(rb_server *s);
void srv_publish_timing(rb_server *s);
void srv_phase_publish(void *user, const rb_tick_decision *dec, int64_t looptick);
void srv_fill_state(rb_server *s, double steer_applied);
void srv_update_peaks(rb_server *s);
void srv_clear_peaks(rb_server *s);
void srv_bind_bushing_rows(rb_server *s);         /* BUSHING_LOADS rows of the run's model */
int srv_motion_open(rb_server *s, rb_error *err); /* the UDP socket of motion.udp */
void srv_motion_close(rb_server *s);
void srv_publish_motion(rb_server *s); /* MOTION_CUE, and the UDP packet */

/* server_receive.c */
int srv_receive_open_auth(rb_server *s, rb_error *err); /* the key, before the settling */
int srv_receive_open(rb_server *s, rb_error *err);      /* the lock, the thread or subscriptions */
void srv_receive_stop(rb_server *s);                    /* the receive thread stops */
void srv_receive_close(rb_server *s);
void srv_drain(rb_server *s); /* the commands (and, in the tick, messages) waiting */
void srv_phase_wait_input(void *user, rb_policy *p, int64_t timeout_ns);

/* server_prepare.c */
int srv_prepare_open(rb_server *s, rb_error *err); /* the worker thread */
void srv_prepare_close(rb_server *s);
void srv_request_scenario(rb_server *s, const char *path);
void srv_prepare_poll(rb_server *s); /* at a tick boundary */

/* server_hooks.c */
int srv_hooks_open(rb_server *s, const rb_server_hooks *h, rb_error *err);
void srv_hooks_close(rb_server *s);                                    /* the accounting report */
void srv_hooks_after_step(rb_server *s, rb_data *d, int64_t looptick); /* NaN injection */
void srv_acct_enter(rb_server *s);
void srv_acct_leave(rb_server *s);
void srv_acct_left(rb_server *s); /* a release taken but not run */

#endif
