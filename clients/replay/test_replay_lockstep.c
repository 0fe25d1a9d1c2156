/* test_replay_lockstep [--record OUT.lcmlog] [--duration S]: the test, in process over
 * memq://. An rb_server in lockstep mode (bushing variant, config/scenarios/lane_change_90.yaml,
 * config/server.yaml as it is: steering-rate limit 15 rad/s on) is driven by the replay library
 * (rb_replay_run, --lockstep) playing config/inputs/lane_change_90.csv, the server's answer
 * recorded into an LCM log. The recorded VEHICLE_STATE trajectory is compared with rtbush-batch's
 * own loop on the same scenario (rb_run_open, then per tick rb_run_apply_inputs and
 * rb_step(m, d, dt, 0), as server/tools/rtbush_batch.c does):
 *
 *   required: equal to the last bit (memcmp) for every VEHICLE_STATE field derived from the state
 *   (position, orientation, rpy, velocity, acceleration, angular velocity, speed, applied
 *   steering-wheel angle, road-wheel angles, wheel spin and loads, tire forces, aligning
 *   moments) at every tick, one answer per input, the same substeps on both sides, and the
 *   steering-rate limit never reached (it would be a reason to differ, rb_car.h).
 *
 * The batch holds the inputs as the server applies them (rb_run_apply_inputs: from the previous
 * tick's input, rest before the first, to the history at the tick's end, drive torque as
 * throttle). A negative control runs the loop with the rule batch used before (the history and
 * its segment slope at each tick start, the CSV's t = 0 values at t = 0, drive torque added
 * apart): it must differ from the replay (measured: 1.3e-4 m in x, from the first tick's drive
 * torque; 26 N in a tire force), so the comparison can fail. Exit 0 on success, 1 on a
 * failure.
 *
 * With --scenario S --csv C --variant V --want-raises N (issue 13, the running stable-step
 * estimate): the same comparison on another scenario, where the integrator must raise its RKC
 * stages at least N times during the run (on both sides: the bitwise comparison shows the
 * server raised them at the same ticks). The negative control is then the batch loop with the
 * running estimate off (rb_run_opts.recheck_every -1, the start-up stages throughout): it must
 * differ from the replay.
 *
 * With --want-table T (issue 18): the run's integrator table must be T (the variant's own in
 * the vehicle file, integrator.variants), on the server and in the batch loop: with T mrkc2
 * both must run the multirate integrator (its fast partition), otherwise neither. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb_lcmlog.h"

#include "rb_car.h"
#include "rb_input.h"
#include "rb_integrator.h"
#include "rb_replay.h"
#include "rb_server.h"
#include "rtbush_driver_input_t.h"
#include "rtbush_vehicle_state_t.h"

static const char *SCEN = "config/scenarios/lane_change_90.yaml";
static const char *CSV = "config/inputs/lane_change_90.csv";
static const char *VARIANT = "bushing";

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
    int want_raises = -1;
    const char *want_table = NULL;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--record") && i + 1 < argc)
            record = argv[++i];
        else if (!strcmp(argv[i], "--scenario") && i + 1 < argc)
            SCEN = argv[++i];
        else if (!strcmp(argv[i], "--csv") && i + 1 < argc)
            CSV = argv[++i];
        else if (!strcmp(argv[i], "--variant") && i + 1 < argc)
            VARIANT = argv[++i];
        else if (!strcmp(argv[i], "--want-raises") && i + 1 < argc)
            want_raises = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--want-table") && i + 1 < argc)
            want_table = argv[++i];
        else if (!strcmp(argv[i], "--duration") && i + 1 < argc)
            duration = atof(argv[++i]);
        else
            return fprintf(stderr, "usage: test_replay_lockstep [--record F] [--duration S] "
                                   "[--scenario S --csv C --variant V --want-raises N] "
                                   "[--want-table T]\n"),
                   2;
    }
    rb_error err;
    char eb[1200];
    rb_server_config cfg;
    rb_server_config_default(&cfg);
    if (rb_server_config_load("config/server.yaml", &cfg, &err) ||
        rb_server_config_set(&cfg, "server.mode", "lockstep", &err) ||
        rb_server_config_set(&cfg, "lcm.channel_prefix", "RP.", &err) ||
        (want_raises >= 0 && rb_server_config_set(&cfg, "server.initial_speed_kmh", "null", &err)))
        return fprintf(stderr, "%s\n", rb_error_str(&err, eb, sizeof eb)), 1;
    snprintf(cfg.scenario, sizeof cfg.scenario, "%s", SCEN);
    snprintf(cfg.variant, sizeof cfg.variant, "%s", VARIANT);
    snprintf(cfg.lcm_url, sizeof cfg.lcm_url, "memq://");
    cfg.autostart = 1;
    cfg.pub_state_hz = cfg.rate_hz;
    lcm_t *lcm = lcm_create("memq://");
    if (!lcm) return fprintf(stderr, "no memq://\n"), 1;
    rb_server *srv = rb_server_open(&cfg, lcm, &err);
    if (!srv) return fprintf(stderr, "%s\n", rb_error_str(&err, eb, sizeof eb)), 1;
    int substeps = rb_server_substeps(srv);
    const rb_integ *sin = rb_server_data(srv)->integ;
    int server_mr = sin && sin->mr;

    rb_scenario sc;
    if (rb_scenario_load(SCEN, &sc, &err))
        return fprintf(stderr, "%s\n", rb_error_str(&err, eb, sizeof eb)), 1;
    rb_replay_source src;
    if (rb_replay_load_csv(CSV, sc.max_drive_torque, &src, stderr)) return 1;
    if (sc.powertrain[0]) src.gear = RTBUSH_DRIVER_INPUT_T_GEAR_AUTO; /* as rtbush-batch drives */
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
    rb_lcmlog log; /* the checked reader the tools use (server/io) */
    const char *why;
    if (rb_lcmlog_open(&log, record, stdout, &why))
        return printf("FAIL: cannot read %s: %s\n", record, why), 1;
    rb_lcmlog_event e, *ev = &e;
    while (rb_lcmlog_next(&log, ev) > 0) {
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
    }
    if (log.damaged || log.io_error) printf("FAIL: the recorded log is damaged\n"), fail = 1;
    rb_lcmlog_close(&log);
    for (int64_t k = 1; k <= n; k++)
        if (!have[k]) {
            printf("FAIL: no recorded VEHICLE_STATE for tick %lld\n", (long long)k);
            fail = 1;
            break;
        }
    printf("recorded: %ld VEHICLE_STATE events, ticks 1..%lld\n", nstates, (long long)n);

    /* rtbush-batch's loop, and the negative control (the old batch input rule) */
    rb_run_opts ro = rb_run_opts_default();
    ro.variant = VARIANT, ro.substeps = 0;
    rb_run_opts ro_old = ro;
    if (want_raises >= 0) ro_old.recheck_every = -1; /* the control: the start-up stages */
    rb_run rbt, rold;
    if (rb_run_open(&rbt, SCEN, &ro, &err) || rb_run_open(&rold, SCEN, &ro_old, &err))
        return fprintf(stderr, "%s\n", rb_error_str(&err, eb, sizeof eb)), 1;
    double dt = rbt.m->integ.dt;
    if (dt != (double)llround(1e9 / cfg.rate_hz) * 1e-9)
        printf("FAIL: server dt %.17g, model dt %.17g\n", (double)llround(1e9 / cfg.rate_hz) * 1e-9,
               dt),
            fail = 1;
    const rb_integ *bin = rbt.d->integ;
    int batch_mr = bin && bin->mr;
    printf("integrator: batch table %s (%s), the server %s\n", rbt.m->integ.table,
           batch_mr ? "multirate" : "single rate", server_mr ? "multirate" : "single rate");
    int table_bad = 0; /* counted at the end: the comparison below runs all the same */
    if (server_mr != batch_mr)
        printf("FAIL: the server and the batch run different integrators\n"), table_bad = 1;
    if (want_table &&
        (strcmp(rbt.m->integ.table, want_table) || batch_mr != !strcmp(want_table, RB_MRKC_NAME)))
        printf("FAIL: want table %s\n", want_table), table_bad = 1;
    rb_stability sst;
    rb_integrator_chosen(rbt.d, &sst);
    if (sst.substeps != substeps)
        printf("FAIL: batch substeps %d, server %d\n", sst.substeps, substeps), fail = 1;
    long bit_mismatch = 0, first_bad = -1, worst_field = -1;
    double maxdiff = 0, maxd_old[NCMP], max_steer_rate = 0;
    memset(maxd_old, 0, sizeof maxd_old);
    int st_i = rbt.car.steer;
    for (int64_t k = 0; k < n && !fail; k++) {
        rb_run_apply_inputs(&rbt);
        double steer_applied = rbt.d->input[st_i] + rbt.d->input_rate[st_i] * dt;
        max_steer_rate = fmax(max_steer_rate, fabs(rbt.d->input_rate[st_i]));
        if (rb_step(rbt.m, rbt.d, dt, 0)) {
            printf("FAIL: batch step failed at tick %lld\n", (long long)k);
            fail = 1;
            break;
        }
        rtbush_vehicle_state_t vb;
        fill(&rbt, steer_applied, &vb);
        double fb[NCMP], fg[NCMP];
        flat(&vb, fb);
        flat(&got[k + 1], fg);
        if (memcmp(fb, fg, sizeof fb)) {
            if (first_bad < 0) first_bad = (long)k + 1;
            bit_mismatch++;
            for (int i = 0; i < NCMP; i++)
                if (fabs(fb[i] - fg[i]) > maxdiff) maxdiff = fabs(fb[i] - fg[i]), worst_field = i;
        }
        if (want_raises >= 0) { /* negative control: the same loop at fixed stages */
            double steer_old = rold.d->input[st_i] + rold.d->input_rate[st_i] * dt;
            rb_run_apply_inputs(&rold);
            rb_step(rold.m, rold.d, dt, 0);
            rtbush_vehicle_state_t vo;
            fill(&rold, steer_old, &vo);
            double fo[NCMP];
            flat(&vo, fo);
            for (int i = 0; i < NCMP; i++)
                if (fabs(fo[i] - fg[i]) > maxd_old[i]) maxd_old[i] = fabs(fo[i] - fg[i]);
        } else { /* negative control: the history and its segment slope at the tick start */
            double v[4], rate[4];
            rold.d->t = (double)k * dt;
            rb_inputs_at(&rold.in, rold.d->t, v, rate);
            rb_run_set_inputs(&rold, v, rate);
            rb_step(rold.m, rold.d, dt, 0);
            rtbush_vehicle_state_t vo;
            fill(&rold, v[0] + rate[0] * dt, &vo);
            double fo[NCMP];
            flat(&vo, fo);
            for (int i = 0; i < NCMP; i++)
                if (fabs(fo[i] - fg[i]) > maxd_old[i]) maxd_old[i] = fabs(fo[i] - fg[i]);
        }
    }
    double rate_max = cfg.input.steer_rate_max;
    printf("rtbush-batch's loop (%d substeps) vs the replay: %lld ticks x %d fields compared "
           "bitwise: %ld ticks differ",
           substeps, (long long)n, NCMP, bit_mismatch);
    if (bit_mismatch)
        printf(" (first tick %ld, max |diff| %.3g in field %ld)\n", first_bad, maxdiff,
               worst_field),
            fail = 1;
    else
        printf(" -> equal to the last bit\n");
    printf("largest steering rate %.4g rad/s (the server's limit %.4g rad/s: not reached)\n",
           max_steer_rate, rate_max);
    if (!(rate_max <= 0 || max_steer_rate < rate_max))
        printf("FAIL: the steering rate reaches the server's limit\n"), fail = 1;
    double old_all = 0;
    for (int i = 0; i < NCMP; i++)
        old_all = fmax(old_all, maxd_old[i]);
    printf("negative control (%s) vs the replay: max |diff| position %.3g "
           "%.3g %.3g m, yaw rate %.3g rad/s, any field %.3g\n",
           want_raises >= 0 ? "the start-up stages throughout" : "the old batch input rule",
           maxd_old[0], maxd_old[1], maxd_old[2], maxd_old[18], old_all);
    if (!(old_all > 0)) printf("FAIL: the negative control does not differ\n"), fail = 1;
    if (want_raises >= 0) {
        rb_integ_status is;
        rb_integrator_status(rbt.d, &is);
        printf("stages (batch; the server's equal bitwise): start %d, end %d, %ld raises, %ld "
               "lowers, spectral radius %.4g 1/s (want >= %d raises)\n",
               is.start_stages, is.stages, is.raises, is.lowers, is.rho, want_raises);
        if (is.raises < want_raises) printf("FAIL: too few stage raises\n"), fail = 1;
    }
    rb_run_close(&rbt);
    rb_run_close(&rold);
    rb_replay_source_free(&src);
    free(got);
    free(have);
    lcm_destroy(lcm);
    fail |= table_bad;
    printf("%s\n", fail ? "test_replay_lockstep: FAIL" : "test_replay_lockstep: ok");
    return fail;
}
