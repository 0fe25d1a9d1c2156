/* rb_pchip.h: the monotone piecewise-cubic Hermite interpolant (PCHIP, MATLAB pchip's rules)
 * that the bushing laws' tables (server/engine/law.c), the road's height profile
 * (server/engine/road.c) and the cockpit's drawing of that road (clients/web/web_road.c) share.
 * Node slopes are computed from the two neighbouring secants only: nothing to prepare, nothing
 * allocated. */
#ifndef RB_PCHIP_H
#define RB_PCHIP_H

#ifdef __cplusplus
extern "C" {
#endif

/* Slope at node k of the PCHIP through the n >= 2 points (x ascending, y): interior nodes the
 * weighted harmonic mean of the two secants (0 where they change sign), end nodes MATLAB's
 * pchipend (the one-sided three-point slope, kept shape-preserving). */
double rb_pchip_slope(const double *x, const double *y, int n, int k);

/* The PCHIP through the n points at xq, held at the end values outside [x[0], x[n-1]] (slope 0
 * there); *dydx (not NULL) its derivative. n <= 0 gives 0, n == 1 the constant y[0]. */
double rb_pchip_eval(const double *x, const double *y, int n, double xq, double *dydx);

#ifdef __cplusplus
}
#endif
#endif
