/* rb_base.h: what every layer of rtbush shares (server/base, no dependency): load-time errors
 * with file, line and column, and the programming-error assert. The engine's rb.h includes it;
 * the real-time kernel, auth, the clients and the tools include it directly. */
#ifndef RB_BASE_H
#define RB_BASE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Loading and compiling errors: file:line:col: message. line/col are 0 when unknown. */
typedef struct rb_error {
    char file[256];
    int line, col;
    char msg[512];
} rb_error;

/* Fill err (may be NULL) and return -1. printf-style. */
int rb_error_set(rb_error *err, const char *file, int line, int col, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
/* "file:line:col: msg" into buf. */
const char *rb_error_str(const rb_error *err, char *buf, size_t n);

/* Programming errors (violated preconditions): names function, file and line, then aborts. */
#define RB_ASSERT(cond)                                                                            \
    do {                                                                                           \
        if (!(cond)) rb_assert_fail(#cond, __func__, __FILE__, __LINE__);                          \
    } while (0)
void rb_assert_fail(const char *expr, const char *func, const char *file, int line)
    __attribute__((noreturn));

#ifdef __cplusplus
}
#endif
#endif
