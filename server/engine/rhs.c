/* rhs.c: the staged right-hand side ydot = f(t, y) (tech-reference a.5).
 * kinematics -> applied forces (gravity, force elements) -> bushings -> accelerations
 * (direct Newton-Euler for free bodies, the sparse constraint solve otherwise). */
#include "rb_internal.h"
#include "rb_math.h"

/* Newton-Euler for a body without ideal constraints: rddot = f/m, J'w'dot = n' - w' x J'w'. */
static void free_body_acc(const rb_model *m, rb_data *d, int k)
{
    const rb_body *b = &m->body[k];
    double *acc = d->acc + 6 * k, nb[3], h[3], c[3];
    v3_scale(acc, d->frc + 3 * k, 1.0 / b->mass);
    const double *wb = d->omega_b + 3 * k;
    m3_tmulv(nb, d->R + 9 * k, d->trq + 3 * k);
    m3_mulv(h, b->inertia, wb);
    v3_cross(c, wb, h);
    v3_sub(nb, nb, c);
    m3_mulv(acc + 3, b->inv_inertia, nb);
}

/* The driveline inertia a on the two coupled spins of free bodies (rb_spin_coupling): with
 * g the unit spin torque on both axles, (M + a g g^T) x = f by Sherman-Morrison,
 * x = x0 - a (g.x0) / (1 + a g.M^-1 g) M^-1 g, in the body frames. */
static void spin_couple_free(const rb_model *m, rb_data *d, double a)
{
    double s = 0.0, gz = 0.0;
    for (int q = 0; q < 2; q++) {
        const int b = m->spin.body[q];
        s += d->acc[6 * b + 4], gz += m->body[b].inv_inertia[4];
    }
    const double c = a * s / (1.0 + a * gz);
    for (int q = 0; q < 2; q++) {
        const int b = m->spin.body[q];
        for (int i = 0; i < 3; i++)
            d->acc[6 * b + 3 + i] -= c * m->body[b].inv_inertia[3 * i + 1];
    }
}

/* qdot from the velocities (both right-hand sides: their difference is then exactly 0). */
static void rb_qdot(const rb_model *m, const double *y, double *ydot)
{
    const double *v = y + m->nq;
    for (int k = 0; k < m->nbody; k++) {
        double *qd = ydot + 7 * k;
        v3_copy(qd, v + 6 * k);
        quat_rate(qd + 3, y + 7 * k + 3, v + 6 * k + 3);
    }
}

/* Non-finite entries in ydot or y (see rb_rhs). */
static int rb_nonfinite(const rb_model *m, const double *y, const double *ydot)
{
    double nf = 0.0;
    for (int k = 0; k < m->ny; k++)
        nf += (ydot[k] - ydot[k]) + (y[k] - y[k]);
    return nf != 0.0; /* NaN != 0 too */
}

void rb_fast_forces(const rb_model *m, rb_data *d, double t, const double *y, const int *joints,
                    int n)
{
    rb_kinematics(m, d, y);
    memset(d->frc, 0, sizeof(double) * 3 * (size_t)(m->nbody + 1));
    memset(d->trq, 0, sizeof(double) * 3 * (size_t)(m->nbody + 1));
    rb_bushings_subset(m, d, t, joints, n);
}

int rb_rhs_fast(const rb_model *m, rb_data *d, double t, const double *y, double *ydot,
                const int *joints, int n, const double *f0)
{
    rb_fast_forces(m, d, t, y, joints, n);
    if (f0) {
        const int nb = 3 * m->nbody;
        for (int k = 0; k < nb; k++)
            d->frc[k] -= f0[k], d->trq[k] -= f0[nb + k];
    }
    if (m->nconstr > 0) {
        rb_kkt_force_acc(m, d);
    } else {
        for (int k = 0; k < m->nbody; k++) {
            const rb_body *b = &m->body[k];
            double *acc = d->acc + 6 * k, nb[3];
            v3_scale(acc, d->frc + 3 * k, 1.0 / b->mass);
            m3_tmulv(nb, d->R + 9 * k, d->trq + 3 * k);
            m3_mulv(acc + 3, b->inv_inertia, nb);
        }
        const double a = rb_spin_inertia(m, d);
        if (a > 0) spin_couple_free(m, d, a);
    }
    rb_qdot(m, y, ydot);
    memcpy(ydot + m->nq, d->acc, sizeof(double) * (size_t)m->nv);
    if (m->nx) memset(ydot + 13 * m->nbody, 0, sizeof(double) * (size_t)m->nx);
    return rb_nonfinite(m, y, ydot);
}

int rb_rhs(const rb_model *m, rb_data *d, double t, const double *y, double *ydot)
{
    d->nrhs++;
    rb_kinematics(m, d, y);
    rb_forces_applied(m, d, t);
    rb_bushings(m, d, t);
    int bad = 0;
    if (m->nconstr > 0) {
        if (rb_constraints_solve(m, d, t)) bad = 1;
    } else {
        for (int k = 0; k < m->nbody; k++)
            free_body_acc(m, d, k);
        const double a = rb_spin_inertia(m, d);
        if (a > 0) spin_couple_free(m, d, a);
    }
    rb_qdot(m, y, ydot);
    memcpy(ydot + m->nq, d->acc, sizeof(double) * (size_t)m->nv);
    if (m->nx) memcpy(ydot + 13 * m->nbody, d->xs_dot, sizeof(double) * (size_t)m->nx);
    /* the state too: a non-finite coordinate that feeds no force (a free body's position)
     * would otherwise ride along unnoticed. x - x is 0 for a finite x and NaN otherwise, so
     * one sum without branches (it vectorises) tells whether any entry is not finite. */
    if (rb_nonfinite(m, y, ydot)) bad = 1;
    if (bad) d->warning[RB_WARN_NONFINITE]++;
    if (ydot != d->ydot) memcpy(d->ydot, ydot, sizeof(double) * (size_t)m->ny);
    return bad;
}
