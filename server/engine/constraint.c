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
 * minimum-norm-like split of the redundant reactions). One step of iterative refinement
 * against E = 0 then removes the regularisation from the result.
 *
 * E is needed only where rows depend on others. A model without dependent rows at its initial
 * pose (the factorisation with E = 0 meets no pivot below 100 eps_r) is solved with E = 0,
 * exactly and without refinement; should a row become dependent on the way (a singular pose),
 * that row alone gets its eps_r when its pivot is met, and the solve is refined.
 *
 * Sparsity: bodies and joints form a graph; the elimination order is a greedy minimum degree
 * on that graph with one rule for stability: a joint is eliminated only after one of its
 * bodies (then its pivot block is -eps - D_b M_b^-1 D_b^T, negative definite). On a tree this
 * is leaves first, Baraff's linear-time order; loops add local fill only. The order is then
 * regrouped by height in the elimination tree (same pivots, same fill), which interleaves
 * independent branches.
 *
 * Factorisation: a block LDL^T over that order, supernodal by construction. The nodes are the
 * bodies (6 x 6 pivot blocks) and the joints (nrow x nrow, nrow <= 6); the fill pattern is
 * the elimination graph, fixed at compile time, so each node keeps the list of later nodes it
 * couples to, one dense block each, and a table of the blocks its elimination updates. Every
 * block is stored as 6 x 6, column-major, zero past its rows, so that the numeric phase runs
 * on 6-vectors of fixed length without index chasing. Quasi-definiteness fixes the sign of the
 * pivots of every block (bodies positive, joints negative), which is checked pivot by pivot
 * inside each block (no pivoting). The forward substitution of the right-hand side runs node
 * by node with the factorisation. Bodies that touch no ideal joint are no node at all: M^-1
 * is applied to them directly.
 *
 * Ownership: everything decided at compile time (the order, the pattern, eps_r and whether E
 * is used) is the plan, rb_kkt_plan, owned by the model and read-only after rb_model_compile;
 * the numbers of a factorisation are the workspace, rb_kkt_work, one per rb_data (in its
 * arena). The kernels take both, (const rb_kkt_plan *s, rb_kkt_work *w).
 */
#include "rb_internal.h"
#include "rb_math.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { BMAX = 6, BSZ = BMAX * BMAX }; /* largest node (a body), stride of every block */

/* The numeric kernels below (RB_KERNEL, rb_internal.h) run on 6-vectors: their AVX2 build
 * does two of the SSE2 build's operations in one. */

enum { NODE_BODY = 0, NODE_JOINT = 1 };

typedef struct kkt_node {
    int kind;       /* NODE_BODY or NODE_JOINT */
    int id;         /* body or joint index */
    int n;          /* size: 6, or the joint's rows */
    int off;        /* first entry in x = [vdot (nv); lambda (nc)] */
    int row0;       /* a joint's first row (nc), -1 for a body */
    int blk0, nblk; /* its off-diagonal blocks, by increasing position of their targets */
    int pair0;      /* its pair table: nblk (nblk - 1) / 2 block indices */
    int leaf;       /* a body whose pivot block no earlier elimination updates: it stays
                       M_k = diag(m I, J_k), and is eliminated with its known inverse */
} kkt_node;

/* The plan: the structure of K and of its factor, fixed at compile time (rb_model.kkt). */
struct rb_kkt_plan {
    int n, nv, nc;  /* unknowns: nv + nc; velocities 6 nbody; constraint rows */
    int nnode;      /* nodes: bodies with ideal joints, and the ideal joints */
    int nblk;       /* off-diagonal blocks of the factor (of K and fill) */
    int nfill;      /* of them, blocks that are zero in K */
    int nfree;      /* bodies without ideal joints (no node) */
    int maxblk;     /* most off-diagonal blocks of one node */
    kkt_node *node; /* (nnode) in elimination order */
    int *blk_tgt;   /* (nblk): the later node a block couples to; block e of node k is
                       (n of blk_tgt[e]) x (n of k), column-major with stride BMAX */
    int *pair_blk;  /* for node k, pairs a > b of its blocks (a outer): the block of node
                       blk_tgt[b] that couples to blk_tgt[a], updated by X_a X_b^T */
    int *fill;      /* (nfill): blocks that are zero in K (fill-in) */
    int *free_body; /* (nfree): bodies without ideal joints */
    int *cpl;       /* (2 njoint): block of joint q with its body of side s, -1: none */
    int *cpl_t;     /* (2 njoint): 1 when that block is the joint's (6 x nrow), 0 the body's
                       (nrow x 6) */
    int nideal;
    int *ideal;     /* (nideal): the joints with rows (ideal joints), in joint order */
    int *row_joint; /* (nc): joint of each row */
    double *eps;    /* (nc): regularisation eps_r of each row (units of (D M^-1 D^T)_rr) */
    double *tiny;   /* (nc): a pivot of a row below this (in magnitude) is a dependent row */
    int regularize; /* 1: E on every row (models with redundant rows); 0: E = 0, and only a
                       row found dependent during the factorisation gets its eps_r */
};

/* The workspace: the numbers of one factorisation and solve (rb_data.kkt_work), in the
 * rb_data's arena. */
struct rb_kkt_work {
    int perturbed; /* the last factorisation regularised some row (a dependent row met) */
    double *diag;  /* (36 nnode): pivot blocks P (lower triangle), then L of P = L D L^T */
    double *dinv;  /* (6 nnode): 1 / D of each pivot block */
    double *tmp;   /* (36 max nblk): the Y blocks of the node being eliminated */
    double *blk;   /* (36 nblk): off-diagonal blocks of K, then of Lb */
    double *Jw;    /* (9 nbody): world inertia A J' A^T as factored (kg m^2) */
    double *Wi;    /* (9 nbody): its inverse A J'^-1 A^T, for the leaf bodies only */
    double *x, *b; /* (n): solution, right-hand side kept for refinement */
    double *res;   /* (n): residual */
    double *sg;    /* (n): the spin coupling's torque vector g */
    double *sz;    /* (n): K^-1 g */
    double *y;     /* (6 nnode): the solve's vector in node order, zero padded */
    rb_row *rows;  /* (nc): the rows of the ideal joints at the last evaluation */
    /* The factor is a function of what kkt_assemble reads: the world inertias (body
     * rotations), the rows' Jacobians (body positions and rotations, and the driven joints'
     * u(t)), and the plan. key holds those inputs of the factor in diag/blk/dinv: the
     * rotations and positions of the bodies, then the Jacobians of the driven joints' rows
     * (the others depend on the positions and rotations alone). While it matches, the factor
     * is reused (rb_constraints_solve): the end-of-step evaluation and the next tick's
     * restart stage are at the same state. */
    double *key;   /* (nkey) */
    int nkey;      /* 12 nbody + 12 nkrow */
    int nkrow;     /* rows of the driven ideal joints */
    int *krow;     /* (nkrow) their indices */
    int key_ok;    /* key describes the factor in the workspace */
    long nfactor;  /* factorisations made by rb_constraints_solve */
    long nreuse;   /* of its calls, those that reused the factor */
    int ndrv;      /* ideal joints driven by an input channel */
    int *drv;      /* (ndrv) their indices */
    long nproject; /* velocity projections made by rb_kkt_drive_rates_changed */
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
#define ADJ(a, b) (adj[(size_t)(a)*W + (b) / 64] >> ((b) % 64) & 1u)
#define SET(a, b) (adj[(size_t)(a)*W + (b) / 64] |= (uint64_t)1 << ((b) % 64))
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

/* Reorder an elimination order by height in its elimination tree (leaves first, stable): the
 * same fill and the same pivots, but independent branches (the corners of a car) interleave,
 * so that their dependency chains overlap in the processor. A node's later neighbours are its
 * ancestors, hence higher: the order stays valid, a joint still after one of its bodies.
 * pos: workspace (N). */
static void level_schedule(int N, int *order, const int *nbr, const int *nnbr, int *pos)
{
    int *h = calloc((size_t)N + 1, sizeof(int)), *tmp = malloc(sizeof(int) * ((size_t)N + 1));
    if (!h || !tmp) { /* keep the order as it is */
        free(h), free(tmp);
        return;
    }
    for (int s = 0; s < N; s++)
        pos[order[s]] = s;
    for (int s = 0; s < N; s++) { /* the parent: the first of the later neighbours */
        int v = order[s], par = -1;
        for (int a = 0; a < nnbr[v]; a++) {
            int u = nbr[(size_t)v * N + a];
            if (par < 0 || pos[u] < pos[par]) par = u;
        }
        if (par >= 0 && h[par] < h[v] + 1) h[par] = h[v] + 1;
    }
    int nt = 0;
    for (int lev = 0; nt < N; lev++)
        for (int s = 0; s < N; s++)
            if (h[order[s]] == lev) tmp[nt++] = order[s];
    memcpy(order, tmp, sizeof(int) * (size_t)N);
    free(h), free(tmp);
}

void rb_kkt_plan_free(rb_kkt_plan *k)
{
    if (!k) return;
    free(k->node), free(k->blk_tgt), free(k->pair_blk), free(k->fill), free(k->free_body);
    free(k->cpl), free(k->cpl_t), free(k->ideal), free(k->row_joint), free(k->eps), free(k->tiny);
    free(k);
}

/* Block of node k that couples to node t, or -1. */
static int find_block(const rb_kkt_plan *k, int node, int t)
{
    const kkt_node *nd = &k->node[node];
    for (int e = nd->blk0; e < nd->blk0 + nd->nblk; e++)
        if (k->blk_tgt[e] == t) return e;
    return -1;
}

rb_kkt_plan *rb_kkt_plan_make(const rb_model *m, rb_error *err)
{
    int nb = m->nbody, nv = m->nv, nc = m->nconstr;
    rb_kkt_plan *k = calloc(1, sizeof *k);
    if (!k) return NULL;
    k->n = nv + nc, k->nv = nv, k->nc = nc;

    /* joints with rows, in joint order */
    int nj = 0;
    for (int q = 0; q < m->njoint; q++)
        if (m->joint[q].model == RB_IDEAL) nj++;
    size_t N = (size_t)(nb + nj);
    int *jb = malloc(sizeof(int) * 2 * (size_t)(nj + 1));
    int *jidx = k->ideal = malloc(sizeof(int) * (size_t)(nj + 1));
    int *wgt = malloc(sizeof(int) * (N + 1));
    int *order = malloc(sizeof(int) * (N + 1));
    int *nbr = malloc(sizeof(int) * (N * N + 1));
    int *nnbr = malloc(sizeof(int) * (N + 1));
    int *npos = malloc(sizeof(int) * (N + 1)); /* node of each vertex, -1 for a free body */
    int *used = calloc(N + 1, sizeof(int));    /* per body: ideal joints on it */
    k->row_joint = malloc(sizeof(int) * (size_t)(nc + 1));
    k->eps = calloc((size_t)nc + 1, sizeof(double));
    k->tiny = calloc((size_t)nc + 1, sizeof(double));
    k->regularize = 1;
    k->node = calloc(N + 1, sizeof *k->node);
    k->free_body = malloc(sizeof(int) * (size_t)(nb + 1));
    k->cpl = malloc(sizeof(int) * 2 * (size_t)(m->njoint + 1));
    k->cpl_t = malloc(sizeof(int) * 2 * (size_t)(m->njoint + 1));
    if (!jb || !jidx || !wgt || !order || !nbr || !nnbr || !npos || !used || !k->row_joint ||
        !k->eps || !k->tiny || !k->node || !k->free_body || !k->cpl || !k->cpl_t)
        goto oom;
    nj = 0;
    for (int q = 0; q < m->njoint; q++) {
        const rb_joint *j = &m->joint[q];
        k->cpl[2 * q] = k->cpl[2 * q + 1] = -1;
        if (j->model != RB_IDEAL) continue;
        RB_ASSERT(j->nrow >= 1 && j->nrow <= BMAX);
        jb[2 * nj] = j->bi, jb[2 * nj + 1] = j->bj, jidx[nj] = q;
        wgt[nb + nj] = j->nrow;
        for (int r = 0; r < j->nrow; r++)
            k->row_joint[j->row0 + r] = q;
        if (j->bi >= 0) used[j->bi]++;
        if (j->bj >= 0) used[j->bj]++;
        nj++;
    }
    for (int b = 0; b < nb; b++)
        wgt[b] = 6;
    if (block_order(nb, nj, jb, wgt, order, nbr, nnbr)) goto oom;
    level_schedule((int)N, order, nbr, nnbr, npos);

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
            nd->kind = NODE_BODY, nd->id = v, nd->n = 6, nd->off = 6 * v, nd->row0 = -1;
        } else {
            const rb_joint *j = &m->joint[jidx[v - nb]];
            nd->kind = NODE_JOINT, nd->id = jidx[v - nb], nd->n = j->nrow;
            nd->off = nv + j->row0, nd->row0 = j->row0;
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
            while (p > 0 && t[p - 1] > x)
                t[p] = t[p - 1], p--;
            t[p] = x;
        }
    }
    for (int q = 0; q < nn; q++) /* a body no earlier node couples to keeps its M_k */
        k->node[q].leaf = k->node[q].kind == NODE_BODY;
    for (int e = 0; e < nblk; e++)
        k->node[k->blk_tgt[e]].leaf = 0;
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
    free(jb), free(wgt), free(order), free(nbr), free(nnbr), free(npos), free(used);
    k->nideal = nj;
    return k;
oom:
    free(jb), free(wgt), free(order), free(nbr), free(nnbr), free(npos), free(used);
    rb_kkt_plan_free(k);
    rb_error_set(err, m->source, 0, 0, "out of memory building the constraint solver");
    return NULL;
}

rb_kkt_work *rb_kkt_work_take(const rb_model *m, rb_arena *a)
{
    const rb_kkt_plan *s = m->kkt;
    const size_t nn = (size_t)s->nnode, n = (size_t)s->n, d = sizeof(double);
    rb_kkt_work *w = rb_arena_take(a, sizeof *w);
    double *diag = rb_arena_take(a, d * BSZ * nn), *tmp = rb_arena_take(a, d * BSZ * s->maxblk);
    double *dinv = rb_arena_take(a, d * BMAX * nn), *blk = rb_arena_take(a, d * BSZ * s->nblk);
    double *Jw = rb_arena_take(a, d * 9 * m->nbody), *Wi = rb_arena_take(a, d * 9 * m->nbody);
    double *x = rb_arena_take(a, d * n), *b = rb_arena_take(a, d * n);
    double *res = rb_arena_take(a, d * n), *y = rb_arena_take(a, d * BMAX * nn);
    double *sg = rb_arena_take(a, d * n), *sz = rb_arena_take(a, d * n);
    rb_row *rows = rb_arena_take(a, sizeof(rb_row) * (size_t)s->nc);
    int nkrow = 0;
    for (int q = 0; q < m->njoint; q++)
        if (m->joint[q].model == RB_IDEAL && m->joint[q].drive.kind != RB_DRIVE_NONE)
            nkrow += m->joint[q].nrow;
    const int nkey = 12 * m->nbody + 12 * nkrow;
    double *key = rb_arena_take(a, d * (size_t)nkey);
    int *krow = rb_arena_take(a, sizeof(int) * (size_t)(nkrow > 0 ? nkrow : 1));
    int ndrv = 0;
    for (int q = 0; q < m->njoint; q++)
        if (m->joint[q].model == RB_IDEAL && m->joint[q].drive.kind == RB_DRIVE_INPUT) ndrv++;
    int *drv = rb_arena_take(a, sizeof(int) * (size_t)(ndrv > 0 ? ndrv : 1));
    if (!w) return NULL; /* sizing */
    w->ndrv = 0, w->drv = drv, w->nproject = 0;
    for (int q = 0; q < m->njoint; q++)
        if (m->joint[q].model == RB_IDEAL && m->joint[q].drive.kind == RB_DRIVE_INPUT)
            drv[w->ndrv++] = q;
    nkrow = 0;
    for (int q = 0; q < m->njoint; q++)
        if (m->joint[q].model == RB_IDEAL && m->joint[q].drive.kind != RB_DRIVE_NONE)
            for (int r = 0; r < m->joint[q].nrow; r++)
                krow[nkrow++] = m->joint[q].row0 + r;
    w->krow = krow, w->nkrow = nkrow;
    w->diag = diag, w->tmp = tmp, w->dinv = dinv, w->blk = blk, w->Jw = Jw, w->Wi = Wi;
    w->x = x, w->b = b, w->res = res, w->y = y, w->rows = rows, w->sg = sg, w->sz = sz;
    w->key = key, w->nkey = nkey, w->key_ok = 0, w->nfactor = w->nreuse = 0;
    return w;
}

double rb_kkt_row_eps(const rb_model *m, int r, int *regularize)
{
    RB_ASSERT(m->kkt && r >= 0 && r < m->kkt->nc);
    if (regularize) *regularize = m->kkt->regularize;
    return m->kkt->eps[r];
}

rb_row *rb_kkt_rows(rb_data *d)
{
    return d->kkt_work->rows;
}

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
            Jw[3 * i + j] =
                T[3 * i] * A[3 * j] + T[3 * i + 1] * A[3 * j + 1] + T[3 * i + 2] * A[3 * j + 2];
}

/* K into the blocks: M and -E on the diagonal, D in the coupling blocks, zero fill. Blocks
 * are column-major, element (i, c) at BMAX c + i; rows past the target's size stay zero, so
 * every column is a 6-vector and the kernels below run on fixed lengths. */
static void kkt_assemble(const rb_model *m, const rb_kkt_plan *s, rb_kkt_work *w)
{
    for (int e = 0; e < s->nfill; e++) { /* plain stores (a memset compiles to rep stos) */
        double *B = w->blk + BSZ * s->fill[e];
        for (int i = 0; i < BSZ; i += 2)
            B[i] = B[i + 1] = 0.0;
    }
    for (int k = 0; k < s->nnode; k++) {
        const kkt_node *nd = &s->node[k];
        double *P = w->diag + BSZ * k; /* the factor reads the lower triangle only */
        if (nd->leaf) continue;        /* eliminate_leaf reads M_k^-1 instead */
        if (nd->kind == NODE_BODY) {
            const double *J = w->Jw + 9 * nd->id, mass = m->body[nd->id].mass;
            for (int c = 0; c < 3; c++) {
                double *Pc = P + BMAX * c, *Pr = P + BMAX * (3 + c);
                Pc[0] = Pc[1] = Pc[2] = Pc[3] = Pc[4] = Pc[5] = 0.0;
                Pc[c] = mass;
                Pr[0] = Pr[1] = Pr[2] = 0.0;
                Pr[3] = J[c], Pr[4] = J[3 + c], Pr[5] = J[6 + c];
            }
            continue;
        }
        const rb_joint *j = &m->joint[nd->id];
        const rb_row *row = w->rows + j->row0;
        const int n = nd->n;
        for (int c = 0; c < n; c++) {
            double *Pc = P + BMAX * c;
            Pc[0] = Pc[1] = Pc[2] = Pc[3] = Pc[4] = Pc[5] = 0.0;
            Pc[c] = s->regularize ? -s->eps[j->row0 + c] : 0.0;
        }
        for (int side = 0; side < 2; side++) {
            int e = s->cpl[2 * nd->id + side];
            if (e < 0) continue;
            double *B = w->blk + BSZ * e;
            if (s->cpl_t[2 * nd->id + side]) { /* the joint's block: 6 x nrow, D^T */
                for (int r = 0; r < n; r++) {
                    const double *J = row[r].J + 6 * side;
                    double *Br = B + BMAX * r;
                    Br[0] = J[0], Br[1] = J[1], Br[2] = J[2], Br[3] = J[3], Br[4] = J[4],
                    Br[5] = J[5];
                }
            } else { /* the body's block: nrow x 6, D, zero rows past nrow */
                for (int c = 0; c < 6; c++) {
                    double *Bc = B + BMAX * c;
                    Bc[0] = Bc[1] = Bc[2] = Bc[3] = Bc[4] = Bc[5] = 0.0;
                }
                for (int r = 0; r < n; r++) {
                    const double *J = row[r].J + 6 * side;
                    for (int c = 0; c < 6; c++)
                        B[BMAX * c + r] = J[c];
                }
            }
        }
    }
}

/* A 6-vector into registers and back, element by element: a memcpy is expanded into 16-byte
 * moves through the stack, which the AVX2 kernels then read back as 32-byte vectors, and a
 * load spanning two stores is not forwarded (a stall of the length of a cache access). */
static inline __attribute__((always_inline)) void load6(double *restrict t,
                                                        const double *restrict a)
{
    t[0] = a[0], t[1] = a[1], t[2] = a[2], t[3] = a[3], t[4] = a[4], t[5] = a[5];
}
static inline __attribute__((always_inline)) void store6(double *restrict a,
                                                         const double *restrict t)
{
    a[0] = t[0], a[1] = t[1], a[2] = t[2], a[3] = t[3], a[4] = t[4], a[5] = t[5];
}

/* y -= a x on the 6-vectors of the blocks (columns, zero past the block's rows) */
static inline __attribute__((always_inline)) void axpy6(double *restrict y, double a,
                                                        const double *restrict x)
{
#pragma GCC unroll 6
    for (int i = 0; i < BMAX; i++)
        y[i] -= a * x[i];
}

/* Columns j0, j0 + 1 of a symmetric block: T -= Y U^T on rows j0..5 (the lower part). */
static inline __attribute__((always_inline)) void
syrk_pair(double *T, const double *Y, const double *U, const int j0, const int n)
{
    double t0[BMAX], t1[BMAX];
#pragma GCC unroll 6
    for (int i = j0; i < BMAX; i++) {
        t0[i] = T[BMAX * j0 + i];
        t1[i] = T[BMAX * (j0 + 1) + i];
    }
#pragma GCC unroll 6
    for (int p = 0; p < n; p++) {
        const double a = Y[BMAX * p + j0], b = Y[BMAX * p + j0 + 1], *u = U + BMAX * p;
#pragma GCC unroll 6
        for (int i = j0; i < BMAX; i++) {
            t0[i] -= a * u[i];
            t1[i] -= b * u[i];
        }
    }
#pragma GCC unroll 6
    for (int i = j0; i < BMAX; i++) {
        T[BMAX * j0 + i] = t0[i];
        T[BMAX * (j0 + 1) + i] = t1[i];
    }
}

/* Elimination of one node of size n. The inner loops run on 6-vectors of fixed length; the
 * loops over n stay loops: specialising them for each n makes the code five times larger and
 * slower (the factorisation of the car no longer fits the instruction cache). The pivot
 * block P = L D L^T (L unit lower in place of P, 1/D into dinv); D has the sign of the node
 * (positive for a body, negative for a joint: quasi-definiteness), checked pivot by pivot. Its
 * blocks K_tk become U_t = K_tk L^-T D^-1, the off-diagonal blocks of the unit lower factor, and
 * the later blocks get the Schur update K_ab -= U_a D U_b^T. The solve uses L and D by
 * substitution, not an explicit inverse: with the tiny pivots of redundant rows an inverse would
 * spread their rounding over every entry. A pivot of the wrong sign fails the factorisation (a NaN
 * passes, and shows up in the result). */
typedef struct elim {
    const kkt_node *nd;
    double sg; /* sign of the pivots */
    double *L, *ri, *U0, *Y0;
    double C[BSZ], r[BMAX]; /* C = L D by columns (rows below the diagonal), 1/D */
} elim;

static inline __attribute__((always_inline)) void elim_begin(const rb_kkt_plan *s, rb_kkt_work *w,
                                                             int k, double *Y0, elim *e)
{
    e->nd = &s->node[k];
    e->sg = e->nd->kind == NODE_BODY ? 1.0 : -1.0;
    e->L = w->diag + BSZ * k, e->ri = w->dinv + BMAX * k;
    e->U0 = w->blk + BSZ * e->nd->blk0, e->Y0 = Y0;
}

/* Column j of C (above the diagonal: junk), then column j of each Y = K L^-T (into tmp) and
 * U = Y D^-1 (in place of K): the substitution trails the factorisation instead of waiting
 * for it. The pivot is summed apart, in the order that puts a single multiply between one
 * reciprocal and the next pivot: the chain of divisions is the critical path. */
static inline __attribute__((always_inline)) int elim_col(const rb_kkt_plan *s, rb_kkt_work *w,
                                                          elim *e, const int j)
{
    const kkt_node *nd = e->nd;
    double *C = e->C, *r = e->r, *L = e->L;
    double dj = L[(BMAX + 1) * j];
#pragma GCC unroll 6
    for (int p = 0; p < j; p++)
        dj -= (C[BMAX * p + j] * C[BMAX * p + j]) * r[p];
    if (!s->regularize && nd->row0 >= 0 && !(-dj > s->tiny[nd->row0 + j]) && !isnan(dj)) {
        dj -= s->eps[nd->row0 + j]; /* a dependent row: regularise it alone */
        w->perturbed = 1;
    }
    if (!(e->sg * dj > 0.0) && !isnan(dj)) return -1;
    r[j] = 1.0 / dj;
    double v[BMAX];
#pragma GCC unroll 6
    for (int i = 0; i < BMAX; i++)
        v[i] = L[BMAX * j + i];
#pragma GCC unroll 6
    for (int p = 0; p < j; p++)
        axpy6(v, C[BMAX * p + j] * r[p], C + BMAX * p);
    v[j] = dj;
#pragma GCC unroll 6
    for (int i = 0; i < BMAX; i++) {
        C[BMAX * j + i] = v[i];
        L[BMAX * j + i] = v[i] * r[j];
    }
    e->ri[j] = r[j];
    for (int a = 0; a < nd->nblk; a++) {
        double *U = e->U0 + BSZ * a, *Y = e->Y0 + BSZ * a, y[BMAX];
#pragma GCC unroll 6
        for (int i = 0; i < BMAX; i++)
            y[i] = U[BMAX * j + i];
#pragma GCC unroll 6
        for (int p = 0; p < j; p++)
            axpy6(y, C[BMAX * p + j] * r[p], Y + BMAX * p);
#pragma GCC unroll 6
        for (int i = 0; i < BMAX; i++) {
            Y[BMAX * j + i] = y[i];
            U[BMAX * j + i] = y[i] * r[j];
        }
    }
    return 0;
}

/* The Schur updates of the later blocks. */
static inline __attribute__((always_inline)) void elim_end(const rb_kkt_plan *s, rb_kkt_work *w,
                                                           elim *e, const int n)
{
    const kkt_node *nd = e->nd;
    const int *pr = s->pair_blk + nd->pair0;
    for (int a = 0; a < nd->nblk; a++) {
        const int ta = s->blk_tgt[nd->blk0 + a], na = s->node[ta].n;
        const double *Ua = e->U0 + BSZ * a, *Ya = e->Y0 + BSZ * a;
        double *T = w->diag + BSZ * ta;
        syrk_pair(T, Ya, Ua, 0, n);
        if (na > 2) syrk_pair(T, Ya, Ua, 2, n);
        if (na > 4) syrk_pair(T, Ya, Ua, 4, n);
        for (int b = 0; b < a; b++) {
            const int nbb = s->node[s->blk_tgt[nd->blk0 + b]].n;
            const double *Yb = e->Y0 + BSZ * b;
            T = w->blk + BSZ * *pr++;
            for (int j = 0; j < nbb; j++) {
                double t[BMAX];
                load6(t, T + BMAX * j);
#pragma GCC unroll 6
                for (int p = 0; p < n; p++)
                    axpy6(t, Yb[BMAX * p + j], Ua + BMAX * p);
                store6(T + BMAX * j, t);
            }
        }
    }
}

static inline __attribute__((always_inline)) int eliminate_n(const rb_kkt_plan *s, rb_kkt_work *w,
                                                             int k, const int n)
{
    elim e;
    elim_begin(s, w, k, w->tmp, &e);
#pragma GCC unroll 6
    for (int j = 0; j < n; j++)
        if (elim_col(s, w, &e, j)) return -1;
    elim_end(s, w, &e, n);
    return 0;
}

/* Forward step of node k (size n) on the padded vector y: z = L^-1 y_k, y_t -= U_t z,
 * y_k = D^-1 z. */
static inline __attribute__((always_inline)) void
forward_n(const rb_kkt_plan *s, const rb_kkt_work *w, int k, double *y, const int n)
{
    const kkt_node *nd = &s->node[k];
    const double *L = w->diag + BSZ * k, *r = w->dinv + BMAX * k;
    double *yk = y + BMAX * k, z[BMAX] = {0};
#pragma GCC unroll 6
    for (int c = 0; c < n; c++) {
        double v = yk[c];
#pragma GCC unroll 6
        for (int p = 0; p < c; p++)
            v -= L[BMAX * p + c] * z[p];
        z[c] = v;
    }
    const double *U = w->blk + BSZ * nd->blk0;
    for (int a = 0; a < nd->nblk; a++, U += BSZ) {
        double *yt = y + BMAX * s->blk_tgt[nd->blk0 + a], t[BMAX];
        load6(t, yt);
#pragma GCC unroll 6
        for (int c = 0; c < n; c++)
            axpy6(t, z[c], U + BMAX * c);
        store6(yt, t);
    }
#pragma GCC unroll 6
    for (int c = 0; c < n; c++)
        yk[c] = z[c] * r[c];
}

/* Backward step: z = y_k - U_t^T x_t, x_k = L^-T z. */
static inline __attribute__((always_inline)) void backward_n(const rb_kkt_plan *s,
                                                             const rb_kkt_work *w, int k, double *y,
                                                             const int n, const int unit)
{
    const kkt_node *nd = &s->node[k];
    const double *L = w->diag + BSZ * k;
    double *yk = y + BMAX * k, z[BMAX];
#pragma GCC unroll 6
    for (int c = 0; c < n; c++)
        z[c] = yk[c];
    const double *U = w->blk + BSZ * nd->blk0;
    for (int a = 0; a < nd->nblk; a++, U += BSZ) {
        const double *xt = y + BMAX * s->blk_tgt[nd->blk0 + a];
#pragma GCC unroll 6
        for (int c = 0; c < n; c++) {
            double v = 0.0;
#pragma GCC unroll 6
            for (int i = 0; i < BMAX; i++)
                v += U[BMAX * c + i] * xt[i];
            z[c] -= v;
        }
    }
#pragma GCC unroll 6
    for (int c = n - 1; c >= 0 && !unit; c--) { /* L^-T (none for a leaf body: L = I) */
        double v = z[c];
#pragma GCC unroll 6
        for (int p = c + 1; p < n; p++)
            v -= L[BMAX * c + p] * z[p];
        z[c] = v;
    }
#pragma GCC unroll 6
    for (int c = 0; c < n; c++)
        yk[c] = z[c];
}

/* A leaf body k: its pivot block is M_k = diag(m I, J_k) as assembled, whose inverse
 * diag(I / m, W_k), W_k = A J'^-1 A^T, is known (kkt_prepare): the factor is L_kk = I, D_k = M_k
 * and U_t = K_tk M_k^-1, with no pivot to check (M_k is positive definite) and no chain of
 * divisions. Y_t = K_tk L_kk^-T = K_tk for the Schur updates of elim_end. 1/m is in dinv[0]. */
static inline __attribute__((always_inline)) void eliminate_leaf(const rb_kkt_plan *s,
                                                                 rb_kkt_work *w, int k)
{
    elim e;
    elim_begin(s, w, k, w->tmp, &e);
    const double im = e.ri[0], *W = w->Wi + 9 * e.nd->id;
    for (int a = 0; a < e.nd->nblk; a++) {
        double *U = e.U0 + BSZ * a, *Y = e.Y0 + BSZ * a;
        memcpy(Y, U, sizeof(double) * BSZ);
#pragma GCC unroll 6
        for (int i = 0; i < 3 * BMAX; i++)
            U[i] = Y[i] * im;
        for (int c = 0; c < 3; c++) /* column 3 + c: sum_d K_(3+d) W_dc */
#pragma GCC unroll 6
            for (int i = 0; i < BMAX; i++)
                U[BMAX * (3 + c) + i] = Y[3 * BMAX + i] * W[c] + Y[4 * BMAX + i] * W[3 + c] +
                                        Y[5 * BMAX + i] * W[6 + c];
    }
    elim_end(s, w, &e, BMAX);
}

/* Forward step of a leaf body: z = y_k, y_t -= U_t z, y_k = M_k^-1 z. */
static inline __attribute__((always_inline)) void
forward_leaf(const rb_kkt_plan *s, const rb_kkt_work *w, int k, double *y)
{
    const kkt_node *nd = &s->node[k];
    double *yk = y + BMAX * k;
    const double im = w->dinv[BMAX * k], *W = w->Wi + 9 * nd->id;
    const double *U = w->blk + BSZ * nd->blk0;
    for (int a = 0; a < nd->nblk; a++, U += BSZ) {
        double *yt = y + BMAX * s->blk_tgt[nd->blk0 + a], t[BMAX];
        load6(t, yt);
#pragma GCC unroll 6
        for (int c = 0; c < BMAX; c++)
            axpy6(t, yk[c], U + BMAX * c);
        store6(yt, t);
    }
    double wz[3];
    m3_mulv(wz, W, yk + 3);
    yk[0] *= im, yk[1] *= im, yk[2] *= im;
    v3_copy(yk + 3, wz);
}

/* Eliminate node k, and when y is given, take the forward step of the solve on it at once:
 * its short dependency chain hides behind the factorisation's. */
RB_KERNEL static int eliminate(const rb_kkt_plan *s, rb_kkt_work *w, int k, double *y)
{
    if (s->node[k].leaf) {
        eliminate_leaf(s, w, k);
        if (y) forward_leaf(s, w, k, y);
        return 0;
    }
    const int n = s->node[k].n < BMAX ? s->node[k].n : BMAX; /* (always): tells the compiler */
    if (eliminate_n(s, w, k, n)) return -1;
    if (y) forward_n(s, w, k, y, n);
    return 0;
}

/* K (rows and world inertias from kkt_prepare), then its factorisation, with the forward step
 * on y if given. */
RB_KERNEL static int kkt_factor(const rb_model *m, rb_data *d, double *y)
{
    const rb_kkt_plan *s = m->kkt;
    rb_kkt_work *w = d->kkt_work;
    kkt_assemble(m, s, w);
    w->perturbed = 0;
    for (int k = 0; k < s->nnode; k++)
        if (eliminate(s, w, k, y)) {
            d->warning[RB_WARN_SOLVE]++;
            return -1;
        }
    return 0;
}

/* The rows of every ideal joint and the world inertias at the kinematics in d. */
static void kkt_prepare(const rb_model *m, rb_data *d, double t)
{
    rb_kkt_work *w = d->kkt_work;
    eval_rows(m, d, t);
    for (int b = 0; b < m->nbody; b++)
        to_world(d, b, m->body[b].inertia, w->Jw + 9 * b);
    const rb_kkt_plan *s = m->kkt;
    for (int k = 0; k < s->nnode; k++) /* the leaf bodies' M_k^-1 */
        if (s->node[k].leaf) {
            const rb_body *b = &m->body[s->node[k].id];
            to_world(d, s->node[k].id, b->inv_inertia, w->Wi + 9 * s->node[k].id);
            w->dinv[BMAX * k] = 1.0 / b->mass;
        }
}

int rb_kkt_factor(const rb_model *m, rb_data *d, double t)
{
    d->kkt_work->key_ok = 0; /* (no key kept: the callers are not on the real-time path) */
    kkt_prepare(m, d, t);
    return kkt_factor(m, d, NULL);
}

/* b (nv + nc) into the padded node order y. Free bodies (no node) get M^-1 b at once, in
 * place in b, with the inverse inertia in the body frame. */
static void kkt_gather(const rb_model *m, const rb_data *d, double *b, double *y)
{
    const rb_kkt_plan *s = m->kkt;
    for (int q = 0; q < s->nfree; q++) {
        int k = s->free_body[q];
        const rb_body *bd = &m->body[k];
        const double *A = d->R + 9 * k;
        double *x = b + 6 * k, u[3], v[3];
        v3_scale(x, x, 1.0 / bd->mass);
        m3_tmulv(u, A, x + 3);
        m3_mulv(v, bd->inv_inertia, u);
        m3_mulv(x + 3, A, v);
    }
    for (int k = 0; k < s->nnode; k++) {
        const kkt_node *nd = &s->node[k];
        double *yk = y + BMAX * k;
        for (int i = 0; i < nd->n; i++)
            yk[i] = b[nd->off + i];
        for (int i = nd->n; i < BMAX; i++)
            yk[i] = 0.0;
    }
}

/* The backward substitution on y, then y back into b. */
RB_KERNEL static void kkt_backward(const rb_model *m, const rb_data *d, double *y, double *b)
{
    const rb_kkt_plan *s = m->kkt;
    const rb_kkt_work *w = d->kkt_work;
    for (int k = s->nnode - 1; k >= 0; k--)
        if (s->node[k].leaf)
            backward_n(s, w, k, y, 6, 1);
        else
            switch (s->node[k].n) {
            case 1:
                backward_n(s, w, k, y, 1, 0);
                break;
            case 2:
                backward_n(s, w, k, y, 2, 0);
                break;
            case 3:
                backward_n(s, w, k, y, 3, 0);
                break;
            case 4:
                backward_n(s, w, k, y, 4, 0);
                break;
            case 5:
                backward_n(s, w, k, y, 5, 0);
                break;
            default:
                backward_n(s, w, k, y, 6, 0);
                break;
            }
    for (int k = 0; k < s->nnode; k++) {
        const kkt_node *nd = &s->node[k];
        for (int i = 0; i < nd->n; i++)
            b[nd->off + i] = y[BMAX * k + i];
    }
}

/* The forward substitution on y with the factor in the workspace: the same operations in the
 * same order as the one eliminate interleaves with the factorisation. */
RB_KERNEL static void kkt_forward(const rb_model *m, const rb_data *d, double *y)
{
    const rb_kkt_plan *s = m->kkt;
    const rb_kkt_work *w = d->kkt_work;
    for (int k = 0; k < s->nnode; k++)
        if (s->node[k].leaf)
            forward_leaf(s, w, k, y);
        else
            switch (s->node[k].n) {
            case 1:
                forward_n(s, w, k, y, 1);
                break;
            case 2:
                forward_n(s, w, k, y, 2);
                break;
            case 3:
                forward_n(s, w, k, y, 3);
                break;
            case 4:
                forward_n(s, w, k, y, 4);
                break;
            case 5:
                forward_n(s, w, k, y, 5);
                break;
            default:
                forward_n(s, w, k, y, 6);
                break;
            }
}

RB_KERNEL void rb_kkt_solve(const rb_model *m, rb_data *d, double *b)
{
    double *y = d->kkt_work->y;
    kkt_gather(m, d, b, y);
    kkt_forward(m, d, y);
    kkt_backward(m, d, y, b);
}

static void spin_couple_kkt(const rb_model *m, rb_data *d, double a);

void rb_kkt_force_acc(const rb_model *m, rb_data *d)
{
    const rb_kkt_plan *s = m->kkt;
    double *x = d->kkt_work->x;
    for (int b = 0; b < m->nbody; b++) {
        v3_copy(x + 6 * b, d->frc + 3 * b);
        v3_copy(x + 6 * b + 3, d->trq + 3 * b);
    }
    for (int r = 0; r < s->nc; r++)
        x[s->nv + r] = 0.0;
    rb_kkt_solve(m, d, x);
    /* the driveline rotor is part of the mass operator (rb_spin_coupling): the fast part sees it
     * as the full right-hand side does, so the two parts still add up to it */
    const double ca = rb_spin_inertia(m, d);
    if (ca > 0) spin_couple_kkt(m, d, ca);
    for (int b = 0; b < m->nbody; b++) {
        double *acc = d->acc + 6 * b;
        v3_copy(acc, x + 6 * b);
        m3_tmulv(acc + 3, d->R + 9 * b, x + 6 * b + 3);
    }
}

/* 1 when the factor in the workspace was made from the same inputs as the kinematics and
 * rows in d would give (kkt_prepare done), else 0 with the key set to them. */
static int kkt_same_factor(const rb_model *m, rb_data *d)
{
    rb_kkt_work *w = d->kkt_work;
    const size_t nb = (size_t)m->nbody, bytes9 = sizeof(double) * 9 * nb;
    const size_t bytesJ = sizeof w->rows[0].J;
    double *key = w->key, *kj = key + 12 * nb;
    int same = w->key_ok && !memcmp(key, d->R, bytes9) &&
               !memcmp(key + 9 * nb, d->pos, sizeof(double) * 3 * nb);
    for (int i = 0; same && i < w->nkrow; i++)
        same = !memcmp(kj + 12 * i, w->rows[w->krow[i]].J, bytesJ);
    if (same) return 1;
    memcpy(key, d->R, bytes9);
    memcpy(key + 9 * nb, d->pos, sizeof(double) * 3 * nb);
    for (int i = 0; i < w->nkrow; i++)
        memcpy(kj + 12 * i, w->rows[w->krow[i]].J, bytesJ);
    return 0;
}

/* The forward substitution of w->y (gathered) with the factor at the kinematics and rows in d
 * (kkt_prepare done): the workspace's when its key matches, else a new one, keyed. 1: reused,
 * 0: factored, -1: the factorisation failed. */
static int kkt_factor_keyed(const rb_model *m, rb_data *d)
{
    rb_kkt_work *w = d->kkt_work;
    if (kkt_same_factor(m, d)) {
        kkt_forward(m, d, w->y);
        return 1;
    }
    w->key_ok = 0;
    if (kkt_factor(m, d, w->y)) return -1; /* with the forward substitution */
    w->key_ok = 1;
    return 0;
}

void rb_kkt_forget(rb_data *d)
{
    if (d->kkt_work) d->kkt_work->key_ok = 0;
}

void rb_kkt_counts(const rb_data *d, long *factor, long *reuse)
{
    const rb_kkt_work *w = d->kkt_work;
    *factor = w ? w->nfactor : 0;
    *reuse = w ? w->nreuse : 0;
}

/* Solve K0 x = b for the unregularised K0 = [M D^T; D 0] (world form) with the factor of
 * K = [M D^T; D -E] and one step of iterative refinement, x += K^-1 (b - K0 x). The first
 * solve is off by the regularisation, D x_v - b_c = E lambda (1e-9 m/s^2 for the reactions of
 * a 17-body chain), and by rounding amplified by the tiny pivots of redundant rows (about
 * unit roundoff / regularization = 1e-6 relative); the step removes both to rounding. For
 * redundant rows with an inconsistent b (drift) it is a second weighted least-squares step.
 * With E = 0 (no dependent rows) x is the solution already. */
RB_KERNEL static void kkt_refine(const rb_model *m, rb_data *d, const double *b, double *x)
{
    const rb_kkt_plan *s = m->kkt;
    rb_kkt_work *w = d->kkt_work;
    const int nv = s->nv, n = s->n;
    double *res = w->res;
    if (!s->regularize && !w->perturbed) return; /* K0 itself was factored */
    for (int k = 0; k < m->nbody; k++) { /* res = b - K0 x: M x, the world inertia as factored */
        const double *Jw = w->Jw + 9 * k, *xk = x + 6 * k, *bk = b + 6 * k, mass = m->body[k].mass;
        double *rk = res + 6 * k;
        for (int i = 0; i < 3; i++) {
            rk[i] = bk[i] - mass * xk[i];
            rk[3 + i] =
                bk[3 + i] - (Jw[3 * i] * xk[3] + Jw[3 * i + 1] * xk[4] + Jw[3 * i + 2] * xk[5]);
        }
    }
    for (int q = 0; q < s->nideal; q++) { /* and D^T lambda, D x */
        const rb_joint *j = &m->joint[s->ideal[q]];
        const rb_row *rows = w->rows + j->row0;
        const double *lam = x + nv + j->row0;
        double *rc = res + nv + j->row0;
        const int bs[2] = {j->bi, j->bj};
        for (int r = 0; r < j->nrow; r++)
            rc[r] = b[nv + j->row0 + r];
        for (int side = 0; side < 2; side++) {
            if (bs[side] < 0) continue;
            const double *xb = x + 6 * bs[side];
            double f[6] = {0};
            for (int r = 0; r < j->nrow; r++) {
                const double *J = rows[r].J + 6 * side;
                double v = 0.0;
                for (int c = 0; c < 6; c++)
                    v += J[c] * xb[c], f[c] += J[c] * lam[r];
                rc[r] -= v;
            }
            for (int c = 0; c < 6; c++)
                res[6 * bs[side] + c] -= f[c];
        }
    }
    rb_kkt_solve(m, d, res);
    for (int k = 0; k < n; k++)
        x[k] += res[k];
}

static void kkt_solve_refined(const rb_model *m, rb_data *d, const double *b, double *x)
{
    memcpy(x, b, sizeof(double) * (size_t)m->kkt->n);
    rb_kkt_solve(m, d, x);
    kkt_refine(m, d, b, x);
}

/* Whether every constraint row on body b lets it spin about its axle u (world): the rows'
 * angular part on b is orthogonal to u (a revolute joint about the axle, or no joint). */
static int spin_free(const rb_model *m, const rb_kkt_work *w, int b, const double *u)
{
    const rb_kkt_plan *s = m->kkt;
    for (int q = 0; q < s->nideal; q++) {
        const rb_joint *j = &m->joint[s->ideal[q]];
        if (j->bi != b && j->bj != b) continue;
        const int side = j->bi == b ? 0 : 1;
        for (int r = j->row0; r < j->row0 + j->nrow; r++) {
            const double *J = w->rows[r].J + 6 * side + 3;
            double dot = J[0] * u[0] + J[1] * u[1] + J[2] * u[2];
            if (fabs(dot) > 1e-12 * (fabs(J[0]) + fabs(J[1]) + fabs(J[2])) + 1e-300) return 0;
        }
    }
    return 1;
}

/* The driveline inertia a on two spins (rb_spin_coupling) added to the solved x, world form:
 * K + a g g^T with g the unit torques about both axles u = A e_y, by Sherman-Morrison,
 * x -= a (g.x) / (1 + a g.z) z with z = K^-1 g; the reactions (lambda) follow. When both
 * bodies may spin freely about their axles (spin_free) and the axle is a principal axis of
 * their inertia, z is each body's own spin, W u, with no reaction: closed form. Otherwise one
 * more solve of the same factor, not refined (a regularised row's 1e-6 relative error in z is
 * that of the correction, not of x). */
static void spin_couple_kkt(const rb_model *m, rb_data *d, double a)
{
    rb_kkt_work *w = d->kkt_work;
    const int n = m->kkt->n;
    double *g = w->sg, *z = w->sz, *x = w->x;
    double u[2][3];
    int closed = 1;
    for (int q = 0; q < 2; q++) {
        const int b = m->spin.body[q];
        const double *R = d->R + 9 * b, *Ji = m->body[b].inv_inertia;
        u[q][0] = R[1], u[q][1] = R[4], u[q][2] = R[7];
        closed &= Ji[1] == 0.0 && Ji[7] == 0.0 && spin_free(m, w, b, u[q]);
    }
    double s = 0.0, gz = 0.0;
    if (closed) {
        double c0 = 0.0;
        for (int q = 0; q < 2; q++) {
            const int b = m->spin.body[q];
            s += v3_dot(u[q], x + 6 * b + 3), gz += m->body[b].inv_inertia[4];
        }
        c0 = a * s / (1.0 + a * gz);
        for (int q = 0; q < 2; q++) {
            const int b = m->spin.body[q];
            v3_axpy(x + 6 * b + 3, -c0 * m->body[b].inv_inertia[4], u[q]);
        }
        return;
    }
    memset(g, 0, sizeof(double) * (size_t)n);
    for (int q = 0; q < 2; q++)
        v3_copy(g + 6 * m->spin.body[q] + 3, u[q]);
    memcpy(z, g, sizeof(double) * (size_t)n);
    rb_kkt_solve(m, d, z);
    for (int q = 0; q < 2; q++) {
        const int b = m->spin.body[q];
        s += v3_dot(u[q], x + 6 * b + 3), gz += v3_dot(u[q], z + 6 * b + 3);
    }
    const double c = a * s / (1.0 + a * gz);
    for (int k = 0; k < n; k++)
        x[k] -= c * z[k];
}

RB_KERNEL int rb_constraints_solve(const rb_model *m, rb_data *d, double t)
{
    const rb_kkt_plan *s = m->kkt;
    rb_kkt_work *w = d->kkt_work;
    const int nv = s->nv;
    kkt_prepare(m, d, t);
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
    const double a = m->baumgarte_alpha, be = m->baumgarte_beta;
    double drift = 0.0;
    for (int q = 0; q < s->nideal; q++) {
        const rb_joint *j = &m->joint[s->ideal[q]];
        const int ki = rb_kin(m, j->bi), kj = rb_kin(m, j->bj);
        const double *vi = d->vel + 3 * ki, *wi = d->omega + 3 * ki;
        const double *vj = d->vel + 3 * kj, *wj = d->omega + 3 * kj;
        for (int r = j->row0; r < j->row0 + j->nrow; r++) {
            const rb_row *row = &w->rows[r];
            const double *J = row->J; /* Phi_dot = D v + Phi_t (world form) */
            double phid = row->phit + J[0] * vi[0] + J[1] * vi[1] + J[2] * vi[2] + J[3] * wi[0] +
                          J[4] * wi[1] + J[5] * wi[2] + J[6] * vj[0] + J[7] * vj[1] + J[8] * vj[2] +
                          J[9] * wj[0] + J[10] * wj[1] + J[11] * wj[2];
            d->phi[r] = row->phi;
            d->phidot[r] = phid;
            rhs[nv + r] = row->gamma - 2.0 * a * phid - be * be * row->phi;
            if (fabs(row->phi) > drift) drift = fabs(row->phi);
        }
    }
    if (drift > d->max_drift) d->max_drift = drift;
    if (drift > m->drift_warn) d->warning[RB_WARN_CONSTRAINT_DRIFT]++;
    memcpy(x, rhs, sizeof(double) * (size_t)s->n);
    kkt_gather(m, d, x, w->y);
    const int reused = kkt_factor_keyed(m, d);
    if (reused < 0) return 1;
    if (reused)
        w->nreuse++;
    else
        w->nfactor++;
    kkt_backward(m, d, w->y, x);
    if (m->refine) kkt_refine(m, d, rhs, x); /* (model.refine: off, the first solve's error) */
    const double ca = rb_spin_inertia(m, d);
    if (ca > 0) spin_couple_kkt(m, d, ca);
    for (int b = 0; b < m->nbody; b++) {
        double *acc = d->acc + 6 * b;
        v3_copy(acc, x + 6 * b);
        m3_tmulv(acc + 3, d->R + 9 * b, x + 6 * b + 3); /* w'dot = A^T alpha */
    }
    memcpy(d->lambda, x + nv, sizeof(double) * (size_t)s->nc);
    /* reactions on body j of each joint: -D_j^T lambda */
    for (int q = 0; q < s->nideal; q++) {
        const rb_joint *j = &m->joint[s->ideal[q]];
        double re[6] = {0};
        for (int r = j->row0; r < j->row0 + j->nrow; r++)
            for (int k = 0; k < 6; k++)
                re[k] -= w->rows[r].J[6 + k] * d->lambda[r];
        memcpy(d->reaction + 6 * s->ideal[q], re, sizeof re);
    }
    return 0;
}

/* b = [M v; -Phi_t] at the kinematics and rows in d: the right-hand side of the velocity
 * projection min |v - v0|_M subject to D v + Phi_t = 0. */
static void velocity_rhs(const rb_model *m, const rb_data *d, double *b)
{
    const rb_kkt_plan *s = m->kkt;
    const rb_kkt_work *w = d->kkt_work;
    for (int k = 0; k < m->nbody; k++) {
        v3_scale(b + 6 * k, d->vel + 3 * k, m->body[k].mass);
        m3_mulv(b + 6 * k + 3, w->Jw + 9 * k, d->omega + 3 * k);
    }
    for (int r = 0; r < s->nc; r++)
        b[s->nv + r] = -w->rows[r].phit;
}

/* The velocities projected onto D v + Phi_t = 0 in the mass metric, min |v - v0|_M: the
 * impulsive response of the constrained bodies. The factor of K at this state is reused when it
 * is there (the end-of-step evaluation made it); free bodies are left as they are. */
static int kkt_project_velocity(const rb_model *m, rb_data *d)
{
    const rb_kkt_plan *s = m->kkt;
    rb_kkt_work *w = d->kkt_work;
    rb_kinematics(m, d, d->y);
    kkt_prepare(m, d, d->t);
    double *x = w->x, *b = w->b;
    velocity_rhs(m, d, b);
    memcpy(x, b, sizeof(double) * (size_t)s->n);
    kkt_gather(m, d, x, w->y);
    if (kkt_factor_keyed(m, d) < 0) return -1; /* (not counted: those are the rhs's solves) */
    kkt_backward(m, d, w->y, x);
    if (m->refine) kkt_refine(m, d, b, x);
    double *v = d->y + m->nq;
    for (int k = 0; k < s->nnode; k++) {
        if (s->node[k].kind != NODE_BODY) continue;
        const int bd = s->node[k].id;
        v3_copy(v + 6 * bd, x + 6 * bd);
        m3_tmulv(v + 6 * bd + 3, d->R + 9 * bd, x + 6 * bd + 3);
    }
    rb_kinematics(m, d, d->y);
    w->nproject++;
    return 0;
}

int rb_kkt_drive_rates_changed(const rb_model *m, rb_data *d)
{
    rb_kkt_work *w = d->kkt_work;
    if (!m->kkt || !w || w->ndrv == 0) return 0;
    int changed = 0;
    for (int i = 0; i < w->ndrv; i++) {
        /* a change above rounding: the rate from two samples of one linear segment differs
         * in its last bits from tick to tick, which Baumgarte's terms absorb */
        const int ch = m->joint[w->drv[i]].drive.channel;
        const double r = d->input_rate[ch], r0 = d->drive_rate[ch];
        if (!(fabs(r - r0) <= 1e-9 * fmax(fabs(r), fabs(r0)) + 1e-12)) changed = 1;
    }
    if (!changed) return 0;
    rb_kkt_drive_rates_sync(m, d);
    return kkt_project_velocity(m, d) ? -1 : 1;
}

void rb_kkt_drive_rates_sync(const rb_model *m, rb_data *d)
{
    rb_kkt_work *w = d->kkt_work;
    for (int i = 0; w && i < w->ndrv; i++) {
        const int ch = m->joint[w->drv[i]].drive.channel;
        d->drive_rate[ch] = d->input_rate[ch];
    }
}

long rb_kkt_projections(const rb_data *d)
{
    return d->kkt_work ? d->kkt_work->nproject : 0;
}

/* Mass-weighted eps: regularization times the row's own scale (D M^-1 D^T)_rr; then whether
 * the model needs E at all (compile time, at the initial pose). */
int rb_kkt_plan_regularize(rb_model *m, rb_data *d)
{
    rb_kkt_plan *s = m->kkt;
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
        s->tiny[r] = 100.0 * s->eps[r];
    }
    /* a model without dependent rows at this pose gets E = 0 */
    long warned = d->warning[RB_WARN_SOLVE];
    s->regularize = 0;
    if (rb_kkt_factor(m, d, d->t) || d->kkt_work->perturbed) s->regularize = 1;
    if (s->regularize) memset(s->tiny, 0, sizeof(double) * (size_t)s->nc);
    d->warning[RB_WARN_SOLVE] = warned;
    return 0;
}

void rb_constraint_eval(const rb_model *m, rb_data *d, double t, double *phi, double *D,
                        double *gamma, double *phit)
{
    const rb_kkt_plan *s = m->kkt;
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
            for (int c = 0; c < 3; c++)
                Dr[c] += row->J[6 * q + c];
            double wb[3];
            m3_tmulv(wb, d->R + 9 * bs[q], row->J + 6 * q + 3);
            for (int c = 0; c < 3; c++)
                Dr[3 + c] += wb[c];
        }
    }
}

int rb_assemble(const rb_model *m, rb_data *d, double tol, int maxit)
{
    if (!m->kkt) return 0;
    const rb_kkt_plan *s = m->kkt;
    rb_kkt_work *w = d->kkt_work;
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
    velocity_rhs(m, d, b);
    kkt_solve_refined(m, d, b, x);
    double *v = d->y + m->nq;
    for (int k = 0; k < m->nbody; k++) {
        v3_copy(v + 6 * k, x + 6 * k);
        m3_tmulv(v + 6 * k + 3, d->R + 9 * k, x + 6 * k + 3);
    }
    rb_kinematics(m, d, d->y);
    return it;
}
