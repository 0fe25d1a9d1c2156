/* rb_brakes.h (server/vehicle): the brake system as its ECU sees it, sampled at the tick: pedal
 * to master-cylinder pressure (booster gain), a proportioning valve on the rear circuit above a
 * knee pressure, a hydraulic lag per wheel, pressure to torque by piston area, pad friction and
 * effective radius; ABS (per-wheel rule-based slip control: pressure rise / hold / dump) and ESC
 * (yaw-rate reference from the single-track model, limited by mu g / v, braking the outer front
 * wheel on oversteer, the inner rear on understeer). Wheels FL, FR, RL, RR (0..3).
 *
 * The vehicle's reference speed, on which ABS's slips and ESC's reference rest, is the ECU's
 * own estimate from the four wheel speeds (each moved to the centre of mass with the yaw rate),
 * the longitudinal accelerometer and whether the wheels are braked (rb_brake_state.v_ref), as
 * real ABS ECUs have no speed sensor; RB_BRAKE_REF_CHASSIS uses the true chassis speed instead
 * (for comparison).
 *
 * Knows no engine, no bus and no file format: the car layer (server/car) reads the YAML and
 * gives the wheel speeds, the accelerometer, yaw rate and steering angle at each tick (and the
 * chassis speed, used only by RB_BRAKE_REF_CHASSIS). */
#ifndef RB_BRAKES_H
#define RB_BRAKES_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

enum { RB_BRAKE_REF_ESTIMATE = 0, RB_BRAKE_REF_CHASSIS };

typedef struct rb_brake_params {
    double p_max;      /* master-cylinder pressure at full pedal (Pa) */
    double knee;       /* proportioning valve: rear = mc up to knee (Pa), then */
    double prop_slope; /*   knee + prop_slope (mc - knee) */
    double tau;        /* hydraulic lag: first-order time constant (s) */
    double gain[2];    /* torque per pressure, front and rear (N m / Pa): 2 mu_pad A r_eff */
    /* ABS */
    double abs_slip_dump, abs_slip_rise; /* slip above: dump; below: rise; between: hold */
    double abs_dump_rate, abs_rise_rate; /* Pa/s */
    double abs_min_speed;                /* m/s: ABS off below */
    /* ESC: the single-track reference r = v delta / (L (1 + K v^2)), |r| <= mu g / v */
    double wheelbase, understeer_k, mu; /* m, s^2/m^2, - */
    double steer_ratio;                 /* hand-wheel angle / road-wheel angle */
    double esc_threshold;               /* rad/s of yaw-rate error before ESC brakes */
    double esc_gain;                    /* Pa per rad/s of error above the threshold */
    double esc_max;                     /* Pa */
    double esc_min_speed;               /* m/s */
    /* reference speed: the estimate (docs/vehicle.md "Brakes", B9) or the chassis's */
    int ref_source;         /* RB_BRAKE_REF_ESTIMATE or RB_BRAKE_REF_CHASSIS */
    double ref_down_time;   /* s: braked, a selected wheel below the prediction pulls it down */
    double ref_down_rate;   /* m/s^2: at most this fast (the accelerometer's error budget) */
    double ref_follow_time; /* s: not braked, the slowest wheel pulls the prediction */
} rb_brake_params;

typedef struct rb_brake_state {
    int abs_on, esc_on; /* switches (SIM_CONTROL) */
    double p[4];        /* wheel-cylinder pressures (Pa) */
    int abs_latch[4];   /* ABS modulating wheel k (from the first dump to full pressure) */
    double p_mc;        /* master cylinder (Pa) */
    double torque[4];   /* brake torque per wheel (N m, >= 0) */
    double slip[4];     /* the ECU's slip estimate */
    double v_ref;       /* the ECU's reference speed (m/s) */
    int have_ref;       /* v_ref started */
    double yaw_ref;     /* ESC's reference (rad/s) */
    int abs_active;     /* bit k: ABS limits wheel k */
    int esc_active;     /* bit k: ESC brakes wheel k */
} rb_brake_state;

typedef struct rb_brake_input {
    double pedal;      /* 0..1 */
    double w[4];       /* wheel spin (rad/s, + rolling forward) */
    double v;          /* chassis forward speed (m/s): the truth, RB_BRAKE_REF_CHASSIS only */
    double yaw_rate;   /* rad/s, + left */
    double steer;      /* hand-wheel angle (rad, + left) */
    double r_wheel;    /* rolling radius (m) */
    double ax;         /* accelerometer: the chassis's specific force along its x (m/s^2) */
    double wheel_y[4]; /* the wheels' lateral positions from the centre of mass (m, + left) */
} rb_brake_input;

/* NULL when consistent, else what is wrong */
const char *rb_brake_check(const rb_brake_params *p);
void rb_brake_reset(const rb_brake_params *p, rb_brake_state *s); /* ABS and ESC on */
/* The reference-speed estimator's tick (rb_brake_step calls it; apart for tests): returns the
 * new s->v_ref. braked: a wheel has brake pressure. */
double rb_brake_ref_speed(const rb_brake_params *p, rb_brake_state *s, const rb_brake_input *in,
                          int braked, double dt);
void rb_brake_step(const rb_brake_params *p, rb_brake_state *s, const rb_brake_input *in,
                   double dt);
/* The pressure the circuit gives wheel k (0, 1 front; 2, 3 rear) at master-cylinder pressure */
double rb_brake_circuit(const rb_brake_params *p, int k, double p_mc);

#ifdef __cplusplus
}
#endif
#endif
