/* haptic.h: rtbush-drive's force feedback on a joystick's haptic device: one SDL_HAPTIC_CONSTANT
 * effect, started once, whose level follows ffb_level (ffb.h). The SDL haptic calls go through a
 * table (ffb_ops) so that tests can stand in a device (test_haptic.c); the program uses
 * ffb_sdl_ops. */
#ifndef RTBUSH_DRIVE_HAPTIC_H
#define RTBUSH_DRIVE_HAPTIC_H
#include <SDL.h>

typedef struct ffb_ops {
    int (*init)(void); /* the haptic subsystem: 0 when it is (or could be) initialised */
    int (*is_haptic)(SDL_Joystick *j); /* SDL_JoystickIsHaptic: 1 yes */
    SDL_Haptic *(*open)(SDL_Joystick *j);
    unsigned (*query)(SDL_Haptic *h);
    int (*set_gain)(SDL_Haptic *h, int gain);
    int (*set_autocenter)(SDL_Haptic *h, int autocenter);
    int (*new_effect)(SDL_Haptic *h, SDL_HapticEffect *e);
    int (*run_effect)(SDL_Haptic *h, int id, Uint32 iterations);
    int (*update_effect)(SDL_Haptic *h, int id, SDL_HapticEffect *e);
    int (*stop_effect)(SDL_Haptic *h, int id);
    void (*destroy_effect)(SDL_Haptic *h, int id);
    void (*close)(SDL_Haptic *h);
} ffb_ops;
extern const ffb_ops ffb_sdl_ops;

typedef struct {
    const ffb_ops *ops;
    SDL_Haptic *h; /* NULL: no force feedback */
    int id;        /* effect id, -1 without */
    int level;     /* last level the device took */
    SDL_HapticEffect eff;
} ffb_t;

/* Open force feedback on joy: the device must have a constant-force effect; its gain is set to
 * 100 and autocentre off when it has them (the tires centre the wheel); the effect (from +x, so a
 * positive level pushes the wheel to the left; infinite length; level 0) is created and run
 * once. 0, or -1 with the reason in why (and nothing left open). */
int ffb_open(ffb_t *f, const ffb_ops *ops, SDL_Joystick *joy, const char **why);
/* Send level (-32767..32767) when it differs from the last one the device took. */
void ffb_set(ffb_t *f, int level);
/* Stop and destroy the effect, close the device (again: nothing). */
void ffb_close(ffb_t *f);
#endif
