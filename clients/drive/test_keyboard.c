/* test_keyboard: rtbush-drive's keyboard driver (keyboard.h) with the default controls (steer
 * rate 2 rad/s, return time constant 0.25 s, limit 1.5 rad, pedal rate 4 1/s), stepped at 2 ms
 * as the drive's loop does: left steers left (positive) at the rate, the limit holds, a release
 * returns to centre as a exp(-t / 0.25) (at one time constant: 1/e of the release angle,
 * to 1e-12), monotone, with no step above a h / tau, 0 after 0.25 ln(1e4 a) s; right is
 * the mirror image; both arrows held count as none; the pedals ramp and clamp. Exit 1 on a
 * failure. */
#include <math.h>
#include <stdio.h>

#include "keyboard.h"

static int fails;
static void near(const char *what, double got, double want, double tol)
{
    if (!(fabs(got - want) <= tol)) {
        printf("FAIL: %s = %.15g, want %.15g (tol %g)\n", what, got, want, tol);
        fails++;
    }
}

/* n steps of h seconds; the largest |change| of the steering per step, and whether it stayed
 * on one side of its start (monotone). */
static double run(kb_state *k, const controls_t *c, int n, double h, int *monotone)
{
    double big = 0, prev = k->steer;
    int dir = 0;
    *monotone = 1;
    for (int i = 0; i < n; i++) {
        kb_step(k, c, h);
        double d = k->steer - prev;
        if (fabs(d) > big) big = fabs(d);
        int s = (d > 0) - (d < 0);
        if (s && dir && s != dir) *monotone = 0;
        if (s) dir = s;
        prev = k->steer;
    }
    return big;
}

int main(void)
{
    controls_t c;
    controls_default(&c);
    const double h = 0.002;
    int mono;
    kb_state k;
    kb_init(&k);
    run(&k, &c, 100, h, &mono);
    near("no key: centred", k.steer, 0, 0);
    if (k.used) printf("FAIL: used without a key\n"), fails++;

    /* left held 0.5 s: +2 rad/s x 0.5 s = 1.0 rad (250 steps of 2 ms: sum roundoff ~1e-15) */
    kb_set(&k, KB_LEFT, 1);
    double step = run(&k, &c, 250, h, &mono);
    near("left 0.5 s", k.steer, 1.0, 1e-12);
    near("left: per-step change = rate x 2 ms", step, c.kb_steer_rate * h, 1e-12);
    if (!k.used) printf("FAIL: not marked used\n"), fails++;
    /* released: after one time constant (125 steps of 2 ms) 1/e of 1.0; the product of 125
     * factors exp(-h/tau) is exp(-1) to a few ulps */
    kb_set(&k, KB_LEFT, 0);
    step = run(&k, &c, 125, h, &mono);
    near("released 0.25 s: 1/e", k.steer, exp(-1.0), 1e-12);
    if (!mono) printf("FAIL: return not monotone\n"), fails++;
    /* smooth: the largest step is the first, a (1 - exp(-h/tau)) = 0.008 rad: no jump, the
     * return rate is at most a / tau (4 rad/s from 1 rad) */
    near("largest return step", step, 1.0 * (1 - exp(-h / c.kb_return_time)), 1e-12);
    if (!(step <= 1.0 / c.kb_return_time * h))
        printf("FAIL: return step %g > a h / tau\n", step), fails++;
    /* 0.5 s after release: e^-2; it never crosses 0 */
    run(&k, &c, 125, h, &mono);
    near("released 0.5 s: 1/e^2", k.steer, exp(-2.0), 1e-12);
    /* centred exactly once below 1e-4 rad: 1.0 e^(-t/0.25) < 1e-4 at t = 0.25 ln 1e4 = 2.30 s */
    int n0 = 0;
    while (k.steer != 0 && n0 < 10000)
        kb_step(&k, &c, h), n0++;
    near("centred at (s after release)", 0.5 + n0 * h, 0.25 * log(1e4), 2 * h);
    if (k.steer != 0) printf("FAIL: not centred\n"), fails++;

    /* the limit: left held 1 s from centre stops at 1.5 rad */
    kb_set(&k, KB_LEFT, 1);
    run(&k, &c, 500, h, &mono);
    near("left limit", k.steer, c.kb_max_angle_rad, 0);
    /* both held: returns as with none */
    kb_set(&k, KB_RIGHT, 1);
    run(&k, &c, 125, h, &mono);
    near("both held: returns", k.steer, 1.5 * exp(-1.0), 1e-12);
    /* right only: the mirror image of left, from the current angle down through 0 */
    kb_set(&k, KB_LEFT, 0);
    double a = k.steer;
    run(&k, &c, 250, h, &mono);
    near("right 0.5 s", k.steer, a - 1.0, 1e-12);
    kb_set(&k, KB_RIGHT, 0);
    double b = k.steer;
    run(&k, &c, 125, h, &mono);
    near("right released 0.25 s", k.steer, b * exp(-1.0), 1e-12);

    /* pedals: up 0.1 s -> 0.4, 0.5 s -> clamped at 1; released 0.1 s -> 0.6; down likewise */
    kb_state p;
    kb_init(&p);
    kb_set(&p, KB_UP, 1);
    run(&p, &c, 50, h, &mono);
    near("throttle 0.1 s", p.throttle, 0.4, 1e-12);
    run(&p, &c, 200, h, &mono);
    near("throttle clamp", p.throttle, 1, 0);
    kb_set(&p, KB_UP, 0);
    kb_set(&p, KB_DOWN, 1);
    run(&p, &c, 50, h, &mono);
    near("throttle released 0.1 s", p.throttle, 0.6, 1e-12);
    near("brake 0.1 s", p.brake, 0.4, 1e-12);
    near("steer untouched by pedals", p.steer, 0, 0);
    if (kb_key_by_name("left") != KB_LEFT || kb_key_by_name("down") != KB_DOWN ||
        kb_key_by_name("space") != -1)
        printf("FAIL: kb_key_by_name\n"), fails++;
    printf("%s\n", fails ? "test_keyboard: FAIL" : "test_keyboard: ok");
    return fails != 0;
}
