/* rb_yaml.h: the one way YAML files are read (model files, scenarios, the server configuration,
 * sweeps, controls, tracks): libyaml's document API behind the checks a file needs before it is
 * parsed.
 *
 * Why a nesting limit: libyaml's scanner looks through its whole stack of possible simple keys
 * for every token it fetches, one entry per open flow collection ([ or {), so a file nested d
 * levels deep costs about d times its size: 200 kB of [[[...]]] took 17.7 s to load, 400 kB 77 s.
 * The depth is counted on libyaml's events in a first pass that stops at the first collection
 * nested deeper than RB_YAML_MAX_DEPTH; the document is built in a second pass only then. Every
 * file rtbush reads nests at most 6 levels.
 */
#ifndef RB_YAML_H
#define RB_YAML_H

#include <yaml.h>

#include "rb_base.h"

#ifdef __cplusplus
extern "C" {
#endif

#define RB_YAML_MAX_DEPTH 64
#define RB_YAML_MAX_BYTES (64L * 1024 * 1024)

/* Reads path (a regular file only: no FIFO or device, rb_file.h; at most RB_YAML_MAX_BYTES),
 * refuses a NUL byte (a binary or UTF-16 file without a byte-order mark; with one libyaml reads
 * UTF-16 itself) and collections nested deeper than RB_YAML_MAX_DEPTH, then loads the file's one
 * YAML document into doc (yaml_document_delete it). `what` names the file in the messages ("the
 * model file", "the scenario"). 0, or -1 with err filled: file:line:col and what is wrong. An
 * empty file gives 0 and a document without a root node. */
int rb_yaml_load(const char *path, const char *what, yaml_document_t *doc, rb_error *err);

/* ---- reading a document node by node (node.c) ----------------------------------------------
 * One reader per document: every error it reports names path:line:col of the node at fault,
 * prefixed by `where` (the element being read, e.g. "body 'arm_l': ") for rb_yaml_fail and not
 * for rb_yaml_fail_raw. Getters return 1 when the key is present and valid, 0 when it is absent
 * and not required, -1 (err filled) on error. Numbers are plain decimal scalars (no quotes, no
 * .inf or .nan), finite, with the sign asked for. */
#define RB_YAML_NAME_MAX 64 /* a name's bytes + 1 (the engine's RB_NAME_MAX) */

typedef struct rb_yreader {
    const char *path;
    rb_error *err;
    yaml_document_t *doc;
    char where[160]; /* message prefix naming the element */
    char gotbuf[80]; /* the "(got ...)" text of the current message */
} rb_yreader;

enum rb_yaml_sign { RB_YAML_ANY = 0, RB_YAML_POSITIVE, RB_YAML_NONNEG };

int rb_yaml_line(const yaml_node_t *n); /* 1-based; 0 for NULL */
int rb_yaml_col(const yaml_node_t *n);
const char *rb_yaml_text(const yaml_node_t *n); /* a scalar's text */
int rb_yaml_is_scalar(const yaml_node_t *n);
int rb_yaml_is_null(const yaml_node_t *n); /* ~, null or nothing */
int rb_yaml_seq_len(const yaml_node_t *n);
yaml_node_t *rb_yaml_seq_item(rb_yreader *r, const yaml_node_t *seq, int k);
/* what a node holds for "(got ...)": the scalar quoted (cut at 40 characters) or its kind */
const char *rb_yaml_got(rb_yreader *r, const yaml_node_t *n);
int rb_yaml_fail(rb_yreader *r, const yaml_node_t *n, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
int rb_yaml_fail_raw(rb_yreader *r, const yaml_node_t *n, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
int rb_yaml_oom(rb_yreader *r, const yaml_node_t *n);
int rb_yaml_in_list(const char *key, const char *const *list);   /* NULL-terminated */
void rb_yaml_join(char *buf, size_t n, const char *const *list); /* "a, b, c" */
/* Every key a scalar of allowed[], none twice (libyaml accepts duplicate keys; this names both
 * positions). `in` names the mapping: "in body", "at the top level". */
int rb_yaml_check_keys(rb_yreader *r, const yaml_node_t *map, const char *in,
                       const char *const *allowed);
/* keys the section knows but this type does not use: "key 'coef' is not used by <what>" */
int rb_yaml_check_type_keys(rb_yreader *r, const yaml_node_t *map, const char *const *allowed,
                            const char *what);
const yaml_node_pair_t *rb_yaml_find_pair(rb_yreader *r, const yaml_node_t *map, const char *key);
yaml_node_t *rb_yaml_find(rb_yreader *r, const yaml_node_t *map, const char *key); /* value */
yaml_node_t *rb_yaml_find_key(rb_yreader *r, const yaml_node_t *map, const char *key);
/* The one number parser (every number rtbush reads from YAML, and the command-line values of
 * the server's keys): a plain decimal text of len bytes (no .inf, .nan, hex or blanks), finite.
 * 0, or one of: */
enum { RB_YAML_NOT_A_NUMBER = 1, RB_YAML_NOT_FINITE = 2 };
int rb_yaml_parse_num(const char *text, size_t len, double *out);
/* a number node; `label` names it ("key 'mass'", "key 'position', item 2") */
int rb_yaml_num(rb_yreader *r, const yaml_node_t *n, const char *label, int sign, double *out);
int rb_yaml_get_num(rb_yreader *r, const yaml_node_t *map, const char *key, int req, int sign,
                    double *out);
int rb_yaml_vec(rb_yreader *r, const yaml_node_t *v, const char *key, int n, double *out);
int rb_yaml_get_vec(rb_yreader *r, const yaml_node_t *map, const char *key, int n, int req,
                    double *out);
int rb_yaml_str(rb_yreader *r, const yaml_node_t *v, const char *label, const char **out);
/* a name: 1..RB_YAML_NAME_MAX-1 bytes, no blanks or control characters */
int rb_yaml_name(rb_yreader *r, const yaml_node_t *v, const char *label, const char **out);
int rb_yaml_get_name(rb_yreader *r, const yaml_node_t *map, const char *key, int req,
                     const char **out);
int rb_yaml_get_enum(rb_yreader *r, const yaml_node_t *map, const char *key, int req,
                     const char *const *names, int *out); /* *out = the index in names[] */
int rb_yaml_get_bool(rb_yreader *r, const yaml_node_t *map, const char *key, int *out);
int rb_yaml_get_count(rb_yreader *r, const yaml_node_t *map, const char *key,
                      int *out); /* 'auto' (0) or a positive integer */
/* a number in [lo, hi]: "key 'gain': expected a number in [0.01, 100] (got '200')" */
int rb_yaml_get_range(rb_yreader *r, const yaml_node_t *map, const char *key, int req, double lo,
                      double hi, double *out);
/* an integer in [lo, hi]: a plain scalar of digits with an optional sign (strtol: exact) */
int rb_yaml_int(rb_yreader *r, const yaml_node_t *n, const char *label, long lo, long hi,
                long *out);
int rb_yaml_get_int(rb_yreader *r, const yaml_node_t *map, const char *key, int req, long lo,
                    long hi, int *out);
/* any scalar, "" included, shorter than cap bytes (a free text: a device name, a label) */
int rb_yaml_get_text(rb_yreader *r, const yaml_node_t *map, const char *key, int req, size_t cap,
                     const char **out);
/* a mapping (or, when absent and not required, 0) */
int rb_yaml_get_map(rb_yreader *r, const yaml_node_t *map, const char *key, int req,
                    yaml_node_t **out);

/* A small YAML file read whole: rb_yaml_load(path, "the <what>"), then read(reader, root, out)
 * with a reader on the document; an empty file is "empty <what> file" at 1:1. 0, or -1 with err
 * filled (err is cleared first). */
/* rel resolved against the folder of the YAML file base (an absolute rel as it is) into out[n].
 * -1 when it does not fit: a cut path could name another file that exists. */
int rb_yaml_resolve_path(char *out, size_t n, const char *base, const char *rel);

typedef int (*rb_yaml_doc_reader)(rb_yreader *r, const yaml_node_t *root, void *out);
int rb_yaml_read_file(const char *path, const char *what, rb_yaml_doc_reader read, void *out,
                      rb_error *err);

#ifdef __cplusplus
}
#endif
#endif
