/* powertrain.c: engine map, idle and limiter, clutch, gearbox and shift schedule, differential
 * and aero, one tick at a time (rb_powertrain.h, docs/vehicle.md "Powertrain"). */
#include "rb_powertrain.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

static double clampd(double x, double lo, double hi)
{
    return x < lo ? lo : x > hi ? hi : x;
}

/* index k with x[k] <= v < x[k + 1] and the fraction, clamped to the table's ends */
static int bracket(const double *x, int n, double v, double *f)
{
    if (n < 2 || v <= x[0]) return *f = 0.0, 0;
    if (v >= x[n - 1]) return *f = 1.0, n - 2;
    int k = 0;
    while (k < n - 2 && v >= x[k + 1])
        k++;
    *f = (v - x[k]) / (x[k + 1] - x[k]);
    return k;
}

double rb_pt_engine_torque(const rb_pt_params *p, double w, double u)
{
    double fs, fu;
    int i = bracket(p->map_speed, p->nspeed, w, &fs);
    int j = bracket(p->map_throttle, p->nthrottle, u, &fu);
    int i1 = p->nspeed > 1 ? i + 1 : i, j1 = p->nthrottle > 1 ? j + 1 : j;
    double a = p->map_torque[j][i] + fs * (p->map_torque[j][i1] - p->map_torque[j][i]);
    double b = p->map_torque[j1][i] + fs * (p->map_torque[j1][i1] - p->map_torque[j1][i]);
    return a + fu * (b - a);
}

double rb_pt_ratio(const rb_pt_params *p, int g)
{
    if (g == -1) return -p->reverse_ratio * p->final_drive;
    if (g >= 1 && g <= p->ngear) return p->ratio[g - 1] * p->final_drive;
    return 0.0;
}

const char *rb_pt_check(const rb_pt_params *p)
{
    if (p->nspeed < 2 || p->nspeed > RB_PT_MAX_SPEEDS) return "torque map: 2..24 speed nodes";
    if (p->nthrottle < 2 || p->nthrottle > RB_PT_MAX_THROTTLE)
        return "torque map: 2..8 throttle nodes";
    for (int k = 1; k < p->nspeed; k++)
        if (!(p->map_speed[k] > p->map_speed[k - 1])) return "torque map: speeds must increase";
    for (int k = 1; k < p->nthrottle; k++)
        if (!(p->map_throttle[k] > p->map_throttle[k - 1]))
            return "torque map: throttles must increase";
    if (p->map_throttle[0] != 0.0 || p->map_throttle[p->nthrottle - 1] != 1.0)
        return "torque map: throttles must run from 0 to 1";
    if (!(p->inertia > 0)) return "engine inertia must be > 0";
    if (!(p->idle_speed > 0) || !(p->limit_speed > p->idle_speed))
        return "engine: 0 < idle speed < limit speed";
    if (!(p->ngear >= 1 && p->ngear <= RB_PT_MAX_GEARS)) return "gearbox: 1..8 forward gears";
    for (int k = 0; k < p->ngear; k++)
        if (!(p->ratio[k] > 0)) return "gearbox: ratios must be > 0";
    for (int k = 1; k < p->ngear; k++)
        if (!(p->ratio[k] < p->ratio[k - 1])) return "gearbox: ratios must decrease";
    if (!(p->final_drive > 0) || !(p->reverse_ratio > 0)) return "final drive and reverse > 0";
    if (!(p->efficiency > 0 && p->efficiency <= 1)) return "efficiency must be in (0, 1]";
    if (!(p->clutch_max_torque > 0)) return "clutch max torque must be > 0";
    if (p->auto_launch && !(p->launch_speed_hi > p->launch_speed_lo))
        return "clutch: launch speeds lo < hi";
    for (int k = 0; k < 2; k++)
        if (!(p->up_speed[k] > p->down_speed[k])) return "shift schedule: up speeds > down speeds";
    return NULL;
}

void rb_pt_reset(const rb_pt_params *p, rb_pt_state *s)
{
    memset(s, 0, sizeof *s);
    s->w_engine = p->idle_speed;
    s->since_shift = 1e9;
}

/* the gear the driver or the schedule wants, given the driven side's engine-referred speed */
static int wanted_gear(const rb_pt_params *p, const rb_pt_state *s, const rb_pt_input *in,
                       double w_wheel)
{
    int req = in->gear;
    int autom = req == RB_PT_GEAR_AUTO || (p->mode == RB_PT_AUTOMATIC && req >= 1);
    if (!autom) return req >= -1 && req <= p->ngear ? req : 0;
    int g = s->shift_left > 0 ? s->next_gear : s->gear;
    if (g < 1) return 1; /* from N or R into 1st */
    if (s->since_shift < p->shift_lockout) return g;
    double u = clampd(in->throttle, 0, 1);
    double up = p->up_speed[0] + u * (p->up_speed[1] - p->up_speed[0]);
    double dn = p->down_speed[0] + u * (p->down_speed[1] - p->down_speed[0]);
    double we = w_wheel * rb_pt_ratio(p, g); /* engine speed were the clutch locked */
    if (g < p->ngear && we > up) return g + 1;
    if (g > 1 && we < dn) return g - 1;
    return g;
}

void rb_pt_step(const rb_pt_params *p, rb_pt_state *s, const rb_pt_input *in, double dt)
{
    double w_wheel = 0.5 * (in->w_wheel[0] + in->w_wheel[1]);
    /* gearbox: a shift is a neutral of shift_time, then the clutch takes up the new gear */
    s->since_shift += dt;
    int want = wanted_gear(p, s, in, w_wheel);
    if (s->shift_left > 0) {
        s->next_gear = want;
        s->shift_left -= dt;
        if (s->shift_left <= 0) {
            s->gear = s->next_gear, s->shift_left = 0, s->locked = 0, s->since_shift = 0;
            s->shifts++;
        }
    } else if (want != s->gear) {
        s->next_gear = want, s->gear = 0, s->locked = 0;
        s->shift_left = p->shift_time > 0 ? p->shift_time : dt * 0.5;
        if (p->shift_time <= 0) s->gear = want, s->shift_left = 0, s->shifts++, s->since_shift = 0;
    }
    double ratio = rb_pt_ratio(p, s->gear);
    double w_c = ratio * w_wheel; /* clutch's driven side */
    /* engine: idle controller, limiter, throttle cut during a shift */
    double u = clampd(in->throttle, 0, 1);
    double e = p->idle_speed - s->w_engine;
    double ui = p->idle_kp * e + s->idle_int;
    if (ui > 0 && ui < p->idle_max_throttle) s->idle_int += p->idle_ki * e * dt;
    s->idle_int = clampd(s->idle_int, 0, p->idle_max_throttle);
    ui = clampd(ui, 0, p->idle_max_throttle);
    if (s->w_engine > p->limit_speed) s->fuel_cut = 1;
    if (s->w_engine < p->limit_speed - p->limit_band) s->fuel_cut = 0;
    double ueff = s->shift_left > 0 ? 0.0 : u;
    ueff = fmax(ueff, ui);
    if (s->fuel_cut) ueff = 0;
    double te = rb_pt_engine_torque(p, s->w_engine, ueff);
    s->t_engine = te;
    /* clutch */
    double eng = 1.0 - clampd(in->clutch, 0, 1);
    if (p->auto_launch)
        eng *= clampd(
            (s->w_engine - p->launch_speed_lo) / (p->launch_speed_hi - p->launch_speed_lo), 0, 1);
    if (s->gear == 0) eng = 0;
    s->engagement = eng;
    double cap = eng * p->clutch_max_torque, tc = 0.0;
    int was_locked = s->locked && s->was_locked;
    if (s->locked) {
        /* the torque that keeps it locked: the engine's less what its inertia took over the
         * last tick, I_e dw_c / dt (the driven side's measured change, exact on average) */
        double alpha_e = was_locked ? (w_c - s->w_c_prev) / dt : 0.0;
        tc = te - p->inertia * alpha_e;
        s->rotor_reaction = p->inertia * alpha_e * (ratio - 1.0);
        if (fabs(tc) > cap || cap <= 0)
            s->locked = 0;
        else
            s->w_engine = w_c;
    }
    if (!s->locked) {
        s->rotor_reaction = 0.0;
        double slip = s->w_engine - w_c;
        tc = slip > 0 ? cap : slip < 0 ? -cap : 0.0;
        double w1 = s->w_engine + dt * (te - tc) / p->inertia;
        if (cap > 0 && (w1 - w_c) * slip <= 0) {
            /* the slip crossed zero in the tick: lock if the capacity holds the engine */
            s->locked = fabs(te) <= cap;
            w1 = s->locked ? w_c : w1;
            if (s->locked) tc = te;
        }
        s->w_engine = fmax(w1, 0.0);
    }
    s->was_locked = s->locked, s->w_c_prev = w_c;
    /* locked: the engine torque goes to the wheels and its inertia rides on their spins (the
     * multibody's rotor); slipping: the clutch's torque, no rotor */
    s->spin_inertia = s->locked ? 0.25 * p->inertia * ratio * ratio : 0.0;
    double tdrive = s->locked ? te : tc;
    s->t_clutch = tc;
    /* final drive and differential */
    double tin = tdrive * ratio;
    if (tin * w_wheel > 0) tin *= p->efficiency; /* losses on driving torque */
    double tl = 0.5 * tin, tr = 0.5 * tin;
    if (p->diff == RB_PT_DIFF_LSD) {
        double dw = in->w_wheel[0] - in->w_wheel[1], lim = p->lsd_preload + p->lsd_bias * fabs(tin);
        double lock = clampd(p->lsd_visc * dw, -lim, lim); /* from the faster to the slower */
        tl -= 0.5 * lock, tr += 0.5 * lock;
    }
    s->wheel_torque[0] = tl, s->wheel_torque[1] = tr;
    double q = 0.5 * p->air_density * in->v * fabs(in->v);
    s->drag = p->cd_area * q;
    s->lift = p->cl_area * fabs(q);
}
