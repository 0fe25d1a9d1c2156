/* rb_msgfields.h: every field of every rtbush LCM type, as a table made at build time.
 *
 * msgs/gen_fields.py reads msgs/rtbush/<type>.lcm through lcm-gen's parser and writes the table
 * (build/msgs/rb_msgfields_table.c, rb_msgfields_types.h): per type an rb_mf_type with its
 * fields in declaration order, each field's offset in the lcm-gen struct (offsetof), its kind,
 * its dimensions (a constant, or the index of the integer field that holds the length, as n in
 * bushing_loads_t's name[n]), and the type's fingerprint, decoder, cleanup and encoder. A
 * program can so find a message's type by its fingerprint and visit every field without naming
 * one: rtbush-log2csv writes its columns this way, rtbush-monitor its "fields" dumps.
 *
 * Layout of a decoded message, as lcm-gen 1.3.1 makes it: a field whose dimensions are all
 * constant is an inline C array (double tire_force[4][3]); a field with any variable dimension
 * is one pointer level per dimension (double **deformation for deformation[n][6]); a string is
 * a char * (never NULL once decoded); a boolean is an int8_t, a byte a uint8_t.
 *
 * Columns (rb_mf_walk): a scalar field is its name; an array element is name_i, name_i_j, ...
 * (row-major, the last index fastest); a nested struct's field is outer.inner (outer_2.inner
 * for an element of an array of structs). These are rtbush-log2csv's CSV column names.
 */
#ifndef RB_MSGFIELDS_H
#define RB_MSGFIELDS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define RB_MF_MAX_DIM  8   /* dimensions of one field (gen_fields.py refuses more) */
#define RB_MF_NAME_MAX 256 /* longest column name rb_mf_walk makes, with its NUL */

typedef enum rb_mf_kind {
    RB_MF_INT8,
    RB_MF_INT16,
    RB_MF_INT32,
    RB_MF_INT64,
    RB_MF_FLOAT,
    RB_MF_DOUBLE,
    RB_MF_BOOLEAN, /* int8_t */
    RB_MF_BYTE,    /* uint8_t */
    RB_MF_STRING,  /* char * */
    RB_MF_STRUCT,  /* another rtbush type, inline: rb_mf_field.type */
} rb_mf_kind;

typedef struct rb_mf_dim {
    int size;            /* > 0: constant; 0: variable, its length in field len_field */
    int len_field;       /* variable: index in the type's fields of the integer length; else -1 */
    size_t len_offset;   /* variable: offsetof that length field */
    rb_mf_kind len_kind; /* variable: its kind (RB_MF_INT8 .. RB_MF_INT64) */
} rb_mf_dim;

struct rb_mf_type;

typedef struct rb_mf_field {
    const char *name;
    rb_mf_kind kind;
    size_t offset;        /* offsetof in the lcm-gen struct */
    size_t elem_size;     /* sizeof one element (a nested struct: its sizeof) */
    int ndim;             /* 0: a scalar */
    int variable;         /* 1: some dimension is variable, so every dimension is a pointer level */
    const rb_mf_dim *dim; /* ndim of them; NULL for a scalar */
    const struct rb_mf_type *type; /* RB_MF_STRUCT: the nested type; else NULL */
} rb_mf_field;

typedef struct rb_mf_type {
    const char *name;      /* "sim_status_t" */
    const char *full_name; /* "rtbush.sim_status_t" */
    const char *c_name;    /* "rtbush_sim_status_t" */
    size_t size;           /* sizeof the lcm-gen struct */
    int nfields;
    const rb_mf_field *fields;
    int64_t (*get_hash)(void); /* the fingerprint: the encoding's first 8 bytes, big-endian */
    int checked; /* 1: decode is rb_msgcheck.h's _decode_checked (strings, variable arrays) */
    /* the bytes used, or < 0 (RB_MSGCHECK_* for a checked type); free with cleanup on success */
    int (*decode)(const void *buf, int size, void *msg);
    void (*cleanup)(void *msg);                          /* after a successful decode */
    int (*encode)(void *buf, int size, const void *msg); /* bytes written, < 0 if short */
    int (*encoded_size)(const void *msg);
} rb_mf_type;

/* Every type of msgs/rtbush/<type>.lcm, ordered by c_name (the generated table). */
extern const rb_mf_type *const rb_mf_types[];
extern const int rb_mf_ntypes;

/* The type whose fingerprint is hash, or NULL. */
const rb_mf_type *rb_mf_by_hash(int64_t hash);
/* The type whose first 8 bytes (the fingerprint) buf starts with, or NULL (also when size < 8). */
const rb_mf_type *rb_mf_of_bytes(const void *buf, int size);
/* By name ("sim_status_t") or full name ("rtbush.sim_status_t"), or NULL. */
const rb_mf_type *rb_mf_by_name(const char *name);
/* A field of t by name, or NULL. */
const rb_mf_field *rb_mf_field_by_name(const rb_mf_type *t, const char *name);
/* "int64_t", "double", "string", the nested type's full name, ... */
const char *rb_mf_kind_name(const rb_mf_field *f);

/* Length of dimension d of field f in msg (the struct that holds f): the constant, or the
 * length field's value (0 when it is negative). */
long rb_mf_dim_len(const rb_mf_field *f, int d, const void *msg);
/* Address of the element idx[0..ndim-1] of f in msg (msg + offset for a scalar), each index
 * within rb_mf_dim_len; NULL when a variable array's pointer is NULL. */
const void *rb_mf_elem(const rb_mf_field *f, const void *msg, const long *idx);

/* A scalar element's value, from the address rb_mf_elem or rb_mf_walk gives: rb_mf_int for the
 * integer kinds (int8 .. int64, boolean, byte), rb_mf_real for float and double (and the
 * integers, converted), rb_mf_str for a string ("" for NULL). */
int64_t rb_mf_int(rb_mf_kind k, const void *p);
double rb_mf_real(rb_mf_kind k, const void *p);
const char *rb_mf_str(const void *p);
static inline int rb_mf_is_int(rb_mf_kind k)
{
    return k == RB_MF_INT8 || k == RB_MF_INT16 || k == RB_MF_INT32 || k == RB_MF_INT64 ||
           k == RB_MF_BOOLEAN || k == RB_MF_BYTE;
}

/* Called once per scalar element, in column order: its column name, kind and address. A
 * nonzero return stops the walk, which returns it. */
typedef int (*rb_mf_visit_fn)(void *ctx, const char *column, rb_mf_kind kind, const void *p);
/* Visit every scalar of msg (of type t), arrays flattened, nested structs expanded. 0, the
 * visitor's nonzero return, or -1 when a column name would not fit in RB_MF_NAME_MAX. */
int rb_mf_walk(const rb_mf_type *t, const void *msg, rb_mf_visit_fn fn, void *ctx);
/* The number of columns of msg and a hash (FNV-1a) of their names in order: two messages of a
 * type have the same columns when these are equal (bushing_loads_t: the same n). -1 as
 * rb_mf_walk. */
int rb_mf_columns(const rb_mf_type *t, const void *msg, long *ncolumns, uint64_t *hash);

#ifdef __cplusplus
}
#endif
#endif
