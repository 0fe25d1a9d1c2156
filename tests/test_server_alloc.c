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
#include "rb_server_test.h" /* rb_server_prepared */
#include "rtbush_sim_control_t.h"
#include "rtbush_sim_status_t.h"

#include <string.h>
#include <time.h>
#include "rb_test_util.h"

static void tick_allocates_nothing(const char *scenario)
{
    RBT_COUNT_OR_SKIP();
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    rb_server_config c;
    rb_server_config_default(&c);
    snprintf(c.scenario, sizeof c.scenario, "%s", rbt_path(scenario));
    c.mode = RB_MODE_ASFAST;
    c.pub_state_hz = c.pub_bushing_hz = c.pub_timing_hz = c.pub_status_hz = 0;
    c.pub_steering_hz = 0;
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

static void test_tick_allocates_nothing(void **st)
{
    tick_allocates_nothing("tests/data/server/flat_90.yaml");
}

/* The car with a steering system (issue 15): the hand wheel, the assist and the rack's force
 * from the reactions every tick, and the state fill with the hand-wheel torque. */
static void test_tick_allocates_nothing_steering(void **st)
{
    tick_allocates_nothing("config/scenarios/eps_weave_100.yaml");
}

/* A scenario on an OpenDRIVE road (issue 16): the tires' road queries and ROAD_STATE's lane
 * state (five rb_odr_world_to_st with hints, the lane spans, the encoder into its buffer) every
 * tick; memq:// without a subscriber copies nothing. */
static void test_tick_allocates_nothing_road(void **st)
{
    tick_allocates_nothing("config/scenarios/country_road_80.yaml");
}

/* SET_SCENARIO (issue 14): the worker prepares the run (it allocates, off the tick thread, and
 * is left alone until it is done); the tick that takes it swaps pointers and allocates nothing.
 * (Its SIM_STATUS and VEHICLE_STATE go to channels nobody here subscribes to, which memq://
 * does not copy.) Before the fix this tick opened and settled the scenario itself. */
static void test_scenario_switch_allocates_nothing(void **st)
{
    RBT_COUNT_OR_SKIP();
    lcm_t *lcm = lcm_create("memq://");
    assert_non_null(lcm);
    rb_server_config c;
    rb_server_config_default(&c);
    snprintf(c.scenario, sizeof c.scenario, "%s", rbt_path("tests/data/server/flat_90.yaml"));
    snprintf(c.scenario_dirs[0], sizeof c.scenario_dirs[0], "%s", rbt_path("tests/data/server"));
    c.nscenario_dirs = 1, c.absolute_paths = 1;
    c.mode = RB_MODE_ASFAST;
    c.pub_state_hz = c.pub_bushing_hz = c.pub_timing_hz = c.pub_status_hz = 0;
    rb_error e;
    rb_server *s = rb_server_open(&c, lcm, &e);
    assert_non_null(s);
    for (int k = 0; k < 20; k++)
        assert_int_equal(rb_server_tick(s), RB_SERVER_TICKED);
    rtbush_sim_control_t m = {0, 1, RTBUSH_SIM_CONTROL_T_SET_SCENARIO,
                              (char *)rbt_path("tests/data/server/flat_90.yaml")};
    uint8_t buf[1200];
    int n = rtbush_sim_control_t_encode(buf, 0, sizeof buf, &m);
    assert_int_equal(lcm_publish(lcm, "CAR1.SIM_CONTROL", buf, (unsigned)n), 0);
    assert_int_equal(rb_server_tick(s), RB_SERVER_TICKED);      /* takes the command */
    for (int k = 0; k < 30000 && !rb_server_prepared(s); k++) { /* the worker, alone */
        struct timespec ts = {0, 1000000};
        nanosleep(&ts, NULL);
    }
    assert_true(rb_server_prepared(s));
    int64_t st0 = rb_server_statuses(s);
    rbt_n_alloc = 0;
    rbt_counting = 1;
    rb_server_tick(s); /* the switch */
    rbt_counting = 0;
    long during = rbt_n_alloc;
    int64_t statuses = rb_server_statuses(s) - st0;
    assert_int_equal(rb_server_state(s), RTBUSH_SIM_STATUS_T_READY);
    assert_non_null(strstr(rb_server_message(s), "loaded"));
    print_message("  the switch's tick: %ld allocations (%lld SIM_STATUS published)\n", during,
                  (long long)statuses);
    assert_true(statuses >= 1);
    assert_int_equal(during, 0);
    rb_server_close(s);
    lcm_destroy(lcm);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_tick_allocates_nothing),
                                       cmocka_unit_test(test_tick_allocates_nothing_steering),
                                       cmocka_unit_test(test_tick_allocates_nothing_road),
                                       cmocka_unit_test(test_scenario_switch_allocates_nothing)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
