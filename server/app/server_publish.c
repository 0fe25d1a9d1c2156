/* server_publish.c: what the server publishes (server/app by concern: server_int.h).
 *
 * VEHICLE_STATE (the last good state), BUSHING_LOADS (rows of the largest variant), TIMING and
 * SIM_STATUS, each encoded into a buffer sized in srv_publish_open (every string at its
 * capacity), so that a tick allocates nothing; per-channel decimation (publish:, overrun
 * degrade levels); a SIM_STATUS owed to an event that changes no state goes out at most once
 * every STATUS_EVENT_NS. Owns srv_publish. The SIM_STATUS.state constant is written here only,
 * through srv_state_to_msg.
 */
#include "server_int.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rb_car.h"
#include "rb_car_road.h"
#include "rb_version.h"

static const char *const ch_names[CH_COUNT] = {"DRIVER_INPUT",      "SIM_CONTROL", "VEHICLE_STATE",
                                               "BUSHING_LOADS",     "TIMING",      "SIM_STATUS",
                                               "STEERING_FEEDBACK", "MOTION_CUE",  "ROAD_STATE"};

const char *rb_server_version(void)
{
    return "rtbush " RB_VERSION " (git " RB_GIT_COMMIT ")";
}

static void publish_buf(rb_server *s, int ch, int n)
{
    if (n > 0) lcm_publish(s->lcm, s->pub.ch[ch], s->pub.buf[ch], (unsigned)n);
}

void srv_publish_status(rb_server *s)
{
    srv_publish *p = &s->pub;
    const srv_receive *r = &s->recv;
    rtbush_sim_status_t *m = &p->st;
    const rb_input_counts *c = &r->in.n;
    m->utime = (int64_t)llround((double)s->sim.tick * s->sim.dt * 1e6);
    m->state = (int8_t)srv_state_to_msg(s->ctl.state);
    /* FAULT: the cause stays first, whatever came after it (the latest note appended) */
    if (s->ctl.state == SRV_FAULT && s->ctl.fault_cause[0] &&
        strcmp(s->ctl.message, s->ctl.fault_cause))
        snprintf(p->pub_message, sizeof p->pub_message, "%.300s [since: %.190s]",
                 s->ctl.fault_cause, s->ctl.message);
    else
        snprintf(p->pub_message, sizeof p->pub_message, "%s", s->ctl.message);
    m->message = p->pub_message;
    m->server_version = p->version;
    m->rejected_nonfinite = c->rejected[RB_INPUT_NONFINITE] + r->ctl_rej[RB_INPUT_NONFINITE];
    m->rejected_range =
        c->rejected[RB_INPUT_RANGE] + c->rejected[RB_INPUT_STEER_LOCK] + r->ctl_rej[RB_INPUT_RANGE];
    m->rejected_fingerprint = c->rejected[RB_INPUT_FINGERPRINT] + r->ctl_rej[RB_INPUT_FINGERPRINT];
    m->rejected_truncated = c->rejected[RB_INPUT_TRUNCATED] + r->ctl_rej[RB_INPUT_TRUNCATED];
    m->rejected_sequence = c->rejected[RB_INPUT_SEQUENCE] + r->ctl_rej[RB_INPUT_SEQUENCE];
    m->rejected_other = r->ctl_rej[RB_INPUT_NREASON];
    m->dropped_queue_full = (r->rx ? rb_rx_dropped(r->rx) : 0) + r->ctl_dropped;
    m->rejected_other += r->rate_limited;
    if (r->auth) { /* authenticated control: envelope rejections, both channels */
        const int64_t *a = r->auth->rejected;
        m->rejected_unauthenticated = a[RB_AUTH_UNSIGNED] + a[RB_AUTH_BAD_MAC];
        m->rejected_replay = a[RB_AUTH_REPLAY];
        m->rejected_stale = a[RB_AUTH_STALE];
        m->rejected_fingerprint += a[RB_AUTH_WRONG_TYPE];
        m->rejected_truncated += a[RB_AUTH_TRUNCATED];
        m->rejected_other += a[RB_AUTH_MALFORMED] + a[RB_AUTH_SENDERS_FULL];
    }
    int n = rtbush_sim_status_t_encode(p->buf[CH_STATUS], 0, p->buf_size[CH_STATUS], m);
    publish_buf(s, CH_STATUS, n);
    if (s->ctl.state == SRV_STOPPED) p->stopped_published = 1;
    p->status_ns = rb_monotonic_ns(), p->status_pending = 0;
    p->status_count++;
}

/* A SIM_STATUS owed to an event that changes no state (a rejected message, an ignored command)
 * goes out at once when none went out in the last STATUS_EVENT_NS, else at the first tick or
 * idle pass after that (srv_status_flush): a flood of rejected messages is answered by at most
 * 1 / STATUS_EVENT_NS statuses a second, not by a status each. State changes publish at once. */
#define STATUS_EVENT_NS 100000000LL

void srv_status_flush(rb_server *s)
{
    if (s->pub.status_pending && rb_monotonic_ns() - s->pub.status_ns >= STATUS_EVENT_NS)
        srv_publish_status(s);
}

void srv_status_event(rb_server *s)
{
    s->pub.status_pending = 1;
    srv_status_flush(s);
}

void srv_publish_state(rb_server *s)
{
    srv_publish *p = &s->pub;
    int n = rtbush_vehicle_state_t_encode(p->buf[CH_STATE], 0, p->buf_size[CH_STATE], &p->vs);
    publish_buf(s, CH_STATE, n);
}

static double norm3(const double *v)
{
    return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

/* The state-derived fields of VEHICLE_STATE (outputs of the last rhs at that state). */
void rb_server_fill_vehicle_state(const rb_run *r, double steer_applied, rtbush_vehicle_state_t *v)
{
    rb_car_out o;
    rb_car_outputs(r->m, &r->car, r->d, &o);
    const double *y = r->d->y + 7 * r->car.chassis;
    memcpy(v->position, o.pos, sizeof v->position);
    memcpy(v->orientation, y + 3, sizeof v->orientation);
    memcpy(v->rpy, o.rpy, sizeof v->rpy);
    memcpy(v->velocity, o.vel_b, sizeof v->velocity);
    memcpy(v->acceleration, o.acc_b, sizeof v->acceleration);
    memcpy(v->angular_velocity, o.omega_b, sizeof v->angular_velocity);
    v->speed = o.speed;
    v->steering_wheel_angle = steer_applied;
    memcpy(v->road_wheel_angle, o.road_wheel_angle, sizeof v->road_wheel_angle);
    memcpy(v->wheel_spin, o.wheel_spin, sizeof v->wheel_spin);
    memcpy(v->wheel_load, o.wheel_load, sizeof v->wheel_load);
    memcpy(v->tire_force, o.tire_force, sizeof v->tire_force);
    memcpy(v->aligning_moment, o.aligning_moment, sizeof v->aligning_moment);
    /* the powertrain's state after the tick (0 without one: the paper's car) */
    v->engine_speed = r->pt_on ? r->pts.w_engine : 0.0;
    v->gear = (int8_t)(r->pt_on && r->pts.shift_left <= 0 ? r->pts.gear : 0);
    v->clutch = r->pt_on ? r->pts.engagement : 0.0;
    v->abs_active = (int8_t)(r->br_on ? r->brs.abs_active : 0);
    v->esc_active = (int8_t)(r->br_on ? r->brs.esc_active : 0);
}

void srv_fill_state(rb_server *s, double steer_applied)
{
    rtbush_vehicle_state_t *v = &s->pub.vs;
    const rb_car_steering *st = &s->sim.run.steer;
    /* a steering system: the hand wheel's angle is its own (torque mode: computed) */
    if (st->on) steer_applied = st->out.hw_angle + st->out.hw_rate * s->sim.dt;
    rb_server_fill_vehicle_state(&s->sim.run, steer_applied, v);
    v->utime = (int64_t)llround((double)s->sim.tick * s->sim.dt * 1e6);
    v->tick = s->sim.tick;
    v->input_seq = s->sim.held.seq;
    v->steering_torque = st->on ? st->out.hw_torque : 0.0;
}

/* STEERING_FEEDBACK from the steering system's last tick (the outputs at the tick's start but
 * the hand wheel's angle, at its end). */
static void publish_steering(rb_server *s)
{
    srv_publish *p = &s->pub;
    const rb_car_steering *st = &s->sim.run.steer;
    const rb_steer_out *o = &st->out;
    rtbush_steering_feedback_t *f = &p->sf;
    f->utime = p->vs.utime, f->tick = s->sim.tick;
    f->mode = (int8_t)(st->p.mode == RB_STEER_TORQUE ? RTBUSH_STEERING_FEEDBACK_T_MODE_TORQUE
                                                     : RTBUSH_STEERING_FEEDBACK_T_MODE_ANGLE);
    f->hand_wheel_angle = o->hw_angle + o->hw_rate * s->sim.dt;
    f->hand_wheel_rate = o->hw_rate;
    f->hand_wheel_torque = o->hw_torque;
    f->torsion_bar_torque = o->tb_torque;
    f->assist_torque = o->assist_torque;
    f->rack_position = o->rack_pos;
    f->rack_force = o->rack_force;
    int n = rtbush_steering_feedback_t_encode(p->buf[CH_STEER], 0, p->buf_size[CH_STEER], f);
    publish_buf(s, CH_STEER, n);
}

void srv_update_peaks(rb_server *s)
{
    const rb_data *d = s->sim.run.d;
    rtbush_bushing_loads_t *bl = &s->pub.bl;
    for (int b = 0; b < bl->n; b++) {
        double f = norm3(d->bushing[b].force);
        if (f > bl->peak_force[b]) bl->peak_force[b] = f;
    }
}

void srv_clear_peaks(rb_server *s)
{
    for (int b = 0; b < s->pub.bl.n; b++)
        s->pub.bl.peak_force[b] = 0;
}

static void fill_timing(rb_server *s)
{
    rtbush_timing_t *m = &s->pub.tm;
    const srv_sim *sim = &s->sim;
    const rb_timing *t = &sim->loop.timing;
    rb_timing_stats all, win;
    rb_timing_total(t, &all);
    const rb_timing_stats *lw = rb_timing_last_window(t);
    if (lw)
        win = *lw;
    else
        rb_timing_window(t, &win);
    m->utime = s->pub.vs.utime;
    m->tick = sim->tick;
    m->rate_hz = s->cfg.rate_hz;
    m->substeps = sim->substeps;
    m->budget_ns = t->budget_ns;
    m->window_ticks = (int32_t)t->cfg.window_ticks;
    /* the message's window_* and total_* fields are one set of figures twice */
#define TIMING_STATS(pre, st)                                                                      \
    do {                                                                                           \
        m->pre##_compute_p50_ns = (st).q[RB_TQ_COMPUTE].p50;                                       \
        m->pre##_compute_p99_ns = (st).q[RB_TQ_COMPUTE].p99;                                       \
        m->pre##_compute_max_ns = (st).q[RB_TQ_COMPUTE].max;                                       \
        m->pre##_wake_latency_p50_ns = (st).q[RB_TQ_WAKE].p50;                                     \
        m->pre##_wake_latency_p99_ns = (st).q[RB_TQ_WAKE].p99;                                     \
        m->pre##_wake_latency_max_ns = (st).q[RB_TQ_WAKE].max;                                     \
        m->pre##_tick_overruns = (st).c.overruns;                                                  \
        m->pre##_skipped_ticks = (st).c.skipped;                                                   \
        m->pre##_late_publishes = (st).c.late_publishes;                                           \
    } while (0)
    TIMING_STATS(window, win);
    TIMING_STATS(total, all);
#undef TIMING_STATS
    m->real_time_factor = win.real_time_factor;
    m->input_age_us = sim->held.input_age_ns < 0 ? -1 : sim->held.input_age_ns / 1000;
    int health = sim->held.health;
    if (sim->loop.last.degrade_level > 0) health = RB_HEALTH_DEGRADED;
    if (s->ctl.state == SRV_FAULT) health = RB_HEALTH_FAULT;
    m->health = (int8_t)health;
    rb_integ_status is;
    rb_integrator_status(sim->run.d, &is);
    m->stages = is.stages, m->start_stages = is.start_stages, m->peak_stages = is.peak_stages;
    m->stage_raises = is.raises, m->stage_lowers = is.lowers, m->stage_saturated = is.saturated;
    m->spectral_radius = is.rho, m->latent_root = is.latent;
}

void srv_publish_timing(rb_server *s)
{
    srv_publish *p = &s->pub;
    fill_timing(s);
    int n = rtbush_timing_t_encode(p->buf[CH_TIMING], 0, p->buf_size[CH_TIMING], &p->tm);
    publish_buf(s, CH_TIMING, n);
}

static void publish_loads(rb_server *s)
{
    srv_publish *p = &s->pub;
    const rb_data *d = s->sim.run.d;
    for (int b = 0; b < p->bl.n; b++) {
        memcpy(p->bl.deformation[b], d->bushing[b].deformation, 6 * sizeof(double));
        memcpy(p->bl.force[b], d->bushing[b].force, 3 * sizeof(double));
        memcpy(p->bl.moment[b], d->bushing[b].moment, 3 * sizeof(double));
    }
    p->bl.utime = p->vs.utime, p->bl.tick = s->sim.tick;
    int n = rtbush_bushing_loads_t_encode(p->buf[CH_LOADS], 0, p->buf_size[CH_LOADS], &p->bl);
    publish_buf(s, CH_LOADS, n);
}

/* ROAD_STATE: the lane-relative state at the tick's state (rb_car_road.h; no allocation) */
static void publish_road(rb_server *s)
{
    srv_publish *p = &s->pub;
    rb_lane_state o;
    rb_run_lane_state(&s->sim.run, &p->lt, &o);
    rtbush_road_state_t *m = &p->rs;
    memset(m, 0, sizeof *m);
    m->utime = p->vs.utime, m->tick = s->sim.tick;
    m->on_road = (int8_t)o.on_road;
    if (o.on_road) {
        m->road_index = o.road;
        size_t n = strlen(o.road_id);
        memcpy(m->road_id, o.road_id, n < sizeof m->road_id ? n : sizeof m->road_id - 1);
        m->s = o.s, m->t = o.t, m->lane = o.lane, m->lane_type = (int8_t)o.lane_type;
        m->lane_width = o.lane_width, m->heading = o.heading;
        m->left = o.left, m->right = o.right, m->friction = o.friction;
        for (int k = 0; k < 4; k++) {
            m->tire_on_road[k] = (int8_t)o.tire_on_road[k];
            m->tire_left[k] = o.tire_left[k], m->tire_right[k] = o.tire_right[k];
            m->tire_friction[k] = o.tire_friction[k];
        }
    }
    int n = rtbush_road_state_t_encode(p->buf[CH_ROAD], 0, p->buf_size[CH_ROAD], m);
    publish_buf(s, CH_ROAD, n);
}

static void phase_publish_locked(rb_server *s, const rb_tick_decision *dec)
{
    srv_publish *p = &s->pub;
    int lvl = dec->degrade_level, f = s->cfg.degrade_rate_divisor;
    int64_t k = s->sim.tick - 1; /* the tick just run, from 0 */
    if (rb_publish_due(k, p->decim[CH_STATE], lvl, f, 0)) srv_publish_state(s);
    if (rb_publish_due(k, p->decim[CH_LOADS], lvl, f, 2)) publish_loads(s);
    if (rb_publish_due(k, p->decim[CH_TIMING], 0, 1, 0)) srv_publish_timing(s);
    if (s->sim.run.steer.on && rb_publish_due(k, p->decim[CH_STEER], 0, 1, 0)) publish_steering(s);
    if (rb_publish_due(k, p->decim[CH_MOTION], lvl, f, 0)) srv_publish_motion(s);
    if (s->sim.run.odr && rb_publish_due(k, p->decim[CH_ROAD], lvl, f, 0)) publish_road(s);
    int64_t rej = 0;
    for (int i = 1; i < RB_INPUT_NREASON; i++)
        rej += s->recv.in.n.rejected[i];
    for (int i = 1; s->recv.auth && i < RB_AUTH_NREASON; i++) /* authenticated control */
        rej += s->recv.auth->rejected[i];
    if (rej != p->last_reject_count) p->last_reject_count = rej, p->status_pending = 1;
    if (rb_publish_due(k, p->decim[CH_STATUS], 0, 1, 0))
        srv_publish_status(s);
    else
        srv_status_flush(s);
}

void srv_phase_publish(void *user, const rb_tick_decision *dec, int64_t looptick)
{
    rb_server *s = user;
    (void)looptick;
    srv_lock(s);
    phase_publish_locked(s, dec);
    srv_unlock(s);
}

/* BUSHING_LOADS rows of model m (names point into its joints). */
static void bind_bushing_rows_of(rb_server *s, const rb_model *m)
{
    srv_publish *p = &s->pub;
    p->bl.n = m->nbushing;
    for (int b = 0; b < p->bl_max; b++)
        p->bl_names[b] = (char *)"";
    for (int j = 0; j < m->njoint; j++)
        if (m->joint[j].bushing >= 0) p->bl_names[m->joint[j].bushing] = (char *)m->joint[j].name;
}

void srv_bind_bushing_rows(rb_server *s)
{
    bind_bushing_rows_of(s, s->sim.run.m);
}

int srv_publish_open(rb_server *s, rb_error *err)
{
    srv_publish *p = &s->pub;
    const srv_sim *sim = &s->sim;
    const rb_model *m = sim->run.m;
    const rb_server_config *c = &s->cfg;
    snprintf(p->version, sizeof p->version, "%s", rb_server_version());
    for (int i = 0; i < CH_COUNT; i++)
        snprintf(p->ch[i], sizeof p->ch[i], "%s%s", c->prefix, ch_names[i]);
    const double rate = c->rate_hz;
    p->decim[CH_STATE] = rb_publish_decimation(rate, c->pub_state_hz);
    p->decim[CH_LOADS] = rb_publish_decimation(rate, c->pub_bushing_hz);
    p->decim[CH_TIMING] = rb_publish_decimation(rate, c->pub_timing_hz);
    p->decim[CH_STATUS] = rb_publish_decimation(rate, c->pub_status_hz);
    p->decim[CH_STEER] = rb_publish_decimation(rate, c->pub_steering_hz);
    p->decim[CH_MOTION] = rb_publish_decimation(rate, c->pub_motion_hz);
    p->decim[CH_ROAD] = rb_publish_decimation(rate, c->pub_road_hz);
    rb_lane_tracker_init(&p->lt, NULL); /* on the run's network at the first ROAD_STATE */

    int nb = m->nbushing;
    for (int k = 0; k < sim->vset.n; k++)
        if (sim->vset.v[k].m->nbushing > nb) nb = sim->vset.v[k].m->nbushing;
    p->bl_max = nb;
    p->bl_rows = calloc((size_t)(13 * nb + 1), sizeof(double));
    p->bl_ptr = calloc((size_t)(3 * nb + 1), sizeof(double *));
    p->bl_names = calloc((size_t)nb + 1, sizeof(char *));
    if (!p->bl_rows || !p->bl_ptr || !p->bl_names)
        return rb_error_set(err, "server", 0, 0, "out of memory");
    for (int b = 0; b < nb; b++) {
        p->bl_ptr[b] = p->bl_rows + 6 * b;
        p->bl_ptr[nb + b] = p->bl_rows + 6 * nb + 3 * b;
        p->bl_ptr[2 * nb + b] = p->bl_rows + 9 * nb + 3 * b;
    }
    p->bl.name = p->bl_names;
    p->bl.deformation = p->bl_ptr;
    p->bl.force = p->bl_ptr + nb;
    p->bl.moment = p->bl_ptr + 2 * nb;
    p->bl.peak_force = p->bl_rows + 12 * nb;
    /* BUSHING_LOADS sized for the largest of the variants (names included; the set's first
     * slot is the run's own model, which stands alone without a set) */
    int loads_size = 0;
    for (int k = 0; k < (sim->vset.n ? sim->vset.n : 1); k++) {
        bind_bushing_rows_of(s, sim->vset.n ? sim->vset.v[k].m : m);
        int need = rtbush_bushing_loads_t_encoded_size(&p->bl);
        if (need > loads_size) loads_size = need;
    }
    srv_bind_bushing_rows(s);

    /* SIM_STATUS sized with every string at its capacity */
    char full[RB_SERVER_MSG_MAX];
    memset(full, 'x', sizeof full - 1);
    full[sizeof full - 1] = 0;
    p->st.message = full;
    p->st.scenario = full; /* RB_SERVER_MSG_MAX - 1 characters at most (set_scenario) */
    p->st.server_version = p->version;
    char name_full[RB_NAME_MAX];
    memset(name_full, 'x', sizeof name_full - 1);
    name_full[sizeof name_full - 1] = 0;
    p->st.model = p->st.variant = name_full; /* a later scenario may have longer names */
    p->buf_size[CH_STATUS] = rtbush_sim_status_t_encoded_size(&p->st);
    p->st.message = p->pub_message;
    p->st.scenario = s->cfg.scenario;
    p->st.model = s->sim.model_name;
    p->st.variant = s->sim.variant_name;
    p->buf_size[CH_STATE] = rtbush_vehicle_state_t_encoded_size(&p->vs);
    p->buf_size[CH_LOADS] = loads_size;
    p->buf_size[CH_TIMING] = rtbush_timing_t_encoded_size(&p->tm);
    p->buf_size[CH_STEER] = rtbush_steering_feedback_t_encoded_size(&p->sf);
    p->buf_size[CH_MOTION] = rtbush_motion_cue_t_encoded_size(&p->mc);
    p->buf_size[CH_ROAD] = rtbush_road_state_t_encoded_size(&p->rs);
    for (int ch = CH_STATE; ch < CH_COUNT; ch++) {
        p->buf[ch] = malloc((size_t)p->buf_size[ch]);
        if (!p->buf[ch]) return rb_error_set(err, "server", 0, 0, "out of memory");
    }
    return srv_motion_open(s, err);
}

void srv_publish_close(rb_server *s)
{
    srv_publish *p = &s->pub;
    for (int c = 0; c < CH_COUNT; c++)
        free(p->buf[c]);
    srv_motion_close(s);
    free(p->bl_rows), free(p->bl_ptr), free(p->bl_names);
}

int rb_server_status_owed(const rb_server *s)
{
    return s->pub.status_pending;
}

int64_t rb_server_statuses(const rb_server *s)
{
    return s->pub.status_count;
}
