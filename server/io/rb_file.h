/* rb_file.h: the file handling every program shares (rtbush_io, no other dependency).
 *
 * Input: only regular files are opened. A FIFO nobody writes would block open() or the first
 * read forever, a device may never end; both are refused without blocking (O_NONBLOCK open, then
 * fstat), with a reason that names the file's kind.
 *
 * Output: a file's writes are checked when it is closed (ferror, fflush, fclose): a full disk or
 * an I/O error is reported with the file's name and makes the program's exit status non-zero,
 * rather than leaving a truncated file behind a success.
 */
#ifndef RB_FILE_H
#define RB_FILE_H

#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* fopen(path, mode) for reading ("r" or "rb"), only when path is a regular file (and not on
 * /proc, /sys, debugfs or tracefs, whose files say they are regular). NULL when it cannot be
 * opened or is no regular file; *why (may be NULL) then says why: strerror(errno) or "it is a
 * FIFO (only regular files are read)", "... a directory", "... a device", ... The returned
 * stream blocks as usual. */
FILE *rb_file_open_read(const char *path, const char *mode, const char **why);

/* The whole of the regular file path (rb_file_open_read) in a new buffer of *n bytes (the
 * caller frees it), at most max bytes. NULL when it cannot be read, with *why (may be NULL):
 * rb_file_open_read's reason, "read error", "larger than the limit" or "out of memory". */
char *rb_file_read_all(const char *path, size_t max, size_t *n, const char **why);

/* fopen(path, "w"); NULL with a message "prog: cannot write PATH: reason" on stderr. */
FILE *rb_file_open_write(const char *prog, const char *path);

/* Closes f (fopen'd for writing) and checks that every write to it succeeded: ferror, then
 * fflush, then fclose. 0, or -1 after printing "prog: writing PATH failed: reason" (e.g. "No
 * space left on device") on stderr. f may be NULL (then 0). */
int rb_file_close_write(FILE *f, const char *prog, const char *path);
/* The same, with the errno a caller saw at a failed write (0: none): glibc drops a buffer whose
 * write failed, so the close may find nothing left that says why. */
int rb_file_close_write_errno(FILE *f, const char *prog, const char *path, int earlier);

/* The check of rb_file_close_write without the message, for callers that report themselves:
 * 0, or the errno of the failure (EIO when the stream kept none). f is closed. */
int rb_file_close_checked(FILE *f);

/* The same check for stdout (the summary lines a program prints): fflush and ferror. 0, or -1
 * after printing "prog: writing standard output failed: reason". Call before returning from
 * main. */
int rb_file_check_stdout(const char *prog);

#ifdef __cplusplus
}
#endif
#endif
