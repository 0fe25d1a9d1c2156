/* model.c: compile a spec into a read-only model, and make the data sized from it. */
#include "rb_internal.h"
#include "rb_math.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int finite_v(const double *a, int n)
{
    for (int k = 0; k < n; k++)
        if (!isfinite(a[k])) return 0;
    return 1;
}

/* Cholesky test of a symmetric 3x3 matrix. */
static int spd3(const double *J)
{
    if (fabs(J[1] - J[3]) > 1e-9 * (fabs(J[0]) + fabs(J[4])) ||
        fabs(J[2] - J[6]) > 1e-9 * (fabs(J[0]) + fabs(J[8])) ||
        fabs(J[5] - J[7]) > 1e-9 * (fabs(J[4]) + fabs(J[8])))
        return 0;
    double a = J[0];
    if (!(a > 0)) return 0;
    double l10 = J[3] / sqrt(a), l20 = J[6] / sqrt(a);
    double b = J[4] - l10 * l10;
    if (!(b > 0)) return 0;
    double l21 = (J[7] - l20 * l10) / sqrt(b);
    double c = J[8] - l20 * l20 - l21 * l21;
    return c > 0;
}

#define FAIL(el, ...)                                                                              \
    do {                                                                                           \
        rb_error_set(err, m->source, (el)->src_line, (el)->src_col, __VA_ARGS__);                  \
        goto fail;                                                                                 \
    } while (0)

static const char *joint_type_name(int t)
{
    static const char *n[] = {"spherical", "cylindrical", "revolute", "translational", "distance"};
    return t >= 0 && t < RB_JOINT_TYPE_COUNT ? n[t] : "?";
}

/* Initial world pose of body b (ground: identity). */
static void pose0(const rb_model *m, int b, double *r, double *A)
{
    if (b < 0) {
        v3_zero(r);
        m3_identity(A);
    } else {
        v3_copy(r, m->body[b].r0);
        quat_to_mat(A, m->body[b].p0);
    }
}

/* Unit vector in place; 0 when it had no length. */
static int unit(double *a)
{
    return v3_normalize(a) > 1e-12;
}

/* h made perpendicular to a (or a perpendicular picked when h is parallel). */
static void perp(double *h, const double *a)
{
    v3_axpy(h, -v3_dot(h, a), a);
    if (v3_normalize(h) < 1e-9) {
        double k[3];
        v3_perp_frame(a, h, k);
    }
}

/* h_j from h_i at the initial pose, so that both frames agree there (alpha0 = 0). */
static void derive_hj(const rb_model *m, int bi, int bj, const double *hi, const double *aj,
                      double *hj)
{
    double ri[3], rj[3], Ai[9], Aj[9], hw[3];
    pose0(m, bi, ri, Ai);
    pose0(m, bj, rj, Aj);
    m3_mulv(hw, Ai, hi);
    m3_tmulv(hj, Aj, hw);
    perp(hj, aj);
}

static int check_body_index(const rb_model *m, int b)
{
    return b == RB_GROUND || (b >= 0 && b < m->nbody);
}

/* A drive's kind is known and its coefficients finite. */
static int drive_ok(const rb_drive *dr)
{
    return dr->kind >= RB_DRIVE_NONE && dr->kind <= RB_DRIVE_INPUT && finite_v(dr->a, 4);
}

rb_model *rb_model_compile(const rb_spec *s, rb_error *err)
{
    rb_model *m = calloc(1, sizeof *m);
    if (!m) {
        rb_error_set(err, s->source, 0, 0, "out of memory");
        return NULL;
    }
    snprintf(m->source, sizeof m->source, "%s", s->source);
    snprintf(m->name, sizeof m->name, "%s", s->name);
    snprintf(m->variant, sizeof m->variant, "%s", s->variant);
    m->nbody = s->nbody, m->njoint = s->njoint, m->nforce = s->nforce;
    m->nlaw = s->nlaw, m->ninput = s->ninput;
    m->nq = 7 * m->nbody, m->nv = 6 * m->nbody, m->ny = 13 * m->nbody; /* + nx below */
    memcpy(m->gravity, s->gravity, sizeof m->gravity);
    m->baumgarte_alpha = s->baumgarte_alpha;
    m->baumgarte_beta = s->baumgarte_beta;
    m->regularization = s->regularization;
    m->drift_warn = s->drift_warn;
    m->refine = s->refine != 0;
    {
        char msg[256];
        if (rb_road_check(&s->road, msg, sizeof msg)) {
            rb_error_set(err, s->source, 0, 0, "road: %s", msg);
            goto fail;
        }
        if (rb_road_copy(&m->road, &s->road)) {
            rb_error_set(err, s->source, 0, 0, "out of memory");
            goto fail;
        }
    }
    m->integ = s->integ;
    m->body = calloc((size_t)m->nbody + 1, sizeof *m->body);
    m->joint = calloc((size_t)m->njoint + 1, sizeof *m->joint);
    m->force = calloc((size_t)m->nforce + 1, sizeof *m->force);
    m->law = calloc((size_t)m->nlaw + 1, sizeof *m->law);
    m->input_name = calloc((size_t)m->ninput + 1, RB_NAME_MAX);
    if (!m->body || !m->joint || !m->force || !m->law || !m->input_name) {
        rb_error_set(err, s->source, 0, 0, "out of memory");
        goto fail;
    }
    if (m->nbody == 0) {
        rb_error_set(err, s->source, 0, 0, "the model has no bodies");
        goto fail;
    }
    if (!finite_v(m->gravity, 3) || !(m->baumgarte_alpha >= 0) || !(m->baumgarte_beta >= 0) ||
        !(m->regularization > 0) || !isfinite(m->regularization)) {
        rb_error_set(err, s->source, 0, 0,
                     "model settings: gravity must be finite, baumgarte alpha/beta >= 0 and "
                     "regularization > 0");
        goto fail;
    }
    if (m->ninput) memcpy(m->input_name, s->input_name, (size_t)m->ninput * RB_NAME_MAX);
    m->spin = s->spin;
    if (m->spin.input >= 0 && (m->spin.input >= m->ninput || m->spin.body[0] < 0 ||
                               m->spin.body[0] >= m->nbody || m->spin.body[1] < 0 ||
                               m->spin.body[1] >= m->nbody || m->spin.body[0] == m->spin.body[1])) {
        rb_error_set(err, s->source, 0, 0,
                     "spin coupling: bodies %d and %d, input %d: need two distinct bodies and "
                     "an input channel of the model",
                     m->spin.body[0], m->spin.body[1], m->spin.input);
        goto fail;
    }
    if (m->spin.input < 0) m->spin.body[0] = m->spin.body[1] = -1;

    for (int k = 0; k < m->nlaw; k++) {
        rb_law *l = &m->law[k];
        if (rb_law_copy(l, &s->law[k])) {
            rb_error_set(err, s->source, 0, 0, "out of memory");
            goto fail;
        }
        rb_error e2;
        if (rb_law_prepare(l, &e2)) FAIL(l, "%s", e2.msg);
    }

    for (int k = 0; k < m->nbody; k++) {
        rb_body *b = &m->body[k];
        *b = s->body[k];
        if (!(b->mass > 0) || !isfinite(b->mass))
            FAIL(b, "body '%s': mass must be a positive number (got %g)", b->name, b->mass);
        if (!finite_v(b->inertia, 9) || !spd3(b->inertia))
            FAIL(b, "body '%s': inertia must be symmetric positive definite", b->name);
        if (!finite_v(b->r0, 3) || !finite_v(b->p0, 4) || !finite_v(b->v0, 3) ||
            !finite_v(b->w0, 3))
            FAIL(b, "body '%s': initial state has a non-finite value", b->name);
        if (quat_normalize(b->p0) < 1e-12) FAIL(b, "body '%s': Euler parameters are zero", b->name);
        m3_inverse(b->inv_inertia, b->inertia);
        for (int q = 0; q < k; q++)
            if (!strcmp(m->body[q].name, b->name)) FAIL(b, "body '%s' defined twice", b->name);
        /* rb_model_find_body / rb_spec_find_body resolve these to the ground */
        if (!strcmp(b->name, "ground") || !strcmp(b->name, "world"))
            FAIL(b, "body '%s': the names 'ground' and 'world' are reserved", b->name);
    }

    int row = 0, nbush = 0;
    for (int k = 0; k < m->njoint; k++) {
        rb_joint *j = &m->joint[k];
        *j = s->joint[k];
        if (j->type < 0 || j->type >= RB_JOINT_TYPE_COUNT)
            FAIL(j, "joint '%s': unknown type %d", j->name, j->type);
        if (!check_body_index(m, j->bi) || !check_body_index(m, j->bj))
            FAIL(j, "joint '%s': body index out of range", j->name);
        if (j->bi == j->bj) FAIL(j, "joint '%s': connects a body to itself", j->name);
        if (!finite_v(j->si, 3) || !finite_v(j->sj, 3) || !finite_v(j->ai, 3) ||
            !finite_v(j->aj, 3) || !finite_v(j->hi, 3) || !finite_v(j->drive_dir, 3))
            FAIL(j, "joint '%s': non-finite geometry", j->name);
        if (!unit(j->ai) || !unit(j->aj)) FAIL(j, "joint '%s': zero axis", j->name);
        perp(j->hi, j->ai);
        v3_cross(j->ki, j->ai, j->hi);
        derive_hj(m, j->bi, j->bj, j->hi, j->aj, j->hj);
        v3_cross(j->kj, j->aj, j->hj);
        {
            /* initial twist (non-zero only when the axes start tilted off h_i and k_i) */
            double ri[3], rj[3], Ai[9], Aj[9], hw[3], kw[3], hjw[3];
            pose0(m, j->bi, ri, Ai);
            pose0(m, j->bj, rj, Aj);
            m3_mulv(hw, Ai, j->hi), m3_mulv(kw, Ai, j->ki), m3_mulv(hjw, Aj, j->hj);
            j->alpha0 = atan2(v3_dot(kw, hjw), v3_dot(hw, hjw));
        }
        if (!drive_ok(&j->drive))
            FAIL(j, "joint '%s': unknown drive kind %d or non-finite drive coefficients", j->name,
                 j->drive.kind);
        if (j->drive.kind != RB_DRIVE_NONE) {
            if (j->drive_target < RB_DRIVE_POINT || j->drive_target > RB_DRIVE_ANGLE)
                FAIL(j, "joint '%s': unknown drive target %d", j->name, j->drive_target);
            if (j->drive.kind == RB_DRIVE_INPUT &&
                (j->drive.channel < 0 || j->drive.channel >= m->ninput))
                FAIL(j, "joint '%s': drive input channel %d out of range", j->name,
                     j->drive.channel);
            if (j->drive.kind == RB_DRIVE_INPUT && j->drive.a[1] == 0.0)
                FAIL(j, "joint '%s': input drive with zero gain (a[1]; 1 passes the input on)",
                     j->name);
            if (j->drive_target == RB_DRIVE_POINT && !unit(j->drive_dir))
                FAIL(j, "joint '%s': zero drive direction", j->name);
            if (j->drive_target == RB_DRIVE_LENGTH && j->type != RB_JOINT_DISTANCE)
                FAIL(j, "joint '%s': a length drive needs a distance joint", j->name);
            if (j->drive_target == RB_DRIVE_ANGLE &&
                !(j->type == RB_JOINT_REVOLUTE || j->type == RB_JOINT_CYLINDRICAL))
                FAIL(j, "joint '%s': an angle drive needs a revolute or cylindrical joint",
                     j->name);
            if (j->model == RB_BUSHING && j->drive_target != RB_DRIVE_POINT)
                FAIL(j, "joint '%s': a bushing can only have a point drive", j->name);
        }
        if (j->type == RB_JOINT_DISTANCE) {
            if (j->model == RB_BUSHING)
                FAIL(j, "joint '%s': a distance joint is ideal only (use a tsda force)", j->name);
            if (j->length < 0) {
                double ri[3], rj[3], Ai[9], Aj[9], Pi[3], Pj[3], dv[3];
                pose0(m, j->bi, ri, Ai);
                pose0(m, j->bj, rj, Aj);
                m3_mulv(Pi, Ai, j->si), v3_add(Pi, Pi, ri);
                m3_mulv(Pj, Aj, j->sj), v3_add(Pj, Pj, rj);
                v3_sub(dv, Pj, Pi);
                j->length = v3_norm(dv);
            }
            if (!(j->length > 1e-6) || !isfinite(j->length))
                FAIL(j, "joint '%s': distance must be positive (got %g)", j->name, j->length);
        }
        for (int q = 0; q < RB_DIR_COUNT; q++)
            if (j->law[q] < -1 || j->law[q] >= m->nlaw)
                FAIL(j, "joint '%s': law index out of range", j->name);
        if (j->model == RB_IDEAL) {
            j->row0 = row;
            j->nrow = rb_joint_row_count(j);
            row += j->nrow;
            j->bushing = -1;
        } else if (j->model == RB_BUSHING) {
            if (j->law[RB_DIR_RADIAL] < 0 && j->law[RB_DIR_AXIAL] < 0 && j->law[RB_DIR_TILT] < 0 &&
                j->law[RB_DIR_TORSION] < 0)
                FAIL(j, "joint '%s': a %s bushing needs at least one law", j->name,
                     joint_type_name(j->type));
            j->row0 = j->nrow = 0;
            j->bushing = nbush++;
        } else {
            FAIL(j, "joint '%s': unknown model %d", j->name, j->model);
        }
        for (int q = 0; q < k; q++)
            if (!strcmp(m->joint[q].name, j->name)) FAIL(j, "joint '%s' defined twice", j->name);
    }
    m->nconstr = row;
    m->nbushing = nbush;

    for (int k = 0; k < m->nforce; k++) {
        rb_force *f = &m->force[k];
        *f = s->force[k];
        if (f->type < 0 || f->type >= RB_FORCE_TYPE_COUNT)
            FAIL(f, "force '%s': unknown type %d", f->name, f->type);
        if (!check_body_index(m, f->bi) ||
            (f->type != RB_FORCE_POINT && !check_body_index(m, f->bj)))
            FAIL(f, "force '%s': body index out of range", f->name);
        if (f->type == RB_FORCE_POINT && f->bi < 0)
            FAIL(f, "force '%s': a point load needs a body", f->name);
        if (f->type != RB_FORCE_POINT && f->bi == f->bj)
            FAIL(f, "force '%s': connects a body to itself", f->name);
        if (!isfinite(f->k) || !isfinite(f->c) || !isfinite(f->actuator) ||
            !finite_v(f->force, 3) || !finite_v(f->torque, 3) || !finite_v(f->si, 3) ||
            !finite_v(f->sj, 3) || !finite_v(f->ai, 3) || !finite_v(f->aj, 3) ||
            !finite_v(f->hi, 3) || !finite_v(f->hj, 3) || isnan(f->length0) || !isfinite(f->angle0))
            FAIL(f, "force '%s': non-finite parameter", f->name);
        if (!drive_ok(&f->drive))
            FAIL(f, "force '%s': unknown drive kind %d or non-finite drive coefficients", f->name,
                 f->drive.kind);
        if (f->spring_law < -1 || f->spring_law >= m->nlaw || f->damper_law < -1 ||
            f->damper_law >= m->nlaw)
            FAIL(f, "force '%s': law index out of range", f->name);
        if (f->drive.kind == RB_DRIVE_INPUT &&
            (f->drive.channel < 0 || f->drive.channel >= m->ninput))
            FAIL(f, "force '%s': drive input channel out of range", f->name);
        if (f->drive.kind == RB_DRIVE_INPUT && f->drive.a[1] == 0.0)
            FAIL(f, "force '%s': input drive with zero gain (a[1]; 1 passes the input on)",
                 f->name);
        if (f->point_drive.kind != RB_DRIVE_NONE) {
            if (!drive_ok(&f->point_drive))
                FAIL(f, "force '%s': unknown point drive kind or non-finite coefficients", f->name);
            if (f->type != RB_FORCE_TSDA)
                FAIL(f, "force '%s': a point drive needs a tsda", f->name);
            if (f->point_drive.kind == RB_DRIVE_INPUT &&
                (f->point_drive.channel < 0 || f->point_drive.channel >= m->ninput))
                FAIL(f, "force '%s': point drive input channel out of range", f->name);
            if (f->point_drive.kind == RB_DRIVE_INPUT && f->point_drive.a[1] == 0.0)
                FAIL(f, "force '%s': point drive input with zero gain", f->name);
            if (!finite_v(f->point_dir, 3) || !unit(f->point_dir))
                FAIL(f, "force '%s': zero point drive direction", f->name);
        }
        if (!isfinite(f->friction) || f->friction < 0 || !(f->friction_speed > 0))
            FAIL(f, "force '%s': friction must be >= 0 with friction_speed > 0", f->name);
        if (f->type == RB_FORCE_TSDA && f->length0 < 0) {
            double ri[3], rj[3], Ai[9], Aj[9], Pi[3], Pj[3], dv[3];
            pose0(m, f->bi, ri, Ai);
            pose0(m, f->bj, rj, Aj);
            m3_mulv(Pi, Ai, f->si), v3_add(Pi, Pi, ri);
            m3_mulv(Pj, Aj, f->sj), v3_add(Pj, Pj, rj);
            v3_sub(dv, Pj, Pi);
            f->length0 = v3_norm(dv);
        }
        if (f->type == RB_FORCE_TSDA && !isfinite(f->length0))
            FAIL(f, "force '%s': free length must be finite (got %g)", f->name, f->length0);
        if (f->type == RB_FORCE_TIRE) {
            char msg[256];
            if (f->bi < 0) FAIL(f, "force '%s': a tire needs a wheel body", f->name);
            if (f->tire.mass <= 0) f->tire.mass = m->body[f->bi].mass;
            if (rb_tire_check(&f->tire, msg, sizeof msg)) FAIL(f, "tire '%s': %s", f->name, msg);
            if (!unit(f->ai)) FAIL(f, "tire '%s': zero spin axis", f->name);
            f->tire_index = m->ntire++;
            f->tire_state = f->tire.relax > 0 ? m->nx : -1;
            if (f->tire.relax > 0) m->nx += RB_TIRE_NSTATE, m->ny += RB_TIRE_NSTATE;
        } else {
            f->tire_index = -1;
            f->tire_state = -1;
        }
        if (f->type == RB_FORCE_RSDA) {
            if (!unit(f->ai) || !unit(f->aj)) FAIL(f, "force '%s': zero axis", f->name);
            perp(f->hi, f->ai);
            derive_hj(m, f->bi, f->bj, f->hi, f->aj, f->hj);
        }
        for (int q = 0; q < k; q++)
            if (!strcmp(m->force[q].name, f->name)) FAIL(f, "force '%s' defined twice", f->name);
    }

    if (m->nconstr > 0) {
        m->kkt = rb_kkt_plan_make(m, err);
        if (!m->kkt) goto fail;
        /* the regularisation from the initial pose, through a scratch data of the model */
        rb_data *d = rb_data_make(m);
        if (!d) {
            rb_error_set(err, s->source, 0, 0, "out of memory");
            goto fail;
        }
        rb_kinematics(m, d, d->y);
        rb_kkt_plan_regularize(m, d);
        rb_data_free(d);
    }
    return m;
fail:
    rb_model_free(m);
    return NULL;
}

void rb_model_free(rb_model *m)
{
    if (!m) return;
    if (m->law)
        for (int k = 0; k < m->nlaw; k++)
            rb_law_free_table(&m->law[k]);
    rb_kkt_plan_free(m->kkt);
    rb_road_free(&m->road);
    free(m->body), free(m->joint), free(m->force), free(m->law), free(m->input_name);
    free(m);
}

int rb_model_find_body(const rb_model *m, const char *name)
{
    if (!strcmp(name, "ground") || !strcmp(name, "world")) return RB_GROUND;
    for (int k = 0; k < m->nbody; k++)
        if (!strcmp(m->body[k].name, name)) return k;
    return -2;
}

int rb_model_find_joint(const rb_model *m, const char *name)
{
    for (int k = 0; k < m->njoint; k++)
        if (!strcmp(m->joint[k].name, name)) return k;
    return -1;
}

/* ---- data ------------------------------------------------------------------------------ */

/* The rb_data and its buffers cut from the arena (NULL while it only sizes, base NULL). */
static rb_data *data_take(const rb_model *m, rb_arena *a)
{
    rb_data *d = rb_arena_take(a, sizeof *d);
#define TAKE(type, name, count, reset)                                                             \
    {                                                                                              \
        type *p = rb_arena_take(a, sizeof(type) * (size_t)(count));                                \
        if (d) d->name = p;                                                                        \
    }
    RB_DATA_BUFFERS(TAKE)
#undef TAKE
    rb_kkt_work *w = m->kkt ? rb_kkt_work_take(m, a) : NULL;
    if (d) d->kkt_work = w;
    return d;
}

rb_data *rb_data_make(const rb_model *m)
{
    rb_arena a = {NULL, 0};
    data_take(m, &a);
    const size_t bytes = a.used;
    a.base = aligned_alloc(RB_ARENA_ALIGN, bytes); /* bytes: a multiple of the alignment */
    if (!a.base) return NULL;
    memset(a.base, 0, bytes); /* before the red zones are poisoned (sanitizer builds) */
    a.used = 0;
    rb_data *d = data_take(m, &a);
    RB_ASSERT(d == (void *)a.base && a.used == bytes);
    rb_data_reset(m, d);
    return d;
}

void rb_data_free(rb_data *d)
{
    if (!d) return;
    rb_integrator_free(d);
    free(d); /* the arena: d is its first part */
}

void rb_data_reset(const rb_model *m, rb_data *d)
{
    d->t = 0.0;
    d->input_t0 = 0.0;
    memset(d->warning, 0, sizeof d->warning);
    d->nrhs = d->nstep = 0;
    d->max_drift = 0.0;
    d->gaps_closed = 0;
    /* the outputs of the last rhs belong to the old state: clear them, so that a reset run
     * starts from exactly what rb_data_make gave */
#define ZERO(type, name, count)         memset(d->name, 0, sizeof(type) * (size_t)(count))
#define KEEP(type, name, count)         ((void)0)
#define RESET(type, name, count, reset) reset(type, name, count);
    RB_DATA_BUFFERS(RESET)
#undef RESET
#undef KEEP
#undef ZERO
    for (int k = 0; k < m->nbody; k++) { /* the initial pose; extra states 0: undeflected tires */
        const rb_body *b = &m->body[k];
        double *q = d->y + 7 * k, *v = d->y + m->nq + 6 * k;
        v3_copy(q, b->r0);
        memcpy(q + 3, b->p0, 4 * sizeof(double));
        v3_copy(v, b->v0);
        v3_copy(v + 3, b->w0);
    }
    /* the ground: identity at rest, forever */
    m3_identity(d->R + 9 * m->nbody);
    rb_kinematics(m, d, d->y);
}

void rb_energy(const rb_model *m, rb_data *d, rb_energy_t *e)
{
    memset(e, 0, sizeof *e);
    rb_kinematics(m, d, d->y);
    for (int k = 0; k < m->nbody; k++) {
        const rb_body *b = &m->body[k];
        const double *v = d->vel + 3 * k, *wb = d->omega_b + 3 * k, *r = d->pos + 3 * k;
        double h[3], hw[3], rxp[3], p[3];
        m3_mulv(h, b->inertia, wb);
        e->kinetic += 0.5 * b->mass * v3_dot(v, v) + 0.5 * v3_dot(wb, h);
        e->gravity -= b->mass * v3_dot(m->gravity, r);
        v3_scale(p, v, b->mass);
        v3_add(e->momentum, e->momentum, p);
        m3_mulv(hw, d->R + 9 * k, h);
        v3_cross(rxp, r, p);
        v3_add(e->angular, e->angular, hw);
        v3_add(e->angular, e->angular, rxp);
    }
    /* bushing deformations at this state: evaluate the bushing stage once */
    if (m->nbushing) {
        rb_forces_applied(m, d, d->t);
        rb_bushings(m, d, d->t);
        for (int k = 0; k < m->njoint; k++) {
            const rb_joint *j = &m->joint[k];
            if (j->model == RB_BUSHING)
                e->elastic += rb_bushing_energy(m, d, j, &d->bushing[j->bushing]);
        }
    }
    for (int k = 0; k < m->nforce; k++)
        e->elastic += rb_force_energy(m, d, &m->force[k], d->t);
}
