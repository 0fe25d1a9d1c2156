/* privileges.c: mlockall, SCHED_FIFO and CPU affinity when permitted (rb_rtpriv.h).
 * sched_setaffinity and the CPU_* macros are GNU extensions, hence _GNU_SOURCE in this file. */
#define _GNU_SOURCE
#include "rb_rtpriv.h"

#include <errno.h>
#include <sched.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

typedef struct msgbuf {
    char *p;
    size_t n, used;
} msgbuf;

static void say(msgbuf *m, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void say(msgbuf *m, const char *fmt, ...)
{
    if (!m->p || m->used >= m->n) return;
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(m->p + m->used, m->n - m->used, fmt, ap);
    va_end(ap);
    if (k > 0) m->used += (size_t)k < m->n - m->used ? (size_t)k : m->n - m->used - 1;
}

static void limit_str(int resource, char *buf, size_t n)
{
    struct rlimit rl;
    if (getrlimit(resource, &rl))
        snprintf(buf, n, "unknown");
    else if (rl.rlim_cur == RLIM_INFINITY)
        snprintf(buf, n, "unlimited");
    else
        snprintf(buf, n, "%llu", (unsigned long long)rl.rlim_cur);
}

/* Whether the effective capability set holds bit cap (linux/capability.h numbering). */
static int has_capability(int cap)
{
    FILE *f = fopen("/proc/self/status", "r");
    char line[256];
    unsigned long long eff = 0;
    int found = 0;
    if (!f) return 0;
    while (!found && fgets(line, sizeof line, f))
        found = sscanf(line, "CapEff: %llx", &eff) == 1;
    fclose(f);
    return found && ((eff >> cap) & 1ULL);
}

/* Touch a stack region now so the tick path does not page-fault on it later. */
static void prefault_stack(void)
{
    volatile char stack[128 * 1024];
    for (size_t i = 0; i < sizeof stack; i += 4096)
        stack[i] = 0;
}

unsigned rb_rt_privileges(const rb_rt_request *rq, char *msg, size_t n)
{
    msgbuf m = {msg, n, 0};
    unsigned ok = 0;
    char lim[32];
    if (msg && n) msg[0] = '\0';
    if (rq->lock_memory) {
        /* MCL_FUTURE under a finite memlock limit would make later mappings (LCM's buffers, a
         * late report) fail once the limit is reached: only with CAP_IPC_LOCK (14) or no limit. */
        struct rlimit rl;
        int future = has_capability(14) ||
                     (getrlimit(RLIMIT_MEMLOCK, &rl) == 0 && rl.rlim_cur == RLIM_INFINITY);
        if (mlockall(MCL_CURRENT | (future ? MCL_FUTURE : 0)) == 0) {
            prefault_stack();
            ok |= RB_RT_MLOCK;
            say(&m, "mlockall: ok (%s)\n",
                future ? "current and future pages"
                       : "current pages only: memlock limit is finite");
        } else {
            int e = errno;
            limit_str(RLIMIT_MEMLOCK, lim, sizeof lim);
            say(&m,
                "mlockall: %s (RLIMIT_MEMLOCK %s bytes; needs CAP_IPC_LOCK or a larger memlock "
                "limit); pages may fault\n",
                e == EPERM ? "not permitted" : strerror(e), lim);
        }
    }
    if (rq->fifo_priority > 0) {
        int lo = sched_get_priority_min(SCHED_FIFO), hi = sched_get_priority_max(SCHED_FIFO);
        struct sched_param sp;
        memset(&sp, 0, sizeof sp);
        sp.sched_priority = rq->fifo_priority;
        if (rq->fifo_priority < lo || rq->fifo_priority > hi) {
            say(&m, "SCHED_FIFO %d: priority outside %d..%d; normal scheduling\n",
                rq->fifo_priority, lo, hi);
        } else if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0) {
            ok |= RB_RT_FIFO;
            say(&m, "SCHED_FIFO %d: ok\n", rq->fifo_priority);
        } else {
            int e = errno;
            limit_str(RLIMIT_RTPRIO, lim, sizeof lim);
            say(&m,
                "SCHED_FIFO %d: %s (RLIMIT_RTPRIO %s; needs CAP_SYS_NICE or an rtprio limit in "
                "/etc/security/limits.conf); normal scheduling\n",
                rq->fifo_priority, e == EPERM ? "not permitted" : strerror(e), lim);
        }
    }
    if (rq->cpu >= 0) {
        long ncpu = sysconf(_SC_NPROCESSORS_CONF);
        if (rq->cpu >= CPU_SETSIZE || (ncpu > 0 && rq->cpu >= ncpu)) {
            say(&m, "CPU %d: no such CPU (%ld configured); no affinity\n", rq->cpu, ncpu);
        } else {
            cpu_set_t set;
            CPU_ZERO(&set);
            CPU_SET(rq->cpu, &set);
            if (sched_setaffinity(0, sizeof set, &set) == 0) {
                ok |= RB_RT_AFFINITY;
                say(&m, "CPU %d: ok\n", rq->cpu);
            } else {
                int e = errno;
                say(&m, "CPU %d: %s; no affinity\n", rq->cpu,
                    e == EINVAL ? "not in this process's allowed CPUs" : strerror(e));
            }
        }
    }
    return ok;
}
