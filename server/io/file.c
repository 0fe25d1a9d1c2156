/* file.c: see rb_file.h. */
#include "rb_file.h"

#include <errno.h>
#include <stdlib.h>
#include <fcntl.h>
#include <string.h>
#include <linux/magic.h>
#include <sys/stat.h>
#include <sys/vfs.h>
#include <unistd.h>

static const char *kind_refused(mode_t m)
{
    if (S_ISFIFO(m)) return "it is a FIFO (only regular files are read)";
    if (S_ISDIR(m)) return "it is a directory (only regular files are read)";
    if (S_ISCHR(m) || S_ISBLK(m)) return "it is a device (only regular files are read)";
    if (S_ISSOCK(m)) return "it is a socket (only regular files are read)";
    return "it is not a regular file (only regular files are read)";
}

FILE *rb_file_open_read(const char *path, const char *mode, const char **why)
{
    const char *dummy;
    if (!why) why = &dummy;
    *why = NULL;
    if (!path || !mode || mode[0] != 'r' || strchr(mode, '+') || strchr(mode, 'w')) {
        *why = "bad arguments (a path and a read mode expected)";
        errno = EINVAL;
        return NULL;
    }
    /* O_NONBLOCK: opening a FIFO without a writer would otherwise block here */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        *why = strerror(errno);
        return NULL;
    }
    struct stat st;
    if (fstat(fd, &st) != 0) {
        int e = errno;
        close(fd);
        errno = e;
        *why = strerror(e);
        return NULL;
    }
    if (!S_ISREG(st.st_mode)) {
        close(fd);
        errno = S_ISDIR(st.st_mode) ? EISDIR : EINVAL;
        *why = kind_refused(st.st_mode);
        return NULL;
    }
    /* kernel pseudo-files call themselves regular but may block a read (/proc/kmsg) or never
     * end (as rtbush-server's SET_SCENARIO check refuses them) */
    struct statfs fs;
    if (fstatfs(fd, &fs) == 0 && (fs.f_type == PROC_SUPER_MAGIC || fs.f_type == SYSFS_MAGIC ||
                                  fs.f_type == DEBUGFS_MAGIC || fs.f_type == TRACEFS_MAGIC)) {
        close(fd);
        errno = EINVAL;
        *why = "it is on a kernel pseudo-file system (/proc, /sys: only regular files are read)";
        return NULL;
    }
    int fl = fcntl(fd, F_GETFL);
    if (fl < 0 || fcntl(fd, F_SETFL, fl & ~O_NONBLOCK) < 0) {
        int e = errno;
        close(fd);
        errno = e;
        *why = strerror(e);
        return NULL;
    }
    FILE *f = fdopen(fd, mode);
    if (!f) {
        int e = errno;
        close(fd);
        errno = e;
        *why = strerror(e);
    }
    return f;
}

FILE *rb_file_open_write(const char *prog, const char *path)
{
    FILE *f = fopen(path, "w");
    if (!f) fprintf(stderr, "%s: cannot write %s: %s\n", prog, path, strerror(errno));
    return f;
}

/* ferror, fflush, fclose; 0, the errno of the failure, or -1 when a write failed earlier and
 * nothing says why any more */
static int close_checked(FILE *f, int do_close)
{
    int failed = ferror(f) != 0, e = 0;
    errno = 0;
    /* after an earlier failed write glibc retries the pending bytes here: the errno is real */
    if (fflush(f) != 0) failed = 1, e = errno;
    if (do_close) {
        errno = 0;
        if (fclose(f) != 0) failed = 1, e = e ? e : errno;
    } else if (ferror(f)) {
        failed = 1;
    }
    return failed ? (e ? e : -1) : 0;
}

static const char *reason(int e)
{
    return e > 0 ? strerror(e) : "an earlier write to it failed";
}

int rb_file_close_checked(FILE *f)
{
    int e = f ? close_checked(f, 1) : 0;
    return e < 0 ? EIO : e;
}

int rb_file_close_write(FILE *f, const char *prog, const char *path)
{
    return rb_file_close_write_errno(f, prog, path, 0);
}

int rb_file_close_write_errno(FILE *f, const char *prog, const char *path, int earlier)
{
    if (!f) return 0;
    int e = close_checked(f, 1);
    if (!e) return 0;
    if (e < 0 && earlier > 0) e = earlier;
    fprintf(stderr, "%s: writing %s failed: %s\n", prog, path, reason(e));
    return -1;
}

int rb_file_check_stdout(const char *prog)
{
    int e = close_checked(stdout, 0);
    if (!e) return 0;
    fprintf(stderr, "%s: writing standard output failed: %s\n", prog, reason(e));
    return -1;
}

char *rb_file_read_all(const char *path, size_t max, size_t *n, const char **why)
{
    const char *dummy;
    if (!why) why = &dummy;
    *n = 0;
    FILE *f = rb_file_open_read(path, "rb", why);
    if (!f) return NULL;
    size_t cap = 1 << 16, len = 0;
    char *buf = malloc(cap);
    int too_large = 0;
    while (buf) {
        if (len == cap) {
            if (cap > max) {
                too_large = 1;
                break;
            }
            char *b = realloc(buf, cap * 2);
            if (!b) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = b, cap *= 2;
        }
        size_t k = fread(buf + len, 1, cap - len, f);
        len += k;
        if (k == 0) break;
    }
    int ioerr = ferror(f);
    fclose(f);
    if (!buf || ioerr || too_large || len > max) {
        free(buf);
        *why = ioerr ? "read error" : !buf ? "out of memory" : "larger than the limit";
        return NULL;
    }
    *n = len;
    return buf;
}
