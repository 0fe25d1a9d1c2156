/* constraint.c: the sparse, rank-robust solve for the accelerations and multipliers of the
 * ideal joints (tech-reference a.3), in world form:
 *
 *     | M   D^T     | | vdot   |   | g                                |
 *     | D   -E      | | lambda | = | gamma - 2 alpha Phi_dot - beta^2 Phi |
 *
 * M = diag(m_k I, J_k) with J_k = A_k J'_k A_k^T, E = diag(eps_r) a small regularisation
 * relative to each row's own scale (eps_r = regularization * (D M^-1 D^T)_rr at the initial
 * pose). The regularised matrix is quasi-definite, so an LDL^T without pivoting exists in any
 * order; redundant rows (the paper car has 4) then give pivots near -eps_r instead of a
 * failure, and the accelerations stay those of the consistent constraints (lambda picks a
 * minimum-norm-like split of the redundant reactions).
 *
 * Sparsity: bodies and joints form a graph; the elimination order is a greedy minimum degree
 * on that graph with one rule for stability: a joint is eliminated only after one of its
 * bodies (then its pivot block is -eps - D_b M_b^-1 D_b^T, negative definite). On a tree this
 * is leaves first, Baraff's linear-time order; loops add local fill only.
 *
 * Factorisation: a block LDL^T over that order, supernodal by construction. The nodes are the
 * bodies (6 x 6 pivots) and the joints (nrow x nrow, nrow <= 6); the fill pattern is the
 * elimination graph, fixed at compile time, so each node keeps the list of later nodes it
 * couples to, one dense block each, and a table of the blocks its eliminations update. The
 * numeric phase is small dense arithmetic without index chasing. Quasi-definiteness fixes the
 * sign of every pivot block (bodies positive, joints negative definite), so each pivot is
 * factored as sign * L L^T by a Cholesky without pivoting: K = Lb S Lb^T, S = diag(+-I).
 * Bodies that touch no ideal joint are no node at all: M^-1 is applied to them directly.
 */
#include "rb_internal.h"
#include "rb_math.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { BMAX = 6, BSZ = BMAX * BMAX }; /* largest node (a body), stride of every block */
enum { NODE_BODY = 0, NODE_JOINT = 1 };

typedef struct kkt_node {
    int kind;       /* NODE_BODY or NODE_JOINT */
    int id;         /* body or joint index */
    int n;          /* size: 6, or the joint's rows */
    int off;        /* first entry in x = [vdot (nv); lambda (nc)] */
    int blk0, nblk; /* its off-diagonal blocks, by increasing position of their targets */
    int pair0;      /* its pair table: nblk (nblk - 1) / 2 block indices */
} kkt_node;

struct rb_kkt {
    int n, nv, nc;
    int nnode, nblk, nfill, nfree, maxblk;
    kkt_node *node;  /* (nnode) in elimination order */
    int *blk_tgt;    /* (nblk): the later node a block couples to; block e of node k is
                        (n of blk_tgt[e]) x (n of k), column-major with stride BMAX */
    int *pair_blk;   /* for node k, pairs a > b of its blocks (a outer): the block of node
                        blk_tgt[b] that couples to blk_tgt[a], updated by X_a X_b^T */
    int *fill;       /* (nfill): blocks that are zero in K (fill-in) */
    int *free_body;  /* (nfree): bodies without ideal joints */
    int *cpl;        /* (2 njoint): block of joint q with its body of side s, -1: none */
    int *cpl_t;      /* (2 njoint): 1 when that block is the joint's (6 x nrow), 0 the body's
                        (nrow x 6) */
    int *row_joint;  /* (nc): joint of each row */
    double *eps;     /* (nc): regularisation of each row */
    /* numeric workspace (only in the copy owned by rb_data) */
    double *diag;    /* (36 nnode): pivot blocks P (lower triangle), then P^-1 */
    double *tmp;     /* (36 max nblk): the U blocks of the node being eliminated */
    double *blk;     /* (36 nblk): off-diagonal blocks of K, then of Lb */
    double *Jw;      /* (9 nbody): world inertia A J' A^T as factored */
    double *x, *b;   /* (n): solution, right-hand side kept for refinement */
    double *res;     /* (n): residual */
    double *y;       /* (6 nnode): the solve's vector in node order, zero padded */
    rb_row *rows;    /* (nc) */
};

/* ---- pattern and ordering (compile time) ------------------------------------------------- */

/* Greedy minimum-degree block order with "a joint after one of its bodies". Vertices: bodies
 * 0..nb-1, then joints; wgt: their sizes. Writes the order and, for each vertex, its
 * neighbours still present when it is eliminated (nbr: N x N, nnbr: N). */
static int block_order(int nb, int nj, const int *jb, const int *wgt, int *order, int *nbr,
                       int *nnbr)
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
        nnbr[best] = 0;
        for (int a = 0; a < N; a++)
            if (!done[a] && ADJ(best, a)) nbr[(size_t)best * N + nnbr[best]++] = a;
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
    return 0;
}

void rb_kkt_free(rb_kkt *k)
{
    if (!k) return;
    free(k->node), free(k->blk_tgt), free(k->pair_blk), free(k->fill), free(k->free_body);
    free(k->cpl), free(k->cpl_t), free(k->row_joint), free(k->eps);
    free(k->diag), free(k->tmp), free(k->blk), free(k->Jw), free(k->x), free(k->b);
    free(k->res), free(k->y), free(k->rows);
    free(k);
}

/* Block of node k that couples to node t, or -1. */
static int find_block(const rb_kkt *k, int node, int t)
{
    const kkt_node *nd = &k->node[node];
    for (int e = nd->blk0; e < nd->blk0 + nd->nblk; e++)
        if (k->blk_tgt[e] == t) return e;
    return -1;
}

rb_kkt *rb_kkt_create(const rb_model *m, rb_error *err)
{
    int nb = m->nbody, nv = m->nv, nc = m->nconstr;
    rb_kkt *k = calloc(1, sizeof *k);
    if (!k) return NULL;
    k->n = nv + nc, k->nv = nv, k->nc = nc;

    /* joints with rows, in joint order */
    int nj = 0;
    for (int q = 0; q < m->njoint; q++)
        if (m->joint[q].model == RB_IDEAL) nj++;
    size_t N = (size_t)(nb + nj);
    int *jb = malloc(sizeof(int) * 2 * (size_t)(nj + 1));
    int *jidx = malloc(sizeof(int) * (size_t)(nj + 1));
    int *wgt = malloc(sizeof(int) * (N + 1));
    int *order = malloc(sizeof(int) * (N + 1));
    int *nbr = malloc(sizeof(int) * (N * N + 1));
    int *nnbr = malloc(sizeof(int) * (N + 1));
    int *npos = malloc(sizeof(int) * (N + 1)); /* node of each vertex, -1 for a free body */
    int *used = calloc(N + 1, sizeof(int));    /* per body: ideal joints on it */
    k->row_joint = malloc(sizeof(int) * (size_t)(nc + 1));
    k->eps = calloc((size_t)nc + 1, sizeof(double));
    k->node = calloc(N + 1, sizeof *k->node);
    k->free_body = malloc(sizeof(int) * (size_t)(nb + 1));
    k->cpl = malloc(sizeof(int) * 2 * (size_t)(m->njoint + 1));
    k->cpl_t = malloc(sizeof(int) * 2 * (size_t)(m->njoint + 1));
    if (!jb || !jidx || !wgt || !order || !nbr || !nnbr || !npos || !used || !k->row_joint ||
        !k->eps || !k->node || !k->free_body || !k->cpl || !k->cpl_t)
        goto oom;
    nj = 0;
    for (int q = 0; q < m->njoint; q++) {
        const rb_joint *j = &m->joint[q];
        k->cpl[2 * q] = k->cpl[2 * q + 1] = -1;
        if (j->model != RB_IDEAL) continue;
        RB_ASSERT(j->nrow >= 1 && j->nrow <= BMAX);
        jb[2 * nj] = j->bi, jb[2 * nj + 1] = j->bj, jidx[nj] = q;
        wgt[nb + nj] = j->nrow;
        for (int r = 0; r < j->nrow; r++) k->row_joint[j->row0 + r] = q;
        if (j->bi >= 0) used[j->bi]++;
        if (j->bj >= 0) used[j->bj]++;
        nj++;
    }
    for (int b = 0; b < nb; b++) wgt[b] = 6;
    if (block_order(nb, nj, jb, wgt, order, nbr, nnbr)) goto oom;

    /* nodes in elimination order; free bodies (no neighbours ever) are left out */
    int nn = 0, nblk = 0;
    for (size_t s = 0; s < N; s++) {
        int v = order[s];
        if (v < nb && !used[v]) {
            npos[v] = -1;
            k->free_body[k->nfree++] = v;
            continue;
        }
        kkt_node *nd = &k->node[nn];
        npos[v] = nn++;
        if (v < nb) {
            nd->kind = NODE_BODY, nd->id = v, nd->n = 6, nd->off = 6 * v;
        } else {
            const rb_joint *j = &m->joint[jidx[v - nb]];
            nd->kind = NODE_JOINT, nd->id = jidx[v - nb], nd->n = j->nrow;
            nd->off = nv + j->row0;
        }
        nd->blk0 = nblk;
        nd->nblk = nnbr[v];
        if (nnbr[v] > k->maxblk) k->maxblk = nnbr[v];
        nblk += nnbr[v];
    }
    k->nnode = nn, k->nblk = nblk;
    int npair = 0;
    for (int q = 0; q < nn; q++) {
        k->node[q].pair0 = npair;
        npair += k->node[q].nblk * (k->node[q].nblk - 1) / 2;
    }
    k->blk_tgt = malloc(sizeof(int) * (size_t)(nblk + 1));
    k->pair_blk = malloc(sizeof(int) * (size_t)(npair + 1));
    k->fill = malloc(sizeof(int) * (size_t)(nblk + 1));
    if (!k->blk_tgt || !k->pair_blk || !k->fill) goto oom;
    for (size_t s = 0; s < N; s++) { /* targets, sorted by position (insertion sort) */
        int v = order[s];
        if (npos[v] < 0) continue;
        const kkt_node *nd = &k->node[npos[v]];
        int *t = k->blk_tgt + nd->blk0;
        for (int a = 0; a < nd->nblk; a++) {
            int x = npos[nbr[(size_t)v * N + a]], p = a;
            RB_ASSERT(x > npos[v]);
            while (p > 0 && t[p - 1] > x) t[p] = t[p - 1], p--;
            t[p] = x;
        }
    }
    for (int q = 0; q < nn; q++) {
        const kkt_node *nd = &k->node[q];
        int *pr = k->pair_blk + nd->pair0;
        for (int a = 1; a < nd->nblk; a++)
            for (int b = 0; b < a; b++) {
                int e = find_block(k, k->blk_tgt[nd->blk0 + b], k->blk_tgt[nd->blk0 + a]);
                RB_ASSERT(e >= 0); /* the elimination made them neighbours */
                *pr++ = e;
            }
    }
    /* the blocks of K: joint-body couplings; every other block is fill */
    char *orig = calloc((size_t)nblk + 1, 1);
    if (!orig) goto oom;
    for (int c = 0; c < nj; c++) {
        int q = jidx[c], kc = npos[nb + c];
        for (int s = 0; s < 2; s++) {
            int b = jb[2 * c + s];
            if (b < 0) continue;
            int kb = npos[b], e;
            if (kb < kc) {
                e = find_block(k, kb, kc), k->cpl_t[2 * q + s] = 0;
            } else {
                e = find_block(k, kc, kb), k->cpl_t[2 * q + s] = 1;
            }
            RB_ASSERT(e >= 0);
            k->cpl[2 * q + s] = e;
            orig[e] = 1;
        }
    }
    for (int e = 0; e < nblk; e++)
        if (!orig[e]) k->fill[k->nfill++] = e;
    free(orig);
    free(jb), free(jidx), free(wgt), free(order), free(nbr), free(nnbr), free(npos), free(used);
    return k;
oom:
    free(jb), free(jidx), free(wgt), free(order), free(nbr), free(nnbr), free(npos), free(used);
    rb_kkt_free(k);
    rb_error_set(err, m->source, 0, 0, "out of memory building the constraint solver");
    return NULL;
}

/* Numeric workspace: the numeric arrays only; the structure stays in m->kkt. */
rb_kkt *rb_kkt_work_make(const rb_model *m)
{
    const rb_kkt *s = m->kkt;
    rb_kkt *w = calloc(1, sizeof *w);
    if (!w) return NULL;
    int n = s->n;
    w->n = n, w->nv = s->nv, w->nc = s->nc;
    w->diag = calloc((size_t)BSZ * (size_t)s->nnode + 1, sizeof(double));
    w->tmp = calloc((size_t)BSZ * (size_t)s->maxblk + 1, sizeof(double));
    w->blk = calloc((size_t)BSZ * (size_t)s->nblk + 1, sizeof(double));
    w->Jw = calloc(9 * (size_t)m->nbody + 1, sizeof(double));
    w->x = calloc((size_t)n, sizeof(double));
    w->b = calloc((size_t)n, sizeof(double));
    w->res = calloc((size_t)n, sizeof(double));
    w->y = calloc((size_t)BMAX * (size_t)s->nnode + 1, sizeof(double));
    w->rows = calloc((size_t)s->nc + 1, sizeof(rb_row));
    if (!w->y || !w->diag || !w->tmp || !w->blk || !w->Jw || !w->x || !w->b || !w->res || !w->rows) {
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

/* K into the blocks: M and -E on the diagonal, D in the coupling blocks, zero fill. Blocks
 * are column-major, element (i, c) at BMAX c + i; rows past the target's size stay zero, so
 * every column is a 6-vector and the kernels below run on fixed lengths. */
static void kkt_assemble(const rb_model *m, const rb_kkt *s, rb_kkt *w)
{
    for (int e = 0; e < s->nfill; e++) memset(w->blk + BSZ * s->fill[e], 0, sizeof(double) * BSZ);
    for (int k = 0; k < s->nnode; k++) {
        const kkt_node *nd = &s->node[k];
        double *P = w->diag + BSZ * k;
        if (nd->kind == NODE_BODY) {
            const double *J = w->Jw + 9 * nd->id, mass = m->body[nd->id].mass;
            memset(P, 0, sizeof(double) * BSZ);
            for (int i = 0; i < 3; i++) {
                P[(BMAX + 1) * i] = mass;
                for (int j = 0; j < 3; j++) P[BMAX * (3 + j) + 3 + i] = J[3 * i + j];
            }
            continue;
        }
        const rb_joint *j = &m->joint[nd->id];
        const rb_row *row = w->rows + j->row0;
        memset(P, 0, sizeof(double) * BMAX * (size_t)nd->n);
        for (int r = 0; r < nd->n; r++) P[(BMAX + 1) * r] = -s->eps[j->row0 + r];
        for (int side = 0; side < 2; side++) {
            int e = s->cpl[2 * nd->id + side];
            if (e < 0) continue;
            double *B = w->blk + BSZ * e;
            if (s->cpl_t[2 * nd->id + side]) { /* the joint's block: 6 x nrow, D^T */
                for (int r = 0; r < nd->n; r++)
                    memcpy(B + BMAX * r, row[r].J + 6 * side, 6 * sizeof(double));
            } else { /* the body's block: nrow x 6, D */
                for (int c = 0; c < 6; c++)
                    for (int r = 0; r < BMAX; r++)
                        B[BMAX * c + r] = r < nd->n ? row[r].J[6 * side + c] : 0.0;
            }
        }
    }
}

/* y -= a x on the 6-vectors of the blocks */
static inline void axpy6(double *restrict y, double a, const double *restrict x)
{
    for (int i = 0; i < BMAX; i++) y[i] -= a * x[i];
}

/* Q = S^-1 for a symmetric positive definite S of order m <= 3 (adjugate; lower triangle of
 * S read, Q full). Column-major, strides ls and lq. Returns -1 when det S <= 0. */
static inline __attribute__((always_inline)) int inv_small(const double *S, int ls, double *Q,
                                                            int lq, const int m)
{
    if (m == 1) {
        if (S[0] <= 0.0) return -1;
        Q[0] = 1.0 / S[0];
    } else if (m == 2) {
        double a = S[0], b = S[1], d = S[ls + 1], det = a * d - b * b;
        if (det <= 0.0) return -1;
        double r = 1.0 / det;
        Q[0] = d * r, Q[1] = Q[lq] = -b * r, Q[lq + 1] = a * r;
    } else {
        double a = S[0], b = S[1], c = S[2], d = S[ls + 1], e = S[ls + 2], f = S[2 * ls + 2];
        double c00 = d * f - e * e, c01 = c * e - b * f, c02 = b * e - c * d;
        double c11 = a * f - c * c, c12 = b * c - a * e, c22 = a * d - b * b;
        double det = a * c00 + b * c01 + c * c02;
        if (det <= 0.0) return -1;
        double r = 1.0 / det;
        Q[0] = c00 * r, Q[1] = Q[lq] = c01 * r, Q[2] = Q[2 * lq] = c02 * r;
        Q[lq + 1] = c11 * r, Q[lq + 2] = Q[2 * lq + 1] = c12 * r, Q[2 * lq + 2] = c22 * r;
    }
    return 0;
}

/* Q = S^-1 for a symmetric positive definite S of order n <= 6 (lower triangle read, Q full,
 * both column-major with stride BMAX): by the Schur complement of the leading 3 x 3 when
 * n > 3, so that the critical path holds two small adjugates instead of n square roots. */
static inline __attribute__((always_inline)) int inv_spd(const double *S, double *Q, const int n)
{
    if (n <= 3) return inv_small(S, BMAX, Q, BMAX, n);
    const int m = n - 3;
    double Ai[9], W[9], Sc[9], Si[9];
    if (inv_small(S, BMAX, Ai, 3, 3)) return -1;
    for (int j = 0; j < m; j++) /* W = A^-1 B, B = S[0:3, 3:n] = S[3:n, 0:3]^T */
        for (int i = 0; i < 3; i++)
            W[3 * j + i] = Ai[i] * S[3 + j] + Ai[3 + i] * S[BMAX + 3 + j] +
                           Ai[6 + i] * S[2 * BMAX + 3 + j];
    for (int j = 0; j < m; j++) /* Sc = C - B^T W */
        for (int i = j; i < m; i++)
            Sc[3 * j + i] = S[BMAX * (3 + j) + 3 + i] -
                            (S[3 + i] * W[3 * j] + S[BMAX + 3 + i] * W[3 * j + 1] +
                             S[2 * BMAX + 3 + i] * W[3 * j + 2]);
    if (inv_small(Sc, 3, Si, 3, m)) return -1;
    for (int j = 0; j < m; j++) { /* Q22 = Si, Q12 = -W Si */
        for (int i = 0; i < m; i++) Q[BMAX * (3 + j) + 3 + i] = Si[3 * j + i];
        for (int i = 0; i < 3; i++) {
            double v = 0.0;
            for (int p = 0; p < m; p++) v += W[3 * p + i] * Si[3 * j + p];
            Q[BMAX * (3 + j) + i] = Q[BMAX * i + 3 + j] = -v;
        }
    }
    for (int j = 0; j < 3; j++) /* Q11 = A^-1 - Q12 W^T */
        for (int i = 0; i < 3; i++) {
            double v = Ai[3 * j + i];
            for (int p = 0; p < m; p++) v -= Q[BMAX * (3 + p) + i] * W[3 * p + j];
            Q[BMAX * j + i] = v;
        }
    return 0;
}

/* Eliminate node k of size n (inlined for each n, so that every loop has a fixed length):
 * its pivot P is replaced by P^-1, its blocks K_tk by U_t = K_tk P^-1 (the blocks of the unit
 * lower factor), and the later blocks get K_ab -= U_a K_bk^T. P is definite of known sign
 * (positive for a body, negative for a joint); returns -1 when it is not (a NaN passes, and
 * shows up in the result). */
static inline __attribute__((always_inline)) int eliminate_n(const rb_kkt *s, rb_kkt *w, int k,
                                                              const int n)
{
    const kkt_node *nd = &s->node[k];
    const int nb = nd->nblk;
    const double sg = nd->kind == NODE_BODY ? 1.0 : -1.0;
    double *P = w->diag + BSZ * k, S[BSZ];
    for (int j = 0; j < n; j++)
        for (int i = j; i < n; i++) S[BMAX * j + i] = sg * P[BMAX * j + i];
    if (inv_spd(S, P, n)) return -1;
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++) P[BMAX * j + i] *= sg;
    double *K0 = w->blk + BSZ * nd->blk0, *U0 = w->tmp;
    for (int a = 0; a < nb; a++) { /* U_a = K_a P^-1, column by column */
        const double *K = K0 + BSZ * a;
        double *U = U0 + BSZ * a;
        for (int c = 0; c < n; c++) {
            double u[BMAX] = {0};
            for (int p = 0; p < n; p++) axpy6(u, -P[BMAX * c + p], K + BMAX * p);
            memcpy(U + BMAX * c, u, sizeof u);
        }
    }
    const int *pr = s->pair_blk + nd->pair0;
    for (int a = 0; a < nb; a++) {
        const int ta = s->blk_tgt[nd->blk0 + a], na = s->node[ta].n;
        const double *Ua = U0 + BSZ * a, *Ka = K0 + BSZ * a;
        double *T = w->diag + BSZ * ta;
        for (int j = 0; j < na; j++) {
            double t[BMAX];
            memcpy(t, T + BMAX * j, sizeof t);
            for (int p = 0; p < n; p++) axpy6(t, Ka[BMAX * p + j], Ua + BMAX * p);
            memcpy(T + BMAX * j, t, sizeof t);
        }
        for (int b = 0; b < a; b++) {
            const int tb = s->blk_tgt[nd->blk0 + b], nbb = s->node[tb].n;
            const double *Kb = K0 + BSZ * b;
            T = w->blk + BSZ * *pr++;
            for (int j = 0; j < nbb; j++) {
                double t[BMAX];
                memcpy(t, T + BMAX * j, sizeof t);
                for (int p = 0; p < n; p++) axpy6(t, Kb[BMAX * p + j], Ua + BMAX * p);
                memcpy(T + BMAX * j, t, sizeof t);
            }
        }
    }
    memcpy(K0, U0, sizeof(double) * BSZ * (size_t)nb);
    return 0;
}

static int eliminate(const rb_kkt *s, rb_kkt *w, int k)
{
    switch (s->node[k].n) {
    case 1: return eliminate_n(s, w, k, 1);
    case 2: return eliminate_n(s, w, k, 2);
    case 3: return eliminate_n(s, w, k, 3);
    case 4: return eliminate_n(s, w, k, 4);
    case 5: return eliminate_n(s, w, k, 5);
    default: return eliminate_n(s, w, k, 6);
    }
}

int rb_kkt_factor(const rb_model *m, rb_data *d, double t)
{
    const rb_kkt *s = m->kkt;
    rb_kkt *w = d->kkt_work;
    eval_rows(m, d, t);
    for (int b = 0; b < m->nbody; b++) to_world(d, b, m->body[b].inertia, w->Jw + 9 * b);
    kkt_assemble(m, s, w);
    for (int k = 0; k < s->nnode; k++)
        if (eliminate(s, w, k)) {
            d->warning[RB_WARN_SOLVE]++;
            return -1;
        }
    return 0;
}

/* Forward step of node k (size n) on the padded vector y: y_t -= U_t y_k, then y_k = P^-1 y_k. */
static inline __attribute__((always_inline)) void forward_n(const rb_kkt *s, const rb_kkt *w,
                                                             int k, double *y, const int n)
{
    const kkt_node *nd = &s->node[k];
    const double *Pi = w->diag + BSZ * k;
    double *z = y + BMAX * k, zk[BMAX], x[BMAX] = {0};
    memcpy(zk, z, sizeof zk);
    const double *U = w->blk + BSZ * nd->blk0;
    for (int a = 0; a < nd->nblk; a++, U += BSZ) {
        double *yt = y + BMAX * s->blk_tgt[nd->blk0 + a], t[BMAX];
        memcpy(t, yt, sizeof t);
        for (int c = 0; c < n; c++) axpy6(t, zk[c], U + BMAX * c);
        memcpy(yt, t, sizeof t);
    }
    for (int c = 0; c < n; c++) axpy6(x, -zk[c], Pi + BMAX * c);
    memcpy(z, x, sizeof x);
}

/* Backward step: x_k -= U_t^T x_t. */
static inline __attribute__((always_inline)) void backward_n(const rb_kkt *s, const rb_kkt *w,
                                                              int k, double *y, const int n)
{
    const kkt_node *nd = &s->node[k];
    double *z = y + BMAX * k;
    const double *U = w->blk + BSZ * nd->blk0;
    for (int a = 0; a < nd->nblk; a++, U += BSZ) {
        const double *xt = y + BMAX * s->blk_tgt[nd->blk0 + a];
        for (int c = 0; c < n; c++) {
            double v = 0.0;
            for (int i = 0; i < BMAX; i++) v += U[BMAX * c + i] * xt[i];
            z[c] -= v;
        }
    }
}

void rb_kkt_solve(const rb_model *m, rb_data *d, double *b)
{
    const rb_kkt *s = m->kkt;
    rb_kkt *w = d->kkt_work;
    const int nn = s->nnode;
    double *y = w->y;
    for (int q = 0; q < s->nfree; q++) { /* M^-1 b, the inverse inertia in the body frame */
        int k = s->free_body[q];
        const rb_body *bd = &m->body[k];
        const double *A = d->R + 9 * k;
        double *x = b + 6 * k, u[3], v[3];
        v3_scale(x, x, 1.0 / bd->mass);
        m3_tmulv(u, A, x + 3);
        m3_mulv(v, bd->inv_inertia, u);
        m3_mulv(x + 3, A, v);
    }
    for (int k = 0; k < nn; k++) { /* into the padded node order */
        const kkt_node *nd = &s->node[k];
        memcpy(y + BMAX * k, b + nd->off, sizeof(double) * (size_t)nd->n);
        for (int i = nd->n; i < BMAX; i++) y[BMAX * k + i] = 0.0;
    }
    for (int k = 0; k < nn; k++) /* Lb z = b, then z <- S z */
        switch (s->node[k].n) {
        case 1: forward_n(s, w, k, y, 1); break;
        case 2: forward_n(s, w, k, y, 2); break;
        case 3: forward_n(s, w, k, y, 3); break;
        case 4: forward_n(s, w, k, y, 4); break;
        case 5: forward_n(s, w, k, y, 5); break;
        default: forward_n(s, w, k, y, 6); break;
        }
    for (int k = nn - 1; k >= 0; k--) /* Lb^T x = z */
        switch (s->node[k].n) {
        case 1: backward_n(s, w, k, y, 1); break;
        case 2: backward_n(s, w, k, y, 2); break;
        case 3: backward_n(s, w, k, y, 3); break;
        case 4: backward_n(s, w, k, y, 4); break;
        case 5: backward_n(s, w, k, y, 5); break;
        default: backward_n(s, w, k, y, 6); break;
        }
    for (int k = 0; k < nn; k++) {
        const kkt_node *nd = &s->node[k];
        memcpy(b + nd->off, y + BMAX * k, sizeof(double) * (size_t)nd->n);
    }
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
        const double *Jw = w->Jw + 9 * k; /* the world inertia as factored */
        double t[3];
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
        const double *Jw = w->Jw + 9 * b;
        double h[3], c[3];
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
        const double *Jw = w->Jw + 9 * k;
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
