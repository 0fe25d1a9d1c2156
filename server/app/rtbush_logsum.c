/* rtbush_logsum.c: the rtbush-logsum program: summary of an LCM event log of one server run
 * (lcm-logger), read with rb_lcmlog and the generated decoders.
 *
 *   rtbush-logsum [--prefix P] [--csv FILE] [--json FILE] [--min-states N] LOG
 *     timing percentiles (compute, wake latency) and overruns from the last TIMING, the
 *     real-time factor (simulated time of VEHICLE_STATE over the log's wall time), peak lateral
 *     acceleration and displacement, the rb1 bushings' peak deformations (radial, axial, tilt,
 *     torsion) from BUSHING_LOADS, the last SIM_STATUS. --csv writes t, y, ay, steer, rb1_l radial,
 *     rb1_r radial per VEHICLE_STATE (the newest BUSHING_LOADS), for plotting.
 *     Exit 1 when a FAULT was reported, TIMING says HEALTH_FAULT, or fewer than N (default 1)
 *     VEHICLE_STATE or no TIMING were logged, or the CSV could not be written; 3 when the log is
 *     damaged (rb_lcmlog.h: each corrupted event reported with its offset, the events after it
 *     still read; takes precedence over 1); 2 on bad options.
 *
 *   rtbush-logsum --check-inputs [--prefix P] INPUT_LOG STATE_LOG
 *     every DRIVER_INPUT of INPUT_LOG must have been applied by the server of STATE_LOG: a
 *     VEHICLE_STATE with that input_seq and the same steering_wheel_angle, and every
 *     VEHICLE_STATE's input_seq must be one of INPUT_LOG. Exit 0 when so, else 1; 3 when a log
 *     is damaged.
 *
 * The logs are read with rb_lcmlog (server/io), which checks every event header against the
 * file before allocating, not with liblcm's reader.
 */
#include <math.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb_file.h"
#include "rb_json_file.h"
#include "rb_lcmlog.h"

#include "rb_msgcheck.h"
#include "rb_opt.h"
#include "rtbush_bushing_loads_t.h"
#include "rtbush_driver_input_t.h"
#include "rtbush_sim_status_t.h"
#include "rtbush_timing_t.h"
#include "rtbush_vehicle_state_t.h"

static const char *g_prefix = "CAR1.";

static int is_ch(const char *ch, const char *name)
{
    size_t n = strlen(g_prefix);
    return !strncmp(ch, g_prefix, n) && !strcmp(ch + n, name);
}

typedef struct inp {
    int64_t seq;
    double steer;
    int seen;
} inp;

static int cmp_inp(const void *a, const void *b)
{
    int64_t x = ((const inp *)a)->seq, y = ((const inp *)b)->seq;
    return x < y ? -1 : x > y;
}

static int check_inputs(const char *inlog, const char *statelog)
{
    rb_lcmlog L;
    const char *why;
    if (rb_lcmlog_open(&L, inlog, stderr, &why))
        return fprintf(stderr, "rtbush-logsum: cannot read %s: %s\n", inlog, why), 1;
    inp *in = NULL;
    size_t n = 0, cap = 0;
    int64_t damaged = 0;
    rb_lcmlog_event e, *ev = &e;
    int r;
    while ((r = rb_lcmlog_next(&L, ev)) > 0) {
        rtbush_driver_input_t m;
        if (is_ch(ev->channel, "DRIVER_INPUT") &&
            rtbush_driver_input_t_decode(ev->data, 0, ev->datalen, &m) > 0) {
            if (n == cap) {
                cap = cap ? 2 * cap : 1024;
                inp *ni = realloc(in, cap * sizeof *in);
                if (!ni) {
                    free(in);
                    rb_lcmlog_close(&L);
                    return fprintf(stderr, "rtbush-logsum: out of memory\n"), 1;
                }
                in = ni;
            }
            in[n++] = (inp){m.seq, m.steering_wheel_angle, 0};
        }
    }
    damaged += L.damaged;
    rb_lcmlog_close(&L);
    if (r < 0) return free(in), 1;
    if (!n) {
        free(in);
        fprintf(stderr, "rtbush-logsum: no %sDRIVER_INPUT in %s\n", g_prefix, inlog);
        return damaged ? 3 : 1;
    }
    qsort(in, n, sizeof *in, cmp_inp);
    if (rb_lcmlog_open(&L, statelog, stderr, &why)) {
        free(in);
        return fprintf(stderr, "rtbush-logsum: cannot read %s: %s\n", statelog, why), 1;
    }
    long nstate = 0, unknown = 0, mismatch = 0, before = 0;
    double maxdiff = 0;
    while ((r = rb_lcmlog_next(&L, ev)) > 0) {
        rtbush_vehicle_state_t m;
        if (is_ch(ev->channel, "VEHICLE_STATE") &&
            rtbush_vehicle_state_t_decode(ev->data, 0, ev->datalen, &m) > 0) {
            nstate++;
            if (m.input_seq < 0) {
                before++;
            } else {
                inp key = {m.input_seq, 0, 0};
                inp *p = bsearch(&key, in, n, sizeof *in, cmp_inp);
                if (!p) {
                    if (unknown++ < 5)
                        fprintf(stderr, "tick %lld: input_seq %lld is not in %s\n",
                                (long long)m.tick, (long long)m.input_seq, inlog);
                } else {
                    double d = fabs(p->steer - m.steering_wheel_angle);
                    if (d > maxdiff) maxdiff = d;
                    if (d > 1e-9 && mismatch++ < 5)
                        fprintf(stderr,
                                "tick %lld: input_seq %lld: steering %.9f applied, %.9f logged\n",
                                (long long)m.tick, (long long)m.input_seq, m.steering_wheel_angle,
                                p->steer);
                    p->seen = 1;
                }
            }
        }
    }
    damaged += L.damaged;
    rb_lcmlog_close(&L);
    if (r < 0) return free(in), 1;
    size_t unseen = 0;
    for (size_t i = 0; i < n; i++)
        if (!in[i].seen && unseen++ < 5)
            fprintf(stderr, "input seq %lld of %s was never applied\n", (long long)in[i].seq,
                    inlog);
    printf("check-inputs: %zu logged inputs (seq %lld..%lld), %ld states (%ld before the first "
           "input), %zu inputs not applied, %ld states with an unknown input_seq, %ld steering "
           "mismatches (max |diff| %.3g rad)\n",
           n, (long long)in[0].seq, (long long)in[n - 1].seq, nstate, before, unseen, unknown,
           mismatch, maxdiff);
    free(in);
    if (rb_file_check_stdout("rtbush-logsum")) return 1;
    if (damaged) return 3;
    return (nstate && !unseen && !unknown && !mismatch) ? 0 : 1;
}

static double us(int64_t ns)
{
    return ns * 1e-3;
}

int main(int argc, char **argv)
{
    const char *csv = NULL, *json = NULL;
    long long min_states = 1;
    int check = 0;
    const rb_opt opts[] = {
        RB_STR("prefix", 0, &g_prefix, "P", "channel prefix (default CAR1.)"),
        RB_STR("csv", 0, &csv, "FILE",
               "write t, y, ay, steer, rb1_l and rb1_r radial deformation per VEHICLE_STATE"),
        RB_STR("json", 0, &json, "FILE", "write the summary as JSON"),
        RB_INT64("min-states", 0, &min_states, "N",
                 "fewer VEHICLE_STATE than N is a failure (default 1)", 0, 9e18),
        RB_FLAG("check-inputs", 0, &check,
                "INPUT_LOG STATE_LOG: every logged DRIVER_INPUT applied, every state's input "
                "logged"),
        RB_OPT_END};
    const rb_opt_prog prog = {
        .name = "rtbush-logsum",
        .usage = "[--prefix P] [--csv FILE] [--json FILE] [--min-states N] LOG\n"
                 "       rtbush-logsum --check-inputs [--prefix P] INPUT_LOG STATE_LOG",
        .about = "Summary of an LCM event log of one server run: timing, real-time factor, peak "
                 "lateral acceleration\nand displacement, the rb1 bushings' peak deformations, "
                 "the last SIM_STATUS.",
        .footer = "Exit status: 0 ok; 1 a FAULT, HEALTH_FAULT, too few VEHICLE_STATE, no\n"
                  "TIMING, a mismatch (--check-inputs) or an output that could not be written;\n"
                  "2 bad options; 3 the log is damaged (each corrupted event reported with its\n"
                  "file offset; the events after it are read and summarised).",
        .min_pos = 1,
        .max_pos = 2};
    int i = rb_opt_parse(&prog, opts, argc, argv);
    if (i < 0) return RB_OPT_EXIT(i);
    if (check) {
        if (argc - i != 2)
            return rb_opt_usage_error(&prog, "--check-inputs needs 2 logs (got %d)", argc - i),
                   RB_EXIT_USAGE;
        if (csv || json)
            return rb_opt_usage_error(&prog, "--csv and --json summarise one log: not with "
                                             "--check-inputs"),
                   RB_EXIT_USAGE;
        return check_inputs(argv[i], argv[i + 1]);
    }
    if (argc - i != 1)
        return rb_opt_usage_error(&prog, "one log expected (got %d)", argc - i), RB_EXIT_USAGE;
    const char *path = argv[i];
    rb_lcmlog L;
    const char *why;
    if (rb_lcmlog_open(&L, path, stderr, &why))
        return fprintf(stderr, "rtbush-logsum: cannot read %s: %s\n", path, why), 1;
    FILE *out = NULL;
    int out_errno = 0;
    if (csv) {
        out = rb_file_open_write("rtbush-logsum", csv);
        if (!out) return rb_lcmlog_close(&L), 1;
        fprintf(out, "t,y,ay,steering_wheel_angle,rb1_l_radial,rb1_r_radial\n");
    }
    long nstate = 0, ntiming = 0, nloads = 0, ninput = 0, nstatus = 0, faults = 0;
    long nmotion = 0, nsteer = 0, nroad = 0; /* MOTION_CUE, STEERING_FEEDBACK, ROAD_STATE */
    rtbush_timing_t tm;
    memset(&tm, 0, sizeof tm);
    char last_state[16] = "none", last_msg[512] = "";
    static const char *const state_names[] = {"init",   "ready", "running",
                                              "paused", "fault", "stopped"};
    int64_t t_first = -1, t_last = -1, ev_first = -1, ev_last = -1;
    double ay_peak = 0, ay_t = 0, y_peak = 0, y_t = 0, steer_peak = 0;
    int rbi[2] = {-1, -1}, have_rb_names = 0;
    double rad[2] = {0, 0};  /* the newest rb1 radial deformations */
    double pk[2][4] = {{0}}; /* peak radial, axial, tilt, torsion per rb1 */
    double pkf[2] = {0, 0};
    char rbname[2][64] = {"rb1_l", "rb1_r"};
    rb_lcmlog_event e, *ev = &e;
    int r;
    while ((r = rb_lcmlog_next(&L, ev)) > 0) {
        const char *ch = ev->channel;
        if (is_ch(ch, "VEHICLE_STATE")) {
            rtbush_vehicle_state_t m;
            if (rtbush_vehicle_state_t_decode(ev->data, 0, ev->datalen, &m) > 0) {
                nstate++;
                if (t_first < 0) t_first = m.utime, ev_first = ev->timestamp;
                t_last = m.utime, ev_last = ev->timestamp;
                double t = m.utime * 1e-6;
                if (fabs(m.acceleration[1]) > fabs(ay_peak)) ay_peak = m.acceleration[1], ay_t = t;
                if (fabs(m.position[1]) > fabs(y_peak)) y_peak = m.position[1], y_t = t;
                if (fabs(m.steering_wheel_angle) > fabs(steer_peak))
                    steer_peak = m.steering_wheel_angle;
                if (out &&
                    fprintf(out, "%.6f,%.6g,%.6g,%.6g,%.6g,%.6g\n", t, m.position[1],
                            m.acceleration[1], m.steering_wheel_angle, rad[0], rad[1]) < 0 &&
                    !out_errno)
                    out_errno = errno; /* the reason, which the close may no longer see */
            }
        } else if (is_ch(ch, "BUSHING_LOADS")) {
            rtbush_bushing_loads_t m;
            if (rtbush_bushing_loads_t_decode_checked(ev->data, ev->datalen, &m) > 0) {
                nloads++;
                if (!have_rb_names) {
                    have_rb_names = 1;
                    for (int k = 0, j = 0; k < m.n && j < 2; k++)
                        if (!strncmp(m.name[k], "rb1", 3)) {
                            rbi[j] = k;
                            snprintf(rbname[j], sizeof rbname[j], "%s", m.name[k]);
                            j++;
                        }
                }
                for (int j = 0; j < 2; j++) {
                    int k = rbi[j];
                    if (k < 0 || k >= m.n) continue;
                    const double *d = m.deformation[k];
                    double v[4] = {hypot(d[0], d[1]), fabs(d[2]), hypot(d[3], d[4]), fabs(d[5])};
                    rad[j] = v[0];
                    for (int q = 0; q < 4; q++)
                        if (v[q] > pk[j][q]) pk[j][q] = v[q];
                    if (m.peak_force[k] > pkf[j]) pkf[j] = m.peak_force[k];
                }
                rtbush_bushing_loads_t_decode_cleanup(&m);
            }
        } else if (is_ch(ch, "TIMING")) {
            if (rtbush_timing_t_decode(ev->data, 0, ev->datalen, &tm) > 0) ntiming++;
        } else if (is_ch(ch, "DRIVER_INPUT")) {
            ninput++;
        } else if (is_ch(ch, "MOTION_CUE")) {
            nmotion++;
        } else if (is_ch(ch, "STEERING_FEEDBACK")) {
            nsteer++;
        } else if (is_ch(ch, "ROAD_STATE")) {
            nroad++;
        } else if (is_ch(ch, "SIM_STATUS")) {
            rtbush_sim_status_t m;
            if (rtbush_sim_status_t_decode_checked(ev->data, ev->datalen, &m) > 0) {
                nstatus++;
                if (m.state == RTBUSH_SIM_STATUS_T_FAULT) {
                    if (!faults) fprintf(stderr, "rtbush-logsum: FAULT: %s\n", m.message);
                    faults++;
                }
                snprintf(last_state, sizeof last_state, "%s",
                         m.state >= 0 && m.state <= 5 ? state_names[m.state] : "?");
                snprintf(last_msg, sizeof last_msg, "%s", m.message);
                rtbush_sim_status_t_decode_cleanup(&m);
            }
        }
    }
    int64_t damaged = L.damaged;
    rb_lcmlog_close(&L);
    int write_failed = rb_file_close_write_errno(out, "rtbush-logsum", csv, out_errno) != 0;
    if (r < 0) return 1;

    printf("log %s: %ld VEHICLE_STATE, %ld BUSHING_LOADS, %ld TIMING, %ld DRIVER_INPUT, %ld "
           "SIM_STATUS, %ld MOTION_CUE, %ld STEERING_FEEDBACK, %ld ROAD_STATE (prefix \"%s\")\n",
           path, nstate, nloads, ntiming, ninput, nstatus, nmotion, nsteer, nroad, g_prefix);
    if (ntiming) {
        printf("timing (last TIMING, tick %lld, %d Hz, %d substeps, budget %.1f us):\n",
               (long long)tm.tick, tm.rate_hz, tm.substeps, us(tm.budget_ns));
        printf("  since start  compute p50 %7.1f  p99 %7.1f  max %8.1f us;  wake latency p50 "
               "%7.1f  p99 %7.1f  max %8.1f us\n",
               us(tm.total_compute_p50_ns), us(tm.total_compute_p99_ns),
               us(tm.total_compute_max_ns), us(tm.total_wake_latency_p50_ns),
               us(tm.total_wake_latency_p99_ns), us(tm.total_wake_latency_max_ns));
        printf("  last window  compute p50 %7.1f  p99 %7.1f  max %8.1f us;  wake latency p50 "
               "%7.1f  p99 %7.1f  max %8.1f us (%d ticks)\n",
               us(tm.window_compute_p50_ns), us(tm.window_compute_p99_ns),
               us(tm.window_compute_max_ns), us(tm.window_wake_latency_p50_ns),
               us(tm.window_wake_latency_p99_ns), us(tm.window_wake_latency_max_ns),
               tm.window_ticks);
        printf("  overruns %lld, skipped ticks %lld, late publishes %lld (since start); health "
               "%s\n",
               (long long)tm.total_tick_overruns, (long long)tm.total_skipped_ticks,
               (long long)tm.total_late_publishes,
               tm.health == 0   ? "ok"
               : tm.health == 1 ? "degraded"
                                : "FAULT");
    }
    if (nstate > 1) {
        double sim = (t_last - t_first) * 1e-6, wall = (ev_last - ev_first) * 1e-6;
        printf("real-time factor %.4f (%.3f s simulated in %.3f s of log time; last TIMING "
               "window: %.4f)\n",
               wall > 0 ? sim / wall : 0.0, sim, wall, tm.real_time_factor);
        printf("peak lateral acceleration %+.3f m/s^2 (%.2f g) at t = %.3f s; peak lateral "
               "displacement %+.3f m at t = %.3f s; peak steering-wheel angle %+.4f rad\n",
               ay_peak, ay_peak / 9.80665, ay_t, y_peak, y_t, steer_peak);
    }
    for (int j = 0; j < 2; j++)
        if (rbi[j] >= 0)
            printf("%s peak deformation: radial %.4f mm, axial %.4f mm, tilt %.4f mrad, torsion "
                   "%.4f mrad; peak force %.1f N\n",
                   rbname[j], pk[j][0] * 1e3, pk[j][1] * 1e3, pk[j][2] * 1e3, pk[j][3] * 1e3,
                   pkf[j]);
    printf("last SIM_STATUS: %s%s%s\n", last_state, *last_msg ? ": " : "", last_msg);
    int ok = 1;
    if (faults) ok = 0, fprintf(stderr, "rtbush-logsum: %ld FAULT statuses\n", faults);
    if (ntiming && tm.health == RTBUSH_TIMING_T_HEALTH_FAULT)
        ok = 0, fprintf(stderr, "rtbush-logsum: last TIMING reports HEALTH_FAULT\n");
    if (nstate < min_states)
        ok = 0, fprintf(stderr, "rtbush-logsum: %ld VEHICLE_STATE, at least %lld expected\n",
                        nstate, min_states);
    if (!ntiming) ok = 0, fprintf(stderr, "rtbush-logsum: no TIMING in the log\n");
    if (json) {
        json_t *root = json_object();
        json_object_set_new(root, "log", rb_json_str(path));
        json_object_set_new(root, "prefix", rb_json_str(g_prefix));
        json_object_set_new(
            root, "counts",
            json_pack("{sI sI sI sI sI sI sI}", "vehicle_state", (json_int_t)nstate,
                      "bushing_loads", (json_int_t)nloads, "timing", (json_int_t)ntiming,
                      "driver_input", (json_int_t)ninput, "sim_status", (json_int_t)nstatus,
                      "motion_cue", (json_int_t)nmotion, "steering_feedback", (json_int_t)nsteer));
        if (ntiming) {
            json_t *t = json_object();
            json_object_set_new(t, "tick", json_integer(tm.tick));
            json_object_set_new(t, "rate_hz", json_integer(tm.rate_hz));
            json_object_set_new(t, "substeps", json_integer(tm.substeps));
            json_object_set_new(t, "budget_us", rb_json_num(us(tm.budget_ns)));
            json_object_set_new(t, "compute_p50_us", rb_json_num(us(tm.total_compute_p50_ns)));
            json_object_set_new(t, "compute_p99_us", rb_json_num(us(tm.total_compute_p99_ns)));
            json_object_set_new(t, "compute_max_us", rb_json_num(us(tm.total_compute_max_ns)));
            json_object_set_new(t, "wake_latency_p50_us",
                                rb_json_num(us(tm.total_wake_latency_p50_ns)));
            json_object_set_new(t, "wake_latency_p99_us",
                                rb_json_num(us(tm.total_wake_latency_p99_ns)));
            json_object_set_new(t, "wake_latency_max_us",
                                rb_json_num(us(tm.total_wake_latency_max_ns)));
            json_object_set_new(t, "overruns", json_integer(tm.total_tick_overruns));
            json_object_set_new(t, "skipped_ticks", json_integer(tm.total_skipped_ticks));
            json_object_set_new(t, "late_publishes", json_integer(tm.total_late_publishes));
            json_object_set_new(t, "health",
                                json_string(tm.health == 0   ? "ok"
                                            : tm.health == 1 ? "degraded"
                                                             : "fault"));
            json_object_set_new(root, "timing", t);
        }
        if (nstate > 1) {
            double sim = (t_last - t_first) * 1e-6, wall = (ev_last - ev_first) * 1e-6;
            json_object_set_new(root, "real_time_factor", rb_json_num(wall > 0 ? sim / wall : 0.0));
            json_object_set_new(root, "simulated_s", rb_json_num(sim));
            json_object_set_new(root, "log_s", rb_json_num(wall));
            json_object_set_new(
                root, "peak_lateral_acceleration",
                json_pack("{so so}", "value_m_s2", rb_json_num(ay_peak), "t_s", rb_json_num(ay_t)));
            json_object_set_new(
                root, "peak_lateral_displacement",
                json_pack("{so so}", "value_m", rb_json_num(y_peak), "t_s", rb_json_num(y_t)));
            json_object_set_new(root, "peak_steering_wheel_angle_rad", rb_json_num(steer_peak));
        }
        json_t *bush = json_array();
        for (int j = 0; j < 2; j++)
            if (rbi[j] >= 0)
                json_array_append_new(
                    bush,
                    json_pack("{so so so so so so}", "name", rb_json_str(rbname[j]), "radial_mm",
                              rb_json_num(pk[j][0] * 1e3), "axial_mm", rb_json_num(pk[j][1] * 1e3),
                              "tilt_mrad", rb_json_num(pk[j][2] * 1e3), "torsion_mrad",
                              rb_json_num(pk[j][3] * 1e3), "peak_force_n", rb_json_num(pkf[j])));
        json_object_set_new(root, "bushings", bush);
        json_object_set_new(
            root, "last_status",
            json_pack("{ss so}", "state", last_state, "message", rb_json_str(last_msg)));
        json_object_set_new(root, "faults", json_integer(faults));
        json_object_set_new(root, "damaged_events", json_integer(damaged));
        json_object_set_new(root, "ok", json_boolean(ok && !damaged));
        if (rb_json_write_path(root, "rtbush-logsum", json)) ok = 0;
        json_decref(root);
    }
    if (rb_file_check_stdout("rtbush-logsum") || write_failed) ok = 0;
    if (damaged) return 3;
    return ok ? 0 : 1;
}
