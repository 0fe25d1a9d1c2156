/* rb_runparams.h: rtbush-batch's run parameters and summary keys, listed once (issue 19 item 4).
 *
 * rtbush-batch builds the options of its table (rb_opt.h) for the run parameters from
 * RB_RUNPARAMS; rtbush-sweep maps each parameter key of SWEEP.yaml to the batch option of the
 * same row, and accepts as `outputs:` the summary keys of RB_SUMMARY_KEYS (and the bushing
 * fields). `rtbush-sweep --parameters` and `--outputs` print these tables; tests/test_runparams.sh
 * checks that rtbush-batch takes every option, writes every summary key, and that
 * docs/sweeps.md lists every parameter with its option. */
#ifndef RB_RUNPARAMS_H
#define RB_RUNPARAMS_H

#include <stddef.h>

/* the values a parameter takes */
enum rb_runparam_kind {
    RB_RP_POSITIVE,      /* a finite number > 0 */
    RB_RP_NONNEG,        /* a finite number >= 0 */
    RB_RP_COUNT_OR_AUTO, /* 'auto' or an integer 1..100000 */
    RB_RP_NAME,          /* a name: letters, digits, '_', '-', '.' */
};

/* X(ID, sweep key, batch long option, kind, group, max, value name, help (unit, default))
 * max: the largest value (numbers and counts; the smallest is in the kind)
 * group: parameters of one group set the same quantity; a sweep gives at most one of them, and
 * rtbush-batch refuses two of them together. */
#define RB_RUNPARAMS(X)                                                                            \
    X(BUSHING_STIFFNESS_SCALE, "bushing_stiffness_scale", "bushing-stiffness-scale",               \
      RB_RP_POSITIVE, 0, 1e6, "F",                                                                 \
      "factor on the force of the bushings' own laws (every law a bushing of the variant uses "    \
      "except stiff_*; default 1)")                                                                \
    X(DAMPING_SCALE, "damping_scale", "damping-scale", RB_RP_POSITIVE, 1, 1e6, "F",                \
      "factor on their damping: the b of c = b df/dx, or a constant c (default 1)")                \
    X(CLEARANCE, "clearance", "clearance", RB_RP_NONNEG, 2, 0.1, "M",                              \
      "clearance half-width (m) of their radial and axial laws (default: the file's; 0 removes "   \
      "it)")                                                                                       \
    X(INITIAL_SPEED, "speed", "initial-speed", RB_RP_POSITIVE, 3, 150, "M/S",                      \
      "initial speed (m/s) instead of the scenario's")                                             \
    X(SPEED_KMH, "speed_kmh", "speed-kmh", RB_RP_POSITIVE, 3, 540, "KMH",                          \
      "initial speed (km/h) instead of the scenario's")                                            \
    X(STIFF_SCALE, "stiff_scale", "stiff-scale", RB_RP_POSITIVE, 4, 1e6, "F",                      \
      "factor on the compliant variant's stiff_* laws (default 1)")                                \
    X(VARIANT, "variant", "variant", RB_RP_NAME, 5, 0, "NAME",                                     \
      "vehicle variant: ideal, bushing, compliant (default: the scenario's)")                      \
    X(TABLE, "table", "table", RB_RP_NAME, 6, 0, "NAME",                                           \
      "integrator table, e.g. rkc2 (default: the model file's)")                                   \
    X(SUBSTEPS, "substeps", "substeps", RB_RP_COUNT_OR_AUTO, 7, 100000, "N|auto",                  \
      "substeps per tick (default: the model file's)")                                             \
    X(STAGES, "stages", "stages", RB_RP_COUNT_OR_AUTO, 8, 100000, "S|auto",                        \
      "stages of a stabilized (rkc) table (default: the model file's)")

#define RB_RP_ENUM(id, key, opt, kind, group, max, arg, help) RB_RUN_##id,
enum rb_runparam_id { RB_RUNPARAMS(RB_RP_ENUM) RB_NRUNPARAM };
#undef RB_RP_ENUM

typedef struct rb_runparam {
    const char *key;    /* key in SWEEP.yaml, column of the sweep's CSV */
    const char *option; /* rtbush-batch long option, without "--" */
    int kind;           /* enum rb_runparam_kind */
    int group;          /* parameters of one group set the same quantity */
    double max;         /* the largest value (numbers, counts) */
    const char *arg;    /* the value's name in --help */
    const char *help;   /* --help line and docs/sweeps.md */
} rb_runparam;

#define RB_RP_ROW(id, key, opt, kind, group, max, arg, help)                                       \
    {key, opt, kind, group, max, arg, help},
static const rb_runparam rb_runparams[RB_NRUNPARAM] = {RB_RUNPARAMS(RB_RP_ROW)};
#undef RB_RP_ROW

/* The summary keys (rtbush-batch --summary-json, dotted paths) a sweep may gather: the scalars,
 * then bushings.<name>.<field> for each bushing the variant has. */
static const char *const rb_summary_keys[] = {"speed",
                                              "duration",
                                              "completed",
                                              "wall_time",
                                              "real_time_factor",
                                              "rhs_per_tick",
                                              "warnings",
                                              "max_drift",
                                              "integrator.table",
                                              "integrator.stages",
                                              "integrator.substeps",
                                              "integrator.dt",
                                              "peaks.vertical_displacement",
                                              "peaks.roll_acceleration",
                                              "peaks.lateral_displacement",
                                              "peaks.lateral_acceleration",
                                              "peaks.yaw_rate",
                                              "peaks.min_speed",
                                              "peaks.max_speed",
                                              "peaks.min_wheel_load",
                                              "peaks.max_wheel_load",
                                              "peaks.roll",
                                              NULL};
/* the bushings of the paper's car (RB1-RB3, left and right) and their summary fields */
static const char *const rb_summary_bushings[] = {"rb1_l", "rb1_r", "rb2_l", "rb2_r",
                                                  "rb3_l", "rb3_r", NULL};
static const char *const rb_summary_bushing_fields[] = {
    "radial", "radial_t", "tangential", "tangential_t", "angular", "angular_t", NULL};

#endif
