/* bushing.c: the paper's bushing joints (eqs. 2-28) with the corrections of tech-reference b.
 *
 * One rule for all four families: the force f_i acts on body i at P_i, and its reaction
 * f_j = -f_i acts on body j at the *current position of P_i* (a point moving with body j).
 * The pair is then collinear (no spurious couple), the elastic part equals -grad V, and a
 * damping force is dissipative when it acts on the rate of d seen from body j:
 *     dr = d_dot - w_j x d        (d = P_j - P_i)
 * (b.2: for the radial direction of a cylindrical bushing its projection is d_ring_n).
 *
 * Damping is stiffness proportional (the paper's reading, c = b df/dd) in the sense of
 * Rayleigh: the damping matrix is b times the tangent stiffness of each direction, e.g. for
 * the radial law of a spherical bushing
 *     D = b [ f'(delta) n n^T + (f(delta)/delta) (I - n n^T) ],   n = d/|d|
 * Along n this is the paper's c = b f'(delta); it is positive semi-definite for a monotone
 * law and smooth at delta = 0 (D -> b f'(0) I), where a purely radial damper would jump
 * (n is undefined there). It also damps the transverse modes of a deformed bushing, which a
 * radial-only damper leaves undamped: those would be oscillatory eigenvalues near
 * sqrt(K/m) ~ 1e3 1/s, fatal to a stabilized explicit (RKC) step of 1 ms. Its price: at a
 * deformation delta, body j spinning about the free axis feels a drag b (f/delta) (w x d),
 * e.g. 15 N at 1 mm and 1 rad/s for K = 1.5e6 N/m, b = 0.01 s. A constant c gives D = c I.
 * The same construction is used for the tilt.
 */
#include "rb_internal.h"
#include "rb_math.h"

/* Damping force of an isotropic law along `rate`, with radial unit n (NULL when delta == 0). */
static void damp_tangent(const rb_law *L, double delta, double sec, double df, const double *n,
                         const double *rate, int gaps_closed, double *out)
{
    if (L->damping == RB_DAMP_CONSTANT) {
        /* the law's own rule: 0 only inside a clearance band (gap > 0), so c at delta = 0 */
        v3_scale(out, rate, rb_law_damping_gaps(L, delta, gaps_closed));
        return;
    }
    double b = L->damp;
    v3_scale(out, rate, b * sec);
    if (n) v3_axpy(out, b * (df - sec) * v3_dot(n, rate), n);
}

/* Angle from h_i to h_j about s_i (signed) and its exact gradient w (b.4). */
static double twist(const double *hi, const double *ki, const double *hj, double *w)
{
    double xa = v3_dot(hi, hj), ya = v3_dot(ki, hj), t[3];
    double r2 = xa * xa + ya * ya;
    for (int k = 0; k < 3; k++)
        t[k] = (xa * ki[k] - ya * hi[k]) / (r2 > 1e-30 ? r2 : 1e-30);
    v3_cross(w, hj, t);
    return rb_atan2(ya, xa);
}

static double wrap_pi(double a)
{
    while (a > M_PI)
        a -= 2.0 * M_PI;
    while (a <= -M_PI)
        a += 2.0 * M_PI;
    return a;
}

/* (inlined into rb_bushings, whose AVX2 build then covers it) */
static inline __attribute__((always_inline)) void
bushing_one(const rb_model *m, rb_data *d, const rb_joint *j, double t, rb_bushing_out *o)
{
    int ki_ = rb_kin(m, j->bi), kj_ = rb_kin(m, j->bj);
    const double *Ai = d->R + 9 * ki_, *Aj = d->R + 9 * kj_;
    const double *wi = d->omega + 3 * ki_, *wj = d->omega + 3 * kj_;
    double Pi[3], Pj[3], si[3], sj[3], wv[3], wa[3];
    const int gc = d->gaps_closed; /* the laws with their clearances closed (rb_internal.h) */
    rb_joint_points(m, d, j, t, Pi, Pj, si, sj, wv, wa);

    double dv[3], vi[3], vj[3], dd[3], dr[3], tmp[3];
    v3_sub(dv, Pj, Pi);
    v3_cross(vi, wi, si);
    v3_add(vi, vi, d->vel + 3 * ki_);
    v3_add(vi, vi, wv);
    v3_cross(vj, wj, sj);
    v3_add(vj, vj, d->vel + 3 * kj_);
    v3_sub(dd, vj, vi);
    v3_cross(tmp, wj, dv);
    v3_sub(dr, dd, tmp);

    /* body j's world axes (the outputs' frame); body i's where the law needs them */
    double aj[3], hj[3], kj[3];
    m3_mulv(aj, Aj, j->aj);
    m3_mulv(hj, Aj, j->hj);
    m3_mulv(kj, Aj, j->kj);

    double f[3] = {0, 0, 0}, n[3] = {0, 0, 0}, fd[3];
    double power = 0.0;
    const rb_law *L;
    o->radial = o->axial = o->tilt = o->torsion = 0.0;
    double tilt_vec[3] = {0, 0, 0};

    if (j->type == RB_JOINT_SPHERICAL) {
        double delta = v3_norm(dv);
        o->radial = delta;
        if (j->law[RB_DIR_RADIAL] >= 0) {
            L = &m->law[j->law[RB_DIR_RADIAL]];
            double df, sec = rb_law_secant_gaps(L, delta, gc), nrm[3];
            if (rb_law_eval_gaps(L, delta, gc, NULL, &df)) d->warning[RB_WARN_LAW_RANGE]++;
            v3_axpy(f, sec, dv);
            int has_n = delta > 1e-12;
            if (has_n) v3_scale(nrm, dv, 1.0 / delta);
            damp_tangent(L, delta, sec, df, has_n ? nrm : NULL, dr, gc, fd);
            v3_add(f, f, fd);
            power -= v3_dot(fd, dr);
        }
    } else {
        /* cylindrical, revolute, translational: radial in the plane normal to s_j */
        double ai[3], x = v3_dot(aj, dv), dn[3], drn[3];
        m3_mulv(ai, Ai, j->ai);
        v3_copy(dn, dv);
        v3_axpy(dn, -x, aj);
        v3_copy(drn, dr);
        v3_axpy(drn, -v3_dot(aj, dr), aj);
        double dlt = v3_norm(dn);
        o->radial = dlt;
        o->axial = x;
        if (j->law[RB_DIR_RADIAL] >= 0) {
            L = &m->law[j->law[RB_DIR_RADIAL]];
            double df, sec = rb_law_secant_gaps(L, dlt, gc), nrm[3];
            if (rb_law_eval_gaps(L, dlt, gc, NULL, &df)) d->warning[RB_WARN_LAW_RANGE]++;
            v3_axpy(f, sec, dn);
            int has_n = dlt > 1e-12;
            if (has_n) v3_scale(nrm, dn, 1.0 / dlt);
            damp_tangent(L, dlt, sec, df, has_n ? nrm : NULL, drn, gc, fd);
            v3_add(f, f, fd);
            power -= v3_dot(fd, drn);
        }
        if (j->law[RB_DIR_AXIAL] >= 0) {
            L = &m->law[j->law[RB_DIR_AXIAL]];
            double F, xd = v3_dot(aj, dr); /* = s_j.d_dot + s_j_dot.d (exact rate) */
            if (rb_law_eval_gaps(L, x, gc, &F, NULL)) d->warning[RB_WARN_LAW_RANGE]++;
            double c = rb_law_damping_gaps(L, x, gc);
            v3_axpy(f, F + c * xd, aj);
            power -= c * xd * xd;
        }
        /* misalignment of the axes: u = s_i x s_j, theta = atan2(|u|, s_i.s_j) */
        double u[3], wrel[3];
        v3_cross(u, ai, aj);
        double su = v3_norm(u), th = rb_atan2(su, v3_dot(ai, aj));
        o->tilt = th;
        v3_sub(wrel, wj, wi);
        if (su > 0) v3_scale(tilt_vec, u, th / su);
        if (j->law[RB_DIR_TILT] >= 0) {
            L = &m->law[j->law[RB_DIR_TILT]];
            double df, sec = rb_law_secant_gaps(L, th, gc);
            if (rb_law_eval_gaps(L, th, gc, NULL, &df)) d->warning[RB_WARN_LAW_RANGE]++;
            /* f(theta) u/|u| = sec * theta/sin(theta) * u, smooth at theta = 0 */
            double ratio = su > 1e-12 ? sec * th / su : sec;
            v3_axpy(n, ratio, u);
            double wp[3], um[3], nd[3];
            v3_copy(wp, wrel);
            v3_axpy(wp, -v3_dot(ai, wrel), ai);
            int has_u = su > 1e-12;
            if (has_u) v3_scale(um, u, 1.0 / su);
            damp_tangent(L, th, sec, df, has_u ? um : NULL, wp, gc, nd);
            v3_add(n, n, nd);
            power -= v3_dot(nd, wp);
        }
        if (j->type == RB_JOINT_TRANSLATIONAL) {
            double w[3], hi[3], kiv[3];
            m3_mulv(hi, Ai, j->hi);
            m3_mulv(kiv, Ai, j->ki);
            double al = wrap_pi(twist(hi, kiv, hj, w) - j->alpha0);
            o->torsion = al;
            if (j->law[RB_DIR_TORSION] >= 0) {
                L = &m->law[j->law[RB_DIR_TORSION]];
                double F, ad = v3_dot(w, wrel);
                if (rb_law_eval_gaps(L, al, gc, &F, NULL)) d->warning[RB_WARN_LAW_RANGE]++;
                double c = rb_law_damping_gaps(L, al, gc);
                v3_axpy(n, F + c * ad, w);
                power -= c * ad * ad;
            }
        }
    }

    /* f_i on i at P_i, reaction on j at the same point; couples n_i, n_j = -n_i */
    double fj[3], nj[3];
    v3_scale(fj, f, -1.0);
    v3_scale(nj, n, -1.0);
    rb_apply_force(m, d, j->bi, Pi, f);
    rb_apply_force(m, d, j->bj, Pi, fj);
    rb_apply_torque(m, d, j->bi, n);
    rb_apply_torque(m, d, j->bj, nj);

    /* outputs: on body j, in the bushing frame (h_j, k_j, s_j) and in the world */
    const double *fr[3] = {hj, kj, aj};
    double arm[3];
    v3_copy(o->force_world, fj);
    v3_sub(arm, Pi, d->pos + 3 * kj_);
    v3_cross(o->moment_world, arm, fj);
    v3_add(o->moment_world, o->moment_world, nj);
    for (int k = 0; k < 3; k++) {
        o->deformation[k] = v3_dot(fr[k], dv);
        o->force[k] = v3_dot(fr[k], fj);
        o->moment[k] = v3_dot(fr[k], nj);
    }
    o->deformation[3] = v3_dot(hj, tilt_vec);
    o->deformation[4] = v3_dot(kj, tilt_vec);
    o->deformation[5] = o->torsion;
    o->power = power;
}

RB_KERNEL void rb_bushings(const rb_model *m, rb_data *d, double t)
{
    for (int k = 0; k < m->njoint; k++) {
        const rb_joint *j = &m->joint[k];
        if (j->model == RB_BUSHING) bushing_one(m, d, j, t, &d->bushing[j->bushing]);
    }
}

RB_KERNEL void rb_bushings_subset(const rb_model *m, rb_data *d, double t, const int *joints, int n)
{
    for (int k = 0; k < n; k++) {
        const rb_joint *j = &m->joint[joints[k]];
        if (j->model == RB_BUSHING) bushing_one(m, d, j, t, &d->bushing[j->bushing]);
    }
}

double rb_bushing_energy(const rb_model *m, const rb_data *d, const rb_joint *j,
                         const rb_bushing_out *o)
{
    double e = 0.0;
    if (j->law[RB_DIR_RADIAL] >= 0) e += rb_law_energy(&m->law[j->law[RB_DIR_RADIAL]], o->radial);
    if (j->type == RB_JOINT_SPHERICAL) return e;
    if (j->law[RB_DIR_AXIAL] >= 0) e += rb_law_energy(&m->law[j->law[RB_DIR_AXIAL]], o->axial);
    if (j->law[RB_DIR_TILT] >= 0) e += rb_law_energy(&m->law[j->law[RB_DIR_TILT]], o->tilt);
    if (j->type == RB_JOINT_TRANSLATIONAL && j->law[RB_DIR_TORSION] >= 0)
        e += rb_law_energy(&m->law[j->law[RB_DIR_TORSION]], o->torsion);
    return e;
}
