/* node.c: reading a YAML document node by node with file:line:col errors (rb_yaml.h): the
 * model loader's helpers, shared by every loader (model, scenario, handling tests, server
 * configuration, sweeps, controls, tracks) so that all of them speak one error style and parse
 * numbers one way (plain decimal scalars, finite, C locale: strtod here never sees a locale,
 * rtbush's programs do not call setlocale). */
#include "rb_yaml.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- nodes and messages ---------------------------------------------------------------------- */

int rb_yaml_line(const yaml_node_t *n)
{
    return n ? (int)n->start_mark.line + 1 : 0;
}
int rb_yaml_col(const yaml_node_t *n)
{
    return n ? (int)n->start_mark.column + 1 : 0;
}
const char *rb_yaml_text(const yaml_node_t *n)
{
    return (const char *)n->data.scalar.value;
}
int rb_yaml_is_scalar(const yaml_node_t *n)
{
    return n && n->type == YAML_SCALAR_NODE;
}
int rb_yaml_seq_len(const yaml_node_t *n)
{
    return (int)(n->data.sequence.items.top - n->data.sequence.items.start);
}
yaml_node_t *rb_yaml_seq_item(rb_yreader *L, const yaml_node_t *seq, int k)
{
    return yaml_document_get_node(L->doc, seq->data.sequence.items.start[k]);
}

/* What a node holds, for "(got ...)": the scalar quoted (cut at 40 characters) or its kind. */
const char *rb_yaml_got(rb_yreader *L, const yaml_node_t *n)
{
    if (!n) return "nothing";
    if (n->type == YAML_SEQUENCE_NODE) return "a list";
    if (n->type == YAML_MAPPING_NODE) return "a mapping";
    if (n->type != YAML_SCALAR_NODE) return "nothing";
    size_t len = n->data.scalar.length;
    if (len == 0) return "an empty value";
    snprintf(L->gotbuf, sizeof L->gotbuf, "'%.*s%s'", (int)(len > 40 ? 40 : len), rb_yaml_text(n),
             len > 40 ? "..." : "");
    return L->gotbuf;
}

static int failv(rb_yreader *L, const yaml_node_t *n, int prefix, const char *fmt, va_list ap)
{
    char msg[448];
    vsnprintf(msg, sizeof msg, fmt, ap);
    return rb_error_set(L->err, L->path, rb_yaml_line(n), rb_yaml_col(n), "%s%s",
                        prefix ? L->where : "", msg);
}

/* Error at node n, prefixed by the element being read. Returns -1. */
int rb_yaml_fail(rb_yreader *L, const yaml_node_t *n, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    failv(L, n, 1, fmt, ap);
    va_end(ap);
    return -1;
}

/* Same, without the element prefix (messages that name their context themselves). */
int rb_yaml_fail_raw(rb_yreader *L, const yaml_node_t *n, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    failv(L, n, 0, fmt, ap);
    va_end(ap);
    return -1;
}

int rb_yaml_oom(rb_yreader *L, const yaml_node_t *n)
{
    return rb_yaml_fail(L, n, "out of memory");
}

int rb_yaml_in_list(const char *key, const char *const *list)
{
    for (; *list; list++)
        if (!strcmp(key, *list)) return 1;
    return 0;
}

void rb_yaml_join(char *buf, size_t n, const char *const *list)
{
    buf[0] = 0;
    size_t used = 0;
    for (int k = 0; list[k] && used < n; k++)
        used += (size_t)snprintf(buf + used, n - used, "%s%s", k ? ", " : "", list[k]);
}

/* Every key a known scalar, none twice (libyaml does not reject duplicate keys). `in` names the
 * mapping for the message: "in body", "at the top level". */
int rb_yaml_check_keys(rb_yreader *L, const yaml_node_t *map, const char *in,
                       const char *const *allowed)
{
    const yaml_node_pair_t *start = map->data.mapping.pairs.start;
    for (const yaml_node_pair_t *p = start; p < map->data.mapping.pairs.top; p++) {
        yaml_node_t *k = yaml_document_get_node(L->doc, p->key);
        if (!rb_yaml_is_scalar(k))
            return rb_yaml_fail_raw(L, k, "expected a key name %s (got %s)", in, rb_yaml_got(L, k));
        if (!rb_yaml_in_list(rb_yaml_text(k), allowed)) {
            char list[320];
            rb_yaml_join(list, sizeof list, allowed);
            return rb_yaml_fail_raw(L, k, "unknown key '%s' %s (expected one of: %s)",
                                    rb_yaml_text(k), in, list);
        }
        for (const yaml_node_pair_t *q = start; q < p; q++) {
            yaml_node_t *k0 = yaml_document_get_node(L->doc, q->key);
            if (!strcmp(rb_yaml_text(k0), rb_yaml_text(k)))
                return rb_yaml_fail(L, k, "duplicate key '%s' (first at line %d, col %d)",
                                    rb_yaml_text(k), rb_yaml_line(k0), rb_yaml_col(k0));
        }
    }
    return 0;
}

/* Keys the section knows but this type does not use: "key 'coef' is not used by a linear law". */
int rb_yaml_check_type_keys(rb_yreader *L, const yaml_node_t *map, const char *const *allowed,
                            const char *what)
{
    for (const yaml_node_pair_t *p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top;
         p++) {
        yaml_node_t *k = yaml_document_get_node(L->doc, p->key);
        if (!rb_yaml_in_list(rb_yaml_text(k), allowed))
            return rb_yaml_fail(L, k, "key '%s' is not used by %s", rb_yaml_text(k), what);
    }
    return 0;
}

/* The pair whose key is `key` (keys already checked to be scalars), or NULL. */
const yaml_node_pair_t *rb_yaml_find_pair(rb_yreader *L, const yaml_node_t *map, const char *key)
{
    for (const yaml_node_pair_t *p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top;
         p++) {
        yaml_node_t *k = yaml_document_get_node(L->doc, p->key);
        if (rb_yaml_is_scalar(k) && !strcmp(rb_yaml_text(k), key)) return p;
    }
    return NULL;
}
yaml_node_t *rb_yaml_find(rb_yreader *L, const yaml_node_t *map, const char *key)
{
    const yaml_node_pair_t *p = rb_yaml_find_pair(L, map, key);
    return p ? yaml_document_get_node(L->doc, p->value) : NULL;
}
yaml_node_t *rb_yaml_find_key(rb_yreader *L, const yaml_node_t *map, const char *key)
{
    const yaml_node_pair_t *p = rb_yaml_find_pair(L, map, key);
    return p ? yaml_document_get_node(L->doc, p->key) : NULL;
}

/* ~, null or nothing: an empty section. */
int rb_yaml_is_null(const yaml_node_t *n)
{
    if (!rb_yaml_is_scalar(n) || n->data.scalar.style != YAML_PLAIN_SCALAR_STYLE) return 0;
    const char *t = rb_yaml_text(n);
    return !*t || !strcmp(t, "~") || !strcmp(t, "null") || !strcmp(t, "Null") || !strcmp(t, "NULL");
}

/* ---- scalars --------------------------------------------------------------------------------- */

static int eq_nocase(const char *a, const char *b)
{
    for (; *a && *b; a++, b++)
        if (tolower((unsigned char)*a) != tolower((unsigned char)*b)) return 0;
    return *a == *b;
}

static int is_nonfinite_word(const char *t)
{
    if (*t == '+' || *t == '-') t++;
    if (*t == '.') t++;
    return eq_nocase(t, "inf") || eq_nocase(t, "infinity") || eq_nocase(t, "nan");
}

/* The one number parser: a plain decimal text (ints, floats, 1e-3 forms) of len bytes, finite.
 * 0, or RB_YAML_NOT_A_NUMBER / RB_YAML_NOT_FINITE. */
int rb_yaml_parse_num(const char *t, size_t len, double *out)
{
    if (len == 0 || strlen(t) != len) return RB_YAML_NOT_A_NUMBER;
    if (is_nonfinite_word(t)) return RB_YAML_NOT_FINITE;
    for (const char *c = t; *c; c++)
        if (!strchr("0123456789+-.eE", *c)) return RB_YAML_NOT_A_NUMBER;
    char *end;
    double v = strtod(t, &end);
    if (end == t || (size_t)(end - t) != len) return RB_YAML_NOT_A_NUMBER;
    if (!isfinite(v)) return RB_YAML_NOT_FINITE;
    *out = v;
    return 0;
}

/* A plain decimal scalar (rb_yaml_parse_num), with the sign asked for. `label` names it in
 * messages: "key 'mass'" or "key 'position', item 2". */
int rb_yaml_num(rb_yreader *L, const yaml_node_t *n, const char *label, int sign, double *out)
{
    if (!rb_yaml_is_scalar(n) || n->data.scalar.length == 0)
        return rb_yaml_fail(L, n, "%s: expected a number (got %s)", label, rb_yaml_got(L, n));
    if (n->data.scalar.style != YAML_PLAIN_SCALAR_STYLE)
        return rb_yaml_fail(L, n, "%s: expected a number (got the quoted string %s)", label,
                            rb_yaml_got(L, n));
    double v;
    int rc = rb_yaml_parse_num(rb_yaml_text(n), n->data.scalar.length, &v);
    if (rc == RB_YAML_NOT_FINITE)
        return rb_yaml_fail(L, n, "%s: expected a finite number (got %s)", label,
                            rb_yaml_got(L, n));
    if (rc) return rb_yaml_fail(L, n, "%s: expected a number (got %s)", label, rb_yaml_got(L, n));
    if (sign == RB_YAML_POSITIVE && !(v > 0))
        return rb_yaml_fail(L, n, "%s: expected a positive number (got %s)", label,
                            rb_yaml_got(L, n));
    if (sign == RB_YAML_NONNEG && !(v >= 0))
        return rb_yaml_fail(L, n, "%s: expected a non-negative number (got %s)", label,
                            rb_yaml_got(L, n));
    *out = v;
    return 0;
}

/* Typed getters: 1 when present and valid, 0 when absent and not required, -1 on error. */
int rb_yaml_get_num(rb_yreader *L, const yaml_node_t *map, const char *key, int req, int sign,
                    double *out)
{
    yaml_node_t *v = rb_yaml_find(L, map, key);
    if (!v) return req ? rb_yaml_fail(L, map, "missing required key '%s'", key) : 0;
    char label[80];
    snprintf(label, sizeof label, "key '%s'", key);
    return rb_yaml_num(L, v, label, sign, out) < 0 ? -1 : 1;
}

int rb_yaml_vec(rb_yreader *L, const yaml_node_t *v, const char *key, int n, double *out)
{
    if (v->type != YAML_SEQUENCE_NODE)
        return rb_yaml_fail(L, v, "key '%s': expected a list of %d numbers (got %s)", key, n,
                            rb_yaml_got(L, v));
    if (rb_yaml_seq_len(v) != n)
        return rb_yaml_fail(L, v, "key '%s': expected %d numbers (got %d)", key, n,
                            rb_yaml_seq_len(v));
    for (int k = 0; k < n; k++) {
        char label[96];
        snprintf(label, sizeof label, "key '%s', item %d", key, k + 1);
        if (rb_yaml_num(L, rb_yaml_seq_item(L, v, k), label, RB_YAML_ANY, &out[k]) < 0) return -1;
    }
    return 0;
}

int rb_yaml_get_vec(rb_yreader *L, const yaml_node_t *map, const char *key, int n, int req,
                    double *out)
{
    yaml_node_t *v = rb_yaml_find(L, map, key);
    if (!v) return req ? rb_yaml_fail(L, map, "missing required key '%s'", key) : 0;
    return rb_yaml_vec(L, v, key, n, out) < 0 ? -1 : 1;
}

int rb_yaml_str(rb_yreader *L, const yaml_node_t *v, const char *label, const char **out)
{
    if (!rb_yaml_is_scalar(v) || v->data.scalar.length == 0)
        return rb_yaml_fail(L, v, "%s: expected a name (got %s)", label, rb_yaml_got(L, v));
    *out = rb_yaml_text(v);
    return 0;
}

/* A name: 1..RB_YAML_NAME_MAX-1 bytes, no blanks or control characters. */
int rb_yaml_name(rb_yreader *L, const yaml_node_t *v, const char *label, const char **out)
{
    if (rb_yaml_str(L, v, label, out) < 0) return -1;
    size_t len = v->data.scalar.length;
    if (len >= RB_YAML_NAME_MAX || strlen(*out) != len)
        return rb_yaml_fail(L, v, "%s: name %s is longer than %d characters", label,
                            rb_yaml_got(L, v), RB_YAML_NAME_MAX - 1);
    for (const unsigned char *c = (const unsigned char *)*out; *c; c++)
        if (*c <= ' ' || *c == 0x7f)
            return rb_yaml_fail(L, v, "%s: name %s contains a blank or a control character", label,
                                rb_yaml_got(L, v));
    return 0;
}

int rb_yaml_get_name(rb_yreader *L, const yaml_node_t *map, const char *key, int req,
                     const char **out)
{
    yaml_node_t *v = rb_yaml_find(L, map, key);
    if (!v) return req ? rb_yaml_fail(L, map, "missing required key '%s'", key) : 0;
    char label[80];
    snprintf(label, sizeof label, "key '%s'", key);
    return rb_yaml_name(L, v, label, out) < 0 ? -1 : 1;
}

/* One of names[]; *out = its index. */
int rb_yaml_get_enum(rb_yreader *L, const yaml_node_t *map, const char *key, int req,
                     const char *const *names, int *out)
{
    yaml_node_t *v = rb_yaml_find(L, map, key);
    if (!v) return req ? rb_yaml_fail(L, map, "missing required key '%s'", key) : 0;
    if (rb_yaml_is_scalar(v))
        for (int k = 0; names[k]; k++)
            if (!strcmp(rb_yaml_text(v), names[k])) {
                *out = k;
                return 1;
            }
    char list[200];
    rb_yaml_join(list, sizeof list, names);
    return rb_yaml_fail(L, v, "key '%s': expected one of %s (got %s)", key, list,
                        rb_yaml_got(L, v));
}

int rb_yaml_get_bool(rb_yreader *L, const yaml_node_t *map, const char *key, int *out)
{
    static const char *const yes[] = {"true", "True", "TRUE", NULL};
    static const char *const no[] = {"false", "False", "FALSE", NULL};
    yaml_node_t *v = rb_yaml_find(L, map, key);
    if (!v) return 0;
    if (rb_yaml_is_scalar(v) && v->data.scalar.style == YAML_PLAIN_SCALAR_STYLE) {
        if (rb_yaml_in_list(rb_yaml_text(v), yes)) return *out = 1, 1;
        if (rb_yaml_in_list(rb_yaml_text(v), no)) return *out = 0, 1;
    }
    return rb_yaml_fail(L, v, "key '%s': expected true or false (got %s)", key, rb_yaml_got(L, v));
}

/* 'auto' (0) or a positive integer. */
int rb_yaml_get_count(rb_yreader *L, const yaml_node_t *map, const char *key, int *out)
{
    yaml_node_t *v = rb_yaml_find(L, map, key);
    if (!v) return 0;
    if (rb_yaml_is_scalar(v) && v->data.scalar.style == YAML_PLAIN_SCALAR_STYLE) {
        const char *t = rb_yaml_text(v);
        if (!strcmp(t, "auto")) return *out = 0, 1;
        size_t len = strspn(t, "0123456789");
        if (len > 0 && len < 8 && !t[len]) {
            long n = strtol(t, NULL, 10);
            if (n >= 1) return *out = (int)n, 1;
        }
    }
    return rb_yaml_fail(L, v, "key '%s': expected 'auto' or a positive integer (got %s)", key,
                        rb_yaml_got(L, v));
}

/* A small YAML file (a scenario, a handling test) read with the YAML reader (rb_yaml.h): parse,
 * then read(L, root, out); `what` names the file in messages ("scenario", "handling test"). */
int rb_yaml_read_file(const char *path, const char *what, rb_yaml_doc_reader read, void *out,
                      rb_error *err)
{
    if (err) memset(err, 0, sizeof *err);
    yaml_document_t doc;
    char label[64];
    snprintf(label, sizeof label, "the %s", what);
    if (rb_yaml_load(path, label, &doc, err)) return -1;
    int rc = -1;
    yaml_node_t *root = yaml_document_get_root_node(&doc);
    rb_yreader L = {.path = path, .err = err, .doc = &doc};
    if (!root)
        rb_error_set(err, path, 1, 1, "empty %s file", what);
    else
        rc = read(&L, root, out);
    yaml_document_delete(&doc);
    return rc;
}

int rb_yaml_resolve_path(char *out, size_t n, const char *base, const char *rel)
{
    const char *slash = strrchr(base, '/');
    int len = rel[0] == '/' || !slash ? snprintf(out, n, "%s", rel)
                                      : snprintf(out, n, "%.*s/%s", (int)(slash - base), base, rel);
    return len < 0 || (size_t)len >= n ? -1 : 0;
}

/* A number in [lo, hi]. */
int rb_yaml_get_range(rb_yreader *L, const yaml_node_t *map, const char *key, int req, double lo,
                      double hi, double *out)
{
    double v;
    int rc = rb_yaml_get_num(L, map, key, req, RB_YAML_ANY, &v);
    if (rc <= 0) return rc;
    if (!(v >= lo && v <= hi)) {
        yaml_node_t *n = rb_yaml_find(L, map, key);
        return rb_yaml_fail(L, n, "key '%s': expected a number in [%g, %g] (got %s)", key, lo, hi,
                            rb_yaml_got(L, n));
    }
    *out = v;
    return 1;
}

/* An integer in [lo, hi]: a plain scalar of decimal digits with an optional sign (no fraction,
 * no exponent: strtol, so that every long is exact, a seed above 2^53 included). */
int rb_yaml_int(rb_yreader *L, const yaml_node_t *n, const char *label, long lo, long hi, long *out)
{
    if (!rb_yaml_is_scalar(n) || n->data.scalar.length == 0)
        return rb_yaml_fail(L, n, "%s: expected an integer (got %s)", label, rb_yaml_got(L, n));
    if (n->data.scalar.style != YAML_PLAIN_SCALAR_STYLE)
        return rb_yaml_fail(L, n, "%s: expected an integer (got the quoted string %s)", label,
                            rb_yaml_got(L, n));
    const char *t = rb_yaml_text(n);
    size_t sg = (*t == '+' || *t == '-'), len = strspn(t + sg, "0123456789");
    if (len == 0 || sg + len != n->data.scalar.length)
        return rb_yaml_fail(L, n, "%s: expected an integer (got %s)", label, rb_yaml_got(L, n));
    errno = 0;
    long v = strtol(t, NULL, 10);
    if (errno || v < lo || v > hi)
        return rb_yaml_fail(L, n, "%s: expected an integer in [%ld, %ld] (got %s)", label, lo, hi,
                            rb_yaml_got(L, n));
    *out = v;
    return 0;
}

int rb_yaml_get_int(rb_yreader *L, const yaml_node_t *map, const char *key, int req, long lo,
                    long hi, int *out)
{
    yaml_node_t *v = rb_yaml_find(L, map, key);
    if (!v) return req ? rb_yaml_fail(L, map, "missing required key '%s'", key) : 0;
    char label[80];
    snprintf(label, sizeof label, "key '%s'", key);
    long x;
    if (lo < INT_MIN) lo = INT_MIN;
    if (hi > INT_MAX) hi = INT_MAX;
    if (rb_yaml_int(L, v, label, lo, hi, &x) < 0) return -1;
    *out = (int)x;
    return 1;
}

/* Any scalar, "" included, shorter than cap bytes. */
int rb_yaml_get_text(rb_yreader *L, const yaml_node_t *map, const char *key, int req, size_t cap,
                     const char **out)
{
    yaml_node_t *v = rb_yaml_find(L, map, key);
    if (!v) return req ? rb_yaml_fail(L, map, "missing required key '%s'", key) : 0;
    if (!rb_yaml_is_scalar(v))
        return rb_yaml_fail(L, v, "key '%s': expected a text (got %s)", key, rb_yaml_got(L, v));
    size_t len = v->data.scalar.length;
    if (len >= cap || strlen(rb_yaml_text(v)) != len)
        return rb_yaml_fail(L, v, "key '%s': expected a text of at most %zu characters (got %s)",
                            key, cap - 1, rb_yaml_got(L, v));
    *out = rb_yaml_text(v);
    return 1;
}

/* A mapping. */
int rb_yaml_get_map(rb_yreader *L, const yaml_node_t *map, const char *key, int req,
                    yaml_node_t **out)
{
    yaml_node_t *v = rb_yaml_find(L, map, key);
    if (!v) return req ? rb_yaml_fail(L, map, "missing required key '%s'", key) : 0;
    if (v->type != YAML_MAPPING_NODE)
        return rb_yaml_fail(L, v, "key '%s': expected a mapping (got %s)", key, rb_yaml_got(L, v));
    *out = v;
    return 1;
}
