/* load_bodies.c: the model loader's bodies (mass, inertia, pose) and the geometry joints and forces
 * share (format: config/models/README.md; the loader's files: load_internal.h). */
#include "load_internal.h"

/* ---- bodies ---------------------------------------------------------------------------------- */

static const char *const body_keys[] = {"name",        "mass",     "inertia",          "position",
                                        "orientation", "velocity", "angular_velocity", "mirror",
                                        "variants",    NULL};
static const char *const orient_keys[] = {"e", "euler", "axis", "angle", "angle_deg", NULL};

/* [Ixx, Iyy, Izz] or [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] (tensor entries) -> row-major J. */
static int load_inertia(loader *L, const yaml_node_t *v, double J[9])
{
    if (v->type != YAML_SEQUENCE_NODE)
        return rb_yaml_fail(&L->y, v, "key 'inertia': expected a list of 3 or 6 numbers (got %s)",
                            rb_yaml_got(&L->y, v));
    int n = rb_yaml_seq_len(v);
    if (n != 3 && n != 6)
        return rb_yaml_fail(&L->y, v, "key 'inertia': expected 3 or 6 numbers (got %d)", n);
    double I[6] = {0};
    for (int k = 0; k < n; k++) {
        char label[64];
        snprintf(label, sizeof label, "key 'inertia', item %d", k + 1);
        if (rb_yaml_num(&L->y, rb_yaml_seq_item(&L->y, v, k), label,
                        k < 3 ? RB_YAML_POSITIVE : RB_YAML_ANY, &I[k]) < 0)
            return -1;
        if (fabs(I[k]) > RB_MAX_INERTIA)
            return rb_yaml_fail(&L->y, rb_yaml_seq_item(&L->y, v, k),
                                "%s: at most %g kg m^2 in magnitude (got %s)", label,
                                RB_MAX_INERTIA, rb_yaml_got(&L->y, rb_yaml_seq_item(&L->y, v, k)));
    }
    double M[9] = {I[0], I[3], I[4], I[3], I[1], I[5], I[4], I[5], I[2]};
    memcpy(J, M, sizeof M);
    return 0;
}

static int load_orientation(loader *L, const yaml_node_t *v, double p[4])
{
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, v,
                            "key 'orientation': expected a mapping {e: ...}, {euler: ...} or "
                            "{axis: ..., angle: ...} (got %s)",
                            rb_yaml_got(&L->y, v));
    if (rb_yaml_check_keys(&L->y, v, "in orientation", orient_keys) < 0) return -1;
    static const char *const forms[] = {"e", "euler", "axis"};
    int form = -1;
    for (int k = 0; k < 3; k++) {
        if (!rb_yaml_find(&L->y, v, forms[k])) continue;
        if (form >= 0)
            return rb_yaml_fail(
                &L->y, rb_yaml_find_key(&L->y, v, forms[k]),
                "key 'orientation': give one of e, euler or axis (found '%s' and '%s')",
                forms[form], forms[k]);
        form = k;
    }
    if (form < 0)
        return rb_yaml_fail(&L->y, v, "key 'orientation': give one of e, euler or axis and angle");
    yaml_node_t *ka = rb_yaml_find_key(&L->y, v, "angle"),
                *kd = rb_yaml_find_key(&L->y, v, "angle_deg");
    if (form != 2 && (ka || kd))
        return rb_yaml_fail(&L->y, ka ? ka : kd, "key '%s' is only used with 'axis'",
                            ka ? "angle" : "angle_deg");
    if (form == 0) {
        double e[3];
        if (rb_yaml_get_vec(&L->y, v, "e", 3, 1, e) < 0) return -1;
        double n2 = v3_dot(e, e);
        if (n2 > 1.0 + 1e-9)
            return rb_yaml_fail(
                &L->y, rb_yaml_find(&L->y, v, "e"),
                "key 'e': |e|^2 = %.6g exceeds 1, so e0 = sqrt(1 - |e|^2) is undefined", n2);
        p[0] = sqrt(n2 < 1.0 ? 1.0 - n2 : 0.0);
        v3_copy(p + 1, e);
    } else if (form == 1) {
        if (rb_yaml_get_vec(&L->y, v, "euler", 4, 1, p) < 0) return -1;
        double n = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]);
        /* 1e-3 admits 4-decimal tables (paper Table 4), not a typo. */
        if (fabs(n - 1.0) > 1e-3)
            return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, v, "euler"),
                                "key 'euler': expected unit Euler parameters (got |p| = %.6g)", n);
    } else {
        double u[3], a;
        if (rb_ld_get_dir(L, v, "axis", 1, u) < 0) return -1;
        if (ka && kd)
            return rb_yaml_fail(&L->y, kd,
                                "key 'orientation': give 'angle' (rad) or 'angle_deg', not both");
        if (!ka && !kd)
            return rb_yaml_fail(&L->y, v, "key 'orientation': 'axis' needs 'angle' or 'angle_deg'");
        if (rb_yaml_get_num(&L->y, v, ka ? "angle" : "angle_deg", 1, RB_YAML_ANY, &a) < 0)
            return -1;
        if (kd) a *= pi / 180.0;
        p[0] = cos(0.5 * a);
        v3_scale(p + 1, u, sin(0.5 * a));
    }
    return 0;
}

int rb_ld_load_body(loader *L, const yaml_node_t *map, int item)
{
    const char *name = NULL;
    if (rb_ld_elem_begin(L, map, "bodies", item, K_BODY, body_keys, &name) < 0) return -1;
    double mass = 1, J[9], r[3] = {0}, p[4] = {1, 0, 0, 0}, v[3] = {0}, w[3] = {0};
    if (rb_yaml_get_num(&L->y, map, "mass", 1, RB_YAML_POSITIVE, &mass) < 0) return -1;
    /* mass: 1e308 overflowed the weight m g to inf and surfaced as "assembly failed" */
    if (mass > RB_MAX_MASS)
        return rb_yaml_fail(
            &L->y, rb_yaml_find(&L->y, map, "mass"),
            "key 'mass': at most %g kg (got %s; the forces of a heavier body overflow)",
            RB_MAX_MASS, rb_yaml_got(&L->y, rb_yaml_find(&L->y, map, "mass")));
    yaml_node_t *iv = rb_yaml_find(&L->y, map, "inertia");
    if (!iv) return rb_yaml_fail(&L->y, map, "missing required key 'inertia'");
    if (load_inertia(L, iv, J) < 0) return -1;
    if (rb_yaml_get_vec(&L->y, map, "position", 3, 0, r) < 0) return -1;
    yaml_node_t *ov = rb_yaml_find(&L->y, map, "orientation");
    if (ov && load_orientation(L, ov, p) < 0) return -1;
    if (rb_yaml_get_vec(&L->y, map, "velocity", 3, 0, v) < 0) return -1;
    if (rb_yaml_get_vec(&L->y, map, "angular_velocity", 3, 0, w) < 0) return -1;
    char mname[RB_NAME_MAX];
    int mirror;
    if (rb_ld_get_mirror(L, map, K_BODY, name, mname, &mirror) < 0) return -1;

    rb_body *b = rb_spec_add_body(L->s, name);
    if (!b) return rb_yaml_oom(&L->y, map);
    b->mass = mass;
    memcpy(b->inertia, J, sizeof J);
    v3_copy(b->r0, r);
    memcpy(b->p0, p, sizeof p);
    v3_copy(b->v0, v);
    v3_copy(b->w0, w);
    b->src_line = rb_yaml_line(map);
    b->src_col = rb_yaml_col(map);
    if (!mirror) return 0;

    int k = L->s->nbody - 1;
    rb_body *m = rb_spec_add_body(L->s, mname);
    if (!m) return rb_yaml_oom(&L->y, map);
    rb_body orig = L->s->body[k];
    *m = orig;
    memcpy(m->name, mname, sizeof mname);
    rb_ld_mirror_vec(m->r0);
    m->p0[1] = -m->p0[1]; /* A' = S A S: (e0, e1, e2, e3) -> (e0, -e1, e2, -e3) */
    m->p0[3] = -m->p0[3];
    static const double sgn[3] = {1, -1, 1}; /* J' = S J S */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            m->inertia[3 * i + j] *= sgn[i] * sgn[j];
    rb_ld_mirror_vec(m->v0);
    rb_ld_mirror_pseudo(m->w0);
    return 0;
}

/* ---- shared joint/force geometry ------------------------------------------------------------- */

/* `bodies: [i, j]` (n = 2) or `bodies: [i]` (n = 1, a moving body). */
int rb_ld_load_body_refs(loader *L, const yaml_node_t *map, int n, int *b)
{
    yaml_node_t *v = rb_yaml_find(&L->y, map, "bodies");
    if (!v) return rb_yaml_fail(&L->y, map, "missing required key 'bodies'");
    if (v->type != YAML_SEQUENCE_NODE)
        return rb_yaml_fail(&L->y, v, "key 'bodies': expected a list of %d body name%s (got %s)", n,
                            n > 1 ? "s" : "", rb_yaml_got(&L->y, v));
    if (rb_yaml_seq_len(v) != n)
        return rb_yaml_fail(&L->y, v, "key 'bodies': expected %d body name%s (got %d)", n,
                            n > 1 ? "s" : "", rb_yaml_seq_len(v));
    for (int k = 0; k < n; k++) {
        yaml_node_t *it = rb_yaml_seq_item(&L->y, v, k);
        char label[48];
        const char *nm = NULL;
        snprintf(label, sizeof label, "key 'bodies', item %d", k + 1);
        if (rb_yaml_str(&L->y, it, label, &nm) < 0) return -1;
        b[k] = rb_spec_find_body(L->s, nm);
        if (b[k] == -2) return rb_yaml_fail(&L->y, it, "unknown body '%s'", nm);
        if (n == 1 && b[k] == RB_GROUND)
            return rb_yaml_fail(&L->y, it,
                                "key 'bodies': a point load needs a moving body (got '%s')", nm);
        if (k == 1 && b[1] == b[0])
            return rb_yaml_fail(&L->y, it, "key 'bodies': both ends are '%s'", nm);
    }
    return 0;
}

/* Side c ('i' or 'j') of an axis: axis_c, or q_c with axis = unit(q_c - point_c). */
int rb_ld_load_axis(loader *L, const yaml_node_t *map, char c, const double *P, int hasP,
                    double a[3])
{
    char ka[8], kq[8], kp[12];
    snprintf(ka, sizeof ka, "axis_%c", c);
    snprintf(kq, sizeof kq, "q_%c", c);
    snprintf(kp, sizeof kp, "point_%c", c);
    yaml_node_t *av = rb_yaml_find(&L->y, map, ka), *qv = rb_yaml_find(&L->y, map, kq);
    if (av && qv)
        return rb_yaml_fail(&L->y, rb_yaml_find_key(&L->y, map, kq),
                            "give either '%s' or '%s', not both", ka, kq);
    if (!av && !qv) return rb_yaml_fail(&L->y, map, "missing required key '%s' (or '%s')", ka, kq);
    if (av) return rb_ld_get_dir(L, map, ka, 1, a) < 0 ? -1 : 0;
    double Q[3];
    if (rb_yaml_get_vec(&L->y, map, kq, 3, 1, Q) < 0) return -1;
    if (!hasP)
        return rb_yaml_fail(&L->y, rb_yaml_find_key(&L->y, map, kq), "key '%s' needs '%s'", kq, kp);
    v3_sub(a, Q, P);
    if (v3_normalize(a) < 1e-12)
        return rb_yaml_fail(&L->y, qv, "key '%s': coincides with '%s', so the axis is undefined",
                            kq, kp);
    return 0;
}

/* A unit vector perpendicular to a: the coordinate axis least aligned with a, orthogonalised. */
static void any_perp(const double a[3], double h[3])
{
    int m = 0;
    for (int k = 1; k < 3; k++)
        if (fabs(a[k]) < fabs(a[m])) m = k;
    v3_zero(h);
    h[m] = 1.0;
    v3_axpy(h, -v3_dot(h, a), a);
    v3_normalize(h);
}

static void body_rot(const loader *L, int b, double A[9])
{
    if (b == RB_GROUND)
        m3_identity(A);
    else
        quat_to_mat(A, L->s->body[b].p0);
}

/* h given on body `from`, carried to body `to` through the initial pose, made perpendicular
 * to a (the axis on `to`). */
static void carry_ref(const loader *L, int from, int to, const double h[3], const double a[3],
                      double out[3])
{
    double A[9], w[3];
    body_rot(L, from, A);
    m3_mulv(w, A, h);
    body_rot(L, to, A);
    m3_tmulv(out, A, w);
    v3_axpy(out, -v3_dot(out, a), a);
    if (v3_normalize(out) < 1e-6) any_perp(a, out);
}

/* ref_i / ref_j: given ones lose their axial component; a missing one is carried from the
 * other side through the initial pose, so the initial relative angle about the axis is zero. */
int rb_ld_load_refs(loader *L, const yaml_node_t *map, int bi, int bj, const double ai[3],
                    const double aj[3], double hi[3], double hj[3])
{
    int has[2];
    const char *keys[2] = {"ref_i", "ref_j"};
    const double *ax[2] = {ai, aj};
    double *h[2] = {hi, hj};
    for (int s = 0; s < 2; s++) {
        if ((has[s] = rb_ld_get_dir(L, map, keys[s], 0, h[s])) < 0) return -1;
        if (!has[s]) continue;
        v3_axpy(h[s], -v3_dot(h[s], ax[s]), ax[s]);
        if (v3_normalize(h[s]) < 1e-6)
            return rb_yaml_fail(
                &L->y, rb_yaml_find(&L->y, map, keys[s]),
                "key '%s': parallel to the axis (a reference must be perpendicular)", keys[s]);
    }
    if (!has[0] && !has[1]) any_perp(ai, hi);
    if (!has[0] && has[1])
        carry_ref(L, bj, bi, hj, ai, hi);
    else if (!has[1])
        carry_ref(L, bi, bj, hi, aj, hj);
    return 0;
}
