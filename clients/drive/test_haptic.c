/* test_haptic: rtbush-drive's force-feedback path (haptic.c) on a stand-in haptic device (the
 * ffb_ops table; no wheel here, and SDL's virtual joysticks have no haptics): the refusals and
 * what each leaves open, the effect created (constant, from +x, infinite, level 0) and run
 * once, gain 100 and autocentre off only when the device has them, levels sent only on change
 * and retried after a failed update, ffb_level's sign carried to the device (a positive front
 * aligning moment -> a positive level -> the wheel pushed left), and the close sequence. Exit 1
 * on a failure. */
#include <stdio.h>
#include <string.h>

#include "ffb.h"
#include "haptic.h"

static int fails;
#define CHECK(c)                                                                                   \
    do {                                                                                           \
        if (!(c)) printf("FAIL: %s:%d: %s\n", __FILE__, __LINE__, #c), fails++;                    \
    } while (0)

/* the stand-in device */
static struct {
    int init_rc, is_haptic, open_ok, new_rc, run_rc, update_rc;
    unsigned caps;
    int opened, closed, gain, autocenter, gain_calls, autocenter_calls, runs, run_iter;
    int updates, stops, destroys, last_level;
    SDL_HapticEffect created;
    char order[64]; /* o open, n new, r run, u update, s stop, d destroy, c close */
} dev;
static int dummy_device;
#define DEV ((SDL_Haptic *)&dummy_device)
static void note(char c)
{
    size_t n = strlen(dev.order);
    if (n + 1 < sizeof dev.order) dev.order[n] = c;
}
static int m_init(void)
{
    return dev.init_rc;
}
static int m_is_haptic(SDL_Joystick *j)
{
    return j ? dev.is_haptic : 0;
}
static SDL_Haptic *m_open(SDL_Joystick *j)
{
    if (!dev.open_ok) return NULL;
    dev.opened++, note('o');
    return DEV;
}
static unsigned m_query(SDL_Haptic *h)
{
    return h == DEV ? dev.caps : 0;
}
static int m_gain(SDL_Haptic *h, int g)
{
    return dev.gain = g, dev.gain_calls++, 0;
}
static int m_autocenter(SDL_Haptic *h, int a)
{
    return dev.autocenter = a, dev.autocenter_calls++, 0;
}
static int m_new(SDL_Haptic *h, SDL_HapticEffect *e)
{
    note('n');
    dev.created = *e;
    return dev.new_rc;
}
static int m_run(SDL_Haptic *h, int id, Uint32 it)
{
    note('r');
    dev.runs++, dev.run_iter = (int)it;
    return dev.run_rc;
}
static int m_update(SDL_Haptic *h, int id, SDL_HapticEffect *e)
{
    note('u');
    dev.updates++;
    if (!dev.update_rc) dev.last_level = e->constant.level;
    return dev.update_rc;
}
static int m_stop(SDL_Haptic *h, int id)
{
    return note('s'), dev.stops++, 0;
}
static void m_destroy(SDL_Haptic *h, int id)
{
    note('d'), dev.destroys++;
}
static void m_close(SDL_Haptic *h)
{
    note('c'), dev.closed++;
}
static const ffb_ops mock = {m_init, m_is_haptic, m_open,   m_query, m_gain,    m_autocenter,
                             m_new,  m_run,       m_update, m_stop,  m_destroy, m_close};

static void reset_dev(unsigned caps)
{
    memset(&dev, 0, sizeof dev);
    dev.is_haptic = 1, dev.open_ok = 1, dev.new_rc = 7, dev.caps = caps;
}

static SDL_Joystick *const JOY = (SDL_Joystick *)&dummy_device;

int main(void)
{
    ffb_t f;
    const char *why = "";
    const unsigned all = SDL_HAPTIC_CONSTANT | SDL_HAPTIC_GAIN | SDL_HAPTIC_AUTOCENTER;

    /* refusals, each with its reason and nothing left open */
    reset_dev(all);
    CHECK(ffb_open(&f, &mock, NULL, &why) == -1 && !strcmp(why, "no joystick"));
    dev.init_rc = -1;
    CHECK(ffb_open(&f, &mock, JOY, &why) == -1 && !strcmp(why, "SDL haptic subsystem unavailable"));
    reset_dev(all), dev.is_haptic = 0;
    CHECK(ffb_open(&f, &mock, JOY, &why) == -1 && !strcmp(why, "joystick has no haptic device"));
    CHECK(dev.opened == 0);
    reset_dev(all), dev.open_ok = 0;
    CHECK(ffb_open(&f, &mock, JOY, &why) == -1 && !strcmp(why, "cannot open haptic device"));
    reset_dev(SDL_HAPTIC_SINE | SDL_HAPTIC_GAIN);
    CHECK(ffb_open(&f, &mock, JOY, &why) == -1 &&
          !strcmp(why, "haptic device has no constant-force effect"));
    CHECK(!strcmp(dev.order, "oc") && f.h == NULL && dev.gain_calls == 0);
    reset_dev(all), dev.new_rc = -1;
    CHECK(ffb_open(&f, &mock, JOY, &why) == -1 &&
          !strcmp(why, "cannot start the constant-force effect"));
    CHECK(!strcmp(dev.order, "onc") && f.h == NULL && f.id == -1); /* no effect to destroy */
    reset_dev(all), dev.run_rc = -1;
    CHECK(ffb_open(&f, &mock, JOY, &why) == -1 && !strcmp(dev.order, "onrdc") && f.h == NULL);
    ffb_set(&f, 1000); /* closed: nothing happens */
    ffb_close(&f);
    CHECK(dev.updates == 0 && dev.closed == 1);

    /* a device with everything */
    reset_dev(all);
    CHECK(ffb_open(&f, &mock, JOY, &why) == 0 && f.h == DEV && f.id == 7);
    CHECK(dev.gain_calls == 1 && dev.gain == 100);
    CHECK(dev.autocenter_calls == 1 && dev.autocenter == 0);
    CHECK(dev.created.type == SDL_HAPTIC_CONSTANT);
    CHECK(dev.created.constant.direction.type == SDL_HAPTIC_CARTESIAN);
    CHECK(dev.created.constant.direction.dir[0] == 1 &&
          dev.created.constant.direction.dir[1] == 0 && dev.created.constant.direction.dir[2] == 0);
    CHECK(dev.created.constant.length == SDL_HAPTIC_INFINITY);
    CHECK(dev.created.constant.level == 0);
    CHECK(dev.runs == 1 && dev.run_iter == 1 && !strcmp(dev.order, "onr"));
    /* levels: 7.5 N m of the 30 N m full scale, positive (turning the road wheels left) ->
     * 8192 (ffb.h: 8191.75 rounded) pushing the hand wheel left */
    ffb_set(&f, ffb_level(3.0, 4.5, 1.0, 30.0));
    CHECK(dev.updates == 1 && dev.last_level == 8192 && f.level == 8192);
    ffb_set(&f, 8192); /* unchanged: not sent */
    CHECK(dev.updates == 1);
    ffb_set(&f, ffb_level(-100, -100, 1.0, 30.0)); /* saturated, to the right */
    CHECK(dev.updates == 2 && dev.last_level == -32767);
    dev.update_rc = -1; /* a failed update is not taken as the device's level: retried */
    ffb_set(&f, 0);
    CHECK(dev.updates == 3 && f.level == -32767);
    dev.update_rc = 0;
    ffb_set(&f, 0);
    CHECK(dev.updates == 4 && dev.last_level == 0 && f.level == 0);
    ffb_close(&f);
    CHECK(!strcmp(dev.order, "onruuuusdc") && f.h == NULL);
    ffb_close(&f); /* again: nothing */
    CHECK(dev.closed == 1 && dev.stops == 1 && dev.destroys == 1);

    /* a device without gain or autocentre control: neither is touched */
    reset_dev(SDL_HAPTIC_CONSTANT);
    CHECK(ffb_open(&f, &mock, JOY, &why) == 0);
    CHECK(dev.gain_calls == 0 && dev.autocenter_calls == 0);
    ffb_close(&f);

    printf("%s\n", fails ? "test_haptic: FAIL" : "test_haptic: ok");
    return fails != 0;
}
