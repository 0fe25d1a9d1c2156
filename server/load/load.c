/* load.c: the YAML model loader (format: config/models/README.md).
 *
 * Why libyaml and not libcyaml: libcyaml maps YAML straight onto C structs and drops the source
 * positions once loading is done, so the semantic errors found afterwards (an unknown body name,
 * a negative mass, a duplicate joint) could not point to a line and column. libyaml's document
 * API (yaml_parser_load) keeps a start_mark on every node, so every error here, syntactic or
 * semantic, names file:line:col of the node at fault.
 *
 * The loader checks what one element can tell on its own (types, signs, lengths, names that
 * must exist); whole-model checks (SPD inertia, redundant constraints, ...) are rb_model_compile's.
 * Sections are read in a fixed order (model, integrator, inputs, mirror, laws, bodies, joints,
 * forces) whatever their order in the file, so a joint may name a body defined below it.
 */
#include "rb_load.h"
#include "rb_math.h"
#include "rb_yaml.h"

#include <ctype.h>
#include <errno.h>
#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <yaml.h>

static const double pi = 3.14159265358979323846;

/* The largest mass and inertia a body may have (config/models/README.md): far above any vehicle
 * (a loaded ship is about 1e8 kg), far below where m g or the inertia forces overflow. */
#define RB_MAX_MASS    1e9
#define RB_MAX_INERTIA 1e15

typedef struct loader {
    rb_yreader y; /* the document, its path, the error and its prefix (rb_yaml.h) */
    rb_spec *s;
    char from[RB_NAME_MAX], to[RB_NAME_MAX]; /* mirror suffixes */
    const char *variant;                     /* requested variant, NULL: the file's default */
    int nvariant;                            /* variants the file declares */
    char variants[16][RB_NAME_MAX];
    int selected; /* index of the variant in use, -1: none */
    /* the names defined so far, per kind (enum kind): an open-addressing hash set of indices
     * into the spec's arrays, so that checking a new name costs O(1), not O(elements) (a file
     * of 32000 bodies took 3.7 s) */
    struct name_set {
        int *slot; /* index + 1, 0: empty */
        size_t cap;
        int n; /* elements of the spec's array inserted so far */
    } names[4];
} loader;

_Static_assert(RB_YAML_NAME_MAX == RB_NAME_MAX, "names: the YAML reader and the engine agree");

/* ---- nodes, messages, scalars: rb_yaml.h (server/yaml/node.c) ---------------------------- */

/* A 3-vector normalised to a unit direction; the zero vector is an error. */
static int get_dir(loader *L, const yaml_node_t *map, const char *key, int req, double *out)
{
    int r = rb_yaml_get_vec(&L->y, map, key, 3, req, out);
    if (r <= 0) return r;
    if (v3_normalize(out) < 1e-12)
        return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, map, key),
                            "key '%s': expected a direction (got the zero vector)", key);
    return 1;
}

/* ---- names ----------------------------------------------------------------------------------- */

enum kind { K_LAW = 0, K_BODY, K_JOINT, K_FORCE };
static const char *const kind_name[] = {"law", "body", "joint", "force"};

static uint64_t name_hash(const char *name)
{
    uint64_t h = 1469598103934665603u; /* FNV-1a */
    for (const unsigned char *c = (const unsigned char *)name; *c; c++)
        h = (h ^ *c) * 1099511628211u;
    return h;
}

/* The name of element k of that kind. */
static const char *elem_name(const rb_spec *s, int kind, int k)
{
    switch (kind) {
    case K_LAW:
        return s->law[k].name;
    case K_BODY:
        return s->body[k].name;
    case K_JOINT:
        return s->joint[k].name;
    default:
        return s->force[k].name;
    }
}
static int elem_count(const rb_spec *s, int kind)
{
    return kind == K_LAW     ? s->nlaw
           : kind == K_BODY  ? s->nbody
           : kind == K_JOINT ? s->njoint
                             : s->nforce;
}
static void elem_src(const rb_spec *s, int kind, int k, int *line, int *col)
{
    switch (kind) {
    case K_LAW:
        *line = s->law[k].src_line, *col = s->law[k].src_col;
        break;
    case K_BODY:
        *line = s->body[k].src_line, *col = s->body[k].src_col;
        break;
    case K_JOINT:
        *line = s->joint[k].src_line, *col = s->joint[k].src_col;
        break;
    default:
        *line = s->force[k].src_line, *col = s->force[k].src_col;
    }
}

/* Index of the element of that kind and name in the set, or -1; the set is brought up to date
 * with the spec's array first (every element inserted once). -2 when out of memory. */
static int name_lookup(loader *L, int kind, const char *name)
{
    struct name_set *ns = &L->names[kind];
    int total = elem_count(L->s, kind);
    if ((size_t)total * 2 + 2 > ns->cap) { /* grow to keep the load under 1/2, rehash */
        size_t cap = ns->cap ? ns->cap : 64;
        while ((size_t)total * 2 + 2 > cap)
            cap *= 2;
        int *slot = calloc(cap, sizeof *slot);
        if (!slot) return -2;
        free(ns->slot);
        ns->slot = slot, ns->cap = cap, ns->n = 0;
    }
    for (; ns->n < total; ns->n++) {
        size_t i = (size_t)name_hash(elem_name(L->s, kind, ns->n)) & (ns->cap - 1);
        while (ns->slot[i])
            i = (i + 1) & (ns->cap - 1);
        ns->slot[i] = ns->n + 1;
    }
    for (size_t i = (size_t)name_hash(name) & (ns->cap - 1); ns->slot[i];
         i = (i + 1) & (ns->cap - 1))
        if (!strcmp(elem_name(L->s, kind, ns->slot[i] - 1), name)) return ns->slot[i] - 1;
    return -1;
}

static void loader_free_names(loader *L)
{
    for (int k = 0; k < 4; k++)
        free(L->names[k].slot), L->names[k].slot = NULL, L->names[k].cap = 0;
}

/* Where an element of that kind and name was defined, or 0. */
static int defined_at(loader *L, int kind, const char *name, int *line, int *col)
{
    int k = name_lookup(L, kind, name);
    if (k < 0) return 0;
    elem_src(L->s, kind, k, line, col);
    return 1;
}

/* A new element's name must be free. `mirror_of` is the original's name for mirrored copies. */
static int check_free_name(loader *L, int kind, const char *name, const yaml_node_t *at,
                           const char *mirror_of)
{
    int line = 0, col = 0;
    if (kind == K_BODY && (!strcmp(name, "ground") || !strcmp(name, "world")))
        return rb_yaml_fail_raw(&L->y, at, "body name '%s' is reserved for the fixed frame", name);
    if (name_lookup(L, kind, name) == -2) return rb_yaml_oom(&L->y, at);
    if (!defined_at(L, kind, name, &line, &col)) return 0;
    if (mirror_of)
        return rb_yaml_fail(
            &L->y, at, "mirrored name '%s' is already taken (first defined at line %d, col %d)",
            name, line, col);
    return rb_yaml_fail_raw(&L->y, at, "duplicate %s name '%s' (first defined at line %d, col %d)",
                            kind_name[kind], name, line, col);
}

/* Trailing `from` replaced by `to`, else `to` appended. -1 when the result is too long. */
static int mirror_name(const loader *L, const char *name, char out[RB_NAME_MAX])
{
    size_t n = strlen(name), nf = strlen(L->from), nt = strlen(L->to);
    size_t base = (n >= nf && !strcmp(name + n - nf, L->from)) ? n - nf : n;
    if (base + nt >= RB_NAME_MAX) return -1;
    memcpy(out, name, base);
    memcpy(out + base, L->to, nt + 1);
    return 0;
}

/* The mirrored body when one of that name exists, else the body itself (the chassis). */
static int mirror_body(const loader *L, int b)
{
    char nm[RB_NAME_MAX];
    if (b == RB_GROUND || mirror_name(L, L->s->body[b].name, nm) < 0) return b;
    int m = rb_spec_find_body(L->s, nm);
    return m >= 0 ? m : b;
}

/* The mirrored copy of an element on bodies (bi, bj) must not join a body to itself. */
static int check_mirror_ends(loader *L, const yaml_node_t *map, int bi, int bj)
{
    int mi = mirror_body(L, bi), mj = mirror_body(L, bj);
    if (mi != mj) return 0;
    return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, map, "mirror"),
                        "the mirrored copy would join '%s' to itself",
                        mi == RB_GROUND ? "ground" : L->s->body[mi].name);
}

/* Read `mirror: true` and check the copy's name. mname is filled when the flag is set. */
static int get_mirror(loader *L, const yaml_node_t *map, int kind, const char *name,
                      char mname[RB_NAME_MAX], int *mirror)
{
    *mirror = 0;
    if (rb_yaml_get_bool(&L->y, map, "mirror", mirror) < 0) return -1;
    if (!*mirror) return 0;
    yaml_node_t *v = rb_yaml_find(&L->y, map, "mirror");
    if (mirror_name(L, name, mname) < 0)
        return rb_yaml_fail(&L->y, v, "the mirrored name of '%s' is longer than %d characters",
                            name, RB_NAME_MAX - 1);
    return check_free_name(L, kind, mname, v, name);
}

/* Mirror map S = diag(1, -1, 1) on a vector; -S on a pseudo-vector (angular velocity, torque). */
static void mirror_vec(double *v)
{
    v[1] = -v[1];
}
static void mirror_pseudo(double *v)
{
    v[0] = -v[0], v[2] = -v[2];
}

/* Common start of a list element: a mapping with known keys and a valid, free name. Sets the
 * message prefix to "<kind> '<name>': ". */
static int elem_begin(loader *L, const yaml_node_t *map, const char *section, int item, int kind,
                      const char *const *keys, const char **name)
{
    L->y.where[0] = 0;
    if (map->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, map, "%s, item %d: expected a mapping (got %s)", section,
                            item + 1, rb_yaml_got(&L->y, map));
    char in[32];
    snprintf(in, sizeof in, "in %s", kind_name[kind]);
    if (rb_yaml_check_keys(&L->y, map, in, keys) < 0) return -1;
    yaml_node_t *nv = rb_yaml_find(&L->y, map, "name");
    if (!nv) {
        snprintf(L->y.where, sizeof L->y.where, "%s, item %d: ", section, item + 1);
        return rb_yaml_fail(&L->y, map, "missing required key 'name'");
    }
    if (rb_yaml_name(&L->y, nv, "key 'name'", name) < 0) return -1;
    snprintf(L->y.where, sizeof L->y.where, "%s '%s': ", kind_name[kind], *name);
    return check_free_name(L, kind, *name, nv, NULL);
}

/* ---- variants ------------------------------------------------------------------------------ */

static int variant_index(const loader *L, const char *name)
{
    for (int k = 0; k < L->nvariant; k++)
        if (!strcmp(L->variants[k], name)) return k;
    return -1;
}

/* A variant name node: its index, or -1 with the error filled. */
static int variant_node(loader *L, const yaml_node_t *n, const char *label)
{
    const char *name = NULL;
    if (rb_yaml_name(&L->y, n, label, &name) < 0) return -1;
    int k = variant_index(L, name);
    if (k < 0) {
        char list[256];
        list[0] = 0;
        for (int q = 0, used = 0; q < L->nvariant && used < (int)sizeof list; q++)
            used += snprintf(list + used, sizeof list - (size_t)used, "%s%s", q ? ", " : "",
                             L->variants[q]);
        return rb_yaml_fail(&L->y, n, "unknown variant '%s' (declared variants: %s)", name,
                            L->nvariant ? list : "none");
    }
    return k;
}

/* 1 when a list element belongs to the selected variant (no `variants:` key: always), 0 when
 * it does not, -1 on a bad `variants:` list. */
static int in_variant(loader *L, const yaml_node_t *item, const char *section, int k)
{
    if (!item || item->type != YAML_MAPPING_NODE) return 1; /* the element loader reports it */
    yaml_node_t *v = rb_yaml_find(&L->y, item, "variants");
    if (!v) return 1;
    snprintf(L->y.where, sizeof L->y.where, "%s, item %d: ", section, k + 1);
    if (v->type != YAML_SEQUENCE_NODE || rb_yaml_seq_len(v) == 0)
        return rb_yaml_fail(&L->y, v, "key 'variants': expected a list of variant names (got %s)",
                            rb_yaml_got(&L->y, v));
    int use = 0;
    for (int q = 0; q < rb_yaml_seq_len(v); q++) {
        int idx = variant_node(L, rb_yaml_seq_item(&L->y, v, q), "key 'variants'");
        if (idx < 0) return -1;
        if (idx == L->selected) use = 1;
    }
    L->y.where[0] = 0;
    return use;
}

/* Top-level `variants: {names: [...], default: name}` and the choice of the variant. */
static int load_variants(loader *L, const yaml_node_t *root)
{
    static const char *const keys[] = {"names", "default", NULL};
    yaml_node_t *v = rb_yaml_find(&L->y, root, "variants");
    L->selected = -1;
    snprintf(L->y.where, sizeof L->y.where, "variants: ");
    if (!v || rb_yaml_is_null(v)) {
        L->y.where[0] = 0;
        if (L->variant && L->variant[0])
            return rb_error_set(L->y.err, L->y.path, 0, 0,
                                "variant '%s' asked for, but the model declares no variants",
                                L->variant);
        return 0;
    }
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail_raw(&L->y, v,
                                "key 'variants': expected a mapping {names: [...], default: ...} "
                                "(got %s)",
                                rb_yaml_got(&L->y, v));
    if (rb_yaml_check_keys(&L->y, v, "in variants", keys) < 0) return -1;
    yaml_node_t *names = rb_yaml_find(&L->y, v, "names");
    if (!names) return rb_yaml_fail(&L->y, v, "missing required key 'names'");
    if (names->type != YAML_SEQUENCE_NODE || rb_yaml_seq_len(names) == 0 ||
        rb_yaml_seq_len(names) > 16)
        return rb_yaml_fail(&L->y, names, "key 'names': expected a list of 1 to 16 names (got %s)",
                            rb_yaml_got(&L->y, names));
    for (int k = 0; k < rb_yaml_seq_len(names); k++) {
        const char *name = NULL;
        yaml_node_t *n = rb_yaml_seq_item(&L->y, names, k);
        if (rb_yaml_name(&L->y, n, "key 'names'", &name) < 0) return -1;
        if (variant_index(L, name) >= 0)
            return rb_yaml_fail(&L->y, n, "duplicate variant '%s'", name);
        snprintf(L->variants[L->nvariant++], RB_NAME_MAX, "%s", name);
    }
    yaml_node_t *dv = rb_yaml_find(&L->y, v, "default");
    int def = 0;
    if (dv && (def = variant_node(L, dv, "key 'default'")) < 0) return -1;
    if (L->variant && L->variant[0]) {
        L->selected = variant_index(L, L->variant);
        if (L->selected < 0) {
            char list[256];
            list[0] = 0;
            for (int q = 0, used = 0; q < L->nvariant && used < (int)sizeof list; q++)
                used += snprintf(list + used, sizeof list - (size_t)used, "%s%s", q ? ", " : "",
                                 L->variants[q]);
            return rb_error_set(L->y.err, L->y.path, rb_yaml_line(names), rb_yaml_col(names),
                                "unknown variant '%s' (this model has: %s)", L->variant, list);
        }
    } else {
        L->selected = def;
    }
    snprintf(L->s->variant, sizeof L->s->variant, "%s", L->variants[L->selected]);
    L->y.where[0] = 0;
    return 0;
}

/* Per-variant model of a joint: `models: {variant: ideal|bushing, ...}`. */
static int load_joint_models(loader *L, const yaml_node_t *map, int *model)
{
    yaml_node_t *v = rb_yaml_find(&L->y, map, "models");
    if (!v) return 0;
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, v,
                            "key 'models': expected a mapping {variant: ideal|bushing} (got %s)",
                            rb_yaml_got(&L->y, v));
    for (yaml_node_pair_t *p = v->data.mapping.pairs.start; p < v->data.mapping.pairs.top; p++) {
        yaml_node_t *kn = yaml_document_get_node(L->y.doc, p->key);
        yaml_node_t *vn = yaml_document_get_node(L->y.doc, p->value);
        int idx = variant_node(L, kn, "key 'models'");
        if (idx < 0) return -1;
        const char *t = NULL;
        if (rb_yaml_str(&L->y, vn, "key 'models'", &t) < 0) return -1;
        int mk = !strcmp(t, "ideal") ? RB_IDEAL : !strcmp(t, "bushing") ? RB_BUSHING : -1;
        if (mk < 0)
            return rb_yaml_fail(&L->y, vn, "key 'models': expected ideal or bushing (got %s)",
                                rb_yaml_got(&L->y, vn));
        if (idx == L->selected) *model = mk;
    }
    return 0;
}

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
        if (check_free_name(L, K_LAW, name, map, NULL) < 0) return -1;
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

static int load_law(loader *L, const yaml_node_t *map, int item)
{
    const char *name = NULL;
    int idx;
    if (elem_begin(L, map, "laws", item, K_LAW, law_keys, &name) < 0) return -1;
    return load_law_fields(L, map, name, 0, &idx);
}

/* A law named in `laws:`, or an inline map creating the law "<owner>.<suffix>". */
static int law_ref(loader *L, const yaml_node_t *v, const char *key, const char *owner,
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
        if (get_dir(L, v, "axis", 1, u) < 0) return -1;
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

static int load_body(loader *L, const yaml_node_t *map, int item)
{
    const char *name = NULL;
    if (elem_begin(L, map, "bodies", item, K_BODY, body_keys, &name) < 0) return -1;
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
    if (get_mirror(L, map, K_BODY, name, mname, &mirror) < 0) return -1;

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
    mirror_vec(m->r0);
    m->p0[1] = -m->p0[1]; /* A' = S A S: (e0, e1, e2, e3) -> (e0, -e1, e2, -e3) */
    m->p0[3] = -m->p0[3];
    static const double sgn[3] = {1, -1, 1}; /* J' = S J S */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            m->inertia[3 * i + j] *= sgn[i] * sgn[j];
    mirror_vec(m->v0);
    mirror_pseudo(m->w0);
    return 0;
}

/* ---- shared joint/force geometry ------------------------------------------------------------- */

/* `bodies: [i, j]` (n = 2) or `bodies: [i]` (n = 1, a moving body). */
static int load_body_refs(loader *L, const yaml_node_t *map, int n, int *b)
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
static int load_axis(loader *L, const yaml_node_t *map, char c, const double *P, int hasP,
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
    if (av) return get_dir(L, map, ka, 1, a) < 0 ? -1 : 0;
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
static int load_refs(loader *L, const yaml_node_t *map, int bi, int bj, const double ai[3],
                     const double aj[3], double hi[3], double hj[3])
{
    int has[2];
    const char *keys[2] = {"ref_i", "ref_j"};
    const double *ax[2] = {ai, aj};
    double *h[2] = {hi, hj};
    for (int s = 0; s < 2; s++) {
        if ((has[s] = get_dir(L, map, keys[s], 0, h[s])) < 0) return -1;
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

/* ---- drives ---------------------------------------------------------------------------------- */

static const char *const drive_keys[] = {"target", "direction", "type",  "value",
                                         "rate",   "amplitude", "omega", "phase",
                                         "input",  "gain",      NULL};
static const char *const drive_types[] = {"const", "ramp", "sine", "input", NULL};
static const char *const drive_targets[] = {"point", "length", "angle", NULL};
static const char *const drive_keys_type[4][8] = {
    {"target", "direction", "type", "value", NULL},
    {"target", "direction", "type", "value", "rate", NULL},
    {"target", "direction", "type", "value", "amplitude", "omega", "phase"},
    {"target", "direction", "type", "input", "value", "gain", NULL},
};

/* A drive. For joints (jtype >= 0, jmodel) also its target and direction; for forces
 * (jtype < 0) it only scales the actuator or the load. */
static int load_drive(loader *L, const yaml_node_t *v, int jtype, int jmodel, rb_drive *dr,
                      int *target, double dir[3])
{
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, v, "key 'drive': expected a mapping (got %s)",
                            rb_yaml_got(&L->y, v));
    if (rb_yaml_check_keys(&L->y, v, "in drive", drive_keys) < 0) return -1;
    if (jtype < 0) {
        yaml_node_t *k = rb_yaml_find_key(&L->y, v, "target");
        if (!k) k = rb_yaml_find_key(&L->y, v, "direction");
        if (k)
            return rb_yaml_fail(&L->y, k,
                                "key '%s' is not used by a force drive (it scales the actuator or "
                                "the load)",
                                rb_yaml_text(k));
    }
    int type;
    if (rb_yaml_get_enum(&L->y, v, "type", 1, drive_types, &type) < 0) return -1;
    const char *allowed[9] = {0};
    for (int k = 0; k < 8 && drive_keys_type[type][k]; k++)
        allowed[k] = drive_keys_type[type][k];
    char what[32];
    snprintf(what, sizeof what, "a%s %s drive", type == 3 ? "n" : "", drive_types[type]);
    if (rb_yaml_check_type_keys(&L->y, v, allowed, what) < 0) return -1;

    memset(dr, 0, sizeof *dr);
    dr->kind = RB_DRIVE_CONST + type;
    if (type == 0 && rb_yaml_get_num(&L->y, v, "value", 1, RB_YAML_ANY, &dr->a[0]) < 0) return -1;
    if (type == 1 && (rb_yaml_get_num(&L->y, v, "value", 0, RB_YAML_ANY, &dr->a[0]) < 0 ||
                      rb_yaml_get_num(&L->y, v, "rate", 1, RB_YAML_ANY, &dr->a[1]) < 0))
        return -1;
    if (type == 2 && (rb_yaml_get_num(&L->y, v, "value", 0, RB_YAML_ANY, &dr->a[0]) < 0 ||
                      rb_yaml_get_num(&L->y, v, "amplitude", 1, RB_YAML_ANY, &dr->a[1]) < 0 ||
                      rb_yaml_get_num(&L->y, v, "omega", 1, RB_YAML_ANY, &dr->a[2]) < 0 ||
                      rb_yaml_get_num(&L->y, v, "phase", 0, RB_YAML_ANY, &dr->a[3]) < 0))
        return -1;
    if (type == 3) {
        /* u = value + gain * input(t) */
        dr->a[1] = 1.0;
        if (rb_yaml_get_num(&L->y, v, "value", 0, RB_YAML_ANY, &dr->a[0]) < 0 ||
            rb_yaml_get_num(&L->y, v, "gain", 0, RB_YAML_ANY, &dr->a[1]) < 0)
            return -1;
        const char *in = NULL;
        if (rb_yaml_get_name(&L->y, v, "input", 1, &in) < 0) return -1;
        dr->channel = rb_spec_find_input(L->s, in);
        if (dr->channel < 0) {
            char list[256] = "none";
            for (int k = 0, used = 0; k < L->s->ninput && used < (int)sizeof list; k++)
                used += snprintf(list + used, sizeof list - (size_t)used, "%s%s", k ? ", " : "",
                                 L->s->input_name[k]);
            return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, v, "input"),
                                "unknown input '%s' (declared inputs: %s)", in, list);
        }
    }
    if (jtype < 0) return 0;

    if (rb_yaml_get_enum(&L->y, v, "target", 1, drive_targets, target) < 0) return -1;
    yaml_node_t *tv = rb_yaml_find(&L->y, v, "target");
    if (*target == RB_DRIVE_LENGTH && jtype != RB_JOINT_DISTANCE)
        return rb_yaml_fail(&L->y, tv, "drive target 'length' needs a distance joint");
    if (*target == RB_DRIVE_ANGLE &&
        ((jtype != RB_JOINT_REVOLUTE && jtype != RB_JOINT_CYLINDRICAL) || jmodel != RB_IDEAL))
        return rb_yaml_fail(&L->y, tv,
                            "drive target 'angle' needs an ideal revolute or cylindrical joint");
    if (*target == RB_DRIVE_POINT) return get_dir(L, v, "direction", 1, dir) < 0 ? -1 : 0;
    yaml_node_t *dk = rb_yaml_find_key(&L->y, v, "direction");
    if (dk) return rb_yaml_fail(&L->y, dk, "key 'direction' is only used with target: point");
    return 0;
}

/* The mirror image of an angle drive turns the other way about the mirrored axis. An input
 * drive keeps its sign: a steering input turns both sides the same way (config/models/README.md).
 */
static void mirror_angle_drive(rb_drive *dr)
{
    if (dr->kind == RB_DRIVE_CONST || dr->kind == RB_DRIVE_RAMP || dr->kind == RB_DRIVE_SINE) {
        dr->a[0] = -dr->a[0];
        dr->a[1] = -dr->a[1];
    }
}

/* ---- joints ---------------------------------------------------------------------------------- */

static const char *const joint_types[] = {"spherical",     "cylindrical", "revolute",
                                          "translational", "distance",    NULL};
static const char *const joint_models[] = {"ideal", "bushing", NULL};
static const char *const joint_keys[] = {
    "name",  "type",  "model",  "bodies", "point_i", "point_j", "axis_i",   "axis_j", "q_i", "q_j",
    "ref_i", "ref_j", "length", "laws",   "drive",   "mirror",  "variants", "models", NULL};
static const char *const joint_keys_spherical[] = {"name",    "type",     "model",  "bodies",
                                                   "point_i", "point_j",  "laws",   "drive",
                                                   "mirror",  "variants", "models", NULL};
static const char *const joint_keys_axis[] = {
    "name", "type",  "model", "bodies", "point_i", "point_j", "axis_i",   "axis_j", "q_i",
    "q_j",  "ref_i", "ref_j", "laws",   "drive",   "mirror",  "variants", "models", NULL};
static const char *const joint_keys_distance[] = {"name",    "type",     "model",  "bodies",
                                                  "point_i", "point_j",  "length", "drive",
                                                  "mirror",  "variants", NULL};
static const char *const dir_names[] = {"radial", "axial", "tilt", "torsion", NULL};
/* Bushing directions each joint type uses (bit RB_DIR_*), as rb.h defines them. */
static const unsigned dir_used[RB_JOINT_TYPE_COUNT] = {
    1u << RB_DIR_RADIAL,
    1u << RB_DIR_RADIAL | 1u << RB_DIR_TILT,
    1u << RB_DIR_RADIAL | 1u << RB_DIR_AXIAL | 1u << RB_DIR_TILT,
    1u << RB_DIR_RADIAL | 1u << RB_DIR_AXIAL | 1u << RB_DIR_TILT | 1u << RB_DIR_TORSION,
    0,
};

static int load_joint_laws(loader *L, const yaml_node_t *v, int type, const char *jname,
                           int law[RB_DIR_COUNT])
{
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, v, "key 'laws': expected a mapping {radial: ..., ...} (got %s)",
                            rb_yaml_got(&L->y, v));
    if (rb_yaml_check_keys(&L->y, v, "in laws", dir_names) < 0) return -1;
    if (v->data.mapping.pairs.top == v->data.mapping.pairs.start)
        return rb_yaml_fail(&L->y, v, "key 'laws': a bushing needs at least one law");
    const char *used[RB_DIR_COUNT + 1] = {0};
    for (int d = 0, n = 0; d < RB_DIR_COUNT; d++)
        if (dir_used[type] >> d & 1u) used[n++] = dir_names[d];
    for (int d = 0; d < RB_DIR_COUNT; d++) {
        yaml_node_t *lv = rb_yaml_find(&L->y, v, dir_names[d]);
        if (!lv) continue;
        if (!(dir_used[type] >> d & 1u)) {
            char list[64];
            rb_yaml_join(list, sizeof list, used);
            return rb_yaml_fail(&L->y, rb_yaml_find_key(&L->y, v, dir_names[d]),
                                "bushing direction '%s' is not used by a %s joint (it uses: %s)",
                                dir_names[d], joint_types[type], list);
        }
        if (law_ref(L, lv, dir_names[d], jname, dir_names[d], &law[d]) < 0) return -1;
    }
    return 0;
}

static int load_joint(loader *L, const yaml_node_t *map, int item)
{
    const char *name = NULL;
    if (elem_begin(L, map, "joints", item, K_JOINT, joint_keys, &name) < 0) return -1;
    int type = 0, model = RB_IDEAL, b[2];
    if (rb_yaml_get_enum(&L->y, map, "type", 1, joint_types, &type) < 0) return -1;
    if (rb_yaml_get_enum(&L->y, map, "model", 0, joint_models, &model) < 0) return -1;
    if (load_joint_models(L, map, &model) < 0) return -1;
    const char *const *keys = type == RB_JOINT_SPHERICAL  ? joint_keys_spherical
                              : type == RB_JOINT_DISTANCE ? joint_keys_distance
                                                          : joint_keys_axis;
    char what[48];
    snprintf(what, sizeof what, "a %s joint", joint_types[type]);
    if (rb_yaml_check_type_keys(&L->y, map, keys, what) < 0) return -1;
    if (model == RB_BUSHING && type == RB_JOINT_DISTANCE)
        return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, map, "model"),
                            "a distance joint is ideal only (got model %s)",
                            rb_yaml_got(&L->y, rb_yaml_find(&L->y, map, "model")));
    yaml_node_t *lk = rb_yaml_find_key(&L->y, map, "laws");
    if (model == RB_IDEAL && lk && !rb_yaml_find_key(&L->y, map, "models"))
        return rb_yaml_fail(&L->y, lk,
                            "key 'laws' needs model: bushing (or a bushing in `models`)");
    if (model == RB_BUSHING && !lk)
        return rb_yaml_fail(&L->y, map,
                            "missing required key 'laws' (a bushing needs at least one law)");
    if (load_body_refs(L, map, 2, b) < 0) return -1;

    double si[3], sj[3], ai[3] = {0, 0, 1}, aj[3] = {0, 0, 1}, hi[3] = {1, 0, 0}, hj[3] = {1, 0, 0},
                         length = -1.0, ddir[3] = {1, 0, 0};
    if (rb_yaml_get_vec(&L->y, map, "point_i", 3, 1, si) < 0 ||
        rb_yaml_get_vec(&L->y, map, "point_j", 3, 1, sj) < 0)
        return -1;
    if (type != RB_JOINT_SPHERICAL && type != RB_JOINT_DISTANCE) {
        if (load_axis(L, map, 'i', si, 1, ai) < 0 || load_axis(L, map, 'j', sj, 1, aj) < 0)
            return -1;
        if (load_refs(L, map, b[0], b[1], ai, aj, hi, hj) < 0) return -1;
    }
    if (rb_yaml_get_num(&L->y, map, "length", 0, RB_YAML_POSITIVE, &length) < 0) return -1;
    int law[RB_DIR_COUNT] = {-1, -1, -1, -1};
    if (lk && load_joint_laws(L, rb_yaml_find(&L->y, map, "laws"), type, name, law) < 0) return -1;
    if (model == RB_IDEAL) /* laws kept for the variants that make it a bushing */
        for (int q = 0; q < RB_DIR_COUNT; q++)
            law[q] = -1;
    rb_drive drive = {0};
    int target = RB_DRIVE_POINT;
    yaml_node_t *dv = rb_yaml_find(&L->y, map, "drive");
    if (dv && load_drive(L, dv, type, model, &drive, &target, ddir) < 0) return -1;
    char mname[RB_NAME_MAX];
    int mirror;
    if (get_mirror(L, map, K_JOINT, name, mname, &mirror) < 0) return -1;
    if (mirror && check_mirror_ends(L, map, b[0], b[1]) < 0) return -1;

    rb_joint *j = rb_spec_add_joint(L->s, name, type, model, b[0], b[1]);
    if (!j) return rb_yaml_oom(&L->y, map);
    v3_copy(j->si, si);
    v3_copy(j->sj, sj);
    v3_copy(j->ai, ai);
    v3_copy(j->aj, aj);
    v3_copy(j->hi, hi);
    v3_copy(j->hj, hj);
    j->length = length;
    j->drive = drive;
    j->drive_target = target;
    v3_copy(j->drive_dir, ddir);
    memcpy(j->law, law, sizeof law);
    j->src_line = rb_yaml_line(map);
    j->src_col = rb_yaml_col(map);
    if (!mirror) return 0;

    int k = L->s->njoint - 1;
    rb_joint *m = rb_spec_add_joint(L->s, mname, type, model, b[0], b[1]);
    if (!m) return rb_yaml_oom(&L->y, map);
    rb_joint orig = L->s->joint[k];
    *m = orig;
    memcpy(m->name, mname, sizeof mname);
    m->bi = mirror_body(L, orig.bi);
    m->bj = mirror_body(L, orig.bj);
    double *vecs[] = {m->si, m->sj, m->ai, m->aj, m->hi, m->hj, m->drive_dir};
    for (size_t v = 0; v < sizeof vecs / sizeof vecs[0]; v++)
        mirror_vec(vecs[v]);
    if (m->drive_target == RB_DRIVE_ANGLE) mirror_angle_drive(&m->drive);
    return 0;
}

/* ---- forces ---------------------------------------------------------------------------------- */

static const char *const force_types[] = {"tsda", "rsda", "point", "tire", NULL};
static const char *const force_keys_tire[] = {"name", "type",   "bodies",   "point_i", "axis_i",
                                              "tire", "mirror", "variants", NULL};
static const char *const tire_keys[] = {"model",
                                        "R1",
                                        "R2",
                                        "Kz",
                                        "zeta_z",
                                        "Cs",
                                        "Calpha",
                                        "Cgamma",
                                        "fr",
                                        "U0",
                                        "U1",
                                        "width",
                                        "mass",
                                        "v_eps",
                                        "relaxation_length",
                                        "relaxation_damping",
                                        "rolling_resistance_length",
                                        NULL};
static const char *const tire_models[] = {"ua", "fiala", NULL};

/* Tire parameters: the paper's data (Table 7, M6-M9) unless a key says otherwise. */
static int load_tire_params(loader *L, const yaml_node_t *v, rb_tire_params *p)
{
    rb_tire_params_paper(p, 0.0);
    if (!v) return 0;
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, v, "key 'tire': expected a mapping of tire parameters (got %s)",
                            rb_yaml_got(&L->y, v));
    if (rb_yaml_check_keys(&L->y, v, "in tire", tire_keys) < 0) return -1;
    int model = p->model == RB_TIRE_FIALA;
    if (rb_yaml_get_enum(&L->y, v, "model", 0, tire_models, &model) < 0) return -1;
    p->model = model ? RB_TIRE_FIALA : RB_TIRE_UA;
    if (rb_yaml_get_num(&L->y, v, "R1", 0, RB_YAML_POSITIVE, &p->R1) < 0 ||
        rb_yaml_get_num(&L->y, v, "R2", 0, RB_YAML_POSITIVE, &p->R2) < 0 ||
        rb_yaml_get_num(&L->y, v, "Kz", 0, RB_YAML_POSITIVE, &p->Kz) < 0 ||
        rb_yaml_get_num(&L->y, v, "zeta_z", 0, RB_YAML_NONNEG, &p->zeta_z) < 0 ||
        rb_yaml_get_num(&L->y, v, "Cs", 0, RB_YAML_POSITIVE, &p->Cs) < 0 ||
        rb_yaml_get_num(&L->y, v, "Calpha", 0, RB_YAML_POSITIVE, &p->Calpha) < 0 ||
        rb_yaml_get_num(&L->y, v, "Cgamma", 0, RB_YAML_NONNEG, &p->Cgamma) < 0 ||
        rb_yaml_get_num(&L->y, v, "fr", 0, RB_YAML_NONNEG, &p->fr) < 0 ||
        rb_yaml_get_num(&L->y, v, "U0", 0, RB_YAML_POSITIVE, &p->U0) < 0 ||
        rb_yaml_get_num(&L->y, v, "U1", 0, RB_YAML_POSITIVE, &p->U1) < 0 ||
        rb_yaml_get_num(&L->y, v, "width", 0, RB_YAML_POSITIVE, &p->width) < 0 ||
        rb_yaml_get_num(&L->y, v, "mass", 0, RB_YAML_POSITIVE, &p->mass) < 0 ||
        rb_yaml_get_num(&L->y, v, "v_eps", 0, RB_YAML_POSITIVE, &p->v_eps) < 0 ||
        rb_yaml_get_num(&L->y, v, "relaxation_length", 0, RB_YAML_NONNEG, &p->relax) < 0 ||
        rb_yaml_get_num(&L->y, v, "relaxation_damping", 0, RB_YAML_POSITIVE, &p->relax_damping) <
            0 ||
        rb_yaml_get_num(&L->y, v, "rolling_resistance_length", 0, RB_YAML_POSITIVE, &p->rr_length) <
            0)
        return -1;
    char msg[256];
    rb_tire_params chk = *p;
    if (chk.mass <= 0) chk.mass = 1.0; /* the compiler takes the wheel body's mass */
    if (rb_tire_check(&chk, msg, sizeof msg)) return rb_yaml_fail(&L->y, v, "%s", msg);
    return 0;
}

/* ---- roads ------------------------------------------------------------------------------------
 */

static const char *const road_keys[] = {"z0", "mu_scale", "bumps", "paper_bumps", "profile", NULL};
static const char *const bump_keys[] = {"shape",    "x0",    "length", "height",
                                        "y_center", "width", NULL};
static const char *const bump_shapes[] = {"one_minus_cos", "half_sine", NULL};

/* A `road:` mapping: base height, friction scale, bumps, the paper's ten bumps, a profile. */
static int load_road(loader *L, const yaml_node_t *v, rb_road *r)
{
    snprintf(L->y.where, sizeof L->y.where, "road: ");
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, v, "key 'road': expected a mapping (got %s)",
                            rb_yaml_got(&L->y, v));
    if (rb_yaml_check_keys(&L->y, v, "in road", road_keys) < 0) return -1;
    double z0 = 0.0, mu = 1.0;
    if (rb_yaml_get_num(&L->y, v, "z0", 0, RB_YAML_ANY, &z0) < 0 ||
        rb_yaml_get_num(&L->y, v, "mu_scale", 0, RB_YAML_POSITIVE, &mu) < 0)
        return -1;
    rb_road_free(r);
    rb_road_init(r, z0);
    r->mu_scale = mu;
    int paper = 0;
    if (rb_yaml_get_bool(&L->y, v, "paper_bumps", &paper) < 0) return -1;
    if (paper && rb_road_paper_bumps(r)) return rb_yaml_oom(&L->y, v);
    yaml_node_t *bv = rb_yaml_find(&L->y, v, "bumps");
    if (bv) {
        if (bv->type != YAML_SEQUENCE_NODE)
            return rb_yaml_fail(&L->y, bv, "key 'bumps': expected a list of bumps (got %s)",
                                rb_yaml_got(&L->y, bv));
        for (int k = 0; k < rb_yaml_seq_len(bv); k++) {
            yaml_node_t *b = rb_yaml_seq_item(&L->y, bv, k);
            if (b->type != YAML_MAPPING_NODE)
                return rb_yaml_fail(&L->y, b, "bumps, item %d: expected a mapping (got %s)", k + 1,
                                    rb_yaml_got(&L->y, b));
            if (rb_yaml_check_keys(&L->y, b, "in bump", bump_keys) < 0) return -1;
            rb_bump bump = {RB_BUMP_ONE_MINUS_COS, 0, 1, 0.1, 0, 0};
            int shape = 0;
            if (rb_yaml_get_enum(&L->y, b, "shape", 0, bump_shapes, &shape) < 0 ||
                rb_yaml_get_num(&L->y, b, "x0", 1, RB_YAML_ANY, &bump.x0) < 0 ||
                rb_yaml_get_num(&L->y, b, "length", 1, RB_YAML_POSITIVE, &bump.length) < 0 ||
                rb_yaml_get_num(&L->y, b, "height", 1, RB_YAML_ANY, &bump.height) < 0 ||
                rb_yaml_get_num(&L->y, b, "y_center", 0, RB_YAML_ANY, &bump.y_center) < 0 ||
                rb_yaml_get_num(&L->y, b, "width", 0, RB_YAML_ANY, &bump.width) < 0)
                return -1;
            bump.shape = shape ? RB_BUMP_HALF_SINE : RB_BUMP_ONE_MINUS_COS;
            if (rb_road_add_bump(r, &bump)) return rb_yaml_oom(&L->y, b);
        }
    }
    yaml_node_t *pv = rb_yaml_find(&L->y, v, "profile");
    if (pv) {
        if (pv->type != YAML_SEQUENCE_NODE || rb_yaml_seq_len(pv) < 2)
            return rb_yaml_fail(
                &L->y, pv, "key 'profile': expected a list of at least 2 points [x, z] (got %s)",
                rb_yaml_got(&L->y, pv));
        int n = rb_yaml_seq_len(pv);
        double *x = malloc(sizeof(double) * (size_t)n), *z = malloc(sizeof(double) * (size_t)n);
        if (!x || !z) {
            free(x), free(z);
            return rb_yaml_oom(&L->y, pv);
        }
        for (int k = 0; k < n; k++) {
            yaml_node_t *pt = rb_yaml_seq_item(&L->y, pv, k);
            int bad = 0;
            if (pt->type != YAML_SEQUENCE_NODE || rb_yaml_seq_len(pt) != 2)
                bad = rb_yaml_fail(&L->y, pt,
                                   "key 'profile', item %d: expected a point [x, z] (got %s)",
                                   k + 1, rb_yaml_got(&L->y, pt));
            else if (rb_yaml_num(&L->y, rb_yaml_seq_item(&L->y, pt, 0), "key 'profile'",
                                 RB_YAML_ANY, &x[k]) < 0 ||
                     rb_yaml_num(&L->y, rb_yaml_seq_item(&L->y, pt, 1), "key 'profile'",
                                 RB_YAML_ANY, &z[k]) < 0)
                bad = -1;
            else if (k > 0 && !(x[k] > x[k - 1]))
                bad =
                    rb_yaml_fail(&L->y, pt, "key 'profile', item %d: x = %g is not greater than %g",
                                 k + 1, x[k], x[k - 1]);
            if (bad) {
                free(x), free(z);
                return -1;
            }
        }
        int rc = rb_road_set_profile(r, n, x, z);
        free(x), free(z);
        if (rc) return rb_yaml_oom(&L->y, pv);
    }
    char msg[256];
    if (rb_road_check(r, msg, sizeof msg)) return rb_yaml_fail(&L->y, v, "%s", msg);
    L->y.where[0] = 0;
    return 0;
}
static const char *const force_keys[] = {"name",        "type",     "bodies",         "point_i",
                                         "point_j",     "axis_i",   "axis_j",         "q_i",
                                         "q_j",         "ref_i",    "ref_j",          "k",
                                         "c",           "length0",  "angle0",         "spring_law",
                                         "damper_law",  "actuator", "force",          "torque",
                                         "frame",       "drive",    "mirror",         "variants",
                                         "point_drive", "friction", "friction_speed", "tire",
                                         NULL};
static const char *const force_keys_tsda[] = {"name",       "type",       "bodies",      "point_i",
                                              "point_j",    "k",          "c",           "length0",
                                              "spring_law", "damper_law", "actuator",    "drive",
                                              "mirror",     "variants",   "point_drive", NULL};
static const char *const force_keys_rsda[] = {
    "name",   "type",     "bodies",     "point_i",        "point_j",  "axis_i",
    "axis_j", "q_i",      "q_j",        "ref_i",          "ref_j",    "k",
    "c",      "angle0",   "spring_law", "damper_law",     "actuator", "drive",
    "mirror", "variants", "friction",   "friction_speed", NULL};
static const char *const force_keys_point[] = {"name",   "type",     "bodies", "point_i",
                                               "force",  "torque",   "frame",  "drive",
                                               "mirror", "variants", NULL};
static const char *const frames[] = {"world", "body", NULL};

static int load_force(loader *L, const yaml_node_t *map, int item)
{
    const char *name = NULL;
    if (elem_begin(L, map, "forces", item, K_FORCE, force_keys, &name) < 0) return -1;
    int type = 0;
    if (rb_yaml_get_enum(&L->y, map, "type", 1, force_types, &type) < 0) return -1;
    const char *const *keys = type == RB_FORCE_TSDA   ? force_keys_tsda
                              : type == RB_FORCE_RSDA ? force_keys_rsda
                              : type == RB_FORCE_TIRE ? force_keys_tire
                                                      : force_keys_point;
    char what[32];
    snprintf(what, sizeof what, "a %s force", force_types[type]);
    if (rb_yaml_check_type_keys(&L->y, map, keys, what) < 0) return -1;

    rb_force f = {0};
    f.friction_speed = 1.0;
    v3_set(f.point_dir, 1, 0, 0);
    int b[2] = {RB_GROUND, RB_GROUND};
    v3_set(f.ai, 0, 0, 1);
    v3_set(f.aj, 0, 0, 1);
    v3_set(f.hi, 1, 0, 0);
    v3_set(f.hj, 1, 0, 0);
    f.length0 = -1.0;
    f.spring_law = f.damper_law = -1;
    int one_body = type == RB_FORCE_POINT || type == RB_FORCE_TIRE;
    if (load_body_refs(L, map, one_body ? 1 : 2, b) < 0) return -1;
    int has_pi = rb_yaml_get_vec(&L->y, map, "point_i", 3, type == RB_FORCE_TSDA, f.si);
    int has_pj =
        one_body ? 0 : rb_yaml_get_vec(&L->y, map, "point_j", 3, type == RB_FORCE_TSDA, f.sj);
    if (has_pi < 0 || has_pj < 0) return -1;
    if (type == RB_FORCE_RSDA) {
        if (load_axis(L, map, 'i', f.si, has_pi, f.ai) < 0 ||
            load_axis(L, map, 'j', f.sj, has_pj, f.aj) < 0)
            return -1;
        if (load_refs(L, map, b[0], b[1], f.ai, f.aj, f.hi, f.hj) < 0) return -1;
    }
    if (type == RB_FORCE_TIRE) {
        v3_set(f.ai, 0, 1, 0); /* the wheel's left (ISO wheel y axis), see rb_tire.h */
        if (get_dir(L, map, "axis_i", 0, f.ai) < 0 ||
            load_tire_params(L, rb_yaml_find(&L->y, map, "tire"), &f.tire) < 0)
            return -1;
    } else if (type != RB_FORCE_POINT) {
        if (rb_yaml_get_num(&L->y, map, "k", 0, RB_YAML_NONNEG, &f.k) < 0 ||
            rb_yaml_get_num(&L->y, map, "c", 0, RB_YAML_NONNEG, &f.c) < 0 ||
            rb_yaml_get_num(&L->y, map, "length0", 0, RB_YAML_NONNEG, &f.length0) < 0 ||
            rb_yaml_get_num(&L->y, map, "angle0", 0, RB_YAML_ANY, &f.angle0) < 0 ||
            rb_yaml_get_num(&L->y, map, "actuator", 0, RB_YAML_ANY, &f.actuator) < 0 ||
            rb_yaml_get_num(&L->y, map, "friction", 0, RB_YAML_NONNEG, &f.friction) < 0 ||
            rb_yaml_get_num(&L->y, map, "friction_speed", 0, RB_YAML_POSITIVE, &f.friction_speed) <
                0)
            return -1;
        yaml_node_t *sv = rb_yaml_find(&L->y, map, "spring_law"),
                    *dv = rb_yaml_find(&L->y, map, "damper_law");
        if (sv && law_ref(L, sv, "spring_law", name, "spring", &f.spring_law) < 0) return -1;
        if (dv && law_ref(L, dv, "damper_law", name, "damper", &f.damper_law) < 0) return -1;
        static const char *const acting[] = {"k",        "c",        "spring_law", "damper_law",
                                             "actuator", "friction", NULL};
        int any = 0;
        for (int k = 0; acting[k]; k++)
            any |= rb_yaml_find(&L->y, map, acting[k]) != NULL;
        if (!any)
            return rb_yaml_fail(&L->y, map,
                                "a %s force needs at least one of k, c, spring_law, damper_law, "
                                "actuator, friction",
                                force_types[type]);
        yaml_node_t *dk = rb_yaml_find_key(&L->y, map, "drive");
        if (dk && !rb_yaml_find(&L->y, map, "actuator") && !rb_yaml_find(&L->y, map, "friction"))
            return rb_yaml_fail(&L->y, dk,
                                "key 'drive' scales 'actuator' or 'friction', both missing");
    } else {
        if (rb_yaml_get_vec(&L->y, map, "force", 3, 0, f.force) < 0 ||
            rb_yaml_get_vec(&L->y, map, "torque", 3, 0, f.torque) < 0 ||
            rb_yaml_get_enum(&L->y, map, "frame", 0, frames, &f.body_frame) < 0)
            return -1;
        if (!rb_yaml_find(&L->y, map, "force") && !rb_yaml_find(&L->y, map, "torque"))
            return rb_yaml_fail(&L->y, map, "missing required key 'force' (or 'torque')");
    }
    yaml_node_t *drv = rb_yaml_find(&L->y, map, "drive");
    if (drv && load_drive(L, drv, -1, 0, &f.drive, NULL, NULL) < 0) return -1;
    yaml_node_t *pdv = rb_yaml_find(&L->y, map, "point_drive");
    if (pdv) { /* a driven attachment point on body i, as a joint's point drive */
        int target = RB_DRIVE_POINT;
        if (load_drive(L, pdv, RB_JOINT_DISTANCE, RB_IDEAL, &f.point_drive, &target, f.point_dir) <
            0)
            return -1;
        if (target != RB_DRIVE_POINT)
            return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, pdv, "target"),
                                "a tsda point_drive needs target: point");
    }
    char mname[RB_NAME_MAX];
    int mirror;
    if (get_mirror(L, map, K_FORCE, name, mname, &mirror) < 0) return -1;
    if (mirror && !one_body && check_mirror_ends(L, map, b[0], b[1]) < 0) return -1;

    for (int copy = 0; copy <= mirror; copy++) {
        rb_force *e = rb_spec_add_force(L->s, copy ? mname : name, type, b[0], b[1]);
        if (!e) return rb_yaml_oom(&L->y, map);
        char ename[RB_NAME_MAX];
        memcpy(ename, e->name, sizeof ename);
        *e = f; /* every parameter as loaded; then the identity of this element */
        memcpy(e->name, ename, sizeof ename);
        e->type = type;
        e->bi = b[0];
        e->bj = one_body ? RB_GROUND : b[1];
        e->tire_index = -1;
        e->src_line = rb_yaml_line(map);
        e->src_col = rb_yaml_col(map);
        if (!copy) continue;
        e->bi = mirror_body(L, b[0]);
        if (!one_body) e->bj = mirror_body(L, b[1]);
        double *vecs[] = {e->si, e->sj, e->ai, e->aj, e->hi, e->hj, e->force, e->point_dir};
        for (size_t v = 0; v < sizeof vecs / sizeof vecs[0]; v++)
            mirror_vec(vecs[v]);
        mirror_pseudo(e->torque);
        if (type == RB_FORCE_TIRE) { /* the spin axis keeps pointing to the wheel's left */
            v3_copy(e->ai, f.ai);
            mirror_pseudo(e->ai);
        }
        if (type == RB_FORCE_RSDA) { /* angles about a mirrored axis change sign */
            e->angle0 = -e->angle0;
            e->actuator = -e->actuator;
        }
    }
    return 0;
}

/* ---- top-level sections ---------------------------------------------------------------------- */

static const char *const top_keys[] = {"model",    "integrator", "inputs", "mirror",
                                       "laws",     "bodies",     "joints", "forces",
                                       "variants", "road",       NULL};
static const char *const model_keys[] = {"name",           "gravity",    "baumgarte",
                                         "regularization", "drift_warn", NULL};
static const char *const baumgarte_keys[] = {"alpha", "beta", NULL};
static const char *const integ_keys[] = {"table", "stages",        "min_stages", "max_stages",
                                         "dt",    "substeps",      "safety",     "rtol",
                                         "atol",  "recheck_every", NULL};
static const char *const mirror_keys[] = {"from", "to", NULL};

/* A mapping section (NULL when absent or empty). */
static int section_map(loader *L, const yaml_node_t *root, const char *key, const char *in,
                       const char *const *keys, yaml_node_t **out)
{
    yaml_node_t *v = rb_yaml_find(&L->y, root, key);
    *out = NULL;
    snprintf(L->y.where, sizeof L->y.where, "%s: ", key);
    if (!v || rb_yaml_is_null(v)) return 0;
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail_raw(&L->y, v, "key '%s': expected a mapping (got %s)", key,
                                rb_yaml_got(&L->y, v));
    *out = v;
    return rb_yaml_check_keys(&L->y, v, in, keys);
}

static int load_model(loader *L, const yaml_node_t *root)
{
    yaml_node_t *m, *bv;
    rb_spec *s = L->s;
    const char *name = NULL;
    if (section_map(L, root, "model", "in model", model_keys, &m) < 0) return -1;
    if (!m) return 0;
    if (rb_yaml_get_name(&L->y, m, "name", 0, &name) < 0 ||
        rb_yaml_get_vec(&L->y, m, "gravity", 3, 0, s->gravity) < 0 ||
        rb_yaml_get_num(&L->y, m, "regularization", 0, RB_YAML_POSITIVE, &s->regularization) < 0 ||
        rb_yaml_get_num(&L->y, m, "drift_warn", 0, RB_YAML_POSITIVE, &s->drift_warn) < 0)
        return -1;
    if (name) snprintf(s->name, sizeof s->name, "%s", name);
    if (!(bv = rb_yaml_find(&L->y, m, "baumgarte"))) return 0;
    if (bv->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, bv,
                            "key 'baumgarte': expected a mapping {alpha: ..., beta: ...} (got %s)",
                            rb_yaml_got(&L->y, bv));
    if (rb_yaml_check_keys(&L->y, bv, "in baumgarte", baumgarte_keys) < 0 ||
        rb_yaml_get_num(&L->y, bv, "alpha", 0, RB_YAML_NONNEG, &s->baumgarte_alpha) < 0 ||
        rb_yaml_get_num(&L->y, bv, "beta", 0, RB_YAML_NONNEG, &s->baumgarte_beta) < 0)
        return -1;
    return 0;
}

static int load_integrator(loader *L, const yaml_node_t *root)
{
    yaml_node_t *m;
    rb_integrator_opts *o = &L->s->integ;
    const char *table = NULL;
    if (section_map(L, root, "integrator", "in integrator", integ_keys, &m) < 0) return -1;
    if (!m) return 0;
    int r = rb_yaml_get_name(&L->y, m, "table", 0, &table);
    if (r < 0) return -1;
    if (r) snprintf(o->table, sizeof o->table, "%s", table);
    if (rb_yaml_get_count(&L->y, m, "stages", &o->stages) < 0 ||
        rb_yaml_get_count(&L->y, m, "min_stages", &o->min_stages) < 0 ||
        rb_yaml_get_count(&L->y, m, "max_stages", &o->max_stages) < 0 ||
        rb_yaml_get_num(&L->y, m, "dt", 0, RB_YAML_POSITIVE, &o->dt) < 0 ||
        rb_yaml_get_count(&L->y, m, "substeps", &o->substeps) < 0 ||
        rb_yaml_get_num(&L->y, m, "safety", 0, RB_YAML_POSITIVE, &o->safety) < 0 ||
        rb_yaml_get_num(&L->y, m, "rtol", 0, RB_YAML_POSITIVE, &o->rtol) < 0 ||
        rb_yaml_get_num(&L->y, m, "atol", 0, RB_YAML_POSITIVE, &o->atol) < 0)
        return -1;
    yaml_node_t *rv = rb_yaml_find(&L->y, m, "recheck_every");
    if (rv && rb_yaml_is_scalar(rv) && !strcmp(rb_yaml_text(rv), "off"))
        o->recheck_every = -1;
    else if (rb_yaml_get_count(&L->y, m, "recheck_every", &o->recheck_every) < 0)
        return -1;
    if (o->safety > 1.0)
        return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, m, "safety"),
                            "key 'safety': expected a number in (0, 1] (got %s)",
                            rb_yaml_got(&L->y, rb_yaml_find(&L->y, m, "safety")));
    return 0;
}

static int load_mirror(loader *L, const yaml_node_t *root)
{
    yaml_node_t *m;
    const char *from = L->from, *to = L->to;
    if (section_map(L, root, "mirror", "in mirror", mirror_keys, &m) < 0) return -1;
    if (!m) return 0;
    if (rb_yaml_get_name(&L->y, m, "from", 0, &from) < 0 ||
        rb_yaml_get_name(&L->y, m, "to", 0, &to) < 0)
        return -1;
    if (!strcmp(from, to))
        return rb_yaml_fail(&L->y, m, "'from' and 'to' must differ (both '%s')", from);
    snprintf(L->from, sizeof L->from, "%s", from);
    snprintf(L->to, sizeof L->to, "%s", to);
    return 0;
}

/* A list section: each item passed to fn. */
static int section_list(loader *L, const yaml_node_t *root, const char *key,
                        int (*fn)(loader *, const yaml_node_t *, int))
{
    yaml_node_t *v = rb_yaml_find(&L->y, root, key);
    L->y.where[0] = 0;
    if (!v || rb_yaml_is_null(v)) return 0;
    if (v->type != YAML_SEQUENCE_NODE)
        return rb_yaml_fail(&L->y, v, "key '%s': expected a list (got %s)", key,
                            rb_yaml_got(&L->y, v));
    for (int k = 0; k < rb_yaml_seq_len(v); k++) {
        yaml_node_t *item = rb_yaml_seq_item(&L->y, v, k);
        int use = in_variant(L, item, key, k);
        if (use < 0) return -1;
        if (use && fn(L, item, k) < 0) return -1;
    }
    L->y.where[0] = 0;
    return 0;
}

static int load_input(loader *L, const yaml_node_t *n, int item)
{
    const char *name = NULL;
    char label[48];
    snprintf(label, sizeof label, "inputs, item %d", item + 1);
    if (rb_yaml_name(&L->y, n, label, &name) < 0) return -1;
    if (rb_spec_find_input(L->s, name) >= 0)
        return rb_yaml_fail(&L->y, n, "duplicate input name '%s'", name);
    return rb_spec_add_input(L->s, name) < 0 ? rb_yaml_oom(&L->y, n) : 0;
}

static int load_all(loader *L, const yaml_node_t *root)
{
    if (root->type != YAML_MAPPING_NODE)
        return rb_yaml_fail_raw(&L->y, root, "expected a mapping at the top level (got %s)",
                                rb_yaml_got(&L->y, root));
    if (rb_yaml_check_keys(&L->y, root, "at the top level", top_keys) < 0) return -1;
    if (load_variants(L, root) < 0) return -1;
    if (load_model(L, root) < 0 || load_integrator(L, root) < 0) return -1;
    if (section_list(L, root, "inputs", load_input) < 0) return -1;
    if (load_mirror(L, root) < 0) return -1;
    if (section_list(L, root, "laws", load_law) < 0 ||
        section_list(L, root, "bodies", load_body) < 0 ||
        section_list(L, root, "joints", load_joint) < 0 ||
        section_list(L, root, "forces", load_force) < 0)
        return -1;
    yaml_node_t *rv = rb_yaml_find(&L->y, root, "road");
    if (rv && load_road(L, rv, &L->s->road) < 0) return -1;
    return 0;
}

/* ---- files: rb_yaml_load (yaml_file.c) ------------------------------------------------------ */

static rb_spec *build(const char *path, const char *variant, yaml_document_t *doc, rb_error *err)
{
    loader L = {
        .y = {.path = path, .err = err, .doc = doc}, .from = "_l", .to = "_r", .variant = variant};
    yaml_node_t *root = yaml_document_get_root_node(doc);
    if (!root) {
        rb_error_set(err, path, 1, 1,
                     "empty model file (expected a mapping with bodies, joints, "
                     "...)");
        return NULL;
    }
    L.s = rb_spec_new();
    if (!L.s) {
        rb_error_set(err, path, 0, 0, "out of memory");
        return NULL;
    }
    snprintf(L.s->source, sizeof L.s->source, "%s", path);
    int rc = load_all(&L, root);
    loader_free_names(&L);
    if (rc < 0) {
        rb_spec_free(L.s);
        return NULL;
    }
    return L.s;
}

static rb_spec *load_file(const char *path, const char *variant, rb_error *err)
{
    yaml_document_t doc;
    if (rb_yaml_load(path, "the model file", &doc, err)) return NULL;
    rb_spec *s = build(path, variant, &doc, err);
    yaml_document_delete(&doc);
    return s;
}

rb_spec *rb_spec_load(const char *path, rb_error *err)
{
    return rb_spec_load_variant(path, NULL, err);
}

rb_spec *rb_spec_load_variant(const char *path, const char *variant, rb_error *err)
{
    if (err) memset(err, 0, sizeof *err);
    if (!path) {
        rb_error_set(err, "", 0, 0, "no model file given");
        return NULL;
    }
    /* Numbers are read with strtod: use the C locale whatever the caller set. */
    locale_t c = newlocale(LC_NUMERIC_MASK, "C", (locale_t)0);
    locale_t old = c ? uselocale(c) : (locale_t)0;
    rb_spec *s = load_file(path, variant, err);
    if (c) {
        uselocale(old);
        freelocale(c);
    }
    return s;
}

rb_model *rb_model_load(const char *path, rb_error *err)
{
    return rb_model_load_variant(path, NULL, err);
}

rb_model *rb_model_load_variant(const char *path, const char *variant, rb_error *err)
{
    rb_spec *s = rb_spec_load_variant(path, variant, err);
    if (!s) return NULL;
    rb_model *m = rb_model_compile(s, err);
    rb_spec_free(s);
    return m;
}
