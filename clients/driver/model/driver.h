/* driver.h: the closed-loop test driver of rtbush-driver, LCM-free: a track of gates (ISO 3888-2
 * obstacle avoidance, ISO 3888-1 double lane change) from YAML, a path follower (pure pursuit on
 * the lane centre line, preview distance scaled with speed), a speed controller on throttle and
 * brake (hold the entry speed until the first gate, then release the throttle, as the annex of
 * the standards describes), and the scoring (cones hit by the body rectangle, entry speed,
 * pass/fail).
 *
 * Coordinates: the track's x and y are relative to the car's CoM at the first state seen plus
 * the track's approach distance: the car starts `approach` m before x = 0 of the track, on its
 * y = 0 line. ISO 8855 axes; positive steering turns left (+y).
 *
 * Or a lane of an OpenDRIVE road (drv_track_load_road; docs/roads.md "Following a lane"): the
 * lane's centre line sampled from the road file (server/road) along the lane's driving
 * direction, on through the successor roads, in world coordinates (the scenario puts the car
 * on the lane: `start:`). The same pure pursuit on it, the speed held all the way; the run ends
 * near the end of the line. */
#ifndef RB_DRIVER_H
#define RB_DRIVER_H

#include <stdint.h>
#include <stdio.h>

#define DRV_MAX_SECTIONS 8
#define DRV_MAX_CONES    256

typedef struct drv_section {
    char name[32];
    double x0, length, width, y_center; /* m */
} drv_section;

typedef struct drv_track {
    char name[64];
    double vehicle_width; /* b (m), for the record */
    double approach;      /* run-in before the first gate (m) */
    double run_out;       /* distance driven past the last gate before the run ends (m) */
    double cone_spacing;  /* largest spacing of the cones along a section edge (m) */
    int n;
    drv_section s[DRV_MAX_SECTIONS];
    /* cones (computed from the sections): position and the section they belong to */
    int ncones;
    double cone_x[DRV_MAX_CONES], cone_y[DRV_MAX_CONES];
    int cone_section[DRV_MAX_CONES];
    /* a lane of an OpenDRIVE road (npath > 0; then n = 0 and ncones = 0): its centre line,
     * world coordinates, a point every DRV_PATH_STEP m (px, py malloc'd: drv_track_free) */
    int npath;
    double *px, *py;
    double path_length; /* m */
    int lane;           /* the lane id on the first road */
} drv_track;

#define DRV_PATH_STEP 0.5    /* m between the centre line's points */
#define DRV_PATH_MAX  400000 /* points: 200 km */

/* The centre line of lane `lane` of road `road_id` (NULL or "": the file's first road) of an
 * OpenDRIVE file, along the lane's driving direction (right-hand traffic: lanes < 0 along s,
 * > 0 against it) from the road's start to its end, then on through the links (rb_odr_next;
 * the lane id flips where a link turns the direction of s) while the lane exists, until a road
 * comes round again. 0, or -1 with a message in err (an unreadable file at file:line, an
 * unknown road, a lane it does not have). */
int drv_track_load_road(const char *xodr, const char *road_id, int lane, drv_track *t, char *err,
                        size_t errn);
void drv_track_free(drv_track *t); /* the centre line of a road track (nothing for gates) */
/* The track of a run, as rtbush-driver and rtbush-closedloop choose it from their options: a
 * lane of an OpenDRIVE road when road or lane is given (road NULL: sc_odr, the scenario's
 * `road: FILE.xodr`; road_id NULL: sc_road, the scenario's start road, NULL or "" the file's
 * first; lane 0: sc_lane, the scenario's start lane, 0 then -1), else the gates of the track
 * file. 0, or -1 with a message in err. */
int drv_track_open(const char *track, const char *road, const char *road_id, int lane,
                   const char *sc_odr, const char *sc_road, int sc_lane, drv_track *t, char *err,
                   size_t errn);

/* Load a track YAML (track: name, vehicle_width, approach, run_out, cone_spacing, sections: [
 * {name, x0, length, width, y_center} ]). 0, or -1 with a message in err. */
int drv_track_load(const char *path, drv_track *t, char *err, size_t errn);
/* Place the cones on both edges of each section (called by drv_track_load). */
void drv_track_cones(drv_track *t);
/* The reference path (lane centre in the gates, smooth transitions between them) at x. */
double drv_track_yref(const drv_track *t, double x);

typedef struct drv_params {
    double wheelbase;    /* m */
    double steer_ratio;  /* steering wheel / road wheel (16) */
    double preview_min;  /* m */
    double preview_time; /* s: preview distance = max(preview_min, preview_time * v) */
    double steer_lock;   /* rad at the hand wheel */
    double kp_speed, ki_speed, kb_speed; /* throttle per m/s, per m, brake per m/s */
    double throttle_ff;                  /* feed-forward throttle per (m/s)^2 (drag) */
    double body_length, body_width;      /* scoring rectangle around the CoM (m) */
} drv_params;
drv_params drv_params_default(void);

/* What the driver reads of VEHICLE_STATE. */
typedef struct drv_state {
    double t;         /* s */
    double x, y, yaw; /* world CoM position, yaw (rad) */
    double speed;     /* m/s */
} drv_state;

typedef struct drv_input {
    double steering_wheel_angle; /* rad, positive left */
    double throttle, brake;      /* 0..1 */
} drv_input;

typedef struct drv_result {
    double target_speed;       /* m/s */
    double entry_speed;        /* at the first gate (CoM crossing its x0), m/s; -1 not reached */
    double exit_speed;         /* at the end of the last gate, m/s */
    int cones_hit;             /* distinct cones inside the body rectangle at some time */
    int edge_violations;       /* sections whose edges a body corner crossed */
    double max_lateral_excess; /* largest distance a corner went beyond a gate edge (m) */
    double max_steer;          /* largest |steering-wheel angle| (rad) */
    int completed;             /* the car passed the last gate */
    int passed;                /* completed, entry speed within tolerance, no cone, no edge */
    double time;               /* s at the end */
    /* a road track (lane following): */
    int road;            /* 1: the run followed a lane (the fields below are meaningful) */
    double max_offset;   /* largest |distance of the CoM from the lane's centre line| (m) */
    double mean_speed;   /* m/s over the run */
    int margin_known;    /* min_margin was measured (rtbush-closedloop: from ROAD_STATE) */
    double min_margin;   /* smallest distance of a tire contact to an edge of the car's lane
                            over the run (m; < 0: outside); passed needs it > 0 when known */
    int min_margin_tire; /* at which tire (FL, FR, RL, RR = 0..3) */
    double min_margin_t; /* and when (s) */
    double s_travelled;  /* m along the centre line */
} drv_result;

typedef struct drv_driver {
    drv_params p;
    const drv_track *track;
    double target_speed; /* m/s */
    int started;
    double x_origin, y_origin; /* world position of the track's origin */
    double t_prev, i_err;
    int released; /* throttle released at the first gate */
    int done;     /* ran past the last gate + run_out */
    unsigned char cone_hit[DRV_MAX_CONES];
    unsigned char section_violated[DRV_MAX_SECTIONS];
    int path_i;            /* a road track: the centre line's point nearest the CoM last */
    double path_s0, v_sum; /* where along it the run began; speed summed over the steps */
    long n_steps;
    drv_result r;
} drv_driver;

void drv_init(drv_driver *d, const drv_track *t, const drv_params *p, double target_speed);
/* One step: read the state, score it, return the input. Sets d->done at the end of the run. */
drv_input driver_step(drv_driver *d, const drv_state *s);
/* A road track: record a tire contact's distance to an edge of the car's lane (margin, m, from
 * ROAD_STATE or the like) at time t; the smallest is the run's min_margin. */
void drv_note_margin(drv_driver *d, double t, int tire, double margin);
/* Final scores (passed computed with an entry-speed tolerance of tol m/s; < 0: none; a road
 * track: completed, and every tire inside the lane when that was measured). */
drv_result drv_finish(drv_driver *d, double tol);
/* The result as a new JSON object (jansson; the caller owns the reference): target, entry and
 * exit speed in km/h (3 decimals; entry and exit null when the car never got there), cones_hit,
 * edge_violations, max_lateral_excess_m and max_steering_wheel_angle_rad (4 decimals),
 * completed, passed, time_s (3 decimals). NULL when out of memory. */
struct json_t;
struct json_t *drv_result_json(const drv_result *r);
/* v rounded to the given number of decimals, as a JSON number (what the report shows) */
struct json_t *drv_json_round(double v, int decimals);

/* ---- searches and reports (report.c), shared by rtbush-driver (over LCM) and rtbush-closedloop
 * (in process) ---- */

/* One run at speed_kmh by some means (in-process, over LCM): 0 with r filled, or -1 with err. */
typedef int (*drv_run_fn)(void *ctx, double speed_kmh, drv_result *r, char *err, size_t errn);
/* Bisection: the highest entry speed (km/h) in [lo, hi] that passes, to within tol km/h
 * (assumes pass below, fail above: lo, hi, then midpoints). Returns it, or -1 if lo fails;
 * n_runs counts the runs, best is the result of the fastest pass. */
double drv_bisect_speed(drv_run_fn run, void *ctx, double lo, double hi, double tol, int *n_runs,
                        drv_result *best, char *err, size_t errn);

/* The find-max-speed report: the bracket, the answer, the runs. */
typedef struct drv_max_report {
    double vmax, lo, hi, tol;
    int runs;
} drv_max_report;

/* {"track", "variant", ["over_lcm"], ["find_max_speed"], "result"} through jansson into out
 * ("-": standard output), every write checked: 0, or -1 after a message on stderr that starts
 * with prog and names the file. mx NULL: a single run. */
int drv_report_write(const char *prog, const char *out, const char *track, const char *variant,
                     int over_lcm, const drv_max_report *mx, const drv_result *r);

/* The one-line result on standard output: a track's entry speed, cones, edges; a road track's
 * mean speed, distance, lane offset and tire margin; PASS or FAIL. */
void drv_print_result(const char *track, double speed_kmh, const drv_result *r);

/* The entry-speed search's bracket as rb_opt entries (rb_opt.h), the same in both programs. */
#define DRV_SEARCH_OPTS(lo, hi, tol)                                                               \
    RB_NUM("min-kmh", 0, (lo), "KMH", "--find-max-speed: lowest speed (default 30)", 0, 1000),     \
        RB_NUM("max-kmh", 0, (hi), "KMH", "--find-max-speed: highest speed (default 120)", 0,      \
               1000),                                                                              \
        RB_NUM("tol-kmh", 0, (tol), "KMH", "--find-max-speed: resolution (default 0.5)", 0, 1000)

/* The driver's parameters as rb_opt entries (rb_opt.h), the same in both programs. */
#define DRV_PARAM_OPTS(p)                                                                          \
    RB_NUM("preview-time", 0, &(p)->preview_time, "S",                                             \
           "preview distance per m/s of speed, 0..100 s (default 0.42)", 0, 100),                  \
        RB_NUM("preview-min", 0, &(p)->preview_min, "M",                                           \
               "shortest preview distance, 0..1000 m (default 3)", 0, 1000)

#endif
