/* error.c: load-time error messages and the programming-error assert. */
#include "rb_base.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int rb_error_set(rb_error *err, const char *file, int line, int col, const char *fmt, ...)
{
    if (!err) return -1;
    snprintf(err->file, sizeof err->file, "%s", file ? file : "");
    err->line = line;
    err->col = col;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->msg, sizeof err->msg, fmt, ap);
    va_end(ap);
    return -1;
}

const char *rb_error_str(const rb_error *err, char *buf, size_t n)
{
    if (!err->file[0])
        snprintf(buf, n, "%s", err->msg);
    else if (err->line > 0)
        snprintf(buf, n, "%s:%d:%d: %s", err->file, err->line, err->col, err->msg);
    else
        snprintf(buf, n, "%s: %s", err->file, err->msg);
    return buf;
}

void rb_assert_fail(const char *expr, const char *func, const char *file, int line)
{
    fprintf(stderr, "rtbush: assertion '%s' failed in %s (%s:%d)\n", expr, func, file, line);
    abort();
}
