/* rb_math.h (server/base): small dense vector, matrix and Euler-parameter helpers (inline, no
 * allocation), for the engine, the loader, the car and the tools.
 * Matrices are 3x3 row-major double[9]. Euler parameters p = (e0, e1, e2, e3). */
#ifndef RB_MATH_H
#define RB_MATH_H

#include <math.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* |(a, b)| for the bounded arguments of the engine's models (slips, forces, unit-vector
 * components): libm's hypot guards against an overflow that cannot occur there, at 5 times the
 * cost; this is within 1 ulp of it. */
static inline double rb_hypot(double a, double b)
{
    return sqrt(a * a + b * b);
}

/* atan2(y, x) for the small angles of a bushing's tilt and a rotational spring: for x > 0 and
 * |y| <= x / 8 the odd series of atan(y / x) to the 15th power (its remainder below
 * (1/8)^17 / 17 = 2.6e-17 of the angle, within rounding of libm's atan2); libm's atan2
 * otherwise. In a tick of the compliant car libm's atan2 was 5.6 % of the time. */
static inline double rb_atan2(double y, double x)
{
    if (!(x > 0.0) || !(fabs(y) <= 0.125 * x)) return atan2(y, x);
    const double u = y / x, u2 = u * u;
    double s = 1.0 / 15.0;
    s = 1.0 / 13.0 - u2 * s;
    s = 1.0 / 11.0 - u2 * s;
    s = 1.0 / 9.0 - u2 * s;
    s = 1.0 / 7.0 - u2 * s;
    s = 1.0 / 5.0 - u2 * s;
    s = 1.0 / 3.0 - u2 * s;
    return u - u * u2 * s;
}

static inline void v3_set(double *a, double x, double y, double z)
{
    a[0] = x, a[1] = y, a[2] = z;
}
static inline void v3_copy(double *a, const double *b)
{
    a[0] = b[0], a[1] = b[1], a[2] = b[2];
}
static inline void v3_zero(double *a)
{
    a[0] = a[1] = a[2] = 0.0;
}
static inline double v3_dot(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static inline double v3_norm(const double *a)
{
    return sqrt(v3_dot(a, a));
}
static inline void v3_add(double *r, const double *a, const double *b)
{
    r[0] = a[0] + b[0], r[1] = a[1] + b[1], r[2] = a[2] + b[2];
}
static inline void v3_sub(double *r, const double *a, const double *b)
{
    r[0] = a[0] - b[0], r[1] = a[1] - b[1], r[2] = a[2] - b[2];
}
static inline void v3_scale(double *r, const double *a, double s)
{
    r[0] = a[0] * s, r[1] = a[1] * s, r[2] = a[2] * s;
}
/* r += s a */
static inline void v3_axpy(double *r, double s, const double *a)
{
    r[0] += s * a[0], r[1] += s * a[1], r[2] += s * a[2];
}
static inline void v3_cross(double *r, const double *a, const double *b)
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    r[0] = x, r[1] = y, r[2] = z;
}
/* Normalise in place; returns the old norm (a left unchanged when 0). */
static inline double v3_normalize(double *a)
{
    double n = v3_norm(a);
    if (n > 0) v3_scale(a, a, 1.0 / n);
    return n;
}

/* r = M a */
static inline void m3_mulv(double *r, const double *M, const double *a)
{
    double x = M[0] * a[0] + M[1] * a[1] + M[2] * a[2];
    double y = M[3] * a[0] + M[4] * a[1] + M[5] * a[2];
    double z = M[6] * a[0] + M[7] * a[1] + M[8] * a[2];
    r[0] = x, r[1] = y, r[2] = z;
}
/* r = M^T a */
static inline void m3_tmulv(double *r, const double *M, const double *a)
{
    double x = M[0] * a[0] + M[3] * a[1] + M[6] * a[2];
    double y = M[1] * a[0] + M[4] * a[1] + M[7] * a[2];
    double z = M[2] * a[0] + M[5] * a[1] + M[8] * a[2];
    r[0] = x, r[1] = y, r[2] = z;
}
static inline void m3_identity(double *M)
{
    memset(M, 0, 9 * sizeof(double));
    M[0] = M[4] = M[8] = 1.0;
}
/* C = A B */
static inline void m3_mul(double *C, const double *A, const double *B)
{
    double T[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            T[3 * i + j] = A[3 * i] * B[j] + A[3 * i + 1] * B[3 + j] + A[3 * i + 2] * B[6 + j];
    memcpy(C, T, sizeof T);
}
/* Inverse of a 3x3 matrix; returns the determinant (inverse not written when it is 0). */
static inline double m3_inverse(double *inv, const double *M)
{
    double c0 = M[4] * M[8] - M[5] * M[7];
    double c1 = M[5] * M[6] - M[3] * M[8];
    double c2 = M[3] * M[7] - M[4] * M[6];
    double det = M[0] * c0 + M[1] * c1 + M[2] * c2;
    if (det == 0.0) return 0.0;
    double id = 1.0 / det;
    double T[9] = {c0 * id, (M[2] * M[7] - M[1] * M[8]) * id, (M[1] * M[5] - M[2] * M[4]) * id,
                   c1 * id, (M[0] * M[8] - M[2] * M[6]) * id, (M[2] * M[3] - M[0] * M[5]) * id,
                   c2 * id, (M[1] * M[6] - M[0] * M[7]) * id, (M[0] * M[4] - M[1] * M[3]) * id};
    memcpy(inv, T, sizeof T);
    return det;
}

/* A(p/|p|): rotation body -> world (tech-reference a.1), safe for |p| != 1. */
static inline void quat_to_mat(double *A, const double *p)
{
    double n2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3];
    double s = 2.0 / n2;
    double e0 = p[0], e1 = p[1], e2 = p[2], e3 = p[3];
    A[0] = 1.0 - s * (e2 * e2 + e3 * e3);
    A[1] = s * (e1 * e2 - e0 * e3);
    A[2] = s * (e1 * e3 + e0 * e2);
    A[3] = s * (e1 * e2 + e0 * e3);
    A[4] = 1.0 - s * (e1 * e1 + e3 * e3);
    A[5] = s * (e2 * e3 - e0 * e1);
    A[6] = s * (e1 * e3 - e0 * e2);
    A[7] = s * (e2 * e3 + e0 * e1);
    A[8] = 1.0 - s * (e1 * e1 + e2 * e2);
}
/* pdot = 1/2 L(p)^T w' (w' body frame). */
static inline void quat_rate(double *pd, const double *p, const double *wb)
{
    double e0 = p[0], e1 = p[1], e2 = p[2], e3 = p[3];
    pd[0] = 0.5 * (-e1 * wb[0] - e2 * wb[1] - e3 * wb[2]);
    pd[1] = 0.5 * (e0 * wb[0] - e3 * wb[1] + e2 * wb[2]);
    pd[2] = 0.5 * (e3 * wb[0] + e0 * wb[1] - e1 * wb[2]);
    pd[3] = 0.5 * (-e2 * wb[0] + e1 * wb[1] + e0 * wb[2]);
}
static inline double quat_normalize(double *p)
{
    double n = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2] + p[3] * p[3]);
    if (n > 0)
        for (int k = 0; k < 4; k++)
            p[k] /= n;
    return n;
}
/* q = a * b (Hamilton product; rotation a then b in a's frame). */
static inline void quat_mul(double *q, const double *a, const double *b)
{
    double w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
    double x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
    double y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
    double z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
    q[0] = w, q[1] = x, q[2] = y, q[3] = z;
}
/* Unit quaternion of the rotation vector phi (exact). */
static inline void quat_from_rotvec(double *q, const double *phi)
{
    double a = v3_norm(phi);
    double s = a > 1e-8 ? sin(0.5 * a) / a : 0.5 - a * a / 48.0;
    q[0] = cos(0.5 * a), q[1] = s * phi[0], q[2] = s * phi[1], q[3] = s * phi[2];
}
/* Two unit vectors completing a right-handed frame with the unit vector a: (h, k, a). */
static inline void v3_perp_frame(const double *a, double *h, double *k)
{
    double t[3] = {1, 0, 0};
    if (fabs(a[0]) > 0.8) v3_set(t, 0, 1, 0);
    v3_cross(h, t, a); /* h perpendicular to a */
    v3_normalize(h);
    v3_cross(k, a, h); /* (h, k, a) right-handed */
}

#endif
