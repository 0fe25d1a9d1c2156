/* constraint.c: the sparse, rank-robust solve for the accelerations and multipliers of the
 * ideal joints (tech-reference a.3), in world form:
 *
 *     | M   D^T     | | vdot   |   | g                                |
 *     | D   -E      | | lambda | = | gamma - 2 alpha Phi_dot - beta^2 Phi |
 *
 * M = diag(m_k I, J_k) with J_k = A_k J'_k A_k^T, E = diag(eps_r) a small regularisation
 * relative to each row's own scale (eps_r = regularization * (D M^-1 D^T)_rr at the initial
 * pose). The regularised matrix is quasi-definite, so a sparse LDL^T without pivoting exists;
 * redundant rows (the paper car has 4) then give pivots near -eps_r instead of a failure,
 * and the accelerations stay those of the consistent constraints (lambda picks a
 * minimum-norm-like split of the redundant reactions).
 *
 * Sparsity: bodies and joints form a graph; the elimination order is a greedy minimum degree
 * on that graph with one rule for stability: a joint is eliminated only after one of its
 * bodies (then its pivot block is -eps - D_b M_b^-1 D_b^T, negative definite). On a tree this
 * is leaves first, Baraff's linear-time order; loops add local fill only. The scalar
 * factorisation is SuiteSparse LDL (symbolic once at compile, numeric in every rhs; no
 * allocation: the workspace lives in rb_data).
 */
#include "rb_internal.h"
#include "rb_math.h"

#include <ldl.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct rb_kkt {
    int n, nv, nc;
    int *Ap, *Ai;        /* full symmetric pattern, CSC */
    int *Lp, *Parent, *Lnz, *P, *Pinv;
    int *mapM;           /* (nbody x 12): Ax index of the 3 mass and 9 inertia entries */
    int *mapJ;           /* (nc x 12 x 2): Ax index of (row, col) and (col, row), -1 ground */
    int *mapE;           /* (nc): Ax index of the diagonal of each row */
    int *row_joint;      /* (nc): joint of each row */
    double *eps;         /* (nc): regularisation of each row */
    /* numeric workspace (only in the copy owned by rb_data) */
    double *Ax, *Lx, *D, *Y, *x;
    double *b, *res;     /* (n): right-hand side kept for refinement, and the residual */
    int *Li, *Pattern, *Flag;
    rb_row *rows;
};

/* ---- pattern and ordering (compile time) ------------------------------------------------- */

typedef struct trip {
    int r, c;
} trip;

static int trip_cmp(const void *a, const void *b)
{
    const trip *x = a, *y = b;
    if (x->c != y->c) return x->c < y->c ? -1 : 1;
    return x->r < y->r ? -1 : (x->r > y->r);
}

/* Index of (r, c) in the CSC pattern. */
static int csc_find(const rb_kkt *k, int r, int c)
{
    int lo = k->Ap[c], hi = k->Ap[c + 1] - 1;
    while (lo <= hi) {
        int mid = (lo + hi) / 2;
        if (k->Ai[mid] == r) return mid;
        if (k->Ai[mid] < r)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

/* Greedy minimum-degree block order with "a joint after one of its bodies". */
static int block_order(const rb_model *m, int nb, int nj, const int *jb, const int *wgt,
                       int *order)
{
    int N = nb + nj, W = (N + 63) / 64;
    uint64_t *adj = calloc((size_t)N * W, sizeof *adj);
    char *done = calloc((size_t)N, 1);
    if (!adj || !done) {
        free(adj), free(done);
        return -1;
    }
#define ADJ(a, b) (adj[(size_t)(a) * W + (b) / 64] >> ((b) % 64) & 1u)
#define SET(a, b) (adj[(size_t)(a) * W + (b) / 64] |= (uint64_t)1 << ((b) % 64))
    for (int c = 0; c < nj; c++)
        for (int s = 0; s < 2; s++) {
            int b = jb[2 * c + s];
            if (b < 0) continue;
            SET(nb + c, b);
            SET(b, nb + c);
        }
    for (int step = 0; step < N; step++) {
        int best = -1;
        long bestdeg = 0;
        for (int v = 0; v < N; v++) {
            if (done[v]) continue;
            if (v >= nb) { /* a joint: one of its bodies eliminated already */
                int c = v - nb, b0 = jb[2 * c], b1 = jb[2 * c + 1];
                if (!((b0 >= 0 && done[b0]) || (b1 >= 0 && done[b1]))) continue;
            }
            long deg = 0;
            for (int u = 0; u < N; u++)
                if (!done[u] && u != v && ADJ(v, u)) deg += wgt[u];
            if (best < 0 || deg < bestdeg) best = v, bestdeg = deg;
        }
        RB_ASSERT(best >= 0);
        order[step] = best;
        done[best] = 1;
        /* neighbours become a clique */
        for (int a = 0; a < N; a++) {
            if (done[a] || !ADJ(best, a)) continue;
            for (int b = 0; b < N; b++)
                if (!done[b] && b != a && ADJ(best, b)) SET(a, b);
        }
    }
#undef ADJ
#undef SET
    free(adj);
    free(done);
    (void)m;
    return 0;
}

void rb_kkt_free(rb_kkt *k)
{
    if (!k) return;
    free(k->Ap), free(k->Ai), free(k->Lp), free(k->Parent), free(k->Lnz), free(k->P);
    free(k->Pinv), free(k->mapM), free(k->mapJ), free(k->mapE), free(k->row_joint);
    free(k->eps), free(k->Ax), free(k->Lx), free(k->D), free(k->Y), free(k->x), free(k->Li);
    free(k->Pattern), free(k->Flag), free(k->rows), free(k->b), free(k->res);
    free(k);
}

rb_kkt *rb_kkt_create(const rb_model *m, rb_error *err)
{
    int nb = m->nbody, nv = m->nv, nc = m->nconstr, n = nv + nc;
    rb_kkt *k = calloc(1, sizeof *k);
    if (!k) return NULL;
    k->n = n, k->nv = nv, k->nc = nc;

    /* joints with rows, in joint order */
    int nj = 0;
    for (int q = 0; q < m->njoint; q++)
        if (m->joint[q].model == RB_IDEAL) nj++;
    int *jb = malloc(sizeof(int) * 2 * (size_t)(nj + 1));
    int *jidx = malloc(sizeof(int) * (size_t)(nj + 1));
    int *wgt = malloc(sizeof(int) * (size_t)(nb + nj + 1));
    int *order = malloc(sizeof(int) * (size_t)(nb + nj + 1));
    trip *t = malloc(sizeof(trip) * (size_t)(nb * 12 + nc * 25 + 1));
    k->row_joint = malloc(sizeof(int) * (size_t)(nc + 1));
    k->P = malloc(sizeof(int) * (size_t)n);
    if (!jb || !jidx || !wgt || !order || !t || !k->row_joint || !k->P) goto oom;
    nj = 0;
    for (int q = 0; q < m->njoint; q++) {
        const rb_joint *j = &m->joint[q];
        if (j->model != RB_IDEAL) continue;
        jb[2 * nj] = j->bi, jb[2 * nj + 1] = j->bj, jidx[nj] = q;
        wgt[nb + nj] = j->nrow;
        for (int r = 0; r < j->nrow; r++) k->row_joint[j->row0 + r] = q;
        nj++;
    }
    for (int b = 0; b < nb; b++) wgt[b] = 6;
    if (block_order(m, nb, nj, jb, wgt, order)) goto oom;
    int np = 0;
    for (int s = 0; s < nb + nj; s++) {
        int v = order[s];
        if (v < nb)
            for (int q = 0; q < 6; q++) k->P[np++] = 6 * v + q;
        else {
            const rb_joint *j = &m->joint[jidx[v - nb]];
            for (int r = 0; r < j->nrow; r++) k->P[np++] = nv + j->row0 + r;
        }
    }
    RB_ASSERT(np == n);

    /* triplets of the full symmetric pattern */
    int nt = 0;
    for (int b = 0; b < nb; b++) {
        for (int q = 0; q < 3; q++) t[nt++] = (trip){6 * b + q, 6 * b + q};
        for (int a = 0; a < 3; a++)
            for (int c = 0; c < 3; c++) t[nt++] = (trip){6 * b + 3 + a, 6 * b + 3 + c};
    }
    for (int r = 0; r < nc; r++) {
        const rb_joint *j = &m->joint[k->row_joint[r]];
        t[nt++] = (trip){nv + r, nv + r};
        int bs[2] = {j->bi, j->bj};
        for (int s = 0; s < 2; s++) {
            if (bs[s] < 0) continue;
            for (int q = 0; q < 6; q++) {
                t[nt++] = (trip){nv + r, 6 * bs[s] + q};
                t[nt++] = (trip){6 * bs[s] + q, nv + r};
            }
        }
    }
    qsort(t, (size_t)nt, sizeof *t, trip_cmp);
    int nz = 0;
    for (int e = 0; e < nt; e++)
        if (nz == 0 || t[e].r != t[nz - 1].r || t[e].c != t[nz - 1].c) t[nz++] = t[e];
    k->Ap = calloc((size_t)n + 1, sizeof(int));
    k->Ai = malloc(sizeof(int) * (size_t)nz);
    if (!k->Ap || !k->Ai) goto oom;
    for (int e = 0; e < nz; e++) k->Ap[t[e].c + 1]++, k->Ai[e] = t[e].r;
    for (int c = 0; c < n; c++) k->Ap[c + 1] += k->Ap[c];

    k->mapM = malloc(sizeof(int) * 12 * (size_t)(nb + 1));
    k->mapJ = malloc(sizeof(int) * 24 * (size_t)(nc + 1));
    k->mapE = malloc(sizeof(int) * (size_t)(nc + 1));
    k->eps = calloc((size_t)nc + 1, sizeof(double));
    if (!k->mapM || !k->mapJ || !k->mapE || !k->eps) goto oom;
    for (int b = 0; b < nb; b++) {
        for (int q = 0; q < 3; q++) k->mapM[12 * b + q] = csc_find(k, 6 * b + q, 6 * b + q);
        for (int a = 0; a < 3; a++)
            for (int c = 0; c < 3; c++)
                k->mapM[12 * b + 3 + 3 * a + c] = csc_find(k, 6 * b + 3 + a, 6 * b + 3 + c);
    }
    for (int r = 0; r < nc; r++) {
        const rb_joint *j = &m->joint[k->row_joint[r]];
        int bs[2] = {j->bi, j->bj};
        k->mapE[r] = csc_find(k, nv + r, nv + r);
        for (int s = 0; s < 2; s++)
            for (int q = 0; q < 6; q++) {
                int *mp = &k->mapJ[24 * r + 2 * (6 * s + q)];
                if (bs[s] < 0) {
                    mp[0] = mp[1] = -1;
                } else {
                    mp[0] = csc_find(k, nv + r, 6 * bs[s] + q);
                    mp[1] = csc_find(k, 6 * bs[s] + q, nv + r);
                }
            }
    }

    /* symbolic factorisation */
    k->Lp = malloc(sizeof(int) * ((size_t)n + 1));
    k->Parent = malloc(sizeof(int) * (size_t)n);
    k->Lnz = malloc(sizeof(int) * (size_t)n);
    k->Pinv = malloc(sizeof(int) * (size_t)n);
    int *flag = malloc(sizeof(int) * (size_t)n);
    if (!k->Lp || !k->Parent || !k->Lnz || !k->Pinv || !flag) {
        free(flag);
        goto oom;
    }
    ldl_symbolic(n, k->Ap, k->Ai, k->Lp, k->Parent, k->Lnz, flag, k->P, k->Pinv);
    free(flag);
    free(jb), free(jidx), free(wgt), free(order), free(t);
    return k;
oom:
    free(jb), free(jidx), free(wgt), free(order), free(t);
    rb_kkt_free(k);
    rb_error_set(err, m->source, 0, 0, "out of memory building the constraint solver");
    return NULL;
}

/* Numeric workspace: a shallow copy of the structure plus owned numeric arrays. */
rb_kkt *rb_kkt_work_make(const rb_model *m)
{
    const rb_kkt *s = m->kkt;
    rb_kkt *w = calloc(1, sizeof *w);
    if (!w) return NULL;
    int n = s->n, lnz = s->Lp[n];
    w->n = n, w->nv = s->nv, w->nc = s->nc;
    w->Ax = calloc((size_t)s->Ap[n] + 1, sizeof(double));
    w->Lx = calloc((size_t)lnz + 1, sizeof(double));
    w->Li = calloc((size_t)lnz + 1, sizeof(int));
    w->D = calloc((size_t)n, sizeof(double));
    w->Y = calloc((size_t)n, sizeof(double));
    w->x = calloc((size_t)n, sizeof(double));
    w->b = calloc((size_t)n, sizeof(double));
    w->res = calloc((size_t)n, sizeof(double));
    w->Pattern = calloc((size_t)n, sizeof(int));
    w->Flag = calloc((size_t)n, sizeof(int));
    w->rows = calloc((size_t)s->nc + 1, sizeof(rb_row));
    if (!w->Ax || !w->Lx || !w->Li || !w->D || !w->Y || !w->x || !w->b || !w->res ||
        !w->Pattern || !w->Flag ||
        !w->rows) {
        rb_kkt_free(w);
        return NULL;
    }
    return w;
}

rb_row *rb_kkt_rows(rb_data *d) { return d->kkt_work->rows; }

/* ---- numeric (every rhs) ---------------------------------------------------------------- */

static void eval_rows(const rb_model *m, rb_data *d, double t)
{
    rb_row *rows = d->kkt_work->rows;
    for (int q = 0; q < m->njoint; q++) {
        const rb_joint *j = &m->joint[q];
        if (j->model == RB_IDEAL) rb_joint_rows(m, d, j, t, rows + j->row0);
    }
}

/* A J A^T for body b and a body-frame matrix J (the inertia or its inverse), row-major. */
static void to_world(const rb_data *d, int b, const double *J, double *Jw)
{
    const double *A = d->R + 9 * b;
    double T[9];
    m3_mul(T, A, J);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            Jw[3 * i + j] = T[3 * i] * A[3 * j] + T[3 * i + 1] * A[3 * j + 1] +
                            T[3 * i + 2] * A[3 * j + 2];
}

/* World inertia A J' A^T of body b. */
static void world_inertia(const rb_model *m, const rb_data *d, int b, double *Jw)
{
    to_world(d, b, m->body[b].inertia, Jw);
}

int rb_kkt_factor(const rb_model *m, rb_data *d, double t)
{
    const rb_kkt *s = m->kkt;
    rb_kkt *w = d->kkt_work;
    eval_rows(m, d, t);
    double *Ax = w->Ax;
    memset(Ax, 0, sizeof(double) * (size_t)s->Ap[s->n]);
    for (int b = 0; b < m->nbody; b++) {
        const int *mp = s->mapM + 12 * b;
        double Jw[9];
        world_inertia(m, d, b, Jw);
        for (int q = 0; q < 3; q++) Ax[mp[q]] = m->body[b].mass;
        for (int q = 0; q < 9; q++) Ax[mp[3 + q]] = Jw[q];
    }
    for (int r = 0; r < s->nc; r++) {
        const int *mp = s->mapJ + 24 * r;
        const double *J = w->rows[r].J;
        for (int q = 0; q < 12; q++) {
            if (mp[2 * q] < 0) continue;
            Ax[mp[2 * q]] += J[q];
            Ax[mp[2 * q + 1]] += J[q];
        }
        Ax[s->mapE[r]] = -s->eps[r];
    }
    int ok = ldl_numeric(s->n, s->Ap, s->Ai, Ax, s->Lp, s->Parent, s->Lnz, w->Li, w->Lx, w->D,
                         w->Y, w->Pattern, w->Flag, s->P, s->Pinv);
    if (ok != s->n) {
        d->warning[RB_WARN_SOLVE]++;
        return -1;
    }
    return 0;
}

void rb_kkt_solve(const rb_model *m, rb_data *d, double *b)
{
    const rb_kkt *s = m->kkt;
    rb_kkt *w = d->kkt_work;
    int n = s->n;
    ldl_perm(n, w->Y, b, s->P);
    ldl_lsolve(n, w->Y, s->Lp, w->Li, w->Lx);
    ldl_dsolve(n, w->Y, w->D);
    ldl_ltsolve(n, w->Y, s->Lp, w->Li, w->Lx);
    ldl_permt(n, b, w->Y, s->P);
}

/* Solve K0 x = b for the unregularised K0 = [M D^T; D 0] (world form) with the factor of
 * K = [M D^T; D -E] and one step of iterative refinement, x += K^-1 (b - K0 x). The first
 * solve is off by the regularisation, D x_v - b_c = E lambda (1e-9 m/s^2 for the reactions of
 * a 17-body chain), and by rounding amplified by the tiny pivots of redundant rows (about
 * unit roundoff / regularization = 1e-6 relative); the step removes both to rounding. For
 * redundant rows with an inconsistent b (drift) it is a second weighted least-squares step. */
static void kkt_solve_refined(const rb_model *m, rb_data *d, const double *b, double *x)
{
    const rb_kkt *s = m->kkt;
    rb_kkt *w = d->kkt_work;
    int nv = s->nv, n = s->n;
    double *res = w->res;
    memcpy(x, b, sizeof(double) * (size_t)n);
    rb_kkt_solve(m, d, x);
    memcpy(res, b, sizeof(double) * (size_t)n);
    for (int k = 0; k < m->nbody; k++) {
        const int *mp = s->mapM + 12 * k; /* the world inertia as factored */
        double Jw[9], t[3];
        for (int q = 0; q < 9; q++) Jw[q] = w->Ax[mp[3 + q]];
        v3_axpy(res + 6 * k, -m->body[k].mass, x + 6 * k);
        m3_mulv(t, Jw, x + 6 * k + 3);
        v3_sub(res + 6 * k + 3, res + 6 * k + 3, t);
    }
    for (int r = 0; r < s->nc; r++) {
        const rb_joint *j = &m->joint[s->row_joint[r]];
        const double *J = w->rows[r].J, lam = x[nv + r];
        int bs[2] = {j->bi, j->bj};
        for (int q = 0; q < 2; q++) {
            if (bs[q] < 0) continue;
            double *rv = res + 6 * bs[q];
            const double *xv = x + 6 * bs[q];
            for (int c = 0; c < 6; c++) {
                rv[c] -= J[6 * q + c] * lam;
                res[nv + r] -= J[6 * q + c] * xv[c];
            }
        }
    }
    rb_kkt_solve(m, d, res);
    for (int k = 0; k < n; k++) x[k] += res[k];
}

/* J v for a row (world form). */
static double row_times_v(const rb_model *m, const rb_data *d, const rb_joint *j, const rb_row *r)
{
    int bs[2] = {rb_kin(m, j->bi), rb_kin(m, j->bj)};
    double s = 0.0;
    for (int q = 0; q < 2; q++) {
        s += v3_dot(r->J + 6 * q, d->vel + 3 * bs[q]);
        s += v3_dot(r->J + 6 * q + 3, d->omega + 3 * bs[q]);
    }
    return s;
}

int rb_constraints_solve(const rb_model *m, rb_data *d, double t)
{
    const rb_kkt *s = m->kkt;
    rb_kkt *w = d->kkt_work;
    int nv = s->nv;
    if (rb_kkt_factor(m, d, t)) return 1;
    double *x = w->x, *rhs = w->b;
    for (int b = 0; b < m->nbody; b++) {
        double Jw[9], h[3], c[3];
        world_inertia(m, d, b, Jw);
        const double *om = d->omega + 3 * b;
        m3_mulv(h, Jw, om);
        v3_cross(c, om, h);
        v3_copy(rhs + 6 * b, d->frc + 3 * b);
        v3_sub(rhs + 6 * b + 3, d->trq + 3 * b, c);
    }
    double a = m->baumgarte_alpha, be = m->baumgarte_beta, drift = 0.0;
    for (int r = 0; r < s->nc; r++) {
        const rb_row *row = &w->rows[r];
        const rb_joint *j = &m->joint[s->row_joint[r]];
        double phid = row_times_v(m, d, j, row) + row->phit;
        d->phi[r] = row->phi;
        d->phidot[r] = phid;
        rhs[nv + r] = row->gamma - 2.0 * a * phid - be * be * row->phi;
        if (fabs(row->phi) > drift) drift = fabs(row->phi);
    }
    if (drift > d->max_drift) d->max_drift = drift;
    if (drift > m->drift_warn) d->warning[RB_WARN_CONSTRAINT_DRIFT]++;
    kkt_solve_refined(m, d, rhs, x);
    for (int b = 0; b < m->nbody; b++) {
        double *acc = d->acc + 6 * b;
        v3_copy(acc, x + 6 * b);
        m3_tmulv(acc + 3, d->R + 9 * b, x + 6 * b + 3); /* w'dot = A^T alpha */
    }
    for (int r = 0; r < s->nc; r++) d->lambda[r] = x[nv + r];
    /* reactions on body j of each joint: -D_j^T lambda */
    for (int q = 0; q < m->njoint; q++) {
        const rb_joint *j = &m->joint[q];
        if (j->model != RB_IDEAL) continue;
        double *re = d->reaction + 6 * q;
        memset(re, 0, 6 * sizeof(double));
        for (int r = j->row0; r < j->row0 + j->nrow; r++)
            for (int k = 0; k < 6; k++) re[k] -= w->rows[r].J[6 + k] * d->lambda[r];
    }
    return 0;
}

/* Mass-weighted eps: regularization times the row's own scale (D M^-1 D^T)_rr. */
int rb_kkt_set_regularization(const rb_model *m, rb_data *d)
{
    rb_kkt *s = m->kkt;
    eval_rows(m, d, d->t);
    for (int r = 0; r < s->nc; r++) {
        const rb_joint *j = &m->joint[s->row_joint[r]];
        const rb_row *row = &d->kkt_work->rows[r];
        int bs[2] = {j->bi, j->bj};
        double diag = 0.0;
        for (int q = 0; q < 2; q++) {
            if (bs[q] < 0) continue;
            const rb_body *b = &m->body[bs[q]];
            double Ji[9], tmp[3];
            to_world(d, bs[q], b->inv_inertia, Ji); /* (A J' A^T)^-1 = A J'^-1 A^T */
            diag += v3_dot(row->J + 6 * q, row->J + 6 * q) / b->mass;
            m3_mulv(tmp, Ji, row->J + 6 * q + 3);
            diag += v3_dot(row->J + 6 * q + 3, tmp);
        }
        s->eps[r] = m->regularization * (diag > 0 ? diag : 1.0);
    }
    return 0;
}

void rb_constraint_eval(const rb_model *m, rb_data *d, double t, double *phi, double *D,
                        double *gamma, double *phit)
{
    const rb_kkt *s = m->kkt;
    if (!s) return;
    eval_rows(m, d, t);
    if (D) memset(D, 0, sizeof(double) * (size_t)s->nc * (size_t)m->nv);
    for (int r = 0; r < s->nc; r++) {
        const rb_row *row = &d->kkt_work->rows[r];
        const rb_joint *j = &m->joint[s->row_joint[r]];
        if (phi) phi[r] = row->phi;
        if (gamma) gamma[r] = row->gamma;
        if (phit) phit[r] = row->phit;
        if (!D) continue;
        int bs[2] = {j->bi, j->bj};
        for (int q = 0; q < 2; q++) {
            if (bs[q] < 0) continue;
            double *Dr = D + (size_t)r * m->nv + 6 * bs[q];
            /* rdot block as is; the w' block is J_w A (w = A w') */
            for (int c = 0; c < 3; c++) Dr[c] += row->J[6 * q + c];
            double wb[3];
            m3_tmulv(wb, d->R + 9 * bs[q], row->J + 6 * q + 3);
            for (int c = 0; c < 3; c++) Dr[3 + c] += wb[c];
        }
    }
}

int rb_assemble(const rb_model *m, rb_data *d, double tol, int maxit)
{
    if (!m->kkt) return 0;
    const rb_kkt *s = m->kkt;
    rb_kkt *w = d->kkt_work;
    int nv = s->nv, it;
    double *x = w->x, *b = w->b;
    for (it = 0; it <= maxit; it++) {
        rb_kinematics(m, d, d->y);
        if (rb_kkt_factor(m, d, d->t)) return -1;
        double err = 0.0;
        for (int r = 0; r < s->nc; r++) {
            b[nv + r] = -w->rows[r].phi;
            if (fabs(w->rows[r].phi) > err) err = fabs(w->rows[r].phi);
        }
        if (err < tol) break;
        if (it == maxit) return -1;
        memset(b, 0, sizeof(double) * (size_t)nv);
        kkt_solve_refined(m, d, b, x);
        for (int k = 0; k < m->nbody; k++) {
            double *r = d->y + 7 * k, *p = r + 3, q[4], pn[4];
            v3_add(r, r, x + 6 * k);
            quat_from_rotvec(q, x + 6 * k + 3); /* world rotation: A <- R(dpi) A */
            quat_mul(pn, q, p);
            quat_normalize(pn);
            memcpy(p, pn, sizeof pn);
        }
    }
    /* velocity projection: min |v - v0|_M subject to D v + Phi_t = 0 */
    rb_kinematics(m, d, d->y);
    if (rb_kkt_factor(m, d, d->t)) return -1;
    for (int k = 0; k < m->nbody; k++) {
        double Jw[9];
        world_inertia(m, d, k, Jw);
        v3_scale(b + 6 * k, d->vel + 3 * k, m->body[k].mass);
        m3_mulv(b + 6 * k + 3, Jw, d->omega + 3 * k);
    }
    for (int r = 0; r < s->nc; r++) b[nv + r] = -w->rows[r].phit;
    kkt_solve_refined(m, d, b, x);
    double *v = d->y + m->nq;
    for (int k = 0; k < m->nbody; k++) {
        v3_copy(v + 6 * k, x + 6 * k);
        m3_tmulv(v + 6 * k + 3, d->R + 9 * k, x + 6 * k + 3);
    }
    rb_kinematics(m, d, d->y);
    return it;
}
