/* test_opt.c: the one command-line vocabulary (server/base/rb_opt.h): --opt value and
 * --opt=value, short letters, bounds and choices checked with the option and value named,
 * unknown options and missing values told apart, positional counts, --help and --version, and
 * the exit codes 0 (done) and 2 (usage). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "rb_opt.h"

typedef struct vals {
    int flag, count, choice, extra_calls;
    long long ticks;
    double rate;
    const char *name;
    char out[4096], err[4096];
} vals;

static int fn_pair(const char *v, void *dest, char *err, size_t n)
{
    vals *x = dest;
    if (!strchr(v, '=')) return snprintf(err, n, "expects KEY=VALUE"), -1;
    x->extra_calls++;
    return 0;
}

static const char *const kinds[] = {"ideal", "bushing", "compliant", NULL};

/* parse the NULL-terminated words, with stdout and stderr captured into x */
static int run(vals *x, ...)
{
    char *argv[32];
    int argc = 0;
    argv[argc++] = "prog";
    va_list ap;
    va_start(ap, x);
    for (char *a; (a = va_arg(ap, char *));)
        argv[argc++] = a;
    va_end(ap);
    argv[argc] = NULL;
    rb_opt opts[] = {RB_FLAG("flag", 'f', &x->flag, "a flag"),
                     RB_INT_AUTO("count", 'n', &x->count, "N", "a count", 1, 1000),
                     RB_INT64("ticks", 0, &x->ticks, "N", "ticks", 1, 1e12),
                     RB_POSNUM("rate", 'r', &x->rate, "HZ", "a rate", 1e5),
                     RB_STR("name", 0, &x->name, "S", "a name"),
                     RB_CHOICE("variant", 'v', &x->choice, "V", "the car", kinds),
                     RB_CALL("set", 0, x, "K=V", "repeatable", fn_pair),
                     RB_OPT_END};
    FILE *o = fmemopen(x->out, sizeof x->out - 1, "w"),
         *e = fmemopen(x->err, sizeof x->err - 1, "w");
    rb_opt_prog p = {"prog", "[options] FILE [FILE]", "About the program.", "Footer.", 1, 2, o, e};
    int k = rb_opt_parse(&p, opts, argc, argv);
    fclose(o), fclose(e);
    return k;
}

static void test_values_both_spellings(void **st)
{
    vals x = {0};
    int k = run(&x, "--count", "12", "--rate=250.5", "-f", "a.yaml", "--ticks=3000000000", "-v",
                "compliant", "--name=car", "--set", "a=1", "--set=b=2", NULL);
    assert_int_equal(k, 12); /* positionals are moved to the end of argv: 13 words, one left */
    assert_int_equal(x.count, 12);
    assert_true(x.rate == 250.5);
    assert_int_equal(x.flag, 1);
    assert_true(x.ticks == 3000000000LL); /* beyond int: the overflow of issue 14 item 7 */
    assert_int_equal(x.choice, 2);
    assert_string_equal(x.name, "car");
    assert_int_equal(x.extra_calls, 2);
    assert_string_equal(x.err, "");
    /* "auto" */
    vals y = {0};
    assert_int_equal(run(&y, "--count=auto", "--rate", "1e3", "f", NULL), 4);
    assert_int_equal(y.count, 0);
    assert_true(y.rate == 1000);
    /* a prefix of a long name is refused, with the name it would have meant (getopt_long alone
     * takes it: --speed silently became --speed-kmh) */
    vals z = {0};
    assert_int_equal(run(&z, "--cou=5", "f", NULL), RB_OPT_USAGE);
    assert_non_null(strstr(z.err, "unknown option '--cou' (did you mean --count?)"));
    vals w = {0};
    assert_int_equal(run(&w, "f", "--rat", "2", NULL), RB_OPT_USAGE);
    assert_non_null(strstr(w.err, "unknown option '--rat' (did you mean --rate?)"));
    assert_int_equal(w.rate == 0, 1);
    vals u = {0}; /* a value that looks like an option is still the value */
    assert_int_equal(run(&u, "f", "--name", "--rat", NULL), 3);
    assert_string_equal(u.name, "--rat");
}

static void test_usage_errors_named(void **st)
{
    struct {
        const char *a, *b, *want;
    } c[] = {
        {"--count=0", NULL, "--count expects an integer from 1 to 1000, or 'auto' (got '0')"},
        {"--count", "1.5", "--count expects an integer from 1 to 1000, or 'auto' (got '1.5')"},
        {"--rate=0", NULL, "--rate expects a number above 0 and at most 100000 (got '0')"},
        {"--rate=nan", NULL, "--rate expects a number above 0"},
        {"--rate=inf", NULL, "--rate expects a number above 0"},
        {"--rate=1e999", NULL, "--rate expects a number above 0"},
        {"--ticks=1e13", NULL, "--ticks expects an integer from 1 to 1e+12 (got '1e13')"},
        {"--ticks=99999999999999999999", NULL, "--ticks expects an integer"},
        {"--variant=rigid", NULL,
         "--variant expects one of 'ideal', 'bushing', 'compliant' (got 'rigid')"},
        {"--set=x", NULL, "--set 'x': expects KEY=VALUE"},
        {"--bogus", NULL, "unknown or ambiguous option '--bogus'"},
        {"-q", NULL, "unknown option '-q'"},
        {"--flag=1", NULL, "--flag takes no value"},
        {"--name=", NULL, "--name needs a non-empty value"},
        {"--count", NULL, "--count needs a value"},
        {"-n", NULL, "-n needs a value"},
    };
    for (size_t i = 0; i < sizeof c / sizeof *c; i++) {
        vals x = {0};
        int k = c[i].b ? run(&x, "file", c[i].a, c[i].b, NULL) : run(&x, "file", c[i].a, NULL);
        if (k != RB_OPT_USAGE || !strstr(x.err, c[i].want))
            fail_msg("%s %s: k=%d err='%s', want '%s'", c[i].a, c[i].b ? c[i].b : "", k, x.err,
                     c[i].want);
        assert_non_null(strstr(x.err, "try 'prog --help'"));
        assert_int_equal(RB_OPT_EXIT(k), 2);
    }
}

static void test_positional_counts(void **st)
{
    vals x = {0};
    assert_int_equal(run(&x, "-f", NULL), RB_OPT_USAGE);
    assert_non_null(strstr(x.err, "missing argument (usage: prog [options] FILE [FILE])"));
    vals y = {0};
    assert_int_equal(run(&y, "a", "b", "c", NULL), RB_OPT_USAGE);
    assert_non_null(strstr(y.err, "unexpected argument 'c'"));
    vals z = {0}; /* "--" ends the options: a positional that starts with a dash */
    assert_int_equal(run(&z, "--", "-f", NULL), 2);
    assert_int_equal(z.flag, 0);
}

static void test_help_and_version(void **st)
{
    vals x = {0};
    int k = run(&x, "--help", NULL); /* no positional needed for --help */
    assert_int_equal(k, RB_OPT_DONE);
    assert_int_equal(RB_OPT_EXIT(k), 0);
    assert_non_null(strstr(x.out, "usage: prog [options] FILE [FILE]\nAbout the program.\n"));
    assert_non_null(strstr(x.out, "  -r, --rate HZ"));
    assert_non_null(strstr(x.out, "      --ticks N"));
    assert_non_null(strstr(x.out, "      --version"));
    assert_non_null(strstr(x.out, "\nFooter.\n"));
    vals y = {0};
    assert_int_equal(run(&y, "--version", NULL), RB_OPT_DONE);
    char want[128];
    snprintf(want, sizeof want, "prog %s (git %s)\n", rb_version(), rb_git_commit());
    assert_string_equal(y.out, want);
    assert_true(strlen(rb_git_commit()) > 0);
    vals z = {0};
    assert_int_equal(run(&z, "-h", NULL), RB_OPT_DONE);
    assert_string_equal(z.out, x.out);
}

/* a long help line is wrapped at spaces to lines of at most 100 columns, indented under the
 * first, every word kept in order (one option's help was one line of 220 columns) */
static void test_help_wrapped(void **st)
{
    int flag = 0;
    const char *long_help =
        "print the raw axis values of every joystick (10 Hz) and exit after --wall-time or "
        "Ctrl-C; no window, nothing published, and some more words to pass two hundred "
        "columns of text in all";
    rb_opt opts[] = {RB_FLAG("calibrate", 0, &flag, long_help), RB_OPT_END};
    char out[4096] = "", err[256] = "";
    FILE *o = fmemopen(out, sizeof out - 1, "w"), *e = fmemopen(err, sizeof err - 1, "w");
    rb_opt_prog p = {"prog", NULL, NULL, NULL, 0, 0, o, e};
    char *argv[] = {"prog", "--help", NULL};
    assert_int_equal(rb_opt_parse(&p, opts, 2, argv), RB_OPT_DONE);
    fclose(o), fclose(e);
    int lines = 0;
    char words[1024] = "";
    for (char *l = strtok(out, "\n"); l; l = strtok(NULL, "\n")) {
        assert_true(strlen(l) <= 100);
        if (strstr(l, "--calibrate")) {
            assert_int_equal(strspn(l + 29, " "), 0);
            strcat(words, l + 29);
            lines++;
        } else if (lines && strspn(l, " ") == 29) { /* a continuation, indented under the first */
            strcat(words, " ");
            strcat(words, l + 29);
            lines++;
        } else if (lines) {
            break;
        }
    }
    assert_true(lines >= 3);
    assert_string_equal(words, long_help);
}

int main(void)
{
    const struct CMUnitTest t[] = {
        cmocka_unit_test(test_values_both_spellings),
        cmocka_unit_test(test_usage_errors_named),
        cmocka_unit_test(test_positional_counts),
        cmocka_unit_test(test_help_and_version),
        cmocka_unit_test(test_help_wrapped),
    };
    return cmocka_run_group_tests(t, NULL, NULL);
}
