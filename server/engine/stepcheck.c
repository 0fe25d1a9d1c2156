/* stepcheck.c: the growth of perturbations through the configured fixed step (rb_step_growth).
 *
 * The stable-step estimate (integrator.c) bounds the spectral radius of the Jacobian and sizes
 * the stages for the negative real axis. A lightly damped stiff mode (an undamped bushing law,
 * the paper's strut top mount or angular laws with b = 0, made stiffer by an override) has
 * eigenvalues far off that axis, small against the spectral radius: the power iteration never
 * sees them, yet they can leave the thin stability strip of a stabilized table. What decides
 * is the step map y(n) -> y(n+1) itself: this runs a power iteration on its finite-difference
 * Jacobian along the trajectory (each iteration one tick of a base and of a perturbed copy),
 * which sees any mode the step amplifies, real or complex, whatever made it. A physical mode
 * grows by e^(lambda dt) per tick, 1.001 for a yaw divergence of 1 1/s at 1 kHz; a step outside
 * its stability region by tens of per cent: the threshold between them is the caller's.
 * Allocates (two rb_data and their integrators): for start-up checks, not for the tick.
 */
#include "rb_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static void copy_state(const rb_model *m, const rb_data *src, rb_data *dst)
{
    memcpy(dst->y, src->y, sizeof(double) * (size_t)m->ny);
    dst->t = src->t;
    if (m->ninput) {
        memcpy(dst->input, src->input, sizeof(double) * (size_t)m->ninput);
        memcpy(dst->input_rate, src->input_rate, sizeof(double) * (size_t)m->ninput);
    }
    dst->input_t0 = src->input_t0;
}

int rb_step_growth(const rb_model *m, const rb_data *d, int substeps, int nticks,
                   rb_step_growth_t *out)
{
    memset(out, 0, sizeof *out);
    for (int k = 0; k < 3; k++)
        out->body[k] = -1;
    if (nticks < 2) return -1;
    const int ny = m->ny, nq = m->nq;
    rb_data *a = rb_data_make(m), *b = rb_data_make(m);
    double *v = malloc(sizeof(double) * (size_t)ny);
    int rc = -1;
    if (!a || !b || !v) goto done;
    copy_state(m, d, a);
    copy_state(m, d, b);
    if (rb_integrator_init(m, a, NULL) || rb_integrator_init(m, b, NULL)) goto done;
    /* a fixed pseudo-random start (deterministic: the same check gives the same answer) */
    uint64_t s = 0x9E3779B97F4A7C15ull;
    double nv = 0.0;
    for (int i = 0; i < ny; i++) {
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        v[i] = (double)(s >> 11) / 9007199254740992.0 - 0.5;
        nv += v[i] * v[i];
    }
    for (int i = 0; i < ny; i++)
        v[i] /= sqrt(nv);
    const double eps = 1e-7;
    double lsum = 0.0;
    int nsum = 0;
    for (int k = 0; k < nticks; k++) {
        for (int i = 0; i < ny; i++)
            b->y[i] = a->y[i] + eps * v[i];
        b->t = a->t;
        if (rb_step(m, a, m->integ.dt, substeps) || rb_step(m, b, m->integ.dt, substeps)) {
            out->failed = 1; /* the base or the perturbed tick itself failed: unstable */
            break;
        }
        double g = 0.0;
        for (int i = 0; i < ny; i++) {
            v[i] = (b->y[i] - a->y[i]) / eps;
            g += v[i] * v[i];
        }
        g = sqrt(g);
        if (!(g > 0) || !isfinite(g)) {
            out->failed = 1;
            break;
        }
        for (int i = 0; i < ny; i++)
            v[i] /= g;
        if (2 * k >= nticks) lsum += log(g), nsum++;
    }
    out->factor = out->failed ? INFINITY : exp(lsum / nsum);
    /* the mode's bodies: kinetic-energy shares of its velocity part (after a failure, of the
     * last perturbation that stayed finite) */
    if (out->failed) {
        int finite = 1;
        for (int i = 0; i < ny; i++)
            finite &= isfinite(v[i]);
        if (!finite) {
            rc = 0;
            goto done;
        }
    }
    double e[512], etot = 0.0;
    int nb = m->nbody < 512 ? m->nbody : 512;
    for (int bi = 0; bi < nb; bi++) {
        const double *vv = v + nq + 6 * bi, *I = m->body[bi].inertia;
        double w[3] = {vv[3], vv[4], vv[5]}, Iw[3];
        for (int r = 0; r < 3; r++)
            Iw[r] = I[3 * r] * w[0] + I[3 * r + 1] * w[1] + I[3 * r + 2] * w[2];
        e[bi] = m->body[bi].mass * (vv[0] * vv[0] + vv[1] * vv[1] + vv[2] * vv[2]) + w[0] * Iw[0] +
                w[1] * Iw[1] + w[2] * Iw[2];
        etot += e[bi];
    }
    for (int r = 0; r < 3 && etot > 0; r++) {
        int best = -1;
        for (int bi = 0; bi < nb; bi++) {
            int taken = 0;
            for (int q = 0; q < r; q++)
                taken |= out->body[q] == bi;
            if (!taken && (best < 0 || e[bi] > e[best])) best = bi;
        }
        out->body[r] = best;
        out->share[r] = best >= 0 ? e[best] / etot : 0.0;
    }
    rc = 0;
done:
    free(v);
    rb_data_free(a);
    rb_data_free(b);
    return rc;
}

/* ---- undamped bushing modes (rb_undamped_mode) -------------------------------------------- */

/* The largest slope of a law (N/m or N m/rad): k, the linear coefficient, or the steepest
 * segment of a table. */
static double law_stiffness(const rb_law *L)
{
    switch (L->kind) {
    case RB_LAW_LINEAR:
        return fabs(L->k);
    case RB_LAW_POLY:
        return L->ncoef > 0 ? fabs(L->coef[0]) : 0.0;
    default: {
        double s = 0.0;
        for (int i = 0; i + 1 < L->npts; i++) {
            double dx = L->x[i + 1] - L->x[i];
            if (dx > 0 && fabs((L->y[i + 1] - L->y[i]) / dx) > s)
                s = fabs((L->y[i + 1] - L->y[i]) / dx);
        }
        return s;
    }
    }
}

static int law_undamped(const rb_law *L)
{
    return !(L->damp > 0);
}

/* The lighter of a joint's two bodies: its mass (translation) or its smallest principal
 * moment of inertia taken as the smallest diagonal term (rotation); the ground is infinite. */
static double lighter(const rb_model *m, const rb_joint *j, int rotation)
{
    double best = INFINITY;
    const int b[2] = {j->bi, j->bj};
    for (int k = 0; k < 2; k++) {
        if (b[k] < 0) continue;
        const rb_body *B = &m->body[b[k]];
        double v = rotation ? fmin(B->inertia[0], fmin(B->inertia[4], B->inertia[8])) : B->mass;
        if (v < best) best = v;
    }
    return best;
}

double rb_undamped_mode(const rb_model *m, int *joint, int *dir)
{
    double wmax = 0.0;
    if (joint) *joint = -1;
    if (dir) *dir = -1;
    for (int k = 0; k < m->njoint; k++) {
        const rb_joint *j = &m->joint[k];
        if (j->model != RB_BUSHING) continue;
        for (int d = 0; d < RB_DIR_COUNT; d++) {
            if (j->law[d] < 0) continue;
            const rb_law *L = &m->law[j->law[d]];
            if (!law_undamped(L)) continue;
            double mass = lighter(m, j, d == RB_DIR_TILT || d == RB_DIR_TORSION);
            if (!(mass > 0) || !isfinite(mass)) continue;
            double w = sqrt(law_stiffness(L) / mass);
            if (w > wmax) {
                wmax = w;
                if (joint) *joint = k;
                if (dir) *dir = d;
            }
        }
    }
    return wmax;
}

double rb_bushing_rate(const rb_model *m, int joint, double *omega)
{
    const rb_joint *j = &m->joint[joint];
    double rate = 0.0;
    if (omega) *omega = 0.0;
    if (j->model != RB_BUSHING) return 0.0;
    for (int d = 0; d < RB_DIR_COUNT; d++) {
        if (j->law[d] < 0) continue;
        const rb_law *L = &m->law[j->law[d]];
        double mass = lighter(m, j, d == RB_DIR_TILT || d == RB_DIR_TORSION);
        if (!(mass > 0) || !isfinite(mass)) continue;
        double k = law_stiffness(L);
        double c = L->damping == RB_DAMP_CONSTANT ? fabs(L->damp) : fabs(L->damp) * k;
        double r = fmax(c / mass, sqrt(k / mass));
        if (r > rate) rate = r;
        if (omega && sqrt(k / mass) > *omega) *omega = sqrt(k / mass);
    }
    return rate;
}
