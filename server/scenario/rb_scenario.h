/* rb_scenario.h (server/scenario): the scenario file (format: config/scenarios/README.md), read
 * by the car that runs it and by the clients and tools that prepare runs (rtbush-replay
 * --scenario, rtbush-driver --over-lcm), with the one YAML reader (server/yaml). Knows no engine
 * and no car: a scenario names its vehicle, road and inputs by path. */
#ifndef RB_SCENARIO_H
#define RB_SCENARIO_H

#include <math.h>
#include <stdint.h>

#include "rb_base.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RB_SCENARIO_NAME_MAX 64 /* a name's bytes + 1 (the engine's RB_NAME_MAX) */

/* Documented limits of a run (README, --help): the simulated duration of a scenario or a run
 * (rtbush-batch --duration, rtbush-run --time, a scenario's `duration:`), about 11.6 days, and
 * the settling before t = 0 (`settle:`; a car settles in seconds). Tick counts are 64-bit: 1e6 s
 * at a 10 us tick is 1e11 ticks. */
#define RB_MAX_DURATION_S 1e6
#define RB_MAX_SETTLE_S   3600.0
/* The most ticks one run or settling takes (a tick of 1e-300 s would otherwise overflow the
 * count): 1e12, a million seconds at 1 us. */
#define RB_MAX_TICKS 1e12

/* ceil(duration / dt), the ticks of a run: 0 with *n set, or -1 when it is not finite or above
 * RB_MAX_TICKS. */
static inline int rb_tick_count(double duration, double dt, int64_t *n)
{
    double t = ceil(duration / dt - 1e-9);
    if (!(t >= 0 && t <= RB_MAX_TICKS)) return -1;
    *n = (int64_t)t;
    return 0;
}

typedef struct rb_scenario {
    char name[RB_SCENARIO_NAME_MAX];
    char vehicle[512], road[512], inputs[512]; /* paths, resolved against the scenario file */
    char variant[RB_SCENARIO_NAME_MAX];        /* default variant ("" = the vehicle's own) */
    char source[512];                          /* the scenario file, for messages ("": none) */
    double speed;                              /* initial speed (m/s) */
    double duration;                           /* s */
    double settle;                             /* settling time before t = 0 (s) */
    double max_drive_torque;                   /* torque at full throttle (N m) */
    char powertrain[512]; /* the powertrain file ("": none, the paper's constant drive torque) */
    char brakes[512];     /* the brake-system file ("": none, the paper's brake demand 0..1) */
    /* `road: FILE.xodr` (docs/roads.md "Scenarios on OpenDRIVE roads"): the OpenDRIVE network
     * the tires stand on (road[] is then "": the vehicle file's own flat road under it), with an
     * optional `crg: FILE.crg` laid on every road of it ("": none) and an optional
     * `friction_map: FILE.crg` (rb_odr_set_friction_map; "": none). */
    char odr[512], crg[512], fmap[512];
    /* `start: {road, s, lane[, speed | speed_kmh]}`: the car on lane `start_lane` of road
     * `start_road` at `start_s`, heading along the lane's driving direction (has_start 0: at
     * x = 0 heading +x, as on every other road). The car that opens the network checks them
     * and reports a bad one at start_line / start_col (of the road, s and lane keys). */
    int has_start;
    char start_road[RB_SCENARIO_NAME_MAX];
    double start_s;
    int start_lane;
    int start_line[3], start_col[3]; /* 0 road, 1 s, 2 lane */
} rb_scenario;
int rb_scenario_load(const char *path, rb_scenario *sc, rb_error *err);

#ifdef __cplusplus
}
#endif
#endif
