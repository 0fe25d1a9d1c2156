/* test_odr.c: the road library (server/road, docs/roads.md): OpenDRIVE geometry against
 * analytic results, the inverse (world -> road -> world) on the example roads, lanes at their
 * boundaries, links across roads and junctions, malformed files refused at file:line, the
 * OpenCRG grid, its interpolation, NaN and border handling, and the paper's bumps as CRG against
 * the engine's analytic bumps. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <limits.h>

#include "rb_math.h"
#include "rb_road.h"
#include "rb_test_util.h"
#include "rb_tire.h"
#include "rb_car_road.h"
#include "rb_handling.h"

static rb_odr *load(const char *rel)
{
    rb_error e;
    rb_odr *n = rb_odr_load(rbt_path(rel), &e);
    if (!n) {
        char b[900];
        fail_msg("%s", rb_error_str(&e, b, sizeof b));
    }
    return n;
}

/* ---- Fresnel integrals ----------------------------------------------------------------------- */

/* Simpson quadrature of cos / sin(pi t^2 / 2) on [0, x] */
static void fresnel_quad(double x, double *C, double *S)
{
    int n = 200000;
    double h = x / n, c = 0, s = 0;
    for (int i = 0; i <= n; i++) {
        double t = i * h, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
        c += w * cos(M_PI * t * t / 2);
        s += w * sin(M_PI * t * t / 2);
    }
    *C = c * h / 3;
    *S = s * h / 3;
}

static void test_fresnel(void **st)
{
    (void)st;
    double C, S;
    /* Abramowitz & Stegun table 7.7: C(1) = 0.77989340, S(1) = 0.43825915 */
    rb_fresnel(1.0, &C, &S);
    assert_near(C, 0.7798934003768228, 1e-14);
    assert_near(S, 0.4382591473903548, 1e-14);
    const double xs[] = {0.01, 0.3, 0.9, 1.49, 1.5, 1.51, 2.2, 3.7, 6.1, -2.5};
    for (size_t i = 0; i < sizeof xs / sizeof xs[0]; i++) {
        double qc, qs;
        fresnel_quad(xs[i], &qc, &qs);
        rb_fresnel(xs[i], &C, &S);
        assert_near(C, qc, 1e-12);
        assert_near(S, qs, 1e-12);
    }
    /* both sides of the switch from the series to the continued fraction agree */
    double C0, S0;
    rb_fresnel(1.5 - 1e-12, &C0, &S0);
    rb_fresnel(1.5 + 1e-12, &C, &S);
    assert_near(C, C0, 1e-11);
    assert_near(S, S0, 1e-11);
    rb_fresnel(1e6, &C, &S);
    assert_near(C, 0.5, 1e-6);
    assert_near(S, 0.5, 1e-6);
}

/* ---- geometry ---------------------------------------------------------------------------- */

static void at(const rb_odr *n, const char *road, double s, double t, rb_odr_point *p)
{
    int r = rb_odr_find(n, road);
    assert_true(r >= 0);
    assert_int_equal(rb_odr_st_to_world(n, r, s, t, p), 0);
}

/* each geometry's end (computed by the reader: Fresnel, arcs, paramPoly3) meets the next one's
 * start (integrated numerically by tools/make_roads.py, written in the file) */
static void test_geometry_joins(void **st)
{
    (void)st;
    rb_odr *n = load("config/roads/country_road.xodr");
    const double j1[] = {100, 150, 250, 300}, j2[] = {40, 140, 180};
    for (int k = 0; k < 4; k++) {
        rb_odr_point a, b;
        at(n, "1", j1[k] - 1e-9, 0, &a);
        at(n, "1", j1[k], 0, &b);
        assert_near(a.x, b.x, 1e-6);
        assert_near(a.y, b.y, 1e-6);
        assert_near(a.heading, b.heading, 1e-9);
    }
    for (int k = 0; k < 3; k++) {
        rb_odr_point a, b;
        at(n, "2", j2[k] - 1e-9, 0, &a);
        at(n, "2", j2[k], 0, &b);
        assert_near(a.x, b.x, 1e-6);
        assert_near(a.y, b.y, 1e-6);
        assert_near(a.heading, b.heading, 1e-9);
    }
    /* and the end of road 1 is the start of road 2 (its successor) */
    rb_odr_point a, b;
    at(n, "1", rb_odr_length(n, rb_odr_find(n, "1")), 0, &a);
    at(n, "2", 0, 0, &b);
    assert_near(a.x, b.x, 1e-6);
    assert_near(a.y, b.y, 1e-6);
    assert_near(a.z, b.z, 1e-9);
    rb_odr_free(n);
}

/* an arc of curvature 1/20 from (50, 0), heading 0: every point 20 m from (50, 20) */
static void test_arc_radius(void **st)
{
    (void)st;
    rb_odr *n = load("config/roads/junction_t.xodr");
    int r = rb_odr_find(n, "11");
    double L = rb_odr_length(n, r);
    assert_near(L, 10 * M_PI, 1e-9);
    for (int k = 0; k <= 20; k++) {
        double s = L * k / 20;
        rb_odr_point p;
        rb_odr_st_to_world(n, r, s, 0, &p);
        assert_near(hypot(p.x - 50, p.y - 20), 20.0, 1e-9);
        assert_near(p.heading, s / 20, 1e-12);
        /* t = 2 (left, towards the centre): radius 18 */
        rb_odr_st_to_world(n, r, s, 2, &p);
        assert_near(hypot(p.x - 50, p.y - 20), 18.0, 1e-9);
    }
    rb_odr_free(n);
}

/* the clothoid's curvature (heading change, and the circle through three points) is linear in s */
static void test_clothoid_curvature(void **st)
{
    (void)st;
    rb_odr *n = load("config/roads/country_road.xodr");
    for (int k = 1; k < 10; k++) {
        double s = 100 + 5.0 * k, h = 0.01, want = 0.005 * (s - 100) / 50;
        rb_odr_point a, b, c;
        at(n, "1", s - h, 0, &a);
        at(n, "1", s, 0, &b);
        at(n, "1", s + h, 0, &c);
        assert_near((c.heading - a.heading) / (2 * h), want, 1e-9);
        /* Menger curvature of the three points: 4 area / (|ab| |bc| |ca|) */
        double ar = 0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y));
        double k3 = 4 * ar /
                    (hypot(b.x - a.x, b.y - a.y) * hypot(c.x - b.x, c.y - b.y) *
                     hypot(c.x - a.x, c.y - a.y));
        assert_near(k3, want, 1e-6);
    }
    /* the right-hand spiral of road 2: 0 -> -1/150 over 40 m */
    for (int k = 1; k < 8; k++) {
        double s = 5.0 * k, h = 0.01;
        rb_odr_point a, c;
        at(n, "2", s - h, 0, &a);
        at(n, "2", s + h, 0, &c);
        assert_near((c.heading - a.heading) / (2 * h), -s / 40 / 150, 1e-9);
    }
    rb_odr_free(n);
}

/* the paramPoly3 S-bend (normalized: u = 100 p, v = 4 (3 p^2 - 2 p^3)): every point on the
 * polynomial, and s its arc length */
static void test_parampoly3(void **st)
{
    (void)st;
    rb_odr *n = load("config/roads/country_road.xodr");
    rb_odr_point o, p, q;
    at(n, "2", 180, 0, &o);
    double ch = cos(o.heading), sh = sin(o.heading), arc = 0;
    q = o;
    for (int k = 1; k <= 200; k++) {
        double s = 180 + 0.5 * k;
        if (s > 280) break;
        at(n, "2", s, 0, &p);
        double lu = (p.x - o.x) * ch + (p.y - o.y) * sh, lv = -(p.x - o.x) * sh + (p.y - o.y) * ch;
        double pp = lu / 100;
        if (pp <= 1) {
            assert_near(lv, 4 * (3 * pp * pp - 2 * pp * pp * pp), 1e-9);
            double dv = 4 * (6 * pp - 6 * pp * pp) / 100; /* dv/du */
            assert_near(p.heading - o.heading, atan(dv), 1e-9);
        }
        arc += hypot(p.x - q.x, p.y - q.y);
        q = p;
    }
    /* chords of 0.5 m fall short of the arc by ~ L k^2 h^2 / 24: far below 1 mm here */
    rb_odr_point e;
    int r2 = rb_odr_find(n, "2");
    double Lpp = rb_odr_length(n, r2) - 120 - 180;
    at(n, "2", 180 + Lpp, 0, &e);
    assert_near(e.x - o.x, 100 * ch - 4 * sh, 1e-9);
    assert_near(arc, 100.0 < Lpp ? 100.0 : Lpp, 1.0); /* sanity: 100 m of road sampled */
    assert_true(Lpp > 100.0 && Lpp < 100.3);
    rb_odr_free(n);
}

/* superelevation and grade in the normal: n . T = -dz/ds, n . L = -dz/dt (per unit n_z), and the
 * normal agrees with the gradient of the surface heights that the inverse finds */
static void test_superelevation_normal(void **st)
{
    (void)st;
    rb_odr *n = load("config/roads/country_road.xodr");
    rb_odr_point p;
    at(n, "1", 200, 0, &p); /* on the arc: roll -0.05 rad, grade 2 * 2.5e-4 * 50 = 0.025 */
    double T[2] = {cos(p.heading), sin(p.heading)}, L[2] = {-T[1], T[0]};
    double nt = p.n[0] * T[0] + p.n[1] * T[1], nl = p.n[0] * L[0] + p.n[1] * L[1];
    assert_near(nt / p.n[2], -0.025, 1e-12);
    assert_near(nl / p.n[2], tan(0.05), 1e-12); /* left side low: the normal leans left */
    assert_near(p.n[0] * p.n[0] + p.n[1] * p.n[1] + p.n[2] * p.n[2], 1.0, 1e-12);
    /* flat and level on road 1 at s = 50: n = (0, 0, 1) */
    at(n, "1", 50, 1, &p);
    assert_near(p.n[2], 1.0, 1e-15);
    /* road 2 at s = 90 (bank 0.06 rad, right curve, on the grade transition), t = 3 */
    const double ss[] = {90, 120, 20, 250}, ts[] = {3, -2, 1.5, -3.9};
    for (int k = 0; k < 4; k++) {
        at(n, "2", ss[k], ts[k], &p);
        rb_odr_hint h = {-1, -1};
        double z[5], nn[3], f, d = 1e-4;
        const double dx[5] = {0, d, -d, 0, 0}, dy[5] = {0, 0, 0, d, -d};
        for (int q = 0; q < 5; q++)
            assert_int_equal(rb_odr_query(n, p.x + dx[q], p.y + dy[q], &h, &z[q], nn, &f), 0);
        assert_near(z[0], p.z, 1e-9);
        double gx = (z[1] - z[2]) / (2 * d), gy = (z[3] - z[4]) / (2 * d);
        double m = sqrt(gx * gx + gy * gy + 1);
        assert_near(p.n[0], -gx / m, 1e-6);
        assert_near(p.n[1], -gy / m, 1e-6);
        assert_near(p.n[2], 1 / m, 1e-6);
    }
    rb_odr_free(n);
}

/* ---- the inverse ------------------------------------------------------------------------------
 */

static void round_trip(const char *rel, int npts, int same_road)
{
    rb_odr *n = load(rel);
    srand(7);
    rb_odr_hint hint = {-1, -1};
    double worst = 0, worst_st = 0;
    int done = 0;
    for (int i = 0; i < npts; i++) {
        int r = rand() % rb_odr_count(n);
        double len = rb_odr_length(n, r);
        double s = len * (rand() / (double)RAND_MAX);
        double L[16], R[16];
        int nr, nl = rb_odr_lane_edges(n, r, s, L, R, 16, &nr);
        double tl = nl ? L[nl - 1] : 0, tr = nr ? R[nr - 1] : 0;
        double t = tr + (tl - tr) * (rand() / (double)RAND_MAX);
        rb_odr_point a, b, c;
        rb_odr_st_to_world(n, r, s, t, &a);
        rb_odr_hint *hp = (i % 2) ? &hint : NULL; /* half with a hint, half without */
        if (rb_odr_world_to_st(n, a.x, a.y, hp, &b) != 0)
            fail_msg("%s: (%g, %g) from road %s s %g t %g found on no road", rel, a.x, a.y,
                     rb_odr_id(n, r), s, t);
        rb_odr_st_to_world(n, b.road, b.s, b.t, &c);
        double d =
            sqrt((c.x - a.x) * (c.x - a.x) + (c.y - a.y) * (c.y - a.y) + (c.z - a.z) * (c.z - a.z));
        if (d > worst) worst = d;
        if (same_road && b.road == r) {
            double e = fmax(fabs(b.s - s), fabs(b.t - t));
            if (e > worst_st) worst_st = e;
            assert_int_equal(b.lane, a.lane);
        }
        assert_near(b.z, a.z, 1e-3);
        done++;
    }
    printf("%s: %d points, worst world -> (s, t) -> world %.3g m, worst (s, t) %.3g m\n", rel, done,
           worst, worst_st);
    assert_true(worst < 1e-3);
    if (same_road) assert_true(worst_st < 1e-3);
    rb_odr_free(n);
}

static void test_round_trip(void **st)
{
    (void)st;
    round_trip("config/roads/country_road.xodr", 4000, 1);
    round_trip("config/roads/iso3888_2.xodr", 1000, 1);
    round_trip("config/roads/junction_t.xodr", 2000, 0); /* roads overlap in the junction */
    round_trip("config/roads/paper_bumps.xodr", 1000, 1);
}

/* the hint follows a tire along the road: its answers equal those without a hint */
static void test_hint_walk(void **st)
{
    (void)st;
    rb_odr *n = load("config/roads/country_road.xodr");
    rb_odr_hint h = {-1, -1};
    for (double s = 0; s < 800; s += 0.37) {
        int r = s < 400 ? 0 : 1;
        double ls = s < 400 ? s : s - 400;
        rb_odr_point a, b, c;
        rb_odr_st_to_world(n, r, ls, -1.75, &a);
        assert_int_equal(rb_odr_world_to_st(n, a.x, a.y, &h, &b), 0);
        assert_int_equal(rb_odr_world_to_st(n, a.x, a.y, NULL, &c), 0);
        assert_near(b.z, c.z, 1e-9);
        assert_int_equal(b.lane, -1);
        assert_near(hypot(b.x - a.x, b.y - a.y), 0, 1e-6);
    }
    /* off every road: no answer, and the tire's query gives the plane */
    double z, nn[3], f;
    assert_int_equal(rb_odr_query(n, 5000, 5000, &h, &z, nn, &f), -1);
    assert_near(nn[2], 1, 0);
    rb_odr_free(n);
}

/* ---- lanes ------------------------------------------------------------------------------------
 */

/* the ISO 3888-2 gates (config/tracks/iso3888_2.yaml): entry 2.01 m wide on y = 0, side 2.60 m on
 * y = 3.305, exit 2.33 m on y = 0.16: their edges are lane boundaries of iso3888_2.xodr */
static void test_lanes_at_boundaries(void **st)
{
    (void)st;
    rb_odr *n = load("config/roads/iso3888_2.xodr");
    const double eps = 1e-6;
    struct {
        double x, lo, hi;
    } gate[] = {{6.0, -1.005, 1.005},
                {31.0, 3.305 - 1.30, 3.305 + 1.30},
                {55.0, 0.16 - 1.165, 0.16 + 1.165}};
    for (int g = 0; g < 3; g++) {
        rb_odr_point p;
        rb_odr_hint h = {-1, -1};
        /* just inside both edges: a driving lane; just outside: not */
        assert_int_equal(rb_odr_world_to_st(n, gate[g].x, gate[g].lo + eps, &h, &p), 0);
        assert_int_equal(p.lane_type, RB_LANE_DRIVING);
        assert_int_equal(rb_odr_world_to_st(n, gate[g].x, gate[g].hi - eps, &h, &p), 0);
        assert_int_equal(p.lane_type, RB_LANE_DRIVING);
        int in_hi = p.lane;
        assert_int_equal(rb_odr_world_to_st(n, gate[g].x, gate[g].hi + eps, &h, &p), 0);
        assert_true(p.lane_type != RB_LANE_DRIVING);
        assert_true(p.lane != in_hi);
        assert_int_equal(rb_odr_world_to_st(n, gate[g].x, gate[g].lo - eps, &h, &p), 0);
        assert_true(p.lane_type != RB_LANE_DRIVING);
    }
    /* the entry gate by ids: 1 | -1 on the reference line, 2 and -2 (cones) outside */
    rb_odr_point p;
    at(n, "iso3888_2", 36, 1.005 - eps, &p);
    assert_int_equal(p.lane, 1);
    at(n, "iso3888_2", 36, 1.005 + eps, &p);
    assert_int_equal(p.lane, 2);
    at(n, "iso3888_2", 36, -1.005 + eps, &p);
    assert_int_equal(p.lane, -1);
    at(n, "iso3888_2", 36, -1.005 - eps, &p);
    assert_int_equal(p.lane, -2);
    /* exactly on a boundary: the lane on its left (docs/roads.md "Conventions") */
    at(n, "iso3888_2", 36, 1.005, &p);
    assert_int_equal(p.lane, 2);
    at(n, "iso3888_2", 36, -1.005, &p);
    assert_int_equal(p.lane, -1);
    at(n, "iso3888_2", 36, 0.0, &p);
    assert_int_equal(p.lane, 1);
    at(n, "iso3888_2", 36, -3.005 - eps, &p);
    assert_int_equal(p.lane, 0);
    assert_int_equal(p.lane_type, RB_LANE_NONE);
    rb_odr_free(n);
    /* the country road: lane -1 widens from 3.5 to 4.0 m after road 2's s = 280 (cubic) */
    n = load("config/roads/country_road.xodr");
    int r2 = rb_odr_find(n, "2");
    double L[8], R[8];
    int nr;
    rb_odr_lane_edges(n, r2, 280 + 60, L, R, 8, &nr);
    assert_int_equal(nr, 2);
    assert_near(R[0], -(3.5 + 0.5 * (3 * 0.25 - 2 * 0.125)), 1e-9);
    assert_near(R[1], R[0] - 1.0, 1e-9);
    /* friction: shoulders 0.6, a wet patch of 0.5 on lane 1 of road 2 from s = 100 to 150 */
    at(n, "2", 120, 1.0, &p);
    assert_near(p.friction, 0.5, 0);
    at(n, "2", 160, 1.0, &p);
    assert_near(p.friction, 1.0, 0);
    at(n, "2", 120, -1.0, &p);
    assert_near(p.friction, 1.0, 0);
    at(n, "1", 20, -4.0, &p);
    assert_int_equal(p.lane, -2);
    assert_int_equal(p.lane_type, RB_LANE_SHOULDER);
    assert_near(p.friction, 0.6, 0);
    rb_odr_free(n);
}

/* ---- links ------------------------------------------------------------------------------------
 */

static void test_links(void **st)
{
    (void)st;
    rb_odr *n = load("config/roads/country_road.xodr");
    int c = -1;
    assert_int_equal(rb_odr_next(n, rb_odr_find(n, "1"), +1, &c), rb_odr_find(n, "2"));
    assert_int_equal(c, 0);
    assert_int_equal(rb_odr_next(n, rb_odr_find(n, "2"), -1, &c), rb_odr_find(n, "1"));
    assert_int_equal(c, 1);
    assert_int_equal(rb_odr_next(n, rb_odr_find(n, "2"), +1, &c), -1);
    rb_odr_free(n);
    n = load("config/roads/junction_t.xodr");
    /* 10 -> (junction 100) -> 11 -> 12: followed to the end, each join continuous */
    int r = rb_odr_find(n, "10"), path[4], np = 0;
    int contact = 1;
    while (r >= 0 && np < 4) {
        path[np++] = r;
        int nc;
        int nx = rb_odr_next(n, r, contact ? +1 : -1, &nc);
        if (nx >= 0) {
            rb_odr_point a, b;
            rb_odr_st_to_world(n, r, contact ? rb_odr_length(n, r) : 0, 0, &a);
            rb_odr_st_to_world(n, nx, nc ? rb_odr_length(n, nx) : 0, 0, &b);
            assert_near(hypot(a.x - b.x, a.y - b.y), 0, 1e-6);
        }
        contact = nc == 0; /* entered at its start: leave at its end */
        r = nx;
    }
    assert_int_equal(np, 3);
    assert_string_equal(rb_odr_id(n, path[1]), "11");
    assert_string_equal(rb_odr_id(n, path[2]), "12");
    /* in the junction both connecting roads hold (52, 0.5): the nearer reference line wins */
    rb_odr_point p;
    assert_int_equal(rb_odr_world_to_st(n, 52, -0.5, NULL, &p), 0);
    assert_string_equal(rb_odr_id(n, p.road), "13");
    assert_int_equal(rb_odr_world_to_st(n, 64, 6, NULL, &p), 0);
    assert_string_equal(rb_odr_id(n, p.road), "11");
    /* no <material> in this file: friction 1.0 (docs/vehicle.md, Roads R1) */
    assert_near(p.friction, 1.0, 0);
    /* beyond the outermost lane edge (3.5 m): answered up to 5 m further (lane 0), not beyond
     * (Roads R2) */
    assert_int_equal(rb_odr_world_to_st(n, 20, 3.5 + 4.9, NULL, &p), 0);
    assert_int_equal(p.lane, 0);
    assert_int_equal(rb_odr_world_to_st(n, 20, 3.5 + 5.1, NULL, &p), -1);
    rb_odr_free(n);
}

/* ---- malformed files --------------------------------------------------------------------------
 */

static void expect_odr_error(const char *xml, int line, const char *what)
{
    rb_error e;
    memset(&e, 0, sizeof e);
    rb_odr *n = rb_odr_load_mem(xml, strlen(xml), "bad.xodr", &e);
    char b[900];
    rb_error_str(&e, b, sizeof b);
    if (n || e.line != line || !strstr(e.msg, what) || strcmp(e.file, "bad.xodr"))
        fail_msg("expected bad.xodr:%d: ...%s..., got %s (%s)", line, what, n ? "a network" : b, b);
}

#define HDR "<OpenDRIVE>\n<header revMajor=\"1\" revMinor=\"6\"/>\n"
#define GEO                                                                                        \
    "<planView><geometry s=\"0\" x=\"0\" y=\"0\" hdg=\"0\" "                                       \
    "length=\"10\"><line/></geometry></planView>\n"

static void test_malformed_xodr(void **st)
{
    (void)st;
    expect_odr_error(HDR "<road id=\"1\" length=\"10\">\n" GEO "</roda></OpenDRIVE>\n", 5, "XML");
    expect_odr_error(HDR "<road id=\"1\">\n" GEO "</road></OpenDRIVE>\n", 3, "'length'");
    expect_odr_error(
        HDR "<road id=\"1\" length=\"10\">\n<planView>\n<geometry s=\"0\" x=\"abc\" "
            "y=\"0\" hdg=\"0\" length=\"10\"><line/></geometry></planView>\n</road></OpenDRIVE>\n",
        5, "x=\"abc\"");
    expect_odr_error(
        HDR
        "<road id=\"1\" length=\"10\">\n<planView>\n<geometry s=\"0\" x=\"0\" "
        "y=\"0\" hdg=\"0\" length=\"10\">\n<circle/></geometry></planView>\n</road></OpenDRIVE>\n",
        6, "unknown shape");
    expect_odr_error("<road/>\n", 1, "not <OpenDRIVE>");
    expect_odr_error(
        HDR
        "<road id=\"1\" length=\"10\">\n" GEO
        "<link><successor elementType=\"road\" elementId=\"9\" contactPoint=\"start\"/></link>\n"
        "</road></OpenDRIVE>\n",
        1, "road '9'");
    expect_odr_error(HDR "<road id=\"1\" length=\"10\">\n" GEO
                         "<lanes><laneSection s=\"0\"><right>\n<lane id=\"-1\" type=\"driving\"/>\n"
                         "</right></laneSection></lanes></road></OpenDRIVE>\n",
                     6, "has no <width>");
    expect_odr_error(HDR "<road id=\"1\" length=\"10\">\n" GEO
                         "<surface>\n<CRG file=\"/nonexistent.crg\" mode=\"attached\"/></surface>\n"
                         "</road></OpenDRIVE>\n",
                     6, "/nonexistent.crg");
    expect_odr_error("<OpenDRIVE>\n<header revMajor=\"2\" revMinor=\"0\"/>\n</OpenDRIVE>\n", 2,
                     "2.0 is not read");
}

/* ---- OpenCRG ----------------------------------------------------------------------------------
 */

/* a 5 x 4 grid, u 0..4 (du 1), v = -1, 0, 0.5, 1.5 (uneven), z = 0.1 u + 0.01 v, NaN at three
 * places */
static const char *crg_text(const char *mods, char *buf, size_t n)
{
    snprintf(buf, n,
             "$CT\ntest grid\n$\n$ROAD_CRG\nREFERENCE_LINE_START_U = 0.0\n"
             "REFERENCE_LINE_END_U = 4.0\nREFERENCE_LINE_INCREMENT = 1.0 ! one metre\n$\n%s"
             "$KD_DEFINITION\n#:LRFI\nU:reference line u,m,0,1\n"
             "D:long section at v = -1.000,m\nD:long section at v = 0.000,m\n"
             "D:long section at v = 0.500,m\nD:long section at v = 1.500,m\n$\n"
             "* data\n"
             "$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$\n"
             " *missing* 0.0000000 0.0050000 0.0150000\n"
             " 0.0900000 0.1000000 0.1050000 *missing*\n"
             " 0.1900000 0.2000000 0.2050000 0.2150000\n"
             " 0.2900000 0.3000000 *missing* 0.3150000\n"
             " 0.3900000 0.4000000 0.4050000 0.4150000\n",
             mods);
    return buf;
}

static rb_crg *crg_mem(const char *mods)
{
    char buf[4096];
    rb_error e;
    crg_text(mods, buf, sizeof buf);
    rb_crg *c = rb_crg_load_mem(buf, strlen(buf), "t.crg", &e);
    if (!c) {
        char b[900];
        fail_msg("%s", rb_error_str(&e, b, sizeof b));
    }
    return c;
}

static void test_crg_grid(void **st)
{
    (void)st;
    rb_crg *c = crg_mem("");
    int nu, nv;
    double u0, u1, v0, v1;
    rb_crg_extent(c, &nu, &nv, &u0, &u1, &v0, &v1);
    assert_int_equal(nu, 5);
    assert_int_equal(nv, 4);
    assert_near(v0, -1, 0);
    assert_near(v1, 1.5, 0);
    /* NaN, default grid NaN mode 2 (keep last): leading NaN takes the first valid value of its
     * row, an inner or trailing one the last valid value before it */
    assert_near(rb_crg_grid(c, 0, 0), 0.0, 1e-12);
    assert_near(rb_crg_grid(c, 1, 3), 0.105, 1e-12);
    assert_near(rb_crg_grid(c, 3, 2), 0.30, 1e-12);
    assert_near(rb_crg_grid(c, 2, 1), 0.20, 1e-12);
    /* both interpolations pass through the grid values */
    for (int mode = 0; mode < 2; mode++) {
        rb_crg_set_interp(c, mode ? RB_CRG_SMOOTH : RB_CRG_BILINEAR);
        const double vs[4] = {-1, 0, 0.5, 1.5};
        for (int i = 0; i < 5; i++)
            for (int j = 0; j < 4; j++)
                assert_near(rb_crg_z_uv(c, i, vs[j], NULL, NULL), rb_crg_grid(c, i, j), 1e-12);
    }
    /* bilinear between nodes: the mean of the four corners at the middle, slopes of the cell */
    rb_crg_set_interp(c, RB_CRG_BILINEAR);
    double du, dv;
    double z = rb_crg_z_uv(c, 2.5, 0.25, &du, &dv);
    assert_near(z, 0.25 * (0.20 + 0.205 + 0.30 + 0.30), 1e-12);
    assert_near(du, 0.5 * ((0.30 - 0.20) + (0.30 - 0.205)), 1e-12);
    /* Catmull-Rom reproduces a linear field exactly: in rows 2..4 away from the NaN, along u */
    rb_crg_set_interp(c, RB_CRG_SMOOTH);
    assert_near(rb_crg_z_uv(c, 2.5, -1, &du, NULL), 0.24, 1e-12);
    assert_near(du, 0.1, 1e-12);
    /* border mode 2 (default): the edge value beyond the grid */
    assert_near(rb_crg_z_uv(c, 9, 1.5, NULL, NULL), 0.415, 1e-12);
    assert_near(rb_crg_z_uv(c, 4, 7, NULL, NULL), 0.415, 1e-12);
    rb_crg_free(c);
    /* GRID_NAN_MODE 1: zero (+ GRID_NAN_OFFSET); BORDER_MODE 1: zero outside */
    c = crg_mem("$ROAD_CRG_MODS\nGRID_NAN_MODE = 1\nGRID_NAN_OFFSET = 0.002\n$\n"
                "$ROAD_CRG_OPTS\nBORDER_MODE_U = 1\nBORDER_MODE_V = 0\n$\n");
    assert_near(rb_crg_grid(c, 1, 3), 0.002, 1e-12);
    assert_near(rb_crg_grid(c, 3, 2), 0.002, 1e-12);
    assert_near(rb_crg_z_uv(c, 9, 0, NULL, NULL), 0.0, 0);
    assert_true(isnan(rb_crg_z_uv(c, 2, 7, NULL, NULL))); /* mode 0: no value */
    rb_crg_free(c);
    /* GRID_NAN_MODE 0: the NaN stays, the cells that touch it have no value */
    c = crg_mem("$ROAD_CRG_MODS\nGRID_NAN_MODE = 0\n$\n");
    assert_true(isnan(rb_crg_grid(c, 3, 2)));
    assert_true(isnan(rb_crg_z_uv(c, 3.2, 0.7, NULL, NULL)));
    assert_false(isnan(rb_crg_z_uv(c, 2.2, -0.5, NULL, NULL)));
    rb_crg_free(c);
}

static void expect_crg_error(const char *text, int line, const char *what)
{
    rb_error e;
    memset(&e, 0, sizeof e);
    rb_crg *c = rb_crg_load_mem(text, strlen(text), "bad.crg", &e);
    char b[900];
    rb_error_str(&e, b, sizeof b);
    if (c || e.line != line || !strstr(e.msg, what))
        fail_msg("expected bad.crg:%d: ...%s..., got %s", line, what, c ? "a surface" : b);
}

static void test_malformed_crg(void **st)
{
    (void)st;
    char buf[4096];
    crg_text("", buf, sizeof buf);
    /* a letter in the data (line 20: the third data row) */
    char *bad = strdup(buf);
    char *row = strstr(bad, " 0.1900000");
    row[3] = 'x';
    expect_crg_error(bad, 21, "not a number");
    free(bad);
    /* a short record */
    bad = strdup(buf);
    row = strstr(bad, " 0.2900000 0.3000000 *missing* 0.3150000");
    memcpy(row + 20, "\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n\n", 20);
    expect_crg_error(bad, 22, "short data record");
    free(bad);
    expect_crg_error("$ROAD_CRG\nREFERENCE_LINE_INCREMENT = 1\n$\n$KD_DEFINITION\n#:KXBI\n", 5,
                     "unknown data format");
    expect_crg_error("$ROAD_CRG\nREFERENCE_LINE_INCREMENT = 1\n$\n$KD_DEFINITION\n#:LRFI\n"
                     "D:long section at v = 0,m\nD:banking,m\n",
                     7, "banking");
    expect_crg_error("$ROAD_CRG\nREFERENCE_LINE_INCREMENT = abc\n", 2, "not a finite number");
    expect_crg_error("$ROAD_CRG\nREFERENCE_LINE_INCREMENT = 1\n$\n$KD_DEFINITION\n#:LRFI\n"
                     "D:long section at v = 0,m\n$\n",
                     7, "$$$$");
    /* END_U disagrees with the rows */
    bad = strdup(buf);
    row = strstr(bad, "END_U = 4.0");
    row[8] = '9';
    expect_crg_error(bad, 6, "5 data rows"); /* at END_U */
    free(bad);
}

/* The test grid of crg_text in a binary format, built here byte by byte (not by rb_crg_write):
 * the same header, then one big-endian IEEE 754 number per channel and record, NaN where the
 * ASCII text says *missing*. extra: bytes appended (negative: cut off). Returns the length. */
static const double crg_vals[5][4] = {{NAN, 0.0, 0.005, 0.015},
                                      {0.09, 0.1, 0.105, NAN},
                                      {0.19, 0.2, 0.205, 0.215},
                                      {0.29, 0.3, NAN, 0.315},
                                      {0.39, 0.4, 0.405, 0.415}};
static size_t crg_binary(char *buf, size_t cap, int dbl, int extra, int inf_at)
{
    char hdr[4096];
    crg_text("", hdr, sizeof hdr);
    char *fmt = strstr(hdr, "#:LRFI");
    memcpy(fmt + 2, dbl ? "KDBI" : "KRBI", 4);
    char *data = strstr(hdr, "$$$$");
    data = strchr(data, '\n') + 1;
    size_t n = (size_t)(data - hdr);
    memcpy(buf, hdr, n);
    int w = dbl ? 8 : 4;
    for (int i = 0; i < 5; i++)
        for (int j = 0; j < 4; j++) {
            double v = (i * 4 + j == inf_at) ? INFINITY : crg_vals[i][j];
            uint64_t bits;
            if (dbl) {
                memcpy(&bits, &v, 8);
            } else {
                float f = (float)v;
                uint32_t b;
                memcpy(&b, &f, 4);
                bits = b;
            }
            for (int k = 0; k < w; k++)
                buf[n++] = (char)(bits >> (8 * (w - 1 - k)));
        }
    assert_true(n + 16 < cap);
    if (extra > 0) {
        memset(buf + n, 0x55, (size_t)extra);
        n += (size_t)extra;
    } else {
        n -= (size_t)-extra;
    }
    return n;
}

/* line of the $$$$ line in crg_text (errors about the binary data point there) */
static int crg_data_line(void)
{
    char hdr[4096];
    crg_text("", hdr, sizeof hdr);
    int line = 1;
    for (const char *q = hdr; q < strstr(hdr, "$$$$"); q++)
        line += *q == '\n';
    return line;
}

/* The binary formats KRBI and KDBI give the grid of the ASCII text: KDBI bit for bit, KRBI to
 * single precision (|z| < 0.5 m: 3e-8 m), the NaN handled the same; bytes after the records
 * END_U implies are ignored (as the reference loader does); truncated data, an infinity and an
 * unknown format are refused at the $$$$ line / the format line. */
static void test_crg_binary(void **st)
{
    (void)st;
    rb_crg *a = crg_mem("");
    char buf[8192];
    rb_error e;
    for (int dbl = 0; dbl < 2; dbl++) {
        for (int extra = 0; extra <= 7; extra += 7) {
            size_t n = crg_binary(buf, sizeof buf, dbl, extra, -1);
            rb_crg *b = rb_crg_load_mem(buf, n, dbl ? "t.kdbi" : "t.krbi", &e);
            if (!b) {
                char m[900];
                fail_msg("%s", rb_error_str(&e, m, sizeof m));
            }
            int nu, nv;
            double u0, u1, v0, v1;
            rb_crg_extent(b, &nu, &nv, &u0, &u1, &v0, &v1);
            assert_int_equal(nu, 5);
            assert_int_equal(nv, 4);
            for (int i = 0; i < 5; i++)
                for (int j = 0; j < 4; j++) {
                    double za = rb_crg_grid(a, i, j), zb = rb_crg_grid(b, i, j);
                    if (dbl)
                        assert_true(memcmp(&za, &zb, sizeof za) == 0);
                    else
                        assert_near(zb, za, 3e-8);
                }
            rb_crg_free(b);
        }
    }
    rb_crg_free(a);
    int dl = crg_data_line();
    size_t n = crg_binary(buf, sizeof buf, 0, -3, -1);
    buf[n] = 0;
    rb_crg *b = rb_crg_load_mem(buf, n, "bad.crg", &e);
    assert_null(b);
    assert_int_equal(e.line, dl);
    assert_non_null(strstr(e.msg, "truncated"));
    n = crg_binary(buf, sizeof buf, 1, 0, 6); /* record 2, channel 3 */
    b = rb_crg_load_mem(buf, n, "bad.crg", &e);
    assert_null(b);
    assert_int_equal(e.line, dl);
    assert_non_null(strstr(e.msg, "infinite value in record 2, channel 3"));
}

/* rb_crg_write: the shipped cobbles patch through every format and back. KDBI reads back bit
 * for bit; LDFI (14 significant digits) within 1e-13 m; KRBI (single precision, |z| < 0.1 m)
 * within 1e-8 m; LRFI (10 characters: 7 decimals for |z| < 1 m) within 5e-8 m. The surface
 * between the nodes follows (bilinear and smooth), and the reference line is the same. */
static void test_crg_write(void **st)
{
    (void)st;
    rb_error e;
    rb_crg *a = rb_crg_load(rbt_path("config/roads/cobbles.crg"), &e);
    assert_non_null(a);
    int nu, nv;
    double u0, u1, v0, v1;
    rb_crg_extent(a, &nu, &nv, &u0, &u1, &v0, &v1);
    static const char *const fmts[] = {"KDBI", "LDFI", "KRBI", "LRFI"};
    const double tol[] = {0, 1e-13, 1e-8, 5e-8};
    char out[] = "/tmp/rb_crg_write_XXXXXX";
    int fd = mkstemp(out);
    assert_true(fd >= 0);
    close(fd);
    for (int f = 0; f < 4; f++) {
        assert_int_equal(rb_crg_write(a, out, fmts[f], &e), 0);
        rb_crg *b = rb_crg_load(out, &e);
        if (!b) {
            char m[900];
            fail_msg("%s: %s", fmts[f], rb_error_str(&e, m, sizeof m));
        }
        int nu2, nv2;
        double bu0, bu1, bv0, bv1;
        rb_crg_extent(b, &nu2, &nv2, &bu0, &bu1, &bv0, &bv1);
        assert_int_equal(nu2, nu);
        assert_int_equal(nv2, nv);
        assert_near(bu0, u0, 1e-12);
        assert_near(bu1, u1, 1e-9);
        assert_near(bv0, v0, 1e-12);
        assert_near(bv1, v1, 1e-12);
        double worst = 0;
        for (int i = 0; i < nu; i++)
            for (int j = 0; j < nv; j++) {
                double za = rb_crg_grid(a, i, j), zb = rb_crg_grid(b, i, j);
                if (f == 0) assert_true(memcmp(&za, &zb, sizeof za) == 0);
                worst = fmax(worst, fabs(za - zb));
            }
        printf("cobbles.crg through %s: worst grid difference %.3g m\n", fmts[f], worst);
        assert_true(worst <= tol[f]);
        for (int mode = 0; mode < 2; mode++) {
            rb_crg_set_interp(a, mode ? RB_CRG_SMOOTH : RB_CRG_BILINEAR);
            rb_crg_set_interp(b, mode ? RB_CRG_SMOOTH : RB_CRG_BILINEAR);
            for (int k = 0; k < 200; k++) {
                double u = u0 + (u1 - u0) * k / 199.0,
                       v = v0 + (v1 - v0) * ((k * 37) % 199) / 198.0;
                assert_near(rb_crg_z_uv(b, u, v, NULL, NULL), rb_crg_z_uv(a, u, v, NULL, NULL),
                            4 * tol[f] + 1e-15);
                double xa, ya, xb, yb;
                rb_crg_uv_to_xy(a, u, v, &xa, &ya);
                rb_crg_uv_to_xy(b, u, v, &xb, &yb);
                assert_near(xb, xa, 1e-9);
                assert_near(yb, ya, 1e-9);
            }
        }
        rb_crg_free(b);
    }
    assert_int_equal(rb_crg_write(a, out, "KXBI", &e), -1);
    assert_non_null(strstr(e.msg, "unknown OpenCRG data format"));
    assert_int_equal(rb_crg_write(a, "/nonexistent/dir/x.crg", "KDBI", &e), -1);
    assert_non_null(strstr(e.msg, "cannot write"));
    rb_crg_free(a);
    /* a curved reference line with its z: the phi and z channels written and read back */
    const char *curved =
        "$ROAD_CRG\nREFERENCE_LINE_START_U = 0\nREFERENCE_LINE_END_U = 3\n"
        "REFERENCE_LINE_INCREMENT = 1\nREFERENCE_LINE_START_X = 10\n"
        "REFERENCE_LINE_START_Y = -2\n$\n$KD_DEFINITION\n#:LDFI\n"
        "D:reference line phi,rad\nD:reference line z,m\n"
        "D:long section at v = -1,m\nD:long section at v = 1,m\n$\n"
        "$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$\n"
        "           *missing*                 0.0                0.01"
        "                0.02\n"
        "                 0.1                 0.1                0.03"
        "                0.04\n"
        "                 0.2                 0.2                0.05"
        "                0.06\n"
        "                 0.3                 0.3                0.07"
        "                0.08\n";
    a = rb_crg_load_mem(curved, strlen(curved), "curved.crg", &e);
    if (!a) {
        char m[900];
        fail_msg("%s", rb_error_str(&e, m, sizeof m));
    }
    assert_int_equal(rb_crg_write(a, out, "KDBI", &e), 0);
    rb_crg *b = rb_crg_load(out, &e);
    assert_non_null(b);
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 2; j++)
            assert_near(rb_crg_grid(b, i, j), rb_crg_grid(a, i, j), 0);
    assert_near(rb_crg_grid(b, 3, 1), 0.3 + 0.08, 1e-15); /* reference z + long section */
    for (double u = 0; u <= 3; u += 0.25) {
        double xa, ya, xb, yb;
        rb_crg_uv_to_xy(a, u, 0.5, &xa, &ya);
        rb_crg_uv_to_xy(b, u, 0.5, &xb, &yb);
        assert_near(xb, xa, 1e-12);
        assert_near(yb, ya, 1e-12);
    }
    double x3, y3;
    rb_crg_uv_to_xy(b, 3, 0, &x3, &y3); /* 10 + cos 0.1 + cos 0.2 + cos 0.3, -2 + sin ... */
    assert_near(x3, 10 + cos(0.1) + cos(0.2) + cos(0.3), 1e-12);
    assert_near(y3, -2 + sin(0.1) + sin(0.2) + sin(0.3), 1e-12);
    rb_crg_free(b);
    rb_crg_free(a);
    unlink(out);
}

/* rb_odr_set_friction_map: a straight OpenCRG grid of friction values in world coordinates
 * (x 20..100 m, y -5..5 m on the country road's road 1) replaces the lanes' friction inside it,
 * the lane's stays outside it and at a NaN value; a curved map is refused. */
static void test_friction_map_lib(void **st)
{
    (void)st;
    const char *text = "$ROAD_CRG\nREFERENCE_LINE_START_U = 0\nREFERENCE_LINE_END_U = 80\n"
                       "REFERENCE_LINE_INCREMENT = 40\nREFERENCE_LINE_START_X = 20\n"
                       "REFERENCE_LINE_START_Y = 0\n$\n$ROAD_CRG_MODS\nGRID_NAN_MODE = 0\n$\n"
                       "$KD_DEFINITION\n#:LDFI\nD:long section at v = -5,m\n"
                       "D:long section at v = 5,m\n$\n$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$\n"
                       "                 0.3                 0.5\n"
                       "                 0.3                 0.5\n"
                       "           *missing*                 0.5\n";
    rb_error e;
    rb_crg *map = rb_crg_load_mem(text, strlen(text), "mu.crg", &e);
    assert_non_null(map);
    rb_odr *n = load("config/roads/country_road.xodr");
    assert_int_equal(rb_odr_set_friction_map(n, map, "mu.crg", &e), 0);
    double z, nn[3], mu;
    rb_odr_hint h = {-1, -1};
    assert_int_equal(rb_odr_query(n, 30, -1.75, &h, &z, nn, &mu), 0);
    assert_near(mu, 0.3 + 0.2 * (3.25 / 10), 1e-12); /* bilinear across v */
    assert_int_equal(rb_odr_query(n, 50, -4.5, &h, &z, nn, &mu), 0);
    assert_near(mu, 0.31, 1e-12); /* road 1's shoulder edge: the map, not the shoulder's 0.6 */
    assert_int_equal(rb_odr_query(n, 10, -1.75, &h, &z, nn, &mu), 0);
    assert_near(mu, 1.0, 0); /* before the map: the lane's */
    assert_int_equal(rb_odr_query(n, 95, -4.0, &h, &z, nn, &mu), 0);
    assert_true(mu != 0.3 && mu > 0.5); /* the NaN cell's neighbourhood: the lane's friction */
    rb_odr_point p;
    assert_int_equal(rb_odr_st_to_world(n, 0, 50, 1.75, &p), 0);
    assert_near(p.friction, 0.3 + 0.2 * (6.75 / 10), 1e-12); /* points too (ROAD_STATE) */
    rb_odr_free(n);
    /* curved: refused */
    const char *curved = "$ROAD_CRG\nREFERENCE_LINE_START_U = 0\nREFERENCE_LINE_END_U = 1\n"
                         "REFERENCE_LINE_INCREMENT = 1\n$\n$KD_DEFINITION\n#:LDFI\n"
                         "D:reference line phi,rad\nD:long section at v = 0,m\n$\n$$$$\n"
                         "           *missing*                 0.5\n"
                         "                 0.1                 0.5\n";
    map = rb_crg_load_mem(curved, strlen(curved), "c.crg", &e);
    assert_non_null(map);
    n = load("config/roads/country_road.xodr");
    assert_int_equal(rb_odr_set_friction_map(n, map, "c.crg", &e), -1);
    assert_non_null(strstr(e.msg, "straight"));
    rb_odr_free(n);
}

/* the paper's bumps as CRG (config/roads/paper_bumps.crg, on paper_bumps.xodr) against the
 * engine's analytic bumps (rb_road_paper_bumps): the 1 - cos bumps within 0.3 mm where the
 * lateral factor is 0 or 1 (the grid's 0.025 m along u), the lateral 0.05 m ramps within 12 mm
 * (one grid cell across them) */
static void test_paper_bumps_crg(void **st)
{
    (void)st;
    rb_road eng;
    rb_road_init(&eng, 0.0);
    assert_int_equal(rb_road_paper_bumps(&eng), 0);
    rb_odr *n = load("config/roads/paper_bumps.xodr");
    rb_odr_hint h = {-1, -1};
    double worst_core = 0, worst_ramp = 0;
    srand(3);
    for (int i = 0; i < 20000; i++) {
        double x = 5 + 16 * (rand() / (double)RAND_MAX),
               y = -1.1 + 2.2 * (rand() / (double)RAND_MAX);
        double ze, z, nn[3], f;
        rb_road_height(&eng, x, y, &ze, NULL, NULL);
        assert_int_equal(rb_odr_query(n, x, y, &h, &z, nn, &f), 0);
        double d = fabs(fabs(y) - 0.70) - 0.3;
        double err = fabs(z - ze);
        if (d > 0 && d < 0.05)
            worst_ramp = fmax(worst_ramp, err);
        else
            worst_core = fmax(worst_core, err);
    }
    printf("paper bumps as CRG against the analytic bumps: %.3g m on the bumps, %.3g m on their "
           "lateral ramps\n",
           worst_core, worst_ramp);
    assert_true(worst_core < 3e-4);
    assert_true(worst_ramp < 1.2e-2);
    /* a crest: k = 0 at x = 7.24 under y = -0.70: 0.10 m */
    double z, nn[3], f;
    rb_odr_query(n, 7.24, -0.70, &h, &z, nn, &f);
    assert_near(z, 0.10, 2e-4);
    /* the slope on the flank enters the normal: dz/dx = pi h / L sin(2 pi s / L) at s = 0.25 */
    rb_odr_query(n, 6.99, -0.70, &h, &z, nn, &f);
    assert_near(-nn[0] / nn[2], M_PI * 0.10, 0.01);
    rb_road_free(&eng);
    rb_odr_free(n);
}

/* ---- the car on an OpenDRIVE road ------------------------------------------------------------ */

/* Holding 10 m/s up the 5 % grade of config/roads/grade5.xodr takes m g sin(theta) more tire
 * force along the road than on its level start, within 2 % (issue 16): the grade reaches the
 * tires through the engine's road query (rb_car_road.h), heights and normals from server/road. */
static void test_grade_drive_force(void **st)
{
    (void)st;
    rb_hdl_car car;
    rb_hdl_car_default(&car, rbt_path("config/vehicles/paper_car.yaml"), "ideal");
    rb_hdl_session s;
    rb_error err;
    if (rb_hdl_open(&s, &car, 10.0, &err)) {
        char b[900];
        fail_msg("%s", rb_error_str(&err, b, sizeof b));
    }
    rb_odr *n = load("config/roads/grade5.xodr");
    rb_car_road cr;
    rb_car_road_init(&cr, n);
    rb_run_use_road(&s.run, &cr);
    double flat = 0, grade = 0, z0 = s.out.pos[2], zg = 0, xg0 = 0, xg1 = 0;
    int nf = 0, ng = 0;
    double g = 9.81;
    for (int i = 0; i < 40000; i++) {
        assert_int_equal(rb_hdl_tick(&s, 0, 0, 0), 0);
        double x = s.out.pos[0], F = 0;
        for (int k = 0; k < 4; k++)
            F += s.out.tire_force[k][0];
        if (x > 15 && x < 55) {
            flat += F;
            nf++;
        } else if (x > 175 && x < 235) {
            if (!ng) xg0 = x;
            grade += F;
            ng++;
            xg1 = x;
            zg = s.out.pos[2];
        } else if (x >= 235) {
            break;
        }
    }
    assert_true(nf > 1000 && ng > 1000);
    flat /= nf;
    grade /= ng;
    double th = atan(0.05), want = s.mass * g * sin(th);
    printf("grade test: mass %.1f kg, level %.1f N, 5 %% grade %.1f N: difference %.1f N, "
           "m g sin(theta) %.1f N (%.2f %%); the chassis climbed %.2f m over %.1f m\n",
           s.mass, flat, grade, grade - flat, want, 100 * (grade - flat - want) / want, zg - z0,
           xg1 - xg0);
    assert_rel(grade - flat, want, 0.02);
    assert_true(fabs(s.out.vel_b[0] - 10.0) < 0.2); /* the speed held */
    assert_true(cr.queries > 0 && cr.off_road == 0);
    rb_hdl_close(&s);
    rb_odr_free(n);
}

/* a 30 m straight along x into a 300 m left arc of radius 60 m, banked by bank
 * rad (inner, left side low) after a 30 m ramp; lanes 6 m each side; the arc starts at (x0, y0)
 * (its centre 60 m to the left) */
static rb_odr *circle_road(double bank, double x0, double y0)
{
    static char xml[4096];
    double L = 300.0;
    snprintf(xml, sizeof xml,
             "<OpenDRIVE><header revMajor=\"1\" revMinor=\"7\"/>\n"
             "<road id=\"c\" length=\"%.6f\" junction=\"-1\"><planView>\n"
             "<geometry s=\"0\" x=\"%.6f\" y=\"%.6f\" hdg=\"0\" length=\"30\"><line/></geometry>\n"
             "<geometry s=\"30\" x=\"%.6f\" y=\"%.6f\" hdg=\"0\" length=\"%.6f\">"
             "<arc curvature=\"%.12f\"/></geometry></planView>\n"
             "<lateralProfile><superelevation s=\"0\" a=\"0\" b=\"0\" c=\"0\" d=\"0\"/>"
             "<superelevation s=\"30\" a=\"0\" b=\"%.12f\" c=\"0\" d=\"0\"/>"
             "<superelevation s=\"60\" a=\"%.12f\" b=\"0\" c=\"0\" d=\"0\"/></lateralProfile>\n"
             "<lanes><laneSection s=\"0\"><left><lane id=\"1\" type=\"driving\">"
             "<width sOffset=\"0\" a=\"6\" b=\"0\" c=\"0\" d=\"0\"/></lane></left>"
             "<right><lane id=\"-1\" type=\"driving\"><width sOffset=\"0\" a=\"6\" b=\"0\" "
             "c=\"0\" d=\"0\"/></lane></right></laneSection></lanes></road></OpenDRIVE>\n",
             30 + L, x0 - 30, y0, x0, y0, L, 1 / 60.0, -bank / 30, -bank);
    rb_error e;
    rb_odr *n = rb_odr_load_mem(xml, strlen(xml), "circle.xodr", &e);
    if (!n) {
        char b[900];
        fail_msg("%s", rb_error_str(&e, b, sizeof b));
    }
    return n;
}

/* mean steering-wheel angle on the 60 m circle at 15 m/s, the last 5 s of 15 */
static double circle_steer(double bank, double *err_out, double *ack)
{
    rb_hdl_car car;
    rb_hdl_car_default(&car, rbt_path("config/vehicles/paper_car.yaml"), "ideal");
    rb_hdl_session s;
    rb_error err;
    if (rb_hdl_open(&s, &car, 15.0, &err)) {
        char b[900];
        fail_msg("%s", rb_error_str(&err, b, sizeof b));
    }
    /* the arc starts under the car's CoM, tangent to its heading (+x) */
    rb_odr *n = circle_road(bank, s.sig.x, s.sig.y);
    rb_car_road cr;
    rb_car_road_init(&cr, n);
    rb_run_use_road(&s.run, &cr);
    rb_hdl_circle c = {.c = {s.sig.x, s.sig.y + 60}, .R = 60, .dir = 1};
    double dt = s.run.m->integ.dt, sum = 0, emax = 0;
    int ns = 0, nt = (int)(15.0 / dt);
    for (int i = 0; i < nt; i++) {
        double sw = rb_hdl_circle_steer(&s, &c, dt);
        assert_int_equal(rb_hdl_tick(&s, sw, 0, 0), 0);
        if (i * dt > 10.0) {
            sum += sw;
            ns++;
            emax = fmax(emax, fabs(rb_hdl_circle_error(&s, &c)));
        }
    }
    if (cr.off_road)
        fail_msg("bank %g: %ld of %ld road queries off the road (car at %.1f, %.1f)", bank,
                 cr.off_road, cr.queries, s.sig.x, s.sig.y);
    *err_out = emax;
    *ack = s.ratio * s.wheelbase / 60.0; /* the Ackermann steering-wheel angle */
    rb_hdl_close(&s);
    rb_odr_free(n);
    return sum / ns;
}

/* A banked curve needs less steering than a flat one (issue 16): on the 60 m circle at 15 m/s
 * (3.75 m/s^2), a bank of 0.1 rad carries g sin(0.1) = 0.98 m/s^2 of it. */
static void test_banked_curve_steer(void **st)
{
    (void)st;
    double ef, eb, ack;
    double flat = circle_steer(0.0, &ef, &ack), banked = circle_steer(0.1, &eb, &ack);
    printf("banked curve: steering wheel %.4f rad on the flat circle, %.4f rad banked 0.1 rad "
           "(%.1f %% less; Ackermann %.4f rad); path errors %.2f m, %.2f m\n",
           flat, banked, 100 * (flat - banked) / flat, ack, ef, eb);
    assert_true(ef < 0.5 && eb < 0.5);  /* both on the circle */
    assert_true(banked < flat - 0.005); /* 0.005 rad: far above the runs' steady-state noise */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fresnel),
        cmocka_unit_test(test_geometry_joins),
        cmocka_unit_test(test_arc_radius),
        cmocka_unit_test(test_clothoid_curvature),
        cmocka_unit_test(test_parampoly3),
        cmocka_unit_test(test_superelevation_normal),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_hint_walk),
        cmocka_unit_test(test_lanes_at_boundaries),
        cmocka_unit_test(test_links),
        cmocka_unit_test(test_malformed_xodr),
        cmocka_unit_test(test_crg_grid),
        cmocka_unit_test(test_malformed_crg),
        cmocka_unit_test(test_crg_binary),
        cmocka_unit_test(test_crg_write),
        cmocka_unit_test(test_friction_map_lib),
        cmocka_unit_test(test_paper_bumps_crg),
        cmocka_unit_test(test_grade_drive_force),
        cmocka_unit_test(test_banked_curve_steer),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
