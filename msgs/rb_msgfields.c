/* rb_msgfields.c: lookups and the walker over the generated field table (rb_msgfields.h). */
#include "rb_msgfields.h"

#include <stdio.h>
#include <string.h>

const rb_mf_type *rb_mf_by_hash(int64_t hash)
{
    for (int i = 0; i < rb_mf_ntypes; i++)
        if (rb_mf_types[i]->get_hash() == hash) return rb_mf_types[i];
    return NULL;
}

const rb_mf_type *rb_mf_of_bytes(const void *buf, int size)
{
    if (!buf || size < 8) return NULL;
    const uint8_t *b = buf;
    uint64_t h = 0;
    for (int i = 0; i < 8; i++)
        h = h << 8 | b[i];
    return rb_mf_by_hash((int64_t)h);
}

const rb_mf_type *rb_mf_by_name(const char *name)
{
    for (int i = 0; name && i < rb_mf_ntypes; i++)
        if (!strcmp(rb_mf_types[i]->name, name) || !strcmp(rb_mf_types[i]->full_name, name))
            return rb_mf_types[i];
    return NULL;
}

const rb_mf_field *rb_mf_field_by_name(const rb_mf_type *t, const char *name)
{
    for (int i = 0; t && name && i < t->nfields; i++)
        if (!strcmp(t->fields[i].name, name)) return &t->fields[i];
    return NULL;
}

const char *rb_mf_kind_name(const rb_mf_field *f)
{
    static const char *const n[] = {"int8_t", "int16_t", "int32_t", "int64_t", "float",
                                    "double", "boolean", "byte",    "string"};
    if (f->kind == RB_MF_STRUCT) return f->type ? f->type->full_name : "?";
    return f->kind >= 0 && f->kind < (int)(sizeof n / sizeof n[0]) ? n[f->kind] : "?";
}

int64_t rb_mf_int(rb_mf_kind k, const void *p)
{
    switch (k) {
    case RB_MF_INT8:
    case RB_MF_BOOLEAN:
        return *(const int8_t *)p;
    case RB_MF_BYTE:
        return *(const uint8_t *)p;
    case RB_MF_INT16:
        return *(const int16_t *)p;
    case RB_MF_INT32:
        return *(const int32_t *)p;
    case RB_MF_INT64:
        return *(const int64_t *)p;
    case RB_MF_FLOAT:
        return (int64_t) * (const float *)p;
    case RB_MF_DOUBLE:
        return (int64_t) * (const double *)p;
    default:
        return 0;
    }
}

double rb_mf_real(rb_mf_kind k, const void *p)
{
    switch (k) {
    case RB_MF_FLOAT:
        return *(const float *)p;
    case RB_MF_DOUBLE:
        return *(const double *)p;
    case RB_MF_STRING:
    case RB_MF_STRUCT:
        return 0;
    default:
        return (double)rb_mf_int(k, p);
    }
}

const char *rb_mf_str(const void *p)
{
    const char *s = p ? *(const char *const *)p : NULL;
    return s ? s : "";
}

long rb_mf_dim_len(const rb_mf_field *f, int d, const void *msg)
{
    if (d < 0 || d >= f->ndim) return 0;
    const rb_mf_dim *dm = &f->dim[d];
    if (dm->size > 0) return dm->size;
    int64_t n = rb_mf_int(dm->len_kind, (const char *)msg + dm->len_offset);
    return n > 0 ? (long)n : 0;
}

const void *rb_mf_elem(const rb_mf_field *f, const void *msg, const long *idx)
{
    const char *base = (const char *)msg + f->offset;
    if (f->ndim == 0) return base;
    if (!f->variable) { /* an inline C array, row-major */
        long flat = 0;
        for (int d = 0; d < f->ndim; d++)
            flat = flat * f->dim[d].size + idx[d];
        return base + (size_t)flat * f->elem_size;
    }
    /* one pointer level per dimension: base holds T **..., each level indexes the next */
    const void *p = *(const void *const *)base;
    for (int d = 0; d + 1 < f->ndim; d++) {
        if (!p) return NULL;
        p = ((const void *const *)p)[idx[d]];
    }
    return p ? (const char *)p + (size_t)idx[f->ndim - 1] * f->elem_size : NULL;
}

typedef struct walker {
    rb_mf_visit_fn fn;
    void *ctx;
    char name[RB_MF_NAME_MAX];
} walker;

static int walk_type(walker *w, const rb_mf_type *t, const void *msg, size_t len);

/* w->name[0..*len) is the column so far: append s, or the index as _i; -1 if it does not fit */
static int append_str(walker *w, size_t *len, const char *s)
{
    size_t n = strlen(s);
    if (*len + n + 1 > sizeof w->name) return -1;
    memcpy(w->name + *len, s, n + 1);
    *len += n;
    return 0;
}
static int append_index(walker *w, size_t *len, long i)
{
    char b[24];
    snprintf(b, sizeof b, "_%ld", i);
    return append_str(w, len, b);
}

static int walk_elem(walker *w, const rb_mf_field *f, const void *msg, int d, long *idx, size_t len)
{
    if (d == f->ndim) {
        const void *p = rb_mf_elem(f, msg, idx);
        if (!p) return 0; /* a variable array that was never allocated: nothing to visit */
        if (f->kind == RB_MF_STRUCT) {
            if (append_str(w, &len, ".")) return -1;
            return walk_type(w, f->type, p, len);
        }
        return w->fn(w->ctx, w->name, f->kind, p);
    }
    long n = rb_mf_dim_len(f, d, msg);
    for (long i = 0; i < n; i++) {
        size_t l = len;
        if (append_index(w, &l, i)) return -1;
        idx[d] = i;
        int r = walk_elem(w, f, msg, d + 1, idx, l);
        if (r) return r;
    }
    return 0;
}

static int walk_type(walker *w, const rb_mf_type *t, const void *msg, size_t len)
{
    for (int i = 0; i < t->nfields; i++) {
        const rb_mf_field *f = &t->fields[i];
        size_t l = len;
        if (append_str(w, &l, f->name)) return -1;
        long idx[RB_MF_MAX_DIM];
        int r = walk_elem(w, f, msg, 0, idx, l);
        if (r) return r;
    }
    return 0;
}

int rb_mf_walk(const rb_mf_type *t, const void *msg, rb_mf_visit_fn fn, void *ctx)
{
    walker w;
    w.fn = fn, w.ctx = ctx, w.name[0] = 0;
    return walk_type(&w, t, msg, 0);
}

typedef struct columns {
    long n;
    uint64_t h;
} columns;

static int count_column(void *ctx, const char *column, rb_mf_kind kind, const void *p)
{
    columns *c = ctx;
    c->n++;
    for (const unsigned char *s = (const unsigned char *)column;; s++) {
        c->h = (c->h ^ *s) * 0x100000001b3ULL; /* the NUL too: it separates the names */
        if (!*s) break;
    }
    return 0;
}

int rb_mf_columns(const rb_mf_type *t, const void *msg, long *ncolumns, uint64_t *hash)
{
    columns c = {0, 0xcbf29ce484222325ULL};
    int r = rb_mf_walk(t, msg, count_column, &c);
    if (ncolumns) *ncolumns = c.n;
    if (hash) *hash = c.h;
    return r;
}
