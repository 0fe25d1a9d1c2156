/* yaml_file.c: see rb_yaml.h. */
#include "rb_yaml.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "rb_file.h"

/* 1-based line and column of a byte offset of buf (reader errors carry only the offset). */
static void offset_to_mark(const unsigned char *buf, size_t n, size_t offset, int *line, int *col)
{
    *line = 1, *col = 1;
    for (size_t k = 0; k < offset && k < n; k++) {
        if (buf[k] == '\n')
            ++*line, *col = 1;
        else
            ++*col;
    }
}

static int syntax_error(const yaml_parser_t *p, const unsigned char *buf, size_t n,
                        const char *path, rb_error *err)
{
    int line = (int)p->problem_mark.line + 1, col = (int)p->problem_mark.column + 1;
    const char *problem = p->problem ? p->problem : "unknown problem";
    switch (p->error) {
    case YAML_MEMORY_ERROR:
        return rb_error_set(err, path, 0, 0, "out of memory while reading YAML");
    case YAML_READER_ERROR:
        offset_to_mark(buf, n, p->problem_offset, &line, &col);
        if (p->problem_value >= 0)
            return rb_error_set(err, path, line, col, "YAML syntax error: %s (byte #x%02X)",
                                problem, (unsigned)p->problem_value);
        return rb_error_set(err, path, line, col, "YAML syntax error: %s", problem);
    default:
        if (p->context)
            return rb_error_set(
                err, path, line, col, "YAML syntax error: %s (%s at line %d, col %d)", problem,
                p->context, (int)p->context_mark.line + 1, (int)p->context_mark.column + 1);
        return rb_error_set(err, path, line, col, "YAML syntax error: %s", problem);
    }
}

/* The whole file, NUL-terminated, into *buf. */
static int read_all(const char *path, const char *what, unsigned char **buf, size_t *n,
                    rb_error *err)
{
    const char *why;
    FILE *f = rb_file_open_read(path, "rb", &why);
    if (!f) return rb_error_set(err, path, 0, 0, "cannot open %s: %s", what, why);
    size_t cap = 4096, len = 0;
    unsigned char *b = malloc(cap + 1);
    for (;;) {
        if (!b) {
            fclose(f);
            return rb_error_set(err, path, 0, 0, "out of memory reading %s", what);
        }
        len += fread(b + len, 1, cap - len, f);
        if (len < cap) break;
        if (cap >= (size_t)RB_YAML_MAX_BYTES) {
            free(b);
            fclose(f);
            return rb_error_set(err, path, 0, 0, "%s is larger than %ld MiB", what,
                                RB_YAML_MAX_BYTES >> 20);
        }
        cap *= 2;
        unsigned char *nb = realloc(b, cap + 1);
        if (!nb) free(b);
        b = nb;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(b);
        return rb_error_set(err, path, 0, 0, "cannot read %s: %s", what, strerror(errno));
    }
    b[len] = 0;
    *buf = b, *n = len;
    return 0;
}

/* The nesting pass: libyaml's events, the depth of collections counted, stopped past the limit. */
static int check_depth(const unsigned char *buf, size_t n, const char *path, rb_error *err)
{
    yaml_parser_t p;
    if (!yaml_parser_initialize(&p)) return rb_error_set(err, path, 0, 0, "out of memory");
    yaml_parser_set_input_string(&p, buf, n);
    int depth = 0, rc = 0;
    for (;;) {
        yaml_event_t ev;
        if (!yaml_parser_parse(&p, &ev)) {
            rc = syntax_error(&p, buf, n, path, err);
            break;
        }
        yaml_event_type_t t = ev.type;
        if (t == YAML_SEQUENCE_START_EVENT || t == YAML_MAPPING_START_EVENT) {
            if (++depth > RB_YAML_MAX_DEPTH) {
                rc = rb_error_set(
                    err, path, (int)ev.start_mark.line + 1, (int)ev.start_mark.column + 1,
                    "a %s nested deeper than %d levels (the files of rtbush nest a "
                    "few levels; this limit keeps loading fast)",
                    t == YAML_SEQUENCE_START_EVENT ? "list" : "mapping", RB_YAML_MAX_DEPTH);
                yaml_event_delete(&ev);
                break;
            }
        } else if (t == YAML_SEQUENCE_END_EVENT || t == YAML_MAPPING_END_EVENT) {
            depth--;
        }
        yaml_event_delete(&ev);
        if (t == YAML_STREAM_END_EVENT) break;
    }
    yaml_parser_delete(&p);
    return rc;
}

int rb_yaml_load(const char *path, const char *what, yaml_document_t *doc, rb_error *err)
{
    memset(doc, 0, sizeof *doc);
    unsigned char *buf = NULL;
    size_t n = 0;
    if (read_all(path, what, &buf, &n, err)) return -1;
    /* a NUL byte: binary, or UTF-16/32 without a byte-order mark (libyaml reads UTF-16 with one) */
    int utf16_bom =
        n >= 2 && ((buf[0] == 0xFF && buf[1] == 0xFE) || (buf[0] == 0xFE && buf[1] == 0xFF));
    const unsigned char *nul = utf16_bom ? NULL : memchr(buf, 0, n);
    if (nul) {
        int line, col;
        offset_to_mark(buf, n, (size_t)(nul - buf), &line, &col);
        rb_error_set(err, path, line, col,
                     "a NUL byte (byte %zu): %s is binary, or UTF-16 without a byte-order mark "
                     "(YAML files are read as UTF-8)",
                     (size_t)(nul - buf), what);
        free(buf);
        return -1;
    }
    if (check_depth(buf, n, path, err)) {
        free(buf);
        return -1;
    }
    yaml_parser_t p;
    if (!yaml_parser_initialize(&p)) {
        free(buf);
        return rb_error_set(err, path, 0, 0, "out of memory");
    }
    yaml_parser_set_input_string(&p, buf, n);
    int rc = 0;
    if (!yaml_parser_load(&p, doc)) { /* libyaml frees the partial document itself */
        memset(doc, 0, sizeof *doc);
        rc = syntax_error(&p, buf, n, path, err);
    } else {
        yaml_document_t next;
        if (!yaml_parser_load(&p, &next)) {
            rc = syntax_error(&p, buf, n, path, err);
        } else {
            yaml_node_t *r2 = yaml_document_get_root_node(&next);
            if (r2)
                rc = rb_error_set(err, path, (int)r2->start_mark.line + 1,
                                  (int)r2->start_mark.column + 1,
                                  "%s holds one YAML document (found a second one)", what);
            yaml_document_delete(&next);
        }
        if (rc) {
            yaml_document_delete(doc);
            memset(doc, 0, sizeof *doc);
        }
    }
    yaml_parser_delete(&p);
    free(buf);
    return rc;
}
