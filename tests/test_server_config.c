/* test_server_config.c: server/app/server_config.c, the server configuration file: what issue 14
 * found (duplicate keys and sections were accepted silently, the second one winning; the file
 * was read with fopen, so a FIFO blocked the server's start; no nesting limit). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "rb_server.h"
#include "rb_server_test.h"

static char g_path[64];

static int load_text(const char *yaml, rb_server_config *c, rb_error *e)
{
    FILE *f = fopen(g_path, "w");
    assert_non_null(f);
    fputs(yaml, f);
    assert_int_equal(fclose(f), 0);
    rb_server_config_default(c);
    memset(e, 0, sizeof *e);
    return rb_server_config_load(g_path, c, e);
}

#define EXPECT_ERROR(yaml, l, cl, text)                                                            \
    do {                                                                                           \
        rb_server_config c_;                                                                       \
        rb_error e_;                                                                               \
        assert_int_equal(load_text(yaml, &c_, &e_), -1);                                           \
        if (e_.line != (l) || e_.col != (cl) || !strstr(e_.msg, text))                             \
            fail_msg("got %d:%d: %s, expected %d:%d: ...%s...", e_.line, e_.col, e_.msg, (l),      \
                     (cl), text);                                                                  \
        assert_string_equal(e_.file, g_path);                                                      \
    } while (0)

/* A second rate_hz used to win (rate 50 from this file); now both positions are named. */
static void test_duplicate_keys(void **st)
{
    (void)st;
    EXPECT_ERROR("server:\n  rate_hz: 1000\n  rate_hz: 50\n", 3, 3,
                 "duplicate key 'server.rate_hz' (first at line 2, col 3)");
    /* the same key spelled dotted at the top */
    EXPECT_ERROR("server:\n  rate_hz: 1000\nserver.rate_hz: 50\n", 3, 1,
                 "duplicate key 'server.rate_hz' (first at line 2, col 3)");
    /* a section given twice, with different keys */
    EXPECT_ERROR(
        "server:\n  rate_hz: 1000\ninput:\n  watchdog_timeout_s: 0.2\nserver:\n  mode: asfast\n", 5,
        1, "duplicate section 'server' (first at line 1, col 1)");
    /* without duplicates the same keys load */
    rb_server_config c;
    rb_error e;
    assert_int_equal(load_text("server:\n  rate_hz: 50\n  mode: asfast\n", &c, &e), 0);
    assert_int_equal(c.rate_hz, 50);
    assert_int_equal(c.mode, RB_MODE_ASFAST);
}

/* The test hooks (issue 19): not in rb_server_config but in the caller's rb_server_hooks, which
 * rb_server_config.hooks points at (rtbush-server's test.* keys). Without one, "" (the shipped
 * config/server.yaml) still loads and a value is refused, naming the key; with one, the file and
 * --set fill it, relative paths resolved against the file's folder, and the syntax is checked. */
static void test_hooks(void **st)
{
    (void)st;
    rb_server_config c;
    rb_error e;
    assert_int_equal(load_text("test:\n  slow_tick: \"\"\n  accounting_report: \"\"\n", &c, &e), 0);
    EXPECT_ERROR("test:\n  slow_tick: \"10:2000\"\n", 2, 14,
                 "key 'test.slow_tick': a test hook, which this program does not take");
    rb_server_config_default(&c);
    assert_int_equal(rb_server_config_set(&c, "test.inject_nonfinite", "5", &e), -1);
    assert_non_null(strstr(e.msg, "key 'test.inject_nonfinite': a test hook"));

    rb_server_hooks h;
    rb_server_hooks_default(&h);
    FILE *f = fopen(g_path, "w");
    assert_non_null(f);
    fputs("test:\n  slow_tick: \"10:2000:1:0\"\n  accounting_report: acct.json\n", f);
    assert_int_equal(fclose(f), 0);
    rb_server_config_default(&c);
    c.hooks = &h;
    assert_int_equal(rb_server_config_load(g_path, &c, &e), 0);
    assert_string_equal(h.slow_tick, "10:2000:1:0");
    char want[128];
    snprintf(want, sizeof want, "%.*s/acct.json", (int)(strrchr(g_path, '/') - g_path), g_path);
    assert_string_equal(h.accounting_report, want);
    assert_int_equal(rb_server_config_set(&c, "test.inject_nonfinite", "1500:3", &e), 0);
    assert_string_equal(h.inject_nonfinite, "1500:3");
    int64_t tick;
    int entry;
    assert_int_equal(rb_server_parse_inject(h.inject_nonfinite, &tick, &entry), 0);
    assert_int_equal(tick, 1500);
    assert_int_equal(entry, 3);
    snprintf(c.scenario, sizeof c.scenario, "x.yaml");
    assert_int_equal(rb_server_config_check(&c, &e), 0);
    assert_int_equal(rb_server_config_set(&c, "test.inject_nonfinite", "1500:x", &e), 0);
    assert_int_equal(rb_server_config_check(&c, &e), -1);
    assert_non_null(strstr(e.msg, "test.inject_nonfinite: expected TICK[:ENTRY]"));
}

/* A path longer than the field was cut (possibly naming another file); now it is refused. */
static void test_long_path(void **st)
{
    (void)st;
    char *y = malloc(4096), *p = malloc(1100);
    memset(p, 'a', 1099), p[1099] = 0;
    snprintf(y, 4096, "server:\n  scenario: /tmp/%s\n", p);
    EXPECT_ERROR(y, 2, 13, "key 'server.scenario': longer than 1023 characters (got '/tmp/aaa");
    p[1000] = 0; /* 1005 characters fit */
    snprintf(y, 4096, "server:\n  scenario: /tmp/%s\n", p);
    rb_server_config c;
    rb_error e;
    assert_int_equal(load_text(y, &c, &e), 0);
    assert_int_equal(strlen(c.scenario), 1005);
    free(y), free(p);
}

/* Deep nesting and a FIFO: refused at once, with the position or the file's kind. */
static void test_nesting_and_fifo(void **st)
{
    (void)st;
    char *deep = malloc(20000);
    strcpy(deep, "server: ");
    size_t k = strlen(deep);
    for (int i = 0; i < 5000; i++)
        deep[k++] = '[';
    deep[k] = 0;
    EXPECT_ERROR(deep, 1, 72, "a list nested deeper than 64 levels");
    free(deep);
    char fifo[64];
    snprintf(fifo, sizeof fifo, "/tmp/rb_test_server_config_fifo.%d", (int)getpid());
    unlink(fifo);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    rb_server_config c;
    rb_error e;
    rb_server_config_default(&c);
    alarm(10); /* before: fopen blocked until a writer came */
    assert_int_equal(rb_server_config_load(fifo, &c, &e), -1);
    alarm(0);
    unlink(fifo);
    assert_non_null(strstr(e.msg, "it is a FIFO (only regular files are read)"));
}

int main(void)
{
    snprintf(g_path, sizeof g_path, "/tmp/rb_test_server_config.%d.yaml", (int)getpid());
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_duplicate_keys),
        cmocka_unit_test(test_hooks),
        cmocka_unit_test(test_nesting_and_fifo),
        cmocka_unit_test(test_long_path),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    unlink(g_path);
    return rc;
}
