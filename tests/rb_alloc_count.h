/* rb_alloc_count.h: count the heap calls of a test program.
 *
 * Defines malloc, calloc, realloc, free, posix_memalign and aligned_alloc for the whole program:
 * each counts one call while counting is on (free(NULL) does not count) and forwards to glibc's
 * __libc_* entry points. The shared libraries the program loads (SUNDIALS, ...) bind to them
 * too. Include it in exactly one translation unit of a test program, the test_*.c that counts
 * allocations; never in rb_test_util.c, which is linked into every test program.
 *
 * Under AddressSanitizer (make test-sanitize; gcc defines __SANITIZE_ADDRESS__) the interposer
 * is compiled out: ASan supplies malloc and friends itself, and this program's definitions
 * would take their place, hiding the heap from ASan and LeakSanitizer. Each
 * test case that counts allocations starts with RBT_COUNT_OR_SKIP(), which there calls cmocka's
 * skip() before the test allocates anything, so the case is reported as skipped rather than
 * passing on a counter that cannot count. In the plain build RBT_COUNT_OR_SKIP() does nothing
 * and the cases assert their counts as usual. The counter's state and rbt_count_start/stop stay
 * defined in both builds so that the tests compile unchanged.
 */
#ifndef RB_ALLOC_COUNT_H
#define RB_ALLOC_COUNT_H

#ifdef RB_TEST_UTIL_C
#error "rb_alloc_count.h replaces the allocator: include it from one test_*.c, not rb_test_util.c"
#endif

#include <errno.h>
#include <stddef.h>

static long rbt_n_alloc;
static int rbt_counting;

#if defined(__SANITIZE_ADDRESS__)
/* Needs <cmocka.h> included before the first use. */
#define RBT_COUNT_OR_SKIP()                                                                        \
    do {                                                                                           \
        print_message("  allocation counting is off under AddressSanitizer: skipped\n");           \
        skip();                                                                                    \
    } while (0)
#else
#define RBT_COUNT_OR_SKIP() ((void)0)

extern void *__libc_malloc(size_t n);
extern void *__libc_calloc(size_t n, size_t sz);
extern void *__libc_realloc(void *p, size_t n);
extern void __libc_free(void *p);
extern void *__libc_memalign(size_t align, size_t n);

void *malloc(size_t n)
{
    if (rbt_counting) rbt_n_alloc++;
    return __libc_malloc(n);
}
void *calloc(size_t n, size_t sz)
{
    if (rbt_counting) rbt_n_alloc++;
    return __libc_calloc(n, sz);
}
void *realloc(void *p, size_t n)
{
    if (rbt_counting) rbt_n_alloc++;
    return __libc_realloc(p, n);
}
void free(void *p)
{
    if (rbt_counting && p) rbt_n_alloc++;
    __libc_free(p);
}
int posix_memalign(void **p, size_t align, size_t n)
{
    if (rbt_counting) rbt_n_alloc++;
    *p = __libc_memalign(align, n);
    return *p ? 0 : ENOMEM;
}
void *aligned_alloc(size_t align, size_t n)
{
    if (rbt_counting) rbt_n_alloc++;
    return __libc_memalign(align, n);
}
#endif /* __SANITIZE_ADDRESS__ */

/* Start counting from zero. */
static inline void rbt_count_start(void)
{
    rbt_n_alloc = 0, rbt_counting = 1;
}
/* Stop counting; the number of calls since rbt_count_start. */
static inline long rbt_count_stop(void)
{
    rbt_counting = 0;
    return rbt_n_alloc;
}

#endif
