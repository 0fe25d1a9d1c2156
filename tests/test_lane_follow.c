/* test_lane_follow.c: the closed-loop driver following a lane of an OpenDRIVE road (issue 16,
 * docs/roads.md "Following a lane"): rtbush-closedloop's core (server/app/closedloop.c) drives
 * the paper's car (ideal variant) along lane -1 of config/roads/country_road.xodr at 80 km/h,
 * from the start of config/scenarios/country_road_80.yaml (road 1, s = 20 m) over both roads
 * (the curves, the 5 % grade, the banked arcs, the S-bend, the widening lane) to the end, on an
 * in-process server in lockstep over memq://. Every tire contact stays inside the lane's edges,
 * measured from ROAD_STATE each tick (the smallest margin is printed); the speed is held. And the
 * measure can fail: the same driver sent onto the 1 m shoulder (lane -2) is out of it. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "closedloop.h"
#include "driver.h"
#include "rb_test_util.h"

static void run_lane(int lane, double max_time, drv_track *t, drv_result *r)
{
    char err[1200] = "", road[1100], scenario[1100];
    snprintf(road, sizeof road, "%s", rbt_path("config/roads/country_road.xodr"));
    snprintf(scenario, sizeof scenario, "%s", rbt_path("config/scenarios/country_road_80.yaml"));
    if (drv_track_load_road(road, "1", lane, t, err, sizeof err)) fail_msg("%s", err);
    drv_sim_opts o = {NULL, scenario, "ideal", max_time, 1, NULL};
    drv_params p = drv_params_default();
    int rc = drv_sim_run(&o, t, &p, 80.0, r, err, sizeof err);
    if (rc) fail_msg("drv_sim_run: %s", err);
}

/* The stay-in-lane test of issue 16. */
static void test_country_road_80(void **state)
{
    (void)state;
    drv_track t;
    drv_result r;
    run_lane(-1, 60.0, &t, &r);
    /* the centre line: road 1 (400 m, 801 points 0.5 m apart) and road 2 (400.096 m: 801
     * intervals, their first point road 1's last) */
    assert_int_equal(t.npath, 801 + 801);
    assert_near(t.path_length, 800.1, 0.5);
    static const char *const tn[4] = {"FL", "FR", "RL", "RR"};
    printf("country road, lane -1 at 80 km/h: %.1f m in %.2f s at %.2f km/h mean (exit %.2f "
           "km/h); largest offset of the CoM from the lane centre %.4f m; smallest tire margin "
           "to a lane edge %.4f m (%s at t = %.2f s); largest steering-wheel angle %.3f rad\n",
           r.s_travelled, r.time, r.mean_speed * 3.6, r.exit_speed * 3.6, r.max_offset,
           r.min_margin, tn[r.min_margin_tire], r.min_margin_t, r.max_steer);
    assert_true(r.road && r.completed && r.margin_known);
    assert_true(r.s_travelled > 760); /* from s = 20 m to 5 m + the preview before the end */
    assert_true(r.min_margin > 0);    /* every tire inside the lane, every tick */
    assert_true(r.passed);
    assert_near(r.mean_speed * 3.6, 80.0, 1.0);
    assert_near(r.exit_speed * 3.6, 80.0, 1.0);
    /* the lane is 3.5 to 4.0 m, the tires' contacts about 1.4 m apart: a margin of 1 m is a car
     * within a few cm of the centre line */
    assert_true(r.max_offset < 0.25);
    json_t *j = drv_result_json(&r);
    assert_non_null(j);
    assert_near(json_real_value(json_object_get(j, "min_tire_margin_m")),
                round(r.min_margin * 1e4) / 1e4, 1e-12);
    json_decref(j);
    drv_track_free(&t);
}

/* The margin is measured, not assumed: sent onto the shoulder (1 m wide, narrower than the car),
 * the tires leave it and the run fails. */
static void test_shoulder_fails(void **state)
{
    (void)state;
    drv_track t;
    drv_result r;
    run_lane(-2, 4.0, &t, &r);
    printf("onto the shoulder: smallest tire margin %.3f m (%d), passed %d\n", r.min_margin,
           r.min_margin_tire, r.passed);
    assert_true(r.margin_known);
    assert_true(r.min_margin < -0.1);
    assert_false(r.passed);
    drv_track_free(&t);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_country_road_80),
                                       cmocka_unit_test(test_shoulder_fails)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
