/* joint.c: ideal joints as kinematic constraints (tech-reference a.4), in world form.
 *
 * Every row is written over v = [rdot_i, w_i, rdot_j, w_j] with w the world angular velocity
 * (the solver maps w to the body-frame w' of the state: w = A w', wdot = A w'dot exactly).
 * For a row: Phi_dot = J v + Phi_t and Phi_ddot = J vdot - gamma.
 *
 * Building blocks, with d = P_j - P_i, arms s = P - r (world), and P_i possibly driven along a
 * body-i direction e' (a rack): s'_i(t) = s'_i0 + u(t) e', so v_Pi gains wv = A_i e' udot and
 * a_Pi gains wa = 2 w_i x (A_i e' udot) + A_i e' uddot (the rheonomic terms of a.4):
 *   point row   Phi = c . d         (c a fixed world direction; spherical)
 *   dot-1       Phi = a_i . a_j     (a_i may rotate in body i with a driven angle)
 *   dot-2       Phi = a_i . d
 *   distance    Phi = (d.d - l(t)^2) / (2 l0)   (scaled to metres for Baumgarte)
 * Standard joints (Nikravesh): revolute = spherical + dot-1(h_i, s_j) + dot-1(k_i, s_j);
 * cylindrical = dot-1 x2 + dot-2(h_i, d) + dot-2(k_i, d); translational = cylindrical +
 * dot-1(h_i, k_j). A driven angle adds dot-1(g(t), h_j), g = -sin(u) h_i + cos(u) k_i.
 */
#include "rb_internal.h"
#include "rb_math.h"

int rb_joint_row_count(const rb_joint *j)
{
    int n = 0;
    switch (j->type) {
    case RB_JOINT_SPHERICAL:
        n = 3;
        break;
    case RB_JOINT_CYLINDRICAL:
        n = 4;
        break;
    case RB_JOINT_REVOLUTE:
        n = 5;
        break;
    case RB_JOINT_TRANSLATIONAL:
        n = 5;
        break;
    case RB_JOINT_DISTANCE:
        n = 1;
        break;
    }
    if (j->drive.kind != RB_DRIVE_NONE && j->drive_target == RB_DRIVE_ANGLE) n += 1;
    return n;
}

void rb_joint_points(const rb_model *m, const rb_data *d, const rb_joint *j, double t, double *Pi,
                     double *Pj, double *si, double *sj, double *wv, double *wa)
{
    int ki = rb_kin(m, j->bi), kj = rb_kin(m, j->bj);
    const double *Ai = d->R + 9 * ki, *Aj = d->R + 9 * kj;
    double sbi[3];
    v3_copy(sbi, j->si);
    v3_zero(wv);
    v3_zero(wa);
    if (j->drive.kind != RB_DRIVE_NONE && j->drive_target == RB_DRIVE_POINT) {
        double u, ud, udd, e[3];
        rb_drive_eval(&j->drive, d, t, &u, &ud, &udd);
        v3_axpy(sbi, u, j->drive_dir);
        m3_mulv(e, Ai, j->drive_dir);
        v3_scale(wv, e, ud);
        v3_cross(wa, d->omega + 3 * ki, wv);
        v3_scale(wa, wa, 2.0);
        v3_axpy(wa, udd, e);
    }
    m3_mulv(si, Ai, sbi);
    m3_mulv(sj, Aj, j->sj);
    v3_add(Pi, d->pos + 3 * ki, si);
    v3_add(Pj, d->pos + 3 * kj, sj);
}

/* Shared geometry of one joint at the current kinematics. */
typedef struct jgeo {
    double si[3], sj[3];   /* arms */
    double d[3], dd[3];    /* P_j - P_i and its full rate */
    double bd[3];          /* the part of d_ddot without vdot */
    double wv[3];          /* driven-point velocity extra */
    const double *wi, *wj; /* world angular velocities */
    const double *Ai, *Aj;
} jgeo;

static void geo(const rb_model *m, const rb_data *d, const rb_joint *j, double t, jgeo *g)
{
    int ki = rb_kin(m, j->bi), kj = rb_kin(m, j->bj);
    double Pi[3], Pj[3], wa[3], t1[3], t2[3];
    rb_joint_points(m, d, j, t, Pi, Pj, g->si, g->sj, g->wv, wa);
    g->wi = d->omega + 3 * ki;
    g->wj = d->omega + 3 * kj;
    g->Ai = d->R + 9 * ki;
    g->Aj = d->R + 9 * kj;
    v3_sub(g->d, Pj, Pi);
    /* dd = v_Pj - v_Pi */
    double vi[3], vj[3];
    v3_cross(vi, g->wi, g->si);
    v3_add(vi, vi, d->vel + 3 * ki);
    v3_add(vi, vi, g->wv);
    v3_cross(vj, g->wj, g->sj);
    v3_add(vj, vj, d->vel + 3 * kj);
    v3_sub(g->dd, vj, vi);
    /* bd = w_j x (w_j x s_j) - w_i x (w_i x s_i) - wa */
    v3_cross(t1, g->wj, g->sj);
    v3_cross(t1, g->wj, t1);
    v3_cross(t2, g->wi, g->si);
    v3_cross(t2, g->wi, t2);
    v3_sub(g->bd, t1, t2);
    v3_sub(g->bd, g->bd, wa);
}

/* Row of c . d for a fixed world direction c. */
static void row_point(const jgeo *g, const double *c, rb_row *r)
{
    double t[3];
    r->phi = v3_dot(c, g->d);
    r->phit = -v3_dot(c, g->wv);
    r->gamma = -v3_dot(c, g->bd);
    v3_scale(r->J, c, -1.0);
    v3_cross(t, g->si, c);
    v3_scale(r->J + 3, t, -1.0);
    v3_copy(r->J + 6, c);
    v3_cross(r->J + 9, g->sj, c);
}

/* The three point rows of a spherical joint, c = e_x, e_y, e_z: row_point with the products
 * by the unit directions written out (the same values, signs of zeros aside). */
static void rows_spherical(const jgeo *g, rb_row *r)
{
    const double *si = g->si, *sj = g->sj;
    for (int k = 0; k < 3; k++) {
        rb_row *q = r + k;
        q->phi = g->d[k];
        q->phit = -g->wv[k];
        q->gamma = -g->bd[k];
        memset(q->J, 0, sizeof q->J);
        q->J[k] = -1.0;
        q->J[6 + k] = 1.0;
    }
    /* -(s_i x e_k) and s_j x e_k: (s x e_x) = (0, s_z, -s_y), (s x e_y) = (-s_z, 0, s_x),
     * (s x e_z) = (s_y, -s_x, 0) */
    r[0].J[4] = -si[2], r[0].J[5] = si[1], r[0].J[10] = sj[2], r[0].J[11] = -sj[1];
    r[1].J[3] = si[2], r[1].J[5] = -si[0], r[1].J[9] = -sj[2], r[1].J[11] = sj[0];
    r[2].J[3] = -si[1], r[2].J[4] = si[0], r[2].J[9] = sj[1], r[2].J[10] = -sj[0];
}

/* dot-1: a_i . a_j, with a_i's explicit rate ai_t and acceleration ai_tt (world; 0 if fixed). */
static void row_dot1(const jgeo *g, const double *ai, const double *aj, const double *ai_t,
                     const double *ai_tt, rb_row *r)
{
    double c[3], wai[3], waj[3], t1[3], t2[3];
    r->phi = v3_dot(ai, aj);
    r->phit = v3_dot(ai_t, aj);
    v3_zero(r->J);
    v3_cross(c, ai, aj);
    v3_copy(r->J + 3, c);
    v3_zero(r->J + 6);
    v3_scale(r->J + 9, c, -1.0);
    v3_cross(wai, g->wi, ai);
    v3_cross(waj, g->wj, aj);
    v3_cross(t1, g->wi, wai); /* w_i x (w_i x a_i) */
    v3_cross(t2, g->wj, waj);
    double acc = v3_dot(t1, aj) + v3_dot(ai, t2);
    double ri[3];
    v3_add(ri, wai, ai_t);
    acc += 2.0 * v3_dot(ri, waj);
    v3_cross(t1, g->wi, ai_t);
    acc += 2.0 * v3_dot(t1, aj) + v3_dot(ai_tt, aj);
    r->gamma = -acc;
}

/* dot-2: a_i . d with a_i fixed in body i. */
static void row_dot2(const jgeo *g, const double *ai, rb_row *r)
{
    double t[3], wai[3];
    r->phi = v3_dot(ai, g->d);
    r->phit = -v3_dot(ai, g->wv);
    v3_scale(r->J, ai, -1.0);
    v3_add(t, g->d, g->si);
    v3_cross(r->J + 3, ai, t);
    v3_copy(r->J + 6, ai);
    v3_cross(r->J + 9, g->sj, ai);
    v3_cross(wai, g->wi, ai);
    v3_cross(t, g->wi, wai);
    double acc = v3_dot(t, g->d) + 2.0 * v3_dot(wai, g->dd) + v3_dot(ai, g->bd);
    r->gamma = -acc;
}

int rb_joint_rows(const rb_model *m, const rb_data *d, const rb_joint *j, double t, rb_row *rows)
{
    jgeo g;
    geo(m, d, j, t, &g);
    /* only the world axes the joint's rows use (a spherical joint uses none) */
    const int drive_angle = j->drive.kind != RB_DRIVE_NONE && j->drive_target == RB_DRIVE_ANGLE &&
                            j->type != RB_JOINT_DISTANCE;
    const int axes = j->type != RB_JOINT_SPHERICAL && j->type != RB_JOINT_DISTANCE;
    double hi[3], ki[3], aj[3], hj[3], kj[3], zero[3] = {0, 0, 0};
    if (axes || drive_angle) {
        m3_mulv(hi, g.Ai, j->hi);
        m3_mulv(ki, g.Ai, j->ki);
    }
    if (axes) m3_mulv(aj, g.Aj, j->aj);
    if (drive_angle) m3_mulv(hj, g.Aj, j->hj);
    if (j->type == RB_JOINT_TRANSLATIONAL) m3_mulv(kj, g.Aj, j->kj);
    int n = 0;
    switch (j->type) {
    case RB_JOINT_SPHERICAL:
    case RB_JOINT_REVOLUTE: {
        rows_spherical(&g, rows);
        n = 3;
        if (j->type == RB_JOINT_REVOLUTE) {
            row_dot1(&g, hi, aj, zero, zero, &rows[n++]);
            row_dot1(&g, ki, aj, zero, zero, &rows[n++]);
        }
        break;
    }
    case RB_JOINT_CYLINDRICAL:
    case RB_JOINT_TRANSLATIONAL:
        row_dot1(&g, hi, aj, zero, zero, &rows[n++]);
        row_dot1(&g, ki, aj, zero, zero, &rows[n++]);
        row_dot2(&g, hi, &rows[n++]);
        row_dot2(&g, ki, &rows[n++]);
        if (j->type == RB_JOINT_TRANSLATIONAL) row_dot1(&g, hi, kj, zero, zero, &rows[n++]);
        break;
    case RB_JOINT_DISTANCE: {
        double l = j->length, ld = 0, ldd = 0;
        if (j->drive.kind != RB_DRIVE_NONE && j->drive_target == RB_DRIVE_LENGTH) {
            double u;
            rb_drive_eval(&j->drive, d, t, &u, &ld, &ldd);
            l += u;
        }
        double ls = j->length > 1e-3 ? j->length : 1e-3;
        double c[3];
        rb_row *r = &rows[n++];
        v3_scale(c, g.d, 1.0 / ls);
        row_point(&g, c, r); /* J, phit (d . -wv)/ls, gamma -(d . bd)/ls */
        r->phi = (v3_dot(g.d, g.d) - l * l) / (2.0 * ls);
        r->phit -= l * ld / ls;
        r->gamma -= (v3_dot(g.dd, g.dd) - ld * ld - l * ldd) / ls;
        break;
    }
    }
    if (drive_angle) {
        double u, ud, udd;
        rb_drive_eval(&j->drive, d, t, &u, &ud, &udd);
        double c = cos(u), s = sin(u), gb[3], gt[3], gtt[3], w[3];
        /* g' = -s h' + c k'; dg'/du = -c h' - s k'; d2g'/du2 = s h' - c k' = -g' */
        for (int k = 0; k < 3; k++) {
            gb[k] = -s * hi[k] + c * ki[k];
            w[k] = -c * hi[k] - s * ki[k];
        }
        v3_scale(gt, w, ud);
        v3_scale(gtt, w, udd);
        v3_axpy(gtt, -ud * ud, gb);
        row_dot1(&g, gb, hj, gt, gtt, &rows[n++]);
    }
    return n;
}
