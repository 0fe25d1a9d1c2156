/* test_replay_lockstep [--record OUT.lcmlog] [--duration S]: the test, in process over
 * memq://. An rb_server in lockstep mode (bushing variant, config/scenarios/lane_change_90.yaml,
 * steering rate limit off) is driven by the replay library (rb_replay_run, --lockstep) playing
 * config/inputs/lane_change_90.csv, the server's answer recorded into an LCM log. The recorded
 * VEHICLE_STATE trajectory is then compared with two in-process runs of the same scenario
 * through the same integrator (rb_run_open + rb_step with the server's substeps):
 *
 *   A. "sampled": the CSV's piecewise-linear history sampled at each tick boundary, applied over
 *      each tick as value at the tick start + constant rate (sample(k+1) - sample(k)) / dt, with
 *      the inputs starting from the input filter's rest values (0) at t = 0: what the replay
 *      sends and the server applies. Required: equal to the last bit (memcmp) for every
 *      VEHICLE_STATE field derived from the state (position, orientation, rpy, velocity,
 *      acceleration, angular velocity, speed, road-wheel angles, wheel spin and loads, tire
 *      forces, steering-wheel angle) at every tick, and one answer per input.
 *   B. "batch": rtbush-batch's own loop (rb_run_apply_inputs: the CSV interpolated at each tick
 *      start with the segment's slope, drive torque = drive_torque + max_drive_torque * throttle,
 *      starting at the CSV's t = 0 values). Measured and printed; it differs from A by rounding
 *      in the slopes and by the first tick's drive torque (the server's filter starts at rest,
 *      so tick 0 ramps 0 -> 30 N m), so only a loose bound is checked.
 * Exit 0 on success, 1 on a failure. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "rb_car.h"
#include "rb_input.h"
#include "rb_integrator.h"
#include "rb_replay.h"
#include "rb_server.h"
#include "rtbush_vehicle_state_t.h"

static const char *SCEN = "config/scenarios/lane_change_90.yaml";
static const char *CSV = "config/inputs/lane_change_90.csv";

static void pump(void *user)
{
    rb_server_tick(user);
}

/* The state fields of VEHICLE_STATE as the server fills them, from a run's data. */
static void fill(const rb_run *r, double steer_applied, rtbush_vehicle_state_t *v)
{
    memset(v, 0, sizeof *v);
    rb_server_fill_vehicle_state(r, steer_applied, v);
}

/* The doubles compared (every state-derived field): pointers into v, count. */
#define NCMP (3 + 4 + 3 + 3 + 3 + 3 + 1 + 1 + 2 + 4 + 4 + 12 + 4)
static void flat(const rtbush_vehicle_state_t *v, double *out)
{
    int k = 0;
#define PUT(a, n)                                                                                  \
    for (int i_ = 0; i_ < (n); i_++)                                                               \
        out[k++] = (a)[i_];
    PUT(v->position, 3) PUT(v->orientation, 4) PUT(v->rpy, 3) PUT(v->velocity, 3);
    PUT(v->acceleration, 3) PUT(v->angular_velocity, 3);
    out[k++] = v->speed, out[k++] = v->steering_wheel_angle;
    PUT(v->road_wheel_angle, 2) PUT(v->wheel_spin, 4) PUT(v->wheel_load, 4);
    PUT(&v->tire_force[0][0], 12) PUT(v->aligning_moment, 4);
#undef PUT
}

int main(int argc, char **argv)
{
    const char *record = "/tmp/test_replay_lockstep.lcmlog";
    double duration = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--record") && i + 1 < argc)
            record = argv[++i];
        else if (!strcmp(argv[i], "--duration") && i + 1 < argc)
            duration = atof(argv[++i]);
        else
            return fprintf(stderr, "usage: test_replay_lockstep [--record F] [--duration S]\n"), 2;
    }
    rb_error err;
    char eb[1200];
    rb_server_config cfg;
    rb_server_config_default(&cfg);
    if (rb_server_config_load("config/server.yaml", &cfg, &err) ||
        rb_server_config_set(&cfg, "server.mode", "lockstep", &err) ||
        rb_server_config_set(&cfg, "input.steer_rate_limit_rad_s", "0", &err) ||
        rb_server_config_set(&cfg, "lcm.channel_prefix", "RP.", &err))
        return fprintf(stderr, "%s\n", rb_error_str(&err, eb, sizeof eb)), 1;
    snprintf(cfg.scenario, sizeof cfg.scenario, "%s", SCEN);
    snprintf(cfg.variant, sizeof cfg.variant, "bushing");
    snprintf(cfg.lcm_url, sizeof cfg.lcm_url, "memq://");
    cfg.autostart = 1;
    cfg.pub_state_hz = cfg.rate_hz;
    lcm_t *lcm = lcm_create("memq://");
    if (!lcm) return fprintf(stderr, "no memq://\n"), 1;
    rb_server *srv = rb_server_open(&cfg, lcm, &err);
    if (!srv) return fprintf(stderr, "%s\n", rb_error_str(&err, eb, sizeof eb)), 1;
    int substeps = rb_server_substeps(srv);

    rb_scenario sc;
    if (rb_scenario_load(SCEN, &sc, &err))
        return fprintf(stderr, "%s\n", rb_error_str(&err, eb, sizeof eb)), 1;
    rb_replay_source src;
    if (rb_replay_load_csv(CSV, sc.max_drive_torque, &src, stderr)) return 1;
    rb_replay_opts o = rb_replay_opts_default();
    o.prefix = cfg.prefix;
    o.lockstep = 1;
    o.rate_hz = cfg.rate_hz;
    o.record = record;
    o.duration = duration;
    o.quiet = 0;
    rb_replay_stats st;
    int rc = rb_replay_run(&o, &src, lcm, pump, srv, &st);
    int64_t n = rb_replay_pass_length(&src, &o);
    int fail = 0;
    printf("replay: %lld inputs, %lld answered, %lld events recorded, %.2f s wall, substeps %d\n",
           (long long)st.sent, (long long)st.answered, (long long)st.recorded, st.wall_s, substeps);
    if (rc || st.sent != n || st.answered != n) printf("FAIL: replay rc %d\n", rc), fail = 1;
    rb_server_stop(srv, "test done");
    rb_server_tick(srv);
    if (rb_server_close(srv)) printf("FAIL: server faulted\n"), fail = 1;

    /* the recorded trajectory, by tick */
    rtbush_vehicle_state_t *got = calloc((size_t)n + 1, sizeof *got);
    int *have = calloc((size_t)n + 1, sizeof *have);
    long nstates = 0;
    char chs[80];
    snprintf(chs, sizeof chs, "%sVEHICLE_STATE", cfg.prefix);
    lcm_eventlog_t *log = lcm_eventlog_create(record, "r");
    if (!log) return printf("FAIL: cannot read %s\n", record), 1;
    lcm_eventlog_event_t *ev;
    while ((ev = lcm_eventlog_read_next_event(log))) {
        rtbush_vehicle_state_t v;
        if (!strcmp(ev->channel, chs) &&
            rtbush_vehicle_state_t_decode(ev->data, 0, ev->datalen, &v) >= 0) {
            nstates++;
            if (v.tick >= 1 && v.tick <= n) {
                if (have[v.tick]) printf("FAIL: tick %lld twice\n", (long long)v.tick), fail = 1;
                if (v.input_seq != o.seq0 + v.tick - 1)
                    printf("FAIL: tick %lld answers seq %lld\n", (long long)v.tick,
                           (long long)v.input_seq),
                        fail = 1;
                got[v.tick] = v, have[v.tick] = 1;
            }
            rtbush_vehicle_state_t_decode_cleanup(&v);
        }
        lcm_eventlog_free_event(ev);
    }
    lcm_eventlog_destroy(log);
    for (int64_t k = 1; k <= n; k++)
        if (!have[k]) {
            printf("FAIL: no recorded VEHICLE_STATE for tick %lld\n", (long long)k);
            fail = 1;
            break;
        }
    printf("recorded: %ld VEHICLE_STATE events, ticks 1..%lld\n", nstates, (long long)n);

    /* A: the sampled history, applied as the server's input stage does */
    rb_run_opts ro = rb_run_opts_default();
    ro.variant = "bushing", ro.substeps = 0;
    rb_run ra, rbt;
    if (rb_run_open(&ra, SCEN, &ro, &err) || rb_run_open(&rbt, SCEN, &ro, &err))
        return fprintf(stderr, "%s\n", rb_error_str(&err, eb, sizeof eb)), 1;
    int64_t period_ns = llround(1e9 / cfg.rate_hz);
    double dt = (double)period_ns * 1e-9;
    if (dt != rbt.m->integ.dt)
        printf("note: server dt %.17g, model dt %.17g\n", dt, rbt.m->integ.dt);
    double prev[3] = {0, 0, 0}; /* the input filter's rest values at start */
    long bit_mismatch = 0, first_bad = -1;
    double maxdiff_a = 0, maxd_b[NCMP];
    int nt_b = 0;
    memset(maxd_b, 0, sizeof maxd_b);
    int bsub = 0;
    {
        rb_stability sst;
        rb_integrator_chosen(rbt.d, &sst);
        bsub = sst.substeps;
    }
    /* C: A started from the CSV's t = 0 values instead of the filter's rest values (what the
     * server cannot do: its filter starts at rest), to tell the two causes of B's difference */
    rb_run rc_;
    if (rb_run_open(&rc_, SCEN, &ro, &err))
        return fprintf(stderr, "%s\n", rb_error_str(&err, eb, sizeof eb)), 1;
    /* D: rtbush-batch's loop with the tick start time set to k dt as the server does (batch
     * accumulates it: 0.10000000000000007 at tick 100) */
    rb_run rd_;
    if (rb_run_open(&rd_, SCEN, &ro, &err))
        return fprintf(stderr, "%s\n", rb_error_str(&err, eb, sizeof eb)), 1;
    double maxd_d[NCMP], maxd_dc[NCMP];
    memset(maxd_d, 0, sizeof maxd_d);
    memset(maxd_dc, 0, sizeof maxd_dc);
    long knot_ticks = 0;
    double knot_rate_err = 0;
    double prevc[3], maxd_cb[NCMP];
    memset(maxd_cb, 0, sizeof maxd_cb);
    {
        double v0[4], r0[4];
        rb_inputs_at(&src.ser, 0.0, v0, r0);
        prevc[0] = v0[0], prevc[1] = v0[1] + (v0[3] != 0 ? v0[3] / sc.max_drive_torque : 0);
        prevc[2] = v0[2];
    }
    double sprev = prevc[0]; /* the steering sample at the tick start, from the CSV's t = 0 */
    for (int64_t k = 0; k < n && !fail; k++) {
        rb_replay_sample s;
        rb_replay_lockstep_sample(&src, &o, k, &s);
        double t0 = (double)k * dt, next[3] = {s.steer, s.throttle, s.brake}, rate[3];
        for (int q = 0; q < 3; q++)
            rate[q] = (next[q] - prev[q]) / dt;
        rb_data *d = ra.d;
        const rb_car *c = &ra.car;
        d->t = t0;
        d->input_t0 = t0;
        if (c->steer >= 0) d->input[c->steer] = prev[0], d->input_rate[c->steer] = rate[0];
        if (c->drive >= 0) {
            double T = ra.sc.max_drive_torque * (double)s.gear;
            d->input[c->drive] = T * prev[1], d->input_rate[c->drive] = T * rate[1];
        }
        if (c->brake >= 0) d->input[c->brake] = prev[2], d->input_rate[c->brake] = rate[2];
        rb_integrator_inputs_changed(ra.m, d);
        if (rb_step(ra.m, d, dt, substeps)) {
            printf("FAIL: reference A step failed at tick %lld\n", (long long)k);
            fail = 1;
            break;
        }
        double steer_applied = prev[0] + rate[0] * dt;
        memcpy(prev, next, sizeof prev);
        rtbush_vehicle_state_t va;
        fill(&ra, steer_applied, &va);
        double fa[NCMP], fg[NCMP];
        flat(&va, fa);
        flat(&got[k + 1], fg);
        if (memcmp(fa, fg, sizeof fa)) {
            if (first_bad < 0) first_bad = (long)k + 1;
            bit_mismatch++;
            for (int i = 0; i < NCMP; i++)
                if (fabs(fa[i] - fg[i]) > maxdiff_a) maxdiff_a = fabs(fa[i] - fg[i]);
        }
        {
            double ratec[3];
            for (int q = 0; q < 3; q++)
                ratec[q] = (next[q] - prevc[q]) / dt;
            rb_data *dc = rc_.d;
            dc->t = t0;
            dc->input_t0 = t0;
            if (c->steer >= 0) dc->input[c->steer] = prevc[0], dc->input_rate[c->steer] = ratec[0];
            if (c->drive >= 0) {
                double T = rc_.sc.max_drive_torque * (double)s.gear;
                dc->input[c->drive] = T * prevc[1], dc->input_rate[c->drive] = T * ratec[1];
            }
            if (c->brake >= 0) dc->input[c->brake] = prevc[2], dc->input_rate[c->brake] = ratec[2];
            rb_integrator_inputs_changed(rc_.m, dc);
            rb_step(rc_.m, dc, dt, substeps);
            memcpy(prevc, next, sizeof prevc);
        }
        /* B: rtbush-batch's loop */
        if (!nt_b) {
            rb_run_apply_inputs(&rbt);
            {
                /* the batch's applied steering against the sampled one over this tick */
                double rs = (next[0] - sprev) / dt;
                sprev = next[0];
                double e = fabs(rbt.d->input_rate[rbt.car.steer] - rs);
                if (e > 1e-6) knot_ticks++;
                if (e > knot_rate_err) knot_rate_err = e;
            }
            rd_.d->t = t0;
            rb_run_apply_inputs(&rd_);
            rb_step(rd_.m, rd_.d, dt, 0);
            if (rb_step(rbt.m, rbt.d, rbt.m->integ.dt, 0)) {
                nt_b = 1;
                continue;
            }
            rtbush_vehicle_state_t vb;
            double tb = rbt.d->t, vin[4], rin[4];
            rb_inputs_at(&rbt.in, tb, vin, rin);
            fill(&rbt, vin[0], &vb);
            double fb[NCMP];
            flat(&vb, fb);
            for (int i = 0; i < NCMP; i++)
                if (fabs(fb[i] - fg[i]) > maxd_b[i]) maxd_b[i] = fabs(fb[i] - fg[i]);
            rtbush_vehicle_state_t vd;
            fill(&rd_, vin[0], &vd);
            double fdd[NCMP];
            flat(&vd, fdd);
            for (int i = 0; i < NCMP; i++)
                if (fabs(fdd[i] - fg[i]) > maxd_d[i]) maxd_d[i] = fabs(fdd[i] - fg[i]);
            rtbush_vehicle_state_t vc;
            fill(&rc_, vin[0], &vc);
            double fc[NCMP];
            flat(&vc, fc);
            for (int i = 0; i < NCMP; i++) {
                if (fabs(fb[i] - fc[i]) > maxd_cb[i]) maxd_cb[i] = fabs(fb[i] - fc[i]);
                if (fabs(fdd[i] - fc[i]) > maxd_dc[i]) maxd_dc[i] = fabs(fdd[i] - fc[i]);
            }
        }
    }
    printf("A (CSV sampled at tick boundaries, linear within each tick, same integrator, "
           "%d substeps): %lld ticks x %d fields compared bitwise: %ld ticks differ",
           substeps, (long long)n, NCMP, bit_mismatch);
    if (bit_mismatch)
        printf(" (first tick %ld, max |diff| %.3g)\n", first_bad, maxdiff_a), fail = 1;
    else
        printf(" -> equal to the last bit\n");
    printf("B (rtbush-batch's loop, %d substeps%s): max |diff| position %.3g %.3g %.3g m, "
           "velocity %.3g %.3g %.3g m/s, yaw rate %.3g rad/s, rpy %.3g %.3g %.3g rad, "
           "wheel load %.3g N\n",
           bsub, nt_b ? ", STEP FAILED" : "", maxd_b[0], maxd_b[1], maxd_b[2], maxd_b[10],
           maxd_b[11], maxd_b[12], maxd_b[18], maxd_b[7], maxd_b[8], maxd_b[9],
           fmax(fmax(maxd_b[27], maxd_b[28]), fmax(maxd_b[29], maxd_b[30])));
    double cb_all = 0;
    for (int i = 0; i < NCMP; i++)
        if (i != 20) cb_all = fmax(cb_all, maxd_cb[i]); /* 20: steering shown differently */
    printf("C (A started from the CSV's t = 0 inputs) vs B: max |diff| position %.3g %.3g %.3g m, "
           "yaw rate %.3g rad/s, any state field %.3g\n",
           maxd_cb[0], maxd_cb[1], maxd_cb[2], maxd_cb[18], cb_all);
    printf(
        "   B's tick start time drifts from k dt: at %ld ticks its steering rate differs from the "
        "sampled one by > 1e-6 rad/s (max %.3g rad/s: the previous CSV segment's slope)\n",
        knot_ticks, knot_rate_err);
    printf("D (B with the tick start time set to k dt, as the server) vs the replay: max |diff| "
           "position %.3g %.3g %.3g m, yaw rate %.3g rad/s\n",
           maxd_d[0], maxd_d[1], maxd_d[2], maxd_d[18]);
    double dc_all = 0;
    for (int i = 0; i < NCMP; i++)
        if (i != 20) dc_all = fmax(dc_all, maxd_dc[i]);
    printf("D vs C (same start; left: slope and drive-torque rounding): max |diff| position %.3g "
           "%.3g %.3g m, yaw rate %.3g rad/s, any state field %.3g\n",
           maxd_dc[0], maxd_dc[1], maxd_dc[2], maxd_dc[18], dc_all);
    rb_run_close(&rc_);
    rb_run_close(&rd_);
    if (nt_b || !(maxd_b[1] < 1e-2)) printf("FAIL: batch run too far from the replay\n"), fail = 1;
    rb_run_close(&ra);
    rb_run_close(&rbt);
    rb_replay_source_free(&src);
    free(got);
    free(have);
    lcm_destroy(lcm);
    printf("%s\n", fail ? "test_replay_lockstep: FAIL" : "test_replay_lockstep: ok");
    return fail;
}
