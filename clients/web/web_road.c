/* web_road.c: the road the cockpit page draws, sampled into a JSON mesh (web_road.h). Start-up
 * work: allocates freely, runs once. */
#include "web_road.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "rb_pchip.h"
#include "rb_road.h"
#include "rb_yaml.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* ---- a growing text buffer ------------------------------------------------------------------ */

typedef struct jbuf {
    char *p;
    size_t len, cap;
    int oom;
} jbuf;

static void jb_printf(jbuf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void jb_printf(jbuf *b, const char *fmt, ...)
{
    if (b->oom) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        size_t room = b->cap - b->len;
        int n = vsnprintf(b->p ? b->p + b->len : NULL, b->p ? room : 0, fmt, ap);
        va_end(ap);
        if (n < 0) {
            b->oom = 1;
            return;
        }
        if (b->p && (size_t)n < room) {
            b->len += (size_t)n;
            return;
        }
        size_t cap = b->cap ? b->cap : 65536;
        while (cap - b->len <= (size_t)n)
            cap *= 2;
        char *q = realloc(b->p, cap);
        if (!q) {
            b->oom = 1;
            return;
        }
        b->p = q;
        b->cap = cap;
    }
}

/* a JSON string (file names, road ids) */
static void jb_str(jbuf *b, const char *s)
{
    jb_printf(b, "\"");
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\')
            jb_printf(b, "\\%c", c);
        else if (c < 0x20)
            jb_printf(b, "\\u%04x", c);
        else
            jb_printf(b, "%c", c);
    }
    jb_printf(b, "\"");
}

/* a coordinate to 1 mm ("-0" printed as "0") */
static void jb_num(jbuf *b, double v, int comma)
{
    double r = round(v * 1000.0) / 1000.0;
    if (r == 0) r = 0;
    jb_printf(b, comma ? ",%.3f" : "%.3f", r);
}

/* ---- marks: polylines of world points ------------------------------------------------------- */

typedef struct mark {
    int dashed;
    int n, cap;
    double *xyz;
} mark;

typedef struct marks {
    mark *m;
    int n, cap;
    int oom;
} marks;

/* a new mark's index (marks move when the list grows), or -1 */
static int marks_new(marks *ms, int dashed)
{
    if (ms->n == ms->cap) {
        int cap = ms->cap ? 2 * ms->cap : 16;
        mark *q = realloc(ms->m, (size_t)cap * sizeof *q);
        if (!q) {
            ms->oom = 1;
            return -1;
        }
        ms->m = q;
        ms->cap = cap;
    }
    mark *m = &ms->m[ms->n];
    memset(m, 0, sizeof *m);
    m->dashed = dashed;
    return ms->n++;
}

static void mark_add(marks *ms, int i, double x, double y, double z)
{
    if (i < 0) return;
    mark *m = &ms->m[i];
    if (m->n == m->cap) {
        int cap = m->cap ? 2 * m->cap : 64;
        double *q = realloc(m->xyz, (size_t)cap * 3 * sizeof *q);
        if (!q) {
            ms->oom = 1;
            return;
        }
        m->xyz = q;
        m->cap = cap;
    }
    m->xyz[3 * m->n] = x, m->xyz[3 * m->n + 1] = y, m->xyz[3 * m->n + 2] = z;
    m->n++;
}

static void marks_json(jbuf *b, const marks *ms)
{
    jb_printf(b, ",\"marks\":[");
    int first = 1;
    for (int i = 0; i < ms->n; i++) {
        const mark *m = &ms->m[i];
        if (m->n < 2) continue;
        jb_printf(b, "%s{\"kind\":\"%s\",\"xyz\":[", first ? "" : ",",
                  m->dashed ? "dashed" : "solid");
        for (int k = 0; k < 3 * m->n; k++)
            jb_num(b, m->xyz[k], k > 0);
        jb_printf(b, "]}");
        first = 0;
    }
    jb_printf(b, "]");
}

static void marks_free(marks *ms)
{
    for (int i = 0; i < ms->n; i++)
        free(ms->m[i].xyz);
    free(ms->m);
    memset(ms, 0, sizeof *ms);
}

/* the mesh's opening, up to its strips' "[", and its closing after the strips' "]" */
static void mesh_head(jbuf *out, const char *path, const char *format)
{
    jb_printf(out, "{\"type\":\"road\",\"file\":");
    jb_str(out, path);
    jb_printf(out, ",\"format\":\"%s\",\"strips\":[", format);
}

static void mesh_tail(jbuf *out, const marks *ms, double ground_z)
{
    marks_json(out, ms);
    jb_printf(out, ",\"ground_z\":");
    jb_num(out, ground_z, 0);
    jb_printf(out, "}");
}

/* ---- strips: rows of edges ------------------------------------------------------------------- */

#define MAXE 72 /* edges in a row: 2 x 32 lanes, the centre, two verges */

typedef struct strip {
    jbuf xyz; /* the numbers, comma-separated */
    int rows, edges;
    int types[MAXE]; /* per gap: rb_lane_type, or -1 for the verge */
    int open;
} strip;

static const char *type_name(int t)
{
    return t < 0 ? "verge" : rb_lane_type_name[t];
}

/* "solid", "dashed" or none (NULL) for the edge between gaps below (-2: none) and above. */
static int mark_kind(int below, int above)
{
    int db = below == RB_LANE_DRIVING, da = above == RB_LANE_DRIVING;
    if (db && da) return 1; /* dashed */
    if (db || da) return 0; /* solid */
    return -1;
}

static void strip_close(jbuf *out, strip *st, int *first_strip, const char *road_id)
{
    if (!st->open) return;
    if (st->rows >= 2) {
        jb_printf(out, "%s{\"road\":", *first_strip ? "" : ",");
        jb_str(out, road_id);
        jb_printf(out, ",\"types\":[");
        for (int e = 0; e + 1 < st->edges; e++)
            jb_printf(out, "%s\"%s\"", e ? "," : "", type_name(st->types[e]));
        jb_printf(out, "],\"rows\":%d,\"edges\":%d,\"xyz\":[%s]}", st->rows, st->edges,
                  st->xyz.p ? st->xyz.p : "");
        *first_strip = 0;
        if (st->xyz.oom) out->oom = 1;
    }
    free(st->xyz.p);
    memset(st, 0, sizeof *st);
}

/* ---- OpenDRIVE --------------------------------------------------------------------------------
 */

#define VERGE_M 20.0 /* the verge drawn beyond the outermost lane edge either side (m) */

/* The t of the centre lane (the lane offset) at (road, s): where the lane ids change sign
 * (rb_road.h gives the outer edges only), by bisection between the innermost edges. */
static double centre_t(const rb_odr *net, int r, double s, const double *L, int nl, const double *R,
                       int nr)
{
    double lo = nr ? R[0] : L[0] - 50, hi = nl ? L[0] : R[0] + 50;
    if (hi - lo < 1e-9) return lo;
    for (int it = 0; it < 48; it++) {
        double mid = 0.5 * (lo + hi);
        rb_odr_point p;
        rb_odr_st_to_world(net, r, s, mid, &p);
        int above = nr && nl ? p.lane > 0 : (nl ? p.lane > 0 : p.lane == 0);
        if (above)
            hi = mid;
        else
            lo = mid;
    }
    return 0.5 * (lo + hi);
}

/* One row at (road, s): edges t[] ascending (verges included), gap types; the edge count. */
static int odr_row(const rb_odr *net, int r, double s, double *t, int *types)
{
    double L[32], R[32];
    int nr, nl = rb_odr_lane_edges(net, r, s, L, R, 32, &nr);
    if (nl + nr == 0) return 0;
    int n = 0;
    double lo = nr ? R[nr - 1] : centre_t(net, r, s, L, nl, R, nr);
    t[n++] = lo - VERGE_M;
    for (int k = nr - 1; k >= 0; k--)
        t[n++] = R[k];
    t[n++] = centre_t(net, r, s, L, nl, R, nr);
    for (int k = 0; k < nl; k++)
        t[n++] = L[k];
    t[n] = t[n - 1] + VERGE_M;
    n++;
    for (int e = 0; e + 1 < n; e++) {
        if (e == 0 || e == n - 2) {
            types[e] = -1;
            continue;
        }
        rb_odr_point p;
        rb_odr_st_to_world(net, r, s, 0.5 * (t[e] + t[e + 1]), &p);
        types[e] = t[e + 1] - t[e] > 1e-6 ? p.lane_type : RB_LANE_NONE;
    }
    return n;
}

static void odr_road(const rb_odr *net, int r, double step, jbuf *out, int *first_strip, marks *ms,
                     double *zmin)
{
    double len = rb_odr_length(net, r);
    int nsamp = (int)ceil(len / step);
    if (nsamp < 1) nsamp = 1;
    strip st;
    memset(&st, 0, sizeof st);
    int mk[MAXE];
    for (int e = 0; e < MAXE; e++)
        mk[e] = -1;
    double t[MAXE];
    int types[MAXE];
    for (int k = 0; k <= nsamp; k++) {
        double s = k == nsamp ? len : k * len / nsamp;
        int n = odr_row(net, r, s, t, types);
        int same =
            st.open && n == st.edges && !memcmp(types, st.types, sizeof(int) * (size_t)(n - 1));
        if (!same && st.open && k > 0) {
            /* the strip ends where its lanes end: one more row just before s */
            double tp[MAXE];
            int tpt[MAXE];
            double sp = s - 1e-4;
            if (odr_row(net, r, sp, tp, tpt) == st.edges) {
                for (int e = 0; e < st.edges; e++) {
                    rb_odr_point p;
                    rb_odr_st_to_world(net, r, sp, tp[e], &p);
                    jb_num(&st.xyz, p.x, 1), jb_num(&st.xyz, p.y, 1), jb_num(&st.xyz, p.z, 1);
                    mark_add(ms, mk[e], p.x, p.y, p.z);
                }
                st.rows++;
            }
        }
        if (!same) {
            strip_close(out, &st, first_strip, rb_odr_id(net, r));
            if (n < 2) continue;
            st.open = 1;
            st.edges = n;
            memcpy(st.types, types, sizeof(int) * (size_t)(n - 1));
            for (int e = 0; e < n; e++) {
                int kind = mark_kind(e > 0 ? types[e - 1] : -2, e + 1 < n ? types[e] : -2);
                mk[e] = kind >= 0 ? marks_new(ms, kind) : -1;
            }
        }
        for (int e = 0; e < n; e++) {
            rb_odr_point p;
            rb_odr_st_to_world(net, r, s, t[e], &p);
            jb_num(&st.xyz, p.x, st.rows > 0 || e > 0);
            jb_num(&st.xyz, p.y, 1), jb_num(&st.xyz, p.z, 1);
            if (p.z < *zmin) *zmin = p.z;
            mark_add(ms, mk[e], p.x, p.y, p.z);
        }
        st.rows++;
    }
    strip_close(out, &st, first_strip, rb_odr_id(net, r));
}

static char *mesh_xodr(const char *path, double step, size_t *len, rb_error *err)
{
    rb_odr *net = rb_odr_load(path, err);
    if (!net) return NULL;
    jbuf out = {0};
    marks ms = {0};
    double zmin = INFINITY;
    mesh_head(&out, path, "xodr");
    int first = 1;
    for (int r = 0; r < rb_odr_count(net); r++)
        odr_road(net, r, step, &out, &first, &ms, &zmin);
    jb_printf(&out, "]");
    mesh_tail(&out, &ms, isfinite(zmin) ? zmin - 0.5 : 0);
    rb_odr_free(net);
    int oom = out.oom || ms.oom;
    marks_free(&ms);
    if (oom) {
        free(out.p);
        rb_error_set(err, path, 0, 0, "out of memory sampling the road");
        return NULL;
    }
    *len = out.len;
    return out.p;
}

/* ---- the engine's road description (YAML) ---------------------------------------------------- */

static const char *const road_keys[] = {"z0", "mu_scale", "bumps", "paper_bumps", "profile", NULL};
static const char *const bump_keys[] = {"shape",    "x0",    "length", "height",
                                        "y_center", "width", NULL};
static const char *const bump_shapes[] = {"one_minus_cos", "half_sine", NULL};

static int add_bump(rb_yreader *y, const yaml_node_t *at, rbw_yroad *r, rbw_ybump b)
{
    if (r->nbump >= RBW_YROAD_MAX_BUMPS)
        return rb_yaml_fail(y, at, "more than %d bumps: the cockpit draws at most that many",
                            RBW_YROAD_MAX_BUMPS);
    r->bump[r->nbump++] = b;
    return 0;
}

static int read_yroad(rb_yreader *y, const yaml_node_t *root, void *out)
{
    rbw_yroad *r = out;
    yaml_node_t *v;
    if (rb_yaml_get_map(y, root, "road", 1, &v) < 0) return -1;
    if (rb_yaml_check_keys(y, v, "in road", road_keys) < 0) return -1;
    double mu = 1;
    if (rb_yaml_get_num(y, v, "z0", 0, RB_YAML_ANY, &r->z0) < 0 ||
        rb_yaml_get_num(y, v, "mu_scale", 0, RB_YAML_POSITIVE, &mu) < 0)
        return -1;
    int paper = 0;
    if (rb_yaml_get_bool(y, v, "paper_bumps", &paper) < 0) return -1;
    /* the paper's ten bumps (paper-data M5, server/engine/road.c rb_road_paper_bumps) */
    for (int k = 0; paper && k < 10; k++)
        if (add_bump(y, v, r,
                     (rbw_ybump){0, 6.74 + 1.25 * k, 1.0, 0.10, k % 2 ? 0.70 : -0.70, 0.6}))
            return -1;
    yaml_node_t *bv = rb_yaml_find(y, v, "bumps");
    if (bv) {
        if (bv->type != YAML_SEQUENCE_NODE)
            return rb_yaml_fail(y, bv, "key 'bumps': expected a list of bumps (got %s)",
                                rb_yaml_got(y, bv));
        for (int k = 0; k < rb_yaml_seq_len(bv); k++) {
            yaml_node_t *bn = rb_yaml_seq_item(y, bv, k);
            if (bn->type != YAML_MAPPING_NODE)
                return rb_yaml_fail(y, bn, "bumps, item %d: expected a mapping (got %s)", k + 1,
                                    rb_yaml_got(y, bn));
            if (rb_yaml_check_keys(y, bn, "in bump", bump_keys) < 0) return -1;
            rbw_ybump b = {0, 0, 1, 0.1, 0, 0};
            if (rb_yaml_get_enum(y, bn, "shape", 0, bump_shapes, &b.half_sine) < 0 ||
                rb_yaml_get_num(y, bn, "x0", 1, RB_YAML_ANY, &b.x0) < 0 ||
                rb_yaml_get_num(y, bn, "length", 1, RB_YAML_POSITIVE, &b.length) < 0 ||
                rb_yaml_get_num(y, bn, "height", 1, RB_YAML_ANY, &b.height) < 0 ||
                rb_yaml_get_num(y, bn, "y_center", 0, RB_YAML_ANY, &b.y_center) < 0 ||
                rb_yaml_get_num(y, bn, "width", 0, RB_YAML_ANY, &b.width) < 0 ||
                add_bump(y, bn, r, b))
                return -1;
        }
    }
    yaml_node_t *pv = rb_yaml_find(y, v, "profile");
    if (pv) {
        if (pv->type != YAML_SEQUENCE_NODE || rb_yaml_seq_len(pv) < 2)
            return rb_yaml_fail(
                y, pv, "key 'profile': expected a list of at least 2 points [x, z] (got %s)",
                rb_yaml_got(y, pv));
        int n = rb_yaml_seq_len(pv);
        r->px = malloc(sizeof(double) * (size_t)n);
        r->pz = malloc(sizeof(double) * (size_t)n);
        if (!r->px || !r->pz) return rb_yaml_oom(y, pv);
        for (int k = 0; k < n; k++) {
            yaml_node_t *pt = rb_yaml_seq_item(y, pv, k);
            if (pt->type != YAML_SEQUENCE_NODE || rb_yaml_seq_len(pt) != 2)
                return rb_yaml_fail(y, pt,
                                    "key 'profile', item %d: expected a point [x, z] (got %s)",
                                    k + 1, rb_yaml_got(y, pt));
            if (rb_yaml_num(y, rb_yaml_seq_item(y, pt, 0), "key 'profile'", RB_YAML_ANY,
                            &r->px[k]) < 0 ||
                rb_yaml_num(y, rb_yaml_seq_item(y, pt, 1), "key 'profile'", RB_YAML_ANY,
                            &r->pz[k]) < 0)
                return -1;
            if (k > 0 && !(r->px[k] > r->px[k - 1]))
                return rb_yaml_fail(y, pt, "key 'profile', item %d: x = %g is not greater than %g",
                                    k + 1, r->px[k], r->px[k - 1]);
            r->nprofile = k + 1;
        }
    }
    return 0;
}

int rbw_yroad_load(const char *path, rbw_yroad *r, rb_error *err)
{
    memset(r, 0, sizeof *r);
    if (rb_yaml_read_file(path, "road file", read_yroad, r, err)) {
        rbw_yroad_free(r);
        return -1;
    }
    return 0;
}

void rbw_yroad_free(rbw_yroad *r)
{
    free(r->px);
    free(r->pz);
    r->px = r->pz = NULL;
    r->nprofile = 0;
}

#define BUMP_EDGE 0.05 /* server/engine/include/rb_tire.h RB_BUMP_EDGE */

double rbw_yroad_height(const rbw_yroad *r, double x, double y)
{
    double dzdx;
    double z = r->z0 + rb_pchip_eval(r->px, r->pz, r->nprofile, x, &dzdx);
    for (int k = 0; k < r->nbump; k++) {
        const rbw_ybump *b = &r->bump[k];
        double s = x - b->x0, L = b->length;
        if (!(s > 0.0 && s < L)) continue;
        double kk = M_PI / L;
        double f =
            b->half_sine ? b->height * sin(kk * s) : 0.5 * b->height * (1.0 - cos(2.0 * kk * s));
        double g = 1.0;
        if (b->width > 0.0) {
            double u = fabs(y - b->y_center) - 0.5 * b->width;
            if (u >= BUMP_EDGE)
                g = 0.0;
            else if (u > 0.0)
                g = 0.5 * (1.0 + cos(M_PI / BUMP_EDGE * u));
        }
        z += g * f;
    }
    return z;
}

/* the page's road on a YAML road: two 3.5 m lanes, y = -1.75 .. 5.25 (clients/web/README.md W1) */
#define YL_RIGHT    -1.75
#define YL_CENTRE   1.75
#define YL_LEFT     5.25
#define YL_SHOULDER 0.75
#define YX_START    -200.0
#define YX_END      2000.0

static int cmp_dbl(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* sorted, without near-duplicates; the new count */
static int uniq(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_dbl);
    int m = 0;
    for (int i = 0; i < n; i++)
        if (m == 0 || v[i] - v[m - 1] > 1e-6) v[m++] = v[i];
    return m;
}

static char *mesh_yaml(const char *path, size_t *len, rb_error *err)
{
    rbw_yroad r;
    if (rbw_yroad_load(path, &r, err)) return NULL;
    /* rows: every 4 m, every 1/4 of each profile interval, 24 per bump length */
    int cap = (int)((YX_END - YX_START) / 4) + 2 + 4 * r.nprofile + 25 * r.nbump;
    double *xs = malloc(sizeof(double) * (size_t)cap);
    /* edges: the lanes and shoulders, and each bump's width and lateral ramp */
    double ys[6 + 8 * RBW_YROAD_MAX_BUMPS];
    char *res = NULL;
    if (!xs) goto oom;
    int nx = 0, ny = 0;
    for (double x = YX_START; x <= YX_END + 1e-9; x += 4)
        xs[nx++] = x;
    for (int k = 0; k + 1 < r.nprofile; k++)
        for (int j = 0; j < 4; j++)
            xs[nx++] = r.px[k] + (r.px[k + 1] - r.px[k]) * j / 4.0;
    if (r.nprofile) xs[nx++] = r.px[r.nprofile - 1];
    for (int k = 0; k < r.nbump; k++)
        for (int j = 0; j <= 24; j++)
            xs[nx++] = r.bump[k].x0 + r.bump[k].length * j / 24.0;
    nx = uniq(xs, nx);
    double ylo = YL_RIGHT - YL_SHOULDER, yhi = YL_LEFT + YL_SHOULDER;
    ys[ny++] = ylo, ys[ny++] = YL_RIGHT, ys[ny++] = YL_CENTRE, ys[ny++] = YL_LEFT, ys[ny++] = yhi;
    for (int k = 0; k < r.nbump; k++) {
        const rbw_ybump *b = &r.bump[k];
        if (!(b->width > 0)) continue;
        double h = 0.5 * b->width;
        const double off[3] = {h, h + 0.5 * BUMP_EDGE, h + BUMP_EDGE};
        for (int j = 0; j < 3; j++) {
            double a = b->y_center - off[j], c = b->y_center + off[j];
            if (a > ylo && a < yhi) ys[ny++] = a;
            if (c > ylo && c < yhi) ys[ny++] = c;
        }
    }
    ny = uniq(ys, ny);
    jbuf out = {0};
    marks ms = {0};
    double zmin = INFINITY;
    mesh_head(&out, path, "yaml");
    jb_printf(&out, "{\"road\":\"yaml\",\"types\":[");
    for (int e = 0; e + 1 < ny; e++) {
        double ym = 0.5 * (ys[e] + ys[e + 1]);
        jb_printf(&out, "%s\"%s\"", e ? "," : "",
                  ym > YL_RIGHT && ym < YL_LEFT ? "driving" : "shoulder");
    }
    jb_printf(&out, "],\"rows\":%d,\"edges\":%d,\"xyz\":[", nx, ny);
    for (int i = 0; i < nx; i++)
        for (int e = 0; e < ny; e++) {
            double z = rbw_yroad_height(&r, xs[i], ys[e]);
            if (z < zmin) zmin = z;
            jb_num(&out, xs[i], i || e), jb_num(&out, ys[e], 1), jb_num(&out, z, 1);
        }
    jb_printf(&out, "]}]");
    const double my[3] = {YL_RIGHT, YL_CENTRE, YL_LEFT};
    for (int j = 0; j < 3; j++) {
        int m = marks_new(&ms, j == 1);
        for (int i = 0; i < nx; i++)
            mark_add(&ms, m, xs[i], my[j], rbw_yroad_height(&r, xs[i], my[j]));
    }
    mesh_tail(&out, &ms, zmin - 0.05);
    int bad = out.oom || ms.oom;
    marks_free(&ms);
    if (bad) {
        free(out.p);
        goto oom;
    }
    res = out.p;
    *len = out.len;
    free(xs);
    rbw_yroad_free(&r);
    return res;
oom:
    free(xs);
    rbw_yroad_free(&r);
    rb_error_set(err, path, 0, 0, "out of memory sampling the road");
    return NULL;
}

char *rbw_road_mesh(const char *path, double step, size_t *len, rb_error *err)
{
    size_t n = strlen(path);
    if (!(step > 0) || !isfinite(step)) {
        rb_error_set(err, path, 0, 0, "the road's sampling step must be > 0 (got %g)", step);
        return NULL;
    }
    if (n > 5 && !strcmp(path + n - 5, ".xodr")) return mesh_xodr(path, step, len, err);
    return mesh_yaml(path, len, err);
}
