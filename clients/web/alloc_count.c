/* alloc_count.c: an LD_PRELOAD allocation counter for rtbush-web's "no allocation per message"
 * claim (clients/web/README.md, "Allocations"; tools/web_alloc.sh drives it).
 *
 *   LD_PRELOAD=librtbush_alloccount.so rtbush-web ...
 *   kill -USR1 PID   arms the count (start of the steady-state window)
 *   kill -USR1 PID   disarms it
 *   at exit: "alloc_count: N allocations in the window" and, for each distinct call stack (up to
 *   64, the first seen), its count and its frames (backtrace_symbols_fd: no allocation).
 *
 * Counts malloc, calloc, realloc (a growing or new block; a shrink in place counts too),
 * posix_memalign, aligned_alloc and memalign of every thread, through glibc's own __libc_*
 * entry points (no dlsym: it would allocate). A development tool, not linked into anything. */
#define _GNU_SOURCE
#include <execinfo.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void *__libc_memalign(size_t, size_t);

#define DEPTH  8
#define NSTACK 64

typedef struct stack {
    atomic_int used;
    void *pc[DEPTH];
    int n;
    atomic_long count;
} stack;

static atomic_int armed;
static atomic_long total;
static stack stacks[NSTACK];
static __thread int inside; /* backtrace() itself may allocate once */

static void record(void)
{
    if (!atomic_load_explicit(&armed, memory_order_relaxed) || inside) return;
    inside = 1;
    atomic_fetch_add(&total, 1);
    void *pc[DEPTH + 2];
    int n = backtrace(pc, DEPTH + 2) - 2; /* without record() and the interposed function */
    if (n < 0) n = 0;
    for (int i = 0; i < NSTACK; i++) {
        stack *s = &stacks[i];
        if (atomic_load(&s->used) == 2 && s->n == n && !memcmp(s->pc, pc + 2, sizeof(void *) * n)) {
            atomic_fetch_add(&s->count, 1);
            break;
        }
        int zero = 0;
        if (atomic_compare_exchange_strong(&s->used, &zero, 1)) {
            memcpy(s->pc, pc + 2, sizeof(void *) * n);
            s->n = n;
            atomic_store(&s->count, 1);
            atomic_store(&s->used, 2);
            break;
        }
    }
    inside = 0;
}

void *malloc(size_t n)
{
    record();
    return __libc_malloc(n);
}
void *calloc(size_t a, size_t b)
{
    record();
    return __libc_calloc(a, b);
}
void *realloc(void *p, size_t n)
{
    if (n) record();
    return __libc_realloc(p, n);
}
int posix_memalign(void **out, size_t al, size_t n)
{
    record();
    void *p = __libc_memalign(al, n);
    if (!p) return 12; /* ENOMEM */
    *out = p;
    return 0;
}
void *aligned_alloc(size_t al, size_t n)
{
    record();
    return __libc_memalign(al, n);
}
void *memalign(size_t al, size_t n)
{
    record();
    return __libc_memalign(al, n);
}

static void on_usr1(int sig)
{
    (void)sig;
    atomic_store(&armed, !atomic_load(&armed));
}

__attribute__((constructor)) static void init(void)
{
    void *pc[2];
    inside = 1;
    backtrace(pc, 2); /* loads libgcc now, not inside a counted call */
    inside = 0;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_usr1;
    sa.sa_flags = SA_RESTART;
    sigaction(SIGUSR1, &sa, NULL);
}

__attribute__((destructor)) static void report(void)
{
    atomic_store(&armed, 0);
    char line[128];
    int k = snprintf(line, sizeof line, "alloc_count: %ld allocations in the window\n",
                     (long)atomic_load(&total));
    if (write(2, line, (size_t)k) < 0) return;
    for (int i = 0; i < NSTACK; i++) {
        stack *s = &stacks[i];
        if (atomic_load(&s->used) != 2) continue;
        k = snprintf(line, sizeof line, "alloc_count: stack %d: %ld\n", i, (long)s->count);
        if (write(2, line, (size_t)k) < 0) return;
        backtrace_symbols_fd(s->pc, s->n, 2);
    }
}
