/* test_mrkc.c: the multirate rkc2 integrator (server/engine/mrkc.c, table "mrkc2"): the order
 * of its coupling on a small stiff/non-stiff linear problem, its accuracy against the reference,
 * determinism, no allocation in the step, and the refusals. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb.h"
#include "rb_car.h"
#include "rb_integrator.h"
#include "rb_load.h"
#include "rb_alloc_count.h"
#include "rb_test_util.h"

static void init_or_fail(const rb_model *m, rb_data *d)
{
    rb_error e;
    if (rb_integrator_init(m, d, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        fail();
    }
}

/* Two bodies on a line, no gravity, linear laws (a spherical bushing's Rayleigh damping of a
 * linear law is b k I): "arm" (2 kg) on a stiff, damped anchor to the ground (k = 1.5e6 N/m,
 * b = 0.01 s: eigenvalues near -c/m = -7.5e3 1/s and -k/c = -100 1/s), "mass" (20 kg) on a
 * soft one to the arm (2e4 N/m, b = 2e-3 s: about 32 rad/s). Initial deformations 0.1 mm and
 * 1 cm and a velocity of the mass: a linear ODE with one stiff and one slow mode pair. */
static rb_model *two_mass_model(int stages, double dt)
{
    rb_spec *s = rb_spec_new();
    s->gravity[2] = 0;
    rbt_body(s, "arm", 2.0, 0.01, 0.01, 0.01, 1e-4, 0, 0);
    rbt_body(s, "mass", 20.0, 0.2, 0.2, 0.2, 1e-4 + 0.01, 0, 0);
    int ka = rbt_linear_law(s, "anchor_k", 1.5e6, 0.01);
    int ks = rbt_linear_law(s, "soft_k", 2e4, 2e-3);
    rb_joint *j = rb_spec_add_joint(s, "anchor", RB_JOINT_SPHERICAL, RB_BUSHING, RB_GROUND, 0);
    j->law[RB_DIR_RADIAL] = ka;
    j = rb_spec_add_joint(s, "soft", RB_JOINT_SPHERICAL, RB_BUSHING, 0, 1);
    j->law[RB_DIR_RADIAL] = ks;
    snprintf(s->integ.table, sizeof s->integ.table, "%s", RB_MRKC_NAME);
    s->integ.stages = stages;
    s->integ.substeps = 1;
    s->integ.dt = dt;
    s->integ.safety = 0.8;
    return rbt_compile(s);
}

static void set_two_mass_state(const rb_model *m, rb_data *d)
{
    rb_data_reset(m, d);
    d->y[m->nq + 6 * 1 + 0] = 0.3; /* the mass moves along x at 0.3 m/s */
    d->t = 0;
}

/* The largest position difference of the bodies. */
static double pos_diff(const rb_model *m, const double *a, const double *b)
{
    double e = 0;
    for (int k = 0; k < m->nbody; k++)
        for (int i = 0; i < 3; i++)
            e = fmax(e, fabs(a[7 * k + i] - b[7 * k + i]));
    return e;
}

/* The coupling's order: the error at T = 0.1 s against the reference falls by 4 when the step
 * halves (order 2), from h = 1 ms, where the stiff mode has h |lambda| = 7.5 (the stiff
 * bushing fast, subcycled; the slow step 2 stages). Measured: ratios 4.0 and 4.0. */
static void test_order_two_mass(void **state)
{
    (void)state;
    rb_model *m = two_mass_model(0, 1e-3);
    rb_data *d = rb_data_make(m), *r = rb_data_make(m);
    enum { NT = 100 };
    double *yref = malloc(sizeof(double) * (size_t)m->ny * NT);
    set_two_mass_state(m, r);
    for (int k = 0; k < NT; k++) { /* the reference at every tick */
        assert_int_equal(rb_reference_integrate(m, r, (k + 1) * 1e-3, 1e-12, 1e-14), 0);
        memcpy(yref + (size_t)k * m->ny, r->y, sizeof(double) * (size_t)m->ny);
    }
    double err[3];
    for (int q = 0; q < 3; q++) {
        set_two_mass_state(m, d);
        init_or_fail(m, d);
        rb_mrkc *mr = ((rb_integ *)d->integ)->mr;
        rb_mrkc_info info;
        int fast[4];
        int nf = rb_mrkc_get(mr, &info, fast, 4);
        assert_int_equal(nf, 1); /* the anchor alone is fast */
        assert_string_equal(m->joint[fast[0]].name, "anchor");
        assert_int_equal(info.slow_stages, 2);
        int sub = 1 << q;
        err[q] = 0;
        for (int k = 0; k < NT; k++) {
            assert_int_equal(rb_step(m, d, 1e-3, sub), RB_STEP_OK);
            err[q] = fmax(err[q], pos_diff(m, d->y, yref + (size_t)k * m->ny));
        }
        rb_mrkc_get(mr, &info, NULL, 0);
        print_message(
            "  h = %g ms: position error %.3e m (fast rhs %ld, rho slow %.3g fast %.3g)\n",
            1.0 / sub, err[q], info.nfast_rhs, info.rho_slow, info.rho_fast);
    }
    for (int q = 0; q < 2; q++) {
        double ratio = err[q] / err[q + 1];
        print_message("  ratio %.2f\n", ratio);
        assert_true(ratio > 3.2 && ratio < 5.0);
    }
    assert_true(err[0] < 2e-6);
    free(yref);
    rb_data_free(d);
    rb_data_free(r);
    rb_model_free(m);
}

static rb_model *load_or_fail(const char *rel, const char *table, int stages, double dt)
{
    rb_error e;
    rb_spec *s = rb_spec_load(rbt_path(rel), &e);
    if (!s) {
        fprintf(stderr, "%s\n", e.msg);
        fail();
    }
    snprintf(s->integ.table, sizeof s->integ.table, "%s", table);
    s->integ.stages = stages;
    if (dt > 0) s->integ.dt = dt;
    return rbt_compile(s);
}

/* Against the reference on arm_bushing.yaml (the stiff sub-problem of the bushing car: the
 * arm on RB1/RB2, a ball joint, a spring-damper and a bump load) over 0.3 s at 1 ms: no worse
 * than rkc2 (measured at 0.5 s: mrkc2 3.02e-7 m, rkc2 3.14e-7 m), with fewer full rhs. */
static void test_arm_vs_reference(void **state)
{
    (void)state;
    double err[2];
    long nrhs[2];
    const char *tables[2] = {"rkc2", RB_MRKC_NAME};
    for (int q = 0; q < 2; q++) {
        rb_model *m = load_or_fail("config/models/arm_bushing.yaml", tables[q], 0, 0);
        rb_data *d = rb_data_make(m), *r = rb_data_make(m);
        assert_true(rb_assemble(m, d, 1e-12, 30) >= 0);
        memcpy(r->y, d->y, sizeof(double) * (size_t)m->ny);
        init_or_fail(m, d);
        long n0 = d->nrhs;
        for (int k = 0; k < 300; k++)
            assert_int_equal(rb_step(m, d, m->integ.dt, 0), RB_STEP_OK);
        nrhs[q] = d->nrhs - n0;
        assert_int_equal(rb_reference_integrate(m, r, d->t, 1e-10, 1e-12), 0);
        err[q] = pos_diff(m, d->y, r->y);
        print_message("  %s: position error %.3e m, %ld full rhs in 300 ticks\n", tables[q], err[q],
                      nrhs[q]);
        rb_data_free(d);
        rb_data_free(r);
        rb_model_free(m);
    }
    assert_true(err[1] < 1.5 * err[0] + 1e-8);
    assert_true(nrhs[1] < nrhs[0]);
}

/* A run of the scenario on the bushing car with mrkc2, or fail the test. */
static void open_mrkc_run(rb_run *r, const char *rel)
{
    rb_run_opts o = rb_run_opts_default();
    o.variant = "bushing";
    o.table = RB_MRKC_NAME;
    rb_error e;
    char path[1024];
    snprintf(path, sizeof path, "%s", rbt_path(rel));
    if (rb_run_open(r, path, &o, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        fail();
    }
}

/* Two runs of the bushing car's lane change are bitwise equal at every tick. */
static void test_deterministic_car(void **state)
{
    (void)state;
    rb_run a, b;
    open_mrkc_run(&a, "config/scenarios/lane_change_90.yaml");
    open_mrkc_run(&b, "config/scenarios/lane_change_90.yaml");
    const rb_model *m = a.m;
    assert_string_equal(m->integ.table, RB_MRKC_NAME);
    assert_memory_equal(a.d->y, b.d->y, sizeof(double) * (size_t)m->ny);
    for (int k = 0; k < 300; k++) {
        rb_run_apply_inputs(&a);
        rb_run_apply_inputs(&b);
        assert_int_equal(rb_step(a.m, a.d, m->integ.dt, 0), RB_STEP_OK);
        assert_int_equal(rb_step(b.m, b.d, m->integ.dt, 0), RB_STEP_OK);
        if (memcmp(a.d->y, b.d->y, sizeof(double) * (size_t)m->ny)) {
            fprintf(stderr, "tick %d: the two runs differ\n", k);
            fail();
        }
    }
    rb_mrkc_info info;
    int fast[16], nf = rb_mrkc_get(((rb_integ *)a.d->integ)->mr, &info, fast, 16);
    print_message("  bushing car: %d fast joints, slow stages %d, fast rhs a step %d, rho full "
                  "%.4g slow %.4g fast %.4g\n",
                  nf, info.slow_stages, info.fast_per_step, info.rho_full, info.rho_slow,
                  info.rho_fast);
    assert_true(info.slow_stages < 6); /* rkc2 needs 9 for the full radius */
    for (int k = 0; k < nf; k++)       /* the fast set holds RB1 and RB2 of both sides */
        print_message("    fast: %s\n", m->joint[fast[k]].name);
    int rb12 = 0;
    for (int k = 0; k < nf; k++)
        rb12 += !strncmp(m->joint[fast[k]].name, "rb1", 3) ||
                !strncmp(m->joint[fast[k]].name, "rb2", 3);
    assert_int_equal(rb12, 4);
    rb_run_close(&a);
    rb_run_close(&b);
}

/* No allocation in the step (the allocation-counting build; skipped elsewhere), products of
 * the running estimate included (a burst runs one a tick after the start). */
static void test_no_allocation(void **state)
{
    RBT_COUNT_OR_SKIP();
    (void)state;
    rb_run a;
    open_mrkc_run(&a, "config/scenarios/lane_change_90.yaml");
    rb_run_apply_inputs(&a);
    assert_int_equal(rb_step(a.m, a.d, a.m->integ.dt, 0), RB_STEP_OK); /* warm-up tick */
    rbt_count_start();
    int bad = 0;
    for (int k = 0; k < 50; k++) {
        rb_run_apply_inputs(&a);
        bad |= rb_step(a.m, a.d, a.m->integ.dt, 0);
    }
    long n = rbt_count_stop();
    rb_run_close(&a);
    assert_int_equal(bad, 0);
    assert_int_equal(n, 0);
}

/* ABS braking from 100 km/h to rest (bushing car): the tires slide and grip again, and at rest
 * their low-speed modes grow; the slow stages rise from the start's 3 (the latent roots and the
 * running estimate). Before the ladder (stages fixed at the start): 7979 warnings and a
 * diverging run; with the latent roots alone: no warning, but 0.1 mm of lateral drift and a
 * lateral acceleration of 4.9 m/s^2 in straight braking. */
static void test_braking_raises(void **state)
{
    (void)state;
    rb_run r;
    open_mrkc_run(&r, "config/scenarios/braking_100_abs.yaml");
    long w0 = 0;
    for (int k = 0; k < RB_WARN_COUNT; k++)
        w0 += r.d->warning[k];
    int n = (int)lround(r.sc.duration / r.m->integ.dt);
    const double y0 = r.d->y[7 * r.car.chassis + 1];
    double lat = 0;
    for (int k = 0; k < n; k++) {
        rb_run_apply_inputs(&r);
        assert_int_equal(rb_step(r.m, r.d, r.m->integ.dt, 0), RB_STEP_OK);
        lat = fmax(lat, fabs(r.d->y[7 * r.car.chassis + 1] - y0));
    }
    long w = -w0;
    for (int k = 0; k < RB_WARN_COUNT; k++)
        w += r.d->warning[k];
    rb_integ_status st;
    rb_integrator_status(r.d, &st);
    print_message("  %d ticks: %ld warnings, slow stages start %d peak %d, %ld raises, %ld "
                  "products, lateral drift %.3g m\n",
                  n, w, st.start_stages, st.peak_stages, st.raises, st.jvps, lat);
    assert_int_equal(w, 0);
    /* straight braking stays straight: with the latent root alone (no running estimate) the
     * car rocking at rest after the stop, 0.1-0.3 m/s, went 0.1 mm sideways */
    assert_true(lat < 1e-6);
    assert_true(st.raises > 0);
    assert_true(st.peak_stages > 3);
    rb_run_close(&r);
}

/* Issue 18: `recheck_every` holds for mrkc2 as for rkc2. The bushing car coasting at 5 km/h
 * (tests/data/car/coast_5.yaml, the lockstep test of the stage raises) needs a raise; with
 * recheck_every off (rb_run_opts.recheck_every -1, the negative control of
 * test_replay_lockstep_stages) the start's slow stages stay throughout, and the run differs. Before
 * the option was read by mrkc2 both runs raised and were bitwise equal. */
static void test_recheck_off(void **state)
{
    (void)state;
    rb_integ_status st[2];
    double y[2];
    for (int off = 0; off < 2; off++) {
        rb_run r;
        rb_run_opts o = rb_run_opts_default();
        o.variant = "bushing", o.table = RB_MRKC_NAME, o.recheck_every = off ? -1 : 0;
        rb_error e;
        char path[1024];
        snprintf(path, sizeof path, "%s", rbt_path("tests/data/car/coast_5.yaml"));
        if (rb_run_open(&r, path, &o, &e)) {
            fprintf(stderr, "%s\n", e.msg);
            fail();
        }
        int n = (int)lround(r.sc.duration / r.m->integ.dt);
        for (int k = 0; k < n; k++) {
            rb_run_apply_inputs(&r);
            assert_int_equal(rb_step(r.m, r.d, r.m->integ.dt, 0), RB_STEP_OK);
        }
        rb_integrator_status(r.d, &st[off]);
        y[off] = r.d->y[7 * r.car.chassis];
        print_message("  recheck %s: slow stages start %d end %d peak %d, %ld raises, %ld "
                      "products, x %.9f m\n",
                      off ? "off" : "auto", st[off].start_stages, st[off].stages,
                      st[off].peak_stages, st[off].raises, st[off].jvps, y[off]);
        rb_run_close(&r);
    }
    assert_true(st[0].raises >= 1);
    assert_true(st[0].jvps > 0);
    assert_int_equal(st[1].raises, 0);
    assert_int_equal(st[1].jvps, 0);
    assert_int_equal(st[1].stages, st[1].start_stages);
    assert_int_equal(st[1].start_stages, st[0].start_stages);
    assert_true(y[0] != y[1]);
}

/* Refusal: configured slow stages that cannot hold the slow partition's radius (arm_bushing
 * at a 20 ms tick: h rho ~ 5.5 against rkc2's 2-stage interval of about 2). */
static void test_refusals(void **state)
{
    (void)state;
    rb_model *m = load_or_fail("config/models/arm_bushing.yaml", RB_MRKC_NAME, 2, 0.02);
    rb_data *d = rb_data_make(m);
    assert_true(rb_assemble(m, d, 1e-12, 30) >= 0);
    rb_error e;
    assert_int_not_equal(rb_integrator_init(m, d, &e), 0);
    print_message("  %s\n", e.msg);
    assert_non_null(strstr(e.msg, "slow stages"));
    assert_null(d->integ);
    assert_int_equal(rb_step(m, d, m->integ.dt, 0), RB_STEP_NOT_READY);
    rb_data_free(d);
    rb_model_free(m);
    /* the same model with auto stages is accepted (the refusal is the configuration's) */
    m = load_or_fail("config/models/arm_bushing.yaml", RB_MRKC_NAME, 0, 0.02);
    d = rb_data_make(m);
    assert_true(rb_assemble(m, d, 1e-12, 30) >= 0);
    init_or_fail(m, d);
    rb_data_free(d);
    rb_model_free(m);
}

/* A model without a bushing joint has nothing to split: mrkc2 runs it as rkc2, bit for bit
 * (a vehicle file naming mrkc2 serves its `ideal` variant too). */
static void test_no_bushing_is_rkc2(void **state)
{
    (void)state;
    rb_model *m[2] = {load_or_fail("config/models/pendulum.yaml", RB_MRKC_NAME, 0, 0),
                      load_or_fail("config/models/pendulum.yaml", "rkc2", 0, 0)};
    rb_data *d[2];
    for (int q = 0; q < 2; q++) {
        assert_int_equal(m[q]->nbushing, 0);
        d[q] = rb_data_make(m[q]);
        init_or_fail(m[q], d[q]);
    }
    assert_null(((rb_integ *)d[0]->integ)->mr);
    for (int k = 0; k < 200; k++)
        for (int q = 0; q < 2; q++)
            assert_int_equal(rb_step(m[q], d[q], m[q]->integ.dt, 0), RB_STEP_OK);
    assert_memory_equal(d[0]->y, d[1]->y, sizeof(double) * (size_t)m[0]->ny);
    for (int q = 0; q < 2; q++) {
        rb_data_free(d[q]);
        rb_model_free(m[q]);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_order_two_mass),     cmocka_unit_test(test_arm_vs_reference),
        cmocka_unit_test(test_deterministic_car),  cmocka_unit_test(test_no_allocation),
        cmocka_unit_test(test_braking_raises),     cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_no_bushing_is_rkc2), cmocka_unit_test(test_recheck_off),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
