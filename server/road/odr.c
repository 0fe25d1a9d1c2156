/* odr.c: the OpenDRIVE reader (libxml2), road coordinates to world and back, the spatial index
 * and the tire's query (server/road, docs/roads.md). */
#include "road_internal.h"
#include "rb_file.h"
#include "rb_math.h"

#include <libxml/parser.h>
#include <libxml/tree.h>

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define PPOLY_NT    32 /* arc-length table intervals of a paramPoly3 */
#define IDLEN       64
#define BAND        5.0    /* m beyond the outermost lane edge still taken as on the road */
#define SAMPLE      1.0    /* m between the samples of the spatial index */
#define CELL        8.0    /* m, side of a grid cell (larger for wide lanes or a wide network) */
#define MAX_REACH   1000.0 /* m, the widest reach of a road's lanes from its reference line */
#define MAX_CELLS   4e6    /* cells of the grid */
#define MAX_ENTRIES 4e7    /* chord-in-cell entries of the grid */
#define MAX_FILE    (256u << 20)
#define MAX_ROAD    1e6      /* m, the longest road read */
#define MAX_LANE    64       /* lanes on one side of a section */
#define MAX_SEGS    20000000 /* index chords of a whole network */

const char *const rb_lane_type_name[RB_LANE_NTYPE] = {
    "none",    "driving", "shoulder", "border",     "sidewalk", "biking",
    "parking", "median",  "stop",     "restricted", "curb",     "other"};

enum { G_LINE, G_ARC, G_SPIRAL, G_PPOLY };

typedef struct poly {
    double s, a, b, c, d; /* a + b ds + c ds^2 + d ds^3, ds = s - s0 */
} poly;

typedef struct geom {
    int type;
    double s, x, y, hdg, len;
    double k0, k1;             /* arc: k0; spiral: curvature at start and end */
    double u[4], v[4];         /* paramPoly3 (poly3: u = p, v = a + b p + c p^2 + d p^3) */
    double pmax;               /* p at the end (len for arcLength, 1 for normalized) */
    double ltab[PPOLY_NT + 1]; /* true arc length at p = pmax k / NT */
} geom;

typedef struct lane {
    int id, type;
    poly *w;
    int nw;
    double *fs, *fv; /* material: sOffset, friction */
    int nf;
} lane;

typedef struct section {
    double s;
    lane *left, *right; /* left[k]: lane k + 1; right[k]: lane -(k + 1) */
    int nl, nr;
} section;

typedef struct link {
    int kind; /* 0 none, 1 road, 2 junction */
    char id[IDLEN];
    int contact; /* 0 start, 1 end */
    int idx;     /* resolved road or junction index */
} link;

typedef struct crg_attach {
    const rb_crg *crg;
    int mode; /* 0 attached, 1 attached0, 2 genuine */
    double s0, s1, soff, toff, zoff, zscale, hoff;
} crg_attach;

typedef struct road {
    char id[IDLEN], junction[IDLEN];
    double len;
    geom *g;
    int ng;
    poly *elev, *sup, *loff;
    int ne, nsup, nloff;
    section *sec;
    int nsec;
    link pred, succ;
    crg_attach *crg;
    int ncrg;
    double halfw; /* widest reach of the lanes (m) + BAND: the index's margin */
} road;

typedef struct conn {
    int incoming, connecting, contact;
} conn;

typedef struct junction {
    char id[IDLEN];
    conn *c;
    int nc;
} junction;

typedef struct seg {
    int road;
    double s0, s1;
    double x0, y0, x1, y1; /* reference-line points at s0, s1 */
} seg;

struct rb_odr {
    road *r;
    int nr;
    junction *j;
    int nj;
    seg *seg;
    int nseg;
    /* uniform grid: cells of `cell` m over [gx0, gx0 + gnx cell) x [gy0, ...) */
    double gx0, gy0, cell;
    int gnx, gny;
    int *cstart, *cseg; /* CSR: the segments of cell c are cseg[cstart[c] .. cstart[c + 1]) */
    rb_crg **owned;
    int nowned;
    const rb_crg *fmap; /* the friction map (owned, in `owned`), NULL: none */
};

/* ---- numerics --------------------------------------------------------------------------- */

/* Fresnel integrals, after the method of Numerical Recipes (Press et al., 3rd ed., sec. 6.8):
 * the power series for |x| <= 1.5, above it the continued fraction of the complementary error
 * function erfc(z), z = sqrt(pi)/2 (1 - i) x, evaluated by the modified Lentz algorithm.
 * Relative accuracy near 1e-15 (checked in tests/test_road.c against quadrature). */
void rb_fresnel(double x, double *C, double *S)
{
    const double eps = 1e-16, fpmin = 1e-300, xmin = 1.5, pih = M_PI / 2;
    double ax = fabs(x), c, s;
    if (ax < 1e-150) {
        c = ax;
        s = 0;
    } else if (ax <= xmin) {
        /* C = sum (-1)^n (pi/2)^(2n) x^(4n+1) / ((2n)! (4n+1)),
         * S = sum (-1)^n (pi/2)^(2n+1) x^(4n+3) / ((2n+1)! (4n+3)) */
        double term = ax, sumc = ax, sums = 0, fact = pih * ax * ax;
        for (int k = 1; k < 100; k++) {
            term *= fact / k;
            double t = term / (2 * k + 1);
            if ((k / 2) % 2) t = -t;
            if (k % 2)
                sums += t;
            else
                sumc += t;
            if (fabs(t) < eps * fabs(k % 2 ? sums : sumc)) break;
        }
        c = sumc;
        s = sums;
    } else {
        /* h = continued fraction for erfc, then (C + iS) = (1 + i)/2 (1 - e^{i pi x^2/2} h') */
        double pix2 = M_PI * ax * ax;
        double br = 1.0, bi = -pix2;       /* b = 1 - i pi x^2 */
        double ccr = 1.0 / fpmin, cci = 0; /* cc */
        double den = br * br + bi * bi;
        double dr = br / den, di = -bi / den; /* d = 1 / b */
        double hr = dr, hi = di;
        int n = -1;
        for (int k = 2; k < 200; k++) {
            n += 2;
            double a = -(double)n * (n + 1);
            br += 4.0;
            /* d = 1 / (a d + b) */
            double tr = a * dr + br, ti = a * di + bi;
            den = tr * tr + ti * ti;
            dr = tr / den;
            di = -ti / den;
            /* cc = b + a / cc */
            den = ccr * ccr + cci * cci;
            double qr = a * ccr / den, qi = -a * cci / den;
            ccr = br + qr;
            cci = bi + qi;
            /* del = cc d; h *= del */
            double delr = ccr * dr - cci * di, deli = ccr * di + cci * dr;
            double nhr = hr * delr - hi * deli, nhi = hr * deli + hi * delr;
            hr = nhr;
            hi = nhi;
            if (fabs(delr - 1.0) + fabs(deli) < eps) break;
        }
        /* h *= (ax, -ax) */
        double nhr = ax * hr + ax * hi, nhi = -ax * hr + ax * hi;
        hr = nhr;
        hi = nhi;
        double er = cos(0.5 * pix2), ei = sin(0.5 * pix2);
        double mr = 1.0 - (er * hr - ei * hi), mi = -(er * hi + ei * hr);
        c = 0.5 * (mr - mi);
        s = 0.5 * (mr + mi);
    }
    if (x < 0) {
        c = -c;
        s = -s;
    }
    *C = c;
    *S = s;
}

static double poly_at(const poly *p, int n, double s, double *d1)
{
    if (n == 0) {
        if (d1) *d1 = 0;
        return 0;
    }
    int lo = 0, hi = n - 1;
    while (lo < hi) { /* the last with p.s <= s */
        int mid = (lo + hi + 1) / 2;
        if (p[mid].s <= s)
            lo = mid;
        else
            hi = mid - 1;
    }
    const poly *q = &p[lo];
    double ds = s - q->s;
    if (d1) *d1 = q->b + ds * (2 * q->c + 3 * q->d * ds);
    return q->a + ds * (q->b + ds * (q->c + ds * q->d));
}

/* |r'(p)| of a paramPoly3 */
static double pp_speed(const geom *g, double p)
{
    double du = g->u[1] + p * (2 * g->u[2] + 3 * g->u[3] * p);
    double dv = g->v[1] + p * (2 * g->v[2] + 3 * g->v[3] * p);
    return sqrt(du * du + dv * dv);
}

/* 5-point Gauss-Legendre integral of |r'| over [a, b] */
static double pp_arc(const geom *g, double a, double b)
{
    static const double x[5] = {0, -0.5384693101056831, 0.5384693101056831, -0.9061798459386640,
                                0.9061798459386640};
    static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                                0.2369268850561891, 0.2369268850561891};
    double m = 0.5 * (a + b), h = 0.5 * (b - a), sum = 0;
    for (int i = 0; i < 5; i++)
        sum += w[i] * pp_speed(g, m + h * x[i]);
    return h * sum;
}

static void pp_table(geom *g)
{
    g->ltab[0] = 0;
    for (int k = 0; k < PPOLY_NT; k++) {
        double a = g->pmax * k / PPOLY_NT, b = g->pmax * (k + 1) / PPOLY_NT;
        g->ltab[k + 1] = g->ltab[k] + pp_arc(g, a, b);
    }
}

/* the parameter p of a paramPoly3 at distance ds from its start (the true arc length scaled so
 * that ds = len is the end of the curve) */
static double pp_param(const geom *g, double ds)
{
    double L = g->ltab[PPOLY_NT];
    if (!(L > 0) || !(g->len > 0)) return 0;
    double target = ds * L / g->len;
    if (target <= 0) return 0;
    if (target >= L) return g->pmax;
    int lo = 0, hi = PPOLY_NT - 1;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (g->ltab[mid] <= target)
            lo = mid;
        else
            hi = mid - 1;
    }
    double pa = g->pmax * lo / PPOLY_NT, pb = g->pmax * (lo + 1) / PPOLY_NT;
    double la = g->ltab[lo], lb = g->ltab[lo + 1];
    double p = pa + (pb - pa) * (target - la) / (lb - la);
    for (int it = 0; it < 3; it++) {
        double sp = pp_speed(g, p);
        if (!(sp > 0)) break;
        double dp = (la + pp_arc(g, pa, p) - target) / sp;
        p -= dp;
        if (fabs(dp) < 1e-13 * (1 + g->pmax)) break;
    }
    return p;
}

/* Point, heading and curvature of geometry g at ds in [0, len] (plan view). */
static void geom_eval(const geom *g, double ds, double *x, double *y, double *hdg, double *kappa)
{
    double h0 = g->hdg, ch = cos(h0), sh = sin(h0);
    switch (g->type) {
    case G_LINE:
        *x = g->x + ds * ch;
        *y = g->y + ds * sh;
        *hdg = h0;
        *kappa = 0;
        return;
    case G_ARC: {
        double k = g->k0, a = k * ds;
        /* chord form, well conditioned for small k: local (sin a / k, (1 - cos a) / k) */
        double lx, ly;
        if (fabs(a) < 1e-6) {
            lx = ds * (1 - a * a / 6);
            ly = ds * (a / 2 - a * a * a / 24);
        } else {
            lx = sin(a) / k;
            ly = (1 - cos(a)) / k;
        }
        *x = g->x + lx * ch - ly * sh;
        *y = g->y + lx * sh + ly * ch;
        *hdg = h0 + a;
        *kappa = k;
        return;
    }
    case G_SPIRAL: {
        double cdot = (g->k1 - g->k0) / g->len;
        if (fabs(cdot) < 1e-14) { /* an arc (or a line) */
            geom a = *g;
            a.type = fabs(g->k0) > 0 ? G_ARC : G_LINE;
            geom_eval(&a, ds, x, y, hdg, kappa);
            return;
        }
        /* a piece of the standard clothoid k(sigma) = cdot sigma, from sigma0 = k0 / cdot:
         * position a (C(sigma/a), sgn S(sigma/a)), a = sqrt(pi / |cdot|), heading cdot sigma^2/2 */
        double a = sqrt(M_PI / fabs(cdot)), sg = cdot > 0 ? 1 : -1;
        double s0 = g->k0 / cdot, s1 = s0 + ds;
        double C0, S0, C1, S1;
        rb_fresnel(s0 / a, &C0, &S0);
        rb_fresnel(s1 / a, &C1, &S1);
        double dx = a * (C1 - C0), dy = sg * a * (S1 - S0);
        double th0 = 0.5 * cdot * s0 * s0;
        double c0 = cos(th0), sn0 = sin(th0);
        double lx = dx * c0 + dy * sn0, ly = -dx * sn0 + dy * c0; /* rotate by -th0 */
        *x = g->x + lx * ch - ly * sh;
        *y = g->y + lx * sh + ly * ch;
        *hdg = h0 + g->k0 * ds + 0.5 * cdot * ds * ds;
        *kappa = g->k0 + cdot * ds;
        return;
    }
    default: { /* G_PPOLY */
        double p = pp_param(g, ds);
        const double *u = g->u, *v = g->v;
        double lu = u[0] + p * (u[1] + p * (u[2] + p * u[3]));
        double lv = v[0] + p * (v[1] + p * (v[2] + p * v[3]));
        double du = u[1] + p * (2 * u[2] + 3 * u[3] * p), dv = v[1] + p * (2 * v[2] + 3 * v[3] * p);
        double ddu = 2 * u[2] + 6 * u[3] * p, ddv = 2 * v[2] + 6 * v[3] * p;
        *x = g->x + lu * ch - lv * sh;
        *y = g->y + lu * sh + lv * ch;
        *hdg = h0 + atan2(dv, du);
        double sp2 = du * du + dv * dv;
        *kappa = sp2 > 0 ? (du * ddv - dv * ddu) / (sp2 * sqrt(sp2)) : 0;
        return;
    }
    }
}

static int geom_index(const road *r, double s)
{
    int lo = 0, hi = r->ng - 1;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (r->g[mid].s <= s)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}

/* reference line of road r at s (clamped to [0, len]) */
static void ref_eval(const road *r, double s, double *x, double *y, double *hdg, double *kappa)
{
    if (s < 0) s = 0;
    if (s > r->len) s = r->len;
    const geom *g = &r->g[geom_index(r, s)];
    double ds = s - g->s;
    if (ds > g->len) ds = g->len;
    if (ds < 0) ds = 0;
    geom_eval(g, ds, x, y, hdg, kappa);
}

/* ---- lanes -------------------------------------------------------------------------------- */

static const section *section_at(const road *r, double s)
{
    if (r->nsec == 0) return NULL;
    int lo = 0, hi = r->nsec - 1;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (r->sec[mid].s <= s)
            lo = mid;
        else
            hi = mid - 1;
    }
    return &r->sec[lo];
}

static double lane_width(const lane *l, double ds)
{
    double w = poly_at(l->w, l->nw, ds, NULL);
    return w > 0 ? w : 0;
}

static double lane_friction(const lane *l, double ds)
{
    double f = 1.0;
    for (int i = 0; i < l->nf; i++)
        if (l->fs[i] <= ds) f = l->fv[i];
    return f;
}

/* lane at (r, s, t); its type and friction. 0 outside every lane. */
static int lane_at(const road *r, double s, double t, int *type, double *fric, double *inside)
{
    const section *sc = section_at(r, s);
    double tr = t - poly_at(r->loff, r->nloff, s, NULL);
    *type = RB_LANE_NONE;
    *fric = 1.0;
    if (!sc) {
        *inside = -1e9;
        return 0;
    }
    double ds = s - sc->s, edge = 0;
    /* t exactly on the centre lane goes left when there are left lanes */
    if (tr > 0 || (tr == 0 && sc->nl > 0)) {
        for (int k = 0; k < sc->nl; k++) {
            double w = lane_width(&sc->left[k], ds);
            if (tr < edge + w) {
                *type = sc->left[k].type;
                *fric = lane_friction(&sc->left[k], ds);
                *inside = 0;
                return sc->left[k].id;
            }
            edge += w;
        }
        *inside = edge - tr;
        return 0;
    }
    for (int k = 0; k < sc->nr; k++) {
        double w = lane_width(&sc->right[k], ds);
        if (-tr <= edge + w) {
            *type = sc->right[k].type;
            *fric = lane_friction(&sc->right[k], ds);
            *inside = 0;
            return sc->right[k].id;
        }
        edge += w;
    }
    *inside = edge + tr;
    return 0;
}

int rb_odr_lane_edges(const rb_odr *net, int road_i, double s, double *left, double *right, int max,
                      int *nright)
{
    *nright = 0;
    if (!net || road_i < 0 || road_i >= net->nr) return 0;
    const road *r = &net->r[road_i];
    const section *sc = section_at(r, s);
    if (!sc) return 0;
    double off = poly_at(r->loff, r->nloff, s, NULL), ds = s - sc->s, e = 0;
    int nl = 0;
    for (int k = 0; k < sc->nl && k < max; k++)
        left[nl++] = off + (e += lane_width(&sc->left[k], ds));
    e = 0;
    for (int k = 0; k < sc->nr && k < max; k++)
        right[(*nright)++] = off - (e += lane_width(&sc->right[k], ds));
    return nl;
}

int rb_odr_lane_span(const rb_odr *net, int road_i, double s, int lane_id, double *t_right,
                     double *t_left, int *type)
{
    if (!net || road_i < 0 || road_i >= net->nr || lane_id == 0) return -1;
    const road *r = &net->r[road_i];
    const section *sc = section_at(r, s);
    if (!sc) return -1;
    int side = lane_id > 0, k = (lane_id > 0 ? lane_id : -lane_id) - 1;
    if (k >= (side ? sc->nl : sc->nr)) return -1;
    const lane *ln = side ? sc->left : sc->right;
    double ds = s - sc->s, e = 0;
    for (int q = 0; q < k; q++)
        e += lane_width(&ln[q], ds);
    double off = poly_at(r->loff, r->nloff, s, NULL), w = lane_width(&ln[k], ds);
    if (side)
        *t_right = off + e, *t_left = off + e + w;
    else
        *t_left = off - e, *t_right = off - e - w;
    if (type) *type = ln[k].type;
    return ln[k].id == lane_id ? 0 : -1;
}

/* ---- surface ------------------------------------------------------------------------------ */

/* z and its partial derivatives in (s, t) from elevation, superelevation and the CRG */
static double surf_z(const rb_odr *net, const road *r, double s, double t, double x, double y,
                     double hdg, double *zs, double *zt)
{
    double de, dr;
    double e = poly_at(r->elev, r->ne, s, &de);
    double roll = poly_at(r->sup, r->nsup, s, &dr);
    double tr = tan(roll), c = cos(roll);
    double z = e + t * tr;
    *zs = de + t * dr / (c * c);
    *zt = tr;
    for (int i = 0; i < r->ncrg; i++) {
        const crg_attach *a = &r->crg[i];
        if (s < a->s0 || s > a->s1) continue;
        double cz, cu, cv;
        if (a->mode == 2) { /* genuine: the CRG on its own reference line, z replaced */
            double u, v;
            if (rb_crg_xy_to_uv(a->crg, x, y, &u, &v) != 0) continue;
            if (rb_crg_eval(a->crg, u, v, &cz, &cu, &cv) != 0) continue;
            /* the CRG's frame at u against the road's at s: rotate the gradient */
            double dphi = rb_crg_phi(a->crg, u) - hdg, cd = cos(dphi), sd = sin(dphi);
            double gx = a->zscale * (cu * cd - cv * sd), gy = a->zscale * (cu * sd + cv * cd);
            z = a->zoff + a->zscale * cz;
            *zs = gx; /* along the road's heading (t horizontal: curvature ignored here) */
            *zt = gy;
            continue;
        }
        double u = s - a->s0 + a->soff, v = t - a->toff;
        if (rb_crg_eval(a->crg, u, v, &cz, &cu, &cv) != 0) continue;
        if (a->mode == 1) { /* attached0: relative to the CRG's own reference line */
            double c0, cu0, cv0;
            if (rb_crg_eval(a->crg, u, 0, &c0, &cu0, &cv0) == 0) {
                cz -= c0;
                cu -= cu0;
            }
        }
        z += a->zoff + a->zscale * cz;
        *zs += a->zscale * cu;
        *zt += a->zscale * cv;
    }
    return z;
}

/* The friction map's value at world (x, y) where it has one (inside its grid, not NaN), else
 * the lane's friction fl. */
static double map_friction(const rb_crg *map, double x, double y, double fl)
{
    double u, v, mu, du, dv;
    int nu, nv;
    double u0, u1, v0, v1;
    if (rb_crg_xy_to_uv(map, x, y, &u, &v) != 0) return fl;
    rb_crg_extent(map, &nu, &nv, &u0, &u1, &v0, &v1);
    if (u < u0 || u > u1 || v < v0 || v > v1) return fl;
    if (rb_crg_eval(map, u, v, &mu, &du, &dv) != 0 || !isfinite(mu)) return fl;
    return mu;
}

static void fill_point(const rb_odr *net, int ri, double s, double t, double rx, double ry,
                       double hdg, double kappa, rb_odr_point *p)
{
    const road *r = &net->r[ri];
    double ch = cos(hdg), sh = sin(hdg);
    p->road = ri;
    p->s = s;
    p->t = t;
    p->x = rx - t * sh;
    p->y = ry + t * ch;
    p->heading = hdg;
    double zs, zt;
    p->z = surf_z(net, r, s, t, p->x, p->y, hdg, &zs, &zt);
    /* n = dP/ds x dP/dt, dP/ds = (A cos h, A sin h, zs), dP/dt = (-sin h, cos h, zt) */
    double A = 1 - kappa * t;
    double n0 = A * sh * zt - zs * ch, n1 = -zs * sh - A * ch * zt, n2 = A;
    double nn = sqrt(n0 * n0 + n1 * n1 + n2 * n2);
    if (n2 < 0) nn = -nn;
    p->n[0] = n0 / nn + 0.0; /* no -0 in the output */
    p->n[1] = n1 / nn + 0.0;
    p->n[2] = n2 / nn;
    double inside;
    p->lane = lane_at(r, s, t, &p->lane_type, &p->friction, &inside);
    if (net->fmap) p->friction = map_friction(net->fmap, p->x, p->y, p->friction);
}

int rb_odr_st_to_world(const rb_odr *net, int ri, double s, double t, rb_odr_point *p)
{
    if (!net || ri < 0 || ri >= net->nr) return -1;
    const road *r = &net->r[ri];
    if (s < 0) s = 0;
    if (s > r->len) s = r->len;
    double x, y, h, k;
    ref_eval(r, s, &x, &y, &h, &k);
    fill_point(net, ri, s, t, x, y, h, k, p);
    return 0;
}

/* ---- the inverse ---------------------------------------------------------------------------- */

/* closest point of road r's reference line to (x, y) starting at s: Newton on (P - c(s)) . T,
 * s kept in [0, len]. Returns s and the reference point, heading, curvature. */
static double refine(const road *r, double x, double y, double s, double *rx, double *ry,
                     double *hdg, double *kap)
{
    for (int it = 0; it < 8; it++) {
        ref_eval(r, s, rx, ry, hdg, kap);
        double ch = cos(*hdg), sh = sin(*hdg), dx = x - *rx, dy = y - *ry;
        double f = dx * ch + dy * sh, tt = -dx * sh + dy * ch;
        double fp = 1 - *kap * tt;
        if (fp < 0.2) fp = 0.2; /* far outside an arc's centre: a damped step */
        double ns = s + f / fp;
        if (ns < 0) ns = 0;
        if (ns > r->len) ns = r->len;
        double step = fabs(ns - s);
        s = ns;
        if (step < 1e-9) break;
    }
    ref_eval(r, s, rx, ry, hdg, kap);
    return s;
}

/* project (x, y) on segment k's chord: the s estimate and the squared distance */
static double seg_project(const seg *g, double x, double y, double *s)
{
    double ex = g->x1 - g->x0, ey = g->y1 - g->y0, l2 = ex * ex + ey * ey;
    double u = l2 > 0 ? ((x - g->x0) * ex + (y - g->y0) * ey) / l2 : 0;
    if (u < 0) u = 0;
    if (u > 1) u = 1;
    *s = g->s0 + u * (g->s1 - g->s0);
    double px = g->x0 + u * ex - x, py = g->y0 + u * ey - y;
    return px * px + py * py;
}

/* try road ri from s0: 0 and p filled when (x, y) is on the road (within lanes: *score = |t|;
 * in the band: *score = 1e6 + distance beyond the edge), -1 otherwise */
static int try_road(const rb_odr *net, int ri, double x, double y, double s0, double *score,
                    rb_odr_point *p)
{
    const road *r = &net->r[ri];
    double rx, ry, h, k;
    double s = refine(r, x, y, s0, &rx, &ry, &h, &k);
    double ch = cos(h), sh = sin(h), dx = x - rx, dy = y - ry;
    double along = dx * ch + dy * sh, t = -dx * sh + dy * ch;
    if (fabs(along) > 1e-6) return -1; /* beyond the road's ends */
    int type;
    double fric, inside;
    int ln = lane_at(r, s, t, &type, &fric, &inside);
    if (ln == 0 && inside < -BAND) return -1;
    *score = ln ? fabs(t) : 1e6 - inside;
    fill_point(net, ri, s, t, rx, ry, h, k, p);
    return 0;
}

int rb_odr_world_to_st(const rb_odr *net, double x, double y, rb_odr_hint *hint, rb_odr_point *p)
{
    if (!net || net->nseg == 0 || !isfinite(x) || !isfinite(y)) return -1;
    /* the hint: walk from its segment along its road to the segment whose chord is nearest */
    if (hint && hint->seg >= 0 && hint->seg < net->nseg) {
        int k = hint->seg, ri = net->seg[k].road;
        double s, best = seg_project(&net->seg[k], x, y, &s);
        for (int step = 0; step < 16; step++) {
            int moved = 0;
            for (int dk = -1; dk <= 1; dk += 2) {
                int j = k + dk;
                if (j < 0 || j >= net->nseg || net->seg[j].road != ri) continue;
                double sj, dj = seg_project(&net->seg[j], x, y, &sj);
                if (dj < best) {
                    best = dj;
                    s = sj;
                    k = j;
                    moved = 1;
                }
            }
            if (!moved) break;
        }
        double score;
        if (best < 100.0 * 100.0 && try_road(net, ri, x, y, s, &score, p) == 0 && score < 1e6) {
            hint->seg = k;
            hint->road = ri;
            return 0;
        }
    }
    double fx = floor((x - net->gx0) / net->cell), fy = floor((y - net->gy0) / net->cell);
    if (!(fx >= 0 && fy >= 0 && fx < net->gnx && fy < net->gny)) return -1;
    int cx = (int)fx, cy = (int)fy;
    int c = cy * net->gnx + cx;
    /* nearest segment of each road in the cell (roads of a cell are few: a small fixed list) */
    enum { MAXC = 16 };
    int cr[MAXC], ck[MAXC], nc = 0;
    double cd[MAXC], cs[MAXC];
    for (int i = net->cstart[c]; i < net->cstart[c + 1]; i++) {
        int k = net->cseg[i], ri = net->seg[k].road;
        double s, d = seg_project(&net->seg[k], x, y, &s);
        int j = 0;
        while (j < nc && cr[j] != ri)
            j++;
        if (j == nc) {
            if (nc == MAXC) continue;
            cr[nc] = ri;
            cd[nc] = d;
            cs[nc] = s;
            ck[nc++] = k;
        } else if (d < cd[j]) {
            cd[j] = d;
            cs[j] = s;
            ck[j] = k;
        }
    }
    double best = INFINITY;
    int found = -1;
    rb_odr_point q;
    for (int j = 0; j < nc; j++) {
        double score;
        if (try_road(net, cr[j], x, y, cs[j], &score, &q) != 0) continue;
        /* in the lanes of two roads (a junction): the one whose reference line is nearer */
        if (score < best) {
            best = score;
            found = j;
            *p = q;
        }
    }
    if (found < 0) return -1;
    if (hint) {
        hint->road = cr[found];
        hint->seg = ck[found];
    }
    return 0;
}

int rb_odr_query(const rb_odr *net, double x, double y, rb_odr_hint *hint, double *z, double n[3],
                 double *friction)
{
    rb_odr_point p;
    if (rb_odr_world_to_st(net, x, y, hint, &p) != 0) {
        *z = 0;
        n[0] = n[1] = 0;
        n[2] = 1;
        *friction = 1;
        return -1;
    }
    *z = p.z;
    n[0] = p.n[0];
    n[1] = p.n[1];
    n[2] = p.n[2];
    *friction = p.friction;
    return 0;
}

/* ---- links ------------------------------------------------------------------------------- */

int rb_odr_next(const rb_odr *net, int ri, int dir, int *contact)
{
    if (!net || ri < 0 || ri >= net->nr) return -1;
    const road *r = &net->r[ri];
    const link *l = dir > 0 ? &r->succ : &r->pred;
    if (l->kind == 1) {
        *contact = l->contact;
        return l->idx;
    }
    if (l->kind == 2 && l->idx >= 0) {
        const junction *j = &net->j[l->idx];
        for (int i = 0; i < j->nc; i++)
            if (j->c[i].incoming == ri && j->c[i].connecting >= 0) {
                *contact = j->c[i].contact;
                return j->c[i].connecting;
            }
    }
    /* a connecting road inside a junction links to its ends by road links (above) */
    return -1;
}

int rb_odr_count(const rb_odr *net)
{
    return net ? net->nr : 0;
}
const char *rb_odr_id(const rb_odr *net, int ri)
{
    return net && ri >= 0 && ri < net->nr ? net->r[ri].id : NULL;
}
int rb_odr_find(const rb_odr *net, const char *id)
{
    for (int i = 0; net && i < net->nr; i++)
        if (!strcmp(net->r[i].id, id)) return i;
    return -1;
}
double rb_odr_length(const rb_odr *net, int ri)
{
    return net && ri >= 0 && ri < net->nr ? net->r[ri].len : 0;
}

/* ---- the spatial index ---------------------------------------------------------------------- */

static int build_index(rb_odr *net, rb_error *err, const char *file)
{
    int total = 0;
    for (int i = 0; i < net->nr; i++) {
        road *r = &net->r[i];
        int n = (int)ceil(r->len / SAMPLE);
        if (n < 1) n = 1;
        if (total > MAX_SEGS - n)
            return rb_error_set(err, file, 0, 0, "the roads are longer than %d km together",
                                MAX_SEGS / 1000);
        total += n;
        /* widest reach of the lanes, sampled */
        double w = 0;
        for (int k = 0; k <= n; k++) {
            double s = r->len * k / n, L[MAX_LANE], R[MAX_LANE];
            int nrt, nl = rb_odr_lane_edges(net, i, s, L, R, MAX_LANE, &nrt);
            for (int q = 0; q < nl; q++)
                w = fmax(w, fabs(L[q]));
            for (int q = 0; q < nrt; q++)
                w = fmax(w, fabs(R[q]));
        }
        if (!(w <= MAX_REACH))
            return rb_error_set(err, file, 0, 0,
                                "road '%s': its lanes reach %g m from the reference line (at "
                                "most %g)",
                                r->id, w, MAX_REACH);
        r->halfw = w + BAND;
    }
    net->seg = calloc(total ? total : 1, sizeof *net->seg);
    if (!net->seg) return rb_error_set(err, file, 0, 0, "out of memory");
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
    int ns = 0;
    for (int i = 0; i < net->nr; i++) {
        road *r = &net->r[i];
        int n = (int)ceil(r->len / SAMPLE);
        if (n < 1) n = 1;
        double px, py, h, k;
        ref_eval(r, 0, &px, &py, &h, &k);
        for (int q = 0; q < n; q++) {
            seg *g = &net->seg[ns++];
            g->road = i;
            g->s0 = r->len * q / n;
            g->s1 = r->len * (q + 1) / n;
            g->x0 = px;
            g->y0 = py;
            ref_eval(r, g->s1, &px, &py, &h, &k);
            g->x1 = px;
            g->y1 = py;
            if (!isfinite(px) || !isfinite(py) || fabs(px) > 1e8 || fabs(py) > 1e8)
                return rb_error_set(err, file, 0, 0,
                                    "road '%s' reaches (%g, %g) at s = %g: not a finite point "
                                    "within 100000 km",
                                    r->id, px, py, g->s1);
            double m = r->halfw + SAMPLE; /* chord sagitta is far below 1 m at 1 m samples */
            xmin = fmin(xmin, fmin(g->x0, g->x1) - m);
            xmax = fmax(xmax, fmax(g->x0, g->x1) + m);
            ymin = fmin(ymin, fmin(g->y0, g->y1) - m);
            ymax = fmax(ymax, fmax(g->y0, g->y1) + m);
        }
    }
    net->nseg = ns;
    if (ns == 0) return 0;
    net->gx0 = xmin;
    net->gy0 = ymin;
    double reach = 0;
    for (int i = 0; i < net->nr; i++)
        reach = fmax(reach, net->r[i].halfw);
    net->cell = fmax(CELL, reach / 4);
    double nx, ny;
    for (;;) {
        nx = ceil((xmax - xmin) / net->cell) + 1;
        ny = ceil((ymax - ymin) / net->cell) + 1;
        if (nx * ny <= MAX_CELLS) break;
        net->cell *= 2;
    }
    net->gnx = (int)nx;
    net->gny = (int)ny;
    int nc = net->gnx * net->gny;
    net->cstart = calloc((size_t)nc + 1, sizeof(int));
    if (!net->cstart) return rb_error_set(err, file, 0, 0, "out of memory");
    /* two passes: count, then fill (the count bounded first) */
    double entries = 0;
    for (int q = 0; q < ns; q++) {
        const seg *g = &net->seg[q];
        double m = net->r[g->road].halfw + SAMPLE;
        entries += (floor((fabs(g->x1 - g->x0) + 2 * m) / net->cell) + 2) *
                   (floor((fabs(g->y1 - g->y0) + 2 * m) / net->cell) + 2);
    }
    if (entries > MAX_ENTRIES)
        return rb_error_set(err, file, 0, 0, "the road network is too large for the index");
    for (int pass = 0; pass < 2; pass++) {
        int *fill = NULL;
        if (pass == 1) {
            for (int c = 0; c < nc; c++)
                net->cstart[c + 1] += net->cstart[c];
            net->cseg = malloc(((size_t)net->cstart[nc] + 1) * sizeof(int));
            fill = calloc((size_t)nc, sizeof(int));
            if (!net->cseg || !fill) {
                free(fill);
                return rb_error_set(err, file, 0, 0, "out of memory");
            }
        }
        for (int q = 0; q < ns; q++) {
            const seg *g = &net->seg[q];
            double m = net->r[g->road].halfw + SAMPLE;
            int x0 = (int)floor((fmin(g->x0, g->x1) - m - net->gx0) / net->cell);
            int x1 = (int)floor((fmax(g->x0, g->x1) + m - net->gx0) / net->cell);
            int y0 = (int)floor((fmin(g->y0, g->y1) - m - net->gy0) / net->cell);
            int y1 = (int)floor((fmax(g->y0, g->y1) + m - net->gy0) / net->cell);
            for (int cy = y0 < 0 ? 0 : y0; cy <= y1 && cy < net->gny; cy++)
                for (int cx = x0 < 0 ? 0 : x0; cx <= x1 && cx < net->gnx; cx++) {
                    int c = cy * net->gnx + cx;
                    if (pass == 0)
                        net->cstart[c + 1]++;
                    else
                        net->cseg[net->cstart[c] + fill[c]++] = q;
                }
        }
        free(fill);
    }
    return 0;
}

/* ---- the reader ----------------------------------------------------------------------------- */

typedef struct rd {
    const char *file;
    rb_error *err;
} rd;

static int fail(rd *R, const xmlNode *n, const char *fmt, const char *a, const char *b)
{
    char msg[400];
    snprintf(msg, sizeof msg, fmt, a ? a : "", b ? b : "");
    return rb_error_set(R->err, R->file, n ? (int)xmlGetLineNo(n) : 0, 0, "%s", msg);
}

static int is(const xmlNode *n, const char *name)
{
    return n->type == XML_ELEMENT_NODE && !strcmp((const char *)n->name, name);
}

/* a numeric attribute: required (need) or *out = def when absent */
static int num(rd *R, const xmlNode *n, const char *name, int need, double def, double *out)
{
    xmlChar *v = xmlGetProp(n, (const xmlChar *)name);
    if (!v) {
        if (need) return fail(R, n, "<%s> has no attribute '%s'", (const char *)n->name, name);
        *out = def;
        return 0;
    }
    char *end;
    errno = 0;
    double d = strtod((const char *)v, &end);
    while (*end == ' ' || *end == '\t')
        end++;
    int bad = errno == ERANGE || end == (char *)v || *end || !isfinite(d);
    if (bad) {
        char msg[300];
        snprintf(msg, sizeof msg, "<%s %s=\"%.60s\">: not a finite number", (const char *)n->name,
                 name, (const char *)v);
        xmlFree(v);
        return rb_error_set(R->err, R->file, (int)xmlGetLineNo(n), 0, "%s", msg);
    }
    xmlFree(v);
    *out = d;
    return 0;
}

static void str(const xmlNode *n, const char *name, char *out, size_t len)
{
    xmlChar *v = xmlGetProp(n, (const xmlChar *)name);
    out[0] = 0;
    if (v) {
        snprintf(out, len, "%s", (const char *)v);
        xmlFree(v);
    }
}

static int read_poly(rd *R, const xmlNode *n, const char *s_name, poly *p)
{
    if (num(R, n, s_name, 1, 0, &p->s) || num(R, n, "a", 1, 0, &p->a) ||
        num(R, n, "b", 1, 0, &p->b) || num(R, n, "c", 1, 0, &p->c) || num(R, n, "d", 1, 0, &p->d))
        return -1;
    return 0;
}

/* grow *a (of *n elements of size sz) by one zeroed element; NULL when out of memory */
static void *push(void *pa, int *n, size_t sz)
{
    void **a = pa;
    void *q = realloc(*a, (size_t)(*n + 1) * sz);
    if (!q) return NULL;
    *a = q;
    char *e = (char *)q + (size_t)*n * sz;
    memset(e, 0, sz);
    (*n)++;
    return e;
}

#define PUSH(arr, cnt) push(&(arr), &(cnt), sizeof *(arr))
#define OOM(R, n)      fail((R), (n), "out of memory%s%s", NULL, NULL)

/* polys read in file order must increase in s */
static int check_order(rd *R, const xmlNode *n, const poly *p, int np, const char *what)
{
    if (np >= 2 && p[np - 1].s < p[np - 2].s)
        return fail(R, n, "<%s>: s decreases (the records of %s must be in increasing s)",
                    (const char *)n->name, what);
    return 0;
}

static int read_geometry(rd *R, const xmlNode *n, road *r)
{
    geom *g = PUSH(r->g, r->ng);
    if (!g) return OOM(R, n);
    if (num(R, n, "s", 1, 0, &g->s) || num(R, n, "x", 1, 0, &g->x) || num(R, n, "y", 1, 0, &g->y) ||
        num(R, n, "hdg", 1, 0, &g->hdg) || num(R, n, "length", 1, 0, &g->len))
        return -1;
    if (!(g->len >= 0)) return fail(R, n, "<geometry length>: negative length%s%s", NULL, NULL);
    if (r->ng >= 2 && g->s < r->g[r->ng - 2].s)
        return fail(R, n, "<geometry>: s decreases (geometries must be in increasing s)%s%s", NULL,
                    NULL);
    const xmlNode *c = n->children;
    while (c && c->type != XML_ELEMENT_NODE)
        c = c->next;
    if (!c)
        return fail(R, n, "<geometry> has no shape (line, arc, spiral, poly3, paramPoly3)%s%s",
                    NULL, NULL);
    if (is(c, "line")) {
        g->type = G_LINE;
    } else if (is(c, "arc")) {
        g->type = G_ARC;
        if (num(R, c, "curvature", 1, 0, &g->k0)) return -1;
        if (g->k0 == 0) g->type = G_LINE;
    } else if (is(c, "spiral")) {
        g->type = G_SPIRAL;
        if (num(R, c, "curvStart", 1, 0, &g->k0) || num(R, c, "curvEnd", 1, 0, &g->k1)) return -1;
        if (!(g->len > 0)) g->type = G_LINE;
    } else if (is(c, "poly3")) {
        g->type = G_PPOLY;
        if (num(R, c, "a", 1, 0, &g->v[0]) || num(R, c, "b", 1, 0, &g->v[1]) ||
            num(R, c, "c", 1, 0, &g->v[2]) || num(R, c, "d", 1, 0, &g->v[3]))
            return -1;
        g->u[1] = 1;
        /* u runs along the start heading: the curve ends where its arc length is len */
        double lo = 0, hi = g->len;
        g->pmax = hi;
        pp_table(g);
        while (g->ltab[PPOLY_NT] < g->len && hi < 1e7) { /* bracket */
            lo = hi;
            hi *= 2;
            if (hi == 0) break;
            g->pmax = hi;
            pp_table(g);
        }
        for (int it = 0; it < 60 && hi > 0; it++) {
            g->pmax = 0.5 * (lo + hi);
            pp_table(g);
            if (g->ltab[PPOLY_NT] < g->len)
                lo = g->pmax;
            else
                hi = g->pmax;
        }
        g->pmax = hi;
    } else if (is(c, "paramPoly3")) {
        g->type = G_PPOLY;
        const char *k[8] = {"aU", "bU", "cU", "dU", "aV", "bV", "cV", "dV"};
        for (int i = 0; i < 4; i++)
            if (num(R, c, k[i], 1, 0, &g->u[i]) || num(R, c, k[4 + i], 1, 0, &g->v[i])) return -1;
        char pr[32];
        str(c, "pRange", pr, sizeof pr);
        if (!pr[0] || !strcmp(pr, "arcLength"))
            g->pmax = g->len;
        else if (!strcmp(pr, "normalized"))
            g->pmax = 1;
        else
            return fail(R, c, "<paramPoly3 pRange=\"%s\">: expected arcLength or normalized%s", pr,
                        NULL);
    } else {
        return fail(R, c, "<geometry>: unknown shape <%s>%s", (const char *)c->name, NULL);
    }
    if (g->type == G_PPOLY) pp_table(g);
    return 0;
}

static int lane_type_of(const char *s)
{
    static const struct {
        const char *n;
        int t;
    } map[] = {{"none", RB_LANE_NONE},
               {"driving", RB_LANE_DRIVING},
               {"shoulder", RB_LANE_SHOULDER},
               {"border", RB_LANE_BORDER},
               {"sidewalk", RB_LANE_SIDEWALK},
               {"walking", RB_LANE_SIDEWALK},
               {"biking", RB_LANE_BIKING},
               {"bidirectional", RB_LANE_DRIVING},
               {"entry", RB_LANE_DRIVING},
               {"exit", RB_LANE_DRIVING},
               {"onRamp", RB_LANE_DRIVING},
               {"offRamp", RB_LANE_DRIVING},
               {"connectingRamp", RB_LANE_DRIVING},
               {"parking", RB_LANE_PARKING},
               {"median", RB_LANE_MEDIAN},
               {"stop", RB_LANE_STOP},
               {"restricted", RB_LANE_RESTRICTED},
               {"curb", RB_LANE_CURB}};
    for (size_t i = 0; i < sizeof map / sizeof map[0]; i++)
        if (!strcmp(s, map[i].n)) return map[i].t;
    return RB_LANE_OTHER;
}

static int read_lane(rd *R, const xmlNode *n, lane *l, int side)
{
    double id;
    if (num(R, n, "id", 1, 0, &id)) return -1;
    if (!(fabs(id) <= 1000))
        return fail(R, n, "<lane id>: expected an integer within +-1000%s%s", NULL, NULL);
    l->id = (int)id;
    if (l->id != id || (side > 0 && l->id <= 0) || (side < 0 && l->id >= 0))
        return fail(R, n, "<lane id>: a %s lane needs an id %s", side > 0 ? "left" : "right",
                    side > 0 ? "> 0" : "< 0");
    char ty[64];
    str(n, "type", ty, sizeof ty);
    l->type = ty[0] ? lane_type_of(ty) : RB_LANE_NONE;
    for (const xmlNode *c = n->children; c; c = c->next) {
        if (is(c, "width")) {
            poly *p = PUSH(l->w, l->nw);
            if (!p) return OOM(R, c);
            if (read_poly(R, c, "sOffset", p) || check_order(R, c, l->w, l->nw, "a lane's widths"))
                return -1;
        } else if (is(c, "border")) {
            return fail(R, c,
                        "<lane><border>: lanes given by their borders are not read (give "
                        "<width>)%s%s",
                        NULL, NULL);
        } else if (is(c, "material")) {
            double so, f;
            if (num(R, c, "sOffset", 0, 0, &so) || num(R, c, "friction", 0, 1.0, &f)) return -1;
            if (!(f >= 0) || f > 10)
                return fail(R, c, "<material friction>: expected a value in [0, 10]%s%s", NULL,
                            NULL);
            int nf0 = l->nf;
            double *fs = realloc(l->fs, (size_t)(nf0 + 1) * sizeof *fs);
            if (!fs) return OOM(R, c);
            l->fs = fs;
            double *fv = realloc(l->fv, (size_t)(nf0 + 1) * sizeof *fv);
            if (!fv) return OOM(R, c);
            l->fv = fv;
            l->fs[nf0] = so;
            l->fv[nf0] = f;
            l->nf++;
        }
    }
    if (l->nw == 0) {
        char ids[32];
        snprintf(ids, sizeof ids, "%d", l->id);
        return fail(R, n, "<lane id=\"%s\"> has no <width>%s", ids, NULL);
    }
    return 0;
}

static int cmp_left(const void *a, const void *b)
{
    return ((const lane *)a)->id - ((const lane *)b)->id;
}
static int cmp_right(const void *a, const void *b)
{
    return ((const lane *)b)->id - ((const lane *)a)->id;
}

static int read_lanes(rd *R, const xmlNode *n, road *r)
{
    for (const xmlNode *c = n->children; c; c = c->next) {
        if (is(c, "laneOffset")) {
            poly *p = PUSH(r->loff, r->nloff);
            if (!p) return OOM(R, c);
            if (read_poly(R, c, "s", p) || check_order(R, c, r->loff, r->nloff, "laneOffset"))
                return -1;
        } else if (is(c, "laneSection")) {
            section *sc = PUSH(r->sec, r->nsec);
            if (!sc) return OOM(R, c);
            if (num(R, c, "s", 1, 0, &sc->s)) return -1;
            if (r->nsec >= 2 && sc->s < r->sec[r->nsec - 2].s)
                return fail(R, c, "<laneSection>: s decreases%s%s", NULL, NULL);
            for (const xmlNode *side = c->children; side; side = side->next) {
                int sd = is(side, "left") ? 1 : is(side, "right") ? -1 : is(side, "center") ? 0 : 2;
                if (sd == 2) continue;
                for (const xmlNode *ln = side->children; ln; ln = ln->next) {
                    if (!is(ln, "lane")) continue;
                    if (sd == 0) continue; /* the centre lane has no width */
                    if ((sd > 0 ? sc->nl : sc->nr) >= MAX_LANE)
                        return fail(R, ln, "<laneSection>: more than 64 lanes on one side%s%s",
                                    NULL, NULL);
                    lane *l = sd > 0 ? PUSH(sc->left, sc->nl) : PUSH(sc->right, sc->nr);
                    if (!l) return OOM(R, ln);
                    if (read_lane(R, ln, l, sd)) return -1;
                }
            }
            if (sc->nl > 1) qsort(sc->left, (size_t)sc->nl, sizeof *sc->left, cmp_left);
            if (sc->nr > 1) qsort(sc->right, (size_t)sc->nr, sizeof *sc->right, cmp_right);
            for (int k = 0; k < sc->nl; k++)
                if (sc->left[k].id != k + 1)
                    return fail(R, c,
                                "<laneSection>: the left lanes are not numbered 1, 2, ...%s%s",
                                NULL, NULL);
            for (int k = 0; k < sc->nr; k++)
                if (sc->right[k].id != -(k + 1))
                    return fail(R, c,
                                "<laneSection>: the right lanes are not numbered -1, -2, ...%s%s",
                                NULL, NULL);
        }
    }
    return 0;
}

static int read_link(rd *R, const xmlNode *n, link *l)
{
    char ty[32], cp[32];
    str(n, "elementType", ty, sizeof ty);
    str(n, "elementId", l->id, sizeof l->id);
    str(n, "contactPoint", cp, sizeof cp);
    if (!l->id[0]) return fail(R, n, "<%s> has no elementId%s", (const char *)n->name, NULL);
    if (!strcmp(ty, "road"))
        l->kind = 1;
    else if (!strcmp(ty, "junction"))
        l->kind = 2;
    else
        return fail(R, n, "<%s elementType=\"%s\">: expected road or junction",
                    (const char *)n->name, ty);
    if (l->kind == 1) {
        if (!strcmp(cp, "start"))
            l->contact = 0;
        else if (!strcmp(cp, "end"))
            l->contact = 1;
        else
            return fail(R, n, "<%s contactPoint=\"%s\">: expected start or end",
                        (const char *)n->name, cp);
    }
    l->idx = -1;
    return 0;
}

static int read_road(rd *R, const xmlNode *n, rb_odr *net, const char *dir)
{
    road *r = PUSH(net->r, net->nr);
    if (!r) return OOM(R, n);
    str(n, "id", r->id, sizeof r->id);
    str(n, "junction", r->junction, sizeof r->junction);
    if (!r->id[0]) return fail(R, n, "<road> has no id%s%s", NULL, NULL);
    for (int i = 0; i < net->nr - 1; i++)
        if (!strcmp(net->r[i].id, r->id))
            return fail(R, n, "<road id=\"%s\">: a second road of that id%s", r->id, NULL);
    if (num(R, n, "length", 1, 0, &r->len)) return -1;
    if (!(r->len > 0) || r->len > MAX_ROAD)
        return fail(R, n, "<road id=\"%s\" length>: expected > 0 and at most 1000 km%s", r->id,
                    NULL);
    int have_pv = 0;
    for (const xmlNode *c = n->children; c; c = c->next) {
        if (is(c, "link")) {
            for (const xmlNode *l = c->children; l; l = l->next) {
                if (is(l, "predecessor") && read_link(R, l, &r->pred)) return -1;
                if (is(l, "successor") && read_link(R, l, &r->succ)) return -1;
            }
        } else if (is(c, "planView")) {
            have_pv = 1;
            for (const xmlNode *g = c->children; g; g = g->next)
                if (is(g, "geometry") && read_geometry(R, g, r)) return -1;
        } else if (is(c, "elevationProfile")) {
            for (const xmlNode *e = c->children; e; e = e->next)
                if (is(e, "elevation")) {
                    poly *p = PUSH(r->elev, r->ne);
                    if (!p) return OOM(R, e);
                    if (read_poly(R, e, "s", p) || check_order(R, e, r->elev, r->ne, "elevation"))
                        return -1;
                }
        } else if (is(c, "lateralProfile")) {
            for (const xmlNode *e = c->children; e; e = e->next)
                if (is(e, "superelevation")) {
                    poly *p = PUSH(r->sup, r->nsup);
                    if (!p) return OOM(R, e);
                    if (read_poly(R, e, "s", p) ||
                        check_order(R, e, r->sup, r->nsup, "superelevation"))
                        return -1;
                }
        } else if (is(c, "lanes")) {
            if (read_lanes(R, c, r)) return -1;
        } else if (is(c, "surface")) {
            for (const xmlNode *e = c->children; e; e = e->next) {
                if (!is(e, "CRG")) continue;
                char file[1024], mode[32], path[2048];
                str(e, "file", file, sizeof file);
                str(e, "mode", mode, sizeof mode);
                if (!file[0]) return fail(R, e, "<CRG> has no file%s%s", NULL, NULL);
                crg_attach *a = PUSH(r->crg, r->ncrg);
                if (!a) return OOM(R, e);
                if (!mode[0] || !strcmp(mode, "attached"))
                    a->mode = 0;
                else if (!strcmp(mode, "attached0"))
                    a->mode = 1;
                else if (!strcmp(mode, "genuine"))
                    a->mode = 2;
                else
                    return fail(R, e,
                                "<CRG mode=\"%s\">: expected attached, attached0 or genuine%s",
                                mode, NULL);
                if (num(R, e, "sStart", 0, 0, &a->s0) || num(R, e, "sEnd", 0, r->len, &a->s1) ||
                    num(R, e, "sOffset", 0, 0, &a->soff) || num(R, e, "tOffset", 0, 0, &a->toff) ||
                    num(R, e, "zOffset", 0, 0, &a->zoff) || num(R, e, "zScale", 0, 1, &a->zscale) ||
                    num(R, e, "hOffset", 0, 0, &a->hoff))
                    return -1;
                char ori[16];
                str(e, "orientation", ori, sizeof ori);
                if (ori[0] && strcmp(ori, "same"))
                    return fail(R, e, "<CRG orientation=\"%s\">: only \"same\" is read%s", ori,
                                NULL);
                if (file[0] == '/' || !dir[0])
                    snprintf(path, sizeof path, "%s", file);
                else
                    snprintf(path, sizeof path, "%s/%s", dir, file);
                rb_error ce;
                rb_crg *crg = rb_crg_load(path, &ce);
                if (!crg) {
                    char buf[300];
                    rb_error_str(&ce, buf, sizeof buf);
                    return fail(R, e, "<CRG file=\"%s\">: %s", file, buf);
                }
                rb_crg **o = realloc(net->owned, (size_t)(net->nowned + 1) * sizeof *o);
                if (!o) {
                    rb_crg_free(crg);
                    return OOM(R, e);
                }
                net->owned = o;
                net->owned[net->nowned++] = crg;
                a->crg = crg;
            }
        }
    }
    if (!have_pv || r->ng == 0)
        return fail(R, n, "<road id=\"%s\"> has no <planView> geometry%s", r->id, NULL);
    if (fabs(r->g[0].s) > 1e-6)
        return fail(R, n, "<road id=\"%s\">: the first geometry does not start at s = 0%s", r->id,
                    NULL);
    return 0;
}

static int read_junction(rd *R, const xmlNode *n, rb_odr *net)
{
    junction *j = PUSH(net->j, net->nj);
    if (!j) return OOM(R, n);
    str(n, "id", j->id, sizeof j->id);
    if (!j->id[0]) return fail(R, n, "<junction> has no id%s%s", NULL, NULL);
    for (const xmlNode *c = n->children; c; c = c->next) {
        if (!is(c, "connection")) continue;
        char inc[IDLEN], con[IDLEN], cp[16];
        str(c, "incomingRoad", inc, sizeof inc);
        str(c, "connectingRoad", con, sizeof con);
        str(c, "contactPoint", cp, sizeof cp);
        if (!inc[0] || !con[0])
            return fail(R, c, "<connection> needs incomingRoad and connectingRoad%s%s", NULL, NULL);
        conn *k = PUSH(j->c, j->nc);
        if (!k) return OOM(R, c);
        k->incoming = rb_odr_find(net, inc);
        k->connecting = rb_odr_find(net, con);
        if (k->incoming < 0 || k->connecting < 0)
            return fail(R, c, "<connection>: no road '%s' in the file%s",
                        k->incoming < 0 ? inc : con, NULL);
        if (!strcmp(cp, "start"))
            k->contact = 0;
        else if (!strcmp(cp, "end"))
            k->contact = 1;
        else
            return fail(R, c, "<connection contactPoint=\"%s\">: expected start or end%s", cp,
                        NULL);
    }
    return 0;
}

static void free_net(rb_odr *net)
{
    if (!net) return;
    for (int i = 0; i < net->nr; i++) {
        road *r = &net->r[i];
        free(r->g);
        free(r->elev);
        free(r->sup);
        free(r->loff);
        free(r->crg);
        for (int k = 0; k < r->nsec; k++) {
            section *sc = &r->sec[k];
            for (int q = 0; q < sc->nl; q++) {
                free(sc->left[q].w);
                free(sc->left[q].fs);
                free(sc->left[q].fv);
            }
            for (int q = 0; q < sc->nr; q++) {
                free(sc->right[q].w);
                free(sc->right[q].fs);
                free(sc->right[q].fv);
            }
            free(sc->left);
            free(sc->right);
        }
        free(r->sec);
    }
    for (int i = 0; i < net->nj; i++)
        free(net->j[i].c);
    for (int i = 0; i < net->nowned; i++)
        rb_crg_free(net->owned[i]);
    free(net->owned);
    free(net->j);
    free(net->r);
    free(net->seg);
    free(net->cstart);
    free(net->cseg);
    free(net);
}

void rb_odr_free(rb_odr *net)
{
    free_net(net);
}

void rb_odr_attach_crg(rb_odr *net, rb_crg *crg)
{
    if (!net || !crg) return;
    rb_crg **o = realloc(net->owned, (size_t)(net->nowned + 1) * sizeof *o);
    if (!o) {
        rb_crg_free(crg);
        return;
    }
    net->owned = o;
    net->owned[net->nowned++] = crg;
    for (int i = 0; i < net->nr; i++) {
        road *r = &net->r[i];
        crg_attach *a = PUSH(r->crg, r->ncrg);
        if (!a) return;
        a->crg = crg;
        a->mode = 0;
        a->s0 = 0;
        a->s1 = r->len;
        a->zscale = 1;
    }
}

int rb_odr_set_friction_map(rb_odr *net, rb_crg *map, const char *name, rb_error *err)
{
    if (!net || !map) return rb_error_set(err, name, 0, 0, "no network or no map");
    if (rb_crg_curved(map)) {
        rb_crg_free(map);
        return rb_error_set(err, name, 0, 0,
                            "friction map: its reference line must be straight (no 'reference "
                            "line phi' channel; REFERENCE_LINE_START_PHI turns it): a curved one "
                            "would cost a search along it in every tire's query");
    }
    int nu, nv;
    double u0, u1, v0, v1;
    rb_crg_extent(map, &nu, &nv, &u0, &u1, &v0, &v1);
    for (int i = 0; i < nu; i++)
        for (int j = 0; j < nv; j++) {
            double mu = rb_crg_grid(map, i, j);
            if (!isnan(mu) && !(mu >= 0 && mu <= 10)) {
                char m[300];
                snprintf(m, sizeof m,
                         "friction map: %g at row %d (u = %g m), column %d (v = %g m): a "
                         "friction coefficient is in [0, 10] (NaN: the lane's)",
                         mu, i + 1, u0 + (u1 - u0) * (nu > 1 ? (double)i / (nu - 1) : 0), j + 1,
                         v0 + (v1 - v0) * (nv > 1 ? (double)j / (nv - 1) : 0));
                rb_crg_free(map);
                return rb_error_set(err, name, 0, 0, "%s", m);
            }
        }
    rb_crg **o = realloc(net->owned, (size_t)(net->nowned + 1) * sizeof *o);
    if (!o) {
        rb_crg_free(map);
        return rb_error_set(err, name, 0, 0, "out of memory");
    }
    net->owned = o;
    net->owned[net->nowned++] = map;
    net->fmap = map;
    return 0;
}

static int resolve(rd *R, rb_odr *net, const xmlNode *root)
{
    for (int i = 0; i < net->nr; i++) {
        road *r = &net->r[i];
        link *ls[2] = {&r->pred, &r->succ};
        for (int k = 0; k < 2; k++) {
            link *l = ls[k];
            if (l->kind == 1) {
                l->idx = rb_odr_find(net, l->id);
                if (l->idx < 0)
                    return fail(R, root, "road '%s' links to a road '%s' the file does not have",
                                r->id, l->id);
            } else if (l->kind == 2) {
                l->idx = -1;
                for (int j = 0; j < net->nj; j++)
                    if (!strcmp(net->j[j].id, l->id)) l->idx = j;
                if (l->idx < 0)
                    return fail(R, root,
                                "road '%s' links to a junction '%s' the file does not have", r->id,
                                l->id);
            }
        }
    }
    return 0;
}

static rb_odr *load_doc(xmlDoc *doc, const char *name, rb_error *err)
{
    rd R = {name, err};
    xmlNode *root = xmlDocGetRootElement(doc);
    if (!root || !is(root, "OpenDRIVE")) {
        fail(&R, root, "the root element is <%s>, not <OpenDRIVE>%s",
             root ? (const char *)root->name : "", NULL);
        return NULL;
    }
    rb_odr *net = calloc(1, sizeof *net);
    if (!net) {
        rb_error_set(err, name, 0, 0, "out of memory");
        return NULL;
    }
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", name);
    char *slash = strrchr(dir, '/');
    if (slash)
        *slash = 0;
    else
        dir[0] = 0;
    int have_header = 0;
    for (const xmlNode *c = root->children; c; c = c->next) {
        if (is(c, "header")) {
            double maj, min;
            if (num(&R, c, "revMajor", 1, 0, &maj) || num(&R, c, "revMinor", 1, 0, &min)) goto bad;
            if (maj != 1 || min < 4) {
                char v[32];
                snprintf(v, sizeof v, "%g.%g", maj, min);
                fail(&R, c, "<header>: OpenDRIVE %s is not read (1.4 to 1.8)%s", v, NULL);
                goto bad;
            }
            have_header = 1;
        }
    }
    if (!have_header) {
        fail(&R, root, "<OpenDRIVE> has no <header>%s%s", NULL, NULL);
        goto bad;
    }
    for (const xmlNode *c = root->children; c; c = c->next)
        if (is(c, "road") && read_road(&R, c, net, dir)) goto bad;
    for (const xmlNode *c = root->children; c; c = c->next)
        if (is(c, "junction") && read_junction(&R, c, net)) goto bad;
    if (net->nr == 0) {
        fail(&R, root, "<OpenDRIVE> has no <road>%s%s", NULL, NULL);
        goto bad;
    }
    if (resolve(&R, net, root) || build_index(net, err, name)) goto bad;
    return net;
bad:
    free_net(net);
    return NULL;
}

rb_odr *rb_odr_load_mem(const char *buf, size_t len, const char *name, rb_error *err)
{
    if (len > MAX_FILE || len > (size_t)0x7fffffff) {
        rb_error_set(err, name, 0, 0, "larger than %u MB", MAX_FILE >> 20);
        return NULL;
    }
    xmlParserCtxt *ctx = xmlNewParserCtxt();
    if (!ctx) {
        rb_error_set(err, name, 0, 0, "out of memory");
        return NULL;
    }
    xmlDoc *doc = xmlCtxtReadMemory(ctx, buf, (int)len, name, NULL,
                                    XML_PARSE_NONET | XML_PARSE_NOERROR | XML_PARSE_NOWARNING |
                                        XML_PARSE_NOBLANKS);
    if (!doc) {
        const xmlError *e = xmlCtxtGetLastError(ctx);
        char msg[400];
        snprintf(msg, sizeof msg, "%s", e && e->message ? e->message : "not XML");
        size_t n = strlen(msg);
        while (n && (msg[n - 1] == '\n' || msg[n - 1] == ' '))
            msg[--n] = 0;
        rb_error_set(err, name, e ? e->line : 0, e ? e->int2 : 0, "XML: %s", msg);
        xmlFreeParserCtxt(ctx);
        return NULL;
    }
    rb_odr *net = load_doc(doc, name, err);
    xmlFreeDoc(doc);
    xmlFreeParserCtxt(ctx);
    return net;
}

rb_odr *rb_odr_load(const char *path, rb_error *err)
{
    const char *why = NULL;
    size_t n = 0;
    char *buf = rb_file_read_all(path, MAX_FILE, &n, &why);
    if (!buf) {
        rb_error_set(err, path, 0, 0, "cannot read: %s", why ? why : "unknown");
        return NULL;
    }
    rb_odr *net = rb_odr_load_mem(buf, n, path, err);
    free(buf);
    return net;
}
