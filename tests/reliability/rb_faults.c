/* rb_faults.c: the fault-injection cases of tests/reliability/test_faults_netns.sh (issue 7).
 *
 * rb_faults --case nonfinite|stall|sigstop --lcm-url URL --prefix P --server-pid PID
 *           [--inject-tick T] [--policy catchup|skip] [--reset-cmd "SHELL COMMAND"]
 *
 * Drives a running rtbush-server (realtime, 1 kHz) with DRIVER_INPUT at 500 Hz and checks that
 * it reports the case as documented (README, config/server.yaml, rb_server.h), then that it
 * recovers with `reset` (sent by --reset-cmd, e.g. rtbush-monitor --send reset, else by this
 * program) and START: READY with tick 0, then RUNNING with ticks going up and health ok.
 *   nonfinite  (server run with test.inject_nonfinite=T) FAULT with "fault: non-finite state"
 *              in SIM_STATUS.message, TIMING health 2, the last good VEHICLE_STATE (tick T,
 *              finite) published again and no later tick;
 *   stall      inputs stop for 0.6 s with the throttle at 0.5: TIMING health 1 (degraded) within
 *              the watchdog's 0.2 s plus two TIMING periods, the car decelerating (throttle to 0,
 *              brake 0.3) where it accelerated; inputs return: health 0 again within 1 s;
 *   sigstop    SIGSTOP for 0.5 s then SIGCONT: the server goes on RUNNING, VEHICLE_STATE ticks
 *              consecutive across the stop (a late tick is a late tick), and the periods
 *              missed dropped at once, less the catch-up ticks: catchup (N = 3) skips between
 *              floor(stop / period) - N - 2 and the periods until the server ran again (its
 *              first VEHICLE_STATE after SIGCONT) - N; skip the same with N = 0.
 * Exit 0 when every check holds, 1 otherwise (each failure printed), 2 on bad usage.
 */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>

#include "rb_reliability.h"
#include "rb_msgcheck.h"
#include "rtbush_driver_input_t.h"
#include "rtbush_sim_control_t.h"
#include "rtbush_sim_status_t.h"
#include "rtbush_timing_t.h"
#include "rtbush_vehicle_state_t.h"

typedef struct obs {
    lcm_t *lcm;
    char ch_input[96], ch_control[96];
    int64_t in_seq, ctl_seq, next_input;
    double throttle;
    int sending;
    int state;
    char message[512];
    int64_t tick, ticks_out_of_order, states;
    int64_t first_state_after_ns, watch_from_ns; /* first VEHICLE_STATE received after */
    double acc_x, speed;
    int finite;
    int health;
    int64_t skipped, overruns;
    int64_t max_skip_jump; /* largest rise of total_skipped_ticks between two TIMING */
    int saw_fault_health;
} obs;

static int fails;
#define CHECK(cond, ...)                                                                           \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            printf("  FAIL: " __VA_ARGS__);                                                        \
            printf("\n");                                                                          \
            fails++;                                                                               \
        }                                                                                          \
    } while (0)

static void on_state(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    obs *o = u;
    rtbush_vehicle_state_t m;
    if (rtbush_vehicle_state_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
    if (o->states && m.tick != o->tick + 1 && m.tick != o->tick && m.tick != 0)
        o->ticks_out_of_order++;
    o->states++;
    o->tick = m.tick;
    if (o->watch_from_ns && !o->first_state_after_ns && rel_now_ns() >= o->watch_from_ns)
        o->first_state_after_ns = rel_now_ns();
    o->acc_x = m.acceleration[0];
    o->speed = m.speed;
    o->finite = isfinite(m.speed) && isfinite(m.position[0]) && isfinite(m.acceleration[0]);
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    obs *o = u;
    rtbush_sim_status_t m;
    memset(&m, 0, sizeof m);
    if (rtbush_sim_status_t_decode_checked(rb->data, (int)rb->data_size, &m) < 0) return;
    o->state = m.state;
    snprintf(o->message, sizeof o->message, "%s", m.message ? m.message : "");
    rtbush_sim_status_t_decode_cleanup(&m);
}

static void on_timing(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    obs *o = u;
    rtbush_timing_t m;
    if (rtbush_timing_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
    o->health = m.health;
    if (m.health == 2) o->saw_fault_health = 1;
    if (o->skipped >= 0 && m.total_skipped_ticks - o->skipped > o->max_skip_jump)
        o->max_skip_jump = m.total_skipped_ticks - o->skipped;
    o->skipped = m.total_skipped_ticks;
    o->overruns = m.total_tick_overruns;
}

static void send_inputs(obs *o)
{
    int64_t now = rel_now_ns();
    if (!o->sending || now < o->next_input) return;
    o->next_input = now + 2000000;
    rtbush_driver_input_t m = {0};
    m.utime = now / 1000;
    m.seq = ++o->in_seq;
    m.throttle = o->throttle;
    m.gear = 1;
    rtbush_driver_input_t_publish(o->lcm, o->ch_input, &m);
}

/* inputs going and messages handled for secs, or until cond(o) holds; 1 when it did */
static int pump(obs *o, double secs, int (*cond)(const obs *))
{
    int64_t end = rel_now_ns() + (int64_t)(secs * 1e9);
    while (rel_now_ns() < end) {
        if (cond && cond(o)) return 1;
        send_inputs(o);
        lcm_handle_timeout(o->lcm, 1);
    }
    return cond ? cond(o) : 1;
}

static int is_fault(const obs *o)
{
    return o->state == RTBUSH_SIM_STATUS_T_FAULT;
}
static int is_ready(const obs *o)
{
    return o->state == RTBUSH_SIM_STATUS_T_READY;
}
static int is_running(const obs *o)
{
    return o->state == RTBUSH_SIM_STATUS_T_RUNNING;
}
static int is_degraded(const obs *o)
{
    return o->health == 1;
}
static int is_ok(const obs *o)
{
    return o->health == 0;
}

static void control(obs *o, int cmd)
{
    rtbush_sim_control_t m = {0};
    m.utime = rel_now_ns() / 1000;
    /* seq: CLOCK_REALTIME in us, as rtbush-monitor --send, so that both senders' commands
     * increase (the server rejects a seq going backwards within input.restart_gap_s) */
    struct timespec rt;
    clock_gettime(CLOCK_REALTIME, &rt);
    int64_t us = (int64_t)rt.tv_sec * 1000000 + rt.tv_nsec / 1000;
    m.seq = us > o->ctl_seq ? us : o->ctl_seq + 1;
    o->ctl_seq = m.seq;
    m.command = (int8_t)cmd;
    m.argument = (char *)"";
    rtbush_sim_control_t_publish(o->lcm, o->ch_control, &m);
}

/* reset (by the given command or ourselves), READY at tick 0, START, RUNNING and healthy */
static void recover(obs *o, const char *reset_cmd)
{
    if (reset_cmd) {
        int rc = system(reset_cmd);
        CHECK(rc == 0, "reset command \"%s\" exit %d", reset_cmd, rc);
    } else {
        control(o, RTBUSH_SIM_CONTROL_T_RESET);
    }
    CHECK(pump(o, 2, is_ready), "no READY after reset (state %d, \"%s\")", o->state, o->message);
    pump(o, 0.1, NULL);
    CHECK(o->tick == 0, "after reset VEHICLE_STATE tick %lld, expected 0", (long long)o->tick);
    printf("  reset: state %d, \"%s\"\n", o->state, o->message);
    control(o, RTBUSH_SIM_CONTROL_T_START);
    CHECK(pump(o, 2, is_running), "no RUNNING after start (state %d)", o->state);
    o->health = -1;
    pump(o, 1.0, NULL);
    CHECK(o->tick >= 500, "only %lld ticks in the second after start", (long long)o->tick);
    CHECK(o->state == RTBUSH_SIM_STATUS_T_RUNNING && o->health == 0,
          "after the recovery state %d health %d (\"%s\")", o->state, o->health, o->message);
    printf("  recovered: RUNNING, tick %lld, health %d\n", (long long)o->tick, o->health);
}

int main(int argc, char **argv)
{
    const char *url = NULL, *prefix = "", *which = NULL, *reset_cmd = NULL, *policy = "catchup";
    long pid = 0;
    long long inject = -1;
    int catchup_max = 3;
    for (int i = 1; i + 1 < argc; i += 2) {
        const char *a = argv[i], *v = argv[i + 1];
        if (!strcmp(a, "--case"))
            which = v;
        else if (!strcmp(a, "--lcm-url"))
            url = v;
        else if (!strcmp(a, "--prefix"))
            prefix = v;
        else if (!strcmp(a, "--server-pid"))
            pid = atol(v);
        else if (!strcmp(a, "--inject-tick"))
            inject = atoll(v);
        else if (!strcmp(a, "--reset-cmd"))
            reset_cmd = v;
        else if (!strcmp(a, "--policy"))
            policy = v;
        else
            return fprintf(stderr, "rb_faults: unknown option %s\n", a), 2;
    }
    if (!which || !url || pid <= 0) {
        fprintf(stderr, "usage: rb_faults --case nonfinite|stall|sigstop --lcm-url URL --prefix P"
                        " --server-pid PID [--inject-tick T] [--policy catchup|skip]"
                        " [--reset-cmd CMD]\n");
        return 2;
    }
    static obs O;
    obs *o = &O;
    o->state = -1, o->health = -1, o->throttle = 0.05, o->sending = 1, o->skipped = -1;
    o->lcm = lcm_create(url);
    if (!o->lcm) return fprintf(stderr, "rb_faults: cannot open LCM at %s\n", url), 2;
    char ch[3][96];
    snprintf(o->ch_input, sizeof o->ch_input, "%sDRIVER_INPUT", prefix);
    snprintf(o->ch_control, sizeof o->ch_control, "%sSIM_CONTROL", prefix);
    snprintf(ch[0], sizeof ch[0], "%sVEHICLE_STATE", prefix);
    snprintf(ch[1], sizeof ch[1], "%sSIM_STATUS", prefix);
    snprintf(ch[2], sizeof ch[2], "%sTIMING", prefix);
    lcm_subscription_t *sub[3] = {lcm_subscribe(o->lcm, ch[0], on_state, o),
                                  lcm_subscribe(o->lcm, ch[1], on_status, o),
                                  lcm_subscribe(o->lcm, ch[2], on_timing, o)};
    for (int i = 0; i < 3; i++)
        lcm_subscription_set_queue_capacity(sub[i], 10000);
    if (!pump(o, 5, is_running)) {
        fprintf(stderr, "rb_faults: the server is not RUNNING after 5 s (state %d)\n", o->state);
        return 2;
    }
    printf("case %s:\n", which);
    if (!strcmp(which, "nonfinite")) {
        CHECK(inject > 0, "--inject-tick T > 0 needed");
        CHECK(pump(o, 5 + inject * 1e-3, is_fault), "no FAULT (state %d)", o->state);
        pump(o, 0.3, NULL);
        printf("  SIM_STATUS: state %d, \"%s\"; TIMING health %d; last VEHICLE_STATE tick %lld\n",
               o->state, o->message, o->health, (long long)o->tick);
        CHECK(strstr(o->message, "fault: non-finite state (entry 0)") != NULL,
              "SIM_STATUS.message \"%s\" does not name the non-finite state", o->message);
        CHECK(o->saw_fault_health, "TIMING never reported health 2 (fault)");
        CHECK(o->tick == inject, "last VEHICLE_STATE tick %lld, expected the last good one %lld",
              (long long)o->tick, inject);
        CHECK(o->finite, "the last VEHICLE_STATE published is not finite");
        int64_t t = o->tick;
        pump(o, 0.5, NULL);
        CHECK(o->tick == t && o->state == RTBUSH_SIM_STATUS_T_FAULT,
              "the server stepped on after the fault (tick %lld, state %d)", (long long)o->tick,
              o->state);
    } else if (!strcmp(which, "stall")) {
        o->throttle = 0.5;
        pump(o, 1.0, NULL);
        double acc_driving = o->acc_x;
        CHECK(o->health == 0, "health %d while driving", o->health);
        o->sending = 0;
        int64_t t0 = rel_now_ns();
        int deg = pump(o, 0.6, is_degraded);
        double t_deg = (double)(rel_now_ns() - t0) * 1e-9;
        pump(o, 0.6 - t_deg, NULL);
        double acc_stalled = o->acc_x;
        printf("  inputs stopped: health 1 after %.3f s; chassis acceleration x %.2f m/s^2 driving"
               " (throttle 0.5), %.2f m/s^2 at the end of the stall\n",
               t_deg, acc_driving, acc_stalled);
        CHECK(deg && t_deg <= 0.2 + 0.25, "no degraded health within 0.45 s of the stall");
        CHECK(acc_driving > 0 && acc_stalled < acc_driving - 1.0,
              "the car did not brake when the inputs stopped (%.2f -> %.2f m/s^2)", acc_driving,
              acc_stalled);
        CHECK(o->state == RTBUSH_SIM_STATUS_T_RUNNING, "state %d during the stall", o->state);
        o->sending = 1, o->next_input = 0, o->throttle = 0.05;
        t0 = rel_now_ns();
        int ok = pump(o, 1.0, is_ok);
        printf("  inputs back: health 0 after %.3f s\n", (double)(rel_now_ns() - t0) * 1e-9);
        CHECK(ok, "health %d 1 s after the inputs returned", o->health);
    } else if (!strcmp(which, "sigstop")) {
        int64_t ov_pre = o->overruns;
        pump(o, 1.0, NULL);
        ov_pre = o->overruns - ov_pre; /* overruns in the second before the stop */
        int64_t ooo0 = o->ticks_out_of_order, tick0 = o->tick;
        o->max_skip_jump = 0;
        int64_t t0 = rel_now_ns();
        kill((pid_t)pid, SIGSTOP);
        rel_sleep_until(t0 + 500000000);
        int64_t t1 = rel_now_ns();
        o->watch_from_ns = t1;
        kill((pid_t)pid, SIGCONT);
        double stop_s = (double)(t1 - t0) * 1e-9;
        pump(o, 1.0, NULL);
        /* the skip of the stop is one decision: with TIMING at every tick (the script sets
         * publish.TIMING = 1000) it is the largest rise between two TIMING, apart from the
         * few ticks this busy machine drops on its own now and then */
        int64_t missed = (int64_t)(stop_s * 1000), dsk = o->max_skip_jump;
        /* the server runs again some time after SIGCONT (a busy machine schedules it late):
         * the first VEHICLE_STATE after SIGCONT bounds the periods it really missed */
        int64_t missed_max = (o->first_state_after_ns - t0) / 1000000 + 1;
        int cu = !strcmp(policy, "skip") ? 0 : catchup_max;
        /* +-2: the schedule's phase against the signals (the last tick before the stop ran
         * up to a period before it, the first after it up to a period before its state) */
        int64_t expect = missed - cu, lo = missed - cu - 2, hi = missed_max - cu + 2;
        /* A server that already overran before the stop (a sanitizer build runs slower than
         * real time) is behind by the catch-up allowance cu when its policy trims the lag,
         * plus the period its running tick lets pass: the skip is then missed + lag - cu with
         * lag in 0..cu + 1 */
        if (ov_pre > 0) {
            hi += cu + 1;
            printf("  %lld overruns in the second before the stop: the server may have been up to "
                   "%d periods behind, skip bound raised by that\n",
                   (long long)ov_pre, cu + 1);
        }
        printf("  stopped %.4f s (%lld periods, running again within %lld): skipped at once %lld"
               " (policy %s: about %lld), "
               "overruns %lld in all, state %d, health %d, ticks %lld -> %lld\n",
               stop_s, (long long)missed, (long long)missed_max, (long long)dsk, policy,
               (long long)expect, (long long)o->overruns, o->state, o->health, (long long)tick0,
               (long long)o->tick);
        CHECK(o->state == RTBUSH_SIM_STATUS_T_RUNNING, "state %d after SIGCONT", o->state);
        CHECK(dsk >= lo && dsk <= hi, "skipped %lld, expected %lld..%lld", (long long)dsk,
              (long long)lo, (long long)hi);
        CHECK(o->ticks_out_of_order == ooo0, "VEHICLE_STATE ticks not consecutive across the stop");
        CHECK(o->tick - tick0 >= 1000 - missed - 100, "the server did not go on after SIGCONT");
    } else {
        return fprintf(stderr, "rb_faults: unknown case %s\n", which), 2;
    }
    recover(o, reset_cmd);
    control(o, RTBUSH_SIM_CONTROL_T_STOP);
    pump(o, 1.0, NULL);
    for (int i = 0; i < 3; i++)
        lcm_unsubscribe(o->lcm, sub[i]);
    lcm_destroy(o->lcm);
    printf("case %s: %s\n", which, fails ? "FAIL" : "ok");
    return fails ? 1 : 0;
}
