/* rb_car.h: the paper's car on top of the engine: the named parts of config/vehicles/
 * paper_car.yaml, scenarios (vehicle + road + input history + speed), start-up at a rolling
 * speed with static equilibrium, and the outputs the paper plots.
 *
 * Wheel order FL, FR, RL, RR in ISO 8855 terms (left = +y). The paper's "left" bodies (suffix
 * _l) have y < 0 (paper-data A2), so FL is the paper's right front wheel (wheel_front_r).
 */
#ifndef RB_CAR_H
#define RB_CAR_H

#include <math.h>
#include <stdint.h>

#include "rb.h"
#include "rb_brakes.h"     /* the brake system, ABS, ESC (server/vehicle) */
#include "rb_inputs.h"     /* driver input histories (server/io) */
#include "rb_powertrain.h" /* the powertrain's ECU (server/vehicle) */
#include "rb_scenario.h"   /* the scenario file (server/scenario) */
#include "rb_steering.h"   /* the steering system (server/vehicle) */

enum { RB_FL = 0, RB_FR, RB_RL, RB_RR };
/* Bushings reported: RB1, RB2 (joint 5), RB3 (joint 13), each paper-left (_l) and -right (_r). */
enum { RB_CAR_NRB = 6 };

/* the powertrain's input channels in the model (rb_run.pt_in) */
#define RB_PT_NIN 6

typedef struct rb_car {
    int chassis;
    int wheel[4];             /* body indices FL FR RL RR */
    int tire[4];              /* rb_data.tire indices */
    int steer, drive, brake;  /* input channels (-1 when absent) */
    int rb_joint[RB_CAR_NRB]; /* joints rb1_l rb1_r rb2_l rb2_r rb3_l rb3_r (-1 when absent) */
    double r_eff;             /* effective rolling radius for the initial spin (m) */
    double wheel_z0[4];       /* wheel centres' height in the chassis frame at the run's start (the
                                 settled state: rb_car_motion_reference), the zero of the travel (m) */
} rb_car;

/* Find the car's parts by name in a compiled paper-car model. -1 with err when one is missing. */
int rb_car_bind(const rb_model *m, rb_car *car, rb_error *err);
/* Every body moving at V along +x, the wheels spinning at V / r_eff (rolling). */
void rb_car_set_speed(const rb_model *m, const rb_car *car, rb_data *d, double V);

/* rb_scenario, rb_scenario_load, the duration, settle and tick limits: rb_scenario.h */

/* A scenario ready to run: the model (with the scenario's road), its data at t = 0 settled
 * at the scenario speed, and the inputs. */
/* The steering system of a vehicle file's `steering:` section (steering_car.c): the driver's
 * side (server/vehicle) bound to the multibody's rack. Off (on = 0) for the paper's car. */
typedef struct rb_car_steering {
    int on;                          /* the vehicle file has a steering section */
    int live;                        /* set once settling is done: rb_run_set_inputs ticks it */
    rb_steer_params p;               /* parameters (rack mass: the rack body's) */
    rb_steer_state s;                /* the driver's side */
    rb_steer_out out;                /* the last tick's outputs */
    double driver_torque;            /* torque mode: the driver's torque held over the next tick */
    char rack[RB_NAME_MAX];          /* the rack body, on a translational joint to `chassis` */
    char chassis[RB_NAME_MAX];       /* the body the rack slides in */
    char tie_rod[2][RB_NAME_MAX];    /* the tie-rod joints on the rack (ideal) */
    char tie_spring[2][RB_NAME_MAX]; /* their TSDA stand-ins where a variant lacks them, "" */
    double axis[3];                  /* rack axis, chassis frame (unit) */
    int line, col;                   /* where the section is (messages) */
    /* bound to the compiled model */
    int rack_body, chassis_body, tie_joint[2], force_input; /* steer_force input channel */
    int tie_force[2]; /* the TSDA tie rods (force elements) where tie_joint is -1 */
    double rack0[3];  /* the rack's centre in the chassis frame at the model's pose (m) */
} rb_car_steering;

/* The `steering:` section of a vehicle file into st (st->on = 0 when there is none). 0, or -1
 * with err at file:line:col. */
int rb_car_steering_read(const char *vehicle, rb_car_steering *st, rb_error *err);
/* The multibody part added to a loaded spec: the input `steer_force`, the torsion bar (a TSDA
 * from the chassis to the rack, its chassis end driven by the input `steer` times the ratio:
 * stiffness k_tb / ratio^2) and the rack's damper and actuator (the assist and friction). */
int rb_car_steering_add(rb_spec *s, const rb_car_steering *st, rb_error *err);
/* Find the rack, chassis, tie rods and input in a compiled model. */
int rb_car_steering_bind(const rb_model *m, rb_car_steering *st, rb_error *err);
/* The rack's travel, rate and tie-rod force at d's state (after an rhs there). */
void rb_car_steering_rack(const rb_model *m, const rb_car_steering *st, rb_data *d,
                          rb_steer_rack *rk);

typedef struct rb_run {
    rb_scenario sc;
    rb_model *m;
    rb_data *d;
    rb_car car;
    rb_input_series in;
    double settle_speed_error; /* |v - V| at the end of settling (m/s) */
    int64_t settle_ticks;
    /* > 0: settling diverged with the substeps asked for (the file's, or auto) and succeeded
     * with this many, which the run's model now has; substeps_note says what happened */
    int substeps_raised;
    char substeps_note[640];
    /* The powertrain (sc.powertrain names its file; docs/vehicle.md "Powertrain"): the model has
     * per-wheel drive torques on the front wheels and the aero forces on the chassis, stepped at
     * each tick in rb_run_set_inputs from the run's state; off (pt_on 0) for the paper's runs. */
    int pt_on;
    rb_pt_params pt;
    rb_pt_state pts;
    int pt_in[RB_PT_NIN]; /* input channels: drive FL, drive FR, aero along chassis x, along z,
                             the engine rotor's inertia on the front spins, its reaction on the
                             chassis */
    int64_t pt_tick;      /* the last tick stepped (rb_run_set_inputs may be called twice a tick) */
    double drv_clutch;    /* the driver's clutch pedal 0..1 (rb_run_set_driver) */
    int drv_gear; /* the driver's gear (RB_PT_GEAR_AUTO by default: rtbush-batch drives in D) */
    /* The brake system (sc.brakes; docs/vehicle.md "Brakes"): per-wheel friction torques from
     * the hydraulics, ABS and ESC, stepped with the powertrain; the paper's brake input is 0. */
    int br_on;
    rb_brake_params br;
    rb_brake_state brs;
    int br_in[4];          /* input channels of the wheels' brake torques FL FR RL RR */
    int64_t br_tick;       /* the last tick stepped */
    rb_car_steering steer; /* the steering system (steer.on = 0: the steer input drives the rack
                              directly, as the paper's car) */
    /* The scenario's OpenDRIVE network (sc.odr; NULL: none) and the tires' adapter on it
     * (rb_car_road.h, rb_run_open_odr), owned by the run */
    struct rb_odr *odr;
    struct rb_car_road *odr_road;
} rb_run;
/* How to open a run; zero-initialised means "as the files say". */
typedef struct rb_run_opts {
    const char *variant;  /* NULL: the scenario's (or the vehicle's default) */
    const char *table;    /* NULL: the vehicle file's integrator table */
    int substeps, stages; /* -1 (or 0 when the struct is zeroed... use rb_run_opts_default) */
    double stiff_scale;   /* factor on the laws named stiff_* (the compliant variant), 0: 1 */
    double speed;         /* initial speed (m/s) instead of the scenario's; < 0: the scenario's */
    /* Overrides of the bushings' own laws (every law a bushing joint of the variant uses, except
     * the stiff_* laws): rtbush-batch --bushing-stiffness-scale, --damping-scale, --clearance,
     * applied by rb_run_apply_overrides (run_overrides.c). No effect on the ideal variant. */
    double bushing_stiffness_scale; /* factor on their force (k, coefficients, tables); 0: 1 */
    double damping_scale;           /* factor on their damping (b, or a constant c); 0: 1 */
    double clearance;               /* gap (m) of their radial and axial laws; < 0: the file's */
    /* NULL, or a flag another thread sets to abandon rb_run_open (rtbush-server's SET_SCENARIO
     * preparation past control.prepare_timeout_s): checked between the loads and at every
     * settling step; rb_run_open then fails with "abandoned". */
    const _Atomic int *cancel;
    double relaxation_length; /* > 0: every tire's relaxation length (m, rb_tire.h); <= 0: the
                                 file's (the paper's car: 0, steady-state slips) */
    int recheck_every;        /* integrator.recheck_every instead of the file's: N ticks, -1 off (no
                                 running stable-step estimate, the stages of the start); 0: the file's */
    /* non-NULL: add the powertrain's force elements and inputs (rb_run_compile) */
    const rb_pt_params *powertrain;
    int brakes; /* 1: add the brake system's per-wheel friction elements and inputs */
    /* steering system (a vehicle file with a steering section) instead of the file's: */
    int steer_set;    /* 1: steer_mode and steer_assist below apply; 0: the file's */
    int steer_mode;   /* RB_STEER_ANGLE or RB_STEER_TORQUE */
    int steer_assist; /* 0 assist off (a failed EPS), 1 on */
} rb_run_opts;
rb_run_opts rb_run_opts_default(void);
/* Read a powertrain file (format: docs/vehicle.md "Powertrain", speeds in rpm). 0, or -1 with
 * err at file:line:col. */
int rb_powertrain_load(const char *path, rb_pt_params *p, rb_error *err);
/* Read a brake-system file (docs/vehicle.md "Brakes", pressures in bar). 0, or -1 with err. */
int rb_brakes_load(const char *path, rb_brake_params *p, rb_error *err);
/* Switch ABS / ESC (on 0 or 1; < 0: unchanged); no effect without a brake system. */
void rb_run_set_abs_esc(rb_run *r, int abs_on, int esc_on);
/* The systems back to their start (rb_run_open's end, rtbush-server's RESET): the powertrain at
 * idle, or in gear at a rolling start; the brakes released (ABS and ESC switches kept). */
void rb_run_systems_restart(rb_run *r);
/* The driver's clutch pedal (0..1) and gear (msgs/rtbush/driver_input_t.lcm) for the next ticks;
 * no effect without a powertrain. */
void rb_run_set_driver(rb_run *r, double clutch, int gear);
/* 1 when the run has a powertrain: the throttle goes to the engine, the gear to the gearbox */
static inline int rb_run_has_powertrain(const rb_run *r)
{
    return r->pt_on;
}
/* Apply the law overrides of o to a loaded vehicle spec. Returns the number of laws changed. */
int rb_run_apply_overrides(rb_spec *s, const rb_run_opts *o);
/* The vehicle file's variant compiled with a road (NULL: the file's) and the options' table,
 * substeps, stages and law overrides: the model rb_run_open runs. NULL with err. */
rb_model *rb_run_compile(const char *vehicle, const char *variant, const rb_road *road,
                         const rb_run_opts *o, rb_error *err);
/* 0, or -1 with err filled. opts may be NULL (defaults). */
int rb_run_open(rb_run *r, const char *scenario_path, const rb_run_opts *opts, rb_error *err);
/* The same from a scenario given in memory (sc->road "": the vehicle file's own road, flat;
 * sc->inputs "": no driver input). The handling suite (rb_handling.h) opens its runs so. */
int rb_run_open_scenario(rb_run *r, const rb_scenario *sc, const rb_run_opts *opts, rb_error *err);
void rb_run_close(rb_run *r);
/* Hold driver inputs over the tick starting at d->t: values v and rates of (steering-wheel
 * angle, throttle, brake, drive torque); the car's drive torque is drive_torque + throttle
 * times the scenario's max_drive_torque. Tells the integrator the inputs changed. With a
 * powertrain the throttle goes to the engine instead (0..1, the gear is rb_run_set_driver's)
 * and the powertrain steps once per tick (d->t = k dt) here. */
void rb_run_set_inputs(rb_run *r, const double v[4], const double rate[4]);
/* With a steering system, v[0] and rate[0] of rb_run_set_inputs are the driver's hand-wheel
 * angle in angle mode and unused in torque mode, where the driver's torque (N m, left +) is
 * the one given here (held until the next call). */
void rb_run_set_steer_torque(rb_run *r, double torque);
/* Hold the inputs over the tick k starting at d->t (snapped to k dt) as rtbush-server does when
 * the history is replayed in lockstep (input k = rb_inputs_driver_at((k + 1) dt)): linear from
 * input k - 1 to input k, starting from rest (all 0) before input 0, the car's drive torque
 * max_drive_torque x throttle. Bitwise what the server applies while its steering-rate limit
 * (15 rad/s by default) and steering lock are not reached (clients/replay/README.md). */
void rb_run_apply_inputs(rb_run *r);

/* Outputs of the paper's figures at the current state (call after an rhs at that state). */
typedef struct rb_car_out {
    double t;
    double pos[3], rpy[3];      /* chassis CoM (m), roll pitch yaw (rad) */
    double vel_b[3];            /* chassis velocity, chassis frame (m/s) */
    double acc[3];              /* chassis CoM acceleration, world (m/s^2) */
    double acc_b[3];            /* chassis CoM acceleration, chassis frame */
    double omega_b[3];          /* chassis angular velocity, chassis frame (rad/s) */
    double alpha_b[3];          /* chassis angular acceleration, chassis frame (rad/s^2) */
    double speed;               /* |v| (m/s) */
    double rb[RB_CAR_NRB][3];   /* radial (m), tangential = |axial| (m), angular (rad) */
    double wheel_load[4];       /* F_z (N) */
    double tire_force[4][3];    /* F_x, F_y, F_z contact frame (N) */
    double aligning_moment[4];  /* M_z about the road normal, contact frame (N m, left +) */
    double wheel_spin[4];       /* rad/s about the wheel axis */
    double road_wheel_angle[2]; /* front wheels' steer angle about the chassis z (rad, left +) */
} rb_car_out;
void rb_car_outputs(const rb_model *m, const rb_car *car, rb_data *d, rb_car_out *o);

/* What a motion platform and an image generator read each tick (motion.c; MOTION_CUE,
 * docs/motion.md): the chassis' motion at a cueing reference point and the wheels' states.
 * Chassis frame = the chassis body's (ISO 8855: x forward, y left, z up, origin at its CoM). */
typedef struct rb_car_motion {
    rb_point_motion p;     /* the reference point (rb.h): pose, velocity, specific force */
    double omega_b[3];     /* chassis angular velocity, chassis frame (rad/s) */
    double alpha_b[3];     /* chassis angular acceleration, chassis frame (rad/s^2) */
    double wheel_angle[4]; /* spin angle of each wheel about its axle, relative to the
                              chassis, in [-pi, pi) (rad, positive rolling forward) */
    double steer_angle[4]; /* the axle's angle about the chassis z from the chassis y (rad,
                              positive: the wheel turned left; rear wheels: their toe) */
    double susp_travel[4]; /* wheel centre's height in the chassis frame minus its height at
                              the run's start (m, positive in bump: the wheel moved up) */
} rb_car_motion;
/* Record the wheel centres' heights in the chassis frame (the zero of susp_travel) at d. */
void rb_car_motion_reference(const rb_model *m, rb_car *car, const rb_data *d);
/* The motion at reference point ref (chassis frame, from the chassis CoM) at the state of the
 * last right-hand side. */
void rb_car_motion_eval(const rb_model *m, const rb_car *car, const rb_data *d, const double ref[3],
                        rb_car_motion *o);

#endif
