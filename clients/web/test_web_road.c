/* test_web_road.c: the road the cockpit page draws (web_road.h) against the engine and the road
 * library it must agree with:
 *   - rbw_yroad_height (the bridge's copy of the engine's road formulas: a client may not link
 *     the engine) equals rb_road_height of the road the engine loads from the same YAML file, to
 *     1e-12 m, on a grid over the paper's bumps and over a road with a PCHIP profile, a
 *     half-sine bump, a full-width bump and a pothole;
 *   - every vertex of the YAML mesh is at that height (to the 1 mm printed), the mesh's rows pass
 *     through each bump's crest, the three marks are at the lane lines;
 *   - every vertex of the OpenDRIVE mesh of each shipped .xodr that lies on the road is on its
 *     surface (rb_odr_query, to 1.5 mm), the lanes are where rb_odr_lane_edges puts them, and the
 *     country road has a dashed centre line and two solid edge lines per road;
 *   - a bad road file is refused with file:line:col.
 * Usage: test_web_road CONFIG_DIR (config/) TESTDATA_DIR (clients/web/testdata). */
#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb.h"
#include "rb_load.h"
#include "rb_road.h"
#include "rb_tire.h"
#include "web_road.h"
#include "test_check.h"

static const char *cfg, *tdata;

static json_t *mesh(const char *path)
{
    rb_error e = {0};
    size_t len = 0;
    char *s = rbw_road_mesh(path, 1.0, &len, &e);
    if (!s) {
        fprintf(stderr, "%s: %s\n", path, e.msg);
        return NULL;
    }
    CHECK(strlen(s) == len);
    json_error_t je;
    json_t *j = json_loads(s, 0, &je);
    free(s);
    if (!j) fprintf(stderr, "%s: mesh JSON: %s at %d\n", path, je.text, je.position);
    return j;
}

/* the YAML road: the bridge's height against the engine's */
static void yaml_road(const char *path)
{
    rb_error e = {0};
    rb_spec *sp = rb_spec_load(path, &e);
    CHECK(sp);
    rbw_yroad yr;
    CHECK(rbw_yroad_load(path, &yr, &e) == 0);
    if (!sp) return;
    double worst = 0;
    for (double x = -20; x <= 170; x += 0.0137)
        for (double y = -2.5; y <= 6.0; y += 0.0291) {
            double z;
            rb_road_height(&sp->road, x, y, &z, NULL, NULL);
            double d = fabs(z - rbw_yroad_height(&yr, x, y));
            if (d > worst) worst = d;
        }
    printf("%s: bridge vs engine height, worst %.3g m\n", path, worst);
    CHECK(worst < 1e-12);

    json_t *j = mesh(path);
    CHECK(j);
    if (!j) goto out;
    json_t *st = json_array_get(json_object_get(j, "strips"), 0);
    int rows = (int)json_integer_value(json_object_get(st, "rows"));
    int ne = (int)json_integer_value(json_object_get(st, "edges"));
    json_t *xyz = json_object_get(st, "xyz");
    CHECK((int)json_array_size(xyz) == 3 * rows * ne);
    double werr = 0, zmax = -INFINITY;
    for (size_t i = 0; i + 2 < json_array_size(xyz); i += 3) {
        double x = json_number_value(json_array_get(xyz, i)),
               y = json_number_value(json_array_get(xyz, i + 1)),
               z = json_number_value(json_array_get(xyz, i + 2));
        double d = fabs(z - rbw_yroad_height(&yr, x, y));
        if (d > werr) werr = d;
        if (z > zmax) zmax = z;
    }
    printf("%s: %d rows x %d edges, vertex height error %.3g m, highest %.4f m\n", path, rows, ne,
           werr, zmax);
    CHECK(werr <= 0.0005 + 1e-9 + 0.0005); /* the height rounded to 1 mm, x and y too */
    /* each bump's crest is a vertex: the mesh's top is the road's */
    double top = -INFINITY;
    for (int k = 0; k < yr.nbump; k++) {
        const rbw_ybump *b = &yr.bump[k];
        double xc = b->x0 + 0.5 * b->length;
        double z = rbw_yroad_height(&yr, xc, b->width > 0 ? b->y_center : 0);
        if (z > top) top = z;
    }
    if (yr.nbump) CHECK(fabs(zmax - top) < 0.002 || zmax > top);
    json_t *marks = json_object_get(j, "marks");
    CHECK(json_array_size(marks) == 3);
    const double my[3] = {-1.75, 1.75, 5.25};
    for (size_t m = 0; m < json_array_size(marks) && m < 3; m++) {
        json_t *mk = json_array_get(marks, m);
        CHECK(!strcmp(json_string_value(json_object_get(mk, "kind")), m == 1 ? "dashed" : "solid"));
        json_t *p = json_object_get(mk, "xyz");
        CHECK(fabs(json_number_value(json_array_get(p, 1)) - my[m]) < 1e-9);
    }
    json_decref(j);
out:
    rbw_yroad_free(&yr);
    rb_spec_free(sp);
}

/* an OpenDRIVE road: the mesh on the surface, lanes at the edges */
static void xodr_road(const char *path, int expect_dashed)
{
    rb_error e = {0};
    rb_odr *net = rb_odr_load(path, &e);
    CHECK(net);
    json_t *j = mesh(path);
    CHECK(j);
    if (!net || !j) {
        json_decref(j);
        rb_odr_free(net);
        return;
    }
    double worst = 0;
    int on = 0, all = 0;
    rb_odr_hint h;
    rb_odr_hint_init(&h);
    json_t *strips = json_object_get(j, "strips");
    CHECK(json_array_size(strips) >= (size_t)rb_odr_count(net));
    for (size_t k = 0; k < json_array_size(strips); k++) {
        json_t *st = json_array_get(strips, k);
        json_t *xyz = json_object_get(st, "xyz");
        int ne = (int)json_integer_value(json_object_get(st, "edges"));
        int r = rb_odr_find(net, json_string_value(json_object_get(st, "road")));
        CHECK(r >= 0);
        CHECK((int)json_array_size(json_object_get(st, "types")) == ne - 1);
        for (size_t i = 0; i + 2 < json_array_size(xyz); i += 3) {
            double x = json_number_value(json_array_get(xyz, i)),
                   y = json_number_value(json_array_get(xyz, i + 1)),
                   z = json_number_value(json_array_get(xyz, i + 2));
            all++;
            int edge = (int)((i / 3) % (size_t)ne);
            if (edge == 0 || edge == ne - 1) continue; /* the verges: off the road */
            rb_odr_point p;
            /* on this road (a junction's roads overlap others) */
            rb_odr_hint hr = {r, -1};
            if (rb_odr_world_to_st(net, x, y, &hr, &p) || p.road != r) continue;
            double d = fabs(p.z - z);
            if (d > worst) worst = d;
            on++;
            /* the lane edge: within 2 mm of one of rb_odr_lane_edges' at that s */
            /* (the rows end 0.1 mm before a lane section starts: its edges or the last's) */
            double L[32], R[32], best = INFINITY;
            for (double ds = -0.001; ds <= 0.0011; ds += 0.001) {
                int nr, nl = rb_odr_lane_edges(net, r, p.s + ds, L, R, 32, &nr);
                for (int q = 0; q < nl; q++)
                    best = fmin(best, fabs(L[q] - p.t));
                for (int q = 0; q < nr; q++)
                    best = fmin(best, fabs(R[q] - p.t));
            }
            if (best > 0.003) {
                /* the centre line: between lanes 1 and -1 */
                rb_odr_point a, b;
                rb_odr_st_to_world(net, r, p.s, p.t - 0.003, &a);
                rb_odr_st_to_world(net, r, p.s, p.t + 0.003, &b);
                if (a.lane == b.lane)
                    fprintf(stderr, "road %d s %.4f t %.4f lane %d: no edge (nearest %.4f)\n", r,
                            p.s, p.t, a.lane, best);
                CHECK(a.lane != b.lane);
            }
        }
    }
    printf("%s: %d of %d vertices on the road, height error %.3g m\n", path, on, all, worst);
    CHECK(on > all / 3);
    CHECK(worst < 0.0015);
    json_t *marks = json_object_get(j, "marks");
    int dashed = 0, solid = 0;
    for (size_t m = 0; m < json_array_size(marks); m++) {
        const char *kind = json_string_value(json_object_get(json_array_get(marks, m), "kind"));
        dashed += !strcmp(kind, "dashed"), solid += !strcmp(kind, "solid");
    }
    printf("%s: %d solid and %d dashed marks\n", path, solid, dashed);
    if (expect_dashed >= 0) {
        CHECK(dashed == expect_dashed);
        CHECK(solid == 2 * expect_dashed);
    }
    json_decref(j);
    rb_odr_free(net);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: test_web_road CONFIG_DIR TESTDATA_DIR\n");
        return 2;
    }
    cfg = argv[1], tdata = argv[2];
    char p[1024];
    snprintf(p, sizeof p, "%s/roads/paper_bumps.yaml", cfg);
    yaml_road(p);
    snprintf(p, sizeof p, "%s/roads/flat.yaml", cfg);
    yaml_road(p);
    snprintf(p, sizeof p, "%s/road_profile.yaml", tdata);
    yaml_road(p);
    snprintf(p, sizeof p, "%s/roads/country_road.xodr", cfg);
    xodr_road(p, 2);
    const char *others[] = {"iso3888_2", "junction_t", "grade5", "paper_bumps"};
    for (int i = 0; i < 4; i++) {
        snprintf(p, sizeof p, "%s/roads/%s.xodr", cfg, others[i]);
        xodr_road(p, -1);
    }
    /* refused with the place */
    rb_error e = {0};
    size_t len;
    snprintf(p, sizeof p, "%s/road_bad.yaml", tdata);
    CHECK(rbw_road_mesh(p, 1.0, &len, &e) == NULL);
    printf("bad road: %s:%d:%d: %s\n", e.file, e.line, e.col, e.msg);
    CHECK(e.line == 4 && strstr(e.msg, "length"));
    CHECK(rbw_road_mesh(p, 0.0, &len, &e) == NULL && strstr(e.msg, "step"));
    if (fails) fprintf(stderr, "test_web_road: %d failures\n", fails);
    return fails ? 1 : 0;
}
