/* rb_test_util.h: helpers shared by the test programs (tiny models, a plain RK4, checks). */
#ifndef RB_TEST_UTIL_H
#define RB_TEST_UTIL_H

#include "rb.h"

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

#endif
