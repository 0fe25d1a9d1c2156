/* rtbush-handling: the handling test suite. Runs test files (config/handling/NAME.yaml: straight-
 * line stability, ISO 4138 steady-state circular, ISO 7401 step steer and frequency response,
 * braking straight and in a turn (ISO 7975), ride) on any variant or vehicle file and writes,
 * per test, OUT/NAME.VARIANT.json (results, criteria) and OUT/NAME.VARIANT.csv (time history
 * or table for the plots of tools/handling.sh).
 *
 * Exit 0 when every test ran and met its criteria, 1 on a bad input (test file, vehicle, a run
 * that could not start) or a file not written in full, 2 on a usage error (rb_opt.h), 3 when a
 * test failed its criteria. */
#include "rb_handling.h"
#include "rb_cli.h"
#include "rb_file.h"
#include "rb_opt.h"

#include <dirent.h>
#include <errno.h>
#include <jansson.h>
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const double d2r = M_PI / 180.0;

/* a file that could not be written in full (its message printed): the exit status is 1 */
static int write_failed;

/* JSON numbers: non-finite values as null (JSON has no NaN) */
static json_t *num(double v)
{
    return isfinite(v) ? json_real(v) : json_null();
}
static void put(json_t *o, const char *k, double v)
{
    json_object_set_new(o, k, num(v));
}
#define DEG(x) ((x) / d2r)

static int write_trace(const rb_hdl_trace *tr, const char *out, const char *stem, const char *sfx)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s%s.csv", out, stem, sfx);
    if (rb_hdl_trace_write_csv(tr, path)) {
        fprintf(stderr, "rtbush-handling: writing %s failed: %s\n", path, strerror(errno));
        write_failed = 1;
        return -1;
    }
    return 0;
}

/* Run one test; the results into res. 0, or -1 with err (the run could not start). */
static int run_test(const rb_hdl_test *t, json_t *res, const char *out, const char *stem,
                    rb_error *err)
{
    const rb_hdl_car *car = &t->car;
    int rc = 0;
    switch (t->kind) {
    case RB_HDL_STRAIGHT_STABILITY: {
        json_t *arr = json_array();
        double vmax_stable = 0;
        int all_stable = 1;
        char path[1200];
        snprintf(path, sizeof path, "%s/%s.csv", out, stem);
        FILE *f = rb_file_open_write("rtbush-handling", path);
        if (!f) write_failed = 1;
        if (f) fprintf(f, "speed_kmh,sigma,r_peak,r_end,r_end_mean,y_end,stable\n");
        for (int k = 0; k < t->nspeeds && !rc; k++) {
            rb_hdl_pulse_result p;
            rb_hdl_trace tr = {0, 0, NULL};
            rc = rb_hdl_pulse(car, t->speeds[k], t->amplitude, t->pulse_width, t->duration, &tr, &p,
                              err);
            if (rc) break;
            char sfx[32];
            snprintf(sfx, sizeof sfx, ".%03.0f", t->speeds[k] * 3.6);
            write_trace(&tr, out, stem, sfx);
            rb_hdl_trace_free(&tr);
            json_t *o = json_object();
            put(o, "speed_kmh", t->speeds[k] * 3.6);
            put(o, "growth_rate", p.sigma);
            put(o, "yaw_rate_peak", p.r_peak);
            put(o, "yaw_rate_end", p.r_end);
            put(o, "yaw_rate_end_mean", p.r_end_mean);
            put(o, "lateral_offset_end", p.y_end);
            json_object_set_new(o, "stable", json_boolean(p.stable));
            json_array_append_new(arr, o);
            if (f)
                fprintf(f, "%.1f,%.6g,%.6g,%.6g,%.6g,%.6g,%d\n", t->speeds[k] * 3.6, p.sigma,
                        p.r_peak, p.r_end, p.r_end_mean, p.y_end, p.stable);
            if (p.stable && all_stable) vmax_stable = t->speeds[k];
            if (!p.stable) all_stable = 0;
            printf("  %.0f km/h: yaw-rate growth rate %+.3f 1/s, end %.2e rad/s, %s\n",
                   t->speeds[k] * 3.6, p.sigma, p.r_end, p.stable ? "stable" : "UNSTABLE");
        }
        if (rb_file_close_write(f, "rtbush-handling", path)) write_failed = 1;
        json_object_set_new(res, "speeds", arr);
        json_object_set_new(res, "stable_all_speeds", json_boolean(all_stable && !rc));
        put(res, "max_stable_speed_kmh", vmax_stable * 3.6);
        if (!rc && t->critical && !all_stable) {
            /* between the last stable speed of the sweep and the next one */
            int k = 0;
            while (k < t->nspeeds && t->speeds[k] <= vmax_stable)
                k++;
            double vc = 0;
            if (vmax_stable > 0 && k < t->nspeeds &&
                rb_hdl_critical_speed(car, vmax_stable, t->speeds[k], t->critical_tol, t->amplitude,
                                      t->pulse_width, t->duration, &vc, err) == 0) {
                put(res, "critical_speed_kmh", vc * 3.6);
                printf("  critical speed %.1f km/h\n", vc * 3.6);
            } else {
                json_object_set_new(res, "critical_speed_kmh", json_null());
            }
        }
        break;
    }
    case RB_HDL_CONSTANT_RADIUS:
    case RB_HDL_CONSTANT_SPEED: {
        rb_hdl_steady_result s;
        rc = t->kind == RB_HDL_CONSTANT_RADIUS
                 ? rb_hdl_constant_radius(car, t->radius, t->speed, t->speed_to, t->accel,
                                          t->ay_max, t->ay_fit[0], t->ay_fit[1], &s, err)
                 : rb_hdl_constant_speed(car, t->speed, t->steer_rate, t->steer_max, t->ay_max,
                                         t->ay_fit[0], t->ay_fit[1], &s, err);
        if (rc) break;
        put(res, "kinematic_steering_ratio", s.ratio0);
        put(res, "fit_ay_low", s.ay_lo), put(res, "fit_ay_high", s.ay_hi);
        put(res, "fit_samples", s.nfit);
        put(res, "steering_wheel_angle_gradient", s.sw_gradient);
        put(res, "understeer_gradient_road_wheel", s.K_rw);
        put(res, "understeer_gradient_steering_wheel", s.K_sw);
        put(res, "understeer_gradient_steering_wheel_nominal_ratio", s.K_sw_nominal);
        put(res, "roll_gradient", s.roll_gradient);
        put(res, "sideslip_gradient", s.beta_gradient);
        put(res, "front_compliance_steer", s.front_compliance_steer);
        put(res, "rear_compliance_steer", s.rear_compliance_steer);
        put(res, "max_lateral_acceleration", s.ay_max);
        if (t->kind == RB_HDL_CONSTANT_RADIUS) put(res, "path_error_max", s.path_error_max);
        json_object_set_new(res, "stop_reason", json_string(s.stop_reason));
        json_t *bsw = json_array(), *brw = json_array();
        for (int k = 0; k < RB_HDL_NBAND; k++) {
            json_array_append_new(bsw, num(s.K_sw_band[k]));
            json_array_append_new(brw, num(s.K_rw_band[k]));
        }
        /* item k: a_y in [k, k + 1) m/s^2 */
        json_object_set_new(res, "understeer_gradient_steering_wheel_bands", bsw);
        json_object_set_new(res, "understeer_gradient_road_wheel_bands", brw);
        printf("  understeer gradient %+.3f deg/g road wheel, %+.3f deg/g steering wheel (ratio "
               "%.3f); roll %.3f deg/g, sideslip %+.3f deg/g; compliance steer front %+.3f rear "
               "%+.3f deg/g; ay max %.2f m/s^2 (%s)\n",
               s.K_rw, s.K_sw, s.ratio0, s.roll_gradient, s.beta_gradient, s.front_compliance_steer,
               s.rear_compliance_steer, s.ay_max, s.stop_reason);
        write_trace(&s.samples, out, stem, "");
        rb_hdl_steady_free(&s);
        break;
    }
    case RB_HDL_STEP_STEER: {
        rb_hdl_step_result s;
        rb_hdl_trace tr = {0, 0, NULL};
        rc = rb_hdl_step_steer(car, t->speed, t->amplitude, t->rise, t->duration,
                               t->lateral_acceleration, &tr, &s, err);
        if (rc) break;
        put(res, "steering_wheel_step_deg", DEG(s.sw));
        put(res, "steady_yaw_rate", s.r_ss);
        put(res, "steady_lateral_acceleration", s.ay_ss);
        put(res, "yaw_rate_response_time", s.t_response);
        put(res, "yaw_rate_peak_time", s.t_peak);
        put(res, "yaw_rate_overshoot", s.overshoot);
        put(res, "lateral_acceleration_response_time", s.ay_t_response);
        put(res, "steady_yaw_gain", s.yaw_gain);
        put(res, "steady_sideslip_deg", DEG(s.beta_ss));
        put(res, "t50", s.t50);
        printf("  step %.2f deg: ay %.3f m/s^2, yaw rate 90 %% in %.3f s, peak at %.3f s, "
               "overshoot %.1f %%, yaw gain %.4f 1/s\n",
               DEG(s.sw), s.ay_ss, s.t_response, s.t_peak, 100 * s.overshoot, s.yaw_gain);
        write_trace(&tr, out, stem, "");
        rb_hdl_trace_free(&tr);
        break;
    }
    case RB_HDL_FREQUENCY_RESPONSE: {
        rb_hdl_freq_point p[RB_HDL_MAX_LIST];
        rc = rb_hdl_frequency_response(car, t->speed, t->amplitude, t->freq, t->nfreq,
                                       t->settle_cycles, t->measure_cycles, p, err);
        if (rc) break;
        char path[1200];
        snprintf(path, sizeof path, "%s/%s.csv", out, stem);
        FILE *f = rb_file_open_write("rtbush-handling", path);
        if (!f) write_failed = 1;
        if (f) fprintf(f, "f,yaw_gain,yaw_phase_deg,ay_gain,ay_phase_deg\n");
        json_t *arr = json_array();
        for (int k = 0; k < t->nfreq; k++) {
            json_t *o = json_object();
            put(o, "frequency", p[k].f);
            put(o, "yaw_rate_gain", p[k].r_gain);
            put(o, "yaw_rate_phase_deg", DEG(p[k].r_phase));
            put(o, "lateral_acceleration_gain", p[k].ay_gain);
            put(o, "lateral_acceleration_phase_deg", DEG(p[k].ay_phase));
            json_array_append_new(arr, o);
            if (f)
                fprintf(f, "%.4f,%.6g,%.4f,%.6g,%.4f\n", p[k].f, p[k].r_gain, DEG(p[k].r_phase),
                        p[k].ay_gain, DEG(p[k].ay_phase));
        }
        if (rb_file_close_write(f, "rtbush-handling", path)) write_failed = 1;
        json_object_set_new(res, "points", arr);
        /* characteristic values: gain at the lowest frequency, the resonance, phase at 1 Hz */
        double gmax = 0, fmax_ = 0, ph1 = NAN, aph1 = NAN;
        for (int k = 0; k < t->nfreq; k++) {
            if (p[k].r_gain > gmax) gmax = p[k].r_gain, fmax_ = p[k].f;
            if (fabs(p[k].f - 1.0) < 1e-9) ph1 = DEG(p[k].r_phase), aph1 = DEG(p[k].ay_phase);
        }
        put(res, "yaw_rate_gain_low", p[0].r_gain);
        put(res, "yaw_rate_gain_peak_ratio", p[0].r_gain > 0 ? gmax / p[0].r_gain : NAN);
        put(res, "yaw_rate_resonance_frequency", fmax_);
        put(res, "yaw_rate_phase_1hz_deg", ph1);
        put(res, "lateral_acceleration_phase_1hz_deg", aph1);
        printf("  yaw-rate gain %.4f 1/s at %.2f Hz, peak/low %.3f at %.2f Hz, phase at 1 Hz "
               "%.1f deg (ay %.1f deg)\n",
               p[0].r_gain, p[0].f, p[0].r_gain > 0 ? gmax / p[0].r_gain : 0, fmax_, ph1, aph1);
        break;
    }
    case RB_HDL_BRAKING: {
        rb_hdl_brake_result b;
        rb_hdl_trace tr = {0, 0, NULL};
        rc = rb_hdl_braking(car, t->speed, t->brake, t->rise, t->stop_speed, t->duration, &tr, &b,
                            err);
        if (rc) break;
        put(res, "initial_speed_kmh", b.V0 * 3.6);
        put(res, "brake", t->brake);
        put(res, "stopping_distance", b.distance);
        put(res, "stopping_time", b.time);
        put(res, "mean_deceleration", b.decel_mean);
        put(res, "peak_deceleration", b.decel_peak);
        int nlock = 0;
        json_t *lk = json_object();
        static const char *wn[4] = {"fl", "fr", "rl", "rr"};
        for (int w = 0; w < 4; w++) {
            nlock += b.lock[w];
            json_object_set_new(lk, wn[w], b.lock[w] ? json_real(b.lock_time[w]) : json_null());
        }
        json_object_set_new(res, "wheel_lock_time", lk);
        put(res, "wheels_locked", nlock);
        put(res, "yaw_at_stop_deg", DEG(b.yaw_end));
        put(res, "lateral_offset_at_stop", b.y_end);
        if (t->brake_limit) {
            /* the best stop without ABS: the largest pedal that locks no wheel, to 0.01 */
            double pedal;
            rb_hdl_brake_result bl;
            if ((rc = rb_hdl_braking_limit(car, t->speed, t->rise, t->stop_speed, t->duration, 0.01,
                                           &pedal, &bl, err)))
                break;
            put(res, "lock_limit_pedal", pedal);
            put(res, "lock_limit_stopping_distance", bl.distance);
            put(res, "lock_limit_mean_deceleration", bl.decel_mean);
            printf("  largest pedal without lock %.3f: %.2f m, mean %.2f m/s^2\n", pedal,
                   bl.distance, bl.decel_mean);
        }
        printf("  brake %.2f from %.0f km/h: %.2f m in %.2f s, mean %.2f m/s^2, %d wheel(s) "
               "locked%s\n",
               t->brake, b.V0 * 3.6, b.distance, b.time, b.decel_mean, nlock,
               nlock ? " (WHEEL LOCK)" : "");
        write_trace(&tr, out, stem, "");
        rb_hdl_trace_free(&tr);
        break;
    }
    case RB_HDL_BRAKING_IN_TURN: {
        rb_hdl_bit_result b;
        rb_hdl_trace tr = {0, 0, NULL}, trr = {0, 0, NULL};
        rc = rb_hdl_braking_in_turn(car, t->radius, t->lateral_acceleration, t->brake, t->rise,
                                    t->duration, &tr, &trr, &b, err);
        if (rc) break;
        put(res, "initial_speed_kmh", b.V0 * 3.6);
        put(res, "initial_lateral_acceleration", b.ay0);
        put(res, "brake", t->brake);
        put(res, "mean_deceleration_1s", b.decel_mean);
        put(res, "yaw_rate_ratio", b.yaw_ratio);
        put(res, "yaw_rate_ratio_reference", b.yaw_ratio_ref);
        put(res, "yaw_angle_deviation_deg", DEG(b.dpsi));
        put(res, "path_deviation", b.path_dev);
        put(res, "max_sideslip_deg", DEG(b.beta_max));
        json_object_set_new(res, "spin", json_boolean(b.spin));
        printf("  from %.1f km/h at %.2f m/s^2, brake %.2f (%.2f m/s^2): yaw-rate ratio %.3f "
               "(reference %.3f), yaw deviation %+.2f deg, path deviation %+.3f m at 1 s%s\n",
               b.V0 * 3.6, b.ay0, t->brake, b.decel_mean, b.yaw_ratio, b.yaw_ratio_ref, DEG(b.dpsi),
               b.path_dev, b.spin ? " (SPIN)" : "");
        write_trace(&tr, out, stem, "");
        write_trace(&trr, out, stem, ".reference");
        rb_hdl_trace_free(&tr), rb_hdl_trace_free(&trr);
        break;
    }
    case RB_HDL_RIDE: {
        rb_hdl_ride_result r;
        rb_hdl_trace tr = {0, 0, NULL};
        rc = rb_hdl_ride(car, t->speed, t->velocity_impulse, t->window, &tr, &r, err);
        if (rc) break;
        const rb_hdl_mode *md[4] = {&r.bounce, &r.pitch, &r.front, &r.rear};
        static const char *mn[4] = {"bounce", "pitch", "front", "rear"};
        for (int k = 0; k < 4; k++) {
            char key[64];
            snprintf(key, sizeof key, "%s_frequency", mn[k]), put(res, key, md[k]->f);
            snprintf(key, sizeof key, "%s_damped_frequency", mn[k]), put(res, key, md[k]->f_damped);
            snprintf(key, sizeof key, "%s_damping_ratio", mn[k]), put(res, key, md[k]->zeta);
            snprintf(key, sizeof key, "%s_fit_rms", mn[k]), put(res, key, md[k]->fit_rms);
            printf("  %s: %.3f Hz (damped %.3f Hz), damping ratio %.3f (fit residual %.3f)\n",
                   mn[k], md[k]->f, md[k]->f_damped, md[k]->zeta, md[k]->fit_rms);
        }
        write_trace(&tr, out, stem, "");
        rb_hdl_trace_free(&tr);
        break;
    }
    default:
        break;
    }
    return rc;
}

/* The criteria against the results: the failures into fails; -1 when a criterion names a value
 * the test does not produce (a bad test file: file:line:col). */
static int check_criteria(const rb_hdl_test *t, json_t *res, json_t *fails, rb_error *err)
{
    for (int k = 0; k < t->ncrit; k++) {
        const rb_hdl_criterion *c = &t->crit[k];
        json_t *v = json_object_get(res, c->key);
        if (!v)
            return rb_error_set(err, t->source, c->line, c->col,
                                "criterion '%s': the %s test has no such result", c->key,
                                rb_hdl_kind_names[t->kind]);
        double x = json_is_boolean(v)  ? (json_is_true(v) ? 1.0 : 0.0)
                   : json_is_number(v) ? json_number_value(v)
                                       : NAN;
        if (!(x >= c->lo && x <= c->hi)) {
            json_t *o = json_object();
            json_object_set_new(o, "value", num(x));
            put(o, "low", c->lo), put(o, "high", c->hi);
            json_object_set(fails, c->key, o);
            json_decref(o);
            printf("  FAILED %s = %.6g, expected %g..%g (%s:%d:%d)\n", c->key, x, c->lo, c->hi,
                   t->source, c->line, c->col);
        }
    }
    return 0;
}

/* 0 passed, 1 bad input, 3 failed */
static int run_file(const char *path, const char *variant, const char *vehicle, const char *out,
                    int quiet)
{
    rb_hdl_test t;
    rb_error err;
    char buf[1400];
    if (rb_handling_load(path, &t, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        return 1;
    }
    if (variant) snprintf(t.car.variant, sizeof t.car.variant, "%s", variant);
    if (vehicle) snprintf(t.car.vehicle, sizeof t.car.vehicle, "%s", vehicle);
    const char *vname = t.car.variant[0] ? t.car.variant : "default";
    char stem[200];
    snprintf(stem, sizeof stem, "%s.%s", t.name, vname);
    if (!quiet) printf("%s (%s), variant %s:\n", t.name, rb_hdl_kind_names[t.kind], vname);
    double w0 = rb_cli_now();
    json_t *root = json_object(), *res = json_object(), *fails = json_object();
    json_object_set_new(root, "test", json_string(t.name));
    json_object_set_new(root, "kind", json_string(rb_hdl_kind_names[t.kind]));
    json_object_set_new(root, "file", json_string(path));
    json_object_set_new(root, "vehicle", json_string(t.car.vehicle));
    json_object_set_new(root, "variant", json_string(vname));
    int rc = run_test(&t, res, out, stem, &err);
    if (rc) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        json_decref(root), json_decref(res), json_decref(fails);
        return 1;
    }
    if (check_criteria(&t, res, fails, &err)) {
        fprintf(stderr, "%s\n", rb_error_str(&err, buf, sizeof buf));
        json_decref(root), json_decref(res), json_decref(fails);
        return 1;
    }
    int failed = json_object_size(fails) > 0;
    json_t *crit = json_object();
    for (int k = 0; k < t.ncrit; k++) {
        json_t *o = json_object();
        put(o, "low", t.crit[k].lo), put(o, "high", t.crit[k].hi);
        json_object_set_new(crit, t.crit[k].key, o);
    }
    json_object_set_new(root, "results", res);
    json_object_set_new(root, "criteria", crit);
    json_object_set_new(root, "failed", fails);
    json_object_set_new(root, "passed", json_boolean(!failed));
    json_object_set_new(root, "wall_seconds", json_real(rb_cli_now() - w0));
    snprintf(buf, sizeof buf, "%s/%s.json", out, stem);
    FILE *jf = rb_file_open_write("rtbush-handling", buf);
    int bad = !jf || json_dumpf(root, jf, JSON_INDENT(2) | JSON_REAL_PRECISION(8)) != 0;
    if (jf && rb_file_close_write(jf, "rtbush-handling", buf)) bad = 1;
    if (bad) {
        json_decref(root);
        return 1;
    }
    json_decref(root);
    if (!quiet)
        printf("  %s -> %s (%.1f s)\n", failed ? "FAILED" : "passed", buf, rb_cli_now() - w0);
    return failed ? 3 : 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

int main(int argc, char **argv)
{
    setlocale(LC_ALL, "C");
    setvbuf(stdout, NULL, _IOLBF, 0);
    const char *variant = NULL, *vehicle = NULL, *out = "handling-out";
    int quiet = 0;
    const rb_opt opts[] = {
        RB_STR("variant", 0, &variant, "NAME",
               "the vehicle variant (ideal, bushing, compliant) instead of the file's"),
        RB_STR("vehicle", 0, &vehicle, "FILE", "a vehicle file instead of the test file's"),
        RB_STR("out", 0, &out, "DIR",
               "where the JSON results and CSV histories go (default "
               "handling-out)"),
        RB_FLAG("quiet", 'q', &quiet, "no per-test header and result lines"), RB_OPT_END};
    const rb_opt_prog prog = {
        .name = "rtbush-handling",
        .usage = "[options] TEST.yaml|DIR...",
        .about =
            "The handling test suite: runs each test file (config/handling/; a directory runs\n"
            "its *.yaml) and writes OUT/NAME.VARIANT.json (results, criteria) and\n"
            "OUT/NAME.VARIANT.csv (docs/handling.md).",
        .footer = "Exit status: 0 every test passed; 1 a bad input, or a file not written in full\n"
                  "(the message names it); 2 a usage error; 3 a test failed its criteria.",
        .min_pos = 1,
        .max_pos = -1};
    int optind_ = rb_opt_parse(&prog, opts, argc, argv);
    if (optind_ < 0) return RB_OPT_EXIT(optind_);
    if (mkdir(out, 0777) && errno != EEXIST) {
        fprintf(stderr, "rtbush-handling: cannot create '%s': %s\n", out, strerror(errno));
        return 1;
    }
    int worst = 0;
    for (int a = optind_; a < argc; a++) {
        struct stat st;
        if (stat(argv[a], &st)) {
            fprintf(stderr, "rtbush-handling: %s: %s\n", argv[a], strerror(errno));
            worst = 1;
            continue;
        }
        if (!S_ISDIR(st.st_mode)) {
            int rc = run_file(argv[a], variant, vehicle, out, quiet);
            if (rc == 1 || (rc && !worst)) worst = rc;
            continue;
        }
        DIR *dir = opendir(argv[a]);
        if (!dir) {
            fprintf(stderr, "rtbush-handling: %s: %s\n", argv[a], strerror(errno));
            worst = 1;
            continue;
        }
        char *names[256];
        int n = 0;
        for (struct dirent *e; (e = readdir(dir)) && n < 256;) {
            size_t len = strlen(e->d_name);
            if (len > 5 && !strcmp(e->d_name + len - 5, ".yaml")) {
                size_t sz = strlen(argv[a]) + len + 2;
                names[n] = malloc(sz);
                snprintf(names[n++], sz, "%s/%s", argv[a], e->d_name);
            }
        }
        closedir(dir);
        qsort(names, (size_t)n, sizeof names[0], cmp_str);
        for (int k = 0; k < n; k++) {
            int rc = run_file(names[k], variant, vehicle, out, quiet);
            if (rc == 1 || (rc && !worst)) worst = rc;
            free(names[k]);
        }
    }
    if (rb_file_check_stdout("rtbush-handling")) write_failed = 1;
    return write_failed ? 1 : worst;
}
