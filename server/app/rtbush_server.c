/* rtbush_server.c: the rtbush-server program: options, privileges, signals, the loop. */
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rb_auth.h"
#include "rb_server.h"
#include "rb_server_test.h" /* the test.* keys (tests/reliability) */
#include "rb_version.h"

static volatile sig_atomic_t g_stop;
static void on_signal(int sig)
{
    g_stop = sig;
}

static void usage(FILE *f)
{
    fprintf(
        f, "usage: rtbush-server [OPTIONS]\n"
           "Runs the paper's car in a (soft) real-time loop over LCM (msgs/README.md).\n\n"
           "  --config FILE          server configuration (default config/server.yaml if it\n"
           "                         exists); the options below override it\n"
           "  --scenario FILE        scenario file (server.scenario)\n"
           "  --variant NAME         ideal, bushing or compliant (server.variant)\n"
           "  --mode MODE            realtime, asfast or lockstep (server.mode)\n"
           "  --rate HZ              tick rate (server.rate_hz)\n"
           "  --substeps N|auto      integrator substeps per tick (server.substeps)\n"
           "  --lcm-url URL          LCM provider, e.g. udpm://239.255.76.67:7667?ttl=0 (lcm.url)\n"
           "  --prefix P             channel prefix, e.g. CAR1. (lcm.channel_prefix)\n"
           "  --duration S           stop after S s of simulated time (0: never)\n"
           "  --timing-report FILE   JSON timing report at exit (timing.report)\n"
           "  --slow-tick SPEC       test hook FIRST:EXTRA_US[:EVERY[:COUNT]] (test.slow_tick)\n"
           "  --wait-start           stay READY until a START on SIM_CONTROL\n"
           "  --no-rt                do not ask for real-time privileges\n"
           "  --key FILE             shared key: accept only signed DRIVER_INPUT and\n"
           "                         SIM_CONTROL (auth.key_file; docs/security.md)\n"
           "  --set KEY=VALUE        set any configuration key (list below)\n"
           "  --version              print the version and the git commit it was built from\n"
           "  -h, --help             this help\n\n"
           "Configuration keys (config/server.yaml documents each one):\n");
    rb_server_config_print_keys(f);
    fprintf(f, "\nExit status: 0 after a clean stop, 1 when the run entered FAULT or the timing "
               "report could not be written, 2 on bad options or configuration.\n");
}

static int bad(const rb_error *e)
{
    char b[900];
    fprintf(stderr, "rtbush-server: %s\n", rb_error_str(e, b, sizeof b));
    return 2;
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {
        {"config", required_argument, 0, 'c'},    {"scenario", required_argument, 0, 's'},
        {"variant", required_argument, 0, 'v'},   {"mode", required_argument, 0, 'm'},
        {"rate", required_argument, 0, 'r'},      {"substeps", required_argument, 0, 'n'},
        {"lcm-url", required_argument, 0, 'u'},   {"prefix", required_argument, 0, 'p'},
        {"duration", required_argument, 0, 'd'},  {"timing-report", required_argument, 0, 't'},
        {"slow-tick", required_argument, 0, 'k'}, {"wait-start", no_argument, 0, 'w'},
        {"no-rt", no_argument, 0, 'R'},           {"set", required_argument, 0, 'S'},
        {"key", required_argument, 0, 'K'},       {"help", no_argument, 0, 'h'},
        {"version", no_argument, 0, 'V'},         {0, 0, 0, 0}};
    const char *config = NULL;
    int o, no_rt = 0;
    /* first pass: --config and --help, so the other options override the file */
    opterr = 0;
    while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        if (o == 'c') config = optarg;
        if (o == 'h') return usage(stdout), 0;
        if (o == 'V') return printf("rtbush-server " RB_VERSION " (git " RB_GIT_COMMIT ")\n"), 0;
    }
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
    optind = 1;
    opterr = 1;
    while ((o = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        static const char *const key_of[128] = {
            ['s'] = "server.scenario",    ['v'] = "server.variant",    ['m'] = "server.mode",
            ['r'] = "server.rate_hz",     ['n'] = "server.substeps",   ['u'] = "lcm.url",
            ['p'] = "lcm.channel_prefix", ['d'] = "server.duration_s", ['t'] = "timing.report",
            ['k'] = "test.slow_tick",     ['K'] = "auth.key_file"};
        if (o == '?') return fprintf(stderr, "rtbush-server: see --help\n"), 2;
        if (o == 'c' || o == 'V') continue;
        if (o == 'w')
            c.autostart = 0;
        else if (o == 'R')
            no_rt = 1;
        else if (o == 'S') {
            char kv[1200];
            snprintf(kv, sizeof kv, "%s", optarg);
            char *eq = strchr(kv, '=');
            if (!eq)
                return fprintf(stderr, "rtbush-server: --set %s: expected KEY=VALUE\n", optarg), 2;
            *eq = 0;
            if (rb_server_config_set(&c, kv, eq + 1, &e)) return bad(&e);
        } else if (o > 0 && o < 128 && key_of[o]) {
            if (rb_server_config_set(&c, key_of[o], optarg, &e)) return bad(&e);
        }
    }
    if (optind < argc)
        return fprintf(stderr, "rtbush-server: unexpected argument \"%s\"\n", argv[optind]), 2;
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
