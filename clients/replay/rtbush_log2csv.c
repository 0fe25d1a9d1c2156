/* rtbush-log2csv LOG.lcmlog OUTDIR: one CSV per channel of an rtbush LCM log, OUTDIR/<channel>.csv,
 * the columns named after the message fields (arrays flattened as name_0, name_1, ...; a 2-D
 * array as name_i_j), strings quoted (" doubled), doubles with 17 significant digits (exact
 * round trip). The first column, log_utime, is the event's log timestamp (us). A channel's type
 * is found from each event's fingerprint; an event that does not decode, of an unknown type, of
 * another type than the channel's first one, or (bushing_loads_t) with another n than the
 * channel's first one is skipped and counted. The log is read with rb_lcmlog (server/io): a
 * corrupted event is reported with its offset and counted, and the events after it are read.
 * Exit 0; 1 when the log cannot be read or a file cannot be written (every write is checked);
 * 2 on bad arguments; 3 when the log is damaged (the readable events were converted). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "rb_opt.h" /* the command line (server/base) */
#include "rb_file.h"
#include "rb_lcmlog.h"

#include "rb_msgcheck.h"
#include "rtbush_bushing_loads_t.h"
#include "rtbush_driver_input_t.h"
#include "rtbush_sim_control_t.h"
#include "rtbush_sim_status_t.h"
#include "rtbush_timing_t.h"
#include "rtbush_vehicle_state_t.h"

/* A column writer: in header mode it writes names, else values. */
typedef struct col {
    FILE *f;
    int header, first;
} col;

static void sep(col *c)
{
    if (!c->first) fputc(',', c->f);
    c->first = 0;
}
static void name(col *c, const char *n, int i, int j)
{
    sep(c);
    if (i < 0)
        fprintf(c->f, "%s", n);
    else if (j < 0)
        fprintf(c->f, "%s_%d", n, i);
    else
        fprintf(c->f, "%s_%d_%d", n, i, j);
}
static void I(col *c, const char *n, long long v)
{
    if (c->header)
        name(c, n, -1, -1);
    else
        sep(c), fprintf(c->f, "%lld", v);
}
static void D(col *c, const char *n, int i, int j, double v)
{
    if (c->header)
        name(c, n, i, j);
    else
        sep(c), fprintf(c->f, "%.17g", v);
}
static void S(col *c, const char *n, int i, const char *s)
{
    if (c->header) {
        name(c, n, i, -1);
        return;
    }
    sep(c);
    fputc('"', c->f);
    for (const char *p = s ? s : ""; *p; p++) {
        if (*p == '"') fputc('"', c->f);
        fputc(*p, c->f);
    }
    fputc('"', c->f);
}
static void DA(col *c, const char *n, const double *v, int len)
{
    for (int i = 0; i < len; i++)
        D(c, n, i, -1, v[i]);
}

static void w_driver_input(col *c, const rtbush_driver_input_t *m)
{
    I(c, "utime", m->utime), I(c, "seq", m->seq);
    D(c, "steering_wheel_angle", -1, -1, m->steering_wheel_angle);
    D(c, "throttle", -1, -1, m->throttle), D(c, "brake", -1, -1, m->brake);
    I(c, "gear", m->gear), I(c, "flags", m->flags);
}
static void w_vehicle_state(col *c, const rtbush_vehicle_state_t *m)
{
    I(c, "utime", m->utime), I(c, "tick", m->tick);
    DA(c, "position", m->position, 3), DA(c, "orientation", m->orientation, 4);
    DA(c, "rpy", m->rpy, 3), DA(c, "velocity", m->velocity, 3);
    DA(c, "acceleration", m->acceleration, 3), DA(c, "angular_velocity", m->angular_velocity, 3);
    D(c, "speed", -1, -1, m->speed);
    D(c, "steering_wheel_angle", -1, -1, m->steering_wheel_angle);
    DA(c, "road_wheel_angle", m->road_wheel_angle, 2), DA(c, "wheel_spin", m->wheel_spin, 4);
    DA(c, "wheel_load", m->wheel_load, 4);
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 3; j++)
            D(c, "tire_force", i, j, m->tire_force[i][j]);
    DA(c, "aligning_moment", m->aligning_moment, 4);
    I(c, "input_seq", m->input_seq);
}
static void w_bushing_loads(col *c, const rtbush_bushing_loads_t *m)
{
    I(c, "utime", m->utime), I(c, "tick", m->tick), I(c, "n", m->n);
    for (int i = 0; i < m->n; i++)
        S(c, "name", i, m->name[i]);
    for (int i = 0; i < m->n; i++)
        for (int j = 0; j < 6; j++)
            D(c, "deformation", i, j, m->deformation[i][j]);
    for (int i = 0; i < m->n; i++)
        for (int j = 0; j < 3; j++)
            D(c, "force", i, j, m->force[i][j]);
    for (int i = 0; i < m->n; i++)
        for (int j = 0; j < 3; j++)
            D(c, "moment", i, j, m->moment[i][j]);
    DA(c, "peak_force", m->peak_force, m->n);
}
static void w_timing(col *c, const rtbush_timing_t *m)
{
    I(c, "utime", m->utime), I(c, "tick", m->tick), I(c, "rate_hz", m->rate_hz);
    I(c, "substeps", m->substeps), I(c, "budget_ns", m->budget_ns);
    I(c, "window_ticks", m->window_ticks);
    I(c, "window_compute_p50_ns", m->window_compute_p50_ns);
    I(c, "window_compute_p99_ns", m->window_compute_p99_ns);
    I(c, "window_compute_max_ns", m->window_compute_max_ns);
    I(c, "window_wake_latency_p50_ns", m->window_wake_latency_p50_ns);
    I(c, "window_wake_latency_p99_ns", m->window_wake_latency_p99_ns);
    I(c, "window_wake_latency_max_ns", m->window_wake_latency_max_ns);
    I(c, "window_tick_overruns", m->window_tick_overruns);
    I(c, "window_skipped_ticks", m->window_skipped_ticks);
    I(c, "window_late_publishes", m->window_late_publishes);
    I(c, "total_compute_p50_ns", m->total_compute_p50_ns);
    I(c, "total_compute_p99_ns", m->total_compute_p99_ns);
    I(c, "total_compute_max_ns", m->total_compute_max_ns);
    I(c, "total_wake_latency_p50_ns", m->total_wake_latency_p50_ns);
    I(c, "total_wake_latency_p99_ns", m->total_wake_latency_p99_ns);
    I(c, "total_wake_latency_max_ns", m->total_wake_latency_max_ns);
    I(c, "total_tick_overruns", m->total_tick_overruns);
    I(c, "total_skipped_ticks", m->total_skipped_ticks);
    I(c, "total_late_publishes", m->total_late_publishes);
    D(c, "real_time_factor", -1, -1, m->real_time_factor);
    I(c, "input_age_us", m->input_age_us), I(c, "health", m->health);
    I(c, "stages", m->stages), I(c, "start_stages", m->start_stages);
    I(c, "peak_stages", m->peak_stages), I(c, "stage_raises", m->stage_raises);
    I(c, "stage_lowers", m->stage_lowers), I(c, "stage_saturated", m->stage_saturated);
    D(c, "spectral_radius", -1, -1, m->spectral_radius);
    D(c, "latent_root", -1, -1, m->latent_root);
}
static void w_sim_control(col *c, const rtbush_sim_control_t *m)
{
    I(c, "utime", m->utime), I(c, "seq", m->seq), I(c, "command", m->command);
    S(c, "argument", -1, m->argument);
}
static void w_sim_status(col *c, const rtbush_sim_status_t *m)
{
    I(c, "utime", m->utime), I(c, "state", m->state);
    S(c, "model", -1, m->model), S(c, "variant", -1, m->variant);
    S(c, "scenario", -1, m->scenario), S(c, "message", -1, m->message);
    I(c, "rejected_nonfinite", m->rejected_nonfinite);
    I(c, "rejected_range", m->rejected_range);
    I(c, "rejected_fingerprint", m->rejected_fingerprint);
    I(c, "rejected_truncated", m->rejected_truncated);
    I(c, "rejected_sequence", m->rejected_sequence);
    I(c, "rejected_other", m->rejected_other);
}

enum { T_INPUT, T_STATE, T_LOADS, T_TIMING, T_CONTROL, T_STATUS, T_N };
static const char *type_name[T_N] = {"driver_input_t", "vehicle_state_t", "bushing_loads_t",
                                     "timing_t",       "sim_control_t",   "sim_status_t"};

static int64_t hash_of(int t)
{
    switch (t) {
    case T_INPUT:
        return __rtbush_driver_input_t_get_hash();
    case T_STATE:
        return __rtbush_vehicle_state_t_get_hash();
    case T_LOADS:
        return __rtbush_bushing_loads_t_get_hash();
    case T_TIMING:
        return __rtbush_timing_t_get_hash();
    case T_CONTROL:
        return __rtbush_sim_control_t_get_hash();
    default:
        return __rtbush_sim_status_t_get_hash();
    }
}

/* Decode data as type t and write a header (header = 1) or a row. *n_out: bushing count.
 * 0, or -1 when it does not decode. */
static int emit(int t, const void *data, int len, col *c, int *n_out)
{
    int r = -1;
#define CASE_WITH(T, type, w, decode)                                                              \
    case T: {                                                                                      \
        type m;                                                                                    \
        if ((r = decode) < 0) return -1;                                                           \
        if (c) w(c, &m);                                                                           \
        type##_decode_cleanup(&m);                                                                 \
        break;                                                                                     \
    }
/* fixed-size types: the generated decoder is bounded; types with strings: rb_msgcheck.h */
#define CASE(T, type, w)         CASE_WITH(T, type, w, type##_decode(data, 0, len, &m))
#define CASE_CHECKED(T, type, w) CASE_WITH(T, type, w, type##_decode_checked(data, len, &m))
    switch (t) {
        CASE(T_INPUT, rtbush_driver_input_t, w_driver_input)
        CASE(T_STATE, rtbush_vehicle_state_t, w_vehicle_state)
        CASE(T_TIMING, rtbush_timing_t, w_timing)
        CASE_CHECKED(T_CONTROL, rtbush_sim_control_t, w_sim_control)
        CASE_CHECKED(T_STATUS, rtbush_sim_status_t, w_sim_status)
    case T_LOADS: {
        rtbush_bushing_loads_t m;
        if ((r = rtbush_bushing_loads_t_decode_checked(data, len, &m)) < 0) return -1;
        if (n_out) *n_out = m.n;
        if (c) w_bushing_loads(c, &m);
        rtbush_bushing_loads_t_decode_cleanup(&m);
        break;
    }
    }
#undef CASE_CHECKED
#undef CASE
#undef CASE_WITH
    return r < 0 ? -1 : 0;
}

typedef struct chan {
    char *name;
    int type, nb;
    FILE *f;
    long rows;
    char *path;
} chan;

/* OUTDIR/<channel>.csv with '/', '\\', '%' and control characters as %XX: one file per channel
 * (X/Y and X_Y no longer share X_Y.csv), none outside OUTDIR. */
static void csv_path(char *out, size_t n, const char *dir, const char *channel)
{
    char safe[4 * RB_LCMLOG_MAX_CHANNEL + 1];
    size_t k = 0;
    for (const unsigned char *p = (const unsigned char *)channel; *p && k + 4 < sizeof safe; p++) {
        if (*p == '/' || *p == '\\' || *p == '%' || *p < 0x20 || *p == 0x7f)
            k += (size_t)snprintf(safe + k, sizeof safe - k, "%%%02X", *p);
        else
            safe[k++] = (char)*p;
    }
    safe[k] = 0;
    snprintf(out, n, "%s/%s.csv", dir, safe);
}

int main(int argc, char **argv)
{
    const rb_opt opts[] = {RB_OPT_END};
    const rb_opt_prog prog = {
        "rtbush-log2csv", "LOG.lcmlog OUTDIR",
        "Writes OUTDIR/<channel>.csv for every channel of an rtbush LCM log: a header of\n"
        "the message's field names (log_utime first: the event's log time in us; arrays\n"
        "as name_0, name_1, ..., 2-D arrays as name_i_j; strings quoted), one row per\n"
        "event. Undecodable, unknown or mismatched events are skipped and counted. In the\n"
        "file names, /, \\, % and control characters are written as %XX.\n"
        "A corrupted event is reported with its file offset and counted; the reading\n"
        "resumes at the next sync word. OUTDIR is made if missing.",
        "Exit 0; 1 on I/O errors (a file that cannot be written in full: a full disk);\n"
        "2 on bad arguments; 3 when the log is damaged (what could be read is written).",
        2, 2, NULL, NULL};
    int first = rb_opt_parse(&prog, opts, argc, argv);
    if (first < 0) return RB_OPT_EXIT(first);
    argv += first - 1; /* argv[1], argv[2]: the log and the directory */
    const char *dir = argv[2];
    rb_lcmlog log;
    const char *why;
    if (rb_lcmlog_open(&log, argv[1], stderr, &why)) {
        fprintf(stderr, "rtbush-log2csv: %s: cannot open as an LCM log: %s\n", argv[1], why);
        return 1;
    }
    if (mkdir(dir, 0777) && errno != EEXIST) {
        fprintf(stderr, "rtbush-log2csv: cannot make %s: %s\n", dir, strerror(errno));
        rb_lcmlog_close(&log);
        return 1;
    }
    chan *ch = NULL;
    int nch = 0, rc = 0;
    long events = 0, undecodable = 0, unknown = 0, mismatched = 0;
    rb_lcmlog_event e, *ev = &e;
    int r = 0;
    while (!rc && (r = rb_lcmlog_next(&log, ev)) > 0) {
        events++;
        int type = -1;
        if (ev->datalen >= 8) {
            const uint8_t *b = ev->data;
            uint64_t h = 0;
            for (int i = 0; i < 8; i++)
                h = h << 8 | b[i];
            for (int t = 0; t < T_N; t++)
                if ((int64_t)h == hash_of(t)) type = t;
        }
        int nb = 0;
        if (type < 0) {
            unknown++;
        } else if (emit(type, ev->data, ev->datalen, NULL, &nb)) {
            undecodable++;
        } else {
            int k;
            for (k = 0; k < nch; k++)
                if (!strcmp(ch[k].name, ev->channel)) break;
            if (k == nch) {
                chan *nc = realloc(ch, (size_t)(nch + 1) * sizeof *ch);
                if (!nc) {
                    fprintf(stderr, "rtbush-log2csv: out of memory\n");
                    rc = 1;
                    break;
                }
                ch = nc;
                char path[4096];
                csv_path(path, sizeof path, dir, ev->channel);
                chan cn = {strdup(ev->channel), type, nb, fopen(path, "w"), 0, strdup(path)};
                if (!cn.f || !cn.name || !cn.path) {
                    fprintf(stderr, "rtbush-log2csv: cannot write %s: %s\n", path, strerror(errno));
                    if (cn.f) fclose(cn.f);
                    free(cn.name);
                    free(cn.path);
                    rc = 1;
                    break;
                }
                ch[nch++] = cn;
                col c = {cn.f, 1, 0};
                fprintf(cn.f, "log_utime");
                emit(type, ev->data, ev->datalen, &c, NULL);
                fputc('\n', cn.f);
            }
            if (ch[k].type != type || (type == T_LOADS && nb != ch[k].nb)) {
                mismatched++;
            } else {
                col c = {ch[k].f, 0, 0};
                fprintf(ch[k].f, "%lld", (long long)ev->timestamp);
                emit(type, ev->data, ev->datalen, &c, NULL);
                fputc('\n', ch[k].f);
                ch[k].rows++;
            }
        }
    }
    if (r < 0) rc = 1;
    int64_t damaged = log.damaged;
    rb_lcmlog_close(&log);
    for (int k = 0; k < nch; k++) {
        if (rb_file_close_write(ch[k].f, "rtbush-log2csv", ch[k].path)) rc = 1;
        printf("%s: %s, %ld rows\n", ch[k].name, type_name[ch[k].type], ch[k].rows);
        free(ch[k].name);
        free(ch[k].path);
    }
    free(ch);
    printf("%ld events, %d channels; skipped: %ld undecodable, %ld unknown type, %ld mismatched; "
           "%lld damaged\n",
           events, nch, undecodable, unknown, mismatched, (long long)damaged);
    if (rb_file_check_stdout("rtbush-log2csv")) rc = 1;
    return rc ? rc : damaged ? 3 : 0;
}
