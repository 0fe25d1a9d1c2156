/* test_car.c: the paper's car (config/vehicles/paper_car.yaml) and its scenarios. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include "rb.h"
#include "rb_car.h"
#include "rb_integrator.h"
#include "rb_internal.h" /* rb_kkt_counts, rb_kkt_forget: the factor's reuse, white-box */
#include "rb_load.h"
#include "rb_test_util.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define open_run_opts rbt_run_open

static void open_run(rb_run *r, const char *rel, const char *variant)
{
    rb_run_opts o = rb_run_opts_default();
    o.variant = variant;
    open_run_opts(r, rel, &o);
}

/* Run a scenario to its end: peak |lateral displacement| and peak RB1 radial deformation of
 * the paper-left and -right bushings; reference = 1: the adaptive Dormand-Prince reference. */
static void run_peaks(rb_run *r, int reference, double *lat, double rb1[2])
{
    double *ydot = malloc(sizeof(double) * (size_t)r->m->ny), y0 = r->d->y[7 * r->car.chassis + 1];
    rb_car_out o;
    *lat = 0, rb1[0] = rb1[1] = 0;
    int n = (int)lround(r->sc.duration / r->m->integ.dt);
    for (int k = 0; k < n; k++) {
        rb_run_apply_inputs(r);
        int rc = reference ? rb_reference_integrate_method(r->m, r->d, r->d->t + r->m->integ.dt,
                                                           1e-8, 1e-10, RB_REF_DORMAND_PRINCE)
                           : rb_step(r->m, r->d, r->m->integ.dt, 0);
        assert_int_equal(rc, 0);
        rb_rhs(r->m, r->d, r->d->t, r->d->y, ydot);
        rb_car_outputs(r->m, &r->car, r->d, &o);
        if (fabs(o.pos[1] - y0) > *lat) *lat = fabs(o.pos[1] - y0);
        for (int s = 0; s < 2; s++)
            if (o.rb[s][0] > rb1[s]) rb1[s] = o.rb[s][0];
    }
    free(ydot);
}

/* The 1 kHz fixed-step run (rkc2) against the variable-step reference on the 90 km/h lane
 * change, bushing variant: lateral displacement within 1 cm, RB1 radial within 5 %. */
static void test_fixed_step_vs_reference(void **state)
{
    (void)state;
    double lat[2], rb1[2][2];
    for (int ref = 0; ref < 2; ref++) {
        rb_run r;
        open_run(&r, "config/scenarios/lane_change_90.yaml", "bushing");
        run_peaks(&r, ref, &lat[ref], rb1[ref]);
        rb_run_close(&r);
    }
    printf("lane change 90, bushing: lateral %.4f m (reference %.4f m), RB1 radial %.4f/%.4f mm "
           "(reference %.4f/%.4f mm)\n",
           lat[0], lat[1], 1e3 * rb1[0][0], 1e3 * rb1[0][1], 1e3 * rb1[1][0], 1e3 * rb1[1][1]);
    assert_true(fabs(lat[0] - lat[1]) < 0.01);
    for (int s = 0; s < 2; s++)
        assert_true(fabs(rb1[0][s] - rb1[1][s]) < 0.05 * rb1[1][s]);
}

/* The compliant variant approaches its constrained counterpart as the stiff laws stiffen. Its
 * RB1-RB3 and top mounts keep the bushing variant's laws (only the paper's ideal joints are made
 * stiff), so that counterpart is the bushing variant, up to what --stiff-scale does not scale:
 * the compliant tie rods (M1, k = 1e7 N/m, not a stiff_* law). Measured differences of the
 * lateral peak (1.70 m) at stiffness x0.1, x1, x10: 0.311, 0.027, 0.048 m; the x10 run agrees
 * with the reference integrator (1.6482 m) and with the tie rods at 1e8 N/m its difference is
 * 0.002 m, so 5 cm is the tie rods' floor. Asserted: the difference shrinks by at least half
 * from x0.1 to x1, and x1 and x10 are within 6 cm of the bushing variant. */
static void test_compliant_converges(void **state)
{
    (void)state;
    double latb, rbb[2], diff[3];
    rb_run r;
    open_run(&r, "config/scenarios/lane_change_90.yaml", "bushing");
    run_peaks(&r, 0, &latb, rbb);
    rb_run_close(&r);
    const double scale[3] = {0.1, 1.0, 10.0};
    for (int k = 0; k < 3; k++) {
        rb_run_opts o = rb_run_opts_default();
        o.variant = "compliant";
        o.stiff_scale = scale[k];
        double lat, rb[2];
        open_run_opts(&r, "config/scenarios/lane_change_90.yaml", &o);
        run_peaks(&r, 0, &lat, rb);
        rb_run_close(&r);
        diff[k] = fabs(lat - latb);
        printf("compliant x%.1f: lateral %.4f m, bushing variant %.4f m, difference %.4f m\n",
               scale[k], lat, latb, diff[k]);
    }
    assert_true(diff[1] < 0.5 * diff[0]);
    assert_true(diff[1] < 0.06 && diff[2] < 0.06);
}

static double total_mass(const rb_model *m)
{
    double s = 0;
    for (int b = 0; b < m->nbody; b++)
        s += m->body[b].mass;
    return s;
}

/* Static wheel loads add up to the weight and the front carries ~58 % (paper-data section 10:
 * 3549 N front and 2526 N rear per wheel by rigid statics, 58.4 % front), rolling straight at
 * 90 km/h after settling. (Standing still the settling is slower: the tires are then stiff
 * viscous dampers below v_eps, rb_tire.h.) */
static void test_static_wheel_loads(void **state)
{
    (void)state;
    const char *variants[3] = {"ideal", "bushing", "compliant"};
    for (int v = 0; v < 3; v++) {
        rb_run r;
        open_run(&r, "tests/data/car/static.yaml", variants[v]);
        double *ydot = malloc(sizeof(double) * (size_t)r.m->ny);
        rb_rhs(r.m, r.d, r.d->t, r.d->y, ydot);
        rb_car_out o;
        rb_car_outputs(r.m, &r.car, r.d, &o);
        double W = total_mass(r.m) * 9.81, sum = 0, front = o.wheel_load[0] + o.wheel_load[1];
        for (int k = 0; k < 4; k++)
            sum += o.wheel_load[k];
        printf(
            "%s: wheel loads FL %.1f FR %.1f RL %.1f RR %.1f N, sum/weight %.5f, front %.2f %%\n",
            variants[v], o.wheel_load[0], o.wheel_load[1], o.wheel_load[2], o.wheel_load[3],
            sum / W, 100 * front / sum);
        /* 0.5 %: after 3 s of settling the residual motion is far below that (the body's
         * vertical acceleration is then < 0.05 m/s^2) */
        assert_true(fabs(sum / W - 1.0) < 5e-3);
        /* the rigid-statics share is 58.4 %; spring 5's preload (A4) and the compliance move
         * it by a few tenths of a percent: within 1.5 points */
        assert_true(fabs(100 * front / sum - 58.4) < 1.5);
        /* the car is symmetric: left and right loads equal to 1e-6 relative */
        assert_true(fabs(o.wheel_load[0] - o.wheel_load[1]) < 1e-6 * o.wheel_load[0]);
        assert_true(fabs(o.wheel_load[2] - o.wheel_load[3]) < 1e-6 * o.wheel_load[2]);
        free(ydot);
        rb_run_close(&r);
    }
}

/* Mirror symmetry and the traction moment: a straight run keeps left and right equal, and
 * 15 N m per front wheel against the rolling resistance (~35 N m in all, A5) holds the speed. */
static void test_straight_symmetric(void **state)
{
    (void)state;
    rb_run r;
    open_run(&r, "tests/data/car/straight.yaml", "bushing");
    double V0 = r.sc.speed, *ydot = malloc(sizeof(double) * (size_t)r.m->ny), worst = 0, ymax = 0;
    rb_car_out o;
    int n = (int)lround(r.sc.duration / r.m->integ.dt);
    for (int k = 0; k < n; k++) {
        rb_run_apply_inputs(&r);
        assert_int_equal(rb_step(r.m, r.d, r.m->integ.dt, 0), 0);
        rb_rhs(r.m, r.d, r.d->t, r.d->y, ydot);
        rb_car_outputs(r.m, &r.car, r.d, &o);
        double a = fabs(o.wheel_load[0] - o.wheel_load[1]) / o.wheel_load[0];
        if (a > worst) worst = a;
        if (fabs(o.pos[1]) > ymax) ymax = fabs(o.pos[1]);
    }
    printf("straight: worst left/right load difference %.2e, max |y| %.2e m, speed %.4f -> %.4f "
           "m/s\n",
           worst, ymax, V0, o.speed);
    /* the mirrored model is exact (mirror rule, paper-data section 3); the arithmetic is not
     * mirror-ordered, so roundoff (1e-16 per operation) grows but stays far below 1e-9 */
    assert_true(worst < 1e-9);
    assert_true(ymax < 1e-9);
    /* Traction 30 N m against ~35 N m of rolling resistance (A5) and the tires' slip losses:
     * measured -0.59 % in 0.6 s (-0.25 m/s^2); the band is 1 %: the speed is held to within
     * what a driver would notice, it does not run away or stall. */
    assert_true(fabs(o.speed - V0) < 1e-2 * V0);
    assert_true(o.speed < V0); /* and the net force is a (small) drag, as A5 predicts */
    free(ydot);
    rb_run_close(&r);
}

/* Every scenario of config/scenarios finishes without a warning for every variant. */
static void test_scenarios_all_variants(void **state)
{
    (void)state;
    const char *scen[6] = {"bumps_60",       "bumps_90",       "bumps_120",
                           "lane_change_60", "lane_change_90", "lane_change_120"};
    const char *variants[3] = {"ideal", "bushing", "compliant"};
    for (int s = 0; s < 6; s++)
        for (int v = 0; v < 3; v++) {
            char rel[128];
            snprintf(rel, sizeof rel, "config/scenarios/%s.yaml", scen[s]);
            rb_run r;
            open_run(&r, rel, variants[v]);
            int n = (int)lround(r.sc.duration / r.m->integ.dt), rc = 0;
            for (int k = 0; k < n && !rc; k++) {
                rb_run_apply_inputs(&r);
                rc = rb_step(r.m, r.d, r.m->integ.dt, 0);
            }
            long nw = 0;
            for (int w = 0; w < RB_WARN_COUNT; w++)
                nw += r.d->warning[w];
            printf("%s/%s: rc %d, %ld warnings, drift %.2e\n", scen[s], variants[v], rc, nw,
                   r.d->max_drift);
            assert_int_equal(rc, 0);
            assert_int_equal(nw, 0);
            rb_run_close(&r);
        }
}

/* Bad input files are reported with file:line and the field. */
static void test_bad_inputs(void **state)
{
    (void)state;
    rb_input_series s;
    rb_error err;
    char path[1024];
    snprintf(path, sizeof path, "%s", rbt_path("tests/data/car/bad_inputs.csv"));
    assert_int_equal(rb_inputs_load_csv(path, &s, &err), -1);
    assert_int_equal(err.line, 4);
    assert_non_null(strstr(err.msg, "field 'time'"));
    snprintf(path, sizeof path, "%s", rbt_path("tests/data/car/bad_field.csv"));
    assert_int_equal(rb_inputs_load_csv(path, &s, &err), -1);
    assert_int_equal(err.line, 3);
    assert_non_null(strstr(err.msg, "steering_wheel_angle"));
    assert_non_null(strstr(err.msg, "abc"));
}

/* Issue 14: a NUL byte or a UTF-16 file was "line longer than 1023 characters", a UTF-8
 * byte-order mark made the first column unknown without showing why, and a FIFO blocked. */
static int load_csv_bytes(const char *bytes, size_t n, rb_input_series *s, rb_error *err)
{
    char path[] = "/tmp/rb_test_car_csv_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_true(write(fd, bytes, n) == (ssize_t)n);
    close(fd);
    int rc = rb_inputs_load_csv(path, s, err);
    unlink(path);
    return rc;
}

static void test_inputs_encodings(void **state)
{
    (void)state;
    rb_input_series s;
    rb_error err;
    static const char u16[] = "t\0i\0m\0e\0\n\0"; /* UTF-16LE, no byte-order mark */
    assert_int_equal(load_csv_bytes(u16, sizeof u16 - 1, &s, &err), -1);
    assert_int_equal(err.line, 1);
    assert_int_equal(err.col, 2);
    assert_non_null(strstr(err.msg, "a NUL byte: the file is binary or UTF-16"));
    static const char bom16[] = "\xff\xfet\0i\0m\0e\0\n\0";
    assert_int_equal(load_csv_bytes(bom16, sizeof bom16 - 1, &s, &err), -1);
    assert_non_null(strstr(err.msg, "the file is UTF-16 (a byte-order mark FF FE)"));
    /* a UTF-8 byte-order mark before the header is skipped */
    static const char bom8[] = "\xef\xbb\xbftime,steering_wheel_angle\n0,0\n1,0.5\n";
    assert_int_equal(load_csv_bytes(bom8, sizeof bom8 - 1, &s, &err), 0);
    assert_int_equal(s.n, 2);
    assert_true(s.steer[1] == 0.5);
    rb_inputs_free(&s);
    /* elsewhere an invisible byte is shown in the message */
    static const char odd[] = "time,\xef\xbb\xbf"
                              "brake\n0,0\n";
    assert_int_equal(load_csv_bytes(odd, sizeof odd - 1, &s, &err), -1);
    assert_non_null(strstr(err.msg, "unknown column '\\xEF\\xBB\\xBFbrake'"));
    char fifo[64];
    snprintf(fifo, sizeof fifo, "/tmp/rb_test_car_fifo.%d", (int)getpid());
    unlink(fifo);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    alarm(10);
    assert_int_equal(rb_inputs_load_csv(fifo, &s, &err), -1);
    alarm(0);
    unlink(fifo);
    assert_non_null(strstr(err.msg, "it is a FIFO (only regular files are read)"));
}

/* Issue 14: a run clamped throttle + drive_torque / max_drive_torque to 1 silently where
 * rtbush-replay refuses the same CSV; now rb_run_open refuses it, naming the row's time. */
static void test_combined_throttle_refused(void **state)
{
    (void)state;
    char csv[] = "/tmp/rb_test_car_thr_XXXXXX", scen[] = "/tmp/rb_test_car_scen_XXXXXX";
    int fd = mkstemp(csv);
    assert_true(fd >= 0);
    const char *rows = "time,steering_wheel_angle,throttle,brake,drive_torque\n"
                       "0,0,0.5,0,0\n0.5,0,0.9,0,60\n1,0,0,0,0\n";
    assert_true(write(fd, rows, strlen(rows)) == (ssize_t)strlen(rows));
    close(fd);
    char yaml[7 * PATH_MAX], veh[2 * PATH_MAX + 2], road[2 * PATH_MAX + 2];
    /* absolute: the scenario in /tmp resolves relative paths against /tmp */
    char cwd[PATH_MAX];
    assert_non_null(getcwd(cwd, sizeof cwd));
    const char *pv = rbt_path("config/vehicles/paper_car.yaml");
    snprintf(veh, sizeof veh, "%s%s%s", pv[0] == '/' ? "" : cwd, pv[0] == '/' ? "" : "/", pv);
    const char *pr = rbt_path("config/roads/flat.yaml");
    snprintf(road, sizeof road, "%s%s%s", pr[0] == '/' ? "" : cwd, pr[0] == '/' ? "" : "/", pr);
    snprintf(yaml, sizeof yaml,
             "scenario:\n  name: thr\n  vehicle: %s\n  road: %s\n  inputs: %s\n"
             "  speed_kmh: 30\n  duration: 0.5\n  settle: 0.01\n  max_drive_torque: 200\n",
             veh, road, csv);
    fd = mkstemp(scen);
    assert_true(fd >= 0);
    assert_true(write(fd, yaml, strlen(yaml)) == (ssize_t)strlen(yaml));
    close(fd);
    rb_run r;
    rb_error err;
    rb_run_opts o = rb_run_opts_default();
    o.variant = "ideal";
    int rc = rb_run_open(&r, scen, &o, &err);
    unlink(csv), unlink(scen);
    assert_int_equal(rc, -1);
    assert_string_equal(err.file, csv);
    assert_non_null(
        strstr(err.msg, "row at time 0.5: throttle + drive_torque / 200 = 1.2 outside 0..1"));
}

/* The three variants have the expected structure (paper-data A15: 88 ideal rows + 2 tie rods;
 * the bushing model: RB1-RB3 and the top mounts; the compliant model has no constraints). */
/* Issue 18: the constraint solve reuses its factorisation at a state it has factored (the
 * end-of-step evaluation and the next tick's restart stage, after rb_run_apply_inputs). Run A
 * reuses; run B, in lockstep, forgets the factor between ticks, so that it factors at every
 * call as before the change. They must agree bitwise at every tick, A must reuse about once a
 * tick, B never. Then the negative control of the key: the same state with another steering
 * input moves the driven rack points, whose rows enter the factor: the solve must factor again,
 * and its result equal a forced refactorisation's. */
/* model.refine: false (paper_car.yaml): the ideal variant's regularised solve without its
 * refinement step. Against the refined solve over 2 s of the 90 km/h lane change the chassis'
 * path differs by rounding amplified by the redundant rows' small pivots (0.33 um over 10 s,
 * docs/performance.md PF1): bounded at 10 um, 250 times below rkc2's own 2.5 mm error against
 * the reference; and not 0, or the key would not reach the solve. */
static void test_refine_off(void **state)
{
    (void)state;
    rb_run a, b;
    open_run(&a, "config/scenarios/lane_change_90.yaml", "ideal");
    open_run(&b, "config/scenarios/lane_change_90.yaml", "ideal");
    assert_int_equal(a.m->refine, 0);
    ((rb_model *)b.m)->refine = 1;
    const int c = a.car.chassis;
    double worst = 0.0;
    for (int k = 0; k < 2000; k++) {
        rb_run_apply_inputs(&a);
        rb_run_apply_inputs(&b);
        assert_int_equal(rb_step(a.m, a.d, a.m->integ.dt, 0), 0);
        assert_int_equal(rb_step(b.m, b.d, b.m->integ.dt, 0), 0);
        for (int i = 0; i < 3; i++) {
            double e = fabs(a.d->y[7 * c + i] - b.d->y[7 * c + i]);
            if (e > worst) worst = e;
        }
    }
    printf("[ info     ] ideal, 2 s of lane_change_90: chassis position without refinement off by "
           "%.3g m\n",
           worst);
    assert_true(worst > 0.0);
    assert_true(worst < 1e-5);
    assert_int_equal(a.d->warning[RB_WARN_CONSTRAINT_DRIFT], 0);
    rb_run_close(&a);
    rb_run_close(&b);
}

/* A steering rate that jumps (the lane change's ramp starts at 0.1 s at -2.27 rad/s) moves the
 * knuckles at once: the velocities are projected onto the tie rods' new velocity constraint
 * (rb_kkt_drive_rates_changed). Before, only Baumgarte's velocity term (alpha 20 1/s) pulled the
 * driven rows back: 3.3e-4 m of tie-rod error at 0.15 s, the road wheels 15-20 ms behind the
 * rack and 1.5 mrad past it later (found against MuJoCo, docs/performance.md). Over the first
 * 1.5 s, both variants with ideal tie rods: the driven rows within 1e-7 m and 1e-6 m/s, the
 * other rows' drift that of the integrator (below 1e-4 m), and at least one projection. */
static void test_drive_tracking(void **state)
{
    (void)state;
    for (int v = 0; v < 2; v++) {
        rb_run a;
        open_run(&a, "config/scenarios/lane_change_90.yaml", v ? "bushing" : "ideal");
        const rb_model *m = a.m;
        double phi = 0, phid = 0, other = 0;
        const long p0 = rb_kkt_projections(a.d);
        for (int k = 0; k < 1500; k++) {
            rb_run_apply_inputs(&a);
            assert_int_equal(rb_step(m, a.d, m->integ.dt, 0), 0);
            for (int q = 0; q < m->njoint; q++) {
                const rb_joint *j = &m->joint[q];
                if (j->model != RB_IDEAL) continue;
                for (int r = j->row0; r < j->row0 + j->nrow; r++)
                    if (j->drive.kind == RB_DRIVE_INPUT) {
                        phi = fmax(phi, fabs(a.d->phi[r]));
                        phid = fmax(phid, fabs(a.d->phidot[r]));
                    } else {
                        other = fmax(other, fabs(a.d->phi[r]));
                    }
            }
        }
        const long np = rb_kkt_projections(a.d) - p0;
        printf("[ info     ] %s: driven rows |phi| %.2e m, |phidot| %.2e m/s; other rows |phi| "
               "%.2e m; %ld projections in 1500 ticks\n",
               v ? "bushing" : "ideal", phi, phid, other, np);
        assert_true(np > 0);
        assert_true(phi < 1e-7);
        assert_true(phid < 1e-6);
        assert_true(other < 1e-4);
        rb_run_close(&a);
    }
}

static void test_factor_reuse(void **state)
{
    (void)state;
    for (int v = 0; v < 2; v++) {
        const char *variant = v ? "bushing" : "ideal";
        rb_run a, b;
        /* rkc2, whose restart stage is the reuse counted here: the bushing variant's default
         * is mrkc2 (paper_car.yaml), whose slow stages and fast solves factor otherwise */
        rb_run_opts o = rb_run_opts_default();
        o.variant = variant, o.table = "rkc2";
        open_run_opts(&a, "config/scenarios/lane_change_90.yaml", &o);
        open_run_opts(&b, "config/scenarios/lane_change_90.yaml", &o);
        const rb_model *m = a.m;
        assert_int_equal(m->ny, b.m->ny);
        assert_memory_equal(a.d->y, b.d->y, sizeof(double) * (size_t)m->ny);
        long fa0, ra0, fb0, rb0, fa, ra, fb, rbb;
        rb_kkt_counts(a.d, &fa0, &ra0);
        rb_kkt_counts(b.d, &fb0, &rb0);
        const int n = 400; /* 0.4 s */
        for (int k = 0; k < n; k++) {
            rb_run_apply_inputs(&a);
            rb_run_apply_inputs(&b);
            rb_kkt_forget(b.d);
            assert_int_equal(rb_step(m, a.d, m->integ.dt, 0), 0);
            assert_int_equal(rb_step(b.m, b.d, b.m->integ.dt, 0), 0);
            if (memcmp(a.d->y, b.d->y, sizeof(double) * (size_t)m->ny)) {
                fprintf(stderr, "%s: tick %d: the state with reuse differs\n", variant, k);
                fail();
            }
        }
        rb_kkt_counts(a.d, &fa, &ra);
        rb_kkt_counts(b.d, &fb, &rbb);
        printf("[ info     ] %s: %d ticks, with reuse %ld factorisations + %ld reused (%.3f per "
               "tick), without %ld + %ld\n",
               variant, n, fa - fa0, ra - ra0, (double)(ra - ra0) / n, fb - fb0, rbb - rb0);
        assert_true(ra - ra0 >= n - n / 10); /* ~1 a tick: the restart stage */
        assert_int_equal(rbb - rb0, 0);
        assert_int_equal((fa - fa0) + (ra - ra0), (fb - fb0) + (rbb - rb0)); /* same calls */

        /* the key holds the driven rows: another steering input at the same state refactors */
        double *f1 = malloc(sizeof(double) * (size_t)m->ny);
        double *f2 = malloc(sizeof(double) * (size_t)m->ny);
        int ch = -1;
        for (int q = 0; q < m->njoint && ch < 0; q++)
            if (m->joint[q].model == RB_IDEAL && m->joint[q].drive.kind == RB_DRIVE_INPUT)
                ch = m->joint[q].drive.channel;
        assert_true(ch >= 0); /* the tie rods' rack points (paper_car.yaml M1) */
        rb_rhs(m, a.d, a.d->t, a.d->y, f1);
        rb_kkt_counts(a.d, &fa0, &ra0);
        a.d->input[ch] += 0.05; /* rad of steering-wheel angle */
        rb_rhs(m, a.d, a.d->t, a.d->y, f1);
        rb_kkt_counts(a.d, &fa, &ra);
        assert_int_equal(fa - fa0, 1);
        assert_int_equal(ra - ra0, 0);
        rb_rhs(m, a.d, a.d->t, a.d->y, f1); /* unchanged: reused */
        rb_kkt_counts(a.d, &fa0, &ra0);
        assert_int_equal(ra0 - ra, 1);
        rb_kkt_forget(a.d);
        rb_rhs(m, a.d, a.d->t, a.d->y, f2);
        assert_memory_equal(f1, f2, sizeof(double) * (size_t)m->ny);
        free(f1);
        free(f2);
        rb_run_close(&a);
        rb_run_close(&b);
    }
}

static void test_variants_structure(void **state)
{
    (void)state;
    rb_error err;
    char path[1024];
    snprintf(path, sizeof path, "%s", rbt_path("config/vehicles/paper_car.yaml"));
    rb_model *mi = rb_model_load_variant(path, "ideal", &err);
    rb_model *mb = rb_model_load_variant(path, "bushing", &err);
    rb_model *mc = rb_model_load_variant(path, "compliant", &err);
    assert_non_null(mi), assert_non_null(mb), assert_non_null(mc);
    assert_int_equal(mi->nbody, 17);
    assert_int_equal(mi->nconstr, 90);
    assert_int_equal(mi->nbushing, 0);
    assert_int_equal(mb->nbushing, 8);
    assert_int_equal(mc->nconstr, 0);
    assert_int_equal(mc->ntire, 4);
    rb_model_free(mi), rb_model_free(mb), rb_model_free(mc);
    assert_null(rb_model_load_variant(path, "rigid", &err));
    assert_non_null(strstr(err.msg, "unknown variant 'rigid'"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_variants_structure),
        cmocka_unit_test(test_drive_tracking),
        cmocka_unit_test(test_factor_reuse),
        cmocka_unit_test(test_refine_off),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_inputs_encodings),
        cmocka_unit_test(test_combined_throttle_refused),
        cmocka_unit_test(test_static_wheel_loads),
        cmocka_unit_test(test_straight_symmetric),
        cmocka_unit_test(test_scenarios_all_variants),
        cmocka_unit_test(test_fixed_step_vs_reference),
        cmocka_unit_test(test_compliant_converges),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
