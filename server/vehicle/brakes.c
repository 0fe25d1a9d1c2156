/* brakes.c: brake hydraulics, ABS and ESC, one tick at a time (rb_brakes.h, docs/vehicle.md
 * "Brakes"). */
#include "rb_brakes.h"

#include <math.h>
#include <string.h>

static double clampd(double x, double lo, double hi)
{
    return x < lo ? lo : x > hi ? hi : x;
}

const char *rb_brake_check(const rb_brake_params *p)
{
    if (!(p->p_max > 0)) return "p_max must be > 0";
    if (!(p->tau > 0)) return "hydraulic lag must be > 0";
    if (!(p->gain[0] > 0 && p->gain[1] > 0)) return "torque gains must be > 0";
    if (!(p->prop_slope >= 0 && p->prop_slope <= 1)) return "proportioning slope in [0, 1]";
    if (!(p->abs_slip_dump > p->abs_slip_rise)) return "ABS: dump slip above rise slip";
    if (!(p->wheelbase > 0 && p->mu > 0 && p->steer_ratio > 0)) return "ESC: wheelbase, mu, ratio";
    if (!(p->ref_down_time >= 0 && p->ref_follow_time >= 0 && p->ref_down_rate >= 0))
        return "reference speed: time constants and rate >= 0";
    return NULL;
}

void rb_brake_reset(const rb_brake_params *p, rb_brake_state *s)
{
    memset(s, 0, sizeof *s);
    s->abs_on = s->esc_on = 1;
}

double rb_brake_circuit(const rb_brake_params *p, int k, double p_mc)
{
    if (k < 2 || p_mc <= p->knee) return p_mc;
    return p->knee + p->prop_slope * (p_mc - p->knee);
}

/* Reference speed: each wheel's speed moved to the centre of mass, u_k = w_k r + r_z y_k; the
 * prediction v + a_x dt from the accelerometer; corrected towards the fastest wheel when the
 * wheels are braked (a braked wheel runs at or below the car: upwards at once, downwards with
 * ref_down_time and at most ref_down_rate, so that the ABS cycles' dips and locked wheels do not
 * drag it down faster than the accelerometer can be wrong), towards the slowest when not (a driven
 * wheel runs at or above the car, a free one with it: time ref_follow_time). */
double rb_brake_ref_speed(const rb_brake_params *p, rb_brake_state *s, const rb_brake_input *in,
                          int braked, double dt)
{
    double hi = -1e300, lo = 1e300;
    for (int k = 0; k < 4; k++) {
        double u = in->w[k] * in->r_wheel + in->yaw_rate * in->wheel_y[k];
        hi = fmax(hi, u), lo = fmin(lo, u);
    }
    if (!s->have_ref) {
        s->have_ref = 1;
        return s->v_ref = braked ? hi : lo;
    }
    double pred = s->v_ref + in->ax * dt;
    double sel = braked ? hi : lo;
    double tc = braked ? (sel > pred ? 0.0 : p->ref_down_time) : p->ref_follow_time;
    double corr = (sel - pred) * (tc > 0 ? dt / (tc + dt) : 1.0);
    if (braked) corr = fmax(corr, -p->ref_down_rate * dt);
    s->v_ref = pred + corr;
    return s->v_ref;
}

void rb_brake_step(const rb_brake_params *p, rb_brake_state *s, const rb_brake_input *in, double dt)
{
    s->p_mc = clampd(in->pedal, 0, 1) * p->p_max;
    int braked = s->p_mc > 0;
    for (int k = 0; k < 4; k++)
        braked |= s->p[k] > 0.01 * p->p_max;
    double v = rb_brake_ref_speed(p, s, in, braked, dt);
    if (p->ref_source == RB_BRAKE_REF_CHASSIS) v = in->v;
    /* ESC: yaw-rate error against the single-track reference, limited by friction */
    double cmd_esc[4] = {0, 0, 0, 0};
    s->esc_active = 0;
    if (v > 0.1) {
        double delta = in->steer / p->steer_ratio;
        double r = v * delta / (p->wheelbase * (1 + p->understeer_k * v * v));
        double rmax = p->mu * 9.81 / v;
        s->yaw_ref = clampd(r, -rmax, rmax);
    } else {
        s->yaw_ref = 0;
    }
    if (s->esc_on && v > p->esc_min_speed) {
        double e = in->yaw_rate - s->yaw_ref; /* > 0: turning more to the left than wanted */
        double over = fabs(e) - p->esc_threshold;
        if (over > 0) {
            double pe = fmin(p->esc_gain * over, p->esc_max);
            /* a moment against the error: e > 0 needs a clockwise (right) moment, braking a
             * right wheel: FR if the car oversteers in a left turn (the outer front), RR if it
             * understeers in a right turn (the inner rear) */
            int oversteer = (s->yaw_ref >= 0) == (e > 0) && fabs(in->yaw_rate) > fabs(s->yaw_ref);
            int wheel = e > 0 ? (oversteer ? 1 : 3) : (oversteer ? 0 : 2);
            cmd_esc[wheel] = pe;
            s->esc_active |= 1 << wheel;
        }
    }
    /* ABS per wheel: the slip against the chassis speed; the valves dump (slip above
     * abs_slip_dump), hold (between) or let the pressure rise at most abs_rise_rate (below
     * abs_slip_rise) while the wheel is modulated; otherwise the hydraulic lag alone */
    s->abs_active = 0;
    for (int k = 0; k < 4; k++) {
        double cmd = fmax(rb_brake_circuit(p, k, s->p_mc), cmd_esc[k]);
        double vw = in->w[k] * in->r_wheel + in->yaw_rate * in->wheel_y[k];
        s->slip[k] = v > 0.5 ? (v - vw) / v : 0.0;
        double lag = cmd + (s->p[k] - cmd) * exp(-dt / p->tau);
        if (s->abs_on && v > p->abs_min_speed && cmd > 0) {
            if (s->slip[k] > p->abs_slip_dump) {
                s->p[k] = fmax(0.0, s->p[k] - p->abs_dump_rate * dt);
                s->abs_latch[k] = 1;
            } else if (!s->abs_latch[k]) {
                s->p[k] = lag;
            } else if (s->slip[k] < p->abs_slip_rise) {
                s->p[k] = fmin(lag, s->p[k] + p->abs_rise_rate * dt);
                if (s->p[k] >= cmd * 0.98) s->abs_latch[k] = 0;
            } else {
                s->p[k] = fmin(s->p[k], lag); /* hold */
            }
        } else {
            s->p[k] = lag, s->abs_latch[k] = 0;
        }
        if (s->abs_latch[k]) s->abs_active |= 1 << k;
        s->torque[k] = s->p[k] * p->gain[k < 2 ? 0 : 1];
    }
}
