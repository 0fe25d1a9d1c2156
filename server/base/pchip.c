/* pchip.c: the monotone piecewise-cubic Hermite interpolant (rb_pchip.h). */
#include "rb_pchip.h"

#include <math.h>

static double sign_of(double v)
{
    return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
}

/* MATLAB pchipend: the one-sided three-point slope, kept shape-preserving. */
static double pchip_end_slope(double h0, double h1, double del0, double del1)
{
    double d = ((2.0 * h0 + h1) * del0 - h0 * del1) / (h0 + h1);
    if (sign_of(d) != sign_of(del0))
        d = 0.0;
    else if (sign_of(del0) != sign_of(del1) && fabs(d) > fabs(3.0 * del0))
        d = 3.0 * del0;
    return d;
}

double rb_pchip_slope(const double *x, const double *y, int n, int k)
{
    if (n == 2) return (y[1] - y[0]) / (x[1] - x[0]);
    if (k == 0) {
        double h0 = x[1] - x[0], h1 = x[2] - x[1];
        return pchip_end_slope(h0, h1, (y[1] - y[0]) / h0, (y[2] - y[1]) / h1);
    }
    if (k == n - 1) {
        double hn = x[n - 1] - x[n - 2], hm = x[n - 2] - x[n - 3];
        return pchip_end_slope(hn, hm, (y[n - 1] - y[n - 2]) / hn, (y[n - 2] - y[n - 3]) / hm);
    }
    double hl = x[k] - x[k - 1], hr = x[k + 1] - x[k];
    double dl = (y[k] - y[k - 1]) / hl, dr = (y[k + 1] - y[k]) / hr;
    if (sign_of(dl) * sign_of(dr) <= 0.0) return 0.0;
    double w1 = 2.0 * hr + hl, w2 = hr + 2.0 * hl;
    return (w1 + w2) / (w1 / dl + w2 / dr);
}

double rb_pchip_eval(const double *x, const double *y, int n, double xq, double *dydx)
{
    *dydx = 0.0;
    if (n <= 0) return 0.0;
    if (n == 1 || xq <= x[0]) return y[0];
    if (xq >= x[n - 1]) return y[n - 1];
    int lo = 0, hi = n - 1; /* x[lo] <= xq < x[hi] */
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (x[mid] <= xq)
            lo = mid;
        else
            hi = mid;
    }
    double h = x[hi] - x[lo], t = (xq - x[lo]) / h;
    double d0 = rb_pchip_slope(x, y, n, lo), d1 = rb_pchip_slope(x, y, n, hi);
    double t2 = t * t, t3 = t2 * t;
    double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + t, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
    double g00 = 6 * t2 - 6 * t, g10 = 3 * t2 - 4 * t + 1, g01 = -g00, g11 = 3 * t2 - 2 * t;
    *dydx = (g00 * y[lo] + g01 * y[hi]) / h + g10 * d0 + g11 * d1;
    return h00 * y[lo] + h10 * h * d0 + h01 * y[hi] + h11 * h * d1;
}
