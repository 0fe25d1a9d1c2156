/* keyboard.c: the keyboard driver of rtbush-drive (keyboard.h). */
#include "keyboard.h"

#include <math.h>
#include <string.h>

void kb_init(kb_state *k)
{
    memset(k, 0, sizeof *k);
}

void kb_set(kb_state *k, kb_key key, int down)
{
    if (key < 0 || key >= KB_NKEYS) return;
    k->held[key] = down != 0;
    if (down) k->used = 1;
}

static double clamp(double v, double lo, double hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

void kb_step(kb_state *k, const controls_t *c, double dt)
{
    if (!(dt > 0)) return;
    int left = k->held[KB_LEFT], right = k->held[KB_RIGHT];
    if (left != right) {
        k->steer += (left ? 1 : -1) * c->kb_steer_rate * dt;
        k->steer = clamp(k->steer, -c->kb_max_angle_rad, c->kb_max_angle_rad);
    } else {
        k->steer *= exp(-dt / c->kb_return_time); /* smooth return to centre */
        if (fabs(k->steer) < 1e-4) k->steer = 0;
    }
    k->throttle = clamp(k->throttle + (k->held[KB_UP] ? 1 : -1) * c->kb_pedal_rate * dt, 0, 1);
    k->brake = clamp(k->brake + (k->held[KB_DOWN] ? 1 : -1) * c->kb_pedal_rate * dt, 0, 1);
}

int kb_key_by_name(const char *name)
{
    static const char *names[KB_NKEYS] = {"left", "right", "up", "down"};
    for (int i = 0; i < KB_NKEYS; i++)
        if (!strcmp(name, names[i])) return i;
    return -1;
}
