/* force.c: gravity and force elements: translational spring-damper-actuators (TSDA),
 * rotational spring-dampers (RSDA) and point loads.
 *
 * Sign rule: an element's spring and damper resist their coordinate (length l or angle
 * theta); its actuator acts along the coordinate: a positive TSDA actuator pushes the points
 * apart, a positive RSDA actuator turns body j about +axis relative to body i. */
#include "rb_internal.h"
#include "rb_math.h"

/* Length, unit direction i->j, rate, and the two points of a TSDA. */
static double tsda_geo(const rb_model *m, const rb_data *d, const rb_force *f, double t, double *Pi,
                       double *Pj, double *n, double *rate)
{
    double vi[3], vj[3], dv[3], dd[3];
    if (f->point_drive.kind != RB_DRIVE_NONE) {
        /* a driven point (a rack): s'_i(t) = s'_i + u e', its rate adds A_i e' udot */
        double u, ud, udd, sb[3], e[3];
        rb_drive_eval(&f->point_drive, d, t, &u, &ud, &udd);
        v3_copy(sb, f->si);
        v3_axpy(sb, u, f->point_dir);
        rb_point(m, d, f->bi, sb, Pi, NULL, vi);
        m3_mulv(e, d->R + 9 * rb_kin(m, f->bi), f->point_dir);
        v3_axpy(vi, ud, e);
    } else {
        rb_point(m, d, f->bi, f->si, Pi, NULL, vi);
    }
    rb_point(m, d, f->bj, f->sj, Pj, NULL, vj);
    v3_sub(dv, Pj, Pi);
    v3_sub(dd, vj, vi);
    double l = v3_norm(dv);
    if (l > 1e-12)
        v3_scale(n, dv, 1.0 / l);
    else
        v3_zero(n);
    *rate = v3_dot(n, dd);
    return l;
}

/* Angle of h_j from h_i about the axis of body i, its gradient w (world) and rate. */
static double rsda_geo(const rb_model *m, const rb_data *d, const rb_force *f, double *w,
                       double *rate)
{
    int ki = rb_kin(m, f->bi), kj = rb_kin(m, f->bj);
    const double *Ai = d->R + 9 * ki, *Aj = d->R + 9 * kj;
    double ai[3], hi[3], kv[3], hj[3], ab[3];
    m3_mulv(ai, Ai, f->ai);
    m3_mulv(hi, Ai, f->hi);
    v3_cross(ab, f->ai, f->hi);
    m3_mulv(kv, Ai, ab);
    m3_mulv(hj, Aj, f->hj);
    double xa = v3_dot(hi, hj), ya = v3_dot(kv, hj), r2 = xa * xa + ya * ya, t[3];
    for (int k = 0; k < 3; k++)
        t[k] = (xa * kv[k] - ya * hi[k]) / (r2 > 1e-30 ? r2 : 1e-30);
    v3_cross(w, hj, t);
    double wr[3];
    v3_sub(wr, d->omega + 3 * kj, d->omega + 3 * ki);
    *rate = v3_dot(w, wr);
    return rb_atan2(ya, xa);
}

static double drive_scale(const rb_force *f, const rb_data *d, double t)
{
    if (f->drive.kind == RB_DRIVE_NONE) return 1.0;
    double u, ud, udd;
    rb_drive_eval(&f->drive, d, t, &u, &ud, &udd);
    return u;
}

/* A TSDA's tension (N, > 0 pulls P_i towards P_j) at the kinematics in d, its points and the
 * unit vector n from P_i to P_j. */
static double tsda_tension(const rb_model *m, const rb_data *d, const rb_force *f, double t,
                           double *Pi, double *Pj, double *n)
{
    double rate;
    double l = tsda_geo(m, d, f, t, Pi, Pj, n, &rate);
    double x = l - f->length0, F = f->k * x + f->c * rate, g;
    if (f->spring_law >= 0)
        rb_law_eval_gaps(&m->law[f->spring_law], x, d->gaps_closed, &g, NULL), F += g;
    if (f->damper_law >= 0)
        rb_law_eval_gaps(&m->law[f->damper_law], rate, d->gaps_closed, &g, NULL), F += g;
    F -= f->actuator * drive_scale(f, d, t);
    /* Coulomb friction resisting the length's rate (not scaled by the drive) */
    if (f->friction != 0.0) F += f->friction * tanh(rate / f->friction_speed);
    return F;
}

int rb_force_tsda(const rb_model *m, const rb_data *d, int k, double t, double *force_i)
{
    if (k < 0 || k >= m->nforce || m->force[k].type != RB_FORCE_TSDA) return -1;
    double Pi[3], Pj[3], n[3];
    double F = tsda_tension(m, d, &m->force[k], t, Pi, Pj, n);
    v3_scale(force_i, n, F);
    return 0;
}

void rb_forces_applied(const rb_model *m, rb_data *d, double t)
{
    for (int k = 0; k < m->nbody; k++) {
        double *F = d->frc + 3 * k;
        v3_scale(F, m->gravity, m->body[k].mass);
        v3_zero(d->trq + 3 * k);
    }
    v3_zero(d->frc + 3 * m->nbody);
    v3_zero(d->trq + 3 * m->nbody);

    for (int k = 0; k < m->nforce; k++) {
        const rb_force *f = &m->force[k];
        switch (f->type) {
        case RB_FORCE_TSDA: {
            double Pi[3], Pj[3], n[3];
            double F = tsda_tension(m, d, f, t, Pi, Pj, n);
            /* tension F pulls i towards j */
            double fi[3], fj[3];
            v3_scale(fi, n, F);
            v3_scale(fj, n, -F);
            rb_apply_force(m, d, f->bi, Pi, fi);
            rb_apply_force(m, d, f->bj, Pj, fj);
            break;
        }
        case RB_FORCE_RSDA: {
            double w[3], rate;
            double th = rsda_geo(m, d, f, w, &rate);
            double x = th - f->angle0, T = f->k * x + f->c * rate, g;
            if (f->spring_law >= 0)
                rb_law_eval_gaps(&m->law[f->spring_law], x, d->gaps_closed, &g, NULL), T += g;
            if (f->damper_law >= 0)
                rb_law_eval_gaps(&m->law[f->damper_law], rate, d->gaps_closed, &g, NULL), T += g;
            double us = drive_scale(f, d, t);
            T -= f->actuator * us;
            if (f->friction != 0.0) T += f->friction * us * tanh(rate / f->friction_speed);
            double ni[3], nj[3];
            v3_scale(ni, w, T);
            v3_scale(nj, w, -T);
            rb_apply_torque(m, d, f->bi, ni);
            rb_apply_torque(m, d, f->bj, nj);
            break;
        }
        case RB_FORCE_TIRE: {
            int kb = rb_kin(m, f->bi);
            double C[3], arm[3], vC[3], a[3];
            rb_point(m, d, f->bi, f->si, C, arm, vC);
            m3_mulv(a, d->R + 9 * kb, f->ai);
            rb_tire_out *o = &d->tire[f->tire_index];
            if (f->tire_state >= 0)
                rb_tire_eval_relaxed(&f->tire, &m->road, C, a, vC, d->omega + 3 * kb,
                                     d->xs + f->tire_state, d->xs_dot + f->tire_state, o);
            else
                rb_tire_eval(&f->tire, &m->road, C, a, vC, d->omega + 3 * kb, o);
            rb_apply_force(m, d, f->bi, C, o->force);
            rb_apply_torque(m, d, f->bi, o->moment);
            break;
        }
        case RB_FORCE_POINT: {
            double s = drive_scale(f, d, t), X[3], F[3], T[3];
            int kb = rb_kin(m, f->bi);
            rb_point(m, d, f->bi, f->si, X, NULL, NULL);
            if (f->body_frame) {
                m3_mulv(F, d->R + 9 * kb, f->force);
                m3_mulv(T, d->R + 9 * kb, f->torque);
            } else {
                v3_copy(F, f->force);
                v3_copy(T, f->torque);
            }
            v3_scale(F, F, s);
            v3_scale(T, T, s);
            rb_apply_force(m, d, f->bi, X, F);
            rb_apply_torque(m, d, f->bi, T);
            break;
        }
        }
    }
}

double rb_force_energy(const rb_model *m, const rb_data *d, const rb_force *f, double t)
{
    double x, rate, e = 0.0;
    if (f->type == RB_FORCE_TSDA) {
        double Pi[3], Pj[3], n[3];
        x = tsda_geo(m, d, f, t, Pi, Pj, n, &rate) - f->length0;
    } else if (f->type == RB_FORCE_RSDA) {
        double w[3];
        x = rsda_geo(m, d, f, w, &rate) - f->angle0;
    } else {
        return 0.0;
    }
    e = 0.5 * f->k * x * x;
    if (f->spring_law >= 0) e += rb_law_energy(&m->law[f->spring_law], x);
    return e;
}

double rb_tire_latent_root(const rb_model *m, const rb_data *d)
{
    double root = 0.0;
    for (int i = 0; i < m->nforce; i++) {
        const rb_force *f = &m->force[i];
        if (f->type != RB_FORCE_TIRE || f->bi < 0) continue;
        const rb_tire_out *o = &d->tire[f->tire_index];
        if (o->contact && o->adhesion >= 0.5) continue; /* the running estimate sees it */
        const rb_tire_params *p = &f->tire;
        const rb_body *b = &m->body[f->bi];
        double Ja[3], a[3], C[3], vC[3];
        m3_mulv(Ja, b->inertia, f->ai);
        double Ia = v3_dot(f->ai, Ja);
        if (!(Ia > 0.0)) continue;
        m3_mulv(a, d->R + 9 * f->bi, f->ai);
        rb_point(m, d, f->bi, f->si, C, NULL, vC);
        double va = v3_dot(vC, a), Omega = v3_dot(d->omega + 3 * f->bi, a);
        double vp = sqrt(fmax(0.0, v3_dot(vC, vC) - va * va));
        double eps = p->v_eps > 0.0 ? p->v_eps : RB_TIRE_VEPS_DEFAULT;
        double Vm = fmax(fmax(vp, p->R1 * fabs(Omega)), eps);
        double r = p->Cs * p->R1 * p->R1 / (Ia * Vm);
        if (p->relax > 0.0) {
            /* the spin on the contact spring Cs/sigma with its damper (rb_tire.h): the fast
             * root of (I/R^2) s^2 + c s + k is below c R^2 / I + sqrt(k R^2 / I), and the
             * deflection relaxes at V_l / sigma */
            double tau0 = p->relax_damping > 0.0 ? p->relax_damping : RB_TIRE_RELAX_DAMPING_DEFAULT;
            double k = p->Cs * p->R1 * p->R1 / (Ia * p->relax);
            r = k * tau0 + sqrt(k) + Vm / p->relax + 1.0 / RB_TIRE_RR_LAG;
        }
        if (r > root) root = r;
    }
    return root;
}
