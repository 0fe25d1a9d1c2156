/* rb_test_util.h: helpers shared by the test programs (tiny models, a plain RK4, checks). */
#ifndef RB_TEST_UTIL_H
#define RB_TEST_UTIL_H

#include <math.h>

#include "rb.h"
#include "rb_car.h"

/* Compile a spec or fail the test with the compile error. Frees the spec. */
rb_model *rbt_compile(rb_spec *s);
/* A body with diagonal inertia at position r (identity orientation). */
rb_body *rbt_body(rb_spec *s, const char *name, double mass, double Ixx, double Iyy, double Izz,
                  double x, double y, double z);
/* A linear law with optional stiffness-proportional damping b (s); returns its index. */
int rbt_linear_law(rb_spec *s, const char *name, double k, double b);
/* Classical RK4 of fixed step h on rb_rhs, Euler parameters renormalised after each step
 * (an integrator independent of SUNDIALS, for physics tests). */
void rbt_rk4(const rb_model *m, rb_data *d, double h, int nsteps);
/* Total mechanical energy (kinetic + gravity + elastic) at the state in d. */
double rbt_total_energy(const rb_model *m, rb_data *d);
/* Path of a file in the source tree ($RB_SOURCE_DIR or "."). */
const char *rbt_path(const char *rel);
/* Deterministic uniform random number in [-1, 1) (xorshift). */
double rbt_rand(void);
/* A random unit 3-vector from rbt_rand (components redrawn while the norm is below 0.2). */
void rbt_rand_unit(double *a);
/* Random unit Euler parameters from rbt_rand. */
void rbt_rand_quat(double *p);
/* World pose of body b of a spec at its initial values: position r, rotation matrix A
 * (ground, b < 0: the origin and the identity). */
void rbt_spec_pose(const rb_spec *s, int b, double *r, double *A);
/* |a - b| for 3-vectors. */
double rbt_dist3(const double *a, const double *b);

/* ---- runs of a scenario (server/car) ----------------------------------------------------------
 */

/* rb_run_open of the scenario at rel (rbt_path) with options o (NULL: the defaults), or fail the
 * test with the loader's message. */
void rbt_run_open(rb_run *r, const char *rel, const rb_run_opts *o);
/* One tick of r with the steering-wheel angle, throttle and brake held (no drive torque); fails
 * the test when the step fails. */
void rbt_run_tick(rb_run *r, double steer, double throttle, double brake);

/* ---- numeric assertions: on failure, print the values and fail the cmocka test at the line of
 * the macro ------------------------------------------------------------------------------------ */

/* |actual - expected| <= tol (a NaN fails). */
void rbt_assert_near_at(double actual, double expected, double tol, const char *what,
                        const char *file, int line);
#define assert_near(actual, expected, tol)                                                         \
    rbt_assert_near_at((actual), (expected), (tol), #actual, __FILE__, __LINE__)
/* Relative tolerance: |actual - expected| <= rel |expected|. */
#define assert_rel(actual, expected, rel)                                                          \
    rbt_assert_near_at((actual), (expected), (rel)*fabs(expected), #actual, __FILE__, __LINE__)
/* Each component of the 3-vector v within tol of (x, y, z). */
#define assert_vec(v, x, y, z, tol)                                                                \
    do {                                                                                           \
        assert_near((v)[0], (x), (tol));                                                           \
        assert_near((v)[1], (y), (tol));                                                           \
        assert_near((v)[2], (z), (tol));                                                           \
    } while (0)

/* |a - e| <= tol for 3-vectors (the Euclidean norm of the difference). */
void rbt_assert_vec_near_at(const double *a, const double *e, double tol, const char *what,
                            const char *file, int line);
#define assert_vec_near(a, e, tol) rbt_assert_vec_near_at((a), (e), (tol), #a, __FILE__, __LINE__)

/* value <= bound (a NaN fails). */
void rbt_assert_below_at(double value, double bound, const char *what, const char *file, int line);
#define assert_below(value, bound) rbt_assert_below_at((value), (bound), #value, __FILE__, __LINE__)

#endif
