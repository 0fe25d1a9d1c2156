/* closedloop.h: rtbush-closedloop's core (server/app, private): the closed-loop test driver
 * (clients/driver/model) against an in-process rtbush server in lockstep over memq:// (one tick
 * per driver input, through the server's public API rb_server.h), a fresh server per run; and
 * the bisection over the entry speed on such runs. */
#ifndef RB_CLOSEDLOOP_H
#define RB_CLOSEDLOOP_H

#include "driver.h"
#include "rb_server.h"

typedef struct drv_sim_opts {
    const char *server_config; /* config/server.yaml-like file over the defaults, or NULL */
    const char *scenario;      /* scenario file (flat road), required */
    const char *variant;       /* ideal, bushing, compliant ("" = the scenario's) */
    double max_time;           /* s of simulated time before giving up */
    int verbose;
    FILE *trace; /* optional CSV: t,x,y,yaw,speed,steer,throttle,brake; a road track adds the
                    last ROAD_STATE's DRV_TRACE_ROAD_COLUMNS */
} drv_sim_opts;

#define DRV_TRACE_ROAD_COLUMNS                                                                     \
    ",road,s,t_road,lane,heading_rel,left,right,fl_left,fl_right,fr_left,fr_right,rl_left,"        \
    "rl_right,rr_left,rr_right"

/* One run at speed_kmh. 0 with r filled, or -1 with err (the server would not open, or it
 * faulted: then r is filled too, not passed). */
int drv_sim_run(const drv_sim_opts *o, const drv_track *t, const drv_params *p, double speed_kmh,
                drv_result *r, char *err, size_t errn);

/* drv_bisect_speed over fresh in-process servers (drv_sim_run). */
double drv_find_max_speed(const drv_sim_opts *o, const drv_track *t, const drv_params *p, double lo,
                          double hi, double tol, int *n_runs, drv_result *best, char *err,
                          size_t errn);

#endif
