/* rtbush_server.c: the rtbush-server program: options, privileges, signals, the loop. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rb_auth.h"
#include "rb_opt.h"
#include "rb_server.h"
#include "rb_server_test.h" /* the test.* keys (tests/reliability) */

static volatile sig_atomic_t g_stop;
static void on_signal(int sig)
{
    g_stop = sig;
}

static int bad(const rb_error *e)
{
    char b[900];
    fprintf(stderr, "rtbush-server: %s\n", rb_error_str(e, b, sizeof b));
    return RB_EXIT_USAGE;
}

/* The options that set a configuration key are applied after the configuration file (so they
 * override it whatever their order on the line), in the order given; each value is checked where
 * it is parsed, against a scratch configuration, so a bad one is a usage error naming it. */
enum { MAX_SETS = 256 };
typedef struct pending_set {
    const char *key, *value; /* key NULL: value is KEY=VALUE (--set) */
} pending_set;
static pending_set g_sets[MAX_SETS];
static int g_nsets;
static rb_server_config g_scratch;
static rb_server_hooks g_scratch_hooks; /* so that the test.* keys are checked too */

static int split_kv(const char *kv, char *key, size_t n, const char **value)
{
    const char *eq = strchr(kv, '=');
    if (!eq || eq == kv || (size_t)(eq - kv) >= n) return -1;
    memcpy(key, kv, (size_t)(eq - kv));
    key[eq - kv] = 0;
    *value = eq + 1;
    return 0;
}

/* dest: the address of the configuration key's name, or of NULL for --set KEY=VALUE */
static int opt_key(const char *v, void *dest, char *err, size_t n)
{
    const char *key = *(const char **)dest, *value = v;
    char kbuf[128];
    if (!key) {
        if (split_kv(v, kbuf, sizeof kbuf, &value))
            return snprintf(err, n, "expected KEY=VALUE (rtbush-server --help lists the keys)"), -1;
        key = kbuf;
    }
    rb_error e;
    memset(&e, 0, sizeof e);
    if (rb_server_config_set(&g_scratch, key, value, &e)) return snprintf(err, n, "%s", e.msg), -1;
    if (g_nsets == MAX_SETS) return snprintf(err, n, "more than %d settings", MAX_SETS), -1;
    g_sets[g_nsets++] = (pending_set){*(const char **)dest, v};
    return 0;
}

/* --speed is a playback factor in every tool (issue 14: one meaning per flag name); without this
 * entry getopt_long would take it for an abbreviation of --speed-kmh */
static int opt_speed(const char *v, void *dest, char *err, size_t n)
{
    return snprintf(err, n,
                    "the server has no playback factor; an initial speed is --speed-kmh "
                    "KMH"),
           -1;
}

int main(int argc, char **argv)
{
    static const char *k_scenario = "server.scenario", *k_variant = "server.variant",
                      *k_mode = "server.mode", *k_rate = "server.rate_hz",
                      *k_substeps = "server.substeps", *k_url = "lcm.url",
                      *k_prefix = "lcm.channel_prefix", *k_duration = "server.duration_s",
                      *k_report = "timing.report", *k_slow = "test.slow_tick",
                      *k_key = "auth.key_file", *k_speed = "server.initial_speed_kmh",
                      *k_set = NULL; /* --set: the key is in the value */
    const char *config = NULL;
    int no_rt = 0, wait_start = 0;
    rb_server_config_default(&g_scratch);
    rb_server_hooks_default(&g_scratch_hooks);
    g_scratch.hooks = &g_scratch_hooks;
    const rb_opt opts[] = {
        RB_STR("config", 0, &config, "FILE",
               "configuration (default config/server.yaml if it exists; overridden by "
               "the options below, which show the built-in defaults)"),
        RB_CALL("scenario", 0, &k_scenario, "FILE", "scenario file (server.scenario)", opt_key),
        RB_CALL("variant", 0, &k_variant, "NAME",
                "ideal, bushing or compliant (server.variant; default bushing)", opt_key),
        RB_CALL("mode", 0, &k_mode, "MODE",
                "realtime, asfast or lockstep (server.mode; default realtime)", opt_key),
        RB_CALL("rate", 0, &k_rate, "HZ", "tick rate, Hz (server.rate_hz; default 1000)", opt_key),
        RB_CALL("substeps", 0, &k_substeps, "N|auto",
                "integrator substeps per tick (server.substeps; default auto)", opt_key),
        RB_CALL("lcm-url", 0, &k_url, "URL",
                "LCM provider, e.g. udpm://239.255.76.67:7667?ttl=0 (lcm.url)", opt_key),
        RB_CALL("prefix", 0, &k_prefix, "P", "channel prefix (lcm.channel_prefix; default CAR1.)",
                opt_key),
        RB_CALL("duration", 0, &k_duration, "S",
                "stop after S s of simulated time (server.duration_s; 0: never)", opt_key),
        RB_CALL("speed-kmh", 0, &k_speed, "KMH",
                "initial speed, km/h (server.initial_speed_kmh; default: scenario's)", opt_key),
        RB_CALL("speed", 0, NULL, "X", "refused: --speed is a playback factor (see --speed-kmh)",
                opt_speed),
        RB_CALL("timing-report", 0, &k_report, "FILE", "JSON timing report at exit (timing.report)",
                opt_key),
        RB_CALL("slow-tick", 0, &k_slow, "SPEC",
                "test hook FIRST:EXTRA_US[:EVERY[:COUNT]] (test.slow_tick)", opt_key),
        RB_FLAG("wait-start", 0, &wait_start, "stay READY until a START on SIM_CONTROL"),
        RB_FLAG("no-rt", 0, &no_rt, "do not ask for real-time privileges"),
        RB_CALL("key", 0, &k_key, "FILE",
                "accept only DRIVER_INPUT, SIM_CONTROL signed with this key (auth.key_file)",
                opt_key),
        RB_CALL("set", 0, &k_set, "KEY=VALUE", "set any configuration key (list below)", opt_key),
        RB_OPT_END};
    static char footer[16384];
    FILE *fm = fmemopen(footer, sizeof footer - 1, "w");
    if (fm) {
        fprintf(fm, "Configuration keys (config/server.yaml documents each one):\n");
        rb_server_config_print_keys(fm);
        fprintf(fm, "\nExit status: 0 after a clean stop, 1 when the run entered FAULT or the "
                    "timing report could not be written, 2 on bad options or configuration.\n");
        fclose(fm);
    }
    const rb_opt_prog prog = {
        .name = "rtbush-server",
        .usage = "[options]",
        .about = "Runs the paper's car in a (soft) real-time loop over LCM (msgs/README.md).",
        .footer = footer,
        .min_pos = 0,
        .max_pos = 0};
    int k = rb_opt_parse(&prog, opts, argc, argv);
    if (k < 0) return RB_OPT_EXIT(k);
    rb_server_config c;
    rb_server_config_default(&c);
    rb_server_hooks hooks; /* test.* keys and --slow-tick land here */
    rb_server_hooks_default(&hooks);
    c.hooks = &hooks;
    rb_error e;
    memset(&e, 0, sizeof e);
    /* the default file when it exists (not opened here: a FIFO would block; the load refuses
     * anything but a regular file) */
    if (!config && access("config/server.yaml", F_OK) == 0) config = "config/server.yaml";
    if (config && rb_server_config_load(config, &c, &e)) return bad(&e);
    for (int i = 0; i < g_nsets; i++) {
        const char *key = g_sets[i].key, *value = g_sets[i].value;
        char kbuf[128];
        if (!key && !split_kv(g_sets[i].value, kbuf, sizeof kbuf, &value)) key = kbuf;
        if (key && rb_server_config_set(&c, key, value, &e)) return bad(&e);
    }
    if (wait_start) c.autostart = 0;
    if (rb_server_config_check(&c, &e)) return bad(&e);

    lcm_t *lcm = lcm_create(c.lcm_url);
    if (!lcm) return fprintf(stderr, "rtbush-server: cannot open LCM at \"%s\"\n", c.lcm_url), 2;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    /* privileges before opening: the timing starts at open, and mlockall's first faults
     * would otherwise land on the first ticks (measured: 2 skipped ticks, 0 this way) */
    if (!no_rt && c.mode == RB_MODE_REALTIME) {
        char msg[1024];
        rb_rt_privileges(&c.rt, msg, sizeof msg);
        fprintf(stderr, "rtbush-server: real-time privileges:\n%s", msg);
    }
    rb_server *s = rb_server_open(&c, lcm, &e);
    if (!s) {
        lcm_destroy(lcm);
        return bad(&e);
    }
    fprintf(stderr, "rtbush-server: %s (%s) at %d Hz, %d substeps, mode %s, prefix \"%s\"%s%s\n",
            c.scenario, rb_server_model(s)->variant, c.rate_hz, rb_server_substeps(s),
            rb_loop_mode_name(c.mode), c.prefix, c.auth_key_file[0] ? ", signed control with " : "",
            c.auth_key_file);
    while (rb_server_tick(s) != RB_SERVER_STOPPED)
        if (g_stop)
            rb_server_stop(s, g_stop == SIGINT ? "stopped by SIGINT" : "stopped by SIGTERM");
    fprintf(stderr, "rtbush-server: stopped after %lld ticks: %s\n", (long long)rb_server_ticks(s),
            rb_server_message(s));
    rb_timing_write_summary(rb_server_timing(s), stderr);
    const rb_auth_verifier *av = rb_server_auth(s); /* authenticated control */
    if (av) {
        fprintf(stderr,
                "rtbush-server: signed control: %lld accepted; rejected:", (long long)av->accepted);
        for (int i = 1; i < RB_AUTH_NREASON; i++)
            fprintf(stderr, " %s %lld,", rb_auth_reason_name(i), (long long)av->rejected[i]);
        fprintf(stderr, " SIM_CONTROL dropped unchecked %lld (control.max_failed_verify_per_s)\n",
                (long long)rb_server_control_rate_limited(s));
    }
    int rc = rb_server_close(s);
    lcm_destroy(lcm);
    return rc;
}
