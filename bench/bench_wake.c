/* bench_wake: wake latency of the project's tick loop (server/rt: rb_tickloop_once in realtime
 * mode, absolute deadlines on CLOCK_MONOTONIC, clock_nanosleep TIMER_ABSTIME) at 1, 2 and
 * 4 kHz, with an empty tick, so the figure is the loop's and the kernel's alone.
 *
 * Wake latency of a tick = the time the step phase starts - the tick's release, for every tick
 * that slept (exact samples, not the monitor's histogram; the monitor's own p99 is reported
 * beside it as a cross-check). The loop thread is pinned to CPU 0 with rb_rt_privileges (the
 * server's code path: mlockall, SCHED_FIFO 80 when permitted, affinity). Neighbours: none, a
 * forked child spinning (SCHED_OTHER) pinned to the same CPU, or to the other CPU.
 * Scheduling: SCHED_OTHER (the default; its sleeps carry the thread's timer slack) and
 * SCHED_FIFO 80 (skipped, and said, when not permitted).
 *
 * Usage: bench_wake [--quick] [--json FILE] [--seconds S]. Prints figures; not a test. The JSON is
 * written through jansson. */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <sched.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "rb_clock.h"
#include "rb_file.h"
#include "rb_json_file.h"
#include "rb_opt.h"
#include "rb_rtpriv.h"
#include "rb_tickloop.h"

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}
/* x rounded to d decimals as a JSON number; null when not finite (jansson refuses NaN) */
static json_t *rnd(double x, int d)
{
    if (!isfinite(x)) return json_null();
    double p = pow(10, d);
    return json_real(round(x * p) / p);
}

static int64_t pct(const int64_t *v, int n, double q) /* nearest rank, v sorted */
{
    if (n <= 0) return 0;
    long k = (long)ceil(q * n - 1e-9);
    return v[(k < 1 ? 1 : k > n ? n : k) - 1];
}

static int pin(int cpu)
{
    cpu_set_t s;
    CPU_ZERO(&s);
    CPU_SET(cpu, &s);
    return sched_setaffinity(0, sizeof s, &s);
}

typedef struct wake_rec {
    int64_t *lat;   /* (cap) wake latency of the ticks that slept */
    int64_t *start; /* (cap) start - release of every tick (late ones included) */
    int n, ns, cap, nolate;
} wake_rec;

static int on_step(void *user, const rb_tick_decision *d, int64_t tick)
{
    (void)tick;
    wake_rec *w = user;
    int64_t now = rb_monotonic_ns();
    if (w->ns < w->cap) w->start[w->ns++] = now - d->release_ns;
    if (!d->sleep) {
        w->nolate++; /* ran at once (late, catch-up): no wake to measure */
        return 0;
    }
    if (w->n < w->cap) w->lat[w->n++] = now - d->release_ns;
    return 0;
}

typedef struct wake_fig {
    int hz, fifo, neighbour, n, unslept;
    int64_t p50, p99, p999, max, mon_p99, skipped;
    int64_t start_p99, start_p999; /* all ticks, late ones included */
} wake_fig;

enum { NB_NONE = 0, NB_SAME, NB_OTHER };
static const char *g_nb_names[3] = {"none", "busy_same_cpu", "busy_other_cpu"};

static pid_t spinner(int cpu, double secs)
{
    pid_t c = fork();
    if (c == 0) {
        struct sched_param sp0 = {0};
        sched_setscheduler(0, SCHED_OTHER, &sp0); /* an ordinary neighbour */
        pin(cpu);
        volatile uint64_t x = 0;
        int64_t end = rb_monotonic_ns() + (int64_t)((secs + 2.0) * 1e9);
        while (rb_monotonic_ns() < end)
            for (int i = 0; i < 10000; i++)
                x++;
        _exit(0);
    }
    return c;
}

static int run_one(int hz, double secs, int neighbour, int ncpu, wake_fig *f)
{
    memset(f, 0, sizeof *f);
    f->hz = hz, f->neighbour = neighbour;
    pid_t child = -1;
    if (neighbour == NB_SAME) child = spinner(0, secs);
    if (neighbour == NB_OTHER) child = spinner(ncpu > 1 ? 1 : 0, secs);
    if (child > 0) usleep(50000); /* let it start spinning */
    int64_t period = 1000000000LL / hz;
    int n = (int)(secs * hz), warm = hz / 10;
    wake_rec w = {malloc(sizeof(int64_t) * (size_t)(n + warm)),
                  malloc(sizeof(int64_t) * (size_t)(n + warm)),
                  0,
                  0,
                  n + warm,
                  0};
    rb_clock clk;
    rb_clock_monotonic(&clk);
    rb_policy_config pc = rb_policy_config_default(period);
    pc.mode = RB_MODE_REALTIME;
    rb_timing_config tc = rb_timing_config_default(period);
    rb_tickloop L;
    rb_error e;
    int rc = -1;
    if (w.lat && w.start && !rb_tickloop_init(&L, &clk, &pc, &tc, &e)) {
        rb_tick_phases ph = {&w, on_step, NULL, NULL};
        while (L.ticks < n + warm)
            rb_tickloop_once(&L, &ph);
        rb_timing_stats ts;
        rb_timing_total(&L.timing, &ts);
        f->mon_p99 = ts.q[RB_TQ_WAKE].p99;
        f->skipped = ts.c.skipped;
        rb_tickloop_free(&L);
        rc = 0;
    }
    if (child > 0) {
        kill(child, SIGKILL);
        waitpid(child, NULL, 0);
    }
    int m = w.n > warm ? w.n - warm : 0; /* drop the first 100 ms */
    int64_t *v = w.lat + (w.n - m);
    qsort(v, (size_t)m, sizeof *v, cmp_i64);
    f->n = m, f->unslept = w.nolate;
    f->p50 = pct(v, m, 0.5), f->p99 = pct(v, m, 0.99), f->p999 = pct(v, m, 0.999);
    f->max = m ? v[m - 1] : 0;
    int ms = w.ns > warm ? w.ns - warm : 0;
    int64_t *sv = w.start + (w.ns - ms);
    qsort(sv, (size_t)ms, sizeof *sv, cmp_i64);
    f->start_p99 = pct(sv, ms, 0.99), f->start_p999 = pct(sv, ms, 0.999);
    free(w.lat), free(w.start);
    return rc;
}

int main(int argc, char **argv)
{
    int quick = 0;
    const char *json = NULL;
    double secs = -1;
    const rb_opt opts[] = {
        RB_FLAG("quick", 0, &quick, "1 s per case (also BENCH_QUICK=1)"),
        RB_STR("json", 0, &json, "FILE", "write the figures as JSON"),
        RB_POSNUM("seconds", 0, &secs, "S", "seconds per case (default 10, quick 1)", 3600),
        RB_OPT_END};
    const rb_opt_prog prog = {
        .name = "bench_wake",
        .usage = "[options]",
        .about = "Wake latency of the server/rt tick loop at 1, 2 and 4 kHz, with and without "
                 "neighbours (make bench).",
        .footer = "Exit status: 0 done, 1 the JSON could not be written, 2 bad options.",
        .min_pos = 0,
        .max_pos = 0};
    int k = rb_opt_parse(&prog, opts, argc, argv);
    if (k < 0) return RB_OPT_EXIT(k);
    const char *q = getenv("BENCH_QUICK");
    if (q && *q && strcmp(q, "0")) quick = 1;
    if (!(secs > 0)) secs = quick ? 1.0 : 10.0; /* full: 10^4 samples at 1 kHz for p99.9 */
    int ncpu = (int)sysconf(_SC_NPROCESSORS_ONLN);
    long slack = -1;
    FILE *sf = fopen("/proc/self/timerslack_ns", "r");
    if (sf) {
        if (fscanf(sf, "%ld", &slack) != 1) slack = -1;
        fclose(sf);
    }
    /* the server's privileges: memory locked, CPU 0; SCHED_FIFO tried for the second half */
    char msg[1024];
    rb_rt_request rq = {1, 0, 0};
    unsigned got = rb_rt_privileges(&rq, msg, sizeof msg);
    printf("== loop wake latency (server/rt tick loop, realtime, empty tick, %.1f s per case, "
           "loop on CPU 0; us)\n%s",
           secs, msg);
    int rates[3] = {1000, 2000, 4000};
    wake_fig wf[18];
    int nwf = 0, fifo_ok = 1;
    char fifo_msg[512] = "";
    printf("%-6s %-13s %-15s %7s %8s %8s %8s %8s %9s %6s %9s\n", "rate", "scheduling", "neighbour",
           "n", "p50", "p99", "p99.9", "max", "mon p99", "late", "all p99");
    for (int fifo = 0; fifo < 2; fifo++) {
        if (fifo) {
            rb_rt_request rf = {0, 80, 0};
            char m2[512];
            unsigned g = rb_rt_privileges(&rf, m2, sizeof m2);
            snprintf(fifo_msg, sizeof fifo_msg, "%s", m2);
            fifo_msg[strcspn(fifo_msg, "\n")] = 0;
            if (!(g & RB_RT_FIFO)) {
                printf("%s: the SCHED_FIFO cases are skipped\n", fifo_msg);
                fifo_ok = 0;
                break;
            }
        }
        for (int nb = 0; nb < 3; nb++)
            for (int i = 0; i < 3; i++) {
                wake_fig *f = &wf[nwf++];
                run_one(rates[i], secs, nb, ncpu, f);
                f->fifo = fifo;
                printf("%-6d %-13s %-15s %7d %8.1f %8.1f %8.1f %8.1f %9.1f %6d %9.1f\n", f->hz,
                       fifo ? "SCHED_FIFO 80" : "SCHED_OTHER", g_nb_names[nb], f->n, f->p50 / 1e3,
                       f->p99 / 1e3, f->p999 / 1e3, f->max / 1e3, f->mon_p99 / 1e3, f->unslept,
                       f->start_p99 / 1e3);
            }
    }
    struct sched_param sp0 = {0};
    sched_setscheduler(0, SCHED_OTHER, &sp0);
    printf("(SCHED_OTHER sleeps carry the timer slack, %ld ns here; SCHED_FIFO has none. 'mon "
           "p99': the tick loop's own monitor, 1.6 %% bins; 'late': ticks that found their "
           "release passed and did not sleep; 'all p99': start - release over every tick, the "
           "late ones included)\n",
           slack);
    if (json) {
        json_t *J = json_pack(
            "{ss so sI sb sb sb ss}", "method",
            "rb_tickloop_once, realtime, empty step; wake = step start - release for ticks that "
            "slept; first 100 ms dropped; loop pinned to CPU 0",
            "seconds_per_case", rnd(secs, 2), "timer_slack_ns", (json_int_t)slack, "mlockall",
            (got & RB_RT_MLOCK) != 0, "pinned", (got & RB_RT_AFFINITY) != 0, "sched_fifo_permitted",
            fifo_ok, "sched_fifo_message", fifo_msg);
        json_t *cases = json_array();
        for (int i = 0; i < nwf; i++)
            json_array_append_new(
                cases,
                json_pack("{si ss ss si so so so so so si sI so so}", "rate_hz", wf[i].hz,
                          "scheduling", wf[i].fifo ? "SCHED_FIFO 80" : "SCHED_OTHER", "neighbour",
                          g_nb_names[wf[i].neighbour], "n", wf[i].n, "p50_us",
                          rnd(wf[i].p50 / 1e3, 2), "p99_us", rnd(wf[i].p99 / 1e3, 2), "p999_us",
                          rnd(wf[i].p999 / 1e3, 2), "max_us", rnd(wf[i].max / 1e3, 2),
                          "monitor_p99_us", rnd(wf[i].mon_p99 / 1e3, 2), "unslept_ticks",
                          wf[i].unslept, "skipped", (json_int_t)wf[i].skipped,
                          "all_ticks_start_p99_us", rnd(wf[i].start_p99 / 1e3, 2),
                          "all_ticks_start_p999_us", rnd(wf[i].start_p999 / 1e3, 2)));
        json_object_set_new(J, "cases", cases);
        int jrc = rb_json_write_path(J, "bench_wake", json);
        json_decref(J);
        if (jrc) return 1;
    }
    return 0;
}
