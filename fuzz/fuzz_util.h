/* fuzz_util.h: what the fuzz targets share (fuzz/README.md).
 *
 * The loaders under test read files by path, so an input is handed to them as a file: its bytes
 * written to one memfd per process (no file on disk, nothing left behind) named by
 * /proc/self/fd/N. Their error messages then read "/proc/self/fd/N:line:col: ...".
 *
 * Invariants a target checks on top of "no crash, no sanitizer report" fail through
 * FUZZ_CHECK, which prints file:line and the broken condition and aborts, so that the replay
 * tests (fuzz/replay_main.c) fail on them in every build, sanitized or not.
 */
#ifndef RB_FUZZ_UTIL_H
#define RB_FUZZ_UTIL_H

#include <stddef.h>
#include <stdint.h>

#include "rb.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Write data[size] into this process's memfd (created on the first call) and return its path,
 * "/proc/self/fd/N". Aborts if the memfd cannot be made or written (not an input problem). */
const char *fuzz_file(const uint8_t *data, size_t size);

/* Abort with file:line and the condition when cond is false. */
#define FUZZ_CHECK(cond)                                                                           \
    do {                                                                                           \
        if (!(cond)) fuzz_fail(__FILE__, __LINE__, #cond);                                         \
    } while (0)
void fuzz_fail(const char *file, int line, const char *what) __attribute__((noreturn));

/* A loader's error after a failed load: the file is the path given, the message is not empty,
 * line and col are >= 0 (0: none) and a column comes with a line. Aborts otherwise. */
void fuzz_check_error(const rb_error *e, const char *path);

#ifdef __cplusplus
}
#endif
#endif
