/* rb_inputs.h: driver input histories (server/io, rtbush_io): the scenario input CSV format
 * (time, steering_wheel_angle, throttle, brake, drive_torque), read and checked whole with
 * file:line errors, and the history's values between its rows. The server's car (rb_car.h) and
 * the clients (rtbush-replay) share it, so that they accept the same files. */
#ifndef RB_INPUTS_H
#define RB_INPUTS_H

#include "rb_base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Driver input history: time-sorted samples, linear in between, held beyond the ends. */
typedef struct rb_input_series {
    int n;
    double *t, *steer, *throttle, *brake, *drive_torque;
} rb_input_series;
/* CSV with a header naming its columns: time, steering_wheel_angle (rad), throttle (0..1),
 * brake (0..1), drive_torque (N m at the differential); '#' starts a comment line. Errors name
 * file:line and the field. Nothing is kept on an error. */
int rb_inputs_load_csv(const char *path, rb_input_series *s, rb_error *err);
void rb_inputs_free(rb_input_series *s);
/* Values and slopes at time t. */
void rb_inputs_at(const rb_input_series *s, double t, double v[4], double rate[4]);

/* The history at time t as a driver_input_t carries it to the server: steering-wheel angle,
 * throttle (the drive torque added as drive_torque / max_drive_torque), brake; the pedals
 * clamped to 0..1 as the server clamps them. rtbush-replay sends these, batch runs use them. */
void rb_inputs_driver_at(const rb_input_series *s, double max_drive_torque, double t,
                         double out[3]);
#ifdef __cplusplus
}
#endif
#endif
