/* test_rt_privileges.c: server/rt/privileges.c, optional real-time privileges.
 *
 * Whether mlockall, SCHED_FIFO or an affinity are permitted depends on the machine, so the
 * requests run in a child process (nothing leaks into the test runner) and the test asserts
 * what holds everywhere: the call returns, only requested bits can be granted, there is one
 * message line per request, and impossible requests (priority 200, CPU 100000) are refused
 * with a message and never granted.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include "rb_rtpriv.h"

/* Run rb_rt_privileges in a child; its granted bits and message come back through a pipe. */
static unsigned in_child(const rb_rt_request *rq, char *msg, size_t n)
{
    int fd[2];
    assert_int_equal(pipe(fd), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        char buf[1024];
        unsigned ok = rb_rt_privileges(rq, buf, sizeof buf);
        ssize_t w = write(fd[1], &ok, sizeof ok);
        w += write(fd[1], buf, strlen(buf) + 1);
        _exit(w > 0 ? 0 : 1);
    }
    close(fd[1]);
    unsigned ok = ~0u;
    assert_int_equal(read(fd[0], &ok, sizeof ok), (ssize_t)sizeof ok);
    size_t got = 0;
    ssize_t r;
    while (got < n - 1 && (r = read(fd[0], msg + got, n - 1 - got)) > 0)
        got += (size_t)r;
    msg[got] = '\0';
    close(fd[0]);
    int status;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
    return ok;
}

static int lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

/* Everything requested: 3 lines, granted bits within the 3 requested. */
static void test_all_requests_report(void **state)
{
    (void)state;
    char msg[1024];
    rb_rt_request rq = {1, 10, 0};
    unsigned ok = in_child(&rq, msg, sizeof msg);
    print_message("%s", msg);
    assert_int_equal(ok & ~(unsigned)(RB_RT_MLOCK | RB_RT_FIFO | RB_RT_AFFINITY), 0);
    assert_int_equal(lines(msg), 3);
    assert_non_null(strstr(msg, "mlockall: "));
    assert_non_null(strstr(msg, "SCHED_FIFO 10: "));
    assert_non_null(strstr(msg, "CPU 0: "));
}

/* Nothing requested: nothing granted, nothing said. */
static void test_nothing_requested(void **state)
{
    (void)state;
    char msg[256];
    rb_rt_request rq = {0, 0, -1};
    assert_int_equal(rb_rt_privileges(&rq, msg, sizeof msg), 0);
    assert_string_equal(msg, "");
}

/* Impossible requests are refused with the reason, never granted, never fatal. */
static void test_impossible_requests(void **state)
{
    (void)state;
    char msg[1024];
    rb_rt_request rq = {0, 200, 100000};
    unsigned ok = in_child(&rq, msg, sizeof msg);
    assert_int_equal(ok, 0);
    assert_int_equal(lines(msg), 2);
    assert_non_null(strstr(msg, "SCHED_FIFO 200: priority outside 1..99"));
    assert_non_null(strstr(msg, "CPU 100000: no such CPU"));
}

/* A message buffer too small is truncated, not overrun. */
static void test_small_buffer(void **state)
{
    (void)state;
    char msg[8];
    memset(msg, 'x', sizeof msg);
    rb_rt_request rq = {0, 200, 100000};
    rb_rt_privileges(&rq, msg, 6);
    assert_int_equal(strlen(msg), 5);
    assert_int_equal(msg[6], 'x');
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_all_requests_report),
        cmocka_unit_test(test_nothing_requested),
        cmocka_unit_test(test_impossible_requests),
        cmocka_unit_test(test_small_buffer),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
