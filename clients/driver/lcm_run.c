/* lcm_run.c: the driver against a separate server over LCM, one set_scenario per run (lcm_run.h).
 */
#define _GNU_SOURCE
#include "lcm_run.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rb_auth.h"
#include "rb_scenario.h"
#include "rb_file.h"
#include "rb_msgcheck.h"
#include "rtbush_driver_input_t.h"
#include "rtbush_sim_control_t.h"
#include "rtbush_sim_status_t.h"
#include "rtbush_vehicle_state_t.h"

struct drv_lcm_ctx {
    drv_lcm_opts o;
    const drv_track *t;
    drv_params p;
    char ch_in[160], ch_ctl[160];
    int64_t seq, ctl_seq; /* the last DRIVER_INPUT and SIM_CONTROL seq sent */
    int nrun;
    /* the last VEHICLE_STATE answering seq */
    int fresh;
    drv_state s;
    double speed0;
    /* the last SIM_STATUS */
    int seen_st; /* a SIM_STATUS was ever received: the server is up */
    int have_st, st_state;
    char st_scenario[600], st_message[600], st_variant[64];
    lcm_subscription_t *sub_vs, *sub_st;
};

static double wall_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int64_t utime_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void on_state(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    drv_lcm_ctx *c = u;
    rtbush_vehicle_state_t m;
    if (rtbush_vehicle_state_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
    if (m.input_seq == c->seq) { /* the answer to the last input: one tick of this run */
        c->s.t = (double)m.utime * 1e-6;
        c->s.x = m.position[0], c->s.y = m.position[1], c->s.yaw = m.rpy[2];
        c->s.speed = m.speed;
        c->fresh = 1;
    }
    rtbush_vehicle_state_t_decode_cleanup(&m);
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    drv_lcm_ctx *c = u;
    rtbush_sim_status_t m;
    memset(&m, 0, sizeof m);
    if (rtbush_sim_status_t_decode_checked(rb->data, (int)rb->data_size, &m) < 0) return;
    c->have_st = c->seen_st = 1;
    c->st_state = m.state;
    snprintf(c->st_scenario, sizeof c->st_scenario, "%s", m.scenario ? m.scenario : "");
    snprintf(c->st_message, sizeof c->st_message, "%s", m.message ? m.message : "");
    snprintf(c->st_variant, sizeof c->st_variant, "%s", m.variant ? m.variant : "");
    rtbush_sim_status_t_decode_cleanup(&m);
}

drv_lcm_ctx *drv_lcm_open(const drv_lcm_opts *o, const drv_track *t, const drv_params *p)
{
    drv_lcm_ctx *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->o = *o, c->t = t, c->p = *p;
    char ch[160];
    snprintf(c->ch_in, sizeof c->ch_in, "%sDRIVER_INPUT", o->prefix);
    snprintf(c->ch_ctl, sizeof c->ch_ctl, "%sSIM_CONTROL", o->prefix);
    snprintf(ch, sizeof ch, "%sVEHICLE_STATE", o->prefix);
    c->sub_vs = lcm_subscribe(o->lcm, ch, on_state, c);
    snprintf(ch, sizeof ch, "%sSIM_STATUS", o->prefix);
    c->sub_st = lcm_subscribe(o->lcm, ch, on_status, c);
    c->seq = utime_now(); /* above any earlier sender's (the server's sequence rule) */
    return c;
}

void drv_lcm_close(drv_lcm_ctx *c)
{
    if (!c) return;
    if (c->sub_vs) lcm_unsubscribe(c->o.lcm, c->sub_vs);
    if (c->sub_st) lcm_unsubscribe(c->o.lcm, c->sub_st);
    free(c);
}

const char *drv_lcm_variant(const drv_lcm_ctx *c)
{
    return c->st_variant;
}

static int send_control(drv_lcm_ctx *c, int command, const char *arg)
{
    int64_t now = utime_now();
    c->ctl_seq = now > c->ctl_seq ? now : c->ctl_seq + 1;
    rtbush_sim_control_t m = {now, c->ctl_seq, (int8_t)command, (char *)arg};
    return rb_auth_publish_sim_control(c->o.lcm, c->ch_ctl, &m, c->o.signer); /* --key */
}

static int send_input(drv_lcm_ctx *c, const drv_input *in)
{
    rtbush_driver_input_t m = {utime_now(),
                               ++c->seq,
                               in->steering_wheel_angle,
                               in->throttle,
                               in->brake,
                               RTBUSH_DRIVER_INPUT_T_GEAR_DRIVE,
                               0,
                               0.0,  /* clutch */
                               0.0}; /* steering_torque: angle mode */
    c->fresh = 0;
    return rb_auth_publish_driver_input(c->o.lcm, c->ch_in, &m, c->o.signer); /* --key */
}

/* Handle LCM until done(c) or the wall deadline: 0, or -1 on timeout. */
static int wait_for(drv_lcm_ctx *c, int (*done)(const drv_lcm_ctx *, const char *), const char *arg,
                    double deadline)
{
    while (!done(c, arg)) {
        if (wall_now() > deadline) return -1;
        lcm_handle_timeout(c->o.lcm, 50);
    }
    return 0;
}

static int server_up(const drv_lcm_ctx *c, const char *unused)
{
    (void)unused;
    return c->seen_st;
}

static int loaded_or_refused(const drv_lcm_ctx *c, const char *path)
{
    if (!c->have_st) return 0;
    if (!strcmp(c->st_scenario, path) && c->st_state == RTBUSH_SIM_STATUS_T_READY) return 1;
    return !strncmp(c->st_message, "set_scenario", 12); /* refused, the old scenario kept */
}

static int running(const drv_lcm_ctx *c, const char *path)
{
    return c->have_st && !strcmp(c->st_scenario, path) && c->st_state != RTBUSH_SIM_STATUS_T_READY;
}

static int answered(const drv_lcm_ctx *c, const char *unused)
{
    (void)unused;
    return c->fresh || (c->have_st && c->st_state == RTBUSH_SIM_STATUS_T_FAULT);
}

/* s as a YAML double-quoted scalar: " and \ escaped, control bytes as \xHH (a name or a path
 * with a quote, ": " or " #" was written bare or in single quotes: the trial file did not parse
 * or said something else) */
static void yaml_quoted(FILE *f, const char *s)
{
    fputc('"', f);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\')
            fprintf(f, "\\%c", *p);
        else if (*p < 0x20 || *p == 0x7f)
            fprintf(f, "\\x%02X", *p);
        else
            fputc(*p, f);
    }
    fputc('"', f);
}

/* The base scenario at speed_kmh, with absolute paths, as workdir/trial_N.yaml. */
static int write_trial(drv_lcm_ctx *c, double speed_kmh, char *path, size_t n, char *err,
                       size_t errn)
{
    rb_scenario sc;
    rb_error e;
    char eb[900];
    if (rb_scenario_load(c->o.scenario, &sc, &e)) {
        snprintf(err, errn, "%s", rb_error_str(&e, eb, sizeof eb));
        return -1;
    }
    /* road: the OpenDRIVE network (with its CRG and the start on it) when the scenario has one */
    char *files[5] = {sc.vehicle, sc.odr[0] ? sc.odr : sc.road, sc.inputs, sc.crg, sc.fmap},
         abs[5][PATH_MAX];
    for (int k = 0; k < 5; k++)
        if (files[k][0] && !realpath(files[k], abs[k])) {
            snprintf(err, errn, "%s: %s", files[k], strerror(errno));
            return -1;
        }
    snprintf(path, n, "%s/trial_%03d.yaml", c->o.workdir, ++c->nrun);
    FILE *f = fopen(path, "w");
    if (!f) {
        snprintf(err, errn, "%s: %s", path, strerror(errno));
        return -1;
    }
    fprintf(f, "# rtbush-driver: run %d at %.17g km/h (SIM_CONTROL set_scenario) of ", c->nrun,
            speed_kmh);
    yaml_quoted(f, c->o.scenario); /* a comment ends at the line's end: no newline in it */
    fputs("\nscenario:\n  name: ", f);
    yaml_quoted(f, sc.name);
    static const char *const keys[3] = {"vehicle", "road", "inputs"};
    for (int k = 0; k < 3; k++) {
        fprintf(f, "\n  %s: ", keys[k]);
        yaml_quoted(f, abs[k]);
    }
    fputc('\n', f);
    if (sc.crg[0]) {
        fputs("  crg: ", f);
        yaml_quoted(f, abs[3]);
        fputc('\n', f);
    }
    if (sc.fmap[0]) {
        fputs("  friction_map: ", f);
        yaml_quoted(f, abs[4]);
        fputc('\n', f);
    }
    if (sc.has_start) {
        fputs("  start: {road: ", f);
        yaml_quoted(f, sc.start_road);
        fprintf(f, ", s: %.17g, lane: %d}\n", sc.start_s, sc.start_lane);
    }
    if (sc.variant[0]) {
        fputs("  variant: ", f);
        yaml_quoted(f, sc.variant);
        fputc('\n', f);
    }
    fprintf(f,
            "  speed_kmh: %.17g\n  duration: %.17g\n  settle: %.17g\n  max_drive_torque: %.17g\n",
            speed_kmh, sc.duration, sc.settle, sc.max_drive_torque);
    int werr = rb_file_close_checked(f);
    if (werr) snprintf(err, errn, "writing %s failed: %s", path, strerror(werr));
    return werr ? -1 : 0;
}

int drv_lcm_run(drv_lcm_ctx *c, double speed_kmh, drv_result *r, char *err, size_t errn)
{
    memset(r, 0, sizeof *r);
    r->entry_speed = r->exit_speed = -1;
    err[0] = 0;
    char path[PATH_MAX + 32];
    if (write_trial(c, speed_kmh, path, sizeof path, err, errn)) return -1;
    double deadline = wall_now() + c->o.timeout;
    /* a command sent before the server subscribes is lost: wait for its first SIM_STATUS (it
     * publishes them idle too) */
    if (wait_for(c, server_up, NULL, deadline)) {
        snprintf(err, errn, "no SIM_STATUS on %sSIM_STATUS within %g s (is a server running?)",
                 c->o.prefix, c->o.timeout);
        return -1;
    }
    c->have_st = 0;
    if (send_control(c, RTBUSH_SIM_CONTROL_T_SET_SCENARIO, path) ||
        wait_for(c, loaded_or_refused, path, deadline)) {
        snprintf(err, errn, "no SIM_STATUS with %s loaded within %g s", path, c->o.timeout);
        return -1;
    }
    if (strcmp(c->st_scenario, path)) {
        snprintf(err, errn, "%s", c->st_message);
        return -1;
    }
    if (c->o.variant && *c->o.variant && strcmp(c->o.variant, c->st_variant)) {
        snprintf(err, errn, "the server runs the %s variant, not %s", c->st_variant, c->o.variant);
        return -1;
    }
    if (send_control(c, RTBUSH_SIM_CONTROL_T_START, "") || wait_for(c, running, path, deadline)) {
        snprintf(err, errn, "the server did not start %s", path);
        return -1;
    }
    drv_driver d;
    drv_init(&d, c->t, &c->p, speed_kmh / 3.6);
    drv_input in = {0.0, 0.0, 0.0}; /* before any state: straight ahead, pedals released */
    int rc = 0, first = 1;
    for (;;) {
        if (send_input(c, &in) || wait_for(c, answered, NULL, deadline)) {
            snprintf(err, errn, "no VEHICLE_STATE answering input %lld within the %g s of the run",
                     (long long)c->seq, c->o.timeout);
            rc = -1;
            break;
        }
        if (!c->fresh) {
            snprintf(err, errn, "server fault: %s", c->st_message);
            rc = -1;
            break;
        }
        if (first && fabs(c->s.speed - speed_kmh / 3.6) > 0.5) {
            snprintf(err, errn,
                     "the server started at %.2f km/h, not %.2f: it overrides the scenario's "
                     "speed (start it with --set server.initial_speed_kmh=null)",
                     c->s.speed * 3.6, speed_kmh);
            rc = -1;
            break;
        }
        first = 0;
        in = driver_step(&d, &c->s);
        if (c->o.trace)
            fprintf(c->o.trace, "%.4f,%.4f,%.4f,%.5f,%.4f,%.4f,%.3f,%.3f\n", c->s.t,
                    c->s.x - d.x_origin, c->s.y - d.y_origin, c->s.yaw, c->s.speed,
                    in.steering_wheel_angle, in.throttle, in.brake);
        if (d.done || c->s.t > c->o.max_time) break;
    }
    *r = drv_finish(&d, 1.0);
    if (rc) r->passed = 0;
    if (c->o.verbose)
        fprintf(stderr,
                "rtbush-driver: LCM %s %.2f km/h: entry %.2f km/h, %d cones, %d edges (%.3f m), "
                "%s\n",
                c->st_variant, speed_kmh, r->entry_speed * 3.6, r->cones_hit, r->edge_violations,
                r->max_lateral_excess, r->passed ? "pass" : "fail");
    return rc;
}

int drv_lcm_run_fn(void *ctx, double speed_kmh, drv_result *r, char *err, size_t errn)
{
    return drv_lcm_run(ctx, speed_kmh, r, err, errn);
}
