/* closedloop.c: the driver against an in-process server in lockstep over memq://. */
#include "closedloop.h"

#include <math.h>
#include <string.h>

#include "rtbush_driver_input_t.h"
#include "rtbush_road_state_t.h"
#include "rtbush_sim_status_t.h"
#include "rtbush_vehicle_state_t.h"

typedef struct bus {
    drv_state s;
    int fresh;
    drv_driver *d;          /* a road track: ROAD_STATE's tire margins go to it */
    long nroad;             /* ROAD_STATE messages seen */
    rtbush_road_state_t rs; /* the last one (the trace's road columns) */
} bus;

/* ROAD_STATE: each tire contact's distance to the nearer edge of the car's lane */
static void on_road(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    (void)ch;
    bus *b = u;
    rtbush_road_state_t m;
    if (!b->d || rtbush_road_state_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
    b->nroad++;
    b->rs = m;
    for (int k = 0; k < 4; k++) {
        double mk = m.on_road && m.tire_on_road[k] ? fmin(m.tire_left[k], m.tire_right[k]) : -1e9;
        drv_note_margin(b->d, (double)m.utime * 1e-6, k, mk);
    }
}

static void on_state(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    bus *b = u;
    rtbush_vehicle_state_t m;
    if (rtbush_vehicle_state_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
    b->s.t = (double)m.utime * 1e-6;
    b->s.x = m.position[0], b->s.y = m.position[1], b->s.yaw = m.rpy[2], b->s.speed = m.speed;
    b->fresh = 1;
}

static int publish_input(lcm_t *lcm, const char *chan, int64_t seq, int64_t utime,
                         const drv_input *in)
{
    rtbush_driver_input_t m = {utime,
                               seq,
                               in->steering_wheel_angle,
                               in->throttle,
                               in->brake,
                               RTBUSH_DRIVER_INPUT_T_GEAR_DRIVE,
                               0,
                               0.0,  /* clutch */
                               0.0}; /* steering_torque: angle mode */
    uint8_t buf[128];
    int n = rtbush_driver_input_t_encode(buf, 0, sizeof buf, &m);
    return n > 0 ? lcm_publish(lcm, chan, buf, (unsigned)n) : -1;
}

int drv_sim_run(const drv_sim_opts *o, const drv_track *t, const drv_params *p, double speed_kmh,
                drv_result *r, char *err, size_t errn)
{
    memset(r, 0, sizeof *r);
    r->entry_speed = r->exit_speed = -1;
    rb_server_config c;
    rb_server_config_default(&c);
    rb_error e;
    char ebuf[900];
    if (o->server_config && rb_server_config_load(o->server_config, &c, &e) < 0) {
        snprintf(err, errn, "%s", rb_error_str(&e, ebuf, sizeof ebuf));
        return -1;
    }
    snprintf(c.scenario, sizeof c.scenario, "%s", o->scenario);
    if (o->variant) snprintf(c.variant, sizeof c.variant, "%s", o->variant);
    snprintf(c.lcm_url, sizeof c.lcm_url, "memq://");
    snprintf(c.prefix, sizeof c.prefix, "DRV.");
    c.mode = RB_MODE_LOCKSTEP;
    c.lockstep_wait_s = 0.001;
    c.initial_speed_kmh = speed_kmh;
    c.autostart = 1;
    c.duration_s = 0;
    c.pub_state_hz = c.rate_hz, c.pub_bushing_hz = 0, c.pub_timing_hz = 0, c.pub_status_hz = 1;
    c.pub_road_hz = t->npath > 0 ? c.rate_hz : 0; /* a road track: the tires' lane margins */
    c.rt.lock_memory = 0, c.rt.fifo_priority = 0, c.rt.cpu = -1;
    c.timing_report[0] = 0;
    lcm_t *lcm = lcm_create("memq://");
    if (!lcm) {
        snprintf(err, errn, "lcm_create(memq://) failed");
        return -1;
    }
    bus b = {0};
    lcm_subscribe(lcm, "DRV.VEHICLE_STATE", on_state, &b);
    rb_server *s = rb_server_open(&c, lcm, &e);
    if (!s) {
        snprintf(err, errn, "server: %s", rb_error_str(&e, ebuf, sizeof ebuf));
        lcm_destroy(lcm);
        return -1;
    }
    drv_driver d;
    drv_init(&d, t, p, speed_kmh / 3.6);
    if (t->npath > 0) {
        b.d = &d;
        lcm_subscribe(lcm, "DRV.ROAD_STATE", on_road, &b);
    }
    int64_t seq = 0;
    int rc = 0;
    /* the first input before any state: straight ahead, pedals released */
    drv_input in = {0.0, 0.0, 0.0};
    for (;;) {
        if (publish_input(lcm, "DRV.DRIVER_INPUT", ++seq, 0, &in) < 0) {
            snprintf(err, errn, "publish failed");
            rc = -1;
            break;
        }
        int ticked = 0;
        for (int k = 0; k < 100 && !ticked; k++) {
            int pr = rb_server_tick(s);
            if (pr == RB_SERVER_TICKED)
                ticked = 1;
            else if (pr == RB_SERVER_STOPPED)
                break;
        }
        if (!ticked || rb_server_state(s) == RTBUSH_SIM_STATUS_T_FAULT) {
            snprintf(err, errn, "server %s: %s", rb_server_state_name(rb_server_state(s)),
                     rb_server_message(s));
            rc = -1;
            break;
        }
        b.fresh = 0;
        while (lcm_handle_timeout(lcm, 0) > 0) {
        }
        if (!b.fresh) continue;
        in = driver_step(&d, &b.s);
        if (o->trace) {
            fprintf(o->trace, "%.4f,%.4f,%.4f,%.5f,%.4f,%.4f,%.3f,%.3f", b.s.t, b.s.x - d.x_origin,
                    b.s.y - d.y_origin, b.s.yaw, b.s.speed, in.steering_wheel_angle, in.throttle,
                    in.brake);
            if (t->npath > 0) { /* the last ROAD_STATE (DRV_TRACE_ROAD_COLUMNS) */
                const rtbush_road_state_t *m = &b.rs;
                fprintf(o->trace, ",%d,%.4f,%.5f,%d,%.6f,%.5f,%.5f", m->road_index, m->s, m->t,
                        m->lane, m->heading, m->left, m->right);
                for (int k = 0; k < 4; k++)
                    fprintf(o->trace, ",%.5f,%.5f", m->tire_left[k], m->tire_right[k]);
            }
            fputc('\n', o->trace);
        }
        if (d.done || b.s.t > o->max_time) break;
    }
    rb_server_close(s);
    lcm_destroy(lcm);
    if (t->npath > 0 && !b.nroad && !rc) {
        snprintf(err, errn, "no ROAD_STATE: the scenario has no OpenDRIVE road (road: FILE.xodr)");
        rc = -1;
    }
    *r = drv_finish(&d, 1.0);
    if (rc) r->passed = 0;
    if (o->verbose && r->road)
        fprintf(stderr,
                "rtbush-closedloop: %s %.2f km/h on %s: %.1f m at %.2f km/h mean, lane offset "
                "%.3f m max, tire margin %.3f m min (tire %d at %.2f s), %s\n",
                o->variant && *o->variant ? o->variant : "(scenario)", speed_kmh, t->name,
                r->s_travelled, r->mean_speed * 3.6, r->max_offset, r->min_margin,
                r->min_margin_tire, r->min_margin_t, r->passed ? "pass" : "fail");
    else if (o->verbose)
        fprintf(
            stderr,
            "rtbush-closedloop: %s %.2f km/h: entry %.2f km/h, %d cones, %d edges (%.3f m), %s\n",
            o->variant && *o->variant ? o->variant : "(scenario)", speed_kmh, r->entry_speed * 3.6,
            r->cones_hit, r->edge_violations, r->max_lateral_excess, r->passed ? "pass" : "fail");
    return rc;
}

typedef struct sim_ctx {
    const drv_sim_opts *o;
    const drv_track *t;
    const drv_params *p;
} sim_ctx;

static int sim_run_fn(void *ctx, double speed_kmh, drv_result *r, char *err, size_t errn)
{
    const sim_ctx *c = ctx;
    return drv_sim_run(c->o, c->t, c->p, speed_kmh, r, err, errn);
}

double drv_find_max_speed(const drv_sim_opts *o, const drv_track *t, const drv_params *p, double lo,
                          double hi, double tol, int *n_runs, drv_result *best, char *err,
                          size_t errn)
{
    sim_ctx c = {o, t, p};
    return drv_bisect_speed(sim_run_fn, &c, lo, hi, tol, n_runs, best, err, errn);
}
