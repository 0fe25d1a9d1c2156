/* keyboard.h: rtbush-drive's keyboard driver, without SDL: which arrows are held, and the
 * hand-wheel angle and pedals they give over time (controls_t's kb_* settings).
 *
 * Left (right) held: the hand wheel turns left, positive (right, negative) at kb_steer_rate
 * rad/s up to +-kb_max_angle_rad. Neither or both held: it returns to centre exponentially,
 * a exp(-t / kb_return_time) from the angle a it had (continuous, monotone, never past 0), and
 * is set to 0 once below 1e-4 rad. Up (down) held: throttle (brake) rises at kb_pedal_rate 1/s
 * up to 1, and falls at that rate to 0 when released. */
#ifndef RTBUSH_DRIVE_KEYBOARD_H
#define RTBUSH_DRIVE_KEYBOARD_H
#include "controls.h"

typedef enum { KB_LEFT, KB_RIGHT, KB_UP, KB_DOWN, KB_NKEYS } kb_key;

typedef struct {
    int held[KB_NKEYS];
    int used; /* an arrow was pressed at least once (the keyboard then takes over) */
    double steer, throttle, brake; /* rad (left +), 0..1, 0..1 */
} kb_state;

void kb_init(kb_state *k);
/* A key went down (down = 1) or up (0); keys other than the arrows are ignored by the caller. */
void kb_set(kb_state *k, kb_key key, int down);
/* Advance by dt seconds (>= 0) with the keys as held. */
void kb_step(kb_state *k, const controls_t *c, double dt);
/* "left", "right", "up", "down" -> the key, -1 otherwise. */
int kb_key_by_name(const char *name);
#endif
