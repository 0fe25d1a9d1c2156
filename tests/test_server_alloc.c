/* test_server_alloc.c: rtbush-server's tick allocates nothing after a warm-up (receive, input
 * filter, step, fault checks, state fill, timing). The memq:// provider copies every published
 * message (a malloc per publish), so publication is off here; the encoders write into buffers
 * made at open (rb_server.c size_buffers). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "rb_alloc_count.h"
#include "rb_server.h"
#include "rb_test_util.h"

static void test_tick_allocates_nothing(void **st)
{
    RBT_COUNT_OR_SKIP();
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    rb_server_config c;
    rb_server_config_default(&c);
    snprintf(c.scenario, sizeof c.scenario, "%s", rbt_path("tests/data/server/flat_90.yaml"));
    c.mode = RB_MODE_ASFAST;
    c.pub_state_hz = c.pub_bushing_hz = c.pub_timing_hz = c.pub_status_hz = 0;
    rb_error e;
    rb_server *s = rb_server_open(&c, lcm, &e);
    assert_non_null(s);
    for (int k = 0; k < 20; k++)
        assert_int_equal(rb_server_tick(s), RB_SERVER_TICKED);
    rbt_n_alloc = 0;
    rbt_counting = 1;
    for (int k = 0; k < 300; k++)
        rb_server_tick(s); /* crosses the watchdog's trip at 0.2 s */
    rbt_counting = 0;
    assert_int_equal(rb_server_ticks(s), 320);
    assert_int_equal(rbt_n_alloc, 0);
    rb_server_close(s);
    lcm_destroy(lcm);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_tick_allocates_nothing)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
