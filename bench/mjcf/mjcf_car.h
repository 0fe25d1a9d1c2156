/* mjcf_car.h: the paper car of a compiled rtbush model written as a MuJoCo MJCF model (issue 18's
 * work-precision comparison, docs/performance.md "MuJoCo on an MJCF model of the car").
 *
 * MuJoCo is minimal-coordinate: the writer builds a kinematic tree from the project's bodies and
 * joints (the chassis on a free joint; per front corner chassis -> strut (top mount) -> knuckle
 * (strut slide) -> wheel (hub), chassis -> arm (arm pivot), the lower ball joint closing the loop
 * as an <equality connect>; per rear corner chassis -> trailing arm (RB3) -> wheel (hub) and ->
 * lower damper body (eye) -> upper damper body (slide), the upper eye closing the loop as two
 * connects on the eye axis; a rack body sliding in the chassis, the tie rods as tendon
 * equalities). Masses, inertias, joint points and axes are the compiled model's; the poses are
 * those of the rtbush state given (the settled start of a scenario), so that MuJoCo's qpos0 is
 * that state and every loop closure holds there. Variants: "ideal" (every joint of the tree and
 * every closure ideal) and "bushing" (the arm pivots RB1/RB2, RB3 and the strut top mount as
 * joint stiffness and damping on extra slide and hinge degrees of freedom, assumptions MJ1..).
 * No MuJoCo header is needed here: the ctest test_mjcf_car checks the writer without MuJoCo. */
#ifndef MJCF_CAR_H
#define MJCF_CAR_H

#include <stdio.h>

#include "rb.h"

#define MJCF_MAX_TIRE  4
#define MJCF_MAX_DRIVE 4

typedef struct mjcf_opts {
    const char *variant;   /* "ideal" or "bushing" */
    double timestep;       /* <option timestep> (s) */
    int rk4;               /* 1: integrator RK4, 0: Euler */
    double eq_timeconst;   /* solref time constant of the equality constraints (s) */
    double eq_dampratio;   /* solref damping ratio */
    double eq_imp[3];      /* solimp d0, d_width, width */
    double rack_mass;      /* the rack body (taken from the chassis's mass, kg) */
    int top_mount_bushing; /* 1: a bushing top mount (spherical) as three sprung slides (MJ3);
                              0 (default): an ideal ball, as the brief's variant (b) */
} mjcf_opts;

/* What the simulation side needs to apply the project's forces in MuJoCo's callback. */
typedef struct mjcf_info {
    int nbody;         /* MJCF bodies written (rtbush bodies + the rack) */
    double total_mass; /* sum of the written masses (kg) */
    int ntire;         /* tires: the rtbush force index and wheel body */
    int tire_force[MJCF_MAX_TIRE];
    char tire_body[MJCF_MAX_TIRE][RB_NAME_MAX];
    int ndrive; /* drive torques (RSDA driven by drive_torque) */
    int drive_force[MJCF_MAX_DRIVE];
    char drive_body_i[MJCF_MAX_DRIVE][RB_NAME_MAX], drive_body_j[MJCF_MAX_DRIVE][RB_NAME_MAX];
    double rack_gain; /* rack travel u = rack_gain * steering-wheel angle (m/rad) */
    double
        max_coaxial_offset; /* the largest distance of a spring's end from its slide's axis (m) */
    int nunmapped;          /* rtbush force elements not written (brakes: zero input) */
} mjcf_info;

mjcf_opts mjcf_opts_default(void);
/* Write the MJCF of the paper car of model m at the state y (13 nbody entries, settled start)
 * to f. 0, or -1 with a message in err (a body or joint of the paper car missing, an unknown
 * variant). */
int mjcf_car_write(const rb_model *m, const double *y, const mjcf_opts *o, FILE *f, mjcf_info *info,
                   char *err, size_t n);

#endif
