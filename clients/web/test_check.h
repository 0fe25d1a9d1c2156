/* test_check.h: the CHECK of clients/web's plain-C tests (test_web_msg, test_web_road): a failed
 * condition is printed with its file and line and counted in `fails`; the test exits 1 when any
 * failed. */
#ifndef RB_WEB_TEST_CHECK_H
#define RB_WEB_TEST_CHECK_H

#include <stdio.h>

static int fails;
#define CHECK(c)                                                                                   \
    do {                                                                                           \
        if (!(c)) {                                                                                \
            fprintf(stderr, "%s:%d: FAIL %s\n", __FILE__, __LINE__, #c);                           \
            fails++;                                                                               \
        }                                                                                          \
    } while (0)

#endif
