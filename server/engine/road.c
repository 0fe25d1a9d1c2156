/* road.c: rigid road surface z(x, y): base height, optional PCHIP profile table z(x) and
 * 1 - cos / half-sine bumps with smooth lateral edges (conventions in rb_tire.h).
 *
 * The PCHIP node slopes are law.c's (rb_pchip_slope, MATLAB pchip's rules). A node slope needs
 * only its two neighbouring secants, so slopes are computed on the fly: nothing to prepare,
 * nothing allocated.
 */
#include "rb.h"
#include "rb_tire.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

void rb_road_init(rb_road *r, double z0)
{
    memset(r, 0, sizeof *r);
    r->z0 = z0;
    r->mu_scale = 1.0;
}

void rb_road_free(rb_road *r)
{
    free(r->bump);
    free(r->px);
    free(r->pz);
    r->bump = NULL, r->px = r->pz = NULL;
    r->nbump = r->nprofile = 0;
}

static int fail(char *msg, size_t n, const char *what, double got)
{
    if (msg && n) snprintf(msg, n, "%s (got %.17g)", what, got);
    return -1;
}

int rb_road_check(const rb_road *r, char *msg, size_t n)
{
    if (!isfinite(r->z0)) return fail(msg, n, "road z0 must be finite", r->z0);
    if (!(r->mu_scale >= 0.0) || !isfinite(r->mu_scale))
        return fail(msg, n, "road mu_scale must be finite and >= 0", r->mu_scale);
    if (r->nprofile < 0) return fail(msg, n, "road profile size must be >= 0", r->nprofile);
    if (r->nprofile > 0 && (!r->px || !r->pz))
        return fail(msg, n, "road profile arrays missing for size", r->nprofile);
    for (int i = 0; i < r->nprofile; i++) {
        if (!isfinite(r->px[i]) || !isfinite(r->pz[i]))
            return fail(msg, n, "road profile point must be finite, index", i);
        if (i > 0 && !(r->px[i] > r->px[i - 1]))
            return fail(msg, n, "road profile x must be strictly increasing, x", r->px[i]);
    }
    if (r->nbump < 0 || (r->nbump > 0 && !r->bump))
        return fail(msg, n, "road bump list invalid, size", r->nbump);
    for (int k = 0; k < r->nbump; k++) {
        const rb_bump *b = &r->bump[k];
        if (b->shape != RB_BUMP_ONE_MINUS_COS && b->shape != RB_BUMP_HALF_SINE)
            return fail(msg, n, "bump shape unknown", b->shape);
        if (!(b->length > 0.0) || !isfinite(b->length))
            return fail(msg, n, "bump length must be > 0", b->length);
        if (!isfinite(b->x0) || !isfinite(b->height) || !isfinite(b->y_center) ||
            !isfinite(b->width))
            return fail(msg, n, "bump data must be finite, bump", k);
    }
    return 0;
}

int rb_road_set_profile(rb_road *r, int n, const double *x, const double *z)
{
    if (n < 0 || (n > 0 && (!x || !z))) return -1;
    double *px = NULL, *pz = NULL;
    if (n > 0) {
        px = malloc((size_t)n * sizeof *px);
        pz = malloc((size_t)n * sizeof *pz);
        if (!px || !pz) {
            free(px);
            free(pz);
            return -1;
        }
        memcpy(px, x, (size_t)n * sizeof *px);
        memcpy(pz, z, (size_t)n * sizeof *pz);
    }
    free(r->px);
    free(r->pz);
    r->px = px, r->pz = pz, r->nprofile = n;
    return 0;
}

int rb_road_add_bump(rb_road *r, const rb_bump *b)
{
    rb_bump *nb = realloc(r->bump, (size_t)(r->nbump + 1) * sizeof *nb);
    if (!nb) return -1;
    nb[r->nbump] = *b;
    r->bump = nb;
    r->nbump++;
    return 0;
}

int rb_road_bump_series(rb_road *r, int n, int shape, double x_first, double pitch, double length,
                        double height, double width, double y_even, double y_odd)
{
    if (n < 0) return -1;
    rb_bump *nb = NULL;
    if (n > 0) {
        nb = malloc((size_t)n * sizeof *nb);
        if (!nb) return -1;
    }
    for (int k = 0; k < n; k++) {
        nb[k] = (rb_bump){.shape = shape,
                          .x0 = x_first + pitch * k,
                          .length = length,
                          .height = height,
                          .y_center = k % 2 ? y_odd : y_even,
                          .width = width};
    }
    free(r->bump);
    r->bump = nb;
    r->nbump = n;
    return 0;
}

int rb_road_paper_bumps(rb_road *r)
{
    return rb_road_bump_series(r, 10, RB_BUMP_ONE_MINUS_COS, 6.74, 1.25, 1.0, 0.10, 0.6, -0.70,
                               0.70);
}

/* ---- profile table ------------------------------------------------------------------------- */

static double sign_of(double v)
{
    return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
}

static double profile_height(const rb_road *r, double x, double *dzdx)
{
    int n = r->nprofile;
    const double *px = r->px, *pz = r->pz;
    *dzdx = 0.0;
    if (n <= 0) return 0.0;
    if (n == 1 || x <= px[0]) return pz[0];
    if (x >= px[n - 1]) return pz[n - 1];
    int lo = 0, hi = n - 1; /* px[lo] <= x < px[hi] */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (px[mid] <= x)
            lo = mid;
        else
            hi = mid;
    }
    double h = px[hi] - px[lo], t = (x - px[lo]) / h;
    double d0 = rb_pchip_slope(px, pz, n, lo), d1 = rb_pchip_slope(px, pz, n, hi);
    double t2 = t * t, t3 = t2 * t;
    double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    double g00 = 6 * t2 - 6 * t, g10 = 3 * t2 - 4 * t + 1, g01 = -g00, g11 = 3 * t2 - 2 * t;
    *dzdx = (g00 * pz[lo] + g01 * pz[hi]) / h + g10 * d0 + g11 * d1;
    return h00 * pz[lo] + h10 * h * d0 + h01 * pz[hi] + h11 * h * d1;
}

/* ---- bumps --------------------------------------------------------------------------------- */

/* Longitudinal shape f(s) and df/dx. */
static double bump_profile(const rb_bump *b, double x, double *dfdx)
{
    double s = x - b->x0, L = b->length;
    *dfdx = 0.0;
    if (!(s > 0.0 && s < L)) return 0.0;
    double k = M_PI / L;
    if (b->shape == RB_BUMP_HALF_SINE) {
        *dfdx = b->height * k * cos(k * s);
        return b->height * sin(k * s);
    }
    *dfdx = b->height * k * sin(2.0 * k * s);
    return 0.5 * b->height * (1.0 - cos(2.0 * k * s));
}

/* Lateral factor g(y) in [0, 1] and dg/dy. */
static double bump_lateral(const rb_bump *b, double y, double *dgdy)
{
    *dgdy = 0.0;
    if (!(b->width > 0.0)) return 1.0;
    double d = y - b->y_center, u = fabs(d) - 0.5 * b->width;
    if (u <= 0.0) return 1.0;
    if (u >= RB_BUMP_EDGE) return 0.0;
    double k = M_PI / RB_BUMP_EDGE;
    *dgdy = -0.5 * k * sin(k * u) * sign_of(d);
    return 0.5 * (1.0 + cos(k * u));
}

void rb_road_height(const rb_road *r, double x, double y, double *z, double *dzdx, double *dzdy)
{
    (void)rb_road_surface(r, x, y, z, dzdx, dzdy);
}

double rb_road_surface(const rb_road *r, double x, double y, double *z, double *dzdx,
                       double *dzdy)
{
    double zx, zz = r->z0 + profile_height(r, x, &zx), zy = 0.0, mu = 1.0;
    if (r->query) {
        double qz, qn[3], qmu;
        if (r->query(r->query_ctx, x, y, &qz, qn, &qmu) == 0 && qn[2] > 0.0) {
            zz += qz;
            zx += -qn[0] / qn[2];
            zy += -qn[1] / qn[2];
            mu = qmu;
        }
    }
    for (int k = 0; k < r->nbump; k++) {
        const rb_bump *b = &r->bump[k];
        double dfdx, f = bump_profile(b, x, &dfdx);
        if (f == 0.0 && dfdx == 0.0) continue;
        double dgdy, g = bump_lateral(b, y, &dgdy);
        zz += g * f;
        zx += g * dfdx;
        zy += dgdy * f;
    }
    if (z) *z = zz;
    if (dzdx) *dzdx = zx;
    if (dzdy) *dzdy = zy;
    return mu;
}
