/* car.c: the paper's car: parts by name, start-up at speed, settling to static equilibrium,
 * input histories, and the outputs of the paper's figures. */
#include "rb_car.h"
#include "rb_car_road.h"
#include "rb_load.h"
#include "rb_math.h"
#include "rb_file.h"

#include <errno.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int need_body(const rb_model *m, const char *name, int *out, rb_error *err)
{
    *out = rb_model_find_body(m, name);
    if (*out < 0) return rb_error_set(err, m->source, 0, 0, "the car has no body '%s'", name);
    return 0;
}

int rb_car_bind(const rb_model *m, rb_car *car, rb_error *err)
{
    static const char *wheels[4] = {"wheel_front_r", "wheel_front_l", "wheel_rear_r",
                                    "wheel_rear_l"};
    static const char *rbs[RB_CAR_NRB] = {"rb1_l", "rb1_r", "rb2_l", "rb2_r", "rb3_l", "rb3_r"};
    memset(car, 0, sizeof *car);
    if (need_body(m, "chassis", &car->chassis, err)) return -1;
    for (int k = 0; k < 4; k++) {
        if (need_body(m, wheels[k], &car->wheel[k], err)) return -1;
        car->tire[k] = -1;
        for (int f = 0; f < m->nforce; f++)
            if (m->force[f].type == RB_FORCE_TIRE && m->force[f].bi == car->wheel[k])
                car->tire[k] = m->force[f].tire_index;
        if (car->tire[k] < 0)
            return rb_error_set(err, m->source, 0, 0, "wheel '%s' has no tire", wheels[k]);
    }
    car->steer = car->drive = car->brake = -1;
    for (int k = 0; k < m->ninput; k++) {
        if (!strcmp(m->input_name[k], "steer")) car->steer = k;
        if (!strcmp(m->input_name[k], "drive_torque")) car->drive = k;
        if (!strcmp(m->input_name[k], "brake")) car->brake = k;
    }
    for (int k = 0; k < RB_CAR_NRB; k++) {
        int j = rb_model_find_joint(m, rbs[k]);
        car->rb_joint[k] = (j >= 0 && m->joint[j].model == RB_BUSHING) ? j : -1;
    }
    /* effective rolling radius R1 - delta/3 (M16) with the mean static deflection W/4/K_z */
    const rb_force *t = &m->force[0];
    for (int f = 0; f < m->nforce; f++)
        if (m->force[f].type == RB_FORCE_TIRE) t = &m->force[f];
    double W = 0.0;
    for (int b = 0; b < m->nbody; b++)
        W += m->body[b].mass * v3_norm(m->gravity);
    car->r_eff = t->tire.R1 - (0.25 * W / t->tire.Kz) / 3.0;
    return 0;
}

void rb_car_set_speed(const rb_model *m, const rb_car *car, rb_data *d, double V)
{
    double *v = d->y + m->nq;
    for (int b = 0; b < m->nbody; b++) /* every body translates at V; rotations unchanged */
        v[6 * b] = V, v[6 * b + 1] = 0.0, v[6 * b + 2] = 0.0;
    for (int k = 0; k < 4; k++) {
        int b = car->wheel[k];
        /* rolling: w = V / R about the wheel's +y (the ISO left), in the body frame */
        double ww[3] = {0, V / car->r_eff, 0}, wb[3];
        m3_tmulv(wb, d->R + 9 * b, ww);
        memcpy(v + 6 * b + 3, wb, sizeof wb);
    }
    rb_kinematics(m, d, d->y);
}

/* ---- runs --------------------------------------------------------------------------------- */

void rb_run_close(rb_run *r)
{
    rb_run_close_odr(r);
    rb_data_free(r->d);
    rb_model_free(r->m);
    rb_inputs_free(&r->in);
    memset(r, 0, sizeof *r);
}

void rb_run_set_driver(rb_run *r, double clutch, int gear)
{
    r->drv_clutch = clutch, r->drv_gear = gear;
}

/* The chassis' velocity along its own x (m/s): the ECUs' vehicle speed. */
static double chassis_forward_speed(const rb_run *r)
{
    const rb_data *d = r->d;
    const int c = r->car.chassis;
    double vb[3];
    m3_tmulv(vb, d->R + 9 * c, d->y + r->m->nq + 6 * c);
    return vb[0];
}

/* An ECU sampled at the tick: live once the run has started it (last != INT64_MIN) at t >= 0;
 * due at the first call of each tick k (rb_run_set_inputs may come twice in a tick), which it
 * records in *last. */
static int ecu_due(const rb_run *r, int64_t *last, int *live)
{
    const double t = r->d->t;
    *live = t >= 0 && *last != INT64_MIN;
    int64_t k = llround(t / r->m->integ.dt);
    if (!*live || k <= *last) return 0;
    *last = k;
    return 1;
}

/* One powertrain tick at the state of d (once per tick k; again at the same tick: the same
 * outputs), its wheel torques and aero forces held over the tick. Settling (d is not the run's
 * data) runs with the powertrain's inputs at 0. */
static void powertrain_inputs(rb_run *r, double throttle)
{
    rb_data *d = r->d;
    const rb_model *m = r->m;
    const rb_car *c = &r->car;
    double dt = m->integ.dt;
    int live;
    if (ecu_due(r, &r->pt_tick, &live)) {
        rb_pt_input in = {
            throttle,
            r->drv_clutch,
            r->drv_gear,
            {d->y[m->nq + 6 * c->wheel[RB_FL] + 4], d->y[m->nq + 6 * c->wheel[RB_FR] + 4]},
            chassis_forward_speed(r)};
        rb_pt_step(&r->pt, &r->pts, &in, dt);
    }
    const rb_pt_state *s = &r->pts;
    double val[RB_PT_NIN] = {s->wheel_torque[0], s->wheel_torque[1], -s->drag, s->lift,
                             s->spin_inertia,    s->rotor_reaction};
    for (int q = 0; q < RB_PT_NIN; q++)
        if (r->pt_in[q] >= 0)
            d->input[r->pt_in[q]] = live ? val[q] : 0.0, d->input_rate[r->pt_in[q]] = 0.0;
}

void rb_run_set_abs_esc(rb_run *r, int abs_on, int esc_on)
{
    if (abs_on >= 0) r->brs.abs_on = abs_on != 0;
    if (esc_on >= 0) r->brs.esc_on = esc_on != 0;
}

/* One brake-system tick at the state of d, like powertrain_inputs: pedal 0..1, hand wheel */
static void brake_inputs(rb_run *r, double pedal, double steer)
{
    rb_data *d = r->d;
    const rb_model *m = r->m;
    const rb_car *c = &r->car;
    double dt = m->integ.dt;
    int live;
    if (ecu_due(r, &r->br_tick, &live)) {
        const double *v = d->y + m->nq + 6 * c->chassis; /* v[5]: the yaw rate (body z) */
        const double *Rc = d->R + 9 * c->chassis, *rc = d->y + 7 * c->chassis;
        /* the accelerometer: the specific force (acceleration less gravity) along the chassis x */
        double f[3], fb[3];
        v3_sub(f, d->acc + 6 * c->chassis, m->gravity);
        m3_tmulv(fb, Rc, f);
        rb_brake_input in = {pedal, {0, 0, 0, 0}, chassis_forward_speed(r), v[5], steer, c->r_eff,
                             fb[0], {0, 0, 0, 0}};
        for (int q = 0; q < 4; q++) {
            const int b = c->wheel[q];
            double dr[3], db[3];
            in.w[q] = d->y[m->nq + 6 * b + 4];
            v3_sub(dr, d->y + 7 * b, rc);
            m3_tmulv(db, Rc, dr);
            in.wheel_y[q] = db[1];
        }
        rb_brake_step(&r->br, &r->brs, &in, dt);
    }
    for (int q = 0; q < 4; q++)
        d->input[r->br_in[q]] = live ? r->brs.torque[q] : 0.0, d->input_rate[r->br_in[q]] = 0.0;
}

void rb_run_set_steer_torque(rb_run *r, double torque)
{
    r->steer.driver_torque = torque;
}

/* The steering system's tick: the driver's side advanced from the rack's state at the tick's
 * start; the torsion bar's driven end (the steer input) and the rack's actuator held. */
static void steering_tick(rb_run *r, double angle, double angle_rate)
{
    rb_car_steering *st = &r->steer;
    rb_data *d = r->d;
    rb_steer_rack rk;
    rb_car_steering_rack(r->m, st, d, &rk);
    rb_steer_tick(&st->p, &st->s, &rk, angle, angle_rate, st->driver_torque, r->m->integ.dt,
                  &st->out);
    d->input[r->car.steer] = st->out.hw_angle, d->input_rate[r->car.steer] = st->out.hw_rate;
    d->input[st->force_input] = st->out.pinion_extra, d->input_rate[st->force_input] = 0.0;
}

void rb_run_set_inputs(rb_run *r, const double v[4], const double rate[4])
{
    const rb_car *c = &r->car;
    rb_data *d = r->d;
    d->input_t0 = d->t;
    if (r->steer.on && r->steer.live && c->steer >= 0)
        steering_tick(r, v[0], rate[0]);
    else if (c->steer >= 0)
        d->input[c->steer] = v[0], d->input_rate[c->steer] = rate[0];
    if (r->pt_on) {
        if (c->drive >= 0) d->input[c->drive] = v[3], d->input_rate[c->drive] = rate[3];
        powertrain_inputs(r, v[1]);
    } else if (c->drive >= 0) {
        d->input[c->drive] = v[3] + r->sc.max_drive_torque * v[1];
        d->input_rate[c->drive] = rate[3] + r->sc.max_drive_torque * rate[1];
    }
    if (r->br_on) {
        if (c->brake >= 0) d->input[c->brake] = 0.0, d->input_rate[c->brake] = 0.0;
        brake_inputs(r, v[2], v[0]);
    } else if (c->brake >= 0)
        d->input[c->brake] = v[2], d->input_rate[c->brake] = rate[2];
    rb_integrator_inputs_changed(r->m, d);
}

/* throttle + drive_torque / max_drive_torque must be a pedal position, 0..1, in every row: the
 * run used to clamp it silently where rtbush-replay refuses the same CSV. */
static int check_combined_throttle(const rb_run *r, rb_error *err)
{
    const rb_input_series *s = &r->in;
    double tmax = r->sc.max_drive_torque;
    for (int i = 0; i < s->n; i++) {
        double tq = s->drive_torque[i];
        if (tq != 0 && !(tmax > 0))
            return rb_error_set(err, r->sc.inputs, 0, 0,
                                "row at time %g: drive_torque %g with max_drive_torque 0 (%s)",
                                s->t[i], tq, "the scenario's max_drive_torque");
        double thr = s->throttle[i] + (tq != 0 ? tq / tmax : 0);
        if (!(thr >= 0 && thr <= 1))
            return rb_error_set(err, r->sc.inputs, 0, 0,
                                "row at time %g: throttle + drive_torque / %g = %g outside 0..1 "
                                "(drive_torque %g)",
                                s->t[i], tmax, thr, tq);
    }
    return 0;
}

void rb_run_apply_inputs(rb_run *r)
{
    /* the tick's time is exact, k dt, as in the server: ARKODE's running sum of steps drifts by
     * roundoff, which near a CSV node would pick the neighbouring segment's slope */
    double dt = r->m->integ.dt;
    int64_t k = llround(r->d->t / dt);
    r->d->t = (double)k * dt;
    /* what rtbush-server applies over tick k when rtbush-replay --lockstep plays the history:
     * from the input of tick k - 1 (the sample at k dt; rest, 0, before the first) to the input
     * of tick k (the sample at (k + 1) dt), linear, in the same arithmetic as the server's input
     * filter (server/rt/input.c) and rb_server's phase_step */
    double a[3] = {0, 0, 0}, b[3];
    if (k > 0) rb_inputs_driver_at(&r->in, r->sc.max_drive_torque, (double)k * dt, a);
    rb_inputs_driver_at(&r->in, r->sc.max_drive_torque, (double)(k + 1) * dt, b);
    const double v[4] = {a[0], a[1], a[2], 0.0};
    const double rate[4] = {(b[0] - a[0]) / dt, (b[1] - a[1]) / dt, (b[2] - a[2]) / dt, 0.0};
    rb_run_set_inputs(r, v, rate);
}

rb_run_opts rb_run_opts_default(void)
{
    rb_run_opts o = {NULL, NULL, -1, -1,   1.0, -1.0, 1.0, 1.0, -1.0,
                     NULL, -1.0, 0,  NULL, 0,   0,    0,   1};
    return o;
}

/* The powertrain's elements: the paper's front drive elements copied per wheel onto inputs of
 * their own (drive_front_r is ISO FL), full torque each, and two point loads on the chassis along
 * its x and z axes at the aero point. */
static int add_powertrain(rb_spec *s, const rb_pt_params *p, rb_error *err)
{
    static const char *const src[2] = {"drive_front_r", "drive_front_l"};
    static const char *const dst[2] = {"pt_drive_fl", "pt_drive_fr"};
    for (int k = 0; k < 2; k++) {
        int f = -1;
        for (int q = 0; q < s->nforce; q++)
            if (!strcmp(s->force[q].name, src[k])) f = q;
        if (f < 0 || s->force[f].type != RB_FORCE_RSDA)
            return rb_error_set(err, s->source, 0, 0,
                                "powertrain: the vehicle has no drive element '%s' (an rsda)",
                                src[k]);
        rb_force copy = s->force[f];
        int ch = rb_spec_add_input(s, dst[k]);
        rb_force *nf =
            ch < 0 ? NULL : rb_spec_add_force(s, dst[k], RB_FORCE_RSDA, copy.bi, copy.bj);
        if (!nf) return rb_error_set(err, s->source, 0, 0, "out of memory");
        snprintf(copy.name, sizeof copy.name, "%s", dst[k]);
        copy.actuator = copy.actuator < 0 ? -1.0 : 1.0;
        copy.drive.kind = RB_DRIVE_INPUT, copy.drive.channel = ch;
        copy.drive.a[0] = 0, copy.drive.a[1] = 1, copy.drive.a[2] = copy.drive.a[3] = 0;
        *nf = copy;
    }
    int chassis = rb_spec_find_body(s, "chassis");
    if (chassis < 0) return rb_error_set(err, s->source, 0, 0, "powertrain: no body 'chassis'");
    static const char *const aname[2] = {"pt_aero_x", "pt_aero_z"};
    for (int k = 0; k < 2; k++) {
        int ch = rb_spec_add_input(s, aname[k]);
        rb_force *nf = ch < 0 ? NULL : rb_spec_add_force(s, aname[k], RB_FORCE_POINT, chassis, -1);
        if (!nf) return rb_error_set(err, s->source, 0, 0, "out of memory");
        memcpy(nf->si, p->aero_point, sizeof nf->si);
        nf->body_frame = 1;
        nf->force[k ? 2 : 0] = 1.0;
        nf->drive.kind = RB_DRIVE_INPUT, nf->drive.channel = ch, nf->drive.a[1] = 1.0;
    }
    /* the engine's rotor on the driven wheels' spins (the ECU's spin_inertia, 0 unless the
     * clutch is locked) */
    static const char *const wname[2] = {"wheel_front_r", "wheel_front_l"};
    for (int k = 0; k < 2; k++)
        if ((s->spin.body[k] = rb_spec_find_body(s, wname[k])) < 0)
            return rb_error_set(err, s->source, 0, 0, "powertrain: no body '%s'", wname[k]);
    if ((s->spin.input = rb_spec_add_input(s, "pt_spin_inertia")) < 0)
        return rb_error_set(err, s->source, 0, 0, "out of memory");
    /* and the housing's reaction to it that the drive elements do not give (a torque on the
     * chassis about its y, the axles') */
    int ch = rb_spec_add_input(s, "pt_rotor_reaction");
    rb_force *nf =
        ch < 0 ? NULL : rb_spec_add_force(s, "pt_rotor_reaction", RB_FORCE_POINT, chassis, -1);
    if (!nf) return rb_error_set(err, s->source, 0, 0, "out of memory");
    nf->body_frame = 1, nf->torque[1] = 1.0;
    nf->drive.kind = RB_DRIVE_INPUT, nf->drive.channel = ch, nf->drive.a[1] = 1.0;
    return 0;
}

/* The brake system's elements: the paper's four brake friction elements copied onto inputs of
 * their own, friction 1 N m per unit input (the input is the torque); brake_front_r is ISO FL. */
static int add_brakes(rb_spec *s, rb_error *err)
{
    static const char *const src[4] = {"brake_front_r", "brake_front_l", "brake_rear_r",
                                       "brake_rear_l"};
    static const char *const dst[4] = {"br_fl", "br_fr", "br_rl", "br_rr"};
    for (int k = 0; k < 4; k++) {
        int f = -1;
        for (int q = 0; q < s->nforce; q++)
            if (!strcmp(s->force[q].name, src[k])) f = q;
        if (f < 0 || s->force[f].type != RB_FORCE_RSDA)
            return rb_error_set(err, s->source, 0, 0,
                                "brakes: the vehicle has no brake element '%s' (an rsda)", src[k]);
        rb_force copy = s->force[f];
        int ch = rb_spec_add_input(s, dst[k]);
        rb_force *nf =
            ch < 0 ? NULL : rb_spec_add_force(s, dst[k], RB_FORCE_RSDA, copy.bi, copy.bj);
        if (!nf) return rb_error_set(err, s->source, 0, 0, "out of memory");
        snprintf(copy.name, sizeof copy.name, "%s", dst[k]);
        copy.friction = 1.0;
        copy.drive.kind = RB_DRIVE_INPUT, copy.drive.channel = ch;
        copy.drive.a[0] = 0, copy.drive.a[1] = 1, copy.drive.a[2] = copy.drive.a[3] = 0;
        *nf = copy;
    }
    return 0;
}

rb_model *rb_run_compile(const char *vehicle, const char *variant, const rb_road *road,
                         const rb_run_opts *o, rb_error *err)
{
    const char *table = o->table;
    int substeps = o->substeps, stages = o->stages;
    rb_spec *s = rb_spec_load_variant(vehicle, variant, err);
    if (!s) return NULL;
    if (o->stiff_scale > 0 && o->stiff_scale != 1.0)
        rb_spec_scale_laws(s, "stiff_", o->stiff_scale);
    rb_run_apply_overrides(s, o);
    rb_car_steering st;
    if (rb_car_steering_read(vehicle, &st, err) || rb_car_steering_add(s, &st, err)) {
        rb_spec_free(s);
        return NULL;
    }
    if (o->relaxation_length > 0)
        for (int f = 0; f < s->nforce; f++)
            if (s->force[f].type == RB_FORCE_TIRE) s->force[f].tire.relax = o->relaxation_length;
    if ((o->powertrain && add_powertrain(s, o->powertrain, err)) ||
        (o->brakes && add_brakes(s, err))) {
        rb_spec_free(s);
        return NULL;
    }
    if (road && rb_spec_set_road(s, road)) {
        rb_spec_free(s);
        rb_error_set(err, vehicle, 0, 0, "out of memory");
        return NULL;
    }
    if (table) snprintf(s->integ.table, sizeof s->integ.table, "%s", table);
    if (substeps >= 0) s->integ.substeps = substeps;
    if (stages >= 0) s->integ.stages = stages;
    if (o->recheck_every) s->integ.recheck_every = o->recheck_every;
    rb_model *m = rb_model_compile(s, err);
    rb_spec_free(s);
    return m;
}

/* The bodies a diverging state moves most (kinetic-energy shares of the growing mode, from
 * rb_step_growth at the last good state before the failure), as "a 62 %, b 20 %". */
static void name_mode(const rb_model *m, const rb_data *good, int substeps, char *out, size_t n)
{
    rb_step_growth_t g;
    out[0] = 0;
    if (rb_step_growth(m, good, substeps, 40, &g) || g.body[0] < 0) return;
    size_t len = 0;
    for (int k = 0; k < 3 && g.body[k] >= 0 && g.share[k] >= 0.05 && len < n; k++)
        len += (size_t)snprintf(out + len, n - len, "%s%s %.0f %%", k ? ", " : "",
                                m->body[g.body[k]].name, 100.0 * g.share[k]);
}

/* Settle ds on model ms at the scenario speed (a PI on the drive torque, no steering) for n
 * ticks. Returns -1 when done, -2 when *cancel was set (checked every tick), or the tick that
 * failed; *good then holds the state saved at most 50 ticks before it. */
static int64_t settle(rb_run *r, const rb_model *ms, rb_data *ds, int64_t n, rb_data *good,
                      const _Atomic int *cancel)
{
    double integ = 0.0, dt = ms->integ.dt;
    const double kp = 800.0, ki = 2000.0; /* N m per m/s, N m per m */
    for (int64_t k = 0; k < n; k++) {
        if (cancel && atomic_load_explicit(cancel, memory_order_relaxed)) return -2;
        if (good && k % 50 == 0) {
            memcpy(good->y, ds->y, sizeof(double) * (size_t)ms->ny);
            good->t = ds->t;
            memcpy(good->input, ds->input, sizeof(double) * (size_t)ms->ninput);
            memcpy(good->input_rate, ds->input_rate, sizeof(double) * (size_t)ms->ninput);
            good->input_t0 = ds->input_t0;
        }
        double e = r->sc.speed - ds->y[ms->nq + 6 * r->car.chassis];
        integ += e * dt;
        double v[4] = {0, 0, 0, kp * e + ki * integ}, rate[4] = {0, 0, 0, 0};
        rb_data *keep = r->d;
        r->d = ds; /* set_inputs works on r->d */
        rb_run_set_inputs(r, v, rate);
        r->d = keep;
        if (rb_step(ms, ds, dt, 0)) return k;
    }
    return -1;
}

/* The largest substeps rb_run_open tries when settling diverges and the caller did not fix
 * them (README, "Stiffness overrides"). */
#define RB_RUN_MAX_SUBSTEPS 4

int rb_run_open(rb_run *r, const char *scenario_path, const rb_run_opts *opts, rb_error *err)
{
    rb_scenario sc;
    memset(r, 0, sizeof *r);
    if (rb_scenario_load(scenario_path, &sc, err)) return -1;
    return rb_run_open_scenario(r, &sc, opts, err);
}

/* The scenario's road spec and its flat settling road (rs NULL: none were made). */
static void free_road(rb_spec *rs, rb_road *flat)
{
    if (rs) rb_spec_free(rs), rb_road_free(flat);
}

/* The powertrain's input channels in the compiled model */
static int pt_bind(rb_run *r, rb_error *err)
{
    static const char *const bn[4] = {"br_fl", "br_fr", "br_rl", "br_rr"};
    for (int q = 0; q < 4; q++) {
        r->br_in[q] = -1;
        for (int k = 0; r->br_on && k < r->m->ninput; k++)
            if (!strcmp(r->m->input_name[k], bn[q])) r->br_in[q] = k;
        if (r->br_on && r->br_in[q] < 0)
            return rb_error_set(err, r->m->source, 0, 0, "brakes: no input '%s'", bn[q]);
    }
    static const char *const names[RB_PT_NIN] = {"pt_drive_fl",     "pt_drive_fr",
                                                 "pt_aero_x",       "pt_aero_z",
                                                 "pt_spin_inertia", "pt_rotor_reaction"};
    for (int q = 0; q < RB_PT_NIN; q++) {
        r->pt_in[q] = -1;
        for (int k = 0; r->pt_on && k < r->m->ninput; k++)
            if (!strcmp(r->m->input_name[k], names[q])) r->pt_in[q] = k;
        if (r->pt_on && r->pt_in[q] < 0)
            return rb_error_set(err, r->m->source, 0, 0, "powertrain: no input '%s'", names[q]);
    }
    return 0;
}

/* The powertrain at the start: engine at idle; rolling (speed > 0) in the gear the schedule
 * picks for that speed with the clutch locked, else in neutral. */
static void pt_start(rb_run *r)
{
    rb_pt_reset(&r->pt, &r->pts);
    r->pt_tick = -1;
    double w = r->sc.speed / r->car.r_eff;
    if (r->sc.speed > 1.0) {
        int g = 1;
        while (g < r->pt.ngear &&
               w * rb_pt_ratio(&r->pt, g) > 0.5 * (r->pt.up_speed[0] + r->pt.down_speed[1]))
            g++;
        r->pts.gear = g, r->pts.locked = 1;
        r->pts.w_engine = w * rb_pt_ratio(&r->pt, g);
    }
}

void rb_run_systems_restart(rb_run *r)
{
    if (r->pt_on) pt_start(r);
    if (r->br_on) {
        int a = r->brs.abs_on, e = r->brs.esc_on, first = r->br_tick == INT64_MIN;
        rb_brake_reset(&r->br, &r->brs);
        if (!first) r->brs.abs_on = a, r->brs.esc_on = e; /* the switches survive a reset */
        r->br_tick = -1;
    }
}

/* No input file: one sample of zeros (no steering, no pedals, no drive torque). */
static int inputs_none(rb_input_series *s, const char *where, rb_error *err)
{
    memset(s, 0, sizeof *s);
    double **arr[5] = {&s->t, &s->steer, &s->throttle, &s->brake, &s->drive_torque};
    for (int q = 0; q < 5; q++)
        if (!(*arr[q] = calloc(1, sizeof(double)))) {
            rb_inputs_free(s);
            return rb_error_set(err, where, 0, 0, "out of memory");
        }
    s->n = 1;
    return 0;
}

/* The steering system of the vehicle file (if any), with the options' mode and assist, bound
 * to the run's model. */
static int steering_open(rb_run *r, const rb_run_opts *o, rb_error *err)
{
    if (rb_car_steering_read(r->sc.vehicle, &r->steer, err)) return -1;
    if (!r->steer.on) return 0;
    if (o->steer_set) r->steer.p.mode = o->steer_mode, r->steer.p.assist_on = o->steer_assist;
    return rb_car_steering_bind(r->m, &r->steer, err);
}

/* Release one attempt of rb_run_open_scenario: its settling data, the last good state, the
 * settling model, and the run's model, data and inputs (r->sc is kept for the next attempt). */
static void drop_attempt(rb_run *r, rb_data *ds, rb_data *good, rb_model *ms)
{
    rb_data_free(ds), rb_data_free(good), rb_model_free(ms);
    rb_data_free(r->d), rb_model_free(r->m), rb_inputs_free(&r->in);
    r->d = NULL, r->m = NULL;
}

/* Give up: the attempt, the roads and the run released. */
static void give_up(rb_run *r, rb_data *ds, rb_data *good, rb_model *ms, rb_spec *rs, rb_road *flat)
{
    drop_attempt(r, ds, good, ms);
    free_road(rs, flat);
    rb_run_close(r);
}

int rb_run_open_scenario(rb_run *r, const rb_scenario *sc, const rb_run_opts *opts, rb_error *err)
{
    rb_run_opts dflt = rb_run_opts_default();
    rb_run_opts o = opts ? *opts : dflt;
    const char *scenario_path = sc->source[0] ? sc->source : sc->name;
    memset(r, 0, sizeof *r);
    r->sc = *sc;
    if (o.speed >= 0) r->sc.speed = o.speed;
    const char *var = o.variant && o.variant[0] ? o.variant : r->sc.variant;
    if (r->sc.powertrain[0]) {
        if (rb_powertrain_load(r->sc.powertrain, &r->pt, err)) return -1;
        r->pt_on = 1;
        o.powertrain = &r->pt;
    }
    if (r->sc.brakes[0]) {
        if (rb_brakes_load(r->sc.brakes, &r->br, err)) return -1;
        r->br_on = 1;
        o.brakes = 1;
    }
    r->pt_tick = r->br_tick = INT64_MIN; /* not live while settling */
    r->drv_gear = RB_PT_GEAR_AUTO;
    rb_spec *rs = NULL;
    if (r->sc.road[0] && !(rs = rb_spec_load(r->sc.road, err))) return -1;
    /* no road file: the vehicle file's own road, taken to be flat */
    rb_road flat;
    if (rs) rb_road_init(&flat, rs->road.z0);
    const int forced = o.substeps > 0;
    int64_t first_fail = -1;
    int first_n = 0, first_stages = 0;
    double dt = 0.0;
    char first_mode[160] = "", table[RB_NAME_MAX] = "";
    for (int attempt = 0;; attempt++) {
        /* settle on flat ground at the road's base height, then drive onto the scenario's road */
        rb_model *ms = rb_run_compile(r->sc.vehicle, var, rs ? &flat : NULL, &o, err);
        r->m = ms ? rb_run_compile(r->sc.vehicle, var, rs ? &rs->road : NULL, &o, err) : NULL;
        if (r->m && o.cancel && atomic_load_explicit(o.cancel, memory_order_relaxed)) {
            give_up(r, NULL, NULL, ms, rs, &flat);
            return rb_error_set(err, scenario_path, 0, 0, "abandoned");
        }
        if (!r->m || rb_car_bind(r->m, &r->car, err) || pt_bind(r, err) ||
            steering_open(r, &o, err) ||
            (r->sc.inputs[0] ? rb_inputs_load_csv(r->sc.inputs, &r->in, err)
                             : inputs_none(&r->in, r->sc.vehicle, err)) ||
            check_combined_throttle(r, err)) {
            give_up(r, NULL, NULL, ms, rs, &flat);
            return -1;
        }
        rb_data *ds = rb_data_make(ms), *good = rb_data_make(ms);
        r->d = rb_data_make(r->m);
        const char *fail = NULL;
        if (!ds || !good || !r->d)
            fail = "out of memory";
        else if (ms->nconstr && rb_assemble(ms, ds, 1e-10, 30) < 0)
            fail = "assembly of the ideal joints failed";
        if (!fail) rb_car_set_speed(ms, &r->car, ds, r->sc.speed);
        if (!fail && ms->nconstr && rb_assemble(ms, ds, 1e-10, 30) < 0)
            fail = "velocity projection failed";
        if (fail) {
            char veh[sizeof r->sc.vehicle]; /* rb_run_close clears r */
            snprintf(veh, sizeof veh, "%s", r->sc.vehicle);
            give_up(r, ds, good, ms, rs, &flat);
            return rb_error_set(err, veh, 0, 0, "%s", fail);
        }
        if (rb_integrator_init(ms, ds, err)) {
            give_up(r, ds, good, ms, rs, &flat);
            return -1;
        }
        rb_stability st;
        rb_integrator_chosen(ds, &st);
        /* an undamped bushing mode on the imaginary axis, beyond the stabilized table's thin
         * strip there: more substeps before settling (V4), or a refusal when they were fixed */
        int uj = -1, ud = -1;
        double w = rb_undamped_mode(ms, &uj, &ud), hs = ms->integ.dt / st.substeps;
        if (st.stages > 0 && hs * w > RB_UNDAMPED_H_OMEGA) {
            static const char *const dname[RB_DIR_COUNT] = {"radial", "axial", "tilt", "torsion"};
            int need = (int)ceil(ms->integ.dt * w / RB_UNDAMPED_H_OMEGA);
            char why[512];
            snprintf(why, sizeof why,
                     "the undamped %s law '%s' of bushing '%s' (omega ~ sqrt(K / m) = %.0f rad/s) "
                     "gives h omega = %.2f at %g s per substep, above %.1f (the %s table's "
                     "stability strip along the imaginary axis)",
                     dname[ud], ms->law[ms->joint[uj].law[ud]].name, ms->joint[uj].name, w, hs * w,
                     hs, RB_UNDAMPED_H_OMEGA, ms->integ.table);
            drop_attempt(r, ds, good, ms);
            if (forced || need > RB_RUN_MAX_SUBSTEPS) {
                free_road(rs, &flat), rb_run_close(r);
                return rb_error_set(err, scenario_path, 0, 0, "%s; %s", why,
                                    need > RB_RUN_MAX_SUBSTEPS
                                        ? "it needs more than 4 substeps: give the law damping "
                                          "or lower the stiffness"
                                        : "raise --substeps, give the law damping or lower the "
                                          "stiffness");
            }
            snprintf(r->substeps_note, sizeof r->substeps_note, "%s: %d substeps used", why, need);
            o.substeps = need;
            continue;
        }
        int64_t n;
        if (rb_tick_count(r->sc.settle, ms->integ.dt, &n)) {
            double sdt = ms->integ.dt, sset = r->sc.settle; /* rb_run_close clears r */
            give_up(r, ds, good, ms, rs, &flat);
            return rb_error_set(err, scenario_path, 0, 0,
                                "settling %g s at a %g s tick is more than %g ticks", sset, sdt,
                                RB_MAX_TICKS);
        }
        int64_t k = settle(r, ms, ds, n, good, o.cancel);
        if (k == -2) {
            give_up(r, ds, good, ms, rs, &flat);
            return rb_error_set(err, scenario_path, 0, 0, "abandoned while settling");
        }
        if (k >= 0) {
            /* the step diverged: name the mode, then more substeps unless they were fixed */
            char mode[160];
            name_mode(ms, good, 0, mode, sizeof mode);
            if (attempt == 0) {
                first_fail = k, first_n = st.substeps, first_stages = st.stages;
                dt = ms->integ.dt;
                snprintf(first_mode, sizeof first_mode, "%s", mode);
                snprintf(table, sizeof table, "%s", ms->integ.table);
            }
            int next = st.substeps + 1;
            drop_attempt(r, ds, good, ms);
            if (forced || next > RB_RUN_MAX_SUBSTEPS) {
                free_road(rs, &flat), rb_run_close(r);
                return rb_error_set(
                    err, scenario_path, 0, 0,
                    "settling failed at t = %.3f s: the %s step of %g s (%d stages, %d "
                    "substep%s) diverged%s%s%s. A lightly damped stiff mode (a bushing law with "
                    "b = 0 made stiffer, for instance) leaves the table's stability strip, which "
                    "the spectral-radius estimate does not see; %s",
                    (double)first_fail * dt, table, dt / first_n, first_stages, first_n,
                    first_n > 1 ? "s" : "", first_mode[0] ? " (the growing mode moves " : "",
                    first_mode, first_mode[0] ? ")" : "",
                    forced ? "raise --substeps, give the law damping or lower the stiffness"
                           : "more substeps (up to 4) did not help: give the law damping or "
                             "lower the stiffness");
            }
            o.substeps = next;
            continue;
        }
        r->settle_ticks = n;
        r->substeps_raised = attempt > 0 ? st.substeps : 0;
        if (attempt > 0 && first_fail >= 0)
            snprintf(r->substeps_note, sizeof r->substeps_note,
                     "settling diverged at t = %.3f s with %d substep%s%s%s%s: %d substeps used",
                     (double)first_fail * ms->integ.dt, first_n, first_n > 1 ? "s" : "",
                     first_mode[0] ? " (the growing mode moves " : "", first_mode,
                     first_mode[0] ? ")" : "", st.substeps);
        r->settle_speed_error = fabs(r->sc.speed - ds->y[ms->nq + 6 * r->car.chassis]);
        /* start the scenario from the settled state, shifted back so the chassis is at x = 0 */
        memcpy(r->d->y, ds->y, sizeof(double) * (size_t)r->m->ny);
        double dx = ds->y[7 * r->car.chassis];
        for (int b = 0; b < r->m->nbody; b++)
            r->d->y[7 * b] -= dx;
        r->d->t = 0.0;
        rb_data_free(ds), rb_data_free(good), rb_model_free(ms);
        break;
    }
    free_road(rs, &flat);
    if (rb_run_open_odr(r, err)) { /* road: FILE.xodr, and the start on it */
        rb_run_close(r);
        return -1;
    }
    if (rb_integrator_init(r->m, r->d, err)) {
        rb_run_close(r);
        return -1;
    }
    rb_run_systems_restart(r);
    r->steer.live = r->steer.on;
    rb_car_motion_reference(r->m, &r->car, r->d); /* suspension travel from here */
    rb_run_apply_inputs(r);
    return 0;
}

/* ---- outputs ---------------------------------------------------------------------------- */

void rb_car_outputs(const rb_model *m, const rb_car *car, rb_data *d, rb_car_out *o)
{
    memset(o, 0, sizeof *o);
    int c = car->chassis;
    const double *R = d->R + 9 * c;
    o->t = d->t;
    memcpy(o->pos, d->y + 7 * c, sizeof o->pos);
    /* ZYX (yaw-pitch-roll) angles of the chassis */
    o->rpy[0] = atan2(R[7], R[8]);
    o->rpy[1] = -asin(fmax(-1.0, fmin(1.0, R[6])));
    o->rpy[2] = atan2(R[3], R[0]);
    const double *v = d->y + m->nq + 6 * c;
    m3_tmulv(o->vel_b, R, v);
    o->speed = v3_norm(v);
    memcpy(o->acc, d->acc + 6 * c, sizeof o->acc);
    m3_tmulv(o->acc_b, R, o->acc);
    memcpy(o->omega_b, v + 3, sizeof o->omega_b);
    memcpy(o->alpha_b, d->acc + 6 * c + 3, sizeof o->alpha_b);
    for (int k = 0; k < RB_CAR_NRB; k++) {
        int j = car->rb_joint[k];
        if (j < 0) continue;
        const rb_bushing_out *b = &d->bushing[m->joint[j].bushing];
        o->rb[k][0] = b->radial, o->rb[k][1] = fabs(b->axial), o->rb[k][2] = b->tilt;
    }
    for (int k = 0; k < 4; k++) {
        const rb_tire_out *t = &d->tire[car->tire[k]];
        o->wheel_load[k] = t->Fz;
        o->tire_force[k][0] = t->Fx, o->tire_force[k][1] = t->Fy, o->tire_force[k][2] = t->Fz;
        o->aligning_moment[k] = t->Mz;
        int b = car->wheel[k];
        o->wheel_spin[k] = d->y[m->nq + 6 * b + 4]; /* w'_y: the wheel frames' y is the axle */
    }
    for (int k = 0; k < 2; k++) { /* heading of the front tires relative to the chassis x */
        const rb_tire_out *t = &d->tire[car->tire[k]];
        double hb[3];
        m3_tmulv(hb, R, t->heading);
        o->road_wheel_angle[k] = t->contact ? atan2(hb[1], hb[0]) : 0.0;
    }
}
