/* inputs.c: driver input histories (rb_inputs.h): the scenario input CSV, read and checked
 * whole, and its piecewise-linear values. Moved here from server/car/car.c unchanged, so that the
 * clients (rtbush-replay) read the same CSVs as the server without the car. */
#include "rb_inputs.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb_file.h"

void rb_inputs_free(rb_input_series *s)
{
    free(s->t), free(s->steer), free(s->throttle), free(s->brake), free(s->drive_torque);
    memset(s, 0, sizeof *s);
}

static int split_csv(char *line, char **f, int max)
{
    int n = 0;
    char *p = line;
    while (n < max) {
        while (*p == ' ' || *p == '\t')
            p++;
        f[n++] = p;
        char *c = strchr(p, ',');
        if (!c) break;
        *c = 0;
        p = c + 1;
    }
    for (int k = 0; k < n; k++) { /* trim the end */
        char *e = f[k] + strlen(f[k]);
        while (e > f[k] && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r' || e[-1] == '\n'))
            *--e = 0;
    }
    return n;
}

/* One line into buf (at most n - 1 bytes, the '\n' kept, NUL-terminated): its length, 0 at the
 * end of the file, -1 when longer than n - 1, -2 when it holds a NUL byte (*nul_col: its 1-based
 * column). fgets would stop silently at a NUL: a UTF-16 file looked like a too long line. */
static long read_line(FILE *f, char *buf, size_t n, int *nul_col)
{
    size_t k = 0;
    int c, nul = 0;
    while ((c = getc(f)) != EOF) {
        if (!c && !nul) nul = (int)k + 1;
        if (k + 1 >= n) return -1;
        buf[k++] = (char)c;
        if (c == '\n') break;
    }
    buf[k] = 0;
    if (nul) return *nul_col = nul, -2;
    return (long)k;
}

/* name with the bytes outside printable ASCII as \xHH (a byte-order mark, a stray control
 * character), for messages */
static const char *visible(const char *name, char *out, size_t n)
{
    size_t k = 0;
    for (const unsigned char *p = (const unsigned char *)name; *p && k + 5 < n; p++) {
        if (*p >= 0x20 && *p < 0x7f)
            out[k++] = (char)*p;
        else
            k += (size_t)snprintf(out + k, n - k, "\\x%02X", *p);
    }
    out[k] = 0;
    return out;
}

int rb_inputs_load_csv(const char *path, rb_input_series *s, rb_error *err)
{
    static const char *names[5] = {"time", "steering_wheel_angle", "throttle", "brake",
                                   "drive_torque"};
    memset(s, 0, sizeof *s);
    const char *why;
    FILE *f = rb_file_open_read(path, "r", &why); /* a regular file only: not a FIFO */
    if (!f) return rb_error_set(err, path, 0, 0, "cannot open the input file: %s", why);
    char line[1024];
    int col[5] = {-1, -1, -1, -1, -1}, ncol = 0, lineno = 0, cap = 0, header = 0;
    int rc = 0, nul_col = 0;
    long len;
    while ((len = read_line(f, line, sizeof line, &nul_col)) != 0) {
        lineno++;
        if (len == -1) {
            rc = rb_error_set(err, path, lineno, 1, "line longer than %d characters",
                              (int)sizeof line - 1);
            break;
        }
        if (lineno == 1 && ((unsigned char)line[0] == 0xFF || (unsigned char)line[0] == 0xFE) &&
            ((unsigned char)line[1] ^ (unsigned char)line[0]) == 0x01) {
            rc = rb_error_set(err, path, 1, 1,
                              "the file is UTF-16 (a byte-order mark %02X %02X): save it as UTF-8 "
                              "or ASCII",
                              (unsigned char)line[0], (unsigned char)line[1]);
            break;
        }
        if (len == -2) {
            rc = rb_error_set(err, path, lineno, nul_col,
                              "a NUL byte: the file is binary or UTF-16 (CSV files are read as "
                              "UTF-8 or ASCII)");
            break;
        }
        char *p = line;
        /* a UTF-8 byte-order mark (spreadsheets write one) is not part of the first column */
        if (lineno == 1 && !strncmp(p, "\xEF\xBB\xBF", 3)) p += 3;
        while (*p == ' ' || *p == '\t')
            p++;
        if (*p == '#' || *p == '\n' || *p == '\r' || !*p) continue;
        char *fld[16];
        int n = split_csv(p, fld, 16);
        if (!header) {
            header = 1;
            ncol = n;
            for (int k = 0; k < n; k++) {
                int known = -1;
                for (int q = 0; q < 5; q++)
                    if (!strcmp(fld[k], names[q])) known = q;
                if (known < 0) {
                    char vis[200];
                    rc = rb_error_set(err, path, lineno, 1,
                                      "unknown column '%s' (expected time, steering_wheel_angle, "
                                      "throttle, brake, drive_torque)",
                                      visible(fld[k], vis, sizeof vis));
                    break;
                }
                if (col[known] >= 0) {
                    rc = rb_error_set(err, path, lineno, 1, "column '%s' given twice", fld[k]);
                    break;
                }
                col[known] = k;
            }
            if (rc) break;
            if (col[0] < 0) {
                rc = rb_error_set(err, path, lineno, 1, "the header has no 'time' column");
                break;
            }
            continue;
        }
        if (n != ncol) {
            rc = rb_error_set(err, path, lineno, 1, "expected %d fields (got %d)", ncol, n);
            break;
        }
        if (s->n == cap) {
            cap = cap ? 2 * cap : 256;
            double **arr[5] = {&s->t, &s->steer, &s->throttle, &s->brake, &s->drive_torque};
            for (int q = 0; q < 5; q++) {
                double *na = realloc(*arr[q], sizeof(double) * (size_t)cap);
                if (!na) {
                    rc = rb_error_set(err, path, lineno, 1, "out of memory");
                    break;
                }
                *arr[q] = na;
            }
            if (rc) break;
        }
        double v[5] = {0, 0, 0, 0, 0};
        for (int q = 0; q < 5 && !rc; q++) {
            if (col[q] < 0) continue;
            char *end;
            errno = 0;
            v[q] = strtod(fld[col[q]], &end);
            if (errno || end == fld[col[q]] || *end || !isfinite(v[q]))
                rc = rb_error_set(err, path, lineno, 1, "field '%s': expected a number (got '%s')",
                                  names[q], fld[col[q]]);
        }
        if (rc) break;
        if ((v[2] < 0 || v[2] > 1) || (v[3] < 0 || v[3] > 1)) {
            rc = rb_error_set(err, path, lineno, 1,
                              "throttle and brake must be within 0..1 (got %g, %g)", v[2], v[3]);
            break;
        }
        if (s->n > 0 && !(v[0] > s->t[s->n - 1])) {
            rc = rb_error_set(err, path, lineno, 1,
                              "field 'time': %g is not after the previous time %g", v[0],
                              s->t[s->n - 1]);
            break;
        }
        s->t[s->n] = v[0], s->steer[s->n] = v[1], s->throttle[s->n] = v[2];
        s->brake[s->n] = v[3], s->drive_torque[s->n] = v[4];
        s->n++;
    }
    fclose(f);
    if (!rc && s->n == 0) rc = rb_error_set(err, path, lineno, 0, "no input rows");
    if (rc) rb_inputs_free(s);
    return rc;
}

void rb_inputs_at(const rb_input_series *s, double t, double v[4], double rate[4])
{
    const double *cols[4] = {s->steer, s->throttle, s->brake, s->drive_torque};
    int k = 0;
    if (t <= s->t[0] || s->n == 1) {
        for (int q = 0; q < 4; q++)
            v[q] = cols[q][0], rate[q] = 0;
        return;
    }
    if (t >= s->t[s->n - 1]) {
        for (int q = 0; q < 4; q++)
            v[q] = cols[q][s->n - 1], rate[q] = 0;
        return;
    }
    int lo = 0, hi = s->n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (s->t[mid] <= t)
            lo = mid;
        else
            hi = mid;
    }
    k = lo;
    double h = s->t[k + 1] - s->t[k], a = (t - s->t[k]) / h;
    for (int q = 0; q < 4; q++) {
        rate[q] = (cols[q][k + 1] - cols[q][k]) / h;
        v[q] = cols[q][k] + a * (cols[q][k + 1] - cols[q][k]);
    }
}

static double clamp_pedal(double v)
{
    return v < 0 ? 0 : (v > 1 ? 1 : v);
}

void rb_inputs_driver_at(const rb_input_series *s, double max_drive_torque, double t, double out[3])
{
    double v[4], rate[4];
    rb_inputs_at(s, t, v, rate);
    out[0] = v[0];
    out[1] = clamp_pedal(v[1] + (v[3] != 0 && max_drive_torque > 0 ? v[3] / max_drive_torque : 0));
    out[2] = clamp_pedal(v[2]);
}

