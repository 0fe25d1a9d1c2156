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
 * One file per section (load_internal.h lists them); this one holds the loader's state, names,
 * variants, mirroring, the top-level sections and the file entry points.
 */
#include "load_internal.h"

#include <errno.h>
#include <locale.h>
#include <stdarg.h>
#include <sys/stat.h>

/* ---- nodes, messages, scalars: rb_yaml.h (server/yaml/node.c) ---------------------------- */

/* A 3-vector normalised to a unit direction; the zero vector is an error. */
int rb_ld_get_dir(loader *L, const yaml_node_t *map, const char *key, int req, double *out)
{
    int r = rb_yaml_get_vec(&L->y, map, key, 3, req, out);
    if (r <= 0) return r;
    if (v3_normalize(out) < 1e-12)
        return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, map, key),
                            "key '%s': expected a direction (got the zero vector)", key);
    return 1;
}

/* ---- names ----------------------------------------------------------------------------------- */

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
int rb_ld_check_free_name(loader *L, int kind, const char *name, const yaml_node_t *at,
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
int rb_ld_mirror_body(const loader *L, int b)
{
    char nm[RB_NAME_MAX];
    if (b == RB_GROUND || mirror_name(L, L->s->body[b].name, nm) < 0) return b;
    int m = rb_spec_find_body(L->s, nm);
    return m >= 0 ? m : b;
}

/* The mirrored copy of an element on bodies (bi, bj) must not join a body to itself. */
int rb_ld_check_mirror_ends(loader *L, const yaml_node_t *map, int bi, int bj)
{
    int mi = rb_ld_mirror_body(L, bi), mj = rb_ld_mirror_body(L, bj);
    if (mi != mj) return 0;
    return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, map, "mirror"),
                        "the mirrored copy would join '%s' to itself",
                        mi == RB_GROUND ? "ground" : L->s->body[mi].name);
}

/* Read `mirror: true` and check the copy's name. mname is filled when the flag is set. */
int rb_ld_get_mirror(loader *L, const yaml_node_t *map, int kind, const char *name,
                     char mname[RB_NAME_MAX], int *mirror)
{
    *mirror = 0;
    if (rb_yaml_get_bool(&L->y, map, "mirror", mirror) < 0) return -1;
    if (!*mirror) return 0;
    yaml_node_t *v = rb_yaml_find(&L->y, map, "mirror");
    if (mirror_name(L, name, mname) < 0)
        return rb_yaml_fail(&L->y, v, "the mirrored name of '%s' is longer than %d characters",
                            name, RB_NAME_MAX - 1);
    return rb_ld_check_free_name(L, kind, mname, v, name);
}

/* Mirror map S = diag(1, -1, 1) on a vector; -S on a pseudo-vector (angular velocity, torque). */
void rb_ld_mirror_vec(double *v)
{
    v[1] = -v[1];
}
void rb_ld_mirror_pseudo(double *v)
{
    v[0] = -v[0], v[2] = -v[2];
}

/* Common start of a list element: a mapping with known keys and a valid, free name. Sets the
 * message prefix to "<kind> '<name>': ". */
int rb_ld_elem_begin(loader *L, const yaml_node_t *map, const char *section, int item, int kind,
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
    return rb_ld_check_free_name(L, kind, *name, nv, NULL);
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

/* Each entry of a per-variant mapping {VARIANT: value, ...} (a joint's `models:`,
 * `integrator.variants`), in order, to fn with its variant's index and value node. An unknown
 * variant, or one given twice, is refused at its line:col (label names the key). */
typedef int (*variant_entry_fn)(loader *L, int idx, const yaml_node_t *val, void *ctx);
static int each_variant_entry(loader *L, const yaml_node_t *v, const char *label,
                              variant_entry_fn fn, void *ctx)
{
    for (yaml_node_pair_t *p = v->data.mapping.pairs.start; p < v->data.mapping.pairs.top; p++) {
        yaml_node_t *kn = yaml_document_get_node(L->y.doc, p->key);
        int idx = variant_node(L, kn, label);
        if (idx < 0) return -1;
        for (yaml_node_pair_t *q = v->data.mapping.pairs.start; q < p; q++) {
            yaml_node_t *qn = yaml_document_get_node(L->y.doc, q->key);
            if (!strcmp(rb_yaml_text(qn), rb_yaml_text(kn)))
                return rb_yaml_fail(&L->y, kn, "duplicate variant '%s' (first at line %d, col %d)",
                                    L->variants[idx], rb_yaml_line(qn), rb_yaml_col(qn));
        }
        if (fn(L, idx, yaml_document_get_node(L->y.doc, p->value), ctx) < 0) return -1;
    }
    return 0;
}

static int joint_model_entry(loader *L, int idx, const yaml_node_t *vn, void *ctx)
{
    const char *t = NULL;
    if (rb_yaml_str(&L->y, vn, "key 'models'", &t) < 0) return -1;
    int mk = !strcmp(t, "ideal") ? RB_IDEAL : !strcmp(t, "bushing") ? RB_BUSHING : -1;
    if (mk < 0)
        return rb_yaml_fail(&L->y, vn, "key 'models': expected ideal or bushing (got %s)",
                            rb_yaml_got(&L->y, vn));
    if (idx == L->selected) *(int *)ctx = mk;
    return 0;
}

/* Per-variant model of a joint: `models: {variant: ideal|bushing, ...}`. */
int rb_ld_load_joint_models(loader *L, const yaml_node_t *map, int *model)
{
    yaml_node_t *v = rb_yaml_find(&L->y, map, "models");
    if (!v) return 0;
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, v,
                            "key 'models': expected a mapping {variant: ideal|bushing} (got %s)",
                            rb_yaml_got(&L->y, v));
    return each_variant_entry(L, v, "key 'models'", joint_model_entry, model);
}

/* ---- top-level sections ---------------------------------------------------------------------- */

/* "steering": the car layer's steering system (server/car/steering_car.c), not the engine's */
static const char *const top_keys[] = {"model",    "integrator", "inputs",   "mirror",
                                       "laws",     "bodies",     "joints",   "forces",
                                       "variants", "road",       "steering", NULL};
static const char *const model_keys[] = {"name",       "gravity", "baumgarte", "regularization",
                                         "drift_warn", "refine",  NULL};
static const char *const baumgarte_keys[] = {"alpha", "beta", NULL};
static const char *const integ_keys[] = {"table", "stages",        "min_stages", "max_stages",
                                         "dt",    "substeps",      "safety",     "rtol",
                                         "atol",  "recheck_every", "variants",   NULL};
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
        rb_yaml_get_num(&L->y, m, "drift_warn", 0, RB_YAML_POSITIVE, &s->drift_warn) < 0 ||
        rb_yaml_get_bool(&L->y, m, "refine", &s->refine) < 0)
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

/* The integrator keys of one mapping (the section, or one variant's entry in it) into o. */
static int integ_fields(loader *L, const yaml_node_t *m, rb_integrator_opts *o)
{
    const char *table = NULL;
    int r = rb_yaml_get_name(&L->y, m, "table", 0, &table);
    if (r < 0) return -1;
    if (r && !rb_integrator_table_known(table))
        return rb_yaml_fail(&L->y, rb_yaml_find(&L->y, m, "table"),
                            "key 'table': unknown integrator table '%s' (accepted: %s)", table,
                            rb_integrator_table_names());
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

/* `integrator: {..., variants: {NAME: {table: ..., ...}}}`: a variant's own integrator keys over
 * the section's. Every entry is checked whichever variant is loaded; the loaded one's is applied.
 * Not `dt`: the tick is the run's (the server's period, the inputs' sampling, a live variant
 * switch at a tick boundary), the same for every variant. */
static int integ_variant_entry(loader *L, int idx, const yaml_node_t *vn, void *ctx)
{
    static const char *const keys[] = {"table",    "stages", "min_stages",    "max_stages",
                                       "substeps", "safety", "recheck_every", "rtol",
                                       "atol",     NULL};
    rb_integrator_opts *o = ctx;
    char in[RB_NAME_MAX + 32];
    snprintf(in, sizeof in, "in integrator.variants.%s", L->variants[idx]);
    if (vn->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(&L->y, vn,
                            "variant '%s': expected a mapping of integrator keys (got %s)",
                            L->variants[idx], rb_yaml_got(&L->y, vn));
    yaml_node_t *dt = rb_yaml_find(&L->y, vn, "dt");
    if (dt)
        return rb_yaml_fail(&L->y, dt,
                            "variant '%s': key 'dt' is the run's tick, the same for every "
                            "variant (set it in integrator: itself)",
                            L->variants[idx]);
    if (rb_yaml_check_keys(&L->y, vn, in, keys) < 0) return -1;
    rb_integrator_opts mine = *o; /* the section's, then this variant's keys over them */
    if (integ_fields(L, vn, &mine) < 0) return -1;
    if (idx == L->selected) *o = mine;
    return 0;
}

static int integ_variants(loader *L, const yaml_node_t *m, rb_integrator_opts *o)
{
    yaml_node_t *v = rb_yaml_find(&L->y, m, "variants");
    if (!v) return 0;
    if (v->type != YAML_MAPPING_NODE || v->data.mapping.pairs.start == v->data.mapping.pairs.top)
        return rb_yaml_fail(&L->y, v,
                            "key 'variants': expected a mapping {variant: {table: ..., ...}} "
                            "(got %s)",
                            rb_yaml_got(&L->y, v));
    return each_variant_entry(L, v, "key 'variants'", integ_variant_entry, o);
}

static int load_integrator(loader *L, const yaml_node_t *root)
{
    yaml_node_t *m;
    rb_integrator_opts *o = &L->s->integ;
    if (section_map(L, root, "integrator", "in integrator", integ_keys, &m) < 0) return -1;
    if (!m) return 0;
    if (integ_fields(L, m, o) < 0) return -1;
    return integ_variants(L, m, o);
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
    if (section_list(L, root, "laws", rb_ld_load_law) < 0 ||
        section_list(L, root, "bodies", rb_ld_load_body) < 0 ||
        section_list(L, root, "joints", rb_ld_load_joint) < 0 ||
        section_list(L, root, "forces", rb_ld_load_force) < 0)
        return -1;
    yaml_node_t *rv = rb_yaml_find(&L->y, root, "road");
    if (rv && rb_ld_load_road(L, rv, &L->s->road) < 0) return -1;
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
