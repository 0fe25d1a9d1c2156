/* rb_soak.c: the soak load of tests/reliability/test_soak_netns.sh (issue 7, load and faults).
 *
 * rb_soak --lcm-url URL --prefix P --server-pid PID [--seconds S] [--seed N]
 *         [--max-rss-growth-kb K]
 *
 * For S seconds (default 60): random but valid DRIVER_INPUT at 500 Hz (steering a random walk
 * within +-0.5 rad, pedals within 0..0.3, gear 1 or now and then neutral: a driving envelope the
 * car holds at 90 km/h, so that any FAULT is a server problem, not a rolled car), with now and
 * then a 0.3 s gap (the watchdog trips: health degraded, which is explained), and every 1..4 s a
 * random SIM_CONTROL command: pause (resume 0.1..1.5 s later), reset (start 0.1..0.5 s later),
 * or a resume / start that the state ignores. STOP at the end only.
 *
 * Judged (exit 1 when one fails, 2 on bad usage or no server):
 *   - no FAULT (SIM_STATUS state, TIMING health 2); each is printed with the server's message;
 *   - the server follows the commands: every pause seen as PAUSED, every reset as READY, and
 *     VEHICLE_STATE ticks never go back within a running stretch (a reset starts again at 0),
 *     and ticks missing at this end are no more than the datagrams the kernel dropped at this
 *     program's sockets (the server publishes every tick);
 *     a state that never answers a command within 2 s is a failure;
 *   - VmRSS, sampled every second, at the end at most K kB (default 512) above its value after
 *     the first 5 s: 60 s of 1 kHz ticks with a leak of 8 bytes per tick would pass 470 kB, a
 *     leak per command or per input shows likewise, page-level allocator noise stays below.
 * Tick accounting (ticks run + skipped = elapsed periods) is judged by the test script from the
 * server's reports at exit.
 */
#include <math.h>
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

typedef struct soak {
    lcm_t *lcm;
    char ch_input[96], ch_control[96];
    uint64_t rng;
    int64_t ctl_seq, in_seq;
    int state;         /* last SIM_STATUS state, -1 none */
    int64_t last_tick; /* last VEHICLE_STATE tick */
    int64_t states;    /* VEHICLE_STATE received */
    int64_t backwards; /* ticks below the last one but 0 (a reset): out of order */
    int64_t gaps;      /* ticks missing between two received (datagrams lost on the way) */
    int64_t faults, degraded_timing, status_msgs, timing_msgs;
    int64_t nonfinite_states;
    char fault_msg[256], last_msg[256];
    /* the input stream */
    int64_t next_input, gap_until, n_inputs;
    double steer;
    int gear;
} soak;

static void on_state(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    soak *s = u;
    rtbush_vehicle_state_t m;
    if (rtbush_vehicle_state_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
    s->states++;
    if (!isfinite(m.speed) || !isfinite(m.position[0]) || !isfinite(m.position[2]))
        s->nonfinite_states++;
    /* within a running stretch the tick goes up by one; a reset republishes tick 0, and a
     * pause/resume or start republishes the last state (the same tick) */
    if (s->last_tick >= 0 && m.tick < s->last_tick && m.tick != 0) s->backwards++;
    if (s->last_tick >= 0 && m.tick > s->last_tick + 1) s->gaps += m.tick - s->last_tick - 1;
    s->last_tick = m.tick;
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    soak *s = u;
    rtbush_sim_status_t m;
    memset(&m, 0, sizeof m);
    if (rtbush_sim_status_t_decode_checked(rb->data, (int)rb->data_size, &m) < 0) return;
    s->status_msgs++;
    if (m.state == RTBUSH_SIM_STATUS_T_FAULT && s->state != RTBUSH_SIM_STATUS_T_FAULT) {
        s->faults++;
        snprintf(s->fault_msg, sizeof s->fault_msg, "%s", m.message ? m.message : "");
        fprintf(stderr, "rb_soak: FAULT: %s\n", s->fault_msg);
    }
    s->state = m.state;
    snprintf(s->last_msg, sizeof s->last_msg, "%s", m.message ? m.message : "");
    rtbush_sim_status_t_decode_cleanup(&m);
}

static void on_timing(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    soak *s = u;
    rtbush_timing_t m;
    if (rtbush_timing_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
    s->timing_msgs++;
    if (m.health == 1) s->degraded_timing++;
    if (m.health == 2) s->faults++;
}

static void control(soak *s, int cmd)
{
    rtbush_sim_control_t m = {0};
    m.utime = rel_now_ns() / 1000;
    m.seq = ++s->ctl_seq;
    m.command = (int8_t)cmd;
    m.argument = (char *)"";
    rtbush_sim_control_t_publish(s->lcm, s->ch_control, &m);
}

/* the inputs due now at 500 Hz (none during a stall) */
static void send_inputs(soak *s)
{
    int64_t now = rel_now_ns();
    if (now < s->next_input) return;
    s->next_input = now + 2000000;
    if (now < s->gap_until) return;
    s->steer += 0.02 * (rel_uniform(&s->rng) - 0.5);
    s->steer = fmax(-0.5, fmin(0.5, s->steer));
    if (rel_uniform(&s->rng) < 0.001) s->gear = s->gear ? 0 : 1;
    rtbush_driver_input_t m = {0};
    m.utime = now / 1000;
    m.seq = ++s->in_seq;
    m.steering_wheel_angle = s->steer;
    m.throttle = 0.3 * rel_uniform(&s->rng);
    m.brake = rel_uniform(&s->rng) < 0.1 ? 0.3 * rel_uniform(&s->rng) : 0.0;
    m.gear = (int8_t)s->gear;
    rtbush_driver_input_t_publish(s->lcm, s->ch_input, &m);
    s->n_inputs++;
}

/* keep the inputs going and handle messages until t_ns, or until the state is reached
 * (state >= 0); 0 when it was */
static int pump(soak *s, int64_t t_ns, int state)
{
    while (rel_now_ns() < t_ns && (state < 0 || s->state != state)) {
        send_inputs(s);
        lcm_handle_timeout(s->lcm, 1);
    }
    return state < 0 || s->state == state ? 0 : -1;
}
static void pump_until(soak *s, int64_t t_ns)
{
    pump(s, t_ns, -1);
}
/* wait up to 2 s for the state; 0 when reached */
static int await_state(soak *s, int state)
{
    return pump(s, rel_now_ns() + 2000000000, state);
}

int main(int argc, char **argv)
{
    const char *url = NULL, *prefix = "";
    double seconds = 60;
    long pid = 0, max_growth = 512;
    static soak S;
    soak *s = &S;
    s->rng = 0x853c49e6748fea9bULL;
    s->state = -1, s->last_tick = -1;
    s->ctl_seq = rel_now_ns() / 1000; /* above anything sent before to this server */
    for (int i = 1; i + 1 < argc; i += 2) {
        const char *a = argv[i], *v = argv[i + 1];
        if (!strcmp(a, "--lcm-url"))
            url = v;
        else if (!strcmp(a, "--prefix"))
            prefix = v;
        else if (!strcmp(a, "--server-pid"))
            pid = atol(v);
        else if (!strcmp(a, "--seconds"))
            seconds = atof(v);
        else if (!strcmp(a, "--seed"))
            s->rng ^= strtoull(v, NULL, 0) * 0x2545F4914F6CDD1DULL;
        else if (!strcmp(a, "--max-rss-growth-kb"))
            max_growth = atol(v);
        else {
            fprintf(stderr, "rb_soak: unknown option %s\n", a);
            return 2;
        }
    }
    if (!url || pid <= 0 || !(seconds > 5)) {
        fprintf(stderr, "usage: rb_soak --lcm-url URL --prefix P --server-pid PID [--seconds S > 5]"
                        " [--seed N] [--max-rss-growth-kb K]\n");
        return 2;
    }
    s->lcm = lcm_create(url);
    if (!s->lcm) return fprintf(stderr, "rb_soak: cannot open LCM at %s\n", url), 2;
    char ch[3][96];
    snprintf(s->ch_input, sizeof s->ch_input, "%sDRIVER_INPUT", prefix);
    snprintf(s->ch_control, sizeof s->ch_control, "%sSIM_CONTROL", prefix);
    snprintf(ch[0], sizeof ch[0], "%sVEHICLE_STATE", prefix);
    snprintf(ch[1], sizeof ch[1], "%sSIM_STATUS", prefix);
    snprintf(ch[2], sizeof ch[2], "%sTIMING", prefix);
    lcm_subscription_t *sub[3] = {lcm_subscribe(s->lcm, ch[0], on_state, s),
                                  lcm_subscribe(s->lcm, ch[1], on_status, s),
                                  lcm_subscribe(s->lcm, ch[2], on_timing, s)};
    for (int i = 0; i < 3; i++)
        lcm_subscription_set_queue_capacity(sub[i], 10000);
    int64_t give_up = rel_now_ns() + 5000000000;
    while (s->state != RTBUSH_SIM_STATUS_T_RUNNING && rel_now_ns() < give_up)
        lcm_handle_timeout(s->lcm, 50);
    if (s->state != RTBUSH_SIM_STATUS_T_RUNNING) {
        fprintf(stderr, "rb_soak: the server is not RUNNING after 5 s (state %d)\n", s->state);
        return 2;
    }
    long long drops0 = rel_socket_drops((long)getpid());
    int64_t t0 = rel_now_ns(), end = t0 + (int64_t)(seconds * 1e9);
    int64_t next_input = t0, next_cmd = t0 + 1000000000, next_rss = t0;
    s->next_input = t0, s->gear = 1;
    int64_t warm_at = t0 + 5000000000;
    long rss_start = rel_rss_kb(pid), rss_warm = -1, rss_end = -1, rss_max = rss_start;
    int64_t n_pause = 0, n_reset = 0, n_ignored = 0, n_gaps = 0, unanswered = 0;
    while (rel_now_ns() < end) {
        int64_t now = rel_now_ns();
        if (now >= next_rss) {
            long r = rel_rss_kb(pid);
            if (r < 0) {
                fprintf(stderr, "rb_soak: the server (pid %ld) is gone\n", pid);
                return 1;
            }
            if (r > rss_max) rss_max = r;
            if (rss_warm < 0 && now >= warm_at) rss_warm = r;
            rss_end = r;
            next_rss += 1000000000;
        }
        send_inputs(s);
        next_input = s->next_input;
        if (now >= next_cmd && now + 3000000000LL < end) {
            double u = rel_uniform(&s->rng);
            if (u < 0.35) { /* pause, then resume */
                control(s, RTBUSH_SIM_CONTROL_T_PAUSE);
                n_pause++;
                if (await_state(s, RTBUSH_SIM_STATUS_T_PAUSED)) unanswered++;
                pump_until(s, rel_now_ns() + (int64_t)((0.1 + 1.4 * rel_uniform(&s->rng)) * 1e9));
                control(s, RTBUSH_SIM_CONTROL_T_RESUME);
                if (await_state(s, RTBUSH_SIM_STATUS_T_RUNNING)) unanswered++;
            } else if (u < 0.65) { /* reset, then start */
                control(s, RTBUSH_SIM_CONTROL_T_RESET);
                n_reset++;
                if (await_state(s, RTBUSH_SIM_STATUS_T_READY)) unanswered++;
                pump_until(s, rel_now_ns() + (int64_t)((0.1 + 0.4 * rel_uniform(&s->rng)) * 1e9));
                s->steer = 0;
                control(s, RTBUSH_SIM_CONTROL_T_START);
                if (await_state(s, RTBUSH_SIM_STATUS_T_RUNNING)) unanswered++;
            } else if (u < 0.85) { /* a command the state ignores (the server says so) */
                control(s, rel_uniform(&s->rng) < 0.5 ? RTBUSH_SIM_CONTROL_T_RESUME
                                                      : RTBUSH_SIM_CONTROL_T_START);
                n_ignored++;
            } else { /* a stall of the input source: the watchdog trips */
                s->gap_until = now + 300000000;
                n_gaps++;
            }
            next_cmd = rel_now_ns() + (int64_t)((1.0 + 3.0 * rel_uniform(&s->rng)) * 1e9);
        }
        int64_t wake = next_input < next_cmd ? next_input : next_cmd;
        if (wake > rel_now_ns()) {
            int64_t left = wake - rel_now_ns();
            lcm_handle_timeout(s->lcm, (int)(left / 1000000));
        }
        for (int i = 0; i < 64; i++)
            if (lcm_handle_timeout(s->lcm, 0) <= 0) break;
    }
    control(s, RTBUSH_SIM_CONTROL_T_STOP);
    int stopped = await_state(s, RTBUSH_SIM_STATUS_T_STOPPED) == 0;
    if (rss_warm < 0) rss_warm = rss_start;
    long long drops = rel_socket_drops((long)getpid()) - drops0;

    int fails = 0;
    printf("soak: %.0f s, %lld inputs (%lld stalls of 0.3 s), commands: %lld pause/resume, %lld "
           "reset/start, %lld ignored ones\n",
           seconds, (long long)s->n_inputs, (long long)n_gaps, (long long)n_pause,
           (long long)n_reset, (long long)n_ignored);
    printf("  received: %lld VEHICLE_STATE, %lld SIM_STATUS, %lld TIMING (%lld degraded: the "
           "stalls' watchdog)\n",
           (long long)s->states, (long long)s->status_msgs, (long long)s->timing_msgs,
           (long long)s->degraded_timing);
    printf("  VmRSS: %ld kB at the start, %ld kB after 5 s, %ld kB at the end (max %ld): growth "
           "%+ld kB (limit %ld)\n",
           rss_start, rss_warm, rss_end, rss_max, rss_end - rss_warm, max_growth);
    if (rss_end - rss_warm > max_growth) printf("  FAIL: VmRSS grew\n"), fails++;
    if (s->faults)
        printf("  FAIL: %lld fault(s): %s\n", (long long)s->faults, s->fault_msg), fails++;
    if (s->nonfinite_states)
        printf("  FAIL: %lld non-finite VEHICLE_STATE\n", (long long)s->nonfinite_states), fails++;
    /* the server publishes every tick: a gap is a datagram lost on the way to this program,
     * so no more than the kernel dropped at its own sockets (its LCM queues hold 10000) */
    printf("  VEHICLE_STATE ticks: %lld out of order, %lld missing; %lld datagrams dropped by the "
           "kernel at this program's sockets\n",
           (long long)s->backwards, (long long)s->gaps, drops);
    if (s->backwards)
        printf("  FAIL: %lld VEHICLE_STATE ticks out of order\n", (long long)s->backwards), fails++;
    if (s->gaps > drops)
        printf("  FAIL: %lld VEHICLE_STATE ticks missing, more than the %lld datagrams dropped\n",
               (long long)s->gaps, drops),
            fails++;
    if (unanswered)
        printf("  FAIL: %lld commands not answered in 2 s\n", (long long)unanswered), fails++;
    if (!stopped) printf("  FAIL: no STOPPED after STOP (state %d)\n", s->state), fails++;
    printf("  last SIM_STATUS message: \"%s\"\n", s->last_msg);
    for (int i = 0; i < 3; i++)
        lcm_unsubscribe(s->lcm, sub[i]);
    lcm_destroy(s->lcm);
    printf("soak: %s\n", fails ? "FAIL" : "ok");
    return fails ? 1 : 0;
}
