/* rb.h: the rtbush multibody engine, public interface.
 *
 * Conventions (stated once, used everywhere):
 *   - SI units: m, kg, s, N, N m, rad.
 *   - World axes ISO 8855: x forward, y left, z up; gravity along -z by default.
 *   - Rigid bodies in Cartesian coordinates with Euler parameters (Nikravesh 1988).
 *     Body k has position r_k (centre of mass, world) and Euler parameters p_k = (e0,e1,e2,e3),
 *     rotation A_k = A(p_k) from body frame to world. Primes mark body-frame quantities.
 *   - State vector y (tech-reference a.5):
 *       y = [ r_1 p_1 ... r_n p_n | rdot_1 w'_1 ... rdot_n w'_n | x ]   (7n + 6n + nx entries)
 *     with w' the body-frame angular velocity and x the force elements' own states (the
 *     contact deflections of relaxed tires, rb_tire.h), none in the paper's models.
 *   - Body index -1 (RB_GROUND) is the fixed world frame.
 *
 * Data flow: rb_spec (built by hand or by the YAML loader) --rb_model_compile--> rb_model
 * (read-only) --rb_data_make--> rb_data (state, inputs, workspace, outputs, warnings; the only
 * allocation). Every engine call reads like f(const rb_model *, rb_data *).
 */
#ifndef RB_H
#define RB_H

#include <stddef.h>
#include <stdint.h>

#include "rb_base.h"
#include "rb_tire.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RB_NAME_MAX 64
#define RB_GROUND   (-1)

/* ---- errors: rb_error, rb_error_set, rb_error_str, RB_ASSERT (server/base/rb_base.h) ------ */

/* Run-time warnings: counted in rb_data, never thrown. */
enum rb_warning {
    RB_WARN_NONFINITE = 0,    /* NaN/Inf in forces or accelerations (step result rejected) */
    RB_WARN_CONSTRAINT_DRIFT, /* |Phi| above model.drift_warn */
    RB_WARN_SOLVE,            /* constraint factorisation hit a tiny pivot (redundant rows) */
    RB_WARN_LAW_RANGE,        /* a table law was evaluated outside its tabulated range */
    RB_WARN_INTEGRATOR,       /* the integrator returned an error */
    RB_WARN_COUNT
};

/* ---- constitutive laws (law.c) ---------------------------------------------------------------
 * A law maps a signed deformation x (m or rad) to a force or moment f(x). Laws are odd:
 * tables whose first abscissa is >= 0 are extended by f(-x) = -f(x); polynomials are
 * f(x) = sum_k coef[k] x |x|^k; see law.c. Clearance: no force for |x| <= gap, then the law
 * is evaluated at x - gap sign(x). Damping: c(x) = b f'(x) (stiffness proportional, b in s, the
 * paper's reading) or a constant c (N s/m or N m s/rad), zero inside the gap.
 */
enum rb_law_kind { RB_LAW_LINEAR = 0, RB_LAW_POLY, RB_LAW_PCHIP, RB_LAW_PWL };
enum rb_damping_kind { RB_DAMP_PROPORTIONAL = 0, RB_DAMP_CONSTANT };
#define RB_LAW_POLY_MAX 8

typedef struct rb_law {
    char name[RB_NAME_MAX];
    int kind;                     /* enum rb_law_kind */
    double k;                     /* LINEAR: stiffness f = k x */
    int ncoef;                    /* POLY: f(x) = sgn(x) sum_{i<ncoef} coef[i] |x|^(i+1) */
    double coef[RB_LAW_POLY_MAX]; /* POLY coefficients */
    int npts;                     /* PCHIP/PWL: number of table points (>= 2) */
    double *x, *y;                /* PCHIP/PWL: abscissae (strictly increasing) and values */
    double *slope;                /* tables (2 npts, rb_law_prepare): npts slopes (PCHIP: node
                                     slopes; PWL: segment slopes), then V(x[i]) (J) */
    int odd;                      /* tables: 1 when extended to x < 0 by oddness */
    int damping;                  /* enum rb_damping_kind */
    double damp;                  /* b (s) or c (N s/m, N m s/rad) */
    double gap;                   /* clearance half-width (m or rad), >= 0 */
    int src_line, src_col;        /* where it was defined (loader), 0 if unknown */
} rb_law;

/* f(x) and df/dx at the signed deformation x (gap applied). Either out pointer may be NULL.
 * Returns 1 when a table was evaluated outside its range (linear extrapolation), else 0. */
int rb_law_eval(const rb_law *law, double x, double *f, double *df);
/* f(x)/x, smooth: f'(0) at x = 0 (0 inside a gap). */
double rb_law_secant(const rb_law *law, double x);
/* Damping coefficient c(x) (b f'(x) or constant; 0 inside the gap). */
double rb_law_damping(const rb_law *law, double x);
/* Stored energy V(x) = integral_0^x f (exact for every kind). */
double rb_law_energy(const rb_law *law, double x);
/* Validate, set `odd`, compute PCHIP slopes (allocates). -1 with err on a bad law. */
int rb_law_prepare(rb_law *law, rb_error *err);
/* Deep copy (tables included) and release of a law's tables. */
int rb_law_copy(rb_law *dst, const rb_law *src);
void rb_law_free_table(rb_law *law);

/* ---- drives (prescribed motions u(t) for driven constraints and actuators) ------------------ */
enum rb_drive_kind {
    RB_DRIVE_NONE = 0,
    RB_DRIVE_CONST, /* u = a0 */
    RB_DRIVE_RAMP,  /* u = a0 + a1 t */
    RB_DRIVE_SINE,  /* u = a0 + a1 sin(a2 t + a3) */
    RB_DRIVE_INPUT  /* u = a0 + a1 in(t): in = input[channel] + input_rate (t - input_t0) */
};
typedef struct rb_drive {
    int kind;
    double a[4];
    int channel;
} rb_drive;

/* ---- bodies ---------------------------------------------------------------------------------- */
typedef struct rb_body {
    char name[RB_NAME_MAX];
    double mass;       /* kg, > 0 */
    double inertia[9]; /* body-frame inertia about the CoM (kg m^2), row-major, SPD */
    double r0[3];      /* initial CoM position, world (m) */
    double p0[4];      /* initial Euler parameters (normalised at compile) */
    double v0[3];      /* initial CoM velocity, world (m/s) */
    double w0[3];      /* initial angular velocity, body frame (rad/s) */
    /* compiled */
    double inv_inertia[9];
    int src_line, src_col; /* where it was defined (loader), 0 if unknown */
} rb_body;

/* ---- joints ----------------------------------------------------------------------------------
 * Each joint connects body i to body j (either may be RB_GROUND) at points P_i (on i) and
 * P_j (on j), with a unit axis s_i (on i) and s_j (on j) and perpendicular unit references
 * h_i, h_j. Modelled either as an ideal kinematic constraint or as a bushing.
 */
enum rb_joint_type {
    RB_JOINT_SPHERICAL = 0,
    RB_JOINT_CYLINDRICAL,
    RB_JOINT_REVOLUTE,
    RB_JOINT_TRANSLATIONAL,
    RB_JOINT_DISTANCE, /* |P_j - P_i| = length (+ u(t) when driven); ideal only */
    RB_JOINT_TYPE_COUNT
};
enum rb_joint_model { RB_IDEAL = 0, RB_BUSHING };
/* What a drive moves: the point P_i along a body-i direction (a rack), the distance, or
 * the rotation of a revolute joint about its axis (adds one row: a driven angle). */
enum rb_drive_target { RB_DRIVE_POINT = 0, RB_DRIVE_LENGTH, RB_DRIVE_ANGLE };

/* Bushing directions (index into rb_joint.law). */
enum rb_bushing_dir {
    RB_DIR_RADIAL = 0, /* spherical: |d|; cylindrical/revolute/translational: |d_n| */
    RB_DIR_AXIAL,      /* revolute (and translational if given): signed x = s_j . d */
    RB_DIR_TILT,       /* misalignment of the axes, theta */
    RB_DIR_TORSION,    /* translational: rotation about the axis, alpha - alpha0 */
    RB_DIR_COUNT
};

typedef struct rb_joint {
    char name[RB_NAME_MAX];
    int type;              /* enum rb_joint_type */
    int model;             /* enum rb_joint_model */
    int bi, bj;            /* body indices or RB_GROUND */
    double si[3], sj[3];   /* P_i in body i, P_j in body j (m) */
    double ai[3], aj[3];   /* unit axis in body i and body j */
    double hi[3], hj[3];   /* unit references perpendicular to the axes */
    double length;         /* DISTANCE: length (m); computed from the initial pose if < 0 */
    rb_drive drive;        /* optional prescribed motion */
    int drive_target;      /* enum rb_drive_target */
    double drive_dir[3];   /* RB_DRIVE_POINT: body-i unit direction of the driven point */
    int law[RB_DIR_COUNT]; /* bushing laws (index into rb_model.law) or -1: no stiffness */
    /* compiled */
    double ki[3], kj[3];   /* ki = ai x hi; kj = aj x hj */
    double alpha0;         /* translational bushing: initial twist */
    int row0, nrow;        /* ideal: first row in the constraint vector and row count */
    int bushing;           /* bushing: index into rb_data.bushing, else -1 */
    int src_line, src_col; /* where it was defined (loader), 0 if unknown */
} rb_joint;

/* ---- force elements ---------------------------------------------------------------------------
 */
enum rb_force_type {
    RB_FORCE_TSDA = 0, /* translational spring-damper-actuator between P_i and P_j */
    RB_FORCE_RSDA,     /* rotational spring-damper about a common axis (ai on i, aj on j) */
    RB_FORCE_POINT,    /* force and torque on body i at P_i (world or body frame) */
    RB_FORCE_TIRE,     /* tire of wheel body i on the model's road: centre P_i, spin axis ai */
    RB_FORCE_TYPE_COUNT
};
typedef struct rb_force {
    char name[RB_NAME_MAX];
    int type;
    int bi, bj;
    double si[3], sj[3];        /* attachment points (body frames) */
    double ai[3], aj[3];        /* RSDA axis on i and j (body frames) */
    double hi[3], hj[3];        /* RSDA angle references (body frames, perpendicular to the axis) */
    double k, c;                /* stiffness (N/m, N m/rad) and damping (N s/m, N m s/rad) */
    int spring_law, damper_law; /* optional laws (force of deflection, force of rate) or -1 */
    double length0;             /* TSDA free length (m); from the initial pose if < 0 */
    double angle0;              /* RSDA free angle (rad) */
    double actuator;            /* actuator force (N) or torque (N m), times u(t) if driven */
    double force[3], torque[3]; /* POINT: force and torque */
    int body_frame;             /* POINT: force/torque given in body i's frame */
    rb_drive drive;             /* scales the actuator, friction and point load: value * u(t) */
    double friction;            /* RSDA: friction torque (N m) resisting the relative spin,
                                   T = friction u(t) tanh(rate / friction_speed): a brake;
                                   TSDA: friction force (N) resisting the length's rate,
                                   F = friction tanh(rate / friction_speed), not driven */
    double friction_speed;      /* smoothing speed of the friction sign (rad/s; TSDA m/s) */
    rb_drive point_drive;       /* TSDA: P_i driven along point_dir (body i), e.g. a rack */
    double point_dir[3];
    rb_tire_params tire;   /* TIRE: parameters; ai must point to the wheel's left (rb_tire.h);
                              tire.mass <= 0 takes the wheel body's mass */
    int tire_index;        /* compiled: TIRE index into rb_data.tire, else -1 */
    int tire_state;        /* compiled: a relaxed TIRE (tire.relax > 0): offset of its deflections
                              (u_x, u_y, s_r) in rb_data.xs (and of y at 13 nbody + tire_state), else -1 */
    int src_line, src_col; /* where it was defined (loader), 0 if unknown */
} rb_force;

/* ---- integrator settings -----------------------------------------------------------------------
 */
typedef struct rb_integrator_opts {
    char table[RB_NAME_MAX]; /* "zonneveld_5_3_4", "rk4", "rkc2", ... (integrator.c) */
    int stages;              /* RKC stages s; 0: auto from the stable-step estimate */
    int min_stages;          /* auto: at least this many (0: the table's least) */
    double dt;               /* tick length (s) */
    int substeps;            /* substeps per tick; 0: auto from the stable-step estimate */
    double safety;           /* auto: fraction of the stable step used (default 0.8) */
    int recheck_every;       /* ticks between the running estimate's Jacobian-vector products
                                (0: RB_RECHECK_EVERY_DEFAULT; < 0: no running estimate) */
    int max_stages;          /* stages auto: most the running estimate may raise to (0: auto,
                                s0 + 12 for a start-up choice s0) */
    double rtol, atol;       /* reference integrator tolerances */
} rb_integrator_opts;

/* ---- a driveline inertia on two spins --------------------------------------------------------
 * The engine side of an open differential with the clutch locked: a rotor of inertia a (kg m^2,
 * reflected so that its speed is w'_i + w'_j) whose kinetic energy 0.5 a (w'_i,y + w'_j,y)^2
 * couples the spins of bodies i and j about their own y axes (the axles). It enters the mass
 * matrix exactly (a rank-one update of the acceleration solve, rhs.c), so it can be large against
 * the wheels' own inertia at no cost to the explicit step. a is the value of input channel
 * `input`, held over the tick (<= 0: no coupling, e.g. clutch slipping or neutral). The rotor's
 * own reaction on the body carrying it and its gyroscopic moment are not modelled. */
typedef struct rb_spin_coupling {
    int body[2]; /* the two bodies, -1: none */
    int input;   /* input channel holding a (kg m^2), -1: none */
} rb_spin_coupling;

/* ---- the spec: a model under construction (growable, names resolved by index) --------------- */
typedef struct rb_spec {
    int nbody, njoint, nforce, nlaw, ninput;
    int cap_body, cap_joint, cap_force, cap_law;
    rb_body *body;
    rb_joint *joint;
    rb_force *force;
    rb_law *law;
    char (*input_name)[RB_NAME_MAX];
    double gravity[3];
    double baumgarte_alpha, baumgarte_beta; /* s^-1 */
    double regularization;                  /* relative constraint regularisation */
    double drift_warn;                      /* |Phi| above which a warning is counted */
    int refine; /* 1 (default): one step of iterative refinement in the dynamics' constraint
                   solve of a model with redundant rows (regularised); 0: none (constraint.c) */
    rb_road road;                           /* the road under the tires (owned) */
    rb_spin_coupling spin;                  /* driveline inertia on two spins (none: -1) */
    rb_integrator_opts integ;
    char name[RB_NAME_MAX];    /* model name */
    char variant[RB_NAME_MAX]; /* variant loaded ("" when the file has none) */
    char source[256];          /* file the spec came from, for messages */
} rb_spec;

rb_spec *rb_spec_new(void);
void rb_spec_free(rb_spec *s);
/* Append an element with defaults; returns a pointer valid until the next append of its kind. */
rb_body *rb_spec_add_body(rb_spec *s, const char *name);
rb_joint *rb_spec_add_joint(rb_spec *s, const char *name, int type, int model, int bi, int bj);
rb_force *rb_spec_add_force(rb_spec *s, const char *name, int type, int bi, int bj);
/* Multiply the force of every law whose name starts with prefix by factor (stiffness and
 * tables; stiffness-proportional damping follows). Returns the number of laws scaled. */
int rb_spec_scale_laws(rb_spec *s, const char *prefix, double factor);
/* Replace the spec's road by a deep copy of r. 0, or -1 when out of memory. */
int rb_spec_set_road(rb_spec *s, const rb_road *r);
rb_law *rb_spec_add_law(rb_spec *s, const char *name, int kind);
/* Copy a table into a law (owned by the spec). */
int rb_law_set_table(rb_law *law, int npts, const double *x, const double *y);
int rb_spec_add_input(rb_spec *s, const char *name);
int rb_spec_find_body(const rb_spec *s, const char *name);  /* index, RB_GROUND, or -2 */
int rb_spec_find_law(const rb_spec *s, const char *name);   /* index or -1 */
int rb_spec_find_input(const rb_spec *s, const char *name); /* index or -1 */

/* ---- the model (read-only after compile) ------------------------------------------------------
 */
/* The sparse constraint solve (constraint.c, rb_internal.h) in two parts: the plan (the
 * elimination order, the block pattern and the per-row regularisation, decided at compile
 * time) belongs to the model; the workspace (the numbers of one factorisation) to the data. */
typedef struct rb_kkt_plan rb_kkt_plan;
typedef struct rb_kkt_work rb_kkt_work;

typedef struct rb_model {
    int nbody, njoint, nforce, nlaw, ninput;
    int nq, nv, ny;                  /* 7 nbody, 6 nbody, 13 nbody */
    int nconstr;                     /* rows of ideal constraints */
    int nbushing;                    /* joints modelled as bushings */
    rb_body *body;                   /* (nbody) */
    rb_joint *joint;                 /* (njoint) */
    rb_force *force;                 /* (nforce) */
    rb_law *law;                     /* (nlaw) */
    char (*input_name)[RB_NAME_MAX]; /* (ninput) */
    double gravity[3];
    double baumgarte_alpha, baumgarte_beta;
    double regularization; /* relative regularisation of the KKT rows (eps_r) */
    double drift_warn;     /* |Phi| above which RB_WARN_CONSTRAINT_DRIFT counts (m) */
    int refine;            /* the dynamics' solve refines (rb_spec.refine) */
    rb_road road;          /* the road under the tires (owned, deep copy of the spec's) */
    int ntire;             /* tire force elements */
    int nx; /* extra states after the bodies' (3 per relaxed tire): ny = 13 nbody + nx */
    rb_spin_coupling spin; /* driveline inertia on two spins (rb_spin_coupling; none: -1) */
    rb_integrator_opts integ;
    rb_kkt_plan *kkt; /* the constraint solve's plan (rb_model_compile); NULL when nconstr == 0 */
    char name[RB_NAME_MAX];
    char variant[RB_NAME_MAX];
    char source[256];
} rb_model;

/* Validate and compile; the spec is not modified. NULL and err filled on failure. */
rb_model *rb_model_compile(const rb_spec *s, rb_error *err);
void rb_model_free(rb_model *m);
int rb_model_find_body(const rb_model *m, const char *name);
int rb_model_find_joint(const rb_model *m, const char *name);

/* ---- the data (everything that changes) ---------------------------------------------------- */
/* Per-bushing outputs. Frame of a bushing: columns (h_j, k_j, s_j) of body j (world for
 * RB_GROUND). deformation: d in that frame, then the tilt rotation vector theta u_M in that
 * frame (x, y) and the torsion (z). Forces/moments act on body j (the second body). */
typedef struct rb_bushing_out {
    double radial;          /* delta (spherical) or delta_n (m) */
    double axial;           /* signed x = s_j . d (m) */
    double tilt;            /* theta (rad) */
    double torsion;         /* alpha - alpha0 (rad), translational only */
    double deformation[6];  /* bushing frame: 3 translations, 3 rotations */
    double force[3];        /* on body j, bushing frame (N) */
    double moment[3];       /* on body j about P_i, bushing frame (N m) */
    double force_world[3];  /* on body j, world (N) */
    double moment_world[3]; /* on body j about its CoM, world (N m) */
    double power;           /* power of the damping part (W, <= 0) */
} rb_bushing_out;

/* The buffers of rb_data, listed once: X(element type, name, element count, reset), m the
 * model. The last of the (nbody + 1) entries of the kinematic and force arrays is the ground.
 * rb_data_make cuts them all (and the constraint workspace) from one zeroed allocation, each
 * 64-byte aligned, and rb_data_free releases it; rb_data_reset clears the ZERO ones and leaves
 * the KEEP ones to rb_kinematics, which recomputes them from the state. */
#define RB_DATA_BUFFERS(X)                                                                         \
    X(double, y, m->ny, ZERO)    /* state (ny), layout in the conventions above */                 \
    X(double, ydot, m->ny, ZERO) /* last right-hand side (ny) */                                   \
    /* inputs: held over a tick, value(t) = input[k] + input_rate[k] (t - input_t0) */             \
    X(double, input, m->ninput + 1, ZERO)      /* (ninput), one spare */                           \
    X(double, input_rate, m->ninput + 1, ZERO) /* (ninput) 1/s, one spare */                       \
    /* the rates the velocities satisfy: an ideal joint's drive projected at a change */           \
    X(double, drive_rate, m->ninput + 1, ZERO) /* (ninput) 1/s (rb_integrator_inputs_changed) */   \
    /* kinematics of the last rhs */                                                               \
    X(double, R, 9 * (m->nbody + 1), KEEP)       /* rotation matrices, row-major (9 each) */       \
    X(double, pos, 3 * (m->nbody + 1), KEEP)     /* CoM positions, world (m, 3 each) */            \
    X(double, vel, 3 * (m->nbody + 1), KEEP)     /* CoM velocities, world (m/s, 3 each) */         \
    X(double, omega, 3 * (m->nbody + 1), KEEP)   /* angular velocities, world (rad/s, 3 each) */   \
    X(double, omega_b, 3 * (m->nbody + 1), KEEP) /* the same, body frame (rad/s, 3 each) */        \
    /* forces of the last rhs */                                                                   \
    X(double, frc, 3 * (m->nbody + 1), ZERO) /* applied force, world (N, 3 each) */                \
    X(double, trq, 3 * (m->nbody + 1), ZERO) /* applied torque about the CoM, world (N m) */       \
    X(double, acc, 6 * (m->nbody + 1), ZERO) /* accelerations [rddot, w'dot] (6 each) */           \
    /* ideal constraints: (nconstr), one spare */                                                  \
    X(double, phi, m->nconstr + 1, ZERO)    /* Phi (m or rad) */                                   \
    X(double, phidot, m->nconstr + 1, ZERO) /* Phi_dot */                                          \
    X(double, lambda, m->nconstr + 1, ZERO) /* multipliers */                                      \
    /* constraint reaction on body j of each joint, world [f (N), n (N m)] (6 njoint) */           \
    X(double, reaction, 6 * (m->njoint + 1), ZERO)                                                 \
    X(rb_bushing_out, bushing, m->nbushing + 1, ZERO) /* (nbushing) outputs of the last rhs */     \
    X(rb_tire_out, tire, m->ntire + 1, ZERO)          /* (ntire) outputs of the last rhs */        \
    /* extra states of the last rhs (nx, rb_kinematics copies them), and their rates (the force    \
     * stage writes them) */                                                                       \
    X(double, xs, m->nx + 1, ZERO)                                                                 \
    X(double, xs_dot, m->nx + 1, ZERO)

typedef struct rb_data {
    double t;        /* simulation time (s) */
    double input_t0; /* time the inputs were sampled (s) */
#define RB_DATA_FIELD(type, name, count, reset) type *name;
    RB_DATA_BUFFERS(RB_DATA_FIELD) /* the buffers above, one pointer each */
#undef RB_DATA_FIELD
    /* counters */
    long nrhs;  /* right-hand side evaluations */
    long nstep; /* integrator steps */
    long warning[RB_WARN_COUNT];
    double max_drift;      /* max |Phi| seen (m or rad) */
    int gaps_closed;       /* 1 while the stable-step estimate evaluates every law as if its
                              clearance were closed (integrator.c), else 0 */
    void *integ;           /* integrator state (integrator.c, its own allocations), or NULL */
    rb_kkt_work *kkt_work; /* the constraint solve's workspace (in the arena); NULL when
                              nconstr == 0 */
} rb_data;

/* The only allocation (one block): everything the model needs, state set to the initial pose. */
rb_data *rb_data_make(const rb_model *m);
void rb_data_free(rb_data *d);
/* Back to the model's initial state (no allocation). */
void rb_data_reset(const rb_model *m, rb_data *d);

/* ---- the right-hand side (rhs.c): stages ----------------------------------------------------- */
/* ydot = f(t, y). Returns 0, or >0 when a non-finite value appeared (counted as a warning).
 * Writes the kinematics, forces, bushing outputs and multipliers into d. No allocation. */
int rb_rhs(const rb_model *m, rb_data *d, double t, const double *y, double *ydot);

/* Stages, each reading only what the earlier ones wrote (called by rb_rhs). */
void rb_kinematics(const rb_model *m, rb_data *d, const double *y);
/* The force on body i of TSDA element k (world, N) at the kinematics in d (the last
 * rb_kinematics or right-hand side) and time t; body j gets its opposite. 0, or -1 when k is
 * not a TSDA. */
int rb_force_tsda(const rb_model *m, const rb_data *d, int k, double t, double *force_i);
void rb_forces_applied(const rb_model *m, rb_data *d, double t);   /* gravity, force elements */
void rb_bushings(const rb_model *m, rb_data *d, double t);         /* bushing joints */
int rb_constraints_solve(const rb_model *m, rb_data *d, double t); /* ideal joints -> acc */

/* The motion of a point fixed in body b at sb (body frame, from its centre of mass) at the state
 * of the last right-hand side (the data's kinematics and accelerations): what a motion platform
 * or an image generator reads at a cueing reference point. World position, velocity and
 * acceleration; the velocity, the acceleration and the specific force (the acceleration minus
 * gravity: what an accelerometer at the point measures) in body b's frame:
 *   a_P = a_b + alpha x r + omega x (omega x r),  f = R^T (a_P - g).
 * b = RB_GROUND: the fixed point sb of the world. */
typedef struct rb_point_motion {
    double pos[3], vel[3], acc[3]; /* world (m, m/s, m/s^2) */
    double vel_b[3], acc_b[3];     /* body frame */
    double specific_force_b[3];    /* body frame (m/s^2): at rest on level ground (0, 0, g) */
} rb_point_motion;
void rb_point_motion_eval(const rb_model *m, const rb_data *d, int b, const double *sb,
                          rb_point_motion *out);

/* Value, rate and acceleration of a drive at time t. */
void rb_drive_eval(const rb_drive *dr, const rb_data *d, double t, double *u, double *ud,
                   double *udd);

/* ---- constraints (joint.c, constraint.c) ------------------------------------------------------
 */
/* Constraint rows of ideal joints at the current kinematics: Phi, Jacobian D (dense, nconstr x
 * nv, row-major; for tests and assembly only), and gamma (D vdot = gamma). */
void rb_constraint_eval(const rb_model *m, rb_data *d, double t, double *phi, double *D,
                        double *gamma, double *phit);
/* Assembly: Newton-Raphson position correction then velocity projection on the state in d.
 * Returns the iterations used, or -1 when |Phi| did not fall below tol. */
int rb_assemble(const rb_model *m, rb_data *d, double tol, int maxit);

/* ---- energy and momentum (for tests and reports) ------------------------------------------- */
typedef struct rb_energy_t {
    double kinetic, gravity, elastic; /* J */
    double momentum[3];               /* linear momentum (kg m/s) */
    double angular[3];                /* angular momentum about the world origin (kg m^2/s) */
} rb_energy_t;
void rb_energy(const rb_model *m, rb_data *d, rb_energy_t *e);

/* ---- integration (integrator.c) -----------------------------------------------------------------
 */
/* Set up the fixed-step ERK integrator from m->integ (table, stages, substeps). Returns 0, or -1
 * with err filled (unknown table, unstable configured step, ...). No allocation afterwards. */
int rb_integrator_init(const rb_model *m, rb_data *d, rb_error *err);
/* Advance one tick of length h in n substeps (n <= 0: the configured/auto substeps). Euler
 * parameters renormalised after each substep. Returns 0 or a fault code (>0). On return the
 * outputs in d (accelerations, bushing and tire outputs, multipliers) are those of the final
 * state: SUNDIALS 6.4.1 evaluates f at the renormalised y(n+1) after each step. */
int rb_step(const rb_model *m, rb_data *d, double h, int substeps);
/* 1 when rb_integrator_init accepts the table name (the ERK and RKC tables and mrkc2), else 0;
 * the accepted names, comma separated (a static string), for messages. */
int rb_integrator_table_known(const char *name);
const char *rb_integrator_table_names(void);
/* Release the integrator state in d (called by rb_data_free). */
void rb_integrator_free(rb_data *d);
/* Inputs changed at a tick boundary: the integrator must not reuse a stale stage. When the
 * rate of an input that drives an ideal joint changed, the velocities are first projected onto
 * the new velocity constraint (the impulse of a kinematic drive whose rate jumps). */
void rb_integrator_inputs_changed(const rb_model *m, rb_data *d);
/* The state in d was set from outside and satisfies the velocity constraints of the inputs now
 * in d (an assembly, a projection, a saved state with its inputs): the next
 * rb_integrator_inputs_changed projects only when a drive's rate differs from these. */
void rb_integrator_state_loaded(const rb_model *m, rb_data *d);
/* rb_step results: 0, or a fault (> 0) with d->y and d->t left at the last good substep. */
enum rb_step_result {
    RB_STEP_OK = 0,
    RB_STEP_FAILED = 1,   /* a substep failed (non-finite right-hand side): RB_WARN_INTEGRATOR */
    RB_STEP_NOT_READY = 2 /* rb_integrator_init was not called (or failed) */
};

typedef struct rb_stability {
    double rho;      /* estimated spectral radius of the Jacobian (1/s) */
    double interval; /* the table's real stability interval beta (h |lambda| < beta) */
    double h_stable; /* largest stable step: interval / rho (s) */
    int substeps;    /* substeps chosen for m->integ.dt */
    int stages;      /* stages chosen (stabilized tables) */
} rb_stability;
/* Power iteration on finite-difference Jacobian-vector products at the current state. */
int rb_stable_step(const rb_model *m, rb_data *d, rb_stability *out);
/* Growth per tick of small perturbations through the configured step itself (stepcheck.c): a
 * power iteration on the finite-difference Jacobian of the step map y(n) -> y(n+1), one tick of
 * a base and a perturbed copy of d per iteration, for nticks ticks from d's state and inputs
 * (d is not changed). It sees what rb_stable_step cannot: a lightly damped stiff mode, complex
 * and small against the spectral radius, that leaves a stabilized table's thin strip. A
 * physical mode grows by e^(lambda dt) per tick (1.001 for lambda = 1 1/s at 1 ms). Allocates. */
typedef struct rb_step_growth_t {
    double factor;   /* geometric-mean growth per tick over the last half of the ticks */
    int failed;      /* a tick failed (non-finite): factor is infinite */
    int body[3];     /* the bodies carrying most of the growing mode's kinetic energy (-1) */
    double share[3]; /* their shares of it */
} rb_step_growth_t;
int rb_step_growth(const rb_model *m, const rb_data *d, int substeps, int nticks,
                   rb_step_growth_t *out);
/* The fastest undamped bushing mode, estimated law by law: sqrt(K / m) for each direction of a
 * bushing whose law has no damping (b = 0 or c = 0), K its steepest slope, m the lighter body's
 * mass (translations) or smallest diagonal inertia (rotations). An undamped mode is on the
 * imaginary axis, where a stabilized (RKC) table's region is thin: rb_run_open keeps h omega
 * below RB_UNDAMPED_H_OMEGA (measured, docs/validation.md V4). rad/s (0: none); the joint and
 * direction (RB_DIR_*) that give it, when not NULL. */
double rb_undamped_mode(const rb_model *m, int *joint, int *dir);
#define RB_UNDAMPED_H_OMEGA 1.0
/* What rb_integrator_init estimated and chose (substeps, stages). 0, or -1 (zeroed) when the
 * integrator is not initialised. */
int rb_integrator_chosen(const rb_data *d, rb_stability *out);

/* The running stable-step estimate (issue 13): the spectral radius is re-estimated while the
 * model runs, one finite-difference Jacobian-vector product every recheck_every ticks (one per
 * tick in a burst: after init, after a raise, and while the estimate rises within a factor 2 of
 * what the stages allow), each a step of a power iteration warm-started from the last dominant
 * direction (the start-up one first); the estimate is the geometric mean of the last 4 ratios.
 * The product costs one right-hand side (the perturbed state) plus, when the caller did not
 * restart the integrator this tick, the first stage it recomputes. Every tick, besides, each
 * tire that is airborne or sliding counts with its latent wheel-spin root (rb_internal.h,
 * rb_tire_latent_root). With stages auto on a stabilized table the stages are raised as soon
 * as h rho > safety beta(s) or h latent > beta(s) (to the stages for 1.2 times that), and
 * lowered after 16 product decisions in a row that allow the stages for 1.5 times it, never
 * below the start-up estimate's choice (so never below min_stages). Every decision is a
 * function of the simulated state at fixed tick counts: two runs of the same inputs change
 * stages at the same ticks (the server and rtbush-batch in lockstep, bitwise). */
#define RB_RECHECK_EVERY_DEFAULT 20
typedef struct rb_integ_status {
    int stages;       /* stages in use (stabilized tables; 0 otherwise) */
    int start_stages; /* stages chosen at init */
    int max_stages;   /* most stages the ladder holds */
    int peak_stages;  /* most stages used since init */
    long raises;      /* stage raises since init */
    long lowers;      /* stage lowers since init */
    long saturated;   /* decisions that wanted more than max_stages */
    long jvps;        /* Jacobian-vector products since init */
    double rho; /* running spectral-radius estimate (1/s): geometric mean of the last 4 ratios */
    double rho_start; /* the start-up estimate (1/s) */
    double rho_peak;  /* largest running estimate since init (1/s) */
    double latent;    /* the latent tire root at the last tick (rb_internal.h, 1/s) */
} rb_integ_status;
/* Back to the integrator's state at init with the state now in d (a server reset to the
 * initial state): stages, direction, tick count and counters as rb_integrator_init left them,
 * so the run that follows is the run that followed init. No allocation. */
void rb_integrator_restart(const rb_model *m, rb_data *d);
/* The running estimate and the stages now in use. 0, or -1 (zeroed) without an integrator. */
int rb_integrator_status(const rb_data *d, rb_integ_status *out);

/* Variable-step reference integration to time tend (CVODE BDF or adaptive ARKODE) at the
 * given tolerances; Euler parameters renormalised at output points. Allocates (not real-time). */
int rb_reference_integrate(const rb_model *m, rb_data *d, double tend, double rtol, double atol);
/* The same with a chosen method (rb_reference_integrate is RB_REF_BDF): rtbush-batch's
 * --reference (Dormand-Prince) and --reference-bdf. Same arguments and return value. */
enum rb_reference_method {
    RB_REF_BDF = 0,       /* CVODE BDF, dense direct solver, difference-quotient Jacobian */
    RB_REF_DORMAND_PRINCE /* ARKODE ERKStep, adaptive Dormand-Prince 5(4) */
};
int rb_reference_integrate_method(const rb_model *m, rb_data *d, double tend, double rtol,
                                  double atol, int method);

#ifdef __cplusplus
}
#endif
#endif
