/* law.c: constitutive laws f(x) of bushings and force elements.
 *
 * Kinds (x is the signed deformation after the clearance, below):
 *   LINEAR  f = k x.
 *   POLY    f = sgn(x) sum_{i<ncoef} coef[i] |x|^(i+1)   (odd; f'(0) = coef[0]).
 *   PCHIP   monotone piecewise cubic Hermite through (x[i], y[i]); node slopes as MATLAB pchip:
 *           interior: weighted harmonic mean of the neighbouring secants (Fritsch-Butland
 *           weights w1 = 2h_r + h_l on the left secant, w2 = h_r + 2h_l on the right), 0 where the
 *           secants change sign or one is 0; ends: the three-point formula
 *           ((2h0 + h1) d0 - h0 d1) / (h0 + h1), set to 0 if its sign differs from d0, and to 3 d0
 *           if d0, d1 differ in sign and it exceeds 3|d0|. Two points: the line.
 *   PWL     piecewise linear.
 * Tables are C1 (PCHIP) or C0 (PWL, where f' is the slope of the segment to the right of a node,
 * and of the last segment at x[n-1]). Beyond the ends they continue as lines with the end slope
 * (PCHIP: the end node slope; PWL: the end segment slope); rb_law_eval then returns 1.
 *
 * Oddness: a table with x[0] >= 0 is odd (law->odd, set by rb_law_prepare): f(-x) = -f(x),
 * f'(-x) = f'(x), V(-x) = V(x). It must then have y[0] = 0 if x[0] = 0 (prepare rejects
 * otherwise: f would jump at 0). If x[0] > 0, f is the line from (0, 0) to (x[0], y[0]) on
 * [0, x[0]] (inside the range: not flagged); f' has a kink at x[0]. PCHIP slopes come from the
 * table alone (the end formula at x[0]), not from the mirrored data.
 *
 * Clearance gap >= 0: for gap > 0 and |x| <= gap, f = f' = c = V = 0; outside, everything is
 * evaluated at xe = x - gap sgn(x), so f is continuous at the edge and V(x) = V_law(xe). With
 * gap = 0 there is no band (f'(0) is the law's).
 *
 * Secant f(x)/x: in the piece of the table that touches x = 0 the cubic is re-expanded about 0,
 * f = a0 + a1 x + a2 x^2 + a3 x^3, so f/x = a0/x + a1 + a2 x + a3 x^2 has no cancellation; it is
 * smooth and equals f'(0) at 0 when f(0) = 0 (always so for LINEAR, POLY and odd tables; for other
 * tables when a node sits at 0 with y = 0 or the data pass through the origin). x = 0 returns
 * f'(0). The same expansion gives the energy near 0; elsewhere V = V(node) + the exact integral of
 * the piece, with V at the nodes precomputed by rb_law_prepare outwards from 0.
 *
 * Damping: PROPORTIONAL c = damp f'(x) (damp = b in s), CONSTANT c = damp; 0 inside the gap.
 *
 * law->slope (tables, rb_law_prepare): npts slopes (PCHIP: node slopes; PWL: slope of the segment
 * starting at each node, the last one repeated), then npts energies V(x[i]) = int_0^x[i] f.
 * rb_law_eval, _secant, _damping and _energy do not allocate: O(log npts) by binary search.
 * Tables must be prepared first (RB_ASSERT). rb_law_set_table replaces the law's table (the
 * old one and slope are freed, so the law must be zeroed or hold a table) and needs a new
 * prepare; rb_law_copy treats dst as raw memory.
 */
#include "rb.h"
#include "rb_pchip.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double sign_of(double v)
{
    return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
}

/* One polynomial piece of a table: f(u) = c[0] + c[1] s + c[2] s^2 + c[3] s^3, s = u - base,
 * valid on [lo, hi]. */
typedef struct table_piece {
    double base;
    double c[4];
    double lo, hi;
    int interval; /* table interval [x[i], x[i+1]], or -1 for the extrapolations/origin line */
    int node;     /* node at base whose energy V(x[node]) is stored, -1 for the origin line */
    int outside;  /* beyond the tabulated range */
} table_piece;

static void piece_interval(const rb_law *law, int i, table_piece *p)
{
    const double *x = law->x, *y = law->y, *d = law->slope;
    double h = x[i + 1] - x[i];
    p->base = x[i];
    p->lo = x[i];
    p->hi = x[i + 1];
    p->interval = i;
    p->node = i;
    p->outside = 0;
    p->c[0] = y[i];
    p->c[1] = d[i];
    if (law->kind == RB_LAW_PCHIP) {
        double secant = (y[i + 1] - y[i]) / h;
        p->c[2] = (3.0 * secant - 2.0 * d[i] - d[i + 1]) / h;
        p->c[3] = (d[i] - 2.0 * secant + d[i + 1]) / (h * h);
    } else {
        p->c[2] = p->c[3] = 0.0;
    }
}

static void piece_line(table_piece *p, double base, double value, double slope, double lo,
                       double hi, int node, int outside)
{
    p->base = base;
    p->c[0] = value;
    p->c[1] = slope;
    p->c[2] = p->c[3] = 0.0;
    p->lo = lo;
    p->hi = hi;
    p->interval = -1;
    p->node = node;
    p->outside = outside;
}

/* The piece holding u (table coordinate: |x| for odd tables). NaN lands in a line piece. */
static void piece_find(const rb_law *law, double u, table_piece *p)
{
    RB_ASSERT(law->slope != NULL); /* rb_law_prepare was not called */
    int n = law->npts;
    const double *x = law->x;
    if (u >= x[n - 1]) {
        piece_line(p, x[n - 1], law->y[n - 1], law->slope[n - 1], x[n - 1], INFINITY, n - 1,
                   u > x[n - 1]);
    } else if (u >= x[0]) {
        int lo = 0, hi = n - 1; /* x[lo] <= u < x[hi] */
        while (hi - lo > 1) {
            int mid = (lo + hi) / 2;
            if (u >= x[mid])
                lo = mid;
            else
                hi = mid;
        }
        piece_interval(law, lo, p);
    } else if (law->odd) {
        piece_line(p, 0.0, 0.0, law->y[0] / x[0], 0.0, x[0], -1, 0);
    } else {
        piece_line(p, x[0], law->y[0], law->slope[0], -INFINITY, x[0], 0, 1);
    }
}

static int piece_touches_zero(const table_piece *p)
{
    return p->lo <= 0.0 && 0.0 <= p->hi;
}

/* Coefficients of the piece about u = 0 (base 0). Exact node data when 0 is an end node. */
static void piece_about_zero(const rb_law *law, const table_piece *p, double a[4])
{
    if (p->base == 0.0) {
        memcpy(a, p->c, sizeof p->c);
    } else if (p->hi == 0.0 && p->interval >= 0) {
        /* Expand about the right node x[i+1] = 0: value y[i+1], slope d[i+1]. */
        int i = p->interval;
        const double *x = law->x, *y = law->y, *d = law->slope;
        a[0] = y[i + 1];
        a[3] = p->c[3];
        if (law->kind == RB_LAW_PCHIP) {
            double h = x[i + 1] - x[i];
            double secant = (y[i + 1] - y[i]) / h;
            a[1] = d[i + 1];
            a[2] = (d[i] + 2.0 * d[i + 1] - 3.0 * secant) / h;
        } else {
            a[1] = d[i];
            a[2] = 0.0;
        }
    } else {
        const double *c = p->c;
        double s = -p->base;
        a[0] = c[0] + s * (c[1] + s * (c[2] + s * c[3]));
        a[1] = c[1] + s * (2.0 * c[2] + 3.0 * s * c[3]);
        a[2] = c[2] + 3.0 * s * c[3];
        a[3] = c[3];
    }
}

/* int_0^s of c[0] + c[1] t + c[2] t^2 + c[3] t^3 dt. */
static double cubic_integral(const double c[4], double s)
{
    return s * (c[0] + s * (c[1] / 2.0 + s * (c[2] / 3.0 + s * c[3] / 4.0)));
}

/* Exact integral of the table over interval i. */
static double interval_integral(const rb_law *law, int i)
{
    const double *x = law->x, *y = law->y, *d = law->slope;
    double h = x[i + 1] - x[i];
    double mean = 0.5 * (y[i] + y[i + 1]);
    if (law->kind == RB_LAW_PCHIP) mean += h * (d[i] - d[i + 1]) / 12.0;
    return h * mean;
}

/* ---- evaluation of the law itself (no gap); u is the table coordinate ------------------------ */

static int table_eval(const rb_law *law, double u, double *f, double *df)
{
    table_piece p;
    piece_find(law, u, &p);
    const double *c = p.c;
    double s = u - p.base;
    *f = c[0] + s * (c[1] + s * (c[2] + s * c[3]));
    *df = c[1] + s * (2.0 * c[2] + 3.0 * s * c[3]);
    return p.outside;
}

static double table_secant(const rb_law *law, double u)
{
    table_piece p;
    piece_find(law, u, &p);
    if (piece_touches_zero(&p)) {
        double a[4];
        piece_about_zero(law, &p, a);
        if (u == 0.0) return a[1];
        return a[0] / u + a[1] + u * (a[2] + u * a[3]);
    }
    const double *c = p.c;
    double s = u - p.base;
    return (c[0] + s * (c[1] + s * (c[2] + s * c[3]))) / u;
}

static double table_energy(const rb_law *law, double u)
{
    table_piece p;
    piece_find(law, u, &p);
    if (piece_touches_zero(&p)) {
        double a[4];
        piece_about_zero(law, &p, a);
        return cubic_integral(a, u);
    }
    return law->slope[law->npts + p.node] + cubic_integral(p.c, u - p.base);
}

/* f, f' of the law without the gap. Returns the out-of-range flag. */
static int law_eval_raw(const rb_law *law, double x, double *f, double *df)
{
    switch (law->kind) {
    case RB_LAW_LINEAR:
        *f = law->k * x;
        *df = law->k;
        return 0;
    case RB_LAW_POLY: {
        double a = fabs(x), sum = 0.0, dsum = 0.0;
        for (int i = law->ncoef - 1; i >= 0; i--) {
            sum = sum * a + law->coef[i];
            dsum = dsum * a + (i + 1) * law->coef[i];
        }
        *f = x * sum; /* sgn(x) |x| sum */
        *df = dsum;
        return 0;
    }
    case RB_LAW_PCHIP:
    case RB_LAW_PWL:
        if (law->odd) {
            int outside = table_eval(law, fabs(x), f, df);
            if (x < 0.0) *f = -*f;
            return outside;
        }
        return table_eval(law, x, f, df);
    default:
        rb_assert_fail("known law kind", __func__, __FILE__, __LINE__);
    }
}

static double law_secant_raw(const rb_law *law, double x)
{
    switch (law->kind) {
    case RB_LAW_LINEAR:
        return law->k;
    case RB_LAW_POLY: {
        double a = fabs(x), sum = 0.0;
        for (int i = law->ncoef - 1; i >= 0; i--)
            sum = sum * a + law->coef[i];
        return sum;
    }
    case RB_LAW_PCHIP:
    case RB_LAW_PWL:
        return table_secant(law, law->odd ? fabs(x) : x);
    default:
        rb_assert_fail("known law kind", __func__, __FILE__, __LINE__);
    }
}

static double law_energy_raw(const rb_law *law, double x)
{
    switch (law->kind) {
    case RB_LAW_LINEAR:
        return 0.5 * law->k * x * x;
    case RB_LAW_POLY: {
        double a = fabs(x), sum = 0.0;
        for (int i = law->ncoef - 1; i >= 0; i--)
            sum = sum * a + law->coef[i] / (i + 2);
        return a * a * sum;
    }
    case RB_LAW_PCHIP:
    case RB_LAW_PWL:
        return table_energy(law, law->odd ? fabs(x) : x);
    default:
        rb_assert_fail("known law kind", __func__, __FILE__, __LINE__);
    }
}

/* gaps_closed (rb_data.gaps_closed, set by the stable-step estimate): every law evaluates as
 * if its clearance were closed, so that the estimate sees the stiffness the bushing has once
 * in contact, not the zero stiffness inside the gap where a run starts. A parameter, not a
 * global: estimating one model's data does not change how any other data evaluates. */
static inline int in_gap(const rb_law *law, double x, int gaps_closed)
{
    return !gaps_closed && law->gap > 0.0 && fabs(x) <= law->gap;
}

static inline double outside_gap(const rb_law *law, double x, int gaps_closed)
{
    return gaps_closed ? x : x - law->gap * sign_of(x);
}

/* ---- evaluation -------------------------------------------------------------------------------
 */

int rb_law_eval_gaps(const rb_law *law, double x, int gaps_closed, double *f, double *df)
{
    double value = 0.0, slope = 0.0;
    int outside = 0;
    if (!in_gap(law, x, gaps_closed))
        outside = law_eval_raw(law, outside_gap(law, x, gaps_closed), &value, &slope);
    if (f) *f = value;
    if (df) *df = slope;
    return outside;
}

double rb_law_secant_gaps(const rb_law *law, double x, int gaps_closed)
{
    if (in_gap(law, x, gaps_closed)) return 0.0;
    if (law->gap == 0.0 || gaps_closed) return law_secant_raw(law, x);
    double xe = outside_gap(law, x, 0);
    return law_secant_raw(law, xe) * (xe / x); /* |x| > gap > 0: no division by 0 */
}

double rb_law_damping_gaps(const rb_law *law, double x, int gaps_closed)
{
    if (in_gap(law, x, gaps_closed)) return 0.0;
    if (law->damping == RB_DAMP_CONSTANT) return law->damp;
    double f, df;
    law_eval_raw(law, outside_gap(law, x, gaps_closed), &f, &df);
    return law->damp * df;
}

int rb_law_eval(const rb_law *law, double x, double *f, double *df)
{
    return rb_law_eval_gaps(law, x, 0, f, df);
}

double rb_law_secant(const rb_law *law, double x)
{
    return rb_law_secant_gaps(law, x, 0);
}

double rb_law_damping(const rb_law *law, double x)
{
    return rb_law_damping_gaps(law, x, 0);
}

double rb_law_energy(const rb_law *law, double x)
{
    if (in_gap(law, x, 0)) return 0.0;
    return law_energy_raw(law, outside_gap(law, x, 0));
}

/* ---- tables: ownership ------------------------------------------------------------------------
 */

static int table_valid(int npts, const double *x, const double *y)
{
    if (npts < 2 || !x || !y) return 0;
    for (int i = 0; i < npts; i++) {
        if (!isfinite(x[i]) || !isfinite(y[i])) return 0;
        if (i > 0 && !(x[i] > x[i - 1])) return 0;
    }
    return 1;
}

static double *copy_doubles(const double *src, int n)
{
    double *dst = malloc((size_t)n * sizeof *dst);
    if (dst) memcpy(dst, src, (size_t)n * sizeof *dst);
    return dst;
}

int rb_law_set_table(rb_law *law, int npts, const double *x, const double *y)
{
    if (!table_valid(npts, x, y)) return -1;
    double *xc = copy_doubles(x, npts), *yc = copy_doubles(y, npts);
    if (!xc || !yc) {
        free(xc);
        free(yc);
        return -1;
    }
    rb_law_free_table(law);
    law->x = xc;
    law->y = yc;
    law->npts = npts;
    return 0;
}

void rb_law_free_table(rb_law *law)
{
    free(law->x);
    free(law->y);
    free(law->slope);
    law->x = law->y = law->slope = NULL;
    law->npts = 0;
    law->odd = 0;
}

int rb_law_copy(rb_law *dst, const rb_law *src)
{
    *dst = *src;
    dst->x = dst->y = dst->slope = NULL;
    if (!src->x || src->npts <= 0) return 0;
    dst->x = copy_doubles(src->x, src->npts);
    dst->y = src->y ? copy_doubles(src->y, src->npts) : NULL;
    dst->slope = src->slope ? copy_doubles(src->slope, 2 * src->npts) : NULL;
    if (!dst->x || (src->y && !dst->y) || (src->slope && !dst->slope)) {
        rb_law_free_table(dst);
        return -1;
    }
    return 0;
}

/* ---- prepare: validation, PCHIP slopes, node energies -----------------------------------------
 */

static void pchip_slopes(int n, const double *x, const double *y, double *d)
{
    for (int k = 0; k < n; k++)
        d[k] = rb_pchip_slope(x, y, n, k);
}

/* V(x[i]) = int_0^x[i] f, from the piece touching 0 outwards (no cancellation near 0). */
static void table_node_energies(rb_law *law)
{
    int n = law->npts;
    const double *x = law->x;
    double *energy = law->slope + n;
    int right = 0; /* first node with x >= 0 */
    while (right < n && x[right] < 0.0)
        right++;
    table_piece p;
    double a[4];
    if (right < n) {
        if (x[right] == 0.0) {
            energy[right] = 0.0;
        } else if (right == 0) { /* odd table: the line from the origin */
            energy[0] = 0.5 * law->y[0] * x[0];
        } else {
            piece_interval(law, right - 1, &p);
            piece_about_zero(law, &p, a);
            energy[right] = cubic_integral(a, x[right]);
        }
        for (int i = right + 1; i < n; i++)
            energy[i] = energy[i - 1] + interval_integral(law, i - 1);
    }
    int left = right - 1; /* last node with x < 0 */
    if (left >= 0) {
        if (right < n)
            piece_interval(law, left, &p);
        else
            piece_line(&p, x[n - 1], law->y[n - 1], law->slope[n - 1], x[n - 1], INFINITY, n - 1,
                       0);
        piece_about_zero(law, &p, a);
        energy[left] = cubic_integral(a, x[left]);
        for (int i = left - 1; i >= 0; i--)
            energy[i] = energy[i + 1] - interval_integral(law, i);
    }
}

int rb_law_prepare(rb_law *law, rb_error *err)
{
    const char *name = law->name;
    if (!isfinite(law->gap) || law->gap < 0.0)
        return rb_error_set(err, NULL, 0, 0, "law '%s': gap must be finite and >= 0 (got %g)", name,
                            law->gap);
    if (law->damping != RB_DAMP_PROPORTIONAL && law->damping != RB_DAMP_CONSTANT)
        return rb_error_set(err, NULL, 0, 0, "law '%s': unknown damping kind %d", name,
                            law->damping);
    if (!isfinite(law->damp) || law->damp < 0.0)
        return rb_error_set(err, NULL, 0, 0, "law '%s': damping must be finite and >= 0 (got %g)",
                            name, law->damp);
    law->odd = 0;
    switch (law->kind) {
    case RB_LAW_LINEAR:
        if (!isfinite(law->k))
            return rb_error_set(err, NULL, 0, 0, "law '%s': stiffness must be finite (got %g)",
                                name, law->k);
        return 0;
    case RB_LAW_POLY:
        if (law->ncoef < 1 || law->ncoef > RB_LAW_POLY_MAX)
            return rb_error_set(err, NULL, 0, 0,
                                "law '%s': polynomial needs 1 to %d coefficients (got %d)", name,
                                RB_LAW_POLY_MAX, law->ncoef);
        for (int i = 0; i < law->ncoef; i++)
            if (!isfinite(law->coef[i]))
                return rb_error_set(err, NULL, 0, 0,
                                    "law '%s': coefficient %d must be finite (got %g)", name, i,
                                    law->coef[i]);
        return 0;
    case RB_LAW_PCHIP:
    case RB_LAW_PWL:
        break;
    default:
        return rb_error_set(err, NULL, 0, 0, "law '%s': unknown kind %d", name, law->kind);
    }

    int n = law->npts;
    if (n < 2 || !law->x || !law->y)
        return rb_error_set(err, NULL, 0, 0, "law '%s': a table needs at least 2 points (got %d)",
                            name, n);
    for (int i = 0; i < n; i++) {
        if (!isfinite(law->x[i]) || !isfinite(law->y[i]))
            return rb_error_set(err, NULL, 0, 0,
                                "law '%s': table point %d must be finite (got %g, %g)", name, i,
                                law->x[i], law->y[i]);
        if (i > 0 && !(law->x[i] > law->x[i - 1]))
            return rb_error_set(err, NULL, 0, 0,
                                "law '%s': table abscissae must be strictly increasing "
                                "(got x[%d] = %g after x[%d] = %g)",
                                name, i, law->x[i], i - 1, law->x[i - 1]);
    }
    if (law->x[0] == 0.0 && law->y[0] != 0.0)
        return rb_error_set(err, NULL, 0, 0,
                            "law '%s': a table starting at x = 0 is odd and must have y = 0 "
                            "there (got %g)",
                            name, law->y[0]);

    double *slope = malloc(2 * (size_t)n * sizeof *slope);
    if (!slope) return rb_error_set(err, NULL, 0, 0, "law '%s': out of memory", name);
    if (law->kind == RB_LAW_PCHIP) {
        pchip_slopes(n, law->x, law->y, slope);
    } else {
        for (int i = 0; i < n - 1; i++)
            slope[i] = (law->y[i + 1] - law->y[i]) / (law->x[i + 1] - law->x[i]);
        slope[n - 1] = slope[n - 2];
    }
    free(law->slope);
    law->slope = slope;
    law->odd = law->x[0] >= 0.0;
    table_node_energies(law);
    return 0;
}
