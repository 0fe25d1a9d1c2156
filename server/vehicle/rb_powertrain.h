/* rb_powertrain.h (server/vehicle): the car's powertrain as an ECU sees it, sampled at the tick:
 * engine torque map (speed x throttle table) with idle controller and rev limiter, engine and
 * driveline inertia, a friction clutch (pedal and automatic launch), a gearbox (manual, or
 * automatic with a shift schedule, shift time with torque interruption), final drive, an open or
 * limited-slip differential, and the aerodynamic drag and lift of the body.
 *
 * Knows no engine, no bus and no file format: the car layer (server/car) reads the YAML
 * (powertrain_load.c), gives the wheel speeds and the chassis speed at the start of each tick and
 * applies the wheel torques and the aero forces over the tick (docs/vehicle.md, "Powertrain").
 *
 * Engine speed: with the clutch locked it is the driven side's speed (the wheels' mean spin
 * times the gear and final-drive ratios), and the engine's inertia is a driveline rotor on the
 * driven wheels' spins, I_e (i_g i_f)^2 / 4 on (w_FL + w_FR)^2 / 2 (spin_inertia, which the
 * car layer hands to the multibody's rb_spin_coupling: exact in the mass matrix, so it holds
 * back a spinning wheel). With the clutch slipping the engine speed is its own state,
 * integrated at the tick under the engine torque and the clutch's Coulomb torque. No
 * allocation; no state outside rb_powertrain. */
#ifndef RB_POWERTRAIN_H
#define RB_POWERTRAIN_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RB_PT_MAX_SPEEDS   24 /* torque-map speed nodes */
#define RB_PT_MAX_THROTTLE 8  /* torque-map throttle nodes */
#define RB_PT_MAX_GEARS    8  /* forward gears */

/* DRIVER_INPUT's gear (msgs/rtbush/driver_input_t.lcm): -1 reverse, 0 neutral, 1..N a manual
 * gear (any of them is D on an automatic gearbox), RB_PT_GEAR_AUTO automatic drive on either. */
#define RB_PT_GEAR_AUTO 100

enum { RB_PT_DIFF_OPEN = 0, RB_PT_DIFF_LSD };
enum { RB_PT_MANUAL = 0, RB_PT_AUTOMATIC };

typedef struct rb_pt_params {
    /* engine: torque T(w, u) bilinear in the table (N m), rad/s nodes increasing, throttle
     * nodes 0..1 increasing; below the first / above the last node the end values */
    int nspeed, nthrottle;
    double map_speed[RB_PT_MAX_SPEEDS];
    double map_throttle[RB_PT_MAX_THROTTLE];
    double map_torque[RB_PT_MAX_THROTTLE][RB_PT_MAX_SPEEDS];
    double idle_speed;        /* rad/s: the idle controller's target */
    double idle_kp, idle_ki;  /* throttle per rad/s, throttle per rad */
    double idle_max_throttle; /* the idle controller's authority (0..1) */
    double limit_speed;       /* rad/s: fuel cut above, resumed below limit - limit_band */
    double limit_band;        /* rad/s */
    double inertia;           /* engine + flywheel + clutch disc + gearbox input (kg m^2) */
    /* clutch: capacity engagement x max_torque; engagement (1 - pedal) x launch(w_engine) */
    double clutch_max_torque;                /* N m */
    int auto_launch;                         /* 1: engagement also ramps with the engine speed */
    double launch_speed_lo, launch_speed_hi; /* rad/s: launch engagement 0 .. 1 */
    /* gearbox and final drive */
    int mode; /* RB_PT_MANUAL or RB_PT_AUTOMATIC */
    int ngear;
    double ratio[RB_PT_MAX_GEARS]; /* 1st .. Nth, > 0 */
    double reverse_ratio;          /* > 0 (the sign is the gear's) */
    double final_drive;
    double efficiency; /* gearbox x final drive, on driving torque */
    double shift_time; /* s of torque interruption per shift */
    /* automatic: up/down-shift engine speeds (rad/s) at throttle 0 and 1, linear between */
    double up_speed[2], down_speed[2];
    double shift_lockout; /* s after a shift before the next automatic one */
    /* differential: open, or a clutch-pack LSD: locking torque k_visc |dw| limited to preload +
     * bias |T_in|, from the faster wheel to the slower */
    int diff;
    double lsd_preload, lsd_bias, lsd_visc;
    /* aerodynamics: drag 0.5 rho cd_area v^2 against the chassis's forward speed, lift 0.5 rho
     * cl_area v^2 up (negative: downforce), at point (chassis frame, m) */
    double air_density, cd_area, cl_area;
    double aero_point[3];
} rb_pt_params;

typedef struct rb_pt_state {
    double w_engine;   /* rad/s */
    int gear;          /* engaged: -1, 0, 1..N (0 while a shift is under way) */
    int next_gear;     /* a shift's target */
    double shift_left; /* s left of the shift under way */
    double since_shift;
    int locked;      /* clutch locked */
    int fuel_cut;    /* rev limiter */
    double idle_int; /* idle controller integral (throttle) */
    double w_c_prev; /* the clutch's driven side at the previous tick (rad/s) */
    int was_locked;  /* locked over the previous tick, in the present gear */
    /* outputs of the last step */
    double engagement;      /* 0..1 */
    double t_engine;        /* N m, the map's at the effective throttle */
    double t_clutch;        /* N m through the clutch */
    double wheel_torque[2]; /* N m driving the left (FL) and right (FR) driven wheels */
    double drag, lift;      /* N */
    double spin_inertia;    /* kg m^2: the engine's rotor on the driven spins, 0 unless locked */
    double rotor_reaction;  /* N m about the axles (+ the wheels' forward spin), on the body: the
                               housing's reaction less the drive's, I_e alpha_e (i - 1), from the
                               driven side's change over the last tick (locked; else 0) */
    int64_t shifts;         /* shifts done */
} rb_pt_state;

typedef struct rb_pt_input {
    double throttle;   /* 0..1 */
    double clutch;     /* pedal 0 released .. 1 pressed */
    int gear;          /* the driver's request (RB_PT_GEAR_AUTO: automatic drive) */
    double w_wheel[2]; /* driven wheels' spin (rad/s, + rolling forward): left FL, right FR */
    double v;          /* chassis forward speed (m/s) */
} rb_pt_input;

/* Check the parameters: NULL when they are consistent, else a message naming the field. */
const char *rb_pt_check(const rb_pt_params *p);
/* State at rest: engine at idle, neutral, clutch open. */
void rb_pt_reset(const rb_pt_params *p, rb_pt_state *s);
/* One tick of dt: updates s and its outputs (wheel torques, drag, lift). */
void rb_pt_step(const rb_pt_params *p, rb_pt_state *s, const rb_pt_input *in, double dt);
/* The engine map at speed w (rad/s) and throttle u. */
double rb_pt_engine_torque(const rb_pt_params *p, double w, double u);
/* The total ratio (gearbox x final drive, signed) of gear g; 0 in neutral. */
double rb_pt_ratio(const rb_pt_params *p, int g);

#ifdef __cplusplus
}
#endif
#endif
