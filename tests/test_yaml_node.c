/* test_yaml_node.c: the rb_yreader getters added for the server configuration, sweeps, controls
 * and tracks (issue 19): numbers and integers in a range, free texts, mappings, and the one
 * number parser (rb_yaml_parse_num) the command-line values share with the files. Each error
 * is checked for its line, column and text. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rb_yaml.h"

static char tmp_path[64];
static yaml_document_t doc;
static rb_error err;
static rb_yreader R;

/* Loads text as a document; returns its root mapping. */
static yaml_node_t *load(const char *text)
{
    snprintf(tmp_path, sizeof tmp_path, "/tmp/rb_test_yaml_node_XXXXXX");
    int fd = mkstemp(tmp_path);
    assert_true(fd >= 0);
    assert_true(write(fd, text, strlen(text)) == (ssize_t)strlen(text));
    close(fd);
    assert_int_equal(rb_yaml_load(tmp_path, "the test file", &doc, &err), 0);
    unlink(tmp_path);
    memset(&R, 0, sizeof R);
    R.path = tmp_path, R.err = &err, R.doc = &doc;
    snprintf(R.where, sizeof R.where, "thing: ");
    yaml_node_t *root = yaml_document_get_root_node(&doc);
    assert_non_null(root);
    assert_int_equal(root->type, YAML_MAPPING_NODE);
    return root;
}

#define EXPECT_ERR(call, l, c, text)                                                               \
    do {                                                                                           \
        assert_int_equal((call), -1);                                                              \
        if (err.line != (l) || err.col != (c) || strcmp(err.msg, text))                            \
            fail_msg("got %d:%d: '%s', expected %d:%d: '%s'", err.line, err.col, err.msg, (l),     \
                     (c), text);                                                                   \
        assert_string_equal(err.file, tmp_path);                                                   \
    } while (0)

static void test_range(void **st)
{
    (void)st;
    yaml_node_t *m = load("a: 0.5\nb: 200\nc: \"1\"\nd: x\n");
    double v = -7;
    assert_int_equal(rb_yaml_get_range(&R, m, "a", 1, 0, 1, &v), 1);
    assert_true(v == 0.5);
    assert_int_equal(rb_yaml_get_range(&R, m, "zz", 0, 0, 1, &v), 0); /* absent: untouched */
    assert_true(v == 0.5);
    EXPECT_ERR(rb_yaml_get_range(&R, m, "b", 0, 0.01, 100, &v), 2, 4,
               "thing: key 'b': expected a number in [0.01, 100] (got '200')");
    assert_true(v == 0.5);
    EXPECT_ERR(rb_yaml_get_range(&R, m, "c", 0, 0, 1, &v), 3, 4,
               "thing: key 'c': expected a number (got the quoted string '1')");
    EXPECT_ERR(rb_yaml_get_range(&R, m, "d", 0, 0, 1, &v), 4, 4,
               "thing: key 'd': expected a number (got 'x')");
    EXPECT_ERR(rb_yaml_get_range(&R, m, "zz", 1, 0, 1, &v), 1, 1,
               "thing: missing required key 'zz'");
    yaml_document_delete(&doc);
}

static void test_int(void **st)
{
    (void)st;
    yaml_node_t *m = load("a: -1\nb: 64\nc: 1.0\nd: 1e3\ne: 9223372036854775807\n"
                          "f: 9223372036854775808\ng: +7\n");
    int v = 99;
    assert_int_equal(rb_yaml_get_int(&R, m, "a", 0, -1, 63, &v), 1);
    assert_int_equal(v, -1);
    EXPECT_ERR(rb_yaml_get_int(&R, m, "b", 0, -1, 63, &v), 2, 4,
               "thing: key 'b': expected an integer in [-1, 63] (got '64')");
    EXPECT_ERR(rb_yaml_get_int(&R, m, "c", 0, -1, 63, &v), 3, 4,
               "thing: key 'c': expected an integer (got '1.0')");
    EXPECT_ERR(rb_yaml_get_int(&R, m, "d", 0, 0, 100000, &v), 4, 4,
               "thing: key 'd': expected an integer (got '1e3')");
    assert_int_equal(v, -1);
    assert_int_equal(rb_yaml_get_int(&R, m, "g", 0, 0, 10, &v), 1);
    assert_int_equal(v, 7);
    /* longs are exact (a sweep's seed): LONG_MAX reads back, one more is out of range */
    long l = 0;
    assert_int_equal(rb_yaml_int(&R, rb_yaml_find(&R, m, "e"), "key 'e'", 0, LONG_MAX, &l), 0);
    assert_true(l == LONG_MAX);
    EXPECT_ERR(rb_yaml_int(&R, rb_yaml_find(&R, m, "f"), "key 'f'", 0, LONG_MAX, &l), 6, 4,
               "thing: key 'f': expected an integer in [0, 9223372036854775807] (got "
               "'9223372036854775808')");
    /* rb_yaml_get_int stores an int: its range is cut to int's */
    EXPECT_ERR(rb_yaml_get_int(&R, m, "e", 0, 0, LONG_MAX, &v), 5, 4,
               "thing: key 'e': expected an integer in [0, 2147483647] (got "
               "'9223372036854775807')");
    yaml_document_delete(&doc);
}

static void test_text_and_map(void **st)
{
    (void)st;
    yaml_node_t *m = load("a: \"\"\nb: abcdef\nc: [1]\nd: {x: 1}\n");
    const char *t = NULL;
    assert_int_equal(rb_yaml_get_text(&R, m, "a", 1, 8, &t), 1); /* "" is a text */
    assert_string_equal(t, "");
    assert_int_equal(rb_yaml_get_text(&R, m, "b", 1, 7, &t), 1);
    assert_string_equal(t, "abcdef");
    EXPECT_ERR(rb_yaml_get_text(&R, m, "b", 1, 6, &t), 2, 4,
               "thing: key 'b': expected a text of at most 5 characters (got 'abcdef')");
    EXPECT_ERR(rb_yaml_get_text(&R, m, "c", 1, 8, &t), 3, 4,
               "thing: key 'c': expected a text (got a list)");
    yaml_node_t *sub = NULL;
    assert_int_equal(rb_yaml_get_map(&R, m, "d", 1, &sub), 1);
    assert_non_null(sub);
    assert_int_equal(sub->type, YAML_MAPPING_NODE);
    assert_int_equal(rb_yaml_get_map(&R, m, "zz", 0, &sub), 0);
    EXPECT_ERR(rb_yaml_get_map(&R, m, "c", 0, &sub), 3, 4,
               "thing: key 'c': expected a mapping (got a list)");
    yaml_document_delete(&doc);
}

/* The one number parser: decimal texts only, finite, the whole text. */
static void test_parse_num(void **st)
{
    (void)st;
    double v = 0;
    assert_int_equal(rb_yaml_parse_num("1e-3", 4, &v), 0);
    assert_true(v == 1e-3);
    assert_int_equal(rb_yaml_parse_num("-2.5", 4, &v), 0);
    assert_true(v == -2.5);
    assert_int_equal(rb_yaml_parse_num("0x10", 4, &v), RB_YAML_NOT_A_NUMBER); /* strtod: 16 */
    assert_int_equal(rb_yaml_parse_num(" 5", 2, &v), RB_YAML_NOT_A_NUMBER);
    assert_int_equal(rb_yaml_parse_num("5 ", 2, &v), RB_YAML_NOT_A_NUMBER);
    assert_int_equal(rb_yaml_parse_num("", 0, &v), RB_YAML_NOT_A_NUMBER);
    assert_int_equal(rb_yaml_parse_num("inf", 3, &v), RB_YAML_NOT_FINITE);
    assert_int_equal(rb_yaml_parse_num(".nan", 4, &v), RB_YAML_NOT_FINITE);
    assert_int_equal(rb_yaml_parse_num("1e999", 5, &v), RB_YAML_NOT_FINITE);
    assert_int_equal(rb_yaml_parse_num("1-2", 3, &v), RB_YAML_NOT_A_NUMBER);
    assert_true(v == -2.5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_range),
        cmocka_unit_test(test_int),
        cmocka_unit_test(test_text_and_map),
        cmocka_unit_test(test_parse_num),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
