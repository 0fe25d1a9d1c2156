/* test_road_scenario.c: scenarios on an OpenDRIVE road (issue 16, docs/roads.md "Scenarios on
 * OpenDRIVE roads", "Lane-relative state"): `road: FILE.xodr` with a start at (road, s, lane,
 * speed), its errors at file:line:col, and the lane-relative state (rb_lane_state_eval) against
 * analytic positions on config/roads/country_road.xodr (road 1: a straight along +x from the
 * origin for 100 m, lanes +-1 3.5 m wide, shoulders +-2 1 m wide). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rb_car.h"
#include "rb_math.h"
#include "rb_car_road.h"
#include "rb_road.h"
#include "rb_test_util.h"

static rb_odr *country(void)
{
    rb_error e;
    rb_odr *n = rb_odr_load(rbt_path("config/roads/country_road.xodr"), &e);
    if (!n) {
        char b[900];
        fail_msg("%s", rb_error_str(&e, b, sizeof b));
    }
    return n;
}

/* A scenario file in config/scenarios/ (its relative paths resolve as the real ones do) with
 * the given start line; returns its path (removed by the caller). */
static const char *write_scenario(const char *start, const char *extra)
{
    static char path[1200];
    snprintf(path, sizeof path, "%s", rbt_path("config/scenarios/.test_road_scenario_XXXXXX"));
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    FILE *f = fdopen(fd, "w");
    fprintf(f,
            "scenario:\n"
            "  name: t\n"
            "  vehicle: ../vehicles/paper_car.yaml\n"
            "  variant: ideal\n"
            "  road: ../roads/country_road.xodr\n"
            "%s%s"
            "  inputs: ../inputs/none.csv\n"
            "  duration: 1.0\n"
            "  settle: 0.3\n",
            start, extra);
    fclose(f);
    return path;
}

/* Write, open and remove the scenario: rb_run_open's status, e filled on failure. */
static int open_scenario(const char *start, const char *extra, rb_run *r, rb_error *e)
{
    const char *p = write_scenario(start, extra);
    int rc = rb_run_open(r, p, NULL, e);
    unlink(p);
    return rc;
}

/* The same, which must open. */
static void open_ok(const char *start, const char *extra, rb_run *r)
{
    rb_error e;
    if (open_scenario(start, extra, r, &e)) {
        char b[900];
        fail_msg("%s", rb_error_str(&e, b, sizeof b));
    }
}

static void expect_open_error(const char *start, const char *extra, int line, int col,
                              const char *what)
{
    rb_run r;
    rb_error e;
    int rc = open_scenario(start, extra, &r, &e);
    char b[1200];
    rb_error_str(&e, b, sizeof b);
    if (rc == 0) {
        rb_run_close(&r);
        fail_msg("accepted: %s", start);
    }
    char at[64];
    snprintf(at, sizeof at, ":%d:%d: ", line, col);
    if (!strstr(b, at) || !strstr(b, what)) fail_msg("want '%s' and '%s' in: %s", at, what, b);
    printf("refused: %s\n", b);
}

/* Bad starts are refused at their key; the loader's own errors at theirs. */
static void test_start_errors(void **st)
{
    (void)st;
    expect_open_error("  start: {road: \"9\", s: 20, lane: -1, speed_kmh: 80}\n", "", 6, 17,
                      "no road '9'");
    expect_open_error("  start: {road: \"1\", s: 401, lane: -1, speed_kmh: 80}\n", "", 6, 25,
                      "beyond the length of road '1' (400 m)");
    expect_open_error("  start: {road: \"1\", s: 20, lane: -3, speed_kmh: 80}\n", "", 6, 35,
                      "road '1' has no lane -3");
    expect_open_error("  start: {road: \"1\", s: 20, lane: 2, speed_kmh: 80}\n", "", 6, 35,
                      "'shoulder' lane, not a driving lane");
    expect_open_error("  start: {road: \"1\", s: 20, lane: 0, speed_kmh: 80}\n", "", 6, 35,
                      "centre lane");
    expect_open_error("  start: {road: \"1\", s: 20, lane: -1, speed_kmh: 80, x: 1}\n", "", 6, 54,
                      "unknown key 'x'");
    expect_open_error("  start: {road: \"1\", s: 20, lane: -1, speed_kmh: 80}\n",
                      "  speed_kmh: 60\n", 2, 3, "give exactly one of speed_kmh, speed");
    expect_open_error("  start: {road: \"1\", s: 20, lane: -1}\n", "", 2, 3,
                      "give exactly one of speed_kmh, speed");
    /* a start or a CRG needs an OpenDRIVE road */
    rb_scenario sc;
    rb_error e;
    char path[1200];
    snprintf(path, sizeof path, "%s", rbt_path("config/scenarios/.test_road_scenario_XXXXXX"));
    int fd = mkstemp(path);
    FILE *f = fdopen(fd, "w");
    fprintf(f, "scenario:\n  name: t\n  vehicle: ../vehicles/paper_car.yaml\n"
               "  road: ../roads/flat.yaml\n  start: {road: \"1\", s: 0, lane: -1}\n"
               "  inputs: ../inputs/none.csv\n  speed: 10\n  duration: 1\n");
    fclose(f);
    int rc = rb_scenario_load(path, &sc, &e);
    unlink(path);
    assert_int_equal(rc, -1);
    char b[1200];
    rb_error_str(&e, b, sizeof b);
    printf("refused: %s\n", b);
    assert_non_null(strstr(b, ":5:10: "));
    assert_non_null(strstr(b, "needs an OpenDRIVE road"));
}

/* The start on lane -1 at s = 20: the chassis over the lane's centre (t = -1.75) heading +x at
 * 80 km/h; on lane 1 at s = 60: over t = +1.75 heading -x (driven against s). Then the car
 * coasts 1 s on the network's surface without leaving it, in its lane. */
static void start_on(int lane, double s0, double want_t, double want_yaw)
{
    char start[200];
    snprintf(start, sizeof start, "  start: {road: \"1\", s: %g, lane: %d, speed_kmh: 80}\n", s0,
             lane);
    rb_run r;
    open_ok(start, "", &r);
    assert_non_null(r.odr);
    rb_car_out o;
    rb_rhs(r.m, r.d, r.d->t, r.d->y, r.d->ydot);
    rb_car_outputs(r.m, &r.car, r.d, &o);
    double dyaw = atan2(sin(o.rpy[2] - want_yaw), cos(o.rpy[2] - want_yaw));
    printf("lane %d: chassis at (%.4f, %.4f, %.4f), yaw %.5f rad, %.3f km/h\n", lane, o.pos[0],
           o.pos[1], o.pos[2], o.rpy[2], o.speed * 3.6);
    assert_true(fabs(o.pos[0] - s0) < 0.05); /* the CoM over s0 (straight along x) */
    assert_true(fabs(o.pos[1] - want_t) < 0.02);
    assert_true(fabs(dyaw) < 1e-3);
    assert_true(fabs(o.speed - 80 / 3.6) < 0.1);
    assert_true(fabs(o.vel_b[0] - 80 / 3.6) < 0.1 && fabs(o.vel_b[1]) < 0.05);
    rb_lane_tracker lt;
    rb_lane_tracker_init(&lt, r.odr);
    rb_lane_state ls;
    rb_run_lane_state(&r, &lt, &ls);
    assert_int_equal(ls.on_road, 1);
    assert_int_equal(ls.lane, lane);
    assert_int_equal(ls.lane_type, RB_LANE_DRIVING);
    assert_true(fabs(ls.left - 1.75) < 0.02 && fabs(ls.right - 1.75) < 0.02);
    double dt = r.m->integ.dt;
    for (int k = 0; k < (int)(1.0 / dt); k++) {
        rb_run_apply_inputs(&r);
        assert_int_equal(rb_step(r.m, r.d, dt, 0), 0);
    }
    rb_run_lane_state(&r, &lt, &ls);
    printf("lane %d after 1 s: s %.3f t %.4f heading %.5f, left %.4f right %.4f, tires left "
           "%.3f %.3f %.3f %.3f right %.3f %.3f %.3f %.3f; %ld road queries, %ld off the road\n",
           lane, ls.s, ls.t, ls.heading, ls.left, ls.right, ls.tire_left[0], ls.tire_left[1],
           ls.tire_left[2], ls.tire_left[3], ls.tire_right[0], ls.tire_right[1], ls.tire_right[2],
           ls.tire_right[3], r.odr_road->queries, r.odr_road->off_road);
    assert_true(r.odr_road->queries > 1000 && r.odr_road->off_road == 0);
    assert_int_equal(ls.lane, lane);
    for (int k = 0; k < 4; k++)
        assert_true(ls.tire_on_road[k] && ls.tire_left[k] > 0 && ls.tire_right[k] > 0);
    /* 22 m further along the lane's direction */
    assert_true(fabs(ls.s - (lane < 0 ? s0 + 22.2 : s0 - 22.2)) < 0.5);
    rb_run_close(&r);
}

static void test_start_lane_right(void **st)
{
    (void)st;
    start_on(-1, 20, -1.75, 0.0);
}

static void test_start_lane_left(void **st)
{
    (void)st;
    start_on(1, 60, 1.75, M_PI);
}

/* rb_lane_state_eval at analytic positions */
static void test_lane_state_analytic(void **st)
{
    (void)st;
    rb_odr *n = country();
    rb_lane_tracker lt;
    rb_lane_tracker_init(&lt, n);
    rb_lane_state o;
    /* on the straight, lane -1: (50, -1.0), yaw 0.1; tires 1.4 m ahead / 1.2 m behind, 0.75 m
     * each side (in the chassis frame) */
    double yaw = 0.1, c = cos(yaw), s = sin(yaw), cp[4][3];
    const double lx[4] = {1.4, 1.4, -1.2, -1.2}, ly[4] = {0.75, -0.75, 0.75, -0.75};
    for (int k = 0; k < 4; k++)
        cp[k][0] = 50 + c * lx[k] - s * ly[k], cp[k][1] = -1.0 + s * lx[k] + c * ly[k],
        cp[k][2] = 0;
    rb_lane_state_eval(&lt, (double[3]){50, -1.0, 0.5}, yaw, cp, &o);
    assert_int_equal(o.on_road, 1);
    assert_string_equal(rb_odr_id(n, o.road), "1");
    assert_float_equal(o.s, 50, 1e-9);
    assert_float_equal(o.t, -1.0, 1e-9);
    assert_int_equal(o.lane, -1);
    assert_int_equal(o.lane_type, RB_LANE_DRIVING);
    assert_float_equal(o.lane_width, 3.5, 1e-12);
    assert_float_equal(o.heading, 0.1, 1e-12);
    assert_float_equal(o.left, 1.0, 1e-9); /* the lane's left edge is the reference line */
    assert_float_equal(o.right, 2.5, 1e-9);
    assert_float_equal(o.left + o.right, o.lane_width, 1e-9);
    assert_float_equal(o.friction, 1.0, 0);
    for (int k = 0; k < 4; k++) {
        assert_int_equal(o.tire_on_road[k], 1);
        assert_float_equal(o.tire_left[k], -cp[k][1], 1e-9);
        assert_float_equal(o.tire_right[k], cp[k][1] + 3.5, 1e-9);
    }
    /* lane 1 is driven against s: at (60, 1.2) heading -x + 0.05 the driver's left edge is the
     * reference line (t = 0), the right one t = 3.5 */
    rb_lane_state_eval(&lt, (double[3]){60, 1.2, 0.5}, M_PI + 0.05, cp, &o);
    assert_int_equal(o.lane, 1);
    assert_float_equal(o.heading, 0.05, 1e-12);
    assert_float_equal(o.left, 1.2, 1e-9);
    assert_float_equal(o.right, 2.3, 1e-9);
    /* off the lane onto the shoulder (t = -3.9): still the car's lane -1, the right edge 0.4 m
     * behind (negative), the shoulder's friction 0.6 */
    rb_lane_state_eval(&lt, (double[3]){70, 1.0, 0.5}, 0, cp, &o); /* back in lane 1 first */
    rb_lane_state_eval(&lt, (double[3]){70, -1.0, 0.5}, 0, cp, &o);
    assert_int_equal(o.lane, -1);
    rb_lane_state_eval(&lt, (double[3]){70, -3.9, 0.5}, 0, cp, &o);
    assert_int_equal(o.lane, -2); /* the shoulder is a lane */
    rb_lane_state_eval(&lt, (double[3]){70, -6.0, 0.5}, 0, cp, &o);
    assert_int_equal(o.on_road, 1); /* within 5 m beyond the outermost lane */
    assert_int_equal(o.lane, -2);   /* over no lane: the last one */
    assert_float_equal(o.right, -1.5, 1e-9);
    /* on the left arc (s = 200, lane -1 centre): the point and yaw from the road */
    rb_odr_point p;
    assert_int_equal(rb_odr_st_to_world(n, 0, 200, -1.75, &p), 0);
    double cq[4][3];
    for (int k = 0; k < 4; k++)
        memcpy(cq[k], (double[3]){p.x, p.y, p.z}, sizeof cq[k]);
    rb_lane_tracker_init(&lt, n);
    rb_lane_state_eval(&lt, (double[3]){p.x, p.y, p.z + 0.5}, p.heading - 0.02, cq, &o);
    assert_float_equal(o.s, 200, 1e-6);
    assert_float_equal(o.t, -1.75, 1e-6);
    assert_float_equal(o.heading, -0.02, 1e-9);
    assert_float_equal(o.left, 1.75, 1e-6);
    assert_float_equal(o.tire_right[0], 1.75, 1e-6);
    /* across the link: chassis at road 1's s = 399, a front tire on road 2's s = 1 (contact
     * start: lane -1 continues as lane -1), 0.5 m right of its lane centre */
    rb_odr_point a, b;
    assert_int_equal(rb_odr_st_to_world(n, 0, 399, -1.75, &a), 0);
    assert_int_equal(rb_odr_st_to_world(n, 1, 1, -2.25, &b), 0);
    for (int k = 0; k < 4; k++)
        memcpy(cq[k], (double[3]){b.x, b.y, b.z}, sizeof cq[k]);
    rb_lane_tracker_init(&lt, n);
    rb_lane_state_eval(&lt, (double[3]){a.x, a.y, a.z}, a.heading, cq, &o);
    assert_string_equal(rb_odr_id(n, o.road), "1");
    assert_int_equal(o.lane, -1);
    assert_float_equal(o.tire_left[0], 2.25, 1e-6);
    assert_float_equal(o.tire_right[0], 1.25, 1e-6);
    /* off every road */
    rb_lane_state_eval(&lt, (double[3]){50, 200, 0}, 0, cp, &o);
    assert_int_equal(o.on_road, 0);
    assert_int_equal(o.lane, 0);
    rb_odr_free(n);
}

/* crg: FILE.crg lays the surface on every road of the network (u = s, v = t): the cobbles'
 * crowns and potholes under lane -1's start; a missing CRG file is refused. */
static void test_scenario_crg(void **st)
{
    (void)st;
    rb_run r;
    open_ok("  start: {road: \"1\", s: 5, lane: -1, speed_kmh: 30}\n",
            "  crg: ../roads/cobbles.crg\n", &r);
    rb_odr *bare = country();
    double dmax = 0;
    for (double x = 0.5; x < 20; x += 0.05)
        for (double y = -1.4; y <= 1.4; y += 0.1) {
            double z0, z1, n[3], mu;
            assert_int_equal(rb_odr_query(bare, x, y, NULL, &z0, n, &mu), 0);
            assert_int_equal(rb_odr_query(r.odr, x, y, NULL, &z1, n, &mu), 0);
            dmax = fmax(dmax, fabs(z1 - z0));
        }
    printf("cobbles laid on the country road: largest height difference %.4f m\n", dmax);
    assert_true(dmax > 0.03 && dmax < 0.05); /* the 40 mm potholes below the crowns */
    rb_run_close(&r);
    rb_error e;
    assert_int_equal(open_scenario("", "  speed_kmh: 30\n  crg: ../roads/none.crg\n", &r, &e), -1);
    char b[900];
    rb_error_str(&e, b, sizeof b);
    printf("refused: %s\n", b);
    assert_non_null(strstr(b, "none.crg"));
    rb_odr_free(bare);
}

/* A friction map (docs/roads.md "Friction"): mu 0.3 over road 1 from x = 20 to 100 m, written
 * to path. nan_cell: one grid value NaN (the lane's friction there). */
static void write_friction_map(const char *path, double mu, int nan_cell)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "$CT\nfriction map for test_road_scenario\n$\n$ROAD_CRG\n"
               "REFERENCE_LINE_START_U = 0\nREFERENCE_LINE_END_U = 80\n"
               "REFERENCE_LINE_INCREMENT = 10\nREFERENCE_LINE_START_X = 20\n"
               "REFERENCE_LINE_START_Y = 0\nREFERENCE_LINE_START_PHI = 0\n$\n"
               "$ROAD_CRG_MODS\nGRID_NAN_MODE = 0\n$\n$KD_DEFINITION\n#:LDFI\n"
               "D:long section at v = -5,m\nD:long section at v = 0,m\n"
               "D:long section at v = 5,m\n$\n"
               "$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$\n");
    for (int i = 0; i < 9; i++) {
        for (int j = 0; j < 3; j++) {
            if (nan_cell && i == 4 && j == 0)
                fprintf(f, "%20s", "*missing*");
            else
                fprintf(f, "%20.13e", mu);
        }
        fputc('\n', f);
    }
    fclose(f);
}

/* Full brake from 60 km/h for 1 s on lane -1 of road 1 (s = 30 m on), with and without a friction
 * map of mu_map there: the mean deceleration. The paper's full brake demand locks the wheels
 * (issue 15's brief: 39 m from 90 km/h), so the deceleration is the sliding friction's, which the
 * map scales: the ratio of the two runs is the map's mu (within 15 %: the tire's sliding
 * coefficient falls a little with speed, and the 0.3 s before the lock). */
static double brake_decel(const char *map)
{
    char extra[900] = "";
    if (map) snprintf(extra, sizeof extra, "  friction_map: %s\n", map);
    rb_run r;
    open_ok("  start: {road: \"1\", s: 30, lane: -1, speed_kmh: 60}\n", extra, &r);
    rb_car_out o;
    rb_rhs(r.m, r.d, r.d->t, r.d->y, r.d->ydot);
    rb_car_outputs(r.m, &r.car, r.d, &o);
    double v0 = o.speed;
    const int n = (int)(1.0 / r.m->integ.dt);
    for (int k = 0; k < n; k++)
        rbt_run_tick(&r, 0.0, 0.0, 1.0);
    rb_rhs(r.m, r.d, r.d->t, r.d->y, r.d->ydot);
    rb_car_outputs(r.m, &r.car, r.d, &o);
    double a = (v0 - o.speed) / 1.0;
    printf("full brake from %.2f m/s %s: %.2f m/s after 1 s, %.3f m/s^2 (%.3f g), x %.2f m\n", v0,
           map ? "on the friction map" : "on the lane's friction", o.speed, a, a / 9.81, o.pos[0]);
    assert_true(o.pos[0] > 30 && o.pos[0] < 100); /* inside the map all along */
    rb_run_close(&r);
    return a;
}

static void test_friction_map(void **st)
{
    (void)st;
    char map[] = "/tmp/rb_friction_map_XXXXXX";
    int fd = mkstemp(map);
    assert_true(fd >= 0);
    close(fd);
    write_friction_map(map, 0.3, 0);
    double a1 = brake_decel(NULL), a3 = brake_decel(map);
    printf("deceleration ratio %.3f (the map's mu 0.3)\n", a3 / a1);
    assert_true(a1 > 6.0);
    assert_true(fabs(a3 / a1 - 0.3) < 0.045);
    /* a value outside [0, 10] is refused, naming the map, the row and the column */
    write_friction_map(map, -0.5, 0);
    rb_run r;
    rb_error e;
    char extra[900];
    snprintf(extra, sizeof extra, "  friction_map: %s\n", map);
    assert_int_equal(open_scenario("  speed_kmh: 30\n", extra, &r, &e), -1);
    char b[900];
    rb_error_str(&e, b, sizeof b);
    printf("refused: %s\n", b);
    assert_non_null(strstr(b, map));
    assert_non_null(strstr(b, "row 1 (u = 0 m), column 1 (v = -5 m)"));
    unlink(map);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lane_state_analytic), cmocka_unit_test(test_start_errors),
        cmocka_unit_test(test_start_lane_right),    cmocka_unit_test(test_start_lane_left),
        cmocka_unit_test(test_scenario_crg),        cmocka_unit_test(test_friction_map),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
