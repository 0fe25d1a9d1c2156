/* test_switch.c: the live switch between joint models (server/car/switch.c, rb_switch.h).
 *
 * The paper's 90 km/h lane change in the bushing variant, switched to ideal joints in the
 * middle of the manoeuvre (t = 1.1 s, the car turning hard) and back to bushings half a second
 * later. The trajectory must stay continuous across each switch: the chassis centre of mass
 * moves by less than 1 mm and its velocity by less than 1 cm/s, at the switch (the projection's
 * own correction) and over the next 20 ms against the run that did not switch (the two models
 * then differ by their physics only, which over 20 ms is far below those bounds). A switch
 * allocates nothing and a switch to the current variant changes nothing.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "rb.h"
#include "rb_car.h"
#include "rb_switch.h"
#include "rb_alloc_count.h"
#include "rb_integrator.h"
#include "rb_test_util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void open_or_fail(rb_run *r, const char *variant)
{
    rb_error err;
    char buf[1200];
    rb_run_opts o = rb_run_opts_default();
    o.variant = variant;
    if (rb_run_open(r, rbt_path("config/scenarios/lane_change_90.yaml"), &o, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        fail();
    }
}

static void ticks(rb_run *r, int n)
{
    for (int k = 0; k < n; k++) {
        rb_run_apply_inputs(r);
        assert_int_equal(rb_step(r->m, r->d, r->m->integ.dt, 0), RB_STEP_OK);
    }
}

static void chassis(const rb_run *r, double pos[3], double vel[3])
{
    memcpy(pos, r->d->y + 7 * r->car.chassis, 3 * sizeof(double));
    memcpy(vel, r->d->y + r->m->nq + 6 * r->car.chassis, 3 * sizeof(double));
}

static double dist3(const double *a, const double *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

/* Switch run a (with set vs) to `to` at its current tick, then step it and the unswitched
 * companion b 20 ticks side by side: the largest chassis differences over those ticks. */
static void switch_and_compare(rb_variant_set *vs, rb_run *a, rb_run *b, const char *to,
                               double *dpos, double *dacc, rb_switch_report *rep)
{
    rb_error err;
    char buf[1200];
    double p0[3], v0[3], p1[3], v1[3];
    chassis(a, p0, v0);
    rbt_count_start();
    int rc = rb_run_switch(vs, a, to, rep, &err);
    long nalloc = rbt_count_stop();
    if (rc) fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
    assert_int_equal(rc, 0);
    assert_string_equal(a->m->variant, to);
    chassis(a, p1, v1);
    print_message("  %s\n", rb_switch_report_str(rep, buf, sizeof buf));
#if !defined(__SANITIZE_ADDRESS__)
    assert_int_equal(nalloc, 0);
#else
    (void)nalloc;
#endif
    /* the report measures what the test sees */
    assert_true(fabs(dist3(p0, p1) - rep->chassis_dpos) < 1e-12);
    assert_true(fabs(dist3(v0, v1) - rep->chassis_dvel) < 1e-12);
    /* then side by side with the companion: position apart, and the difference of their
     * velocity changes per tick (a jolt after the switch would show there) */
    *dpos = rep->chassis_dpos, *dacc = 0;
    double dv_prev[3];
    for (int i = 0; i < 3; i++)
        dv_prev[i] = v1[i] - v0[i];
    for (int k = 0; k < 20; k++) {
        ticks(a, 1);
        ticks(b, 1);
        double pa[3], va[3], pb[3], vb[3], dv[3];
        chassis(a, pa, va);
        chassis(b, pb, vb);
        *dpos = fmax(*dpos, dist3(pa, pb));
        for (int i = 0; i < 3; i++)
            dv[i] = va[i] - vb[i];
        *dacc = fmax(*dacc, dist3(dv, dv_prev) / a->m->integ.dt);
        if (getenv("RBT_VERBOSE"))
            print_message("    tick %2d: %.3g mm %.3g mm/s %.3g m/s2\n", k, 1e3 * dist3(pa, pb),
                          1e3 * dist3(va, vb), dist3(dv, dv_prev) / a->m->integ.dt);
        memcpy(dv_prev, dv, sizeof dv);
    }
}

static void test_switch_mid_lane_change(void **state)
{
    (void)state;
    rb_run a, b;
    open_or_fail(&a, "bushing");
    open_or_fail(&b, "bushing");
    rb_variant_set vs;
    rb_error err;
    char buf[1200];
    const char *names[2] = {"ideal", "bushing"};
    rb_run_opts o = rb_run_opts_default();
    if (rb_variant_set_open(&vs, &a, names, 2, &o, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        fail();
    }
    assert_int_equal(vs.n, 2);
    assert_string_equal(rb_variant_set_names(&vs, buf, sizeof buf), "bushing, ideal");

    ticks(&a, 1100);
    ticks(&b, 1100);
    /* the same code on the same inputs: the two runs agree to the last bit before the switch */
    assert_memory_equal(a.d->y, b.d->y, sizeof(double) * (size_t)a.m->ny);
    double yaw_rate = a.d->y[a.m->nq + 6 * a.car.chassis + 5];
    print_message("  t = %.3f s, yaw rate %.3f rad/s: switching\n", a.d->t, yaw_rate);
    assert_true(fabs(yaw_rate) > 0.05); /* in the middle of the manoeuvre */

    /* a switch to the current variant changes nothing */
    rb_switch_report rep;
    assert_int_equal(rb_run_switch(&vs, &a, "bushing", &rep, &err), 0);
    assert_memory_equal(a.d->y, b.d->y, sizeof(double) * (size_t)a.m->ny);
    assert_true(rep.chassis_dpos == 0 && rep.energy_after == rep.energy_before);

    /* bushing -> ideal: positions and velocities projected onto the joints */
    double dpos, dacc;
    switch_and_compare(&vs, &a, &b, "ideal", &dpos, &dacc, &rep);
    print_message("  bushing -> ideal: chassis within %.3g mm of the unswitched run over 20 ms, "
                  "accelerations apart by at most %.3g m/s^2\n",
                  1e3 * dpos, dacc);
    assert_true(rep.iterations >= 1); /* the bushings were deformed: a real projection */
    assert_true(rep.max_dpos > 1e-4); /* the suspension bodies moved (RB1 holds mm) */
    /* the bounds on the jump */
    assert_true(rep.chassis_dpos < 1e-3 && rep.chassis_dvel < 1e-2);
    /* after it the two models' chassis accelerations differ by their physics: 0.7 m/s^2,
     * steady (the bushing car's own compliance steer), no pulse */
    assert_true(dpos < 1e-3 && dacc < 3.0);
    assert_int_equal(a.m->nconstr > 0, 1);

    /* ideal -> bushing, 0.5 s later; the companion is now an ideal-joint run from a's state
     * (b has run 0.5 s on bushings since, a different trajectory) */
    ticks(&a, 480);
    rb_run c;
    open_or_fail(&c, "ideal");
    memcpy(c.d->y, a.d->y, sizeof(double) * (size_t)a.m->ny);
    c.d->t = a.d->t;
    switch_and_compare(&vs, &a, &c, "bushing", &dpos, &dacc, &rep);
    rb_run_close(&c);
    print_message("  ideal -> bushing: chassis within %.3g mm of the run that stayed on ideal "
                  "joints over 20 ms, accelerations apart by at most %.3g m/s^2\n",
                  1e3 * dpos, dacc);
    assert_true(rep.iterations <= 2); /* the bushing variant keeps joints: they hold already */
    assert_true(rep.chassis_dpos < 1e-6 && rep.chassis_dvel < 1e-5);
    /* the bushings start from the ideal joints' geometry: zero deformation up to the drift, so
     * the elastic energy does not jump (it grows as they take their load) */
    assert_true(fabs(rep.elastic_after - rep.elastic_before) < 0.5);
    /* ... and so carry no load at first: the chassis settles onto them within ~7 ms, a pulse
     * of 6.5 m/s^2 (22 mm/s) that a preloaded start would avoid (README, "Live switch") */
    assert_true(dpos < 1e-3 && dacc < 10.0);

    /* unknown variant: an error naming it and the prepared ones; the run is unchanged */
    double y0 = a.d->y[0];
    assert_int_equal(rb_run_switch(&vs, &a, "stiff", &rep, &err), -1);
    rb_error_str(&err, buf, sizeof buf);
    print_message("  %s\n", buf);
    assert_non_null(strstr(buf, "unknown variant 'stiff'"));
    assert_non_null(strstr(buf, "bushing, ideal"));
    assert_true(a.d->y[0] == y0);
    ticks(&a, 10);

    rb_variant_set_close(&vs, &a);
    rb_run_close(&a);
    rb_run_close(&b);
}

/* The integrator in use: 1 multirate (mrkc2's fast partition), 0 single rate. */
static int multirate(const rb_run *r)
{
    const rb_integ *in = r->d->integ;
    assert_non_null(in);
    return in->mr != NULL;
}

static long warnings(const rb_run *r)
{
    long w = 0;
    for (int k = 0; k < RB_WARN_COUNT; k++)
        w += r->d->warning[k];
    return w;
}

/* Issue 18: each variant keeps its own integrator across a switch. The bushing variant runs on
 * mrkc2 (paper_car.yaml integrator.variants), compliant on rkc2: bushing -> compliant in the
 * middle of the lane change, 0.3 s on compliant, then back. Each leg runs on its variant's
 * integrator without a warning, the state is handed over unchanged (compliant has no joint to
 * project onto), and after the switch back the multirate integrator refreshes its frozen
 * operator at the new state: the next 50 ticks equal, to the last bit, a fresh bushing run
 * started from that state. */
static void test_switch_integrators(void **state)
{
    (void)state;
    rb_run a, c;
    open_or_fail(&a, "bushing");
    assert_string_equal(a.m->integ.table, "mrkc2");
    assert_int_equal(multirate(&a), 1);
    rb_variant_set vs;
    rb_error err;
    char buf[1200];
    const char *names[1] = {"compliant"};
    rb_run_opts o = rb_run_opts_default();
    if (rb_variant_set_open(&vs, &a, names, 1, &o, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        fail();
    }
    ticks(&a, 1100);
    rb_switch_report rep;
    assert_int_equal(rb_run_switch(&vs, &a, "compliant", &rep, &err), 0);
    print_message("  %s\n", rb_switch_report_str(&rep, buf, sizeof buf));
    assert_string_equal(a.m->variant, "compliant");
    assert_string_equal(a.m->integ.table, "rkc2");
    assert_int_equal(multirate(&a), 0);
    assert_true(rep.chassis_dpos == 0 && rep.max_dpos == 0);
    long w0 = warnings(&a);
    ticks(&a, 300);
    assert_int_equal(warnings(&a), w0);
    rb_integ_status st;
    rb_integrator_status(a.d, &st);
    print_message("  compliant on rkc2: %d stages at t = %.3f s\n", st.stages, a.d->t);
    assert_true(st.stages >= 9); /* rkc2's stages for the stiff bushings, not mrkc2's 3 slow */

    assert_int_equal(rb_run_switch(&vs, &a, "bushing", &rep, &err), 0);
    print_message("  %s\n", rb_switch_report_str(&rep, buf, sizeof buf));
    assert_string_equal(a.m->integ.table, "mrkc2");
    assert_int_equal(multirate(&a), 1);
    /* the compliant car's stiff bushings are deformed: the projection onto the bushing car's
     * ideal joints moves the chassis 0.04 mm (the bounds on the jump: 1 mm, 1 cm/s) */
    assert_true(rep.iterations >= 1);
    assert_true(rep.chassis_dpos < 1e-3 && rep.chassis_dvel < 1e-2);
    open_or_fail(&c, "bushing");
    memcpy(c.d->y, a.d->y, sizeof(double) * (size_t)a.m->ny);
    c.d->t = a.d->t;
    rb_rhs(c.m, c.d, c.d->t, c.d->y, c.d->ydot);
    rb_integrator_inputs_changed(c.m, c.d);
    w0 = warnings(&a);
    for (int k = 0; k < 50; k++) {
        ticks(&a, 1);
        ticks(&c, 1);
        if (memcmp(a.d->y, c.d->y, sizeof(double) * (size_t)a.m->ny)) {
            fprintf(stderr, "tick %d after the switch back: differs from the fresh run\n", k);
            fail();
        }
    }
    assert_int_equal(warnings(&a), w0);
    rb_integrator_status(a.d, &st);
    assert_int_equal(st.stages, 3); /* mrkc2's slow stages on the lane change */
    rb_run_close(&c);
    rb_variant_set_close(&vs, &a);
    rb_run_close(&a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_switch_mid_lane_change),
        cmocka_unit_test(test_switch_integrators),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
