/* rb_car_road.h: the car on an OpenDRIVE / OpenCRG road (server/road, docs/roads.md) through
 * the engine's generic road query (rb_road_query_fn, rb_tire.h): the engine asks for height,
 * normal and friction at (x, y) and knows no file format; this adapter answers from an rb_odr
 * network, with a search hint per tire (the hint whose last point is nearest the query, so the
 * four tires keep theirs without the engine naming them). No allocation in a query. */
#ifndef RB_CAR_ROAD_H
#define RB_CAR_ROAD_H

#include "rb_car.h"
#include "rb_road.h"

#define RB_CAR_ROAD_HINTS 8

typedef struct rb_car_road {
    const rb_odr *net;
    rb_odr_hint hint[RB_CAR_ROAD_HINTS];
    double lx[RB_CAR_ROAD_HINTS], ly[RB_CAR_ROAD_HINTS]; /* the last point of each hint */
    int nh;                                              /* hints in use */
    long queries, off_road;                              /* counts */
} rb_car_road;

/* An adapter on net (not owned; it must outlive the runs that use it). */
void rb_car_road_init(rb_car_road *cr, const rb_odr *net);
/* The rb_road_query_fn: heights relative to the model road's z0. */
int rb_car_road_query(void *ctx, double x, double y, double *z, double n[3], double *mu);
/* Make the run's model ask cr for its road surface (added to the model's own road: a flat
 * z0 plane in the vehicle files). One adapter per run: its hints are the run's state. */
void rb_run_use_road(rb_run *run, rb_car_road *cr);

/* A scenario on an OpenDRIVE road (rb_scenario's odr, crg and start; docs/roads.md "Scenarios
 * on OpenDRIVE roads"), called by rb_run_open_scenario after settling: read the network (and
 * the CRG laid on it), check the start against it (errors at the start's keys, file:line:col)
 * and put the settled car there, on the lane's centre line heading along its driving
 * direction at the road's height; then the tires stand on the network (rb_run_use_road). The
 * run owns the network and the adapter (r->odr, r->odr_road) until rb_run_close. 0 (also
 * when the scenario has no OpenDRIVE road), or -1 with err. */
int rb_run_open_odr(rb_run *r, rb_error *err);
void rb_run_close_odr(rb_run *r); /* rb_run_close calls it */

/* ---- lane-relative state (ROAD_STATE, docs/roads.md "Lane-relative state") ---------------- */

/* Where a car is on the network, relative to its lane. "Left" and "right" are seen along the
 * lane's driving direction (right-hand traffic: lanes < 0 along s, lanes > 0 against s);
 * distances are positive inside the lane. */
typedef struct rb_lane_state {
    int on_road;         /* the chassis CoM over a road (0: the fields below are 0) */
    int road;            /* road index */
    const char *road_id; /* its id (rb_odr_id; "" off the road) */
    double s, t;         /* the chassis CoM's road coordinates */
    int lane;            /* the car's lane: under the CoM, or the last one it was in */
    int lane_type;       /* rb_lane_type */
    double lane_width;
    double heading;     /* chassis yaw minus the lane's driving direction, (-pi, pi] */
    double left, right; /* the CoM to the lane's edges (m) */
    double friction;    /* under the CoM */
    int tire_on_road[4];
    double tire_left[4], tire_right[4]; /* each contact point to the car's lane's edges (m) */
    double tire_friction[4];
} rb_lane_state;

/* The searches' memory: a hint for the chassis and one per tire, and the car's lane. */
typedef struct rb_lane_tracker {
    const rb_odr *net;
    rb_odr_hint hint[5]; /* chassis, FL, FR, RL, RR */
    int road, lane;      /* the car's lane last seen (lane 0: none yet) */
} rb_lane_tracker;
void rb_lane_tracker_init(rb_lane_tracker *lt, const rb_odr *net);

/* The lane-relative state of a car whose chassis CoM is at pos with yaw, its tires' contact
 * points at cp[4] (world). No allocation. */
void rb_lane_state_eval(rb_lane_tracker *lt, const double pos[3], double yaw, const double cp[4][3],
                        rb_lane_state *o);
/* The same at a run's state (the tires' contact points of the last right-hand side; an
 * airborne tire's wheel centre): on r->odr (all 0 when the run has none; lt is re-initialised
 * when it was on another network). */
void rb_run_lane_state(const rb_run *r, rb_lane_tracker *lt, rb_lane_state *o);

#endif
