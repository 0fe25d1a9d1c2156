/* rtbush-closedloop: the closed-loop path-following test driver (clients/driver/model: ISO 3888-1
 * and -2 tracks) against in-process rtbush servers: a fresh server per run, in lockstep over
 * memq:// (no network), through the server's public API (rb_server.h). One run at a speed, or
 * --find-max-speed: the bisection over the entry speed. rtbush-driver is the same driver as an
 * LCM client (a running server; --over-lcm for the same search there). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "closedloop.h"
#include "driver.h"
#include "rb_file.h"
#include "rb_opt.h"
#include "rb_scenario.h"

static const char ABOUT[] =
    "Closed-loop path-following driver on an ISO 3888 track against in-process servers (a\n"
    "fresh rtbush-server per run, lockstep over memq://: no network); scores cones, entry speed,\n"
    "pass/fail. --find-max-speed bisects the entry speed. rtbush-driver is the same driver\n"
    "against a running server over LCM. With --road (or --lane: the scenario's road) it follows\n"
    "a lane of an OpenDRIVE road at --speed-kmh instead, and passes when every tire stayed in\n"
    "the lane (ROAD_STATE; docs/roads.md \"Following a lane\").";
static const char FOOTER[] =
    "Exit status: 0 the run passed (--find-max-speed: a maximum was found), 1 it failed or\n"
    "could not be made (the server would not open, it faulted, an output not written in full:\n"
    "the message says which), 2 bad options or track file.";

/* The run's track: a road track's centre line freed at exit (every return of main) */
static drv_track g_track;
static void free_track(void)
{
    drv_track_free(&g_track);
}

int main(int argc, char **argv)
{
    const char *track_path = "config/tracks/iso3888_2.yaml", *json = NULL, *scenario = NULL,
               *server_config = NULL, *variant = NULL, *trace = NULL, *road = NULL, *road_id = NULL;
    int lane = 0;
    double speed = 60, lo = 30, hi = 120, tol = 0.5, max_time = 60;
    int find_max = 0, verbose = 0;
    drv_params p = drv_params_default();
    const rb_opt opts[] = {
        RB_STR("scenario", 0, &scenario, "FILE",
               "the scenario each run starts from (required; its speed is the run's)"),
        RB_STR("track", 0, &track_path, "FILE",
               "track YAML (default config/tracks/iso3888_2.yaml)"),
        RB_NUM("speed-kmh", 0, &speed, "KMH",
               "entry speed held until the first gate, 0..1000 km/h (default 60)", 0, 1000),
        RB_STR("server-config", 0, &server_config, "FILE",
               "server configuration over the defaults"),
        RB_STR("variant", 0, &variant, "NAME",
               "ideal, bushing or compliant (default: the "
               "scenario's)"),
        RB_NUM("max-time", 0, &max_time, "S",
               "simulated seconds before giving up, 0..1e6 (default 60)", 0, 1e6),
        RB_FLAG("find-max-speed", 0, &find_max, "bisection over the entry speed"),
        DRV_SEARCH_OPTS(&lo, &hi, &tol),
        DRV_PARAM_OPTS(&p),
        RB_STR("json", 0, &json, "FILE", "write the result as JSON to FILE (- = stdout)"),
        RB_STR("trace", 0, &trace, "CSV",
               "write t,x,y,yaw,speed,steer,throttle,brake (a road: and the ROAD_STATE fields)"),
        RB_STR("road", 0, &road, "FILE.xodr",
               "follow a lane of this OpenDRIVE road (the scenario must be on it)"),
        RB_INT("lane", 0, &lane, "ID",
               "the lane to follow (default -1; without --road: the scenario's road)", -1000, 1000),
        RB_STR("road-id", 0, &road_id, "ID",
               "the road the lane starts on (default: the scenario's start road, or the file's "
               "first)"),
        RB_FLAG("verbose", 'v', &verbose, "one line per run on stderr"),
        RB_OPT_END};
    const rb_opt_prog prog = {
        "rtbush-closedloop", "--scenario FILE [options]", ABOUT, FOOTER, 0, 0, NULL, NULL};
    int first = rb_opt_parse(&prog, opts, argc, argv);
    if (first < 0) return RB_OPT_EXIT(first);
    if (!scenario) return RB_OPT_EXIT(rb_opt_usage_error(&prog, "--scenario FILE is required"));
    if (find_max && (!(lo < hi) || tol <= 0))
        return RB_OPT_EXIT(rb_opt_usage_error(&prog, "need --min-kmh < --max-kmh, --tol-kmh > 0"));
    atexit(free_track);
    char err[1200];
    rb_scenario sc; /* --lane without --road: the scenario's road, start road and lane */
    memset(&sc, 0, sizeof sc);
    rb_error e;
    if ((road || lane) && rb_scenario_load(scenario, &sc, &e)) {
        fprintf(stderr, "rtbush-closedloop: %s\n", rb_error_str(&e, err, sizeof err));
        return RB_EXIT_USAGE;
    }
    if (drv_track_open(track_path, road, road_id, lane, sc.odr, sc.has_start ? sc.start_road : NULL,
                       sc.has_start ? sc.start_lane : 0, &g_track, err, sizeof err) < 0) {
        fprintf(stderr, "rtbush-closedloop: %s\n", err);
        return RB_EXIT_USAGE;
    }
    FILE *tf = NULL;
    if (trace && !(tf = rb_file_open_write("rtbush-closedloop", trace))) return RB_EXIT_FAIL;
    if (tf)
        fprintf(tf, "t,x,y,yaw,speed,steer,throttle,brake%s\n",
                g_track.npath > 0 ? DRV_TRACE_ROAD_COLUMNS : "");
    drv_sim_opts o = {server_config, scenario, variant, max_time, verbose, tf};
    drv_result r;
    memset(&r, 0, sizeof r);
    err[0] = 0;
    if (find_max) {
        int nr = 0;
        double vmax = drv_find_max_speed(&o, &g_track, &p, lo, hi, tol, &nr, &r, err, sizeof err);
        if (rb_file_close_write(tf, "rtbush-closedloop", trace)) return RB_EXIT_FAIL;
        drv_max_report mx = {vmax, lo, hi, tol, nr};
        printf("%s: %s max speed %.2f km/h (%d runs)\n", g_track.name, variant ? variant : "", vmax,
               nr);
        if (vmax < 0)
            fprintf(stderr, "rtbush-closedloop: %.1f km/h fails%s%s\n", lo, *err ? ": " : "", err);
        if (json &&
            drv_report_write("rtbush-closedloop", json, g_track.name, variant, 0, &mx, &r) < 0)
            return RB_EXIT_FAIL;
        if (rb_file_check_stdout("rtbush-closedloop")) return RB_EXIT_FAIL;
        return vmax < 0 ? RB_EXIT_FAIL : RB_EXIT_OK;
    }
    int rc = drv_sim_run(&o, &g_track, &p, speed, &r, err, sizeof err);
    if (rb_file_close_write(tf, "rtbush-closedloop", trace)) return RB_EXIT_FAIL;
    if (rc < 0) fprintf(stderr, "rtbush-closedloop: %s\n", err);
    if (rc < 0 && r.entry_speed < 0) return RB_EXIT_FAIL;
    drv_print_result(g_track.name, speed, &r);
    if (json && drv_report_write("rtbush-closedloop", json, g_track.name, variant, 0, NULL, &r) < 0)
        return RB_EXIT_FAIL;
    if (rb_file_check_stdout("rtbush-closedloop")) return RB_EXIT_FAIL;
    return r.passed ? RB_EXIT_OK : RB_EXIT_FAIL;
}
