/* rtbush-driver: closed-loop path-following test driver (ISO 3888-1 / -2 tracks) for rtbush.
 *
 * LCM mode (default): reads <prefix>VEHICLE_STATE from a running server and answers each state
 * with a <prefix>DRIVER_INPUT (so a lockstep server runs at the driver's pace), until the car
 * has passed the last gate; then scores the run. With --over-lcm --scenario FILE each run goes
 * to a separate lockstep server, started at its speed through SIM_CONTROL set_scenario
 * (lcm_run.h), and --find-max-speed bisects the entry speed there. The same driver against
 * in-process servers (no bus) is rtbush-closedloop (server/app). */
#include <errno.h>
#include <jansson.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "driver.h"
#include "rb_auth.h"
#include "rb_client.h"
#include "rb_file.h"
#include "rb_opt.h"
#include "rtbush_driver_input_t.h"
#include "rtbush_road_state_t.h"
#include "rtbush_vehicle_state_t.h"
#include "lcm_run.h"

static volatile sig_atomic_t g_stop;
static void on_signal(int sig)
{
    (void)sig;
    g_stop = 1;
}

static const char DRIVER_ABOUT[] =
    "Closed-loop path-following driver on an ISO 3888 track; scores cones, entry speed,\n"
    "pass/fail. LCM mode (default): answers each <prefix>VEHICLE_STATE of a running server\n"
    "with a <prefix>DRIVER_INPUT until the car has passed the last gate. --over-lcm --scenario\n"
    "FILE: each run on the server, put at the run's speed. The same driver on in-process\n"
    "servers (no bus): rtbush-closedloop. With --road FILE.xodr --lane N it follows that lane of\n"
    "an OpenDRIVE road at --speed-kmh instead (the server's scenario on that road), and passes\n"
    "when every tire stayed in the lane (<prefix>ROAD_STATE; docs/roads.md).";
static const char DRIVER_FOOTER[] =
    "--over-lcm runs each run of --scenario on the server at --lcm-url (--mode lockstep,\n"
    "--set server.initial_speed_kmh=null), put at the run's speed by SIM_CONTROL set_scenario\n"
    "with a copy of FILE (absolute paths, in /tmp: the server must see them and take them:\n"
    "--set control.scenario_dirs=/tmp --set control.absolute_paths=true); --variant checks the\n"
    "server's; --timeout-s per run.\n"
    "Exit status: 0 the run passed (--find-max-speed: a maximum was found), 1 it failed or\n"
    "could not be made (no server, no state, an output not written in full: the message says\n"
    "which), 2 bad options, track or key file.";

typedef struct lcm_ctx {
    long nroad; /* ROAD_STATE seen (a road track) */
    drv_driver *d;
    lcm_t *lcm;
    char chan_in[128];
    int64_t seq;
    int nstates;
    drv_input last;         /* the last input sent */
    rb_auth_signer *signer; /* --key: signed inputs; NULL: plain */
} lcm_ctx;

/* ROAD_STATE (a road track): each tire contact's distance to the nearer edge of the lane */
static void on_road(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    (void)ch;
    lcm_ctx *c = u;
    rtbush_road_state_t m;
    if (rtbush_road_state_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
    c->nroad++;
    for (int k = 0; k < 4; k++)
        drv_note_margin(c->d, (double)m.utime * 1e-6, k,
                        m.on_road && m.tire_on_road[k] ? fmin(m.tire_left[k], m.tire_right[k])
                                                       : -1e9);
}

static void send_input(lcm_ctx *c, const drv_input *in)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    rtbush_driver_input_t msg = {(int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000,
                                 ++c->seq,
                                 in->steering_wheel_angle,
                                 in->throttle,
                                 in->brake,
                                 RTBUSH_DRIVER_INPUT_T_GEAR_DRIVE,
                                 0,
                                 0.0,  /* clutch */
                                 0.0}; /* steering_torque: angle mode */
    rb_auth_publish_driver_input(c->lcm, c->chan_in, &msg, c->signer);
    c->last = *in;
}

static void on_state(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    lcm_ctx *c = u;
    rtbush_vehicle_state_t m;
    if (rtbush_vehicle_state_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
    drv_state s = {(double)m.utime * 1e-6, m.position[0], m.position[1], m.rpy[2], m.speed};
    c->nstates++;
    if (c->d->done) return;
    drv_input in = driver_step(c->d, &s);
    send_input(c, &in);
}

/* --over-lcm: every run on a separate lockstep server through SIM_CONTROL set_scenario. */
typedef struct over_lcm_args {
    const char *url, *prefix, *scenario, *variant, *json, *trace;
    double speed, lo, hi, tol, max_time, timeout;
    int find_max, verbose;
    rb_auth_signer *signer; /* --key; NULL: plain */
} over_lcm_args;

static int run_over_lcm(const over_lcm_args *a, const drv_track *t, const drv_params *p)
{
    char err[1200], dir[] = "/tmp/rtbush_driver.XXXXXX";
    FILE *tf = NULL;
    if (a->trace && !(tf = rb_file_open_write("rtbush-driver", a->trace))) return 1;
    if (tf) fprintf(tf, "t,x,y,yaw,speed,steer,throttle,brake\n");
    lcm_t *lcm = lcm_create(a->url);
    if (!lcm || !mkdtemp(dir)) {
        fprintf(stderr, "rtbush-driver: %s\n", lcm ? strerror(errno) : "lcm_create failed");
        if (lcm) lcm_destroy(lcm);
        if (tf) fclose(tf);
        return 1;
    }
    drv_lcm_opts o = {lcm,         a->prefix,  a->scenario, dir, a->variant,
                      a->max_time, a->timeout, a->verbose,  tf,  a->signer};
    drv_lcm_ctx *c = drv_lcm_open(&o, t, p);
    drv_result r;
    memset(&r, 0, sizeof r);
    int rc = 0, nr = 0;
    double vmax = -1;
    err[0] = 0;
    if (!c) {
        snprintf(err, sizeof err, "out of memory");
        rc = -1;
    } else if (a->find_max) {
        vmax = drv_bisect_speed(drv_lcm_run_fn, c, a->lo, a->hi, a->tol, &nr, &r, err, sizeof err);
    } else {
        rc = drv_lcm_run(c, a->speed, &r, err, sizeof err);
    }
    char variant[64];
    snprintf(variant, sizeof variant, "%s", c ? drv_lcm_variant(c) : "");
    drv_lcm_close(c);
    lcm_destroy(lcm);
    int trace_failed = rb_file_close_write(tf, "rtbush-driver", a->trace) != 0;
    for (int k = 1; k < 1000; k++) { /* the trial scenario files */
        char f[sizeof dir + 32];
        snprintf(f, sizeof f, "%s/trial_%03d.yaml", dir, k);
        if (remove(f)) break;
    }
    rmdir(dir);
    if (a->find_max) {
        drv_max_report mx = {vmax, a->lo, a->hi, a->tol, nr};
        printf("%s: %s max speed %.2f km/h (%d runs over LCM)\n", t->name, variant, vmax, nr);
        if (vmax < 0)
            fprintf(stderr, "rtbush-driver: %.1f km/h fails%s%s\n", a->lo, *err ? ": " : "", err);
        if (a->json && drv_report_write("rtbush-driver", a->json, t->name, variant, 1, &mx, &r) < 0)
            return 1;
        if (trace_failed || rb_file_check_stdout("rtbush-driver")) return 1;
        return vmax < 0;
    }
    if (rc < 0) fprintf(stderr, "rtbush-driver: %s\n", err);
    if (rc < 0 && r.entry_speed < 0) return 1;
    if (r.road) /* a lane: its tire margins are not scored over --over-lcm (docs/roads.md) */
        drv_print_result(t->name, a->speed, &r);
    else
        printf("%s: %.1f km/h (entry %.2f km/h): %d cones, %d edge violations, %s (over LCM, %s)\n",
               t->name, a->speed, r.entry_speed * 3.6, r.cones_hit, r.edge_violations,
               r.passed ? "PASS" : "FAIL", variant);
    if (a->json && drv_report_write("rtbush-driver", a->json, t->name, variant, 1, NULL, &r) < 0)
        return 1;
    if (trace_failed || rb_file_check_stdout("rtbush-driver")) return 1;
    return r.passed ? 0 : 1;
}

/* The run's track: a road track's centre line freed at exit (every return of main) */
static drv_track g_track;
static void free_track(void)
{
    drv_track_free(&g_track);
}

int main(int argc, char **argv)
{
    const char *track_path = "config/tracks/iso3888_2.yaml", *json = NULL, *scenario = NULL,
               *variant = NULL, *trace = NULL;
    const char *url = "udpm://239.255.76.67:7667?ttl=0", *prefix = RB_CLIENT_DEFAULT_PREFIX;
    const char *key = NULL; /* --key: authenticated control */
    const char *road = NULL, *road_id = NULL;
    int lane = 0;
    double speed = 60, lo = 30, hi = 120, tol = 0.5, max_time = 60, timeout = 60;
    int find_max = 0, verbose = 0;
    int over_lcm = 0; /* --over-lcm */
    drv_params p = drv_params_default();
    const rb_opt opts[] = {
        RB_STR("track", 0, &track_path, "FILE",
               "track YAML (default config/tracks/iso3888_2.yaml)"),
        RB_NUM("speed-kmh", 0, &speed, "KMH",
               "entry speed held until the first gate, 0..1000 km/h (default 60)", 0, 1000),
        RB_STR("json", 0, &json, "FILE", "write the result as JSON to FILE (- = stdout)"),
        RB_STR("lcm-url", 0, &url, "URL",
               "LCM mode: the bus (default udpm://239.255.76.67:7667?ttl=0)"),
        RB_CALL("prefix", 0, &prefix, "P", "LCM mode: channel prefix (default CAR1.)",
                rb_client_prefix),
        RB_NUM("timeout-s", 0, &timeout, "S",
               "LCM mode: give up after S s of wall time, 0..1e6 (default 60)", 0, 1e6),
        RB_STR("key", 0, &key, "FILE",
               "LCM mode and --over-lcm: sign every message with this shared key (a server "
               "with auth.key_file; docs/security.md)"),
        RB_FLAG("over-lcm", 0, &over_lcm,
                "each run of --scenario on the server at --lcm-url (see below)"),
        RB_STR("scenario", 0, &scenario, "FILE",
               "--over-lcm: the scenario each run starts from (its speed is the run's)"),
        RB_STR("variant", 0, &variant, "NAME",
               "--over-lcm: the variant the server must run (ideal, bushing, compliant)"),
        RB_NUM("max-time", 0, &max_time, "S",
               "--over-lcm: simulated seconds per run before giving up, 0..1e6 (default 60)", 0,
               1e6),
        RB_FLAG("find-max-speed", 0, &find_max, "--over-lcm: bisection over the entry speed"),
        DRV_SEARCH_OPTS(&lo, &hi, &tol),
        DRV_PARAM_OPTS(&p),
        RB_STR("trace", 0, &trace, "CSV",
               "--over-lcm: write t,x,y,yaw,speed,steer,throttle,brake of every run"),
        RB_STR("road", 0, &road, "FILE.xodr",
               "follow a lane of this OpenDRIVE road (the server's scenario on it)"),
        RB_INT("lane", 0, &lane, "ID", "the lane to follow (default -1)", -1000, 1000),
        RB_STR("road-id", 0, &road_id, "ID",
               "the road the lane starts on (default: the file's first)"),
        RB_FLAG("verbose", 'v', &verbose, "one line per run on stderr"),
        RB_OPT_END};
    const rb_opt_prog prog = {
        "rtbush-driver", "[options]", DRIVER_ABOUT, DRIVER_FOOTER, 0, 0, NULL, NULL};
    int first = rb_opt_parse(&prog, opts, argc, argv);
    if (first < 0) return RB_OPT_EXIT(first);
    /* usage errors before any file is read */
    if (scenario && !over_lcm) /* the in-process runs moved to rtbush-closedloop (issue 19) */
        return RB_OPT_EXIT(rb_opt_usage_error(
            &prog, "--scenario is for --over-lcm (runs on a running lockstep server); the same "
                   "runs on in-process servers are rtbush-closedloop --scenario FILE"));
    if (find_max && !over_lcm)
        return RB_OPT_EXIT(rb_opt_usage_error(
            &prog, "--find-max-speed needs --over-lcm --scenario FILE (on a running server; "
                   "in process: rtbush-closedloop --find-max-speed)"));
    if (over_lcm && !scenario)
        return RB_OPT_EXIT(
            rb_opt_usage_error(&prog, "--over-lcm needs --scenario (the base of each run)"));
    if (find_max && (!(lo < hi) || tol <= 0))
        return RB_OPT_EXIT(rb_opt_usage_error(&prog, "need --min-kmh < --max-kmh, --tol-kmh > 0"));
    atexit(free_track);
    char err[1200];
    if (drv_track_open(track_path, road, road_id, lane, NULL, NULL, 0, &g_track, err, sizeof err) <
        0) {
        fprintf(stderr, "rtbush-driver: %s\n", err);
        return 2;
    }
    if (over_lcm) {
        static rb_auth_signer signer; /* --key */
        rb_error ke;
        if (key && rb_auth_signer_open(&signer, key, &ke)) {
            fprintf(stderr, "rtbush-driver: %s\n", rb_error_str(&ke, err, sizeof err));
            return 2;
        }
        over_lcm_args a = {url,      prefix,  scenario, variant, json,
                           trace,    speed,   lo,       hi,      tol,
                           max_time, timeout, find_max, verbose, key ? &signer : NULL};
        return run_over_lcm(&a, &g_track, &p);
    }
    drv_result r;
    {
        lcm_t *lcm = lcm_create(url);
        if (!lcm) {
            fprintf(stderr, "rtbush-driver: lcm_create(%s) failed\n", url);
            return 1;
        }
        drv_driver d;
        drv_init(&d, &g_track, &p, speed / 3.6);
        static rb_auth_signer signer; /* --key */
        rb_error ke;
        if (key && rb_auth_signer_open(&signer, key, &ke)) {
            fprintf(stderr, "rtbush-driver: %s\n", rb_error_str(&ke, err, sizeof err));
            lcm_destroy(lcm);
            return 2;
        }
        lcm_ctx c = {0, &d, lcm, "", 0, 0, {0, 0, 0}, key ? &signer : NULL};
        char chan_state[128];
        snprintf(c.chan_in, sizeof c.chan_in, "%sDRIVER_INPUT", prefix);
        snprintf(chan_state, sizeof chan_state, "%sVEHICLE_STATE", prefix);
        lcm_subscribe(lcm, chan_state, on_state, &c);
        char chan_road[128];
        snprintf(chan_road, sizeof chan_road, "%sROAD_STATE", prefix);
        if (g_track.npath > 0) lcm_subscribe(lcm, chan_road, on_road, &c);
        signal(SIGINT, on_signal);
        signal(SIGTERM, on_signal);
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        /* A lockstep server ticks once per input: the first one (and one after every quiet
         * 100 ms, the last input again) starts it; a real-time server just applies them. */
        send_input(&c, &c.last);
        while (!g_stop && !d.done) {
            if (lcm_handle_timeout(lcm, 100) == 0) send_input(&c, &c.last);
            clock_gettime(CLOCK_MONOTONIC, &t1);
            if ((double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec) >
                timeout) {
                fprintf(stderr, "rtbush-driver: timeout after %g s (%d states seen)\n", timeout,
                        c.nstates);
                break;
            }
        }
        lcm_destroy(lcm);
        r = drv_finish(&d, 1.0);
        if (!c.nstates) {
            fprintf(stderr, "rtbush-driver: no %s received\n", chan_state);
            return 1;
        }
        if (g_track.npath > 0 && !c.nroad) { /* a lane without its margins is not scored */
            fprintf(stderr,
                    "rtbush-driver: no %s received (the server's scenario has no "
                    "OpenDRIVE road)\n",
                    chan_road);
            r.passed = 0;
        }
    }
    drv_print_result(g_track.name, speed, &r);
    if (json && drv_report_write("rtbush-driver", json, g_track.name, variant, 0, NULL, &r) < 0)
        return 1;
    if (rb_file_check_stdout("rtbush-driver")) return 1;
    return r.passed ? 0 : 1;
}
