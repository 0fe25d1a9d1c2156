/* rb_internal.h: engine-private layout shared by the engine's modules (not for users). */
#ifndef RB_INTERNAL_H
#define RB_INTERNAL_H

#include "rb.h"

/* Hot functions compiled twice, for the baseline x86-64 (SSE2, 2 doubles a vector register) and
 * for AVX2 (4), the loader picking the one the processor runs (target_clones: an ifunc, x86-64
 * Linux, GCC). No FMA in either build: the same operations in the same order give the same
 * bits; only the vector width and the instruction encoding differ. Not with clang: clang 14
 * (Debian 12, make fuzz) names the ifunc f.ifunc and leaves f undefined for callers in other
 * files, so the engine did not link. */
#if defined(__x86_64__) && defined(__gnu_linux__) && defined(__has_attribute) && !defined(__clang__)
#if __has_attribute(target_clones)
#define RB_KERNEL __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef RB_KERNEL
#define RB_KERNEL
#endif

/* Index of a body in the kinematic arrays: RB_GROUND maps to the extra last entry. */
static inline int rb_kin(const rb_model *m, int b)
{
    return b < 0 ? m->nbody : b;
}

/* The driveline inertia on the coupled spins this right-hand side (rb_spin_coupling), 0: none. */
static inline double rb_spin_inertia(const rb_model *m, const rb_data *d)
{
    if (m->spin.input < 0) return 0.0;
    const double a = d->input[m->spin.input];
    return a > 0 ? a : 0.0;
}

/* One constraint row in world form over v = [rdot_i, w_i, rdot_j, w_j] (w world):
 * Phi, Phi_t (explicit time derivative), the 12 Jacobian entries and gamma
 * (Phi_ddot = D vdot - gamma, so D vdot = gamma holds on the motion). */
typedef struct rb_row {
    double phi, phit, gamma;
    double J[12];
} rb_row;

/* joint.c: rows of one ideal joint at the kinematics in d; returns the row count. */
int rb_joint_rows(const rb_model *m, const rb_data *d, const rb_joint *j, double t, rb_row *rows);
/* Row count of an ideal joint of this spec. */
int rb_joint_row_count(const rb_joint *j);

/* World position, velocity and the driven-point extras of P_i (see joint.c). */
void rb_joint_points(const rb_model *m, const rb_data *d, const rb_joint *j, double t, double *Pi,
                     double *Pj, double *si, double *sj, double *wv, double *wa);

/* law.c: the laws as a step evaluates them. gaps_closed (rb_data.gaps_closed): 1 = as if every
 * clearance were closed (the stable-step estimate: a run that starts inside a gap must be
 * stable once the bushing is in contact), 0 = as the laws say; the public rb_law_eval,
 * rb_law_secant and rb_law_damping are these with 0. */
int rb_law_eval_gaps(const rb_law *law, double x, int gaps_closed, double *f, double *df);
double rb_law_secant_gaps(const rb_law *law, double x, int gaps_closed);
double rb_law_damping_gaps(const rb_law *law, double x, int gaps_closed);

/* One allocation cut into aligned parts (rb_data_make). Every part is taken twice by the same
 * code: first with base NULL, which only adds up the size (and returns NULL), then from the
 * zeroed block of that size, so that the sizing and the cutting cannot disagree. Under
 * AddressSanitizer (make test-sanitize) each part is followed by a poisoned red zone, so that a
 * buffer overrun is still caught as it was when every buffer was its own calloc. */
#define RB_ARENA_ALIGN 64 /* bytes: a cache line, and an AVX-512 vector */
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/asan_interface.h>
#define RB_ARENA_REDZONE RB_ARENA_ALIGN
#else
#define RB_ARENA_REDZONE 0
#endif
typedef struct rb_arena {
    char *base;  /* NULL while sizing */
    size_t used; /* bytes taken so far (a multiple of RB_ARENA_ALIGN) */
} rb_arena;
static inline void *rb_arena_take(rb_arena *a, size_t bytes)
{
    char *p = a->base ? a->base + a->used : NULL;
    size_t span = (bytes + RB_ARENA_ALIGN - 1) / RB_ARENA_ALIGN * RB_ARENA_ALIGN + RB_ARENA_REDZONE;
#if defined(__SANITIZE_ADDRESS__)
    if (p) ASAN_POISON_MEMORY_REGION(p + bytes, span - bytes);
#endif
    a->used += span;
    return p;
}

/* constraint.c: the sparse KKT solve, in two parts. The plan (rb_model.kkt) is the structure:
 * the elimination order, the block pattern and the per-row regularisation, made and decided at
 * compile time, read-only afterwards. The workspace (rb_data.kkt_work) is the numbers of one
 * factorisation and solve, one per rb_data. */
rb_kkt_plan *rb_kkt_plan_make(const rb_model *m, rb_error *err);
void rb_kkt_plan_free(rb_kkt_plan *p);
/* Per-row regularisation from the row scales at the state in d, and whether the model needs it
 * at all (its rows dependent at that pose): compile time, into m->kkt (m is being compiled, d a
 * scratch data of it; d's solve counters are left as they were). */
int rb_kkt_plan_regularize(rb_model *m, rb_data *d);
/* The workspace for m->kkt, taken from the arena (NULL while sizing). */
rb_kkt_work *rb_kkt_work_take(const rb_model *m, rb_arena *a);
/* Evaluate all rows, assemble and factor K = [M D^T; D -E] (E = 0 unless rows are redundant). */
int rb_kkt_factor(const rb_model *m, rb_data *d, double t);
/* Solve K x = b in place (b: nv entries then nconstr), world angular form. */
void rb_kkt_solve(const rb_model *m, rb_data *d, double *b);
/* Factorisations made by the right-hand side's constraint solve, and its calls that reused the
 * last one (same body positions and rotations and driven rows: constraint.c). */
void rb_kkt_counts(const rb_data *d, long *factor, long *reuse);
/* After new inputs: when the rate of a channel that drives an ideal joint changed since the last
 * call, project the velocities onto the new velocity constraint D v + Phi_t = 0 in the mass
 * metric (the impulse of a kinematic drive whose rate jumps; without it Baumgarte's velocity
 * term pulled the rows back over 1 / alpha). 1: projected, 0: no rate changed, -1: the
 * factorisation failed (velocities unchanged). */
int rb_kkt_drive_rates_changed(const rb_model *m, rb_data *d);
/* The drives' rates taken as those the velocities in d satisfy (a restart from a saved state
 * with its inputs): the next call projects only when they change. */
void rb_kkt_drive_rates_sync(const rb_model *m, rb_data *d);
/* Velocity projections made by rb_kkt_drive_rates_changed. */
long rb_kkt_projections(const rb_data *d);
/* Forget the factor's key: the next constraint solve factors (tests: with and without reuse). */
void rb_kkt_forget(rb_data *d);
rb_row *rb_kkt_rows(rb_data *d);
/* The multirate integrator's fast partition (mrkc.c): the constrained accelerations of the
 * applied forces in d->frc / d->trq alone (no velocity terms, constraint rows' right-hand side
 * 0) with the factor already in the workspace, whatever state it was made at (the frozen
 * inverse-mass operator), into d->acc (body-frame angular part with d's rotations). */
void rb_kkt_force_acc(const rb_model *m, rb_data *d);
/* bushing.c: the listed bushing joints only (indices into m->joint), as rb_bushings does. */
void rb_bushings_subset(const rb_model *m, rb_data *d, double t, const int *joints, int n);
/* rhs.c: the listed bushings' forces alone at y into d->frc / d->trq (kinematics first). */
void rb_fast_forces(const rb_model *m, rb_data *d, double t, const double *y, const int *joints,
                    int n);
/* The fast partition's right-hand side: qdot of every body from its velocity, vdot the
 * accelerations of the listed bushings' forces minus f0 (3 nbody forces then 3 nbody torques,
 * world; NULL: none) through the frozen operator (rb_kkt_force_acc; free bodies: M^-1 f
 * without the gyroscopic term), the extra states' rates 0. Does not count in d->nrhs. Returns
 * > 0 on a non-finite value. No allocation. */
int rb_rhs_fast(const rb_model *m, rb_data *d, double t, const double *y, double *ydot,
                const int *joints, int n, const double *f0);
/* stepcheck.c: the fastest rate (1/s) of a bushing joint's laws on the lighter of its bodies:
 * damping c / m (c = b K for stiffness-proportional damping) or sqrt(K / m), the larger; the
 * largest sqrt(K / m) alone in *omega (may be NULL). */
double rb_bushing_rate(const rb_model *m, int joint, double *omega);
/* For tests: eps_r of row r, and in *regularize (may be NULL) whether E is on every row (1) or
 * only on a row found dependent during a factorisation (0). */
double rb_kkt_row_eps(const rb_model *m, int r, int *regularize);

/* bushing.c / force.c helpers: apply a world force f at world point X on body b. */
static inline void rb_apply_force(const rb_model *m, rb_data *d, int b, const double *X,
                                  const double *f)
{
    int k = rb_kin(m, b);
    double *F = d->frc + 3 * k, *T = d->trq + 3 * k;
    const double *r = d->pos + 3 * k;
    double s0 = X[0] - r[0], s1 = X[1] - r[1], s2 = X[2] - r[2];
    F[0] += f[0], F[1] += f[1], F[2] += f[2];
    T[0] += s1 * f[2] - s2 * f[1];
    T[1] += s2 * f[0] - s0 * f[2];
    T[2] += s0 * f[1] - s1 * f[0];
}
static inline void rb_apply_torque(const rb_model *m, rb_data *d, int b, const double *n)
{
    double *T = d->trq + 3 * rb_kin(m, b);
    T[0] += n[0], T[1] += n[1], T[2] += n[2];
}

/* World point of a body-fixed point s' on body b, its world arm A s', and its velocity. */
void rb_point(const rb_model *m, const rb_data *d, int b, const double *sb, double *X, double *s,
              double *v);

/* force.c: the largest wheel-spin root Cs R1^2 / (I_a V_m) (1/s) over the tires whose slip
 * stiffness is latent (airborne, or adhesion below 1/2, rb_tire_out) at the outputs in d: the
 * stiffness such a tire gets back at once when it lands or grips again, which a running
 * estimate of the Jacobian cannot see beforehand (I_a: the wheel's inertia about its spin
 * axis; V_m = max(|v_C in the wheel plane|, R1 |Omega|, v_eps)). 0 when no tire is latent. */
double rb_tire_latent_root(const rb_model *m, const rb_data *d);

/* Deep copy of a road (dst need not be initialised). 0, or -1 when out of memory. */
int rb_road_copy(rb_road *dst, const rb_road *src);
/* Stored energy of a bushing at the deformations of its last evaluation. */
double rb_bushing_energy(const rb_model *m, const rb_data *d, const rb_joint *j,
                         const rb_bushing_out *o);
/* Stored energy of a force element at the current kinematics. */
double rb_force_energy(const rb_model *m, const rb_data *d, const rb_force *f, double t);

#endif
