/* load_laws.c: the model loader's force-deformation laws: linear, polynomial and tabulated, with
 * damping (format: config/models/README.md; the loader's files: load_internal.h). */
#include "load_internal.h"

/* ---- laws ------------------------------------------------------------------------------------ */

static const char *const law_types[] = {"linear", "polynomial", "pchip", "pwl", NULL};
static const char *const law_keys[] = {"name",    "type",      "k",        "coef", "table",
                                       "damping", "clearance", "variants", NULL};
static const char *const law_keys_linear[] = {"name",      "type",     "k", "damping",
                                              "clearance", "variants", NULL};
static const char *const law_keys_poly[] = {"name",      "type",     "coef", "damping",
                                            "clearance", "variants", NULL};
static const char *const law_keys_table[] = {"name",      "type",     "table", "damping",
                                             "clearance", "variants", NULL};
static const char *const damping_keys[] = {"b", "c", NULL};

/* A pchip/pwl table [[x0, f0], [x1, f1], ...], x strictly increasing, into new arrays. */
static int load_table(loader *L, const yaml_node_t *v, int *npts, double **xs, double **fs)
{
    if (v->type != YAML_SEQUENCE_NODE)
        return rb_yaml_fail(&L->y, v, "key 'table': expected a list of points [x, f] (got %s)",
                            rb_yaml_got(&L->y, v));
    int n = rb_yaml_seq_len(v);
    if (n < 2)
        return rb_yaml_fail(&L->y, v, "key 'table': expected at least 2 points [x, f] (got %d)", n);
    double *x = malloc((size_t)n * sizeof *x), *f = malloc((size_t)n * sizeof *f);
    if (!x || !f) {
        free(x);
        free(f);
        return rb_yaml_oom(&L->y, v);
    }
    for (int k = 0; k < n; k++) {
        yaml_node_t *pt = rb_yaml_seq_item(&L->y, v, k);
        char label[64];
        snprintf(label, sizeof label, "key 'table', item %d", k + 1);
        int bad = 0;
        if (pt->type != YAML_SEQUENCE_NODE)
            bad = rb_yaml_fail(&L->y, pt, "%s: expected a point [x, f] (got %s)", label,
                               rb_yaml_got(&L->y, pt));
        else if (rb_yaml_seq_len(pt) != 2)
            bad = rb_yaml_fail(&L->y, pt, "%s: expected 2 numbers [x, f] (got %d)", label,
                               rb_yaml_seq_len(pt));
        else if (rb_yaml_num(&L->y, rb_yaml_seq_item(&L->y, pt, 0), label, RB_YAML_ANY, &x[k]) <
                     0 ||
                 rb_yaml_num(&L->y, rb_yaml_seq_item(&L->y, pt, 1), label, RB_YAML_ANY, &f[k]) < 0)
            bad = -1;
        else if (k > 0 && !(x[k] > x[k - 1]))
            bad = rb_yaml_fail(&L->y, pt, "%s: x = %g is not greater than the previous x = %g",
                               label, x[k], x[k - 1]);
        else if (k == 0 && x[0] == 0.0 && f[0] != 0.0) /* odd extension: f(0) must be 0 */
            bad = rb_yaml_fail(&L->y, pt,
                               "%s: a table starting at x = 0 must have f = 0 there (got %g)",
                               label, f[0]);
        if (bad) {
            free(x);
            free(f);
            return -1;
        }
    }
    *npts = n;
    *xs = x;
    *fs = f;
    return 0;
}

/* A law's fields (a `laws:` item, or an inline law map named `name`). *out = its index. */
static int load_law_fields(loader *L, const yaml_node_t *map, const char *name, int is_inline,
                           int *out)
{
    int type = 0;
    if (is_inline) {
        if (rb_yaml_check_keys(&L->y, map, "in law", law_keys) < 0) return -1;
        yaml_node_t *k = rb_yaml_find_key(&L->y, map, "name");
        if (k)
            return rb_yaml_fail(
                &L->y, k, "key 'name' is not allowed in an inline law (it is named '%s')", name);
        if (rb_ld_check_free_name(L, K_LAW, name, map, NULL) < 0) return -1;
    }
    if (rb_yaml_get_enum(&L->y, map, "type", 1, law_types, &type) < 0) return -1;
    const char *const *keys = type == 0   ? law_keys_linear
                              : type == 1 ? law_keys_poly
                                          : law_keys_table;
    char what[32];
    snprintf(what, sizeof what, "a %s law", law_types[type]);
    if (rb_yaml_check_type_keys(&L->y, map, keys, what) < 0) return -1;

    double k = 0, coef[RB_LAW_POLY_MAX] = {0}, damp = 0, gap = 0;
    int ncoef = 0, damping = RB_DAMP_PROPORTIONAL, npts = 0;
    double *x = NULL, *f = NULL;
    if (type == 0 && rb_yaml_get_num(&L->y, map, "k", 1, RB_YAML_NONNEG, &k) < 0) return -1;
    if (type == 1) {
        yaml_node_t *v = rb_yaml_find(&L->y, map, "coef");
        if (!v) return rb_yaml_fail(&L->y, map, "missing required key 'coef'");
        if (v->type != YAML_SEQUENCE_NODE)
            return rb_yaml_fail(&L->y, v, "key 'coef': expected a list of numbers (got %s)",
                                rb_yaml_got(&L->y, v));
        ncoef = rb_yaml_seq_len(v);
        if (ncoef < 1 || ncoef > RB_LAW_POLY_MAX)
            return rb_yaml_fail(&L->y, v, "key 'coef': expected 1 to %d numbers (got %d)",
                                RB_LAW_POLY_MAX, ncoef);
        for (int i = 0; i < ncoef; i++) {
            char label[64];
            snprintf(label, sizeof label, "key 'coef', item %d", i + 1);
            if (rb_yaml_num(&L->y, rb_yaml_seq_item(&L->y, v, i), label, RB_YAML_ANY, &coef[i]) < 0)
                return -1;
        }
    }
    yaml_node_t *dv = rb_yaml_find(&L->y, map, "damping");
    if (dv) {
        if (dv->type != YAML_MAPPING_NODE)
            return rb_yaml_fail(&L->y, dv,
                                "key 'damping': expected a mapping {b: ...} or {c: ...} (got %s)",
                                rb_yaml_got(&L->y, dv));
        if (rb_yaml_check_keys(&L->y, dv, "in damping", damping_keys) < 0) return -1;
        int hb = rb_yaml_find(&L->y, dv, "b") != NULL, hc = rb_yaml_find(&L->y, dv, "c") != NULL;
        if (hb && hc)
            return rb_yaml_fail(
                &L->y, rb_yaml_find_key(&L->y, dv, "c"),
                "key 'damping': give 'b' (stiffness-proportional) or 'c' (constant), not "
                "both");
        if (!hb && !hc)
            return rb_yaml_fail(&L->y, dv,
                                "key 'damping': give 'b' (stiffness-proportional) or 'c' "
                                "(constant)");
        if (rb_yaml_get_num(&L->y, dv, hb ? "b" : "c", 1, RB_YAML_NONNEG, &damp) < 0) return -1;
        damping = hb ? RB_DAMP_PROPORTIONAL : RB_DAMP_CONSTANT;
    }
    if (rb_yaml_get_num(&L->y, map, "clearance", 0, RB_YAML_NONNEG, &gap) < 0) return -1;
    if (type >= 2) {
        yaml_node_t *v = rb_yaml_find(&L->y, map, "table");
        if (!v) return rb_yaml_fail(&L->y, map, "missing required key 'table'");
        if (load_table(L, v, &npts, &x, &f) < 0) return -1;
    }

    rb_law *law = rb_spec_add_law(L->s, name, type); /* enum rb_law_kind in law_types order */
    if (!law || (npts && rb_law_set_table(law, npts, x, f) != 0)) {
        free(x);
        free(f);
        return rb_yaml_oom(&L->y, map);
    }
    free(x);
    free(f);
    law->k = k;
    law->ncoef = ncoef;
    memcpy(law->coef, coef, sizeof coef);
    law->damping = damping;
    law->damp = damp;
    law->gap = gap;
    law->src_line = rb_yaml_line(map);
    law->src_col = rb_yaml_col(map);
    *out = L->s->nlaw - 1;
    return 0;
}

int rb_ld_load_law(loader *L, const yaml_node_t *map, int item)
{
    const char *name = NULL;
    int idx;
    if (rb_ld_elem_begin(L, map, "laws", item, K_LAW, law_keys, &name) < 0) return -1;
    return load_law_fields(L, map, name, 0, &idx);
}

/* A law named in `laws:`, or an inline map creating the law "<owner>.<suffix>". */
int rb_ld_law_ref(loader *L, const yaml_node_t *v, const char *key, const char *owner,
                  const char *suffix, int *out)
{
    if (v->type == YAML_MAPPING_NODE) {
        char name[2 * RB_NAME_MAX];
        snprintf(name, sizeof name, "%s.%s", owner, suffix);
        if (strlen(name) >= RB_NAME_MAX)
            return rb_yaml_fail(&L->y, v,
                                "key '%s': the inline law name '%s' is longer than %d characters",
                                key, name, RB_NAME_MAX - 1);
        char where[sizeof L->y.where];
        memcpy(where, L->y.where, sizeof where);
        snprintf(L->y.where, sizeof L->y.where, "law '%s': ", name);
        int r = load_law_fields(L, v, name, 1, out);
        memcpy(L->y.where, where, sizeof where);
        return r;
    }
    if (!rb_yaml_is_scalar(v) || v->data.scalar.length == 0)
        return rb_yaml_fail(&L->y, v,
                            "key '%s': expected a law name or an inline law mapping (got %s)", key,
                            rb_yaml_got(&L->y, v));
    *out = rb_spec_find_law(L->s, rb_yaml_text(v));
    if (*out < 0) return rb_yaml_fail(&L->y, v, "unknown law %s", rb_yaml_got(&L->y, v));
    return 0;
}
