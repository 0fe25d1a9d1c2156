/* rb_json_file.h: a JSON document written to a file with every write checked (header only: the
 * programs that include it link jansson, Debian libjansson-dev; rtbush_io itself does not).
 *
 * The document is encoded first (json_dumps) and written in one fwrite, so that a full disk is
 * reported with its errno ("prog: writing PATH failed: No space left on device", as
 * rb_file_close_write words it): json_dumpf's own chunked writes leave only ferror behind. */
#ifndef RB_JSON_FILE_H
#define RB_JSON_FILE_H

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "rb_file.h"

/* The flags every rtbush program writes JSON with: two-space indent, keys in insertion order,
 * reals with 12 significant digits (values are rounded to their printed precision first). */
#define RB_JSON_FLAGS (JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(12))

/* j and a newline to f (opened for path by rb_file_open_write), then f closed and checked.
 * 0, or -1 after a message naming prog and path. f is closed either way. */
static inline int rb_json_write_file(FILE *f, const json_t *j, const char *prog, const char *path)
{
    char *txt = json_dumps(j, RB_JSON_FLAGS);
    if (!txt) {
        fprintf(stderr, "%s: writing %s failed: the JSON could not be encoded\n", prog, path);
        fclose(f);
        return -1;
    }
    size_t n = strlen(txt);
    errno = 0;
    int e = fwrite(txt, 1, n, f) != n || fputc('\n', f) == EOF ? (errno ? errno : EIO) : 0;
    free(txt);
    if (e) {
        fprintf(stderr, "%s: writing %s failed: %s\n", prog, path, strerror(e));
        fclose(f);
        return -1;
    }
    return rb_file_close_write(f, prog, path);
}

/* The same, opening path itself. */
static inline int rb_json_write_path(const json_t *j, const char *prog, const char *path)
{
    FILE *f = rb_file_open_write(prog, path);
    return f ? rb_json_write_file(f, j, prog, path) : -1;
}

/* A JSON string of v: jansson refuses invalid UTF-8 (json_string gives NULL and the key would
 * silently go missing), so such bytes are written as '?' (a message from the bus or a log, a
 * path in another encoding). NULL only when out of memory. */
static inline json_t *rb_json_str(const char *v)
{
    json_t *j = json_string(v ? v : "");
    if (j) return j;
    size_t n = strlen(v);
    char *b = (char *)malloc(n + 1);
    if (!b) return NULL;
    /* keep valid UTF-8 sequences (checked the way jansson does: lead byte and continuations) */
    size_t o = 0;
    for (size_t i = 0; i < n;) {
        unsigned char c = (unsigned char)v[i];
        size_t len = c < 0x80             ? 1
                     : (c & 0xE0) == 0xC0 ? 2
                     : (c & 0xF0) == 0xE0 ? 3
                     : (c & 0xF8) == 0xF0 ? 4
                                          : 0;
        int ok = len > 0 && i + len <= n;
        for (size_t k = 1; ok && k < len; k++)
            ok = ((unsigned char)v[i + k] & 0xC0) == 0x80;
        if (ok && len > 1) { /* one sequence as a string of its own: overlong forms refused */
            char tmp[5] = {0};
            memcpy(tmp, v + i, len);
            json_t *t = json_string(tmp);
            ok = t != NULL;
            json_decref(t);
        }
        if (ok) {
            memcpy(b + o, v + i, len);
            o += len, i += len;
        } else {
            b[o++] = '?', i++;
        }
    }
    b[o] = 0;
    json_t *r = json_string(b);
    free(b);
    return r;
}

/* A JSON number of x: null when not finite (jansson refuses NaN and infinities). */
static inline json_t *rb_json_num(double x)
{
    return isfinite(x) ? json_real(x) : json_null();
}

#endif
