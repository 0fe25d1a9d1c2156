/* sim.h: run the driver against an in-process rtbush server in lockstep over memq:// (one tick
 * per driver input), a fresh server per run; and the bisection over the entry speed. */
#ifndef RB_DRIVER_SIM_H
#define RB_DRIVER_SIM_H

#include "driver.h"
#include "rb_server.h"

typedef struct drv_sim_opts {
    const char *server_config; /* config/server.yaml-like file over the defaults, or NULL */
    const char *scenario;      /* scenario file (flat road), required */
    const char *variant;       /* ideal, bushing, compliant ("" = the scenario's) */
    double max_time;           /* s of simulated time before giving up */
    int verbose;
    FILE *trace; /* optional CSV: t,x,y,yaw,speed,steer,throttle,brake */
} drv_sim_opts;

/* One run at speed_kmh. 0 with r filled, or -1 with err (the server would not open, or it
 * faulted: then r is filled too, not passed). */
int drv_sim_run(const drv_sim_opts *o, const drv_track *t, const drv_params *p, double speed_kmh,
                drv_result *r, char *err, size_t errn);

/* One run at speed_kmh by some means (in-process, over LCM): 0 with r filled, or -1 with err. */
typedef int (*drv_run_fn)(void *ctx, double speed_kmh, drv_result *r, char *err, size_t errn);
/* Bisection: the highest entry speed (km/h) in [lo, hi] that passes, to within tol km/h
 * (assumes pass below, fail above: lo, hi, then midpoints). Returns it, or -1 if lo fails;
 * n_runs counts the runs, best is the result of the fastest pass. */
double drv_bisect_speed(drv_run_fn run, void *ctx, double lo, double hi, double tol, int *n_runs,
                        drv_result *best, char *err, size_t errn);
/* drv_bisect_speed over fresh in-process servers (drv_sim_run). */
double drv_find_max_speed(const drv_sim_opts *o, const drv_track *t, const drv_params *p, double lo,
                          double hi, double tol, int *n_runs, drv_result *best, char *err,
                          size_t errn);

#endif
