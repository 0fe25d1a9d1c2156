/* fuzz_util.c: the memfd that carries an input to a path-based loader, and the checks. */
#define _GNU_SOURCE /* memfd_create */
#include "fuzz_util.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

static int g_fd = -1;
static char g_path[64];

const char *fuzz_file(const uint8_t *data, size_t size)
{
    if (g_fd < 0) {
        g_fd = memfd_create("rtbush-fuzz", MFD_CLOEXEC);
        if (g_fd < 0) fuzz_fail(__FILE__, __LINE__, "memfd_create");
        snprintf(g_path, sizeof g_path, "/proc/self/fd/%d", g_fd);
    }
    if (ftruncate(g_fd, 0) != 0) fuzz_fail(__FILE__, __LINE__, "ftruncate");
    size_t done = 0;
    while (done < size) {
        ssize_t n = pwrite(g_fd, data + done, size - done, (off_t)done);
        if (n <= 0) fuzz_fail(__FILE__, __LINE__, "pwrite");
        done += (size_t)n;
    }
    return g_path;
}

void fuzz_fail(const char *file, int line, const char *what)
{
    fprintf(stderr, "%s:%d: fuzz invariant broken: %s\n", file, line, what);
    fflush(stderr);
    abort();
}

void fuzz_check_error(const rb_error *e, const char *path)
{
    char buf[900];
    rb_error_str(e, buf, sizeof buf);
    if (strcmp(e->file, path) != 0 || !e->msg[0] || e->line < 0 || e->col < 0 ||
        (e->col > 0 && e->line == 0)) {
        fprintf(stderr, "bad error report for %s: \"%s\" (line %d, col %d)\n", path, buf, e->line,
                e->col);
        fuzz_fail(__FILE__, __LINE__, "a failed load names the file, a position and a message");
    }
}
