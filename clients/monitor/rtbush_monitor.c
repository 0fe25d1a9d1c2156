/* rtbush-monitor: what an rtbush-server is doing, from its LCM messages (msgs/README.md).
 *
 * Live terminal view (ncurses) of SIM_STATUS, TIMING, VEHICLE_STATE and the BUSHING_LOADS peaks;
 * --once prints one snapshot (text or --json) for scripts; --send CMD sends one SIM_CONTROL.
 *
 * The dashboard (the text lines, and the JSON keys that summarise: state names, rates, stages,
 * |force| against its peak) is a layout written here. What lists fields comes from the field
 * table (rb_msgfields.h, generated from msgs/rtbush/<type>.lcm): the rejected_* counters (text
 * and JSON "rejected"), the window_* and total_* timing figures (JSON "window", "total"), and in
 * the JSON each message's "fields", every field of the last one received.
 */
#include <curses.h>
#include <errno.h>
#include <lcm/lcm.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rtbush_bushing_loads_t.h"
#include "rb_auth.h"
#include "rb_json_file.h"
#include "rb_client.h"
#include "rb_file.h"
#include "rb_msgcheck.h"
#include "rb_msgfields.h"
#include "rb_msgfields_types.h"
#include "rb_opt.h"
#include "rtbush_sim_control_t.h"
#include "rtbush_sim_status_t.h"
#include "rtbush_timing_t.h"
#include "rtbush_vehicle_state_t.h"

#define DEFAULT_URL    "udpm://239.255.76.67:7667?ttl=0"
#define DEFAULT_PREFIX "CAR1."
#define STR_MAX        256
#define MAX_BUSHINGS   64
#define RATE_RING      64
#define RAD2DEG        57.29577951308232

/* ---- options ------------------------------------------------------------------------------- */

typedef struct {
    const char *url, *prefix;
    int once, json;
    double timeout_s, span_s, refresh_hz;
    int send_cmd; /* -1: none */
    int need;     /* --once waits for: 1 SIM_STATUS, 2 TIMING, 3 both */
    const char *argument;
    const char *key;       /* --key: sign SIM_CONTROL (authenticated control) */
    const char *json_path; /* --json=FILE; NULL or "-": standard output */
} options;

static const char MONITOR_ABOUT[] =
    "Shows what an rtbush-server is doing, from its LCM messages (msgs/README.md):\n"
    "SIM_STATUS, TIMING, VEHICLE_STATE and the BUSHING_LOADS peaks.";
static const char MONITOR_FOOTER[] =
    "--send's seq is the sender's CLOCK_REALTIME in us, so it increases across runs.\n"
    "Live view keys: q quit, p pause, r resume, R reset, s start, x stop (R and x ask\n"
    "for y to confirm).\n"
    "The measured tick rate is the ticks per wall-clock second between received TIMING\n"
    "messages; the simulated rate is ticks per second of their utime.\n"
    "\n"
    "Exit status: 0; 1 when LCM cannot be opened or a message cannot be sent; 2 on bad\n"
    "options or key file; 3 when --once timed out before what --need asks for (the snapshot\n"
    "printed then has null for what is missing).";

static const char *const CMD_NAMES[] = {"start", "pause",        "resume",      "reset",
                                        "stop",  "set_scenario", "set_variant", NULL};
static const char *const NEED_NAMES[] = {"status", "timing", "both", NULL};

/* --json[=FILE]: the snapshot as JSON, on standard output or into FILE ("-": standard output) */
static int opt_json(const char *v, void *dest, char *err, size_t n)
{
    options *o = dest;
    if (v && !*v) {
        snprintf(err, n, "an empty file name (--json alone: standard output)");
        return -1;
    }
    o->json = 1;
    o->json_path = v;
    return 0;
}

/* 0, or RB_OPT_DONE / RB_OPT_USAGE (rb_opt.h) */
static int parse_options(int argc, char **argv, options *o)
{
    *o = (options){DEFAULT_URL, DEFAULT_PREFIX, 0, 0, 5.0, 1.0, 4.0, -1, 3, NULL, NULL, NULL};
    int need = 2; /* NEED_NAMES index: both */
    const rb_opt opts[] = {
        RB_STR("lcm-url", 0, &o->url, "URL", "LCM provider (default " DEFAULT_URL ")"),
        RB_CALL("prefix", 0, &o->prefix, "P",
                "channel prefix (default " DEFAULT_PREFIX "; \"\" for none)", rb_client_prefix),
        RB_NUM("refresh", 0, &o->refresh_hz, "HZ",
               "live view: redraws per second, 0.1..100 (default 4)", 0.1, 100),
        RB_FLAG("once", 0, &o->once,
                "print one snapshot and exit: waits up to --timeout s for at least one TIMING "
                "and one SIM_STATUS, and at least --span s between the first and last TIMING "
                "to measure the tick rate"),
        {.name = "json",
         .kind = RB_OPT_FN,
         .dest = o,
         .arg = "[=FILE]",
         .help = "with --once: the snapshot as JSON (default: text), on standard output or "
                 "into FILE",
         .fn = opt_json,
         .flags = RB_OPT_OPTIONAL},
        RB_NUM("timeout", 0, &o->timeout_s, "S", "with --once: longest wait, 0..3600 s (default 5)",
               0, 3600),
        RB_NUM("span", 0, &o->span_s, "S",
               "with --once: TIMING span for the measured rate, 0..3600 s (default 1)", 0, 3600),
        RB_CHOICE("need", 0, &need, "WHAT",
                  "with --once: wait for status (SIM_STATUS only; a paused server publishes no "
                  "TIMING), timing or both (default)",
                  NEED_NAMES),
        RB_CHOICE("send", 0, &o->send_cmd, "CMD",
                  "send one SIM_CONTROL and exit; CMD is start, pause, resume, reset, stop, "
                  "set_scenario (with --argument FILE) or set_variant (with --argument NAME, "
                  "e.g. ideal)",
                  CMD_NAMES),
        RB_STR("argument", 0, &o->argument, "ARG",
               "with --send set_scenario: the scenario file as the server sees it; with --send "
               "set_variant: the variant's name"),
        RB_STR("key", 0, &o->key, "FILE",
               "sign SIM_CONTROL (--send and the live keys) with this shared key (a server with "
               "auth.key_file; docs/security.md)"),
        RB_OPT_END};
    const rb_opt_prog prog = {
        "rtbush-monitor", "[options]", MONITOR_ABOUT, MONITOR_FOOTER, 0, 0, NULL, NULL};
    int k = rb_opt_parse(&prog, opts, argc, argv);
    if (k < 0) return k;
    o->need = need + 1; /* 1 SIM_STATUS, 2 TIMING, 3 both */
    if (o->json && !o->once) return rb_opt_usage_error(&prog, "--json needs --once");
    if (o->send_cmd >= 0 && o->once)
        return rb_opt_usage_error(&prog, "--send and --once do not go together");
    int with_arg = o->send_cmd == RTBUSH_SIM_CONTROL_T_SET_SCENARIO ||
                   o->send_cmd == RTBUSH_SIM_CONTROL_T_SET_VARIANT;
    if (with_arg && !o->argument)
        return rb_opt_usage_error(&prog, "--send %s needs --argument", CMD_NAMES[o->send_cmd]);
    if (o->argument && !with_arg)
        return rb_opt_usage_error(&prog,
                                  "--argument goes only with --send set_scenario or set_variant");
    return 0;
}

/* ---- what was received ------------------------------------------------------------------- */

typedef struct {
    double t; /* CLOCK_MONOTONIC at receipt (s) */
    int64_t tick, utime;
} rate_sample;

/* the last message of a channel as received, for the JSON "fields" (decoded when printed) */
typedef struct {
    unsigned char *data;
    int len, cap;
} raw_msg;

typedef struct {
    int have_status, have_timing, have_vehicle, have_loads;
    double status_t, timing_t, vehicle_t, loads_t; /* receipt times */
    long n_status, n_timing, n_vehicle, n_loads, n_bad;

    rtbush_sim_status_t status; /* strings point into the buffers below */
    char model[STR_MAX], variant[STR_MAX], scenario[STR_MAX], message[STR_MAX];
    char server_version[STR_MAX];

    rtbush_timing_t timing;
    rate_sample first, ring[RATE_RING];
    int ring_n, ring_head;

    rtbush_vehicle_state_t vehicle;

    int64_t loads_tick, loads_utime;
    int nb;
    char bname[MAX_BUSHINGS][64];
    double bforce[MAX_BUSHINGS], bpeak[MAX_BUSHINGS];
    int nb_total; /* n as sent (may exceed MAX_BUSHINGS) */

    raw_msg raw_status, raw_timing, raw_vehicle, raw_loads;
} monitor;

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void copy_str(char *dst, size_t cap, const char *src)
{
    snprintf(dst, cap, "%s", src ? src : "");
}

/* Keep a decoded message's bytes (the monitor is no real-time loop: it may allocate). On no
 * memory the previous message is dropped, and its "fields" print null. */
static void keep_raw(raw_msg *r, const lcm_recv_buf_t *rbuf)
{
    int n = (int)rbuf->data_size;
    if (n > r->cap) {
        unsigned char *p = realloc(r->data, (size_t)n);
        if (!p) {
            r->len = 0;
            return;
        }
        r->data = p, r->cap = n;
    }
    memcpy(r->data, rbuf->data, (size_t)n);
    r->len = n;
}

static void on_status(const lcm_recv_buf_t *rbuf, const char *ch, void *u)
{
    monitor *m = u;
    rtbush_sim_status_t s;
    if (rtbush_sim_status_t_decode_checked(rbuf->data, (int)rbuf->data_size, &s) < 0) {
        m->n_bad++;
        return;
    }
    m->status = s;
    copy_str(m->model, sizeof m->model, s.model);
    copy_str(m->variant, sizeof m->variant, s.variant);
    copy_str(m->scenario, sizeof m->scenario, s.scenario);
    copy_str(m->message, sizeof m->message, s.message);
    copy_str(m->server_version, sizeof m->server_version, s.server_version);
    m->status.model = m->model, m->status.variant = m->variant;
    m->status.scenario = m->scenario, m->status.message = m->message;
    m->status.server_version = m->server_version;
    rtbush_sim_status_t_decode_cleanup(&s);
    keep_raw(&m->raw_status, rbuf);
    m->have_status = 1, m->n_status++, m->status_t = now_s();
}

static void on_timing(const lcm_recv_buf_t *rbuf, const char *ch, void *u)
{
    monitor *m = u;
    rtbush_timing_t t;
    if (rtbush_timing_t_decode(rbuf->data, 0, (int)rbuf->data_size, &t) < 0) {
        m->n_bad++;
        return;
    }
    double now = now_s();
    rate_sample smp = {now, t.tick, t.utime};
    if (m->have_timing && t.tick < m->timing.tick) m->ring_n = 0; /* a reset: start over */
    if (m->ring_n == 0) m->first = smp;
    m->ring[m->ring_head] = smp;
    m->ring_head = (m->ring_head + 1) % RATE_RING;
    if (m->ring_n < RATE_RING) m->ring_n++;
    m->timing = t;
    keep_raw(&m->raw_timing, rbuf);
    m->have_timing = 1, m->n_timing++, m->timing_t = now;
}

static void on_vehicle(const lcm_recv_buf_t *rbuf, const char *ch, void *u)
{
    monitor *m = u;
    rtbush_vehicle_state_t v;
    if (rtbush_vehicle_state_t_decode(rbuf->data, 0, (int)rbuf->data_size, &v) < 0) {
        m->n_bad++;
        return;
    }
    m->vehicle = v;
    keep_raw(&m->raw_vehicle, rbuf);
    m->have_vehicle = 1, m->n_vehicle++, m->vehicle_t = now_s();
}

static void on_loads(const lcm_recv_buf_t *rbuf, const char *ch, void *u)
{
    monitor *m = u;
    rtbush_bushing_loads_t b;
    if (rtbush_bushing_loads_t_decode_checked(rbuf->data, (int)rbuf->data_size, &b) < 0) {
        m->n_bad++;
        return;
    }
    m->loads_tick = b.tick, m->loads_utime = b.utime;
    m->nb_total = b.n < 0 ? 0 : b.n;
    m->nb = m->nb_total < MAX_BUSHINGS ? m->nb_total : MAX_BUSHINGS;
    for (int i = 0; i < m->nb; i++) {
        copy_str(m->bname[i], sizeof m->bname[i], b.name[i]);
        m->bforce[i] = sqrt(b.force[i][0] * b.force[i][0] + b.force[i][1] * b.force[i][1] +
                            b.force[i][2] * b.force[i][2]);
        m->bpeak[i] = b.peak_force[i];
    }
    rtbush_bushing_loads_t_decode_cleanup(&b);
    keep_raw(&m->raw_loads, rbuf);
    m->have_loads = 1, m->n_loads++, m->loads_t = now_s();
}

/* Tick rates from the TIMING samples: over the wall clock of their receipt and over their
 * simulated time. from_first: since the first sample (--once), else over the ring. */
static void tick_rates(const monitor *m, int from_first, double *wall_hz, double *sim_hz,
                       double *span)
{
    *wall_hz = *sim_hz = NAN, *span = 0;
    if (m->ring_n < 2) return;
    const rate_sample *last = &m->ring[(m->ring_head + RATE_RING - 1) % RATE_RING];
    const rate_sample *old =
        from_first ? &m->first : &m->ring[(m->ring_head + RATE_RING - m->ring_n) % RATE_RING];
    double dt = last->t - old->t;
    double dticks = (double)(last->tick - old->tick);
    double dsim = 1e-6 * (double)(last->utime - old->utime);
    *span = dt;
    if (dt > 0) *wall_hz = dticks / dt;
    if (dsim > 0) *sim_hz = dticks / dsim;
}

static const char *state_name(int s)
{
    static const char *const n[] = {"init", "ready", "running", "paused", "fault", "stopped"};
    return s >= 0 && s <= 5 ? n[s] : "unknown";
}

static const char *health_name(int h)
{
    static const char *const n[] = {"ok", "degraded", "fault"};
    return h >= 0 && h <= 2 ? n[h] : "unknown";
}

static void upper(char *dst, size_t cap, const char *src)
{
    size_t i = 0;
    for (; src[i] && i + 1 < cap; i++)
        dst[i] = (char)(src[i] >= 'a' && src[i] <= 'z' ? src[i] - 32 : src[i]);
    dst[i] = 0;
}

/* ---- JSON (through jansson, rb_json_file.h: strings from the bus that are not UTF-8 keep their
 * key with '?' for the bad bytes, a number that is not finite is null) ------------------------- */

static json_t *jfields(const rb_mf_type *t, const void *msg);

/* A scalar of any kind: integers exact, reals with jansson's 17 digits (exact), a string, a
 * nested struct as an object. */
static json_t *jscalar(const rb_mf_field *fd, const void *p)
{
    if (fd->kind == RB_MF_STRING) return rb_json_str(rb_mf_str(p));
    if (fd->kind == RB_MF_STRUCT) return jfields(fd->type, p);
    if (rb_mf_is_int(fd->kind)) return json_integer((json_int_t)rb_mf_int(fd->kind, p));
    return rb_json_num(rb_mf_real(fd->kind, p));
}

/* Field fd of msg: a scalar, or nested arrays for its dimensions. */
static json_t *jfield(const rb_mf_field *fd, const void *msg, int d, long *idx)
{
    if (d == fd->ndim) {
        const void *p = rb_mf_elem(fd, msg, idx);
        return p ? jscalar(fd, p) : json_null();
    }
    long n = rb_mf_dim_len(fd, d, msg);
    json_t *a = json_array();
    for (long i = 0; i < n; i++) {
        idx[d] = i;
        json_array_append_new(a, jfield(fd, msg, d + 1, idx));
    }
    return a;
}

/* Every field of msg (of type t) as an object, named as in the .lcm file. */
static json_t *jfields(const rb_mf_type *t, const void *msg)
{
    json_t *o = json_object();
    for (int i = 0; i < t->nfields; i++) {
        long idx[RB_MF_MAX_DIM];
        json_object_set_new(o, t->fields[i].name, jfield(&t->fields[i], msg, 0, idx));
    }
    return o;
}

/* The fields of msg whose names start with prefix, as {"rest of the name": value, ...}. */
static json_t *jprefixed(const rb_mf_type *t, const void *msg, const char *prefix)
{
    size_t n = strlen(prefix);
    json_t *o = json_object();
    for (int i = 0; i < t->nfields; i++) {
        const rb_mf_field *fd = &t->fields[i];
        if (strncmp(fd->name, prefix, n)) continue;
        long idx[RB_MF_MAX_DIM];
        json_object_set_new(o, fd->name + n, jfield(fd, msg, 0, idx));
    }
    return o;
}

/* "fields": every field of the last message received (r), decoded again; null when it no
 * longer decodes (cannot happen: it decoded when received) or was not kept. */
static void jraw(json_t *obj, const rb_mf_type *t, const raw_msg *r)
{
    static union {
        max_align_t align;
        unsigned char bytes[4096];
    } msg;
    memset(&msg, 0, sizeof msg);
    if (!r->len || t->size > sizeof msg.bytes || t->decode(r->data, r->len, &msg) < 0) {
        json_object_set_new(obj, "fields", json_null());
        return;
    }
    json_object_set_new(obj, "fields", jfields(t, &msg));
    t->cleanup(&msg);
}

static json_t *jvec(const double *v, int n)
{
    json_t *a = json_array();
    for (int i = 0; i < n; i++)
        json_array_append_new(a, rb_json_num(v[i]));
    return a;
}

#define SET(o, k, v) json_object_set_new((o), (k), (v))

static json_t *json_status(const monitor *m, double now)
{
    if (!m->have_status) return json_null();
    const rtbush_sim_status_t *s = &m->status;
    json_t *o = json_object();
    SET(o, "age_s", rb_json_num(now - m->status_t));
    SET(o, "utime", json_integer(s->utime));
    SET(o, "state", rb_json_str(state_name(s->state)));
    SET(o, "state_code", json_integer(s->state));
    SET(o, "model", rb_json_str(s->model));
    SET(o, "variant", rb_json_str(s->variant));
    SET(o, "scenario", rb_json_str(s->scenario));
    SET(o, "message", rb_json_str(s->message));
    SET(o, "rejected", jprefixed(&rb_mf_rtbush_sim_status_t, s, "rejected_"));
    SET(o, "dropped_queue_full", json_integer(s->dropped_queue_full));
    jraw(o, &rb_mf_rtbush_sim_status_t, &m->raw_status);
    return o;
}

static json_t *json_timing(const monitor *m, double now)
{
    if (!m->have_timing) return json_null();
    const rtbush_timing_t *t = &m->timing;
    json_t *o = json_object();
    SET(o, "age_s", rb_json_num(now - m->timing_t));
    SET(o, "utime", json_integer(t->utime));
    SET(o, "tick", json_integer(t->tick));
    SET(o, "rate_hz", json_integer(t->rate_hz));
    SET(o, "substeps", json_integer(t->substeps));
    SET(o, "budget_ns", json_integer(t->budget_ns));
    json_t *st = json_object();
    SET(st, "now", json_integer(t->stages));
    SET(st, "start", json_integer(t->start_stages));
    SET(st, "peak", json_integer(t->peak_stages));
    SET(st, "raises", json_integer(t->stage_raises));
    SET(st, "lowers", json_integer(t->stage_lowers));
    SET(st, "saturated", json_integer(t->stage_saturated));
    SET(st, "spectral_radius", rb_json_num(t->spectral_radius));
    SET(st, "latent_root", rb_json_num(t->latent_root));
    SET(o, "stages", st);
    SET(o, "window", jprefixed(&rb_mf_rtbush_timing_t, t, "window_"));
    SET(o, "total", jprefixed(&rb_mf_rtbush_timing_t, t, "total_"));
    SET(o, "real_time_factor", rb_json_num(t->real_time_factor));
    SET(o, "input_age_us", json_integer(t->input_age_us));
    SET(o, "health", rb_json_str(health_name(t->health)));
    SET(o, "health_code", json_integer(t->health));
    jraw(o, &rb_mf_rtbush_timing_t, &m->raw_timing);
    return o;
}

static json_t *json_vehicle(const monitor *m, double now)
{
    if (!m->have_vehicle) return json_null();
    const rtbush_vehicle_state_t *v = &m->vehicle;
    json_t *o = json_object();
    SET(o, "age_s", rb_json_num(now - m->vehicle_t));
    SET(o, "utime", json_integer(v->utime));
    SET(o, "tick", json_integer(v->tick));
    SET(o, "speed", rb_json_num(v->speed));
    SET(o, "speed_kmh", rb_json_num(3.6 * v->speed));
    SET(o, "position", jvec(v->position, 3));
    SET(o, "rpy", jvec(v->rpy, 3));
    SET(o, "yaw_rate", rb_json_num(v->angular_velocity[2]));
    SET(o, "steering_wheel_angle", rb_json_num(v->steering_wheel_angle));
    SET(o, "input_seq", json_integer(v->input_seq));
    jraw(o, &rb_mf_rtbush_vehicle_state_t, &m->raw_vehicle);
    return o;
}

static json_t *json_loads_(const monitor *m, double now)
{
    if (!m->have_loads) return json_null();
    json_t *o = json_object();
    SET(o, "age_s", rb_json_num(now - m->loads_t));
    SET(o, "tick", json_integer(m->loads_tick));
    SET(o, "n", json_integer(m->nb_total));
    json_t *a = json_array();
    for (int i = 0; i < m->nb; i++)
        json_array_append_new(a, json_pack("{s:o s:o s:o}", "name", rb_json_str(m->bname[i]),
                                           "force", rb_json_num(m->bforce[i]), "peak_force",
                                           rb_json_num(m->bpeak[i])));
    SET(o, "bushings", a);
    jraw(o, &rb_mf_rtbush_bushing_loads_t, &m->raw_loads);
    return o;
}

/* The --once --json document to f; -1 when it could not be encoded (out of memory). The writes
 * are checked by the caller when it closes f (rb_file_close_write, rb_file_check_stdout). */
static int print_json(FILE *f, const monitor *m, const options *o, double waited)
{
    double now = now_s();
    json_t *j = json_object();
    SET(j, "lcm_url", rb_json_str(o->url));
    SET(j, "prefix", rb_json_str(o->prefix));
    SET(j, "waited_s", rb_json_num(waited));
    SET(j, "complete", json_boolean(m->have_status && m->have_timing));
    SET(j, "received",
        json_pack("{sI sI sI sI sI}", "SIM_STATUS", (json_int_t)m->n_status, "TIMING",
                  (json_int_t)m->n_timing, "VEHICLE_STATE", (json_int_t)m->n_vehicle,
                  "BUSHING_LOADS", (json_int_t)m->n_loads, "undecodable", (json_int_t)m->n_bad));
    SET(j, "sim_status", json_status(m, now));
    SET(j, "timing", json_timing(m, now));
    double wall_hz, sim_hz, span;
    tick_rates(m, 1, &wall_hz, &sim_hz, &span);
    SET(j, "measured",
        json_pack("{so so so sI}", "tick_rate_hz", rb_json_num(wall_hz), "sim_tick_rate_hz",
                  rb_json_num(sim_hz), "span_s", rb_json_num(span), "timing_samples",
                  (json_int_t)m->ring_n));
    SET(j, "vehicle_state", json_vehicle(m, now));
    SET(j, "bushing_loads", json_loads_(m, now));
    char *txt = json_dumps(j, JSON_INDENT(2) | JSON_PRESERVE_ORDER);
    json_decref(j);
    if (!txt) return -1;
    fputs(txt, f);
    fputc('\n', f);
    free(txt);
    return 0;
}
#undef SET

/* ---- text (--once without --json, and the live view share the lines) -------------------- */

typedef void (*line_fn)(void *ctx, int attr, const char *fmt, ...);

static void us(char *b, size_t cap, int64_t ns)
{
    snprintf(b, cap, "%9.1f", 1e-3 * (double)ns);
}

/* The rejected_* counters of s (every one the table has) and the dropped-queue count, six to a
 * line, "name N" each; a line warns when one of its counts is not 0. */
static void rejected_lines(const rtbush_sim_status_t *s, line_fn line, void *ctx)
{
    const rb_mf_type *t = &rb_mf_rtbush_sim_status_t;
    char buf[512];
    size_t len = 0;
    int k = 0, warn = 0, lines = 0;
    for (int i = 0; i <= t->nfields; i++) {
        const rb_mf_field *fd = i < t->nfields ? &t->fields[i] : NULL;
        if (fd && (strncmp(fd->name, "rejected_", 9) || fd->ndim || !rb_mf_is_int(fd->kind)))
            continue;
        int64_t v = fd ? rb_mf_int(fd->kind, (const char *)s + fd->offset) : s->dropped_queue_full;
        int w = snprintf(buf + len, sizeof buf - len, "%s%s %lld", k ? "  " : "",
                         fd ? fd->name + 9 : "dropped (queue full)", (long long)v);
        if (w > 0) len += (size_t)w < sizeof buf - len ? (size_t)w : sizeof buf - len - 1;
        warn |= v != 0;
        if (++k == 6 || !fd) {
            line(ctx, warn ? 2 : 0, "%s%s", lines++ ? "            " : "  rejected  ", buf);
            len = 0, k = 0, warn = 0, buf[0] = 0;
        }
    }
}

/* The snapshot as lines; attr: 0 plain, 1 title, 2 warning, 3 bad, 4 good. */
static void render(const monitor *m, const options *o, line_fn line, void *ctx, int bar_width)
{
    double now = now_s();
    char up[32];
    line(ctx, 1, "rtbush-monitor  %s  prefix \"%s\"", o->url, o->prefix);
    if (m->have_status) {
        const rtbush_sim_status_t *s = &m->status;
        upper(up, sizeof up, state_name(s->state));
        int a = s->state == RTBUSH_SIM_STATUS_T_RUNNING ? 4
                : s->state == RTBUSH_SIM_STATUS_T_FAULT ? 3
                                                        : 2;
        line(ctx, a, "SIM_STATUS  %-8s  model %s  variant %s  (%.1f s ago)", up, s->model,
             s->variant, now - m->status_t);
        line(ctx, 0, "  scenario  %s", *s->scenario ? s->scenario : "(none)");
        line(ctx, *s->message ? 2 : 0, "  message   %s", *s->message ? s->message : "(none)");
        rejected_lines(s, line, ctx);
    } else {
        line(ctx, 2, "SIM_STATUS  (none received)");
    }
    line(ctx, 0, "");
    if (m->have_timing) {
        const rtbush_timing_t *t = &m->timing;
        double wall_hz, sim_hz, span;
        tick_rates(m, o->once, &wall_hz, &sim_hz, &span);
        upper(up, sizeof up, health_name(t->health));
        line(ctx,
             t->health == 0   ? 4
             : t->health == 1 ? 2
                              : 3,
             "TIMING  tick %lld  rate %d Hz (measured %.1f Hz over %.1f s)  health %s  "
             "(%.1f s ago)",
             (long long)t->tick, t->rate_hz, wall_hz, span, up, now - m->timing_t);
        char age[32];
        if (t->input_age_us < 0)
            snprintf(age, sizeof age, "(no input yet)");
        else
            snprintf(age, sizeof age, "%lld us", (long long)t->input_age_us);
        line(ctx, 0, "  substeps %d  budget %.1f us  real-time factor %.4f  input age %s",
             t->substeps, 1e-3 * (double)t->budget_ns, t->real_time_factor, age);
        line(ctx, 0,
             "  stages %d (start %d, peak %d, %lld up, %lld down%s)  spectral radius %.4g 1/s",
             t->stages, t->start_stages, t->peak_stages, (long long)t->stage_raises,
             (long long)t->stage_lowers, t->stage_saturated ? ", SATURATED" : "",
             t->spectral_radius);
        char a[16], b[16], c[16];
        line(ctx, 0, "  (us)                        p50       p99       max");
        us(a, sizeof a, t->window_compute_p50_ns), us(b, sizeof b, t->window_compute_p99_ns);
        us(c, sizeof c, t->window_compute_max_ns);
        line(ctx, 0, "  compute  window %6d  %s %s %s", t->window_ticks, a, b, c);
        us(a, sizeof a, t->total_compute_p50_ns), us(b, sizeof b, t->total_compute_p99_ns);
        us(c, sizeof c, t->total_compute_max_ns);
        line(ctx, 0, "           total          %s %s %s", a, b, c);
        us(a, sizeof a, t->window_wake_latency_p50_ns),
            us(b, sizeof b, t->window_wake_latency_p99_ns);
        us(c, sizeof c, t->window_wake_latency_max_ns);
        line(ctx, 0, "  wake     window         %s %s %s", a, b, c);
        us(a, sizeof a, t->total_wake_latency_p50_ns),
            us(b, sizeof b, t->total_wake_latency_p99_ns);
        us(c, sizeof c, t->total_wake_latency_max_ns);
        line(ctx, 0, "           total          %s %s %s", a, b, c);
        /* any of them, not their sum: counts from the bus may be anything (no overflow) */
        int wbad = t->window_tick_overruns || t->window_skipped_ticks || t->window_late_publishes;
        int tbad = t->total_tick_overruns || t->total_skipped_ticks || t->total_late_publishes;
        line(ctx,
             wbad   ? 3
             : tbad ? 2
                    : 0,
             "  overruns %lld / %lld   skipped %lld / %lld   late publishes %lld / %lld   "
             "(window / total)",
             (long long)t->window_tick_overruns, (long long)t->total_tick_overruns,
             (long long)t->window_skipped_ticks, (long long)t->total_skipped_ticks,
             (long long)t->window_late_publishes, (long long)t->total_late_publishes);
    } else {
        line(ctx, 2, "TIMING  (none received)");
    }
    line(ctx, 0, "");
    if (m->have_vehicle) {
        const rtbush_vehicle_state_t *v = &m->vehicle;
        line(ctx, 1, "VEHICLE_STATE  tick %lld  t %.3f s  (%.1f s ago)", (long long)v->tick,
             1e-6 * (double)v->utime, now - m->vehicle_t);
        line(ctx, 0, "  speed %.2f m/s (%.1f km/h)  position x %.2f y %.2f z %.3f m", v->speed,
             3.6 * v->speed, v->position[0], v->position[1], v->position[2]);
        line(ctx, 0, "  yaw %.1f deg  yaw rate %.3f rad/s (%.1f deg/s)  steering wheel %.1f deg",
             v->rpy[2] * RAD2DEG, v->angular_velocity[2], v->angular_velocity[2] * RAD2DEG,
             v->steering_wheel_angle * RAD2DEG);
    } else {
        line(ctx, 2, "VEHICLE_STATE  (none received)");
    }
    line(ctx, 0, "");
    if (m->have_loads) {
        line(ctx, 1, "BUSHING_LOADS  %d bushings, |force| against its peak  (%.1f s ago)",
             m->nb_total, now - m->loads_t);
        for (int i = 0; i < m->nb; i++) {
            char bar[128];
            int w = bar_width < (int)sizeof bar - 1 ? bar_width : (int)sizeof bar - 1;
            if (w < 4) w = 4;
            double frac = m->bpeak[i] > 0 ? m->bforce[i] / m->bpeak[i] : 0;
            if (!(frac >= 0)) frac = 0;
            if (frac > 1) frac = 1;
            int fill = (int)lround(frac * w);
            for (int j = 0; j < w; j++)
                bar[j] = j < fill ? '#' : '.';
            bar[w] = 0;
            line(ctx, 0, "  %-12.12s [%s] %9.1f N  peak %9.1f N", m->bname[i], bar, m->bforce[i],
                 m->bpeak[i]);
        }
    } else {
        line(ctx, 2, "BUSHING_LOADS  (none received)");
    }
}

static void text_line(void *ctx, int attr, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vfprintf((FILE *)ctx, fmt, ap);
    va_end(ap);
    fputc('\n', (FILE *)ctx);
}

/* ---- the live view ----------------------------------------------------------------------- */

typedef struct {
    int row, rows, cols, color;
} screen;

static void curses_line(void *ctx, int attr, const char *fmt, ...)
{
    screen *s = ctx;
    if (s->row >= s->rows - 1) return;
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    int a = attr == 1 ? A_BOLD : 0;
    if (s->color && attr >= 2) a |= COLOR_PAIR(attr - 1);
    if (attr == 3) a |= A_BOLD;
    attron(a);
    mvaddnstr(s->row++, 0, buf, s->cols);
    attroff(a);
}

static volatile sig_atomic_t g_stop;
static void on_signal(int sig)
{
    g_stop = 1;
}

static rb_auth_signer *g_signer; /* --key; NULL: plain SIM_CONTROL */

static int send_control(lcm_t *lcm, const char *prefix, int cmd, const char *arg, int verbose)
{
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    int64_t t_us = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
    static int64_t last_seq;
    int64_t seq = t_us > last_seq ? t_us : last_seq + 1;
    last_seq = seq;
    char argbuf[1024];
    copy_str(argbuf, sizeof argbuf, arg);
    rtbush_sim_control_t c = {t_us, seq, (int8_t)cmd, argbuf};
    char channel[256];
    snprintf(channel, sizeof channel, "%sSIM_CONTROL", prefix);
    if (rb_auth_publish_sim_control(lcm, channel, &c, g_signer) != 0) {
        fprintf(stderr, "rtbush-monitor: could not publish on %s\n", channel);
        return 1;
    }
    if (verbose) printf("sent %s (seq %lld) on %s\n", CMD_NAMES[cmd], (long long)seq, channel);
    return 0;
}

static int live(lcm_t *lcm, monitor *m, const options *o)
{
    initscr();
    cbreak();
    noecho();
    curs_set(0);
    nodelay(stdscr, TRUE);
    keypad(stdscr, TRUE);
    screen s = {0, 0, 0, has_colors()};
    if (s.color) {
        start_color();
        use_default_colors();
        init_pair(1, COLOR_YELLOW, -1);
        init_pair(2, COLOR_RED, -1);
        init_pair(3, COLOR_GREEN, -1);
    }
    double period = 1.0 / o->refresh_hz, next = 0, note_until = 0;
    char note[160] = "";
    int confirm = -1; /* a command that waits for 'y' (stop, reset), or -1 */
    while (!g_stop) {
        double now = now_s();
        if (now >= next) {
            next = now + period;
            erase();
            getmaxyx(stdscr, s.rows, s.cols);
            s.row = 0;
            int bar = s.cols - 50;
            render(m, o, curses_line, &s, bar > 60 ? 60 : bar);
            attron(A_DIM);
            if (*note && now > note_until && confirm < 0) note[0] = 0; /* notes fade */
            mvaddnstr(s.rows - 1, 0,
                      *note ? note : "q quit  p pause  r resume  R reset  s start  x stop", s.cols);
            attroff(A_DIM);
            refresh();
        }
        int ms = (int)((next - now_s()) * 1000);
        if (ms > 50) ms = 50;
        if (ms < 0) ms = 0;
        errno = 0;
        if (lcm_handle_timeout(lcm, ms) < 0 && errno != EINTR) {
            /* a real error (a resize's SIGWINCH interrupts the wait with EINTR: not one) */
            snprintf(note, sizeof note, "LCM error: %s", errno ? strerror(errno) : "unknown");
            note_until = now_s() + 3.0;
            struct timespec ts = {0, 50000000};
            nanosleep(&ts, NULL);
        }
        int ch, cmd = -1;
        while ((ch = getch()) != ERR) {
            if (confirm >= 0) { /* stop and reset ask first: only 'y' sends */
                if (ch == KEY_RESIZE) {
                    next = 0;
                    continue;
                }
                if (ch == 'y' || ch == 'Y')
                    cmd = confirm;
                else
                    snprintf(note, sizeof note, "%s cancelled", CMD_NAMES[confirm]);
                note_until = now_s() + 3.0, next = 0;
                confirm = -1;
                if (cmd < 0) continue;
            } else
                switch (ch) {
                case 'q':
                case 'Q':
                    g_stop = 1;
                    break;
                case 'p':
                    cmd = RTBUSH_SIM_CONTROL_T_PAUSE;
                    break;
                case 'r':
                    cmd = RTBUSH_SIM_CONTROL_T_RESUME;
                    break;
                case 'R':
                    confirm = RTBUSH_SIM_CONTROL_T_RESET;
                    break;
                case 's':
                    cmd = RTBUSH_SIM_CONTROL_T_START;
                    break;
                case 'x':
                    confirm = RTBUSH_SIM_CONTROL_T_STOP;
                    break;
                case KEY_RESIZE:
                    next = 0;
                    break;
                default:
                    break;
                }
            if (confirm >= 0 && cmd < 0) {
                snprintf(note, sizeof note, "%s the server? y to confirm, any other key cancels",
                         confirm == RTBUSH_SIM_CONTROL_T_STOP ? "stop" : "reset");
                next = 0;
            }
            if (cmd >= 0) {
                int rc = send_control(lcm, o->prefix, cmd, "", 0);
                snprintf(note, sizeof note, rc ? "could not send %s" : "sent %s", CMD_NAMES[cmd]);
                note_until = now_s() + 3.0;
                cmd = -1, next = 0;
            }
        }
    }
    endwin();
    return 0;
}

/* ---- main -------------------------------------------------------------------------------- */

int main(int argc, char **argv)
{
    options o;
    int rc = parse_options(argc, argv, &o);
    if (rc < 0) return RB_OPT_EXIT(rc);
    static rb_auth_signer signer;
    if (o.key) {
        rb_error e;
        char b[900];
        if (rb_auth_signer_open(&signer, o.key, &e)) {
            fprintf(stderr, "rtbush-monitor: %s\n", rb_error_str(&e, b, sizeof b));
            return 2;
        }
        g_signer = &signer;
    }

    FILE *json_f = NULL; /* --json=FILE: opened first, so that a bad path fails at once */
    if (o.json && o.json_path && strcmp(o.json_path, "-") &&
        !(json_f = rb_file_open_write("rtbush-monitor", o.json_path)))
        return 1;
    lcm_t *lcm = lcm_create(o.url);
    if (!lcm) {
        fprintf(stderr, "rtbush-monitor: cannot open LCM at '%s'\n", o.url);
        if (json_f) fclose(json_f);
        return 1;
    }
    if (o.send_cmd >= 0) {
        rc = send_control(lcm, o.prefix, o.send_cmd, o.argument, 1);
        lcm_destroy(lcm);
        return rc;
    }

    static monitor m;
    char ch[256];
    snprintf(ch, sizeof ch, "%sSIM_STATUS", o.prefix);
    lcm_subscribe(lcm, ch, on_status, &m);
    snprintf(ch, sizeof ch, "%sTIMING", o.prefix);
    lcm_subscribe(lcm, ch, on_timing, &m);
    snprintf(ch, sizeof ch, "%sVEHICLE_STATE", o.prefix);
    lcm_subscription_t *vs = lcm_subscribe(lcm, ch, on_vehicle, &m);
    if (vs) lcm_subscription_set_queue_capacity(vs, 4); /* 1 kHz: keep only the newest few */
    snprintf(ch, sizeof ch, "%sBUSHING_LOADS", o.prefix);
    lcm_subscribe(lcm, ch, on_loads, &m);

    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    if (!o.once) {
        rc = live(lcm, &m, &o);
        lcm_destroy(lcm);
        return rc;
    }

    double t0 = now_s(), deadline = t0 + o.timeout_s;
    for (;;) {
        double now = now_s(), wall, sim, span;
        tick_rates(&m, 1, &wall, &sim, &span);
        int complete = (!(o.need & 1) || m.have_status) && (!(o.need & 2) || m.have_timing);
        /* Done once what is needed arrived and, when TIMING is needed, the rate has its span. */
        if (complete && (!(o.need & 2) || span >= o.span_s)) break;
        if (now >= deadline || g_stop) break;
        int ms = (int)((deadline - now) * 1000) + 1;
        if (ms > 100) ms = 100;
        if (lcm_handle_timeout(lcm, ms) < 0) {
            struct timespec ts = {0, 10000000};
            nanosleep(&ts, NULL);
        }
    }
    double waited = now_s() - t0;
    int wrote = 0; /* the snapshot written, every write checked */
    if (json_f) {
        int enc = print_json(json_f, &m, &o, waited);
        wrote = rb_file_close_write(json_f, "rtbush-monitor", o.json_path) == 0 && enc == 0;
    } else {
        int enc = 0;
        if (o.json)
            enc = print_json(stdout, &m, &o, waited);
        else
            render(&m, &o, text_line, stdout, 40);
        wrote = rb_file_check_stdout("rtbush-monitor") == 0 && enc == 0;
    }
    int miss_t = (o.need & 2) && !m.have_timing, miss_s = (o.need & 1) && !m.have_status;
    rc = !wrote ? 1 : miss_t || miss_s ? 3 : 0;
    if (rc)
        fprintf(stderr, "rtbush-monitor: timed out after %.1f s without %s%s%s\n", waited,
                miss_t ? "TIMING" : "", miss_t && miss_s ? " and " : "",
                miss_s ? "SIM_STATUS" : "");
    lcm_destroy(lcm);
    return rc;
}
