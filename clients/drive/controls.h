/* controls.h: axis mapping of rtbush-drive, read from controls.yaml. */
#ifndef RTBUSH_DRIVE_CONTROLS_H
#define RTBUSH_DRIVE_CONTROLS_H
#include <stddef.h>

typedef struct {
    int axis;             /* joystick axis index, -1 = not mapped */
    int invert;           /* flip the raw sign before shaping */
    double dead_zone;     /* fraction of the travel (0..0.9) read as 0 */
    double gain;          /* multiplies the shaped value (then clamped to full scale) */
    double curve;         /* exponent on the travel past the dead zone (1 = linear) */
    double max_angle_rad; /* steering only: hand-wheel angle at full deflection */
    int half_range;       /* pedals: 0 = raw -1..1 is 0..1 (triggers), 1 = raw 0..1 is 0..1 */
} axis_map_t;

typedef struct {
    char device[128]; /* substring of the joystick name to pick, "" = first one */
    axis_map_t steering, throttle, brake;
    double kb_steer_rate;    /* rad/s of hand wheel while an arrow is held */
    double kb_return_time;   /* s, time constant of the return to centre */
    double kb_max_angle_rad; /* hand-wheel limit with the keyboard */
    double kb_pedal_rate;    /* 1/s, pedal ramp up and down */
} controls_t;

void controls_default(controls_t *c);
/* 0 or -1 with "file:line:col: message" in err. */
int controls_load(const char *file, controls_t *c, char *err, size_t errlen);
double axis_raw_unit(int raw);
double controls_steer(const axis_map_t *a, int raw); /* rad, positive left */
double controls_pedal(const axis_map_t *a, int raw); /* 0..1 */
int controls_pedal_rest_raw(const axis_map_t *a);
#endif
