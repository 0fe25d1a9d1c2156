/* mjcf_car.c: the paper car as MuJoCo MJCF (mjcf_car.h; assumptions MJ1.. of docs/performance.md
 * "MuJoCo on an MJCF model of the car"). */
#include "mjcf_car.h"

#include <math.h>
#include <stdarg.h>
#include <string.h>

#define MAXB  32
#define MAXJ  8
#define MAXS  4
#define MAXEQ 16
#define MAXT  4

typedef struct wjoint {
    char name[RB_NAME_MAX + 16];
    int type; /* 0 hinge, 1 slide, 2 ball */
    double pos[3], axis[3];
    double k, c, ref;
} wjoint;

typedef struct wsite {
    char name[RB_NAME_MAX + 16];
    double pos[3];
} wsite;

typedef struct wbody {
    char name[RB_NAME_MAX];
    int rb;            /* rtbush body, -1: the rack */
    int parent;        /* index in the writer's list, -1: world */
    double r[3], q[4]; /* world pose */
    double mass, inertia[9];
    int free;
    int nj, ns;
    wjoint j[MAXJ];
    wsite s[MAXS];
    double wheel_axis[3]; /* a wheel: the tire's spin axis (body frame), else 0 */
    double wheel_r;
} wbody;

typedef struct weq {
    int type; /* 0 connect, 1 tendon, 2 joint */
    char name[RB_NAME_MAX + 16], a[RB_NAME_MAX + 16], b[RB_NAME_MAX + 16];
    double anchor[3];
} weq;

typedef struct wtendon {
    char name[RB_NAME_MAX + 16], s1[RB_NAME_MAX + 16], s2[RB_NAME_MAX + 16];
    double k, c, L0; /* L0 < 0: no spring length */
} wtendon;

typedef struct writer {
    const rb_model *m;
    const double *y;
    const mjcf_opts *o;
    mjcf_info *info;
    int nb, neq, nt;
    wbody b[MAXB];
    weq eq[MAXEQ];
    wtendon t[MAXT];
    char *err;
    size_t errn;
} writer;

static int fail(writer *w, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    if (w->err && w->errn) vsnprintf(w->err, w->errn, fmt, ap);
    va_end(ap);
    return -1;
}

/* ---- small vector and quaternion helpers (quaternions w, x, y, z: rtbush's e0..e3) --------- */
static double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static void cross3(const double *a, const double *b, double *c)
{
    double t[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    memcpy(c, t, sizeof t);
}
static void unit3(double *a)
{
    double n = sqrt(dot3(a, a));
    if (n > 0)
        for (int i = 0; i < 3; i++)
            a[i] /= n;
}
static void qrot(const double *q, const double *v, double *out) /* R(q) v */
{
    double w = q[0], x = q[1], y = q[2], z = q[3];
    double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                   2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                   2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};
    double t[3];
    for (int i = 0; i < 3; i++)
        t[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
    memcpy(out, t, sizeof t);
}
static void qrot_inv(const double *q, const double *v, double *out) /* R(q)^T v */
{
    double qc[4] = {q[0], -q[1], -q[2], -q[3]};
    qrot(qc, v, out);
}
static void qmul(const double *a, const double *b, double *c)
{
    double t[4] = {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
                   a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
                   a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
                   a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
    memcpy(c, t, sizeof t);
}
/* two unit vectors perpendicular to the unit x (y' = z x x' unless x' is near z) */
static void perp2(const double *x, double *y, double *z)
{
    double e[3] = {0, 0, 1};
    if (fabs(x[2]) > 0.9) e[0] = 1, e[2] = 0;
    cross3(e, x, y);
    unit3(y);
    cross3(x, y, z);
}

/* ---- the model's parts -------------------------------------------------------------------- */
static int find_body(writer *w, const char *name)
{
    for (int i = 0; i < w->nb; i++)
        if (!strcmp(w->b[i].name, name)) return i;
    return -1;
}

static const rb_joint *joint_named(writer *w, const char *name)
{
    int k = rb_model_find_joint(w->m, name);
    return k < 0 ? NULL : &w->m->joint[k];
}

static const rb_force *force_named(writer *w, const char *name)
{
    for (int k = 0; k < w->m->nforce; k++)
        if (!strcmp(w->m->force[k].name, name)) return &w->m->force[k];
    return NULL;
}

/* world position of the body-frame point s of rtbush body b at the state */
static void world_point(writer *w, int b, const double *s, double *out)
{
    if (b < 0) {
        memcpy(out, s, 3 * sizeof *out);
        return;
    }
    const double *r = w->y + 7 * b, *q = r + 3;
    qrot(q, s, out);
    for (int i = 0; i < 3; i++)
        out[i] += r[i];
}

static int add_body(writer *w, const char *name, const char *parent)
{
    if (w->nb >= MAXB) return fail(w, "mjcf: more than %d bodies", MAXB);
    int rb = rb_model_find_body(w->m, name);
    if (rb < 0) return fail(w, "mjcf: the model has no body '%s'", name);
    int p = parent ? find_body(w, parent) : -1;
    if (parent && p < 0) return fail(w, "mjcf: parent '%s' of '%s' not written yet", parent, name);
    wbody *b = &w->b[w->nb];
    memset(b, 0, sizeof *b);
    snprintf(b->name, sizeof b->name, "%s", name);
    b->rb = rb;
    b->parent = p;
    memcpy(b->r, w->y + 7 * rb, 3 * sizeof(double));
    memcpy(b->q, w->y + 7 * rb + 3, 4 * sizeof(double));
    double n = sqrt(b->q[0] * b->q[0] + b->q[1] * b->q[1] + b->q[2] * b->q[2] + b->q[3] * b->q[3]);
    for (int i = 0; i < 4; i++)
        b->q[i] /= n;
    b->mass = w->m->body[rb].mass;
    memcpy(b->inertia, w->m->body[rb].inertia, sizeof b->inertia);
    return w->nb++;
}

static wjoint *add_joint(writer *w, int bi, const char *name, int type, const double *pos,
                         const double *axis)
{
    wbody *b = &w->b[bi];
    if (b->nj >= MAXJ) return NULL;
    wjoint *j = &b->j[b->nj++];
    memset(j, 0, sizeof *j);
    snprintf(j->name, sizeof j->name, "%s", name);
    j->type = type;
    memcpy(j->pos, pos, sizeof j->pos);
    if (axis) memcpy(j->axis, axis, sizeof j->axis);
    return j;
}

static int add_site(writer *w, int bi, const char *name, const double *pos)
{
    wbody *b = &w->b[bi];
    if (b->ns >= MAXS) return fail(w, "mjcf: too many sites on %s", b->name);
    snprintf(b->s[b->ns].name, sizeof b->s[0].name, "%s", name);
    memcpy(b->s[b->ns].pos, pos, 3 * sizeof(double));
    b->ns++;
    return 0;
}

/* the joint's point and axis on rtbush body c (one of its two bodies), and on the other one */
static void joint_side(const rb_joint *j, int c, const double **pc, const double **ac,
                       const double **pp, const double **ap, int *other)
{
    int ci = j->bi == c;
    *pc = ci ? j->si : j->sj;
    *ac = ci ? j->ai : j->aj;
    *pp = ci ? j->sj : j->si;
    *ap = ci ? j->aj : j->ai;
    *other = ci ? j->bj : j->bi;
}

/* a law's slope and damping at zero deflection (MJ2), 0 when the direction has no law */
static void law_kc(writer *w, const rb_joint *j, int dir, double *k, double *c)
{
    *k = *c = 0;
    if (j->law[dir] < 0) return;
    const rb_law *l = &w->m->law[j->law[dir]];
    rb_law_eval(l, 0.0, NULL, k);
    *c = rb_law_damping(l, 0.0);
}

/* the deflection of joint j at the state: child point minus parent point, child frame */
static void deflection(writer *w, const rb_joint *j, int c, double *d)
{
    const double *pc, *ac, *pp, *ap;
    int other;
    joint_side(j, c, &pc, &ac, &pp, &ap, &other);
    double wc[3], wp[3], dw[3];
    world_point(w, c, pc, wc);
    world_point(w, other, pp, wp);
    for (int i = 0; i < 3; i++)
        dw[i] = wc[i] - wp[i];
    qrot_inv(w->y + 7 * c + 3, dw, d);
}

/* A bushing's degrees of freedom at pos (MJ2): slides along x (axial) and the perpendiculars
 * y, z (radial), tilt hinges about y and z, then the free rotation about x. k, c: stiffness and
 * damping of the axial, radial and tilt directions; ref: the spring references (axial, y, z,
 * tilt y, tilt z). */
static int bushing_dofs(writer *w, int bi, const char *name, const double *pos, const double *x,
                        const double *yv, const double *z, const double k[3], const double c[3],
                        const double ref[5])
{
    static const char *sfx[6] = {"axial", "radial_y", "radial_z", "tilt_y", "tilt_z", "pivot"};
    const double *axis[6] = {x, yv, z, yv, z, x};
    static const int dir[6] = {0, 1, 1, 2, 2, -1};
    char nm[RB_NAME_MAX + 16];
    for (int i = 0; i < 6; i++) {
        snprintf(nm, sizeof nm, "%s_%s", name, sfx[i]);
        wjoint *q = add_joint(w, bi, nm, i < 3 ? 1 : 0, pos, axis[i]);
        if (!q) return fail(w, "mjcf: too many joints on %s", w->b[bi].name);
        if (dir[i] >= 0) q->k = k[dir[i]], q->c = c[dir[i]], q->ref = ref[i];
    }
    return 0;
}

/* A revolute or spherical tree joint from rtbush joint `jname` onto written body bi (MJ1..MJ3):
 * ideal: a hinge (a ball); a bushing: slides along its axis and two perpendiculars, tilt hinges
 * about the perpendiculars (revolute), all with the laws' stiffness and damping at zero
 * deflection and their spring references at the state's deflection, then the free rotation. */
static int tree_joint(writer *w, int bi, const char *jname)
{
    const rb_joint *j = joint_named(w, jname);
    if (!j) return fail(w, "mjcf: the model has no joint '%s'", jname);
    int c = w->b[bi].rb;
    const double *pc, *ac, *pp, *ap;
    int other;
    joint_side(j, c, &pc, &ac, &pp, &ap, &other);
    char nm[RB_NAME_MAX + 16];
    if (j->model == RB_IDEAL || (j->type == RB_JOINT_SPHERICAL && !w->o->top_mount_bushing)) {
        if (j->type == RB_JOINT_REVOLUTE) return add_joint(w, bi, jname, 0, pc, ac) ? 0 : -1;
        if (j->type == RB_JOINT_SPHERICAL) return add_joint(w, bi, jname, 2, pc, NULL) ? 0 : -1;
        return fail(w, "mjcf: joint '%s': type %d is not a tree joint here", jname, j->type);
    }
    double d[3];
    deflection(w, j, c, d);
    double kr, cr, ka, ca, kt, ct;
    law_kc(w, j, RB_DIR_RADIAL, &kr, &cr);
    law_kc(w, j, RB_DIR_AXIAL, &ka, &ca);
    law_kc(w, j, RB_DIR_TILT, &kt, &ct);
    if (j->type == RB_JOINT_SPHERICAL) { /* MJ3: radial stiffness on three slides, then a ball */
        const char *ax = "xyz";
        for (int i = 0; i < 3; i++) {
            double e[3] = {0, 0, 0};
            e[i] = 1;
            snprintf(nm, sizeof nm, "%s_%c", jname, ax[i]);
            wjoint *q = add_joint(w, bi, nm, 1, pc, e);
            if (!q) return fail(w, "mjcf: too many joints on %s", w->b[bi].name);
            q->k = kr, q->c = cr, q->ref = -d[i];
        }
        snprintf(nm, sizeof nm, "%s_ball", jname);
        return add_joint(w, bi, nm, 2, pc, NULL) ? 0 : -1;
    }
    if (j->type != RB_JOINT_REVOLUTE)
        return fail(w, "mjcf: bushing joint '%s': type %d not mapped", jname, j->type);
    /* MJ2: the tilt from the misalignment of the two axes, theta = a_parent x a_child */
    double x[3], yv[3], z[3], apw[3], acw[3], th[3], thc[3];
    memcpy(x, ac, sizeof x);
    unit3(x);
    perp2(x, yv, z);
    qrot(w->y + 7 * c + 3, ac, acw);
    if (other >= 0)
        qrot(w->y + 7 * other + 3, ap, apw);
    else
        memcpy(apw, ap, sizeof apw);
    cross3(apw, acw, th);
    qrot_inv(w->y + 7 * c + 3, th, thc);
    const double k[3] = {ka, kr, kt}, cc[3] = {ca, cr, ct};
    const double ref[5] = {-dot3(d, x), -dot3(d, yv), -dot3(d, z), -dot3(thc, yv), -dot3(thc, z)};
    return bushing_dofs(w, bi, jname, pc, x, yv, z, k, cc, ref);
}

/* MJ2: the front arm's pivot as RB1 and RB2, two revolute bushings on one axis, as one set of
 * slides and tilt hinges at their midpoint: translation stiffness the sum of both, tilt
 * stiffness 2 k_r (L/2)^2 + 2 k_tilt (the radial rubber at the half-spacing lever). */
static int arm_pair(writer *w, int bi, const char *n1, const char *n2, const char *name)
{
    const rb_joint *j1 = joint_named(w, n1), *j2 = joint_named(w, n2);
    if (!j1 || !j2) return fail(w, "mjcf: the model has no joint '%s' or '%s'", n1, n2);
    if (j1->model != RB_BUSHING || j2->model != RB_BUSHING || j1->type != RB_JOINT_REVOLUTE ||
        j2->type != RB_JOINT_REVOLUTE)
        return fail(w, "mjcf: '%s', '%s' are not revolute bushings", n1, n2);
    int c = w->b[bi].rb;
    const double *P, *Q, *ac, *pp, *ap;
    int other;
    joint_side(j1, c, &P, &ac, &pp, &ap, &other);
    joint_side(j2, c, &Q, &ac, &pp, &ap, &other);
    double M[3], x[3], yv[3], z[3], dP[3], dQ[3], dM[3], dd[3];
    for (int i = 0; i < 3; i++)
        M[i] = 0.5 * (P[i] + Q[i]), x[i] = Q[i] - P[i];
    double L = sqrt(dot3(x, x));
    unit3(x);
    perp2(x, yv, z);
    deflection(w, j1, c, dP);
    deflection(w, j2, c, dQ);
    for (int i = 0; i < 3; i++)
        dM[i] = 0.5 * (dP[i] + dQ[i]), dd[i] = dQ[i] - dP[i];
    double kr, cr, ka, ca, kt, ct, k2[6];
    law_kc(w, j1, RB_DIR_RADIAL, &kr, &cr);
    law_kc(w, j1, RB_DIR_AXIAL, &ka, &ca);
    law_kc(w, j1, RB_DIR_TILT, &kt, &ct);
    law_kc(w, j2, RB_DIR_RADIAL, &k2[0], &k2[1]);
    law_kc(w, j2, RB_DIR_AXIAL, &k2[2], &k2[3]);
    law_kc(w, j2, RB_DIR_TILT, &k2[4], &k2[5]);
    if (k2[0] != kr || k2[1] != cr || k2[2] != ka || k2[3] != ca || k2[4] != kt || k2[5] != ct)
        return fail(w, "mjcf: '%s' and '%s' have different laws (not mapped)", n1, n2);
    double lev = 0.5 * L, ktp = 2 * kr * lev * lev + 2 * kt, ctp = 2 * cr * lev * lev + 2 * ct;
    const double k[3] = {2 * ka, 2 * kr, ktp}, cc[3] = {2 * ca, 2 * cr, ctp};
    const double ref[5] = {-dot3(dM, x), -dot3(dM, yv), -dot3(dM, z), dot3(dd, z) / L,
                           -dot3(dd, yv) / L};
    return bushing_dofs(w, bi, name, M, x, yv, z, k, cc, ref);
}

/* MJ4: a cylindrical joint as a slide and a hinge on its axis; the coaxial spring-damper
 * `spring` (a TSDA between the same two bodies) as the slide's stiffness and damping: with
 * s = dL/dq, stiffness k s^2, damping c s^2, spring reference -(L - L0)/s. */
static int cylinder(writer *w, int bi, const char *jname, const char *spring)
{
    const rb_joint *j = joint_named(w, jname);
    if (!j) return fail(w, "mjcf: the model has no joint '%s'", jname);
    if (j->model != RB_IDEAL || j->type != RB_JOINT_CYLINDRICAL)
        return fail(w, "mjcf: joint '%s' is not an ideal cylindrical joint", jname);
    int c = w->b[bi].rb;
    const double *pc, *ac, *pp, *ap;
    int other;
    joint_side(j, c, &pc, &ac, &pp, &ap, &other);
    char nm[RB_NAME_MAX + 16];
    snprintf(nm, sizeof nm, "%s_slide", jname);
    wjoint *s = add_joint(w, bi, nm, 1, pc, ac);
    snprintf(nm, sizeof nm, "%s_spin", jname);
    if (!s || !add_joint(w, bi, nm, 0, pc, ac)) return fail(w, "mjcf: too many joints");
    const rb_force *f = force_named(w, spring);
    if (!f) return fail(w, "mjcf: the model has no force '%s'", spring);
    if (f->type != RB_FORCE_TSDA || f->spring_law >= 0 || f->damper_law >= 0 || f->friction != 0 ||
        f->actuator != 0 || f->point_drive.kind != RB_DRIVE_NONE)
        return fail(w, "mjcf: force '%s' is not a linear spring-damper (not mapped)", spring);
    int fc = f->bi == c;
    const double *sc = fc ? f->si : f->sj, *sp = fc ? f->sj : f->si;
    int fo = fc ? f->bj : f->bi;
    if (fo != other) return fail(w, "mjcf: force '%s' is not across joint '%s'", spring, jname);
    double Pc[3], Pp[3], u[3], aw[3], jw[3];
    world_point(w, c, sc, Pc);
    world_point(w, other, sp, Pp);
    for (int i = 0; i < 3; i++)
        u[i] = Pc[i] - Pp[i];
    double L = sqrt(dot3(u, u));
    unit3(u);
    qrot(w->y + 7 * c + 3, ac, aw);
    unit3(aw);
    double sl = dot3(aw, u);
    if (fabs(sl) < 0.9) return fail(w, "mjcf: force '%s' is not along joint '%s'", spring, jname);
    s->k = f->k * sl * sl;
    s->c = f->c * sl * sl;
    s->ref = f->k != 0 ? -(L - f->length0) / sl : 0;
    /* how far the spring's ends are from the slide's axis (MJ4) */
    world_point(w, c, pc, jw);
    const double *ends[2] = {Pc, Pp};
    for (int e = 0; e < 2; e++) {
        double r[3], t[3];
        for (int i = 0; i < 3; i++)
            r[i] = ends[e][i] - jw[i];
        double a = dot3(r, aw);
        for (int i = 0; i < 3; i++)
            t[i] = r[i] - a * aw[i];
        double off = sqrt(dot3(t, t));
        if (off > w->info->max_coaxial_offset) w->info->max_coaxial_offset = off;
    }
    return 0;
}

/* a loop closed by an ideal joint: a connect at its point (spherical), two connects 0.1 m apart
 * on its axis (revolute: MJ5) */
static int closure(writer *w, const char *jname, const char *body1)
{
    const rb_joint *j = joint_named(w, jname);
    if (!j) return fail(w, "mjcf: the model has no joint '%s'", jname);
    if (j->model != RB_IDEAL) return fail(w, "mjcf: closure '%s' is a bushing (not mapped)", jname);
    int b1 = find_body(w, body1);
    if (b1 < 0) return fail(w, "mjcf: closure body '%s' not written", body1);
    int c = w->b[b1].rb;
    const double *pc, *ac, *pp, *ap;
    int other;
    joint_side(j, c, &pc, &ac, &pp, &ap, &other);
    const char *b2 = other < 0 ? "world" : w->m->body[other].name;
    int n = j->type == RB_JOINT_SPHERICAL ? 1 : j->type == RB_JOINT_REVOLUTE ? 2 : 0;
    if (!n) return fail(w, "mjcf: closure '%s': type %d not mapped", jname, j->type);
    for (int k = 0; k < n; k++) {
        if (w->neq >= MAXEQ) return fail(w, "mjcf: too many equalities");
        weq *e = &w->eq[w->neq++];
        e->type = 0;
        snprintf(e->name, sizeof e->name, n == 1 ? "%s" : "%s_%d", jname, k);
        snprintf(e->a, sizeof e->a, "%s", body1);
        snprintf(e->b, sizeof e->b, "%s", b2);
        double h = n == 1 ? 0 : (k ? 0.05 : -0.05);
        for (int i = 0; i < 3; i++)
            e->anchor[i] = pc[i] + h * ac[i];
    }
    return 0;
}

/* MJ6: a tie rod (an ideal distance joint chassis - knuckle whose chassis end is driven along
 * the rack) as a tendon from a site on the rack body to the knuckle, its length held by a
 * tendon equality; the rack slides in the chassis, held at u(t) by a joint equality */
static int tie_rod(writer *w, const char *jname, int rack)
{
    const rb_joint *j = joint_named(w, jname);
    if (!j) return fail(w, "mjcf: the model has no joint '%s'", jname);
    if (j->type != RB_JOINT_DISTANCE || j->model != RB_IDEAL || j->bi != w->b[0].rb ||
        j->drive.kind != RB_DRIVE_INPUT || j->drive_target != RB_DRIVE_POINT)
        return fail(w, "mjcf: '%s' is not a rack-driven tie rod on the chassis", jname);
    int kb = -1;
    for (int i = 0; i < w->nb; i++)
        if (w->b[i].rb == j->bj) kb = i;
    if (kb < 0) return fail(w, "mjcf: '%s': its knuckle is not written", jname);
    if (w->info->rack_gain == 0) {
        w->info->rack_gain = j->drive.a[1];
        wjoint *q = add_joint(w, rack, "rack", 1, (double[3]){0, 0, 0}, j->drive_dir);
        if (!q) return -1;
    } else if (w->info->rack_gain != j->drive.a[1]) {
        return fail(w, "mjcf: the tie rods have different rack gains (not one rack)");
    }
    char s1[RB_NAME_MAX + 16], s2[RB_NAME_MAX + 16];
    snprintf(s1, sizeof s1, "%s_rack", jname);
    snprintf(s2, sizeof s2, "%s_knuckle", jname);
    if (add_site(w, rack, s1, j->si) || add_site(w, kb, s2, j->sj)) return -1;
    if (w->nt >= MAXT || w->neq >= MAXEQ) return fail(w, "mjcf: too many tendons");
    wtendon *t = &w->t[w->nt++];
    snprintf(t->name, sizeof t->name, "%s", jname);
    snprintf(t->s1, sizeof t->s1, "%s", s1);
    snprintf(t->s2, sizeof t->s2, "%s", s2);
    t->L0 = -1;
    weq *e = &w->eq[w->neq++];
    e->type = 1;
    snprintf(e->name, sizeof e->name, "%s", jname);
    snprintf(e->a, sizeof e->a, "%s", jname);
    return 0;
}

/* a spring-damper (TSDA) as a spatial tendon with stiffness, damping and spring length */
static int tendon_spring(writer *w, const char *fname)
{
    const rb_force *f = force_named(w, fname);
    if (!f) return fail(w, "mjcf: the model has no force '%s'", fname);
    if (f->type != RB_FORCE_TSDA || f->spring_law >= 0 || f->damper_law >= 0 || f->friction != 0 ||
        f->actuator != 0 || f->point_drive.kind != RB_DRIVE_NONE)
        return fail(w, "mjcf: force '%s' is not a linear spring-damper (not mapped)", fname);
    int bi = -1, bj = -1;
    for (int i = 0; i < w->nb; i++) {
        if (w->b[i].rb == f->bi) bi = i;
        if (w->b[i].rb == f->bj) bj = i;
    }
    if (bi < 0 || bj < 0) return fail(w, "mjcf: force '%s': a body is not written", fname);
    char s1[RB_NAME_MAX + 16], s2[RB_NAME_MAX + 16];
    snprintf(s1, sizeof s1, "%s_i", fname);
    snprintf(s2, sizeof s2, "%s_j", fname);
    if (add_site(w, bi, s1, f->si) || add_site(w, bj, s2, f->sj)) return -1;
    if (w->nt >= MAXT) return fail(w, "mjcf: too many tendons");
    wtendon *t = &w->t[w->nt++];
    snprintf(t->name, sizeof t->name, "%s", fname);
    snprintf(t->s1, sizeof t->s1, "%s", s1);
    snprintf(t->s2, sizeof t->s2, "%s", s2);
    t->k = f->k, t->c = f->c, t->L0 = f->length0;
    return 0;
}

static int build(writer *w)
{
    mjcf_info *in = w->info;
    if (add_body(w, "chassis", NULL) < 0) return -1;
    w->b[0].free = 1;
    /* the rack (MJ6): not an rtbush body; its mass is taken from the chassis */
    wbody *rk = &w->b[w->nb];
    memset(rk, 0, sizeof *rk);
    snprintf(rk->name, sizeof rk->name, "rack");
    rk->rb = -1;
    rk->parent = 0;
    memcpy(rk->r, w->b[0].r, sizeof rk->r);
    memcpy(rk->q, w->b[0].q, sizeof rk->q);
    rk->mass = w->o->rack_mass;
    for (int i = 0; i < 3; i++)
        rk->inertia[4 * i] = 1e-3;
    w->b[0].mass -= rk->mass;
    int rack = w->nb++;
    /* each corner's part of the tree (MJ1), per side: body, parent, joint, coaxial spring */
    enum { K_JOINT, K_CYL, K_ARM, K_CLOSE, K_TENDON };
    static const struct {
        int kind;
        const char *body, *parent, *joint, *spring;
    } tree[] = {
        {K_JOINT, "strut", "chassis", "top_mount", NULL},
        {K_CYL, "knuckle", "strut", "strut_slide", "front_spring"},
        {K_JOINT, "wheel_front", "knuckle", "hub_front", NULL},
        {K_ARM, "arm", "chassis", "arm_pivot", NULL},
        {K_CLOSE, "arm", NULL, "ball_joint", NULL},
        {K_JOINT, "rear_arm", "chassis", "rb3", NULL},
        {K_JOINT, "wheel_rear", "rear_arm", "hub_rear", NULL},
        {K_JOINT, "damper_bottom", "rear_arm", "damper_eye_bottom", NULL},
        {K_CYL, "damper_top", "damper_bottom", "damper_slide", "rear_damper"},
        {K_CLOSE, "damper_top", NULL, "damper_eye_top", NULL},
        {K_TENDON, NULL, NULL, "rear_spring", NULL},
    };
    const char *sd[2] = {"_l", "_r"};
    for (int k = 0; k < 2; k++) {
        for (size_t r = 0; r < sizeof tree / sizeof tree[0]; r++) {
            char bn[RB_NAME_MAX], pn[RB_NAME_MAX], jn[RB_NAME_MAX], fn[RB_NAME_MAX];
            const char *s = sd[k];
            snprintf(bn, sizeof bn, "%s%s", tree[r].body ? tree[r].body : "", s);
            snprintf(pn, sizeof pn, "%s%s", tree[r].parent ? tree[r].parent : "",
                     tree[r].parent && strcmp(tree[r].parent, "chassis") ? s : "");
            snprintf(jn, sizeof jn, "%s%s", tree[r].joint, s);
            snprintf(fn, sizeof fn, "%s%s", tree[r].spring ? tree[r].spring : "", s);
            int bi = -1;
            if (tree[r].kind == K_JOINT || tree[r].kind == K_CYL || tree[r].kind == K_ARM)
                if ((bi = add_body(w, bn, pn)) < 0) return -1;
            int rc = 0;
            if (tree[r].kind == K_JOINT) {
                rc = tree_joint(w, bi, jn);
            } else if (tree[r].kind == K_CYL) {
                rc = cylinder(w, bi, jn, fn);
            } else if (tree[r].kind == K_ARM && rb_model_find_joint(w->m, jn) >= 0) {
                rc = tree_joint(w, bi, jn); /* ideal: one revolute */
            } else if (tree[r].kind == K_ARM) {
                char r1[RB_NAME_MAX], r2[RB_NAME_MAX];
                snprintf(r1, sizeof r1, "rb1%s", s);
                snprintf(r2, sizeof r2, "rb2%s", s);
                rc = arm_pair(w, bi, r1, r2, jn);
            } else if (tree[r].kind == K_CLOSE) {
                rc = closure(w, jn, bn);
            } else {
                rc = tendon_spring(w, jn);
            }
            if (rc) return -1;
        }
    }
    if (tie_rod(w, "tie_rod_l", rack) || tie_rod(w, "tie_rod_r", rack)) return -1;
    if (w->neq >= MAXEQ) return fail(w, "mjcf: too many equalities");
    weq *e = &w->eq[w->neq++];
    e->type = 2;
    snprintf(e->name, sizeof e->name, "steer");
    snprintf(e->a, sizeof e->a, "rack");
    /* every rtbush body written exactly once */
    if (w->nb - 1 != w->m->nbody)
        return fail(w, "mjcf: %d of the model's %d bodies written (the paper car's 17 expected)",
                    w->nb - 1, w->m->nbody);
    /* forces: tires and drive torques go to the callback, brakes (zero input) are left out */
    int steer_in = -1, drive_in = -1, brake_in = -1;
    for (int i = 0; i < w->m->ninput; i++) {
        if (!strcmp(w->m->input_name[i], "steer")) steer_in = i;
        if (!strcmp(w->m->input_name[i], "drive_torque")) drive_in = i;
        if (!strcmp(w->m->input_name[i], "brake")) brake_in = i;
    }
    (void)steer_in;
    for (int k = 0; k < w->m->nforce; k++) {
        const rb_force *f = &w->m->force[k];
        const char *n = f->name;
        if (f->type == RB_FORCE_TIRE) {
            if (in->ntire >= MJCF_MAX_TIRE) return fail(w, "mjcf: more than 4 tires");
            in->tire_force[in->ntire] = k;
            snprintf(in->tire_body[in->ntire], RB_NAME_MAX, "%s", w->m->body[f->bi].name);
            int wb = -1;
            for (int i = 0; i < w->nb; i++)
                if (w->b[i].rb == f->bi) wb = i;
            memcpy(w->b[wb].wheel_axis, f->ai, 3 * sizeof(double));
            w->b[wb].wheel_r = f->tire.R1;
            in->ntire++;
        } else if (f->type == RB_FORCE_RSDA && f->drive.kind == RB_DRIVE_INPUT &&
                   f->drive.channel == drive_in && f->k == 0 && f->c == 0 && f->friction == 0) {
            if (in->ndrive >= MJCF_MAX_DRIVE) return fail(w, "mjcf: more than 4 drive torques");
            in->drive_force[in->ndrive] = k;
            snprintf(in->drive_body_i[in->ndrive], RB_NAME_MAX, "%s", w->m->body[f->bi].name);
            snprintf(in->drive_body_j[in->ndrive], RB_NAME_MAX, "%s",
                     f->bj < 0 ? "world" : w->m->body[f->bj].name);
            in->ndrive++;
        } else if (f->type == RB_FORCE_RSDA && f->drive.channel == brake_in && f->friction > 0) {
            in->nunmapped++; /* MJ8 */
        } else if (!strncmp(n, "front_spring", 12) || !strncmp(n, "rear_damper", 11) ||
                   !strncmp(n, "rear_spring", 11)) {
            /* written above */
        } else {
            return fail(w, "mjcf: force '%s' (type %d) is not mapped to MuJoCo", n, f->type);
        }
    }
    if (in->ntire != 4) return fail(w, "mjcf: %d tires (4 expected)", in->ntire);
    return 0;
}

/* ---- output ---------------------------------------------------------------------------------- */
static void put3(FILE *f, const char *attr, const double *v)
{
    fprintf(f, " %s=\"%.12g %.12g %.12g\"", attr, v[0], v[1], v[2]);
}

static void write_body(writer *w, FILE *f, int i, int depth)
{
    wbody *b = &w->b[i];
    double pos[3], q[4];
    if (b->parent < 0) {
        memcpy(pos, b->r, sizeof pos);
        memcpy(q, b->q, sizeof q);
    } else {
        wbody *p = &w->b[b->parent];
        double d[3], pc[4] = {p->q[0], -p->q[1], -p->q[2], -p->q[3]};
        for (int k = 0; k < 3; k++)
            d[k] = b->r[k] - p->r[k];
        qrot_inv(p->q, d, pos);
        qmul(pc, b->q, q);
    }
    int ind = 2 * depth + 4;
    fprintf(f, "%*s<body name=\"%s\"", ind, "", b->name);
    put3(f, "pos", pos);
    fprintf(f, " quat=\"%.15g %.15g %.15g %.15g\">\n", q[0], q[1], q[2], q[3]);
    const double *I = b->inertia;
    fprintf(f,
            "%*s  <inertial pos=\"0 0 0\" mass=\"%.12g\" fullinertia=\"%.12g %.12g %.12g %.12g "
            "%.12g %.12g\"/>\n",
            ind, "", b->mass, I[0], I[4], I[8], I[1], I[2], I[5]);
    if (b->free) fprintf(f, "%*s  <freejoint name=\"%s\"/>\n", ind, "", b->name);
    for (int k = 0; k < b->nj; k++) {
        wjoint *j = &b->j[k];
        static const char *ty[3] = {"hinge", "slide", "ball"};
        fprintf(f, "%*s  <joint name=\"%s\" type=\"%s\"", ind, "", j->name, ty[j->type]);
        put3(f, "pos", j->pos);
        if (j->type != 2) put3(f, "axis", j->axis);
        if (j->k != 0) fprintf(f, " stiffness=\"%.12g\" springref=\"%.12g\"", j->k, j->ref);
        if (j->c != 0) fprintf(f, " damping=\"%.12g\"", j->c);
        fprintf(f, "/>\n");
    }
    for (int k = 0; k < b->ns; k++) {
        fprintf(f, "%*s  <site name=\"%s\" size=\"0.01\"", ind, "", b->s[k].name);
        put3(f, "pos", b->s[k].pos);
        fprintf(f, "/>\n");
    }
    /* visual geometry only (no mass, no contact) */
    if (b->wheel_r > 0) {
        double ft[6];
        for (int k = 0; k < 3; k++)
            ft[k] = -0.09 * b->wheel_axis[k], ft[3 + k] = 0.09 * b->wheel_axis[k];
        fprintf(f,
                "%*s  <geom type=\"cylinder\" size=\"%.4g\" fromto=\"%.6g %.6g %.6g %.6g %.6g "
                "%.6g\" rgba=\"0.15 0.15 0.15 1\"/>\n",
                ind, "", b->wheel_r, ft[0], ft[1], ft[2], ft[3], ft[4], ft[5]);
    } else if (b->free) {
        fprintf(f,
                "%*s  <geom type=\"box\" size=\"1.2 0.6 0.25\" pos=\"0 0 0.25\" rgba=\"0.6 0.7 0.9 "
                "0.35\"/>\n",
                ind, "");
    } else {
        fprintf(f, "%*s  <geom type=\"sphere\" size=\"0.03\" rgba=\"0.8 0.4 0.2 1\"/>\n", ind, "");
    }
    for (int c = 0; c < w->nb; c++)
        if (w->b[c].parent == i) write_body(w, f, c, depth + 1);
    fprintf(f, "%*s</body>\n", ind, "");
}

mjcf_opts mjcf_opts_default(void)
{
    mjcf_opts o = {.variant = "ideal",
                   .timestep = 0.001,
                   .rk4 = 0,
                   .eq_timeconst = 0.002,
                   .eq_dampratio = 1.0,
                   .eq_imp = {0.99, 0.999, 0.001},
                   .rack_mass = 1.0};
    return o;
}

int mjcf_car_write(const rb_model *m, const double *y, const mjcf_opts *o, FILE *f, mjcf_info *info,
                   char *err, size_t n)
{
    static writer w; /* large: not on the stack; the writer is not re-entrant */
    memset(&w, 0, sizeof w);
    memset(info, 0, sizeof *info);
    w.m = m, w.y = y, w.o = o, w.info = info, w.err = err, w.errn = n;
    if (build(&w)) return -1;
    info->nbody = w.nb;
    for (int i = 0; i < w.nb; i++)
        info->total_mass += w.b[i].mass;
    fprintf(
        f,
        "<!-- The paper car (Ambrosio & Verissimo 2009) of rtbush's %s variant as MuJoCo MJCF,\n"
        "     written by bench_mujoco / bench_mjcf from the compiled model at its settled start\n"
        "     (docs/performance.md, \"MuJoCo on an MJCF model of the car\", MJ1..). The tires,\n"
        "     the steering reference and the drive torque are applied by the bench's callback:\n"
        "     in MuJoCo's viewer alone the car has no tire forces and falls through the road. "
        "-->\n",
        o->variant);
    fprintf(f, "<mujoco model=\"paper_car_%s\">\n", o->variant);
    fprintf(f, "  <compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n");
    fprintf(f, "  <option timestep=\"%.9g\" integrator=\"%s\"", o->timestep,
            o->rk4 ? "RK4" : "Euler");
    put3(f, "gravity", m->gravity);
    fprintf(f, ">\n    <flag contact=\"disable\"/>\n  </option>\n");
    fprintf(f, "  <visual><global offwidth=\"1280\" offheight=\"720\"/></visual>\n");
    fprintf(f, "  <worldbody>\n    <light pos=\"0 0 5\" dir=\"0 0 -1\" directional=\"true\"/>\n");
    fprintf(f,
            "    <geom name=\"road\" type=\"plane\" size=\"300 30 0.1\" pos=\"0 0 %.6g\" "
            "contype=\"0\" conaffinity=\"0\" rgba=\"0.5 0.5 0.5 1\"/>\n",
            m->road.z0);
    write_body(&w, f, 0, 0);
    fprintf(f, "  </worldbody>\n  <tendon>\n");
    for (int i = 0; i < w.nt; i++) {
        wtendon *t = &w.t[i];
        fprintf(f, "    <spatial name=\"%s\" width=\"0.005\"", t->name);
        if (t->k != 0) fprintf(f, " stiffness=\"%.12g\" springlength=\"%.12g\"", t->k, t->L0);
        if (t->c != 0) fprintf(f, " damping=\"%.12g\"", t->c);
        fprintf(f, ">\n      <site site=\"%s\"/>\n      <site site=\"%s\"/>\n    </spatial>\n",
                t->s1, t->s2);
    }
    fprintf(f, "  </tendon>\n  <equality>\n");
    for (int i = 0; i < w.neq; i++) {
        weq *e = &w.eq[i];
        char sol[160];
        snprintf(sol, sizeof sol, " solref=\"%.9g %.9g\" solimp=\"%.9g %.9g %.9g\"",
                 o->eq_timeconst, o->eq_dampratio, o->eq_imp[0], o->eq_imp[1], o->eq_imp[2]);
        if (e->type == 0) {
            fprintf(f, "    <connect name=\"%s\" body1=\"%s\" body2=\"%s\"", e->name, e->a, e->b);
            put3(f, "anchor", e->anchor);
        } else if (e->type == 1) {
            fprintf(f, "    <tendon name=\"%s\" tendon1=\"%s\" polycoef=\"0 0 0 0 0\"", e->name,
                    e->a);
        } else {
            fprintf(f, "    <joint name=\"%s\" joint1=\"%s\" polycoef=\"0 0 0 0 0\"", e->name,
                    e->a);
        }
        fprintf(f, "%s/>\n", sol);
    }
    fprintf(f, "  </equality>\n</mujoco>\n");
    return ferror(f) ? fail(&w, "mjcf: write error") : 0;
}
