/* haptic.c: force feedback through SDL's haptic API (haptic.h). */
#include "haptic.h"

#include <string.h>

static int sdl_init(void)
{
    return SDL_WasInit(SDL_INIT_HAPTIC) ? 0 : SDL_InitSubSystem(SDL_INIT_HAPTIC);
}

static int sdl_is_haptic(SDL_Joystick *j)
{
    return SDL_JoystickIsHaptic(j) == SDL_TRUE;
}

static void sdl_destroy(SDL_Haptic *h, int id)
{
    SDL_HapticDestroyEffect(h, id);
}

const ffb_ops ffb_sdl_ops = {sdl_init,
                             sdl_is_haptic,
                             SDL_HapticOpenFromJoystick,
                             SDL_HapticQuery,
                             SDL_HapticSetGain,
                             SDL_HapticSetAutocenter,
                             SDL_HapticNewEffect,
                             SDL_HapticRunEffect,
                             SDL_HapticUpdateEffect,
                             SDL_HapticStopEffect,
                             sdl_destroy,
                             SDL_HapticClose};

int ffb_open(ffb_t *f, const ffb_ops *ops, SDL_Joystick *joy, const char **why)
{
    f->ops = ops, f->h = NULL, f->id = -1, f->level = 0;
    if (!joy) return *why = "no joystick", -1;
    if (ops->init()) return *why = "SDL haptic subsystem unavailable", -1;
    if (ops->is_haptic(joy) != 1) return *why = "joystick has no haptic device", -1;
    if (!(f->h = ops->open(joy))) return *why = "cannot open haptic device", -1;
    unsigned q = ops->query(f->h);
    if (!(q & SDL_HAPTIC_CONSTANT)) {
        ops->close(f->h);
        f->h = NULL;
        return *why = "haptic device has no constant-force effect", -1;
    }
    if (q & SDL_HAPTIC_GAIN) ops->set_gain(f->h, 100);
    if (q & SDL_HAPTIC_AUTOCENTER) ops->set_autocenter(f->h, 0); /* the tires centre it */
    memset(&f->eff, 0, sizeof f->eff);
    f->eff.type = SDL_HAPTIC_CONSTANT;
    /* SDL's direction is where the force comes from: from +x (the right), so a positive level
     * pushes the wheel to the left */
    f->eff.constant.direction.type = SDL_HAPTIC_CARTESIAN;
    f->eff.constant.direction.dir[0] = 1;
    f->eff.constant.length = SDL_HAPTIC_INFINITY;
    f->eff.constant.level = 0;
    f->id = ops->new_effect(f->h, &f->eff);
    if (f->id < 0 || ops->run_effect(f->h, f->id, 1)) {
        if (f->id >= 0) ops->destroy_effect(f->h, f->id);
        ops->close(f->h);
        f->h = NULL, f->id = -1;
        return *why = "cannot start the constant-force effect", -1;
    }
    return 0;
}

void ffb_set(ffb_t *f, int level)
{
    if (!f->h || level == f->level) return;
    f->eff.constant.level = (Sint16)level;
    if (!f->ops->update_effect(f->h, f->id, &f->eff)) f->level = level;
}

void ffb_close(ffb_t *f)
{
    if (!f->h) return;
    f->ops->stop_effect(f->h, f->id);
    f->ops->destroy_effect(f->h, f->id);
    f->ops->close(f->h);
    f->h = NULL, f->id = -1;
}
