/* crg.c: the OpenCRG reader (the data formats of the OpenCRG specification: formatted ASCII
 * LRFI and LDFI, binary KRBI and KDBI) and its interpolation (server/road, docs/roads.md). */
#include "road_internal.h"
#include "rb_file.h"
#include "rb_math.h"

#include <ctype.h>
#include <limits.h>
#include <stdint.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#define MAX_CRG  (256u << 20)
#define MAX_CHAN 4096

struct rb_crg {
    int nu, nv;
    double u0, du;
    double *v;  /* nv ascending long-section positions (m, left positive) */
    double *z;  /* nu x nv, row-major by u */
    double *zr; /* reference line z per row (0 when the file gives none) */
    /* reference line in the plane: node i at u0 + i du */
    double x0, y0, phi0;
    double *px, *py, *phi;  /* phi[i]: heading of the segment from node i to node i + 1 */
    int curved;             /* a phi channel was given */
    int border_u, border_v; /* 0 none, 1 zero, 2 keep last, 3 repeat */
    int nan_mode;           /* 0 keep, 1 zero, 2 keep last */
    double nan_offset;
    rb_crg_interp interp;
};

void rb_crg_free(rb_crg *c)
{
    if (!c) return;
    free(c->v);
    free(c->z);
    free(c->zr);
    free(c->px);
    free(c->py);
    free(c->phi);
    free(c);
}

void rb_crg_set_interp(rb_crg *c, rb_crg_interp mode)
{
    c->interp = mode;
}

void rb_crg_extent(const rb_crg *c, int *nu, int *nv, double *u0, double *u1, double *v0,
                   double *v1)
{
    *nu = c->nu;
    *nv = c->nv;
    *u0 = c->u0;
    *u1 = c->u0 + c->du * (c->nu - 1);
    *v0 = c->v[0];
    *v1 = c->v[c->nv - 1];
}

double rb_crg_grid(const rb_crg *c, int iu, int iv)
{
    if (iu < 0 || iu >= c->nu || iv < 0 || iv >= c->nv) return NAN;
    return c->z[(size_t)iu * c->nv + iv] + c->zr[iu];
}

/* ---- interpolation ------------------------------------------------------------------------- */

/* the border mode applied to a coordinate: 0 and the mapped value, or -1 (none) / 1 (zero) */
static int border(double *x, double lo, double hi, int mode)
{
    if (*x >= lo && *x <= hi) return 0;
    switch (mode) {
    case 0:
        return -1;
    case 1:
        return 1;
    case 3: {
        double L = hi - lo;
        if (L <= 0) {
            *x = lo;
            return 0;
        }
        *x = lo + fmod(fmod(*x - lo, L) + L, L);
        return 0;
    }
    default:
        *x = *x < lo ? lo : hi;
        return 0;
    }
}

static double Z(const rb_crg *c, int i, int j)
{
    if (i < 0) i = 0;
    if (i >= c->nu) i = c->nu - 1;
    if (j < 0) j = 0;
    if (j >= c->nv) j = c->nv - 1;
    return c->z[(size_t)i * c->nv + j];
}

/* Catmull-Rom weights of p0..p3 at f in [0, 1] and of the derivative */
static void cr_w(double f, double w[4], double dw[4])
{
    double f2 = f * f, f3 = f2 * f;
    w[0] = 0.5 * (-f3 + 2 * f2 - f);
    w[1] = 0.5 * (3 * f3 - 5 * f2 + 2);
    w[2] = 0.5 * (-3 * f3 + 4 * f2 + f);
    w[3] = 0.5 * (f3 - f2);
    dw[0] = 0.5 * (-3 * f2 + 4 * f - 1);
    dw[1] = 0.5 * (9 * f2 - 10 * f);
    dw[2] = 0.5 * (-9 * f2 + 8 * f + 1);
    dw[3] = 0.5 * (3 * f2 - 2 * f);
}

int rb_crg_eval(const rb_crg *c, double u, double v, double *z, double *dzu, double *dzv)
{
    double u1 = c->u0 + c->du * (c->nu - 1);
    int bu = border(&u, c->u0, u1, c->border_u),
        bv = border(&v, c->v[0], c->v[c->nv - 1], c->border_v);
    *z = *dzu = *dzv = 0;
    if (bu < 0 || bv < 0) return -1;
    if (bu > 0 || bv > 0) return 0; /* set to zero */
    double fu = c->nu > 1 ? (u - c->u0) / c->du : 0;
    int i = (int)floor(fu);
    if (i >= c->nu - 1) i = c->nu - 2;
    if (i < 0) i = 0;
    fu -= i;
    if (c->nu == 1) fu = 0;
    int lo = 0, hi = c->nv - 2;
    if (hi < 0) hi = 0;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (c->v[mid] <= v)
            lo = mid;
        else
            hi = mid - 1;
    }
    int j = lo;
    double dv = c->nv > 1 ? c->v[j + 1] - c->v[j] : 1;
    double fv = c->nv > 1 ? (v - c->v[j]) / dv : 0;
    double zr0 = c->zr[i], zr1 = c->zr[c->nu > 1 ? i + 1 : i];
    double val, gu, gv;
    if (c->interp == RB_CRG_SMOOTH) {
        double wu[4], dwu[4], wv[4], dwv[4];
        cr_w(fu, wu, dwu);
        cr_w(fv, wv, dwv);
        val = gu = gv = 0;
        for (int a = 0; a < 4; a++)
            for (int b = 0; b < 4; b++) {
                double q = Z(c, i - 1 + a, j - 1 + b);
                val += wu[a] * wv[b] * q;
                gu += dwu[a] * wv[b] * q;
                gv += wu[a] * dwv[b] * q;
            }
    } else {
        double z00 = Z(c, i, j), z01 = Z(c, i, j + 1), z10 = Z(c, i + 1, j),
               z11 = Z(c, i + 1, j + 1);
        val = (1 - fu) * ((1 - fv) * z00 + fv * z01) + fu * ((1 - fv) * z10 + fv * z11);
        gu = (1 - fv) * (z10 - z00) + fv * (z11 - z01);
        gv = (1 - fu) * (z01 - z00) + fu * (z11 - z10);
    }
    if (isnan(val)) return -1; /* grid NaN mode 0 kept a NaN */
    *z = val + (1 - fu) * zr0 + fu * zr1;
    *dzu = (c->nu > 1 ? (gu + zr1 - zr0) / c->du : 0);
    *dzv = c->nv > 1 ? gv / dv : 0;
    return 0;
}

double rb_crg_z_uv(const rb_crg *c, double u, double v, double *dzu, double *dzv)
{
    double z, a, b;
    if (rb_crg_eval(c, u, v, &z, &a, &b) != 0) z = a = b = NAN;
    if (dzu) *dzu = a;
    if (dzv) *dzv = b;
    return z;
}

/* the reference-line segment of a curved CRG at u (clamped to the grid) */
static int seg_of(const rb_crg *c, double u)
{
    double f = floor((u - c->u0) / c->du);
    if (!(f > 0)) return 0; /* NaN too */
    if (f > c->nu - 2) return c->nu - 2 > 0 ? c->nu - 2 : 0;
    return (int)f;
}

double rb_crg_phi(const rb_crg *c, double u)
{
    if (!c->curved) return c->phi0;
    return c->phi[seg_of(c, u)];
}

void rb_crg_uv_to_xy(const rb_crg *c, double u, double v, double *x, double *y)
{
    if (!c->curved) {
        double du = u - c->u0, cp = cos(c->phi0), sp = sin(c->phi0);
        *x = c->x0 + du * cp - v * sp;
        *y = c->y0 + du * sp + v * cp;
        return;
    }
    int i = seg_of(c, u);
    double d = u - (c->u0 + i * c->du), cp = cos(c->phi[i]), sp = sin(c->phi[i]);
    *x = c->px[i] + d * cp - v * sp;
    *y = c->py[i] + d * sp + v * cp;
}

int rb_crg_curved(const rb_crg *c)
{
    return c->curved;
}

int rb_crg_xy_to_uv(const rb_crg *c, double x, double y, double *u, double *v)
{
    if (!c->curved) {
        double cp = cos(c->phi0), sp = sin(c->phi0), dx = x - c->x0, dy = y - c->y0;
        *u = c->u0 + dx * cp + dy * sp;
        *v = -dx * sp + dy * cp;
    } else { /* the nearest segment of the polyline (a scan: standalone use, not per tick) */
        double best = INFINITY;
        for (int i = 0; i + 1 < c->nu; i++) {
            double cp = cos(c->phi[i]), sp = sin(c->phi[i]), dx = x - c->px[i], dy = y - c->py[i];
            double a = dx * cp + dy * sp, b = -dx * sp + dy * cp;
            double ac = a < 0 ? 0 : a > c->du ? c->du : a;
            double d2 = (a - ac) * (a - ac) + b * b;
            if (d2 < best) {
                best = d2;
                *u = c->u0 + i * c->du + a;
                *v = b;
            }
        }
    }
    double u1 = c->u0 + c->du * (c->nu - 1);
    if (*u < c->u0 - 1e-9 || *u > u1 + 1e-9 || *v < c->v[0] - 1e-9 || *v > c->v[c->nv - 1] + 1e-9)
        return -1;
    return 0;
}

/* ---- the reader ----------------------------------------------------------------------------- */

typedef struct crd {
    const char *name;
    rb_error *err;
    int line;
} crd;

static int cfail(crd *R, int line, const char *fmt, const char *a)
{
    return rb_error_set(R->err, R->name, line, 0, fmt, a ? a : "");
}

/* a header value: "KEY = value ! comment" */
static int keyval(const char *s, char *key, size_t kn, double *val, int *has_val)
{
    const char *eq = strchr(s, '=');
    if (!eq) return -1;
    size_t n = (size_t)(eq - s);
    while (n && isspace((unsigned char)s[n - 1]))
        n--;
    size_t b = 0;
    while (b < n && isspace((unsigned char)s[b]))
        b++;
    if (n - b + 1 > kn) return -1;
    memcpy(key, s + b, n - b);
    key[n - b] = 0;
    char *end;
    errno = 0;
    *val = strtod(eq + 1, &end);
    while (isspace((unsigned char)*end))
        end++;
    *has_val = !(end == eq + 1 || errno || (*end && *end != '!') || !isfinite(*val));
    return 0;
}

typedef struct hdr {
    double su, eu, inc, sx, sy, sphi, vr, vl, vinc;
    int has_su, has_eu, has_inc, has_vr, has_vl, has_vinc;
    int eu_line; /* where END_U was given */
    int bu, bv, nanmode;
    double nanoff;
    int fmt; /* 0 LRFI, 1 LDFI, 2 KRBI, 3 KDBI */
    int nch, chphi, chz;
    double *vpos; /* per channel: v of a long section, NAN for a reference-line channel */
} hdr;

static int set_key(crd *R, hdr *h, const char *block, const char *key, double val, int has)
{
    struct {
        const char *k;
        double *d;
        int *has;
    } road[] = {{"REFERENCE_LINE_START_U", &h->su, &h->has_su},
                {"REFERENCE_LINE_END_U", &h->eu, &h->has_eu},
                {"REFERENCE_LINE_INCREMENT", &h->inc, &h->has_inc},
                {"REFERENCE_LINE_START_X", &h->sx, NULL},
                {"REFERENCE_LINE_START_Y", &h->sy, NULL},
                {"REFERENCE_LINE_START_PHI", &h->sphi, NULL},
                {"LONG_SECTION_V_RIGHT", &h->vr, &h->has_vr},
                {"LONG_SECTION_V_LEFT", &h->vl, &h->has_vl},
                {"LONG_SECTION_V_INCREMENT", &h->vinc, &h->has_vinc}};
    if (!strcasecmp(block, "ROAD_CRG")) {
        for (size_t i = 0; i < sizeof road / sizeof road[0]; i++)
            if (!strcasecmp(key, road[i].k)) {
                if (!has) return cfail(R, R->line, "%s: not a finite number", key);
                *road[i].d = val;
                if (road[i].has) *road[i].has = 1;
                if (road[i].d == &h->eu) h->eu_line = R->line;
                return 0;
            }
        return 0; /* END_X, END_Y, END_PHI, ...: derived, not needed */
    }
    if (!has) return 0;
    if (!strcasecmp(key, "BORDER_MODE_U") || !strcasecmp(key, "BORDER_MODE_V")) {
        if (val != 0 && val != 1 && val != 2 && val != 3)
            return cfail(R, R->line,
                         "%s: expected 0 (none), 1 (zero), 2 (keep last) or 3 "
                         "(repeat)",
                         key);
        if (toupper((unsigned char)key[12]) == 'U')
            h->bu = (int)val;
        else
            h->bv = (int)val;
    } else if (!strcasecmp(key, "GRID_NAN_MODE")) {
        if (val != 0 && val != 1 && val != 2)
            return cfail(R, R->line, "%s: expected 0 (keep), 1 (zero) or 2 (keep last)", key);
        h->nanmode = (int)val;
    } else if (!strcasecmp(key, "GRID_NAN_OFFSET")) {
        h->nanoff = val;
    }
    return 0;
}

static int channel(crd *R, hdr *h, const char *s)
{
    char name[128];
    size_t n = 0;
    while (s[n] && s[n] != ',' && s[n] != '!' && n + 1 < sizeof name) {
        name[n] = s[n];
        n++;
    }
    name[n] = 0;
    while (n && isspace((unsigned char)name[n - 1]))
        name[--n] = 0;
    if (h->nch >= MAX_CHAN) return cfail(R, R->line, "more than %s data channels", "4096");
    double *vp = realloc(h->vpos, (size_t)(h->nch + 1) * sizeof *vp);
    if (!vp) return cfail(R, R->line, "out of memory%s", NULL);
    h->vpos = vp;
    int k = h->nch++;
    h->vpos[k] = NAN;
    if (!strncasecmp(name, "reference line phi", 18)) {
        h->chphi = k;
    } else if (!strncasecmp(name, "reference line z", 16)) {
        h->chz = k;
    } else if (!strncasecmp(name, "long section", 12)) {
        const char *at = strstr(name, "v =");
        if (!at) at = strstr(name, "v=");
        if (at) {
            char *end;
            h->vpos[k] = strtod(strchr(at, '=') + 1, &end);
            if (end == strchr(at, '=') + 1 || !isfinite(h->vpos[k]))
                return cfail(R, R->line, "D:%s: the v of the long section is no number", name);
        } else {
            h->vpos[k] = INFINITY; /* from LONG_SECTION_V_RIGHT / _INCREMENT */
        }
    } else {
        return cfail(R, R->line,
                     "D:%s: a data channel this reader does not know (long "
                     "sections, reference line phi and z are read)",
                     name);
    }
    return 0;
}

static rb_crg *build(crd *R, hdr *h, double *data, int rows)
{
    int nv = 0;
    for (int k = 0; k < h->nch; k++)
        if (!isnan(h->vpos[k])) nv++;
    if (nv == 0) {
        cfail(R, 0, "no long section channels (D:long section ...)%s", NULL);
        return NULL;
    }
    if (rows < 1) {
        cfail(R, R->line, "no data rows after the $$$$ line%s", NULL);
        return NULL;
    }
    if (!h->has_inc || !(h->inc > 0)) {
        cfail(R, 0, "$ROAD_CRG: REFERENCE_LINE_INCREMENT > 0 is required%s", NULL);
        return NULL;
    }
    if (h->has_eu) {
        double want = (h->eu - h->su) / h->inc + 1;
        if (fabs(want - rows) > 1e-3 * (1 + rows)) {
            char m[128];
            snprintf(m, sizeof m, "%d data rows, but START_U, END_U and INCREMENT give %.0f", rows,
                     want);
            cfail(R, h->eu_line, "%s", m);
            return NULL;
        }
    }
    rb_crg *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->nu = rows;
    c->nv = nv;
    c->u0 = h->su;
    c->du = h->inc;
    c->x0 = h->sx;
    c->y0 = h->sy;
    c->phi0 = h->sphi;
    c->border_u = h->bu;
    c->border_v = h->bv;
    c->nan_mode = h->nanmode;
    c->nan_offset = h->nanoff;
    c->v = malloc((size_t)nv * sizeof *c->v);
    c->z = malloc((size_t)rows * nv * sizeof *c->z);
    c->zr = calloc((size_t)rows, sizeof *c->zr);
    c->px = calloc((size_t)rows, sizeof *c->px);
    c->py = calloc((size_t)rows, sizeof *c->py);
    c->phi = calloc((size_t)rows, sizeof *c->phi);
    if (!c->v || !c->z || !c->zr || !c->px || !c->py || !c->phi) {
        rb_crg_free(c);
        cfail(R, 0, "out of memory%s", NULL);
        return NULL;
    }
    int j = 0, implicit = 0;
    for (int k = 0; k < h->nch; k++) {
        if (isnan(h->vpos[k])) continue;
        if (isinf(h->vpos[k])) implicit = 1;
        c->v[j++] = h->vpos[k];
    }
    if (implicit) {
        if (!h->has_vr || !h->has_vinc || !(h->vinc > 0)) {
            rb_crg_free(c);
            cfail(R, 0,
                  "long sections without 'at v = ...' need LONG_SECTION_V_RIGHT and "
                  "LONG_SECTION_V_INCREMENT > 0 in $ROAD_CRG%s",
                  NULL);
            return NULL;
        }
        for (j = 0; j < nv; j++)
            c->v[j] = h->vr + j * h->vinc;
        if (h->has_vl && fabs(c->v[nv - 1] - h->vl) > 1e-6 * (1 + fabs(h->vl))) {
            rb_crg_free(c);
            cfail(R, 0,
                  "LONG_SECTION_V_RIGHT, _LEFT and _INCREMENT do not match the number of "
                  "long sections%s",
                  NULL);
            return NULL;
        }
    }
    for (j = 1; j < nv; j++)
        if (!(c->v[j] > c->v[j - 1])) {
            rb_crg_free(c);
            cfail(R, 0, "the long sections' v must increase from right to left%s", NULL);
            return NULL;
        }
    for (int i = 0; i < rows; i++) {
        const double *row = data + (size_t)i * h->nch;
        j = 0;
        for (int k = 0; k < h->nch; k++)
            if (!isnan(h->vpos[k])) c->z[(size_t)i * nv + j++] = row[k];
        if (h->chz >= 0) c->zr[i] = isnan(row[h->chz]) ? (i ? c->zr[i - 1] : 0) : row[h->chz];
        if (h->chphi >= 0 && i > 0) {
            if (isnan(row[h->chphi])) {
                rb_crg_free(c);
                cfail(R, 0,
                      "reference line phi: a NaN in a data row but the first (only the first row%s "
                      "may be unused)",
                      NULL);
                return NULL;
            }
            c->phi[i - 1] = row[h->chphi];
        }
    }
    if (h->chphi >= 0 && rows >= 2) {
        c->curved = 1;
        c->px[0] = c->x0;
        c->py[0] = c->y0;
        for (int i = 1; i < rows; i++) {
            c->px[i] = c->px[i - 1] + c->du * cos(c->phi[i - 1]);
            c->py[i] = c->py[i - 1] + c->du * sin(c->phi[i - 1]);
        }
        c->phi[rows - 1] = c->phi[rows - 2];
        c->phi0 = c->phi[0];
    }
    /* NaN handling (GRID_NAN_MODE): per row, a NaN takes the nearest valid value towards the
     * inside (keep last) or zero, plus GRID_NAN_OFFSET; a row of NaN only takes the row before */
    if (c->nan_mode != 0) {
        for (int i = 0; i < rows; i++) {
            double *z = c->z + (size_t)i * nv;
            int first = -1;
            for (j = 0; j < nv; j++)
                if (!isnan(z[j])) {
                    first = j;
                    break;
                }
            const double *prev = i ? c->z + (size_t)(i - 1) * nv : NULL;
            double lastv = first >= 0 ? z[first] : 0;
            for (j = 0; j < nv; j++) {
                if (!isnan(z[j])) {
                    lastv = z[j];
                    continue;
                }
                double rep;
                if (c->nan_mode == 1)
                    rep = 0;
                else if (first < 0)
                    rep = prev ? prev[j] - c->nan_offset : 0;
                else
                    rep = lastv; /* j < first: lastv is z[first], the nearest valid inwards */
                z[j] = rep + c->nan_offset;
            }
        }
    }
    return c;
}

/* The binary data formats (KRBI: 4-byte, KDBI: 8-byte IEEE 754 numbers, big-endian, as the
 * OpenCRG reference loader reads them): records of one number per channel, one record per u, from
 * the byte after the $$$$ line's terminator. A NaN is a missing value (GRID_NAN_MODE applies);
 * an infinity is refused. With END_U given, the records it implies are read and bytes after them
 * ignored (the reference loader does the same); without it the data must be whole records. */
static uint64_t be_bytes(const unsigned char *b, int n)
{
    uint64_t v = 0;
    for (int i = 0; i < n; i++)
        v = v << 8 | b[i];
    return v;
}

static int binary_data(crd *R, hdr *h, const unsigned char *p, size_t len, double **out, int *rows)
{
    int w = h->fmt == 2 ? 4 : 8;
    size_t rec = (size_t)h->nch * (size_t)w, nrec = len / rec;
    char m[160];
    if (h->has_eu && h->has_inc && h->inc > 0) {
        double want = (h->eu - h->su) / h->inc + 1;
        if (!(want >= 1 && want < 1e9)) {
            return cfail(R, h->eu_line,
                         "START_U, END_U and INCREMENT give no whole number of "
                         "records%s",
                         NULL);
        }
        size_t need = (size_t)(want + 0.5);
        if (nrec < need) {
            snprintf(m, sizeof m,
                     "binary data of %zu bytes, but END_U implies %zu records of %zu bytes "
                     "(%d channels x %d): truncated, or converted as text",
                     len, need, rec, h->nch, w);
            return cfail(R, R->line, "%s", m);
        }
        nrec = need;
    } else if (len % rec != 0 || nrec == 0) {
        snprintf(m, sizeof m,
                 "binary data of %zu bytes is not a whole number of records of %zu bytes "
                 "(%d channels x %d): truncated, or converted as text",
                 len, rec, h->nch, w);
        return cfail(R, R->line, "%s", m);
    }
    if (nrec > INT_MAX || nrec * (size_t)h->nch > MAX_CRG / sizeof(double))
        return cfail(R, R->line, "more data than %s MB", "256");
    double *d = malloc(nrec * (size_t)h->nch * sizeof *d);
    if (!d) return cfail(R, R->line, "out of memory%s", NULL);
    for (size_t i = 0; i < nrec * (size_t)h->nch; i++) {
        uint64_t bits = be_bytes(p + i * (size_t)w, w);
        double v;
        if (w == 4) {
            uint32_t b32 = (uint32_t)bits;
            float f;
            memcpy(&f, &b32, sizeof f);
            v = f;
        } else {
            memcpy(&v, &bits, sizeof v);
        }
        if (isinf(v)) {
            snprintf(
                m, sizeof m,
                "binary data: an infinite value in record %zu, channel %zu (byte %zu of the data)",
                i / (size_t)h->nch + 1, i % (size_t)h->nch + 1, i * (size_t)w);
            free(d);
            return cfail(R, R->line, "%s", m);
        }
        d[i] = v;
    }
    *out = d;
    *rows = (int)nrec;
    return 0;
}

rb_crg *rb_crg_load_mem(const char *buf, size_t len, const char *name, rb_error *err)
{
    crd R = {name, err, 0};
    hdr h;
    memset(&h, 0, sizeof h);
    h.inc = 0;
    h.bu = h.bv = 2;
    h.nanmode = 2;
    h.chphi = h.chz = -1;
    h.fmt = -1;
    char block[64] = "";
    const char *p = buf, *end = buf + len;
    double *data = NULL;
    size_t ndata = 0, cap = 0;
    int in_data = 0, rows = 0, rowfill = 0;
    rb_crg *c = NULL;
    char line[512];
    while (p < end) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        size_t n = nl ? (size_t)(nl - p) : (size_t)(end - p);
        R.line++;
        if (n >= sizeof line) {
            cfail(&R, R.line, "a line longer than %s characters", "511");
            goto out;
        }
        memcpy(line, p, n);
        line[n] = 0;
        p += n + (nl ? 1 : 0);
        while (n && (line[n - 1] == '\r'))
            line[--n] = 0;
        if (memchr(line, 0, n)) {
            cfail(&R, R.line, "a NUL byte in the text%s", NULL);
            goto out;
        }
        if (!in_data) {
            if (!strncmp(line, "$$$$", 4)) {
                if (h.fmt < 0) {
                    cfail(&R, R.line,
                          "the data starts before a format line (#:LRFI, #:LDFI, #:KRBI or "
                          "#:KDBI)%s",
                          NULL);
                    goto out;
                }
                if (h.nch == 0) {
                    cfail(&R, R.line, "no data channels (D:) before the data%s", NULL);
                    goto out;
                }
                in_data = 1;
                if (h.fmt >= 2) { /* binary: the records follow this line's terminator */
                    if (binary_data(&R, &h, (const unsigned char *)p, (size_t)(end - p), &data,
                                    &rows))
                        goto out;
                    break;
                }
                continue;
            }
            if (line[0] == '*') continue;
            if (line[0] == '$') {
                const char *b = line + 1;
                size_t k = 0;
                while (b[k] && !isspace((unsigned char)b[k]) && b[k] != '!' && k + 1 < sizeof block)
                    k++;
                memcpy(block, b, k);
                block[k] = 0;
                continue;
            }
            if (!strcasecmp(block, "CT") || !block[0]) continue;
            char *bang = strchr(line, '!');
            if (bang) *bang = 0;
            const char *s = line;
            while (isspace((unsigned char)*s))
                s++;
            if (!*s) continue;
            if (!strcasecmp(block, "KD_DEFINITION")) {
                if (!strncmp(s, "#:", 2)) {
                    if (!strncasecmp(s + 2, "LRFI", 4))
                        h.fmt = 0;
                    else if (!strncasecmp(s + 2, "LDFI", 4))
                        h.fmt = 1;
                    else if (!strncasecmp(s + 2, "KRBI", 4))
                        h.fmt = 2;
                    else if (!strncasecmp(s + 2, "KDBI", 4))
                        h.fmt = 3;
                    else {
                        cfail(&R, R.line, "%s: unknown data format (LRFI, LDFI, KRBI, KDBI)", s);
                        goto out;
                    }
                } else if (!strncmp(s, "D:", 2)) {
                    if (channel(&R, &h, s + 2)) goto out;
                } else if (!strncmp(s, "U:", 2)) {
                    /* the virtual u channel: start and increment come from $ROAD_CRG */
                } else {
                    cfail(&R, R.line, "$KD_DEFINITION: unexpected line '%s'", s);
                    goto out;
                }
                continue;
            }
            if (!strncasecmp(block, "ROAD_CRG", 8)) {
                char key[96];
                double val;
                int has;
                if (keyval(s, key, sizeof key, &val, &has)) {
                    cfail(&R, R.line, "expected KEY = value, got '%s'", s);
                    goto out;
                }
                if (set_key(&R, &h, block, key, val, has)) goto out;
            }
            continue;
        }
        /* data: fixed-width fields, 10 (LRFI) or 20 (LDFI) characters, 8 or 4 per record */
        if (line[0] == '*' && n < 2) continue;
        int w = h.fmt == 0 ? 10 : 20, per = h.fmt == 0 ? 8 : 4;
        int want = h.nch - rowfill < per ? h.nch - rowfill : per;
        if (n == 0) continue;
        for (int f = 0; f < want; f++) {
            if ((size_t)(f * w) >= n) {
                char m[64];
                snprintf(m, sizeof m, "%d of %d", f, want);
                cfail(&R, R.line, "a short data record: %s values", m);
                goto out;
            }
            char field[24];
            size_t fl = n - (size_t)f * w < (size_t)w ? n - (size_t)f * w : (size_t)w;
            memcpy(field, line + f * w, fl);
            field[fl] = 0;
            char *q = field;
            while (isspace((unsigned char)*q))
                q++;
            double v;
            if (*q == '*') {
                v = NAN;
            } else {
                char *e;
                errno = 0;
                v = strtod(q, &e);
                while (isspace((unsigned char)*e))
                    e++;
                if (e == q || *e || errno || !isfinite(v)) {
                    char m[64];
                    snprintf(m, sizeof m, "column %d ('%s')", f * w + 1, field);
                    cfail(&R, R.line, "not a number at %s", m);
                    goto out;
                }
            }
            if (ndata == cap) {
                size_t nc = cap ? cap * 2 : 1024;
                if (nc * sizeof(double) > MAX_CRG) {
                    cfail(&R, R.line, "more data than %s MB", "256");
                    goto out;
                }
                double *d = realloc(data, nc * sizeof *d);
                if (!d) {
                    cfail(&R, R.line, "out of memory%s", NULL);
                    goto out;
                }
                data = d;
                cap = nc;
            }
            data[ndata++] = v;
        }
        rowfill += want;
        if (rowfill == h.nch) {
            rowfill = 0;
            rows++;
        }
    }
    if (!in_data) {
        cfail(&R, R.line, "no data: the $$$$ line that starts it is missing%s", NULL);
        goto out;
    }
    if (rowfill != 0) {
        cfail(&R, R.line, "the last data row is incomplete%s", NULL);
        goto out;
    }
    c = build(&R, &h, data, rows);
out:
    free(data);
    free(h.vpos);
    return c;
}

rb_crg *rb_crg_load(const char *path, rb_error *err)
{
    const char *why = NULL;
    size_t n = 0;
    char *buf = rb_file_read_all(path, MAX_CRG, &n, &why);
    if (!buf) {
        rb_error_set(err, path, 0, 0, "cannot read: %s", why ? why : "unknown");
        return NULL;
    }
    rb_crg *c = rb_crg_load_mem(buf, n, path, err);
    free(buf);
    return c;
}

/* ---- the writer ----------------------------------------------------------------------------- */

/* one value of an ASCII record in exactly w characters (10 LRFI, 20 LDFI): of the fixed and the
 * exponent notations that fit, the one that reads back nearest; a NaN as "*missing*" */
static void ascii_field(char *out, int w, double v)
{
    snprintf(out, (size_t)w + 1, "%*s", w, "*missing*");
    if (isnan(v)) return;
    double best = INFINITY;
    char cand[32];
    for (int e = 0; e < 2; e++)
        for (int prec = w - 2; prec >= 0; prec--) {
            int n = snprintf(cand, sizeof cand, e ? "%*.*e" : "%*.*f", w, prec, v);
            if (n != w) continue;
            double d = fabs(strtod(cand, NULL) - v);
            if (d < best) {
                best = d;
                memcpy(out, cand, (size_t)w + 1);
            }
            break; /* the most digits of this notation that fit */
        }
}

static void put_be(FILE *f, double v, int w)
{
    unsigned char b[8];
    uint64_t bits;
    if (w == 4) {
        float x = (float)v;
        uint32_t b32;
        memcpy(&b32, &x, sizeof b32);
        bits = b32;
    } else {
        memcpy(&bits, &v, sizeof bits);
    }
    for (int i = 0; i < w; i++)
        b[i] = (unsigned char)(bits >> (8 * (w - 1 - i)));
    fwrite(b, 1, (size_t)w, f);
}

int rb_crg_write(const rb_crg *c, const char *path, const char *format, rb_error *err)
{
    static const char *const fmts[] = {"LRFI", "LDFI", "KRBI", "KDBI"};
    int fmt = -1;
    for (int i = 0; i < 4; i++)
        if (format && !strcasecmp(format, fmts[i])) fmt = i;
    if (fmt < 0)
        return rb_error_set(err, path, 0, 0,
                            "unknown OpenCRG data format '%s' (LRFI, LDFI, KRBI, KDBI)",
                            format ? format : "");
    int has_zr = 0;
    for (int i = 0; i < c->nu; i++)
        if (c->zr[i] != 0) has_zr = 1;
    FILE *f = fopen(path, fmt >= 2 ? "wb" : "w");
    if (!f) return rb_error_set(err, path, 0, 0, "cannot write: %s", strerror(errno));
    fprintf(f, "$CT\nwritten by rtbush (server/road/crg.c): %d x %d grid\n$\n", c->nu, c->nv);
    fprintf(f,
            "$ROAD_CRG\nREFERENCE_LINE_START_U   = %.17g\nREFERENCE_LINE_END_U     = %.17g\n"
            "REFERENCE_LINE_INCREMENT = %.17g\nREFERENCE_LINE_START_X   = %.17g\n"
            "REFERENCE_LINE_START_Y   = %.17g\nREFERENCE_LINE_START_PHI = %.17g\n$\n",
            c->u0, c->u0 + c->du * (c->nu - 1), c->du, c->x0, c->y0, c->phi0);
    /* the grid as loaded: its NaN handling is done, the NaN that remain stay (mode 0) */
    fprintf(f, "$ROAD_CRG_OPTS\nBORDER_MODE_U = %d\nBORDER_MODE_V = %d\n$\n", c->border_u,
            c->border_v);
    fprintf(f, "$ROAD_CRG_MODS\nGRID_NAN_MODE = 0\n$\n");
    fprintf(f, "$KD_DEFINITION\n#:%s\nU:reference line u,m,%.17g,%.17g\n", fmts[fmt], c->u0, c->du);
    if (c->curved) fprintf(f, "D:reference line phi,rad\n");
    if (has_zr) fprintf(f, "D:reference line z,m\n");
    for (int j = 0; j < c->nv; j++)
        fprintf(f, "D:long section at v = %.17g,m\n", c->v[j]);
    fprintf(f, "$\n%.80s\n",
            "$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$$");
    int nch = c->nv + c->curved + has_zr;
    int w = fmt == 0 ? 10 : fmt == 1 ? 20 : fmt == 2 ? 4 : 8, per = fmt == 0 ? 8 : 4;
    for (int i = 0; i < c->nu; i++) {
        int k = 0;
        char field[24];
        for (int ch = 0; ch < nch; ch++) {
            double v;
            if (c->curved && ch == 0)
                v = i ? c->phi[i - 1] : NAN; /* the first record's phi is unused */
            else if (has_zr && ch == c->curved)
                v = c->zr[i];
            else
                v = c->z[(size_t)i * c->nv + (ch - c->curved - has_zr)];
            if (fmt >= 2) {
                put_be(f, v, w);
                continue;
            }
            ascii_field(field, w, v);
            fputs(field, f);
            if (++k == per || ch == nch - 1) {
                fputc('\n', f);
                k = 0;
            }
        }
    }
    int e = rb_file_close_checked(f);
    if (e) return rb_error_set(err, path, 0, 0, "writing failed: %s", strerror(e));
    return 0;
}
