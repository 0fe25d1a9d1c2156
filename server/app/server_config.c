/* server_config.c: config/server.yaml (libyaml document API) and command-line overrides into
 * rb_server_config. One table of keys serves the file, --set and --help. */
#include "rb_server.h"
#include "rb_server_test.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <yaml.h>

#include "rb_clock.h"
#include "rb_yaml.h"

enum key_kind {
    K_INT,
    K_NUM,
    K_STR,
    K_PATH,
    K_BOOL,
    K_MODE,
    K_SUBSTEPS,
    K_LOCKMODE,
    K_POLICIES,
    K_SPEED,
    K_PATHLIST, /* a list (or comma-separated) of paths, into rb_server_config.scenario_dirs */
    K_VEC3,     /* [x, y, z] (or "x,y,z"): three numbers in [lo, hi] into a double[3] */
    K_HOOK_STR, /* test.*: a string of rb_server_hooks (rb_server_test.h), through c->hooks */
    K_HOOK_PATH
};

typedef struct key_def {
    const char *name; /* "section.key" */
    int kind;
    size_t off;    /* into rb_server_config (K_HOOK_*: into rb_server_hooks) */
    size_t size;   /* strings: capacity */
    double lo, hi; /* numbers: accepted range */
    double scale;  /* numbers: stored value = value * scale (s -> ns) */
    int i64;       /* K_NUM stored as int64_t (after scale) */
    const char *help;
} key_def;

#define OFF(f)  offsetof(rb_server_config, f), sizeof(((rb_server_config *)0)->f)
#define HOOK(f) offsetof(rb_server_hooks, f), sizeof(((rb_server_hooks *)0)->f)
static const key_def keys[] = {
    {"server.rate_hz", K_INT, OFF(rate_hz), 1, 100000, 1, 0, "tick rate (Hz)"},
    {"server.substeps", K_SUBSTEPS, OFF(substeps), 1, 1000, 1, 0, "substeps per tick: auto or N"},
    {"server.stages", K_SUBSTEPS, OFF(stages), 2, 1000, 1, 0, "rkc stages: auto or N >= 2"},
    {"server.mode", K_MODE, OFF(mode), 0, 0, 1, 0, "realtime, asfast or lockstep"},
    {"server.scenario", K_PATH, OFF(scenario), 0, 0, 1, 0, "scenario file"},
    {"server.variant", K_STR, OFF(variant), 0, 0, 1, 0, "ideal, bushing, compliant or \"\""},
    {"server.switch_variants", K_STR, OFF(switch_variants), 0, 0, 1, 0,
     "variants SET_VARIANT may switch to, comma-separated (\"\" none)"},
    {"server.initial_speed_kmh", K_SPEED, OFF(initial_speed_kmh), 0, 1000, 1, 0,
     "initial speed (km/h), null: the scenario's"},
    {"server.tire_relaxation_length", K_SPEED, OFF(tire_relaxation_m), 0, 100, 1, 0,
     "every tire's relaxation length (m), null: the vehicle file's"},
    {"server.lockstep_wait_s", K_NUM, OFF(lockstep_wait_s), 1e-6, 3600, 1, 0,
     "lockstep: longest wait for an input (s)"},
    {"server.autostart", K_BOOL, OFF(autostart), 0, 0, 1, 0, "start running at once (true)"},
    {"server.duration_s", K_NUM, OFF(duration_s), 0, 1e9, 1, 0,
     "stop after N s simulated, 0 never"},
    {"lcm.url", K_STR, OFF(lcm_url), 0, 0, 1, 0, "LCM provider URL"},
    {"lcm.channel_prefix", K_STR, OFF(prefix), 0, 0, 1, 0, "channel prefix"},
    {"lcm.receive_thread", K_STR, OFF(receive_thread), 0, 0, 1, 0,
     "auto (realtime, not memq://), on or off: receive on a thread"},
    {"publish.VEHICLE_STATE", K_NUM, OFF(pub_state_hz), 0, 1e6, 1, 0, "rate (Hz), 0 never"},
    {"publish.BUSHING_LOADS", K_NUM, OFF(pub_bushing_hz), 0, 1e6, 1, 0, "rate (Hz), 0 never"},
    {"publish.TIMING", K_NUM, OFF(pub_timing_hz), 0, 1e6, 1, 0, "rate (Hz), 0 never"},
    {"publish.STEERING_FEEDBACK", K_NUM, OFF(pub_steering_hz), 0, 1e6, 1, 0,
     "rate (Hz), 0 never (a car with a steering system)"},
    {"publish.SIM_STATUS", K_NUM, OFF(pub_status_hz), 0, 1e6, 1, 0, "rate (Hz; idle: 1..10)"},
    {"publish.MOTION_CUE", K_NUM, OFF(pub_motion_hz), 0, 1e6, 1, 0,
     "rate (Hz), 0 never (motion platform and image generator, docs/motion.md)"},
    {"publish.ROAD_STATE", K_NUM, OFF(pub_road_hz), 0, 1e6, 1, 0,
     "rate (Hz), 0 never (a scenario on an OpenDRIVE road, docs/roads.md)"},
    {"motion.reference_point", K_VEC3, OFF(motion_ref), -10, 10, 1, 0,
     "[x, y, z] cueing reference point, chassis frame from its CoM (m)"},
    {"motion.udp", K_STR, OFF(motion_udp), 0, 0, 1, 0,
     "HOST:PORT (IPv4): MOTION_CUE as the UDP packet of docs/motion.md too (\"\" off)"},
    {"timing.budget_fraction", K_NUM, OFF(timing.budget_fraction), 1e-3, 10, 1, 0,
     "budget per tick, fraction of the period"},
    {"timing.window_ticks", K_NUM, OFF(timing.window_ticks), 1, 1e9, 1, 1, "ticks per window"},
    {"timing.histogram_max_s", K_NUM, OFF(timing.hist_max_ns), 1e-6, 3600, 1e9, 1,
     "largest value resolved (s)"},
    {"timing.histogram_sub_bits", K_INT, OFF(timing.hist_sub_bits), 1, 10, 1, 0,
     "histogram resolution 2^-bits"},
    {"timing.report", K_PATH, OFF(timing_report), 0, 0, 1, 0, "JSON timing report at exit"},
    {"overrun.policies", K_POLICIES, OFF(policy), 0, 0, 1, 0,
     "list of warn|catchup|skip, degrade, fault"},
    {"overrun.catchup_max", K_INT, OFF(policy.catchup_max), 0, 1000000, 1, 0, "catch-up ticks"},
    {"overrun.degrade.max_level", K_INT, OFF(policy.degrade_max_level), 1, 2, 1, 0, "1 or 2"},
    {"overrun.degrade.rate_divisor", K_INT, OFF(degrade_rate_divisor), 1, 1000000, 1, 0,
     "publication rate divisor at level >= 1"},
    {"overrun.degrade.quiet_s", K_NUM, OFF(policy.degrade_quiet_ns), 0, 3600, 1e9, 1,
     "quiet time before a level down (s)"},
    {"overrun.fault.capacity", K_INT, OFF(policy.fault_capacity), 1, 1000000000, 1, 0,
     "overrun bucket capacity"},
    {"overrun.fault.leak_interval_s", K_NUM, OFF(policy.fault_leak_ns), 1e-6, 3600, 1e9, 1,
     "one overrun leaks per interval (s)"},
    {"input.watchdog_timeout_s", K_NUM, OFF(input.watchdog_ns), 1e-6, 3600, 1e9, 1,
     "no input this long: watchdog (s)"},
    {"input.watchdog_brake", K_NUM, OFF(input.watchdog_brake), 0, 1, 1, 0, "brake (0..1)"},
    {"input.pedal_ramp_per_s", K_NUM, OFF(input.pedal_ramp), 1e-6, 1e6, 1, 0, "pedal ramp (1/s)"},
    {"input.pedal_tolerance", K_NUM, OFF(input.pedal_tolerance), 0, 1, 1, 0,
     "pedal excess clamped"},
    {"input.steer_lock_rad", K_NUM, OFF(input.steer_lock), 1e-6, 1000, 1, 0,
     "steering-wheel lock (rad)"},
    {"input.steer_lock_mode", K_LOCKMODE, OFF(input.steer_lock_mode), 0, 0, 1, 0,
     "clamp or reject"},
    {"input.steer_rate_limit_rad_s", K_NUM, OFF(input.steer_rate_max), 0, 1e6, 1, 0,
     "steering rate limit (rad/s), 0 none"},
    {"input.restart_gap_s", K_NUM, OFF(input.restart_gap_ns), 0, 3600, 1e9, 1,
     "sender-restart gap (s)"},
    {"input.max_seq_jump", K_NUM, OFF(input.max_seq_jump), 1, 9e18, 1, 1,
     "largest forward seq jump within the restart gap (DRIVER_INPUT, unkeyed SIM_CONTROL)"},
    {"faults.max_constraint_drift", K_NUM, OFF(max_constraint_drift), 0, 1e9, 1, 0,
     "largest |Phi| (m)"},
    {"faults.max_bushing_translation", K_NUM, OFF(max_bushing_translation), 0, 1e9, 1, 0,
     "largest bushing translation (m)"},
    {"faults.max_bushing_rotation", K_NUM, OFF(max_bushing_rotation), 0, 1e9, 1, 0,
     "largest bushing rotation (rad)"},
    {"auth.key_file", K_PATH, OFF(auth_key_file), 0, 0, 1, 0,
     "shared key: only signed DRIVER_INPUT, SIM_CONTROL (\"\" off)"},
    {"auth.max_age_s", K_NUM, OFF(auth_max_age_s), 1e-3, 3600, 1, 0,
     "signed message's utime within this of the clock (s)"},
    {"realtime.lock_memory", K_BOOL, OFF(rt.lock_memory), 0, 0, 1, 0, "mlockall"},
    {"realtime.fifo_priority", K_INT, OFF(rt.fifo_priority), 0, 99, 1, 0,
     "SCHED_FIFO priority, 0 none"},
    {"realtime.cpu", K_INT, OFF(rt.cpu), -1, 4096, 1, 0, "CPU to pin to, -1 none"},
    {"realtime.receive_priority", K_INT, OFF(rx_fifo_priority), 0, 98, 1, 0,
     "receive thread's SCHED_FIFO priority (with a SCHED_FIFO loop), 0 none"},
    {"control.scenario_dirs", K_PATHLIST, OFF(scenario_dirs), 0, 0, 1, 0,
     "folders SET_SCENARIO may load from (list; symlinks resolved)"},
    {"control.absolute_paths", K_BOOL, OFF(absolute_paths), 0, 0, 1, 0,
     "SET_SCENARIO takes absolute paths (still inside scenario_dirs)"},
    {"control.prepare_timeout_s", K_NUM, OFF(prepare_timeout_s), 1e-3, 3600, 1, 0,
     "a SET_SCENARIO preparation longer than this is abandoned (s)"},
    {"control.max_yaml_bytes", K_NUM, OFF(max_yaml_bytes), 1, 1e12, 1, 1,
     "largest scenario, vehicle or road file SET_SCENARIO opens (bytes)"},
    {"control.max_csv_bytes", K_NUM, OFF(max_csv_bytes), 1, 1e12, 1, 1,
     "largest input CSV SET_SCENARIO opens (bytes)"},
    {"control.max_failed_verify_per_s", K_NUM, OFF(max_failed_verify_per_s), 1, 1e9, 1, 0,
     "with a key: SIM_CONTROL MAC failures checked per second, beyond: dropped"},
    /* test hooks (rb_server_test.h): only with c->hooks set, as rtbush-server sets it */
    {"test.slow_tick", K_HOOK_STR, HOOK(slow_tick), 0, 0, 1, 0, "FIRST:EXTRA_US[:EVERY[:COUNT]]"},
    {"test.inject_nonfinite", K_HOOK_STR, HOOK(inject_nonfinite), 0, 0, 1, 0,
     "TICK[:ENTRY]: NaN into the state once, \"\" off"},
    {"test.accounting_report", K_HOOK_PATH, HOOK(accounting_report), 0, 0, 1, 0,
     "tick accounting JSON at exit, \"\" none"},
};
#define NKEYS ((int)(sizeof keys / sizeof keys[0]))

void rb_server_config_default(rb_server_config *c)
{
    memset(c, 0, sizeof *c);
    c->rate_hz = 1000;
    c->mode = RB_MODE_REALTIME;
    snprintf(c->variant, sizeof c->variant, "bushing");
    snprintf(c->switch_variants, sizeof c->switch_variants, "ideal,bushing");
    snprintf(c->receive_thread, sizeof c->receive_thread, "auto");
    c->initial_speed_kmh = -1;
    c->tire_relaxation_m = -1;
    c->lockstep_wait_s = 0.1;
    c->autostart = 1;
    snprintf(c->lcm_url, sizeof c->lcm_url, "udpm://239.255.76.67:7667?ttl=0");
    snprintf(c->prefix, sizeof c->prefix, "CAR1.");
    c->pub_state_hz = 1000, c->pub_bushing_hz = 100, c->pub_timing_hz = 10, c->pub_status_hz = 2;
    c->pub_steering_hz = 1000; /* force-feedback wheels: every tick at the default rate */
    c->pub_motion_hz = 1000;   /* motion platforms: every tick at the default rate */
    c->pub_road_hz = 1000;     /* lane-relative state: every tick at the default rate */
    /* MC1 (docs/motion.md): the driver's head of a small left-hand-drive car */
    c->motion_ref[0] = -0.45, c->motion_ref[1] = 0.37, c->motion_ref[2] = 0.65;
    c->timing = rb_timing_config_default(1000000);
    c->timing.window_ticks = 0; /* 0: one second of ticks, fixed at open */
    c->policy = rb_policy_config_default(1000000);
    c->degrade_rate_divisor = 4;
    c->input = rb_input_config_default();
    c->max_constraint_drift = 0.01;
    c->max_bushing_translation = 0.05;
    c->max_bushing_rotation = 0.5;
    c->rt.lock_memory = 1, c->rt.fifo_priority = 80, c->rt.cpu = 1;
    c->rx_fifo_priority = 70;
    c->auth_max_age_s = 1.0; /* auth: RB_AUTH_MAX_AGE_S */
    /* control: (config/server.yaml documents each) */
    c->nscenario_dirs = 1;
    snprintf(c->scenario_dirs[0], sizeof c->scenario_dirs[0], "config/scenarios");
    c->prepare_timeout_s = 10.0;
    c->max_yaml_bytes = 256 << 10;
    c->max_csv_bytes = 16 << 20;
    c->max_failed_verify_per_s = 2000;
}

void rb_server_config_print_keys(FILE *f)
{
    for (int i = 0; i < NKEYS; i++)
        fprintf(f, "  %-34s %s\n", keys[i].name, keys[i].help);
}

static const key_def *find_key(const char *name)
{
    for (int i = 0; i < NKEYS; i++)
        if (!strcmp(keys[i].name, name)) return &keys[i];
    return NULL;
}

/* Join a relative path to the directory of base (a file path); absolute paths and "" stay. The
 * length of the whole result: out holds at most n - 1 of it, and longer is an error, never a cut
 * path that may name another file. */
static size_t resolve(char *out, size_t n, const char *base, const char *p)
{
    const char *slash = base ? strrchr(base, '/') : NULL;
    int len = !base || !p[0] || p[0] == '/' || !slash
                  ? snprintf(out, n, "%s", p)
                  : snprintf(out, n, "%.*s/%s", (int)(slash - base), base, p);
    return len < 0 ? n : (size_t)len;
}

#define BAD(...) rb_error_set(err, file, line, col, __VA_ARGS__)

/* Set one key; values[nval] are scalars (a list only for K_POLICIES). base: the file whose
 * directory relative paths are resolved against (NULL: as given). */
static int set_key(rb_server_config *c, const key_def *k, const char *const *values, int nval,
                   int is_list, const char *base, const char *file, int line, int col,
                   rb_error *err, rb_yreader *r, const yaml_node_t *vn)
{
    char *dst = (char *)c + k->off;
    const char *v = nval > 0 ? values[0] : "";
    int kind = k->kind;
    if (kind == K_HOOK_STR || kind == K_HOOK_PATH) { /* test hooks: apart from the config */
        if (!c->hooks) {
            if (is_list || v[0])
                return BAD(
                    "key '%s': a test hook, which this program does not take (rb_server_test.h)",
                    k->name);
            return 0; /* "" is off: nothing to keep */
        }
        dst = (char *)c->hooks + k->off;
        kind = kind == K_HOOK_STR ? K_STR : K_PATH;
    }
    if (kind != K_POLICIES && kind != K_PATHLIST && kind != K_VEC3 && is_list)
        return BAD("key '%s': expected a single value (got a list)", k->name);
    switch (kind) {
    case K_INT:
    case K_NUM:
    case K_SUBSTEPS:
    case K_SPEED: {
        double x;
        if ((k->kind == K_SUBSTEPS && !strcmp(v, "auto")) ||
            (k->kind == K_SPEED && (!strcmp(v, "null") || !strcmp(v, "~") || !v[0]))) {
            if (k->kind == K_SUBSTEPS)
                *(int *)dst = 0;
            else
                *(double *)dst = -1;
            return 0;
        }
        /* the one number parser of rb_yaml.h, for the file and the command line alike */
        if (r && vn) {
            char label[192];
            snprintf(label, sizeof label, "key '%s'", k->name);
            if (rb_yaml_num(r, vn, label, RB_YAML_ANY, &x)) return -1;
        } else {
            int rc = rb_yaml_parse_num(v, strlen(v), &x);
            if (rc)
                return BAD("key '%s': expected a %snumber (got '%s')", k->name,
                           rc == RB_YAML_NOT_FINITE ? "finite " : "", v);
        }
        int integer = k->kind == K_INT || k->kind == K_SUBSTEPS;
        if (x < k->lo || x > k->hi || (integer && x != floor(x)))
            return BAD("key '%s': expected %s in [%g, %g] (got '%s')", k->name,
                       integer ? "an integer" : "a number", k->lo, k->hi, v);
        if (integer) {
            *(int *)dst = (int)x;
        } else if (k->i64) {
            *(int64_t *)dst = (int64_t)llround(x * k->scale);
        } else {
            *(double *)dst = x;
        }
        return 0;
    }
    case K_STR:
    case K_PATH: {
        char tmp[RB_SERVER_PATH_MAX];
        size_t len = kind == K_PATH ? resolve(tmp, sizeof tmp, base, v)
                                    : (size_t)snprintf(tmp, sizeof tmp, "%s", v);
        if (len >= k->size || len >= sizeof tmp)
            return BAD("key '%s': longer than %zu characters (got '%.40s...')", k->name,
                       k->size - 1, v);
        memcpy(dst, tmp, strlen(tmp) + 1);
        return 0;
    }
    case K_BOOL:
        if (!strcmp(v, "true") || !strcmp(v, "yes") || !strcmp(v, "on") || !strcmp(v, "1"))
            *(int *)dst = 1;
        else if (!strcmp(v, "false") || !strcmp(v, "no") || !strcmp(v, "off") || !strcmp(v, "0"))
            *(int *)dst = 0;
        else
            return BAD("key '%s': expected true or false (got '%s')", k->name, v);
        return 0;
    case K_MODE: {
        int m = rb_loop_mode_from_name(v);
        if (m < 0)
            return BAD("key '%s': expected one of realtime, asfast, lockstep (got '%s')", k->name,
                       v);
        *(int *)dst = m;
        return 0;
    }
    case K_LOCKMODE:
        if (!strcmp(v, "clamp"))
            *(int *)dst = RB_STEER_LOCK_CLAMP;
        else if (!strcmp(v, "reject"))
            *(int *)dst = RB_STEER_LOCK_REJECT;
        else
            return BAD("key '%s': expected one of clamp, reject (got '%s')", k->name, v);
        return 0;
    case K_PATHLIST: {
        int n = 0;
        for (int i = 0; i < nval; i++) {
            if (!values[i][0]) continue;
            if (n == RB_SERVER_DIRS_MAX)
                return BAD("key '%s': more than %d folders", k->name, RB_SERVER_DIRS_MAX);
            char tmp[RB_SERVER_PATH_MAX];
            resolve(tmp, sizeof tmp, base, values[i]);
            if (strlen(tmp) >= sizeof c->scenario_dirs[0])
                return BAD("key '%s': longer than %zu characters (got '%.40s...')", k->name,
                           sizeof c->scenario_dirs[0] - 1, values[i]);
            snprintf(c->scenario_dirs[n++], sizeof c->scenario_dirs[0], "%s", tmp);
        }
        c->nscenario_dirs = n;
        return 0;
    }
    case K_VEC3: {
        if (nval != 3)
            return BAD("key '%s': expected three numbers [x, y, z] (got %d)", k->name, nval);
        double x[3];
        for (int i = 0; i < 3; i++) {
            int rc = rb_yaml_parse_num(values[i], strlen(values[i]), &x[i]);
            if (rc)
                return BAD("key '%s': expected a %snumber (got '%s')", k->name,
                           rc == RB_YAML_NOT_FINITE ? "finite " : "", values[i]);
            if (x[i] < k->lo || x[i] > k->hi)
                return BAD("key '%s': expected numbers in [%g, %g] (got '%s')", k->name, k->lo,
                           k->hi, values[i]);
        }
        memcpy(dst, x, sizeof x);
        return 0;
    }
    case K_POLICIES: {
        rb_policy_config *p = &c->policy;
        int nlate = 0;
        p->late = RB_LATE_CATCHUP, p->degrade = 0, p->fault = 0;
        for (int i = 0; i < nval; i++) {
            if (rb_policy_config_add(p, values[i]))
                return BAD("key '%s': expected warn, catchup, skip, degrade or fault (got '%s')",
                           k->name, values[i]);
            nlate += !strcmp(values[i], "warn") || !strcmp(values[i], "catchup") ||
                     !strcmp(values[i], "skip");
        }
        if (nlate > 1) return BAD("key '%s': at most one of warn, catchup, skip", k->name);
        return 0;
    }
    }
    return BAD("key '%s': internal error", k->name);
}

int rb_server_config_set(rb_server_config *c, const char *dotted_key, const char *value,
                         rb_error *err)
{
    const char *file = "<command line>";
    int line = 0, col = 0;
    const key_def *k = find_key(dotted_key);
    if (!k) return BAD("unknown key '%s' (rtbush-server --help lists them)", dotted_key);
    if (k->kind != K_POLICIES && k->kind != K_PATHLIST && k->kind != K_VEC3)
        return set_key(c, k, &value, 1, 0, NULL, file, 0, 0, err, NULL, NULL);
    /* comma-separated list */
    char buf[RB_SERVER_DIRS_MAX * RB_SERVER_PATH_MAX];
    const char *items[8];
    int n = 0;
    snprintf(buf, sizeof buf, "%s", value);
    for (char *save = NULL, *t = strtok_r(buf, ", []", &save); t && n < 8;
         t = strtok_r(NULL, ", []", &save))
        items[n++] = t;
    return set_key(c, k, items, n, 1, NULL, file, 0, 0, err, NULL, NULL);
}

/* Where each key and section of the file was first given: a second one is refused with both
 * positions (libyaml keeps duplicate keys; a second `rate_hz: 50` used to win silently). A key
 * may also be spelled dotted (`server.rate_hz:`), so keys are compared by their dotted name. */
enum { MAX_SECTIONS = 64 };
typedef struct seen_pos {
    int key_line[NKEYS], key_col[NKEYS];
    int nsec;
    char sec[MAX_SECTIONS][160];
    int sec_line[MAX_SECTIONS], sec_col[MAX_SECTIONS];
} seen_pos;

/* Walk a mapping node; prefix is the dotted path so far. */
static int walk(rb_yreader *r, yaml_node_t *map, const char *prefix, const char *path,
                rb_server_config *c, seen_pos *seen, rb_error *err)
{
    const char *file = path;
    yaml_document_t *doc = r->doc;
    for (yaml_node_pair_t *pr = map->data.mapping.pairs.start; pr < map->data.mapping.pairs.top;
         pr++) {
        yaml_node_t *kn = yaml_document_get_node(doc, pr->key);
        yaml_node_t *vn = yaml_document_get_node(doc, pr->value);
        int line = (int)kn->start_mark.line + 1, col = (int)kn->start_mark.column + 1;
        if (kn->type != YAML_SCALAR_NODE)
            return BAD("expected a key name %s (got %s)",
                       prefix[0] ? "in a section" : "at the top level", rb_yaml_got(r, kn));
        char name[160];
        snprintf(name, sizeof name, "%s%s%s", prefix, prefix[0] ? "." : "",
                 (const char *)kn->data.scalar.value);
        const key_def *k = find_key(name);
        if (!k && vn->type == YAML_MAPPING_NODE) {
            size_t len = strlen(name);
            int any = 0;
            for (int i = 0; i < NKEYS; i++)
                any |= !strncmp(keys[i].name, name, len) && keys[i].name[len] == '.';
            if (!any)
                return prefix[0] ? BAD("unknown section '%s' in section '%s'",
                                       (const char *)kn->data.scalar.value, prefix)
                                 : BAD("unknown section '%s' at the top level", name);
            for (int i = 0; i < seen->nsec; i++)
                if (!strcmp(seen->sec[i], name))
                    return BAD("duplicate section '%s' (first at line %d, col %d)", name,
                               seen->sec_line[i], seen->sec_col[i]);
            if (seen->nsec == MAX_SECTIONS) return BAD("more than %d sections", MAX_SECTIONS);
            snprintf(seen->sec[seen->nsec], sizeof seen->sec[0], "%s", name);
            seen->sec_line[seen->nsec] = line, seen->sec_col[seen->nsec++] = col;
            if (walk(r, vn, name, path, c, seen, err)) return -1;
            continue;
        }
        if (!k)
            return prefix[0] ? BAD("unknown key '%s' in section '%s'",
                                   (const char *)kn->data.scalar.value, prefix)
                             : BAD("unknown key '%s' at the top level", name);
        int ki = (int)(k - keys);
        if (seen->key_line[ki])
            return BAD("duplicate key '%s' (first at line %d, col %d)", name, seen->key_line[ki],
                       seen->key_col[ki]);
        seen->key_line[ki] = line, seen->key_col[ki] = col;
        line = (int)vn->start_mark.line + 1, col = (int)vn->start_mark.column + 1;
        if (vn->type == YAML_SCALAR_NODE) {
            const char *v = (const char *)vn->data.scalar.value;
            /* a plain empty or ~ value is null */
            if (k->kind == K_POLICIES) {
                if (set_key(c, k, &v, 1, 1, path, file, line, col, err, r, vn)) return -1;
            } else if (k->kind == K_PATHLIST) { /* one folder, or a comma-separated list */
                char buf[RB_SERVER_DIRS_MAX * RB_SERVER_PATH_MAX];
                const char *items[RB_SERVER_DIRS_MAX + 1];
                int n = 0;
                snprintf(buf, sizeof buf, "%s", v);
                for (char *save = NULL, *t = strtok_r(buf, ",", &save);
                     t && n <= RB_SERVER_DIRS_MAX; t = strtok_r(NULL, ",", &save))
                    items[n++] = t;
                if (set_key(c, k, items, n, 1, path, file, line, col, err, r, vn)) return -1;
            } else if (set_key(c, k, &v, 1, 0, path, file, line, col, err, r, vn)) {
                return -1;
            }
        } else if (vn->type == YAML_SEQUENCE_NODE) {
            const char *items[8];
            int n = 0;
            for (yaml_node_item_t *it = vn->data.sequence.items.start;
                 it < vn->data.sequence.items.top; it++) {
                yaml_node_t *in = yaml_document_get_node(doc, *it);
                if (in->type != YAML_SCALAR_NODE || n == 8)
                    return BAD("key '%s': expected a short list of names (got %s)", name,
                               rb_yaml_got(r, in));
                items[n++] = (const char *)in->data.scalar.value;
            }
            if (set_key(c, k, items, n, 1, path, file, line, col, err, r, vn)) return -1;
        } else {
            return BAD("key '%s': expected a value (got a mapping)", name);
        }
    }
    return 0;
}

int rb_server_config_load(const char *path, rb_server_config *c, rb_error *err)
{
    const char *file = path;
    yaml_document_t doc;
    /* a regular file only, nesting limited, one document: rb_yaml.h */
    if (rb_yaml_load(path, "the server configuration", &doc, err)) return -1;
    int rc = 0;
    yaml_node_t *root = yaml_document_get_root_node(&doc);
    if (root && root->type != YAML_MAPPING_NODE) {
        int line = (int)root->start_mark.line + 1, col = (int)root->start_mark.column + 1;
        rc = BAD("expected a mapping of sections at the top");
    } else if (root) {
        seen_pos *seen = calloc(1, sizeof *seen);
        if (!seen) {
            yaml_document_delete(&doc);
            return rb_error_set(err, path, 0, 0, "out of memory");
        }
        rb_yreader r = {.path = path, .err = err, .doc = &doc};
        rc = walk(&r, root, "", path, c, seen, err);
        free(seen);
    }
    yaml_document_delete(&doc);
    return rc;
}

int rb_server_config_check(const rb_server_config *c, rb_error *err)
{
    const char *file = "configuration";
    int line = 0, col = 0;
    if (!c->scenario[0]) return BAD("no scenario (server.scenario or --scenario)");
    if (!c->lcm_url[0]) return BAD("no LCM URL (lcm.url or --lcm-url)");
    if (strlen(c->prefix) > 40) return BAD("lcm.channel_prefix longer than 40 characters");
    if (c->max_constraint_drift <= 0 || c->max_bushing_translation <= 0 ||
        c->max_bushing_rotation <= 0)
        return BAD("faults: every limit must be > 0");
    if (c->hooks && rb_server_hooks_check(c->hooks, err)) return -1;
    const char *rt = c->receive_thread;
    if (strcmp(rt, "auto") && strcmp(rt, "on") && strcmp(rt, "off"))
        return BAD("lcm.receive_thread: expected auto, on or off (got \"%s\")", rt);
    if (!strcmp(rt, "on") && c->mode == RB_MODE_LOCKSTEP)
        return BAD("lcm.receive_thread: on does not go with lockstep (one tick per input is "
                   "received in the tick); use auto or off");
    if (c->rx_fifo_priority > 0 && c->rt.fifo_priority > 0 &&
        c->rx_fifo_priority >= c->rt.fifo_priority)
        return BAD("realtime.receive_priority %d: must be below realtime.fifo_priority %d (the "
                   "tick must preempt its receiver)",
                   c->rx_fifo_priority, c->rt.fifo_priority);
    rb_input_config ic = c->input;
    if (rb_input_config_check(&ic, err)) return -1;
    return 0;
}

int rb_server_receive_thread(const rb_server_config *c)
{
    if (!strcmp(c->receive_thread, "on")) return 1;
    if (!strcmp(c->receive_thread, "off")) return 0;
    return c->mode == RB_MODE_REALTIME && strncmp(c->lcm_url, "memq://", 7) != 0;
}
