/* tire.c: toroidal tire on a rigid road: contact geometry, radial force, Gim-style slips and the
 * UA (brush, comprehensive slip) and Fiala force laws (tech-reference c.2-c.5; conventions and
 * equations in rb_tire.h). No allocation, no state: steady-state slips (no relaxation).
 */
#include "rb_tire.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rb_math.h"

/* Fixed-point iteration for the road point under the carcass centre: stop when C_r moves less
 * than GEOM_TOL (m) horizontally. The contraction factor is about (R1 - R2) times the road
 * curvature along the heading (0.48 on the paper's bumps: at most ~26 iterations), so 40 are
 * ample; an early stop changes the result by less than GEOM_TOL, so it stays continuous. */
#define GEOM_TOL  1e-10
#define GEOM_ITER 40

void rb_tire_params_paper(rb_tire_params *p, double wheel_mass)
{
    *p = (rb_tire_params){.model = RB_TIRE_UA,
                          .R1 = 0.293,
                          .R2 = 0.051,
                          .Kz = 2.0e5,
                          .zeta_z = 0.078,
                          .Cs = 5.0e5,
                          .Calpha = 1.5e5,
                          .Cgamma = 3.0e4,
                          .fr = 0.01,
                          .U0 = 1.0,
                          .U1 = 0.8,
                          .width = 0.175,
                          .mass = wheel_mass,
                          .v_eps = RB_TIRE_VEPS_DEFAULT};
}

static int fail(char *msg, size_t n, const char *what, double got)
{
    if (msg && n) snprintf(msg, n, "%s (got %.17g)", what, got);
    return -1;
}

int rb_tire_check(const rb_tire_params *p, char *msg, size_t n)
{
    if (p->model != RB_TIRE_UA && p->model != RB_TIRE_FIALA && p->model != RB_TIRE_MF61)
        return fail(msg, n, "tire model unknown", p->model);
    if (p->model == RB_TIRE_MF61 && rb_tire_mf_check(&p->mf, msg, n)) return -1;
    if (!(p->cz >= 0.0) || !isfinite(p->cz))
        return fail(msg, n, "tire damping must be >= 0", p->cz);
    if (!(p->R1 > 0.0) || !isfinite(p->R1)) return fail(msg, n, "tire R1 must be > 0", p->R1);
    if (!(p->R2 > 0.0 && p->R2 < p->R1)) return fail(msg, n, "tire R2 must be in (0, R1)", p->R2);
    if (!(p->Kz > 0.0) || !isfinite(p->Kz)) return fail(msg, n, "tire Kz must be > 0", p->Kz);
    if (!(p->zeta_z >= 0.0) || !isfinite(p->zeta_z))
        return fail(msg, n, "tire zeta_z must be >= 0", p->zeta_z);
    if (!(p->mass >= 0.0) || !isfinite(p->mass))
        return fail(msg, n, "tire wheel mass must be >= 0", p->mass);
    if (p->zeta_z > 0.0 && !(p->mass > 0.0))
        return fail(msg, n, "tire wheel mass must be > 0 when zeta_z > 0", p->mass);
    if (!(p->Cs > 0.0) || !isfinite(p->Cs)) return fail(msg, n, "tire Cs must be > 0", p->Cs);
    if (!(p->Calpha > 0.0) || !isfinite(p->Calpha))
        return fail(msg, n, "tire Calpha must be > 0", p->Calpha);
    if (!(p->Cgamma >= 0.0) || !isfinite(p->Cgamma))
        return fail(msg, n, "tire Cgamma must be >= 0", p->Cgamma);
    if (!(p->fr >= 0.0) || !isfinite(p->fr)) return fail(msg, n, "tire fr must be >= 0", p->fr);
    if (!(p->U0 > 0.0) || !isfinite(p->U0)) return fail(msg, n, "tire U0 must be > 0", p->U0);
    if (!(p->U1 > 0.0) || !isfinite(p->U1)) return fail(msg, n, "tire U1 must be > 0", p->U1);
    if (!(p->width >= 0.0) || !isfinite(p->width))
        return fail(msg, n, "tire width must be >= 0", p->width);
    if (p->model == RB_TIRE_FIALA && !(p->width > 0.0))
        return fail(msg, n, "Fiala tire width must be > 0", p->width);
    if (!isfinite(p->v_eps)) return fail(msg, n, "tire v_eps must be finite", p->v_eps);
    if (!(p->relax >= 0.0) || !isfinite(p->relax))
        return fail(msg, n, "tire relaxation_length must be >= 0", p->relax);
    if (!(p->relax_damping >= 0.0) || !isfinite(p->relax_damping))
        return fail(msg, n, "tire relaxation_damping must be >= 0", p->relax_damping);
    if (!(p->rr_length >= 0.0) || !isfinite(p->rr_length))
        return fail(msg, n, "tire rolling_resistance_length must be >= 0", p->rr_length);
    return 0;
}

double rb_tire_damping(const rb_tire_params *p)
{
    if (p->cz > 0.0) return p->cz;
    return p->mass > 0.0 ? 2.0 * p->zeta_z * sqrt(p->mass * p->Kz) : 0.0;
}

double rb_tire_friction(const rb_tire_params *p, double mu_scale, double Ss, double Sa)
{
    double S = fmin(1.0, rb_hypot(Ss, Sa));
    return mu_scale * (p->U0 + (p->U1 - p->U0) * S);
}

static double sign_of(double v)
{
    return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
}

/* UA / Gim-style brush model (rb_tire.h). theta = 1 - lambda is the normalised deflection at
 * the trailing edge of the adhesion region; 1 - 3 lambda^2 + 2 lambda^3 = theta^2 (3 - 2 theta)
 * is written in theta to avoid cancellation at small slip. */
static void ua_forces(const rb_tire_params *p, double Fz, double mu, double Ss, double Sa,
                      double gamma, double l, double *Fx, double *Fy, double *Mz)
{
    double qx = p->Cs * Ss, qy = p->Calpha * Sa + p->Cgamma * gamma; /* adhesion stiffness terms */
    double muFz = mu * Fz;
    double theta = fmin(1.0, rb_hypot(qx, qy) / (3.0 * muFz));
    double lam = 1.0 - theta, lam2 = lam * lam, lam3 = lam2 * lam;
    double Fs = muFz * theta * theta * (3.0 - 2.0 * theta);
    double dy = Sa + (p->Calpha > 0.0 ? p->Cgamma * gamma / p->Calpha : 0.0);
    double dn = rb_hypot(Ss, dy);
    double ux = dn > 0.0 ? Ss / dn : 0.0, uy = dn > 0.0 ? dy / dn : 0.0;
    *Fx = qx * lam2 + Fs * ux;
    *Fy = -(qy * lam2 + Fs * uy);
    *Mz = -0.5 * l *
          (p->Calpha * Sa * (lam2 - (4.0 / 3.0) * lam3) - 3.0 * muFz * uy * lam2 * theta * theta);
}

/* Fiala (Adams / Chrono ChFialaTire), U = mu from the comprehensive slip. */
static void fiala_forces(const rb_tire_params *p, double Fz, double mu, double kappa, double tana,
                         double *Fx, double *Fy, double *Mz)
{
    double UFz = mu * Fz;
    double kc = UFz / (2.0 * p->Cs);
    if (fabs(kappa) < kc)
        *Fx = p->Cs * kappa;
    else
        *Fx = sign_of(kappa) * (UFz - UFz * UFz / (4.0 * fabs(kappa) * p->Cs));
    double H = 1.0 - p->Calpha * fabs(tana) / (3.0 * UFz);
    if (H > 0.0) {
        double H3 = H * H * H;
        *Fy = -UFz * (1.0 - H3) * sign_of(tana);
        *Mz = UFz * p->width * (1.0 - H) * H3 * sign_of(tana);
    } else {
        *Fy = -UFz * sign_of(tana);
        *Mz = 0.0;
    }
}

/* The Magic Formula on the side the tire is mounted (rb_tire_params.mf_mirror). */
static void mf_eval_side(const rb_tire_params *p, double Fz, double Ss, double Sa, double gamma,
                         double Vx, double mu_scale, rb_tire_mf_out *o)
{
    double sg = p->mf_mirror ? -1.0 : 1.0;
    rb_tire_mf_eval(&p->mf, Fz, Ss, sg * Sa, sg * gamma, Vx, mu_scale, o);
    if (p->mf_mirror) o->Fy = -o->Fy, o->Fy0 = -o->Fy0, o->Mz = -o->Mz, o->Mx = -o->Mx;
}

void rb_tire_slip_forces(const rb_tire_params *p, double Fz, double mu_scale, double Ss, double Sa,
                         double gamma, double l, double *Fx, double *Fy, double *Mz)
{
    double fx = 0.0, fy = 0.0, mz = 0.0;
    double mu = rb_tire_friction(p, mu_scale, Ss, Sa);
    if (p->model == RB_TIRE_MF61) {
        rb_tire_mf_out o;
        mf_eval_side(p, Fz, Ss, Sa, gamma, 0.0, mu_scale, &o);
        fx = o.Fx, fy = o.Fy, mz = o.Mz;
    } else if (Fz > 0.0 && mu > 0.0) {
        if (p->model == RB_TIRE_FIALA)
            fiala_forces(p, Fz, mu, Ss, Sa, &fx, &fy, &mz);
        else
            ua_forces(p, Fz, mu, Ss, Sa, gamma, l, &fx, &fy, &mz);
    }
    if (Fx) *Fx = fx;
    if (Fy) *Fy = fy;
    if (Mz) *Mz = mz;
}

static void road_normal(const rb_road *road, double x, double y, double *z, double *n, double *mu)
{
    double zx, zy;
    *mu = rb_road_surface(road, x, y, z, &zx, &zy);
    v3_set(n, -zx, -zy, 1.0);
    v3_normalize(n);
}

/* Unit direction in the wheel plane towards the road, unit(-n + (n.a) a); 0 when a || n. */
static int towards_road(const double *n, const double *a, double *wd)
{
    v3_scale(wd, n, -1.0);
    v3_axpy(wd, v3_dot(n, a), a);
    return v3_normalize(wd) > 1e-9;
}

int rb_tire_eval(const rb_tire_params *p, const rb_road *road, const double C[3], const double a[3],
                 const double vC[3], const double w[3], rb_tire_out *out)
{
    const double x[RB_TIRE_NSTATE] = {0.0, 0.0, 0.0};
    double xd[RB_TIRE_NSTATE];
    return rb_tire_eval_relaxed(p, road, C, a, vC, w, x, xd, out);
}

int rb_tire_eval_relaxed(const rb_tire_params *p, const rb_road *road, const double C[3],
                         const double a[3], const double vC[3], const double w[3],
                         const double x[RB_TIRE_NSTATE], double x_dot[RB_TIRE_NSTATE],
                         rb_tire_out *out)
{
    memset(out, 0, sizeof *out);
    const double sigma = p->relax, *u = x;
    const int mf = p->model == RB_TIRE_MF61;
    double *u_dot = x_dot;
    double eps0 = p->v_eps > 0.0 ? p->v_eps : RB_TIRE_VEPS_DEFAULT;
    double sx = sigma, sy = sigma;          /* relaxation lengths of u_x, u_y */
    if (sigma > 0.0 && mf) sx = sy = sigma; /* airborne: relax on sigma (min at Fz0, loader) */
    if (sigma > 0.0) {                      /* airborne until shown otherwise: the states relax */
        double vn = fmax(v3_norm(vC), eps0);
        u_dot[0] = -(vn / sx) * u[0], u_dot[1] = -(vn / sy) * u[1];
        x_dot[2] = -x[2] / RB_TIRE_RR_LAG;
    } else {
        x_dot[0] = x_dot[1] = x_dot[2] = 0.0;
    }

    /* c.2 contact geometry: X0 = road point below C_r, with C_r depending on n(X0). */
    double n[3], wd[3], Cr[3], X0[3], zr, mu_road = 1.0;
    double px = C[0], py = C[1];
    for (int it = 0;; it++) {
        road_normal(road, px, py, &zr, n, &mu_road);
        if (!towards_road(n, a, wd)) return 0;
        v3_copy(Cr, C);
        v3_axpy(Cr, p->R1 - p->R2, wd);
        double moved = fabs(Cr[0] - px) + fabs(Cr[1] - py);
        if (!(moved > GEOM_TOL) || it + 1 >= GEOM_ITER) break;
        px = Cr[0], py = Cr[1];
    }
    v3_set(X0, px, py, zr);
    double d[3];
    v3_sub(d, Cr, X0);
    double h = v3_dot(n, d), delta = p->R2 - h;
    if (!(delta > 0.0)) return 0;

    double Xc[3], r[3], xc[3], yc[3];
    v3_copy(Xc, Cr);
    v3_axpy(Xc, -h, n);
    v3_sub(r, Xc, C);
    v3_cross(xc, a, n);
    v3_normalize(xc); /* |a x n| > 0: towards_road succeeded */
    v3_cross(yc, n, xc);
    double na = v3_dot(n, a);
    double gamma = asin(na > 1.0 ? 1.0 : (na < -1.0 ? -1.0 : na));

    /* Normal force from the deflection and the contact point's normal velocity. */
    double vP[3];
    v3_cross(vP, w, r);
    v3_add(vP, vP, vC);
    double delta_dot = -v3_dot(n, vP);
    double Fz = fmax(0.0, p->Kz * delta + rb_tire_damping(p) * delta_dot);
    double dl = fmin(delta, p->R1);
    double l = 2.0 * sqrt(fmax(0.0, 2.0 * p->R1 * dl - dl * dl));

    /* c.3 slips, bounded by max(|V_x|, |V_r|, v_eps). */
    double eps = p->v_eps > 0.0 ? p->v_eps : RB_TIRE_VEPS_DEFAULT;
    double Omega = v3_dot(w, a);
    double Vx = v3_dot(xc, vC), Vr = (p->R1 - delta / 3.0) * Omega, Vsy = v3_dot(yc, vP);
    double Vm = fmax(fmax(fabs(Vx), fabs(Vr)), eps);
    double Ss = (Vr - Vx) / Vm, Sa = Vsy / Vm, rr = tanh(Omega * p->R1 / eps);
    if (sigma > 0.0) {
        if (mf) rb_tire_mf_relax(&p->mf, Fz, gamma, &sx, &sy);
        double Vl = fmax(fabs(Vx), fabs(Vr)), Vly = fmax(Vl, fabs(Vsy));
        double tau0 = p->relax_damping > 0.0 ? p->relax_damping : RB_TIRE_RELAX_DAMPING_DEFAULT;
        double taux = tau0 * fmax(0.0, 1.0 - fabs(Vx) * 2.0 * tau0 / sx);
        double tauy = tau0 * fmax(0.0, 1.0 - fabs(Vx) * 2.0 * tau0 / sy);
        u_dot[0] = (Vr - Vx) - (Vl / sx) * u[0];
        u_dot[1] = Vsy - (Vly / sy) * u[1];
        Ss = (u[0] + taux * u_dot[0]) / sx;
        Sa = (u[1] + tauy * u_dot[1]) / sy;
        double Vo = Omega * p->R1,
               lr0 = p->rr_length > 0.0 ? p->rr_length : RB_TIRE_RR_LENGTH_DEFAULT;
        double lr = fmax(lr0, fabs(Vo) * RB_TIRE_RR_LAG);
        x_dot[2] = (Vo - fabs(Vo) * x[2]) / lr;
        rr = fmax(-1.0, fmin(1.0, x[2]));
    }

    /* c.4 / c.5 forces; rolling resistance with a smooth sign of the rolling speed. */
    double mu_scale = (road->mu_scale == 0.0 ? 1.0 : road->mu_scale) * mu_road;
    double Fx, Fy, Mz, Mx = 0.0, My, adhesion = -1.0;
    double Rl = v3_norm(r);
    if (mf) {
        rb_tire_mf_out o;
        mf_eval_side(p, Fz, Ss, Sa, gamma, Vx, mu_scale, &o);
        Fx = o.Fx, Fy = o.Fy, Mz = o.Mz, Mx = o.Mx;
        My = -o.My * rr;
        double ux = o.mux > 0.0 ? Fx / (o.mux * Fz) : 0.0,
               uy = o.muy > 0.0 ? Fy / (o.muy * Fz) : 0.0;
        adhesion = Fz > 0.0 ? 1.0 - fmin(1.0, hypot(ux, uy)) : 0.0;
    } else {
        rb_tire_slip_forces(p, Fz, mu_scale, Ss, Sa, gamma, l, &Fx, &Fy, &Mz);
        My = -p->fr * Fz * Rl * rr;
    }

    double F[3], M[3];
    v3_scale(F, xc, Fx);
    v3_axpy(F, Fy, yc);
    v3_axpy(F, Fz, n);
    v3_cross(M, r, F);
    v3_axpy(M, Mz, n);
    v3_axpy(M, My, a);
    if (Mx != 0.0) v3_axpy(M, Mx, xc);

    out->contact = 1;
    out->Fz = Fz, out->Fx = Fx, out->Fy = Fy, out->Mz = Mz, out->My = My, out->Mx = Mx;
    out->slip_ratio = Ss;
    out->slip_angle = sigma > 0.0 ? atan(Sa) : atan(Vsy / fmax(fabs(Vx), eps));
    out->camber = gamma;
    out->deflection = delta;
    out->patch_length = l;
    if (adhesion >= 0.0) {
        out->adhesion = adhesion;
    } else {
        double mu = rb_tire_friction(p, mu_scale, Ss, Sa);
        double q = rb_hypot(p->Cs * Ss, p->Calpha * Sa + p->Cgamma * gamma);
        out->adhesion = Fz > 0.0 && mu > 0.0 ? 1.0 - fmin(1.0, q / (3.0 * mu * Fz)) : 0.0;
    }
    v3_copy(out->point, Xc);
    v3_copy(out->normal, n);
    v3_copy(out->heading, xc);
    v3_copy(out->force, F);
    v3_copy(out->moment, M);
    return 1;
}
