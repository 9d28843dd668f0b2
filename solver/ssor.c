/* SSOR and Eisenstat-SSOR CG for the resistance operator (see solver/ssor.h). */
#include "solver/ssor.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "kernels/lubrication.h"
#include "solver/pcg_blocks.h"

/* ---- build ---------------------------------------------------------------------------------- */

static int grow(sj_ssor *S, int nm, int n, int np)
{
    if (nm + 1 > S->cap_nm) {
        free(S->u); free(S->Dpk.inv);
        int c = nm + nm / 4 + 16;
        S->u = malloc((size_t)3 * c * sizeof(double));
        S->Dpk.inv = malloc((size_t)6 * c * sizeof(double));
        S->cap_nm = (S->u && S->Dpk.inv) ? c : 0;
        if (!S->cap_nm) return SJ_ERR_NOMEM;
    }
    if (n > S->cap_n) {
        free(S->acc); free(S->t); free(S->s); free(S->bh); free(S->yh);
        int c = n + n / 4 + 16;
        S->acc = malloc((size_t)c * sizeof(double));
        S->t = malloc((size_t)c * sizeof(double));
        S->s = malloc((size_t)c * sizeof(double));
        S->bh = malloc((size_t)c * sizeof(double));
        S->yh = malloc((size_t)c * sizeof(double));
        S->cap_n = (S->acc && S->t && S->s && S->bh && S->yh) ? c : 0;
        if (!S->cap_n) return SJ_ERR_NOMEM;
    }
    if (np > S->cap) {
        free(S->B);
        int c = np + np / 4 + 64;
        S->B = malloc((size_t)9 * c * sizeof(double));
        S->cap = S->B ? c : 0;
        if (!S->cap) return SJ_ERR_NOMEM;
    }
    return SJ_OK;
}

/* Block (i, j) of a pair of coefficients c and unit vector n from i to j: the coupling of i's
 * force and torque to j's velocity and spin in kernels/lubrication.c sj_lub_pair_apply_ref
 * (t = (-ny, nx)):
 *   [ -(xa nx nx + ya tx tx)  -(xa nx ny + ya tx ty)  -b2 tx ]
 *   [ -(xa ny nx + ya ty tx)  -(xa ny ny + ya ty ty)  -b2 ty ]
 *   [   b1 tx                   b1 ty                   c12  ]                              */
static inline void offdiag(const sj_lub_coef *c, double nx, double ny, double *B)
{
    const double tx = -ny, ty = nx;
    B[0] = -(c->xa * nx * nx + c->ya * tx * tx);
    B[1] = -(c->xa * nx * ny + c->ya * tx * ty);
    B[2] = -c->b2 * tx;
    B[3] = B[1];
    B[4] = -(c->xa * ny * ny + c->ya * ty * ty);
    B[5] = -c->b2 * ty;
    B[6] = c->b1 * tx;
    B[7] = c->b1 * ty;
    B[8] = c->c12;
}

/* The top-wall unknown's column of wall pair (i, j = -2) into u (it moves the top-wall particle
 * up: the vy_j column of the block); a fixed wall (j = -1) has none. */
static void add_wall_column(sj_ssor *S, const sj_lub_coef *c, double nx, double ny, int i, int j)
{
    if (j != -2) return;
    double B[9];
    offdiag(c, nx, ny, B);
    for (int a = 0; a < 3; a++) S->u[3 * (size_t)i + a] += B[3 * a + 1];
}

static int build_colour(sj_ssor *S, const sj_op *op);

int sj_ssor_build(sj_ssor *S, const sj_op *op, const double *D, double wall_diag,
                  const sj_bjacobi3 *P, sj_ssor_order order, sj_status *st)
{
    const int nm = op->n_mob, n = op->n_dof, np = op->np;
    if (!P || P->nb != nm || P->tail != op->wall_dof || (!D && nm > 0))
        return sj_fail(st, SJ_ERR_INPUT, "sj_ssor_build: the diagonal blocks do not match the "
                       "operator (%d particles)", nm);
    if (order != SJ_SSOR_NATURAL && order != SJ_SSOR_COLOUR)
        return sj_fail(st, SJ_ERR_INPUT, "sj_ssor_build: unknown order %d", (int)order);
    if (grow(S, nm, n, np > 0 ? np : 1))
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the SSOR blocks (%d pairs)", np);
    S->order = order;
    S->nm = nm;
    S->n = n;
    S->wall = op->wall_dof;
    S->np = np;
    S->rowp = op->rowp;
    S->col = op->j;
    S->Dinv = P;
    S->Dw = wall_diag;
    /* D packed symmetric (00, 01, 02, 11, 12, 22) */
    S->Dpk.nb = nm;
    S->Dpk.tail = op->wall_dof;
    S->Dpk.n = n;
    S->Dpk.tail_inv = wall_diag;
    S->Dpk.bad_block = -1;
    for (int r = 0; r < nm; r++) {
        const double *Dr = D + 9 * (size_t)r;
        double *q = S->Dpk.inv + 6 * (size_t)r;
        q[0] = Dr[0]; q[1] = Dr[1]; q[2] = Dr[2]; q[3] = Dr[4]; q[4] = Dr[5]; q[5] = Dr[8];
    }
    /* the stream's mobile-mobile pairs, in stream order (a CSR by i already); the colour
     * order writes them straight into its own rows (build_colour) */
    if (order == SJ_SSOR_NATURAL)
        for (int p = 0; p < np; p++) {
            sj_lub_coef c;
            sj_op_pair_coef(op, p, &c);
            offdiag(&c, op->nx[p], op->ny[p], S->B + 9 * (size_t)p);
        }
    memset(S->u, 0, (size_t)3 * nm * sizeof(double));
    for (int p = np; p < np + op->nw; p++) {
        sj_lub_coef c;
        sj_op_pair_coef(op, p, &c);
        add_wall_column(S, &c, op->nx[p], op->ny[p], op->i[p], op->j[p]);
    }
    if (order == SJ_SSOR_COLOUR && build_colour(S, op))
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the SSOR colouring (%d pairs)", np);
    return SJ_OK;
}

/* The threads of the multicolour kernels. With one, the kernels run their loops outside any
 * parallel region: a team of one still pays for every worksharing loop's implicit barrier
 * (1.3 us each on the 2-core CI VM, README "Multicolour SSOR and auto on more threads"), ten
 * of them per Eisenstat apply. */
static int mc_threads(const sj_ssor *S)
{
    if (S->n < SJ_PCG_PAR_MIN) return 1;
    int t = omp_get_max_threads();
    return t < SJ_PCG_MAX_THREADS ? t : SJ_PCG_MAX_THREADS;
}

/* ---- multicolour order ----------------------------------------------------------------------
 * A greedy colouring of the graph of stored blocks (the stream's mobile-mobile entries, implicit
 * springs included), or of a superset of it (the pair list, sj_ssor_set_superset), visiting the
 * particles in index order (the Morton order of sim/reorder.c) and giving each the smallest
 * colour none of its coloured neighbours has. The sweep order is
 * colour by colour, index order within a colour: no block couples two particles of one colour,
 * so each colour's rows are independent (parallel), and Lt = D + L is the block lower triangle
 * of R in that order. Both orientations of every block are stored, rows in sweep order, the
 * earlier neighbours of a row before its later ones: the forward sweep gathers the first part,
 * the backward sweep the second (144 bytes per block, each read once per sweep pair). */

/* p[0..n) of elements of size sz, grown (contents dropped) to at least n; 0 on success. */
static int fit(void *pp, int *cap, size_t n, size_t sz)
{
    void **p = pp;
    if ((size_t)*cap >= n && *p) return 0;
    free(*p);
    size_t c = n + n / 4 + 16;
    *p = malloc(c * sz);
    *cap = *p ? (int)c : 0;
    return *p == NULL;
}

/* Is the block graph the one the sweep structure was made from (the same stream CSR)? */
static int same_graph(const sj_ssor *S)
{
    const int nm = S->nm;
    return S->ncol > 0 && S->g_nm == nm && S->g_np == S->np &&
           !memcmp(S->g_rowp, S->rowp, (size_t)(nm + 1) * sizeof(int)) &&
           !memcmp(S->g_col, S->col, (size_t)S->np * sizeof(int32_t));
}

/* Does the colouring separate the two ends of every block of this build? */
static int proper(const sj_ssor *S)
{
    for (int r = 0; r < S->nm; r++) {
        const int c = S->colour[r];
        for (int p = S->rowp[r]; p < S->rowp[r + 1]; p++)
            if (S->colour[S->col[p]] == c) return 0;
    }
    return 1;
}

/* Greedy colouring of the graph of ne edges (ei[e], ej[e]) between the nm particles (edges with
 * an end outside [0, nm) skipped), then the sweep order: ord, rank, cptr. */
static int colour_edges(sj_ssor *S, int ne, const int *ei, const int *ej)
{
    const int nm = S->nm;
    if (fit(&S->colour, &S->cap_col, (size_t)nm + 1, sizeof(int)) ||
        fit(&S->ord, &S->cap_ord, (size_t)nm + 1, sizeof(int)) ||
        fit(&S->rank, &S->cap_rank, (size_t)nm + 1, sizeof(int)) ||
        fit(&S->adjp, &S->cap_adjp, (size_t)nm + 2, sizeof(int)) ||
        fit(&S->adjn, &S->cap_adjn, 2 * (size_t)ne + 1, sizeof(int)))
        return 1;
    int *adjp = S->adjp;
    memset(adjp, 0, (size_t)(nm + 2) * sizeof(int));
    for (int e = 0; e < ne; e++) {
        const int i = ei[e], j = ej[e];
        if (i < 0 || j < 0 || i >= nm || j >= nm || i == j) continue;
        adjp[i + 2]++;
        adjp[j + 2]++;
    }
    int maxdeg = 0;
    for (int r = 0; r < nm; r++) {
        if (adjp[r + 2] > maxdeg) maxdeg = adjp[r + 2];
        adjp[r + 2] += adjp[r + 1];
    }
    for (int e = 0; e < ne; e++) { /* adjp[r + 1]: the fill position of row r, then its end */
        const int i = ei[e], j = ej[e];
        if (i < 0 || j < 0 || i >= nm || j >= nm || i == j) continue;
        S->adjn[adjp[i + 1]++] = j;
        S->adjn[adjp[j + 1]++] = i;
    }
    /* greedy, in index order: mark[c] = r when a neighbour of r has colour c */
    if (fit(&S->mark, &S->cap_mark, (size_t)maxdeg + 2, sizeof(int))) return 1;
    for (int c = 0; c < maxdeg + 2; c++) S->mark[c] = -1;
    int ncol = 0;
    for (int r = 0; r < nm; r++) {
        for (int a = adjp[r]; a < adjp[r + 1]; a++) {
            const int j = S->adjn[a];
            if (j < r) S->mark[S->colour[j]] = r;
        }
        int c = 0;
        while (S->mark[c] == r) c++;
        S->colour[r] = c;
        if (c + 1 > ncol) ncol = c + 1;
    }
    if (fit(&S->cptr, &S->cap_cptr, (size_t)ncol + 2, sizeof(int))) return 1;
    memset(S->cptr, 0, (size_t)(ncol + 2) * sizeof(int));
    for (int r = 0; r < nm; r++) S->cptr[S->colour[r] + 2]++;
    for (int c = 0; c < ncol; c++) S->cptr[c + 2] += S->cptr[c + 1];
    for (int r = 0; r < nm; r++) S->ord[S->cptr[S->colour[r] + 1]++] = r; /* stable */
    for (int q = 0; q < nm; q++) S->rank[S->ord[q]] = q;
    S->ncol = ncol;
    S->g_nm = nm;
    S->n_colourings++;
    return 0;
}

/* The colouring of this build's own block graph (no superset given, or it did not cover it). */
static int colour_blocks(sj_ssor *S)
{
    const int nm = S->nm, E = S->np;
    if (fit(&S->ei, &S->cap_ei, (size_t)E + 1, sizeof(int)) ||
        fit(&S->ej, &S->cap_ej, (size_t)E + 1, sizeof(int)))
        return 1;
    int e = 0;
    for (int r = 0; r < nm; r++) {
        for (int p = S->rowp[r]; p < S->rowp[r + 1]; p++) {
            S->ei[e] = r;
            S->ej[e++] = S->col[p];
        }
    }
    return colour_edges(S, E, S->ei, S->ej);
}

/* The full CSR's structure in sweep order for this build's blocks under the current colouring:
 * fcol (ranks), frow, fmid, and eslot (the two entries of each edge: its block in the row of its
 * lower particle index, the transpose in the other's); and a copy of the graph it belongs to. */
static int sweep_structure(sj_ssor *S)
{
    const int nm = S->nm, np = S->np, E = np;
    if (fit(&S->fmid, &S->cap_fmid, (size_t)nm + 1, sizeof(int)) ||
        fit(&S->frow, &S->cap_frow, (size_t)nm + 2, sizeof(int)) ||
        fit(&S->fcol, &S->cap_fcol, 2 * (size_t)E + 1, sizeof(int32_t)) ||
        fit(&S->eslot, &S->cap_eslot, 2 * (size_t)E + 1, sizeof(int)) ||
        fit(&S->g_rowp, &S->cap_g_rowp, (size_t)nm + 1, sizeof(int)) ||
        fit(&S->g_col, &S->cap_g_col, (size_t)np + 1, sizeof(int32_t)))
        return 1;
    /* row lengths in rank order: frow[q + 2] counts, then the earlier part's fill position
     * (fmid) and the later part's (frow[q + 1]) as the entries go in */
    int *frow = S->frow, *fmid = S->fmid;
    memset(frow, 0, (size_t)(nm + 2) * sizeof(int));
    memset(fmid, 0, (size_t)nm * sizeof(int));
    const int *rank = S->rank;
    for (int r = 0; r < nm; r++) { /* lo = r earlier than hi: hi's row gets an earlier entry */
        for (int p = S->rowp[r]; p < S->rowp[r + 1]; p++) {
            const int a = rank[r], b = rank[S->col[p]];
            frow[a + 2]++; frow[b + 2]++;
            fmid[a < b ? b : a]++;
        }
    }
    for (int q = 0; q < nm; q++) frow[q + 2] += frow[q + 1];
    /* frow[q + 1] = the start of row q; its earlier part ends at start + fmid[q] */
    for (int q = 0; q < nm; q++) fmid[q] += frow[q + 1];
    /* scratch: the fill positions of each row's earlier (efill) and later (lfill) parts */
    if (fit(&S->adjp, &S->cap_adjp, (size_t)nm + 2, sizeof(int)) ||
        fit(&S->mark, &S->cap_mark, (size_t)nm + 1, sizeof(int)))
        return 1;
    int *efill = S->adjp, *lfill = S->mark;
    memcpy(efill, frow + 1, (size_t)nm * sizeof(int));
    memcpy(lfill, fmid, (size_t)nm * sizeof(int));
    for (int r = 0; r < nm; r++)
        for (int e = S->rowp[r]; e < S->rowp[r + 1]; e++) {
            const int a = rank[r], b = rank[S->col[e]]; /* r < j: block (r, j) is edge e */
            const int early = a < b ? a : b, late = a < b ? b : a;
            /* the later row gets an earlier-part entry, the earlier row a later-part one */
            int kl = efill[late]++, ke = lfill[early]++;
            S->fcol[kl] = early;
            S->fcol[ke] = late;
            S->eslot[2 * e] = a == early ? ke : kl;     /* row r: block (r, j) */
            S->eslot[2 * e + 1] = a == early ? kl : ke; /* row j: its transpose */
        }
    for (int q = 0; q <= nm; q++) frow[q] = frow[q + 1];
    S->g_np = np;
    memcpy(S->g_rowp, S->rowp, (size_t)(nm + 1) * sizeof(int));
    memcpy(S->g_col, S->col, (size_t)np * sizeof(int32_t));
    S->g_valid = 1;
    return 0;
}

/* The multicolour data of this build: a colouring (of the superset graph when one is set and
 * covers the blocks, else of the blocks' own graph) made again only when needed, the sweep
 * structure when the block graph changed, then this step's values in sweep order. */
static int build_colour(sj_ssor *S, const sj_op *op)
{
    const int nm = S->nm, E = S->np;
    const int have = S->ncol > 0 && S->g_nm == nm;
    int recoloured = 0;
    if (S->sup_on) { /* a superset: its colouring holds until its generation changes */
        if (!have || S->sup_gen != S->col_gen || !proper(S)) {
            if (colour_edges(S, S->sup_n, S->sup_i, S->sup_j)) return 1;
            S->col_gen = S->sup_gen;
            recoloured = 1;
            if (!proper(S)) { /* the superset did not hold every block */
                if (colour_blocks(S)) return 1;
                S->col_gen = -1;
            }
        }
    } else if (!have || !same_graph(S)) {
        if (colour_blocks(S)) return 1;
        recoloured = 1;
    }
    if (recoloured || !S->g_valid || !same_graph(S)) {
        S->g_valid = 0;
        if (sweep_structure(S)) return 1;
    }
    if (fit(&S->fB, &S->cap_fB, 18 * (size_t)E + 1, sizeof(double)) ||
        fit(&S->pv, &S->cap_pv, (size_t)S->n + 1, sizeof(double)) ||
        fit(&S->pw, &S->cap_pw, (size_t)S->n + 1, sizeof(double)) ||
        fit(&S->px, &S->cap_px, (size_t)S->n + 1, sizeof(double)) ||
        fit(&S->pinv, &S->cap_pinv, 6 * (size_t)nm + 1, sizeof(double)) ||
        fit(&S->pD, &S->cap_pD, 6 * (size_t)nm + 1, sizeof(double)) ||
        fit(&S->pu, &S->cap_pu, 3 * (size_t)nm + 1, sizeof(double)))
        return 1;
    const int nt = mc_threads(S);
#pragma omp parallel if (nt > 1) num_threads(nt)
    {
#pragma omp for schedule(static) nowait
        for (int q = 0; q < nm; q++) {
            const int i = S->ord[q];
            memcpy(S->pinv + 6 * (size_t)q, S->Dinv->inv + 6 * (size_t)i, 6 * sizeof(double));
            memcpy(S->pD + 6 * (size_t)q, S->Dpk.inv + 6 * (size_t)i, 6 * sizeof(double));
            memcpy(S->pu + 3 * (size_t)q, S->u + 3 * (size_t)i, 3 * sizeof(double));
        }
        /* each edge's block straight into its two entries from the operator's coefficients */
#pragma omp for schedule(static)
        for (int e = 0; e < E; e++) {
            double B[9];
            sj_lub_coef c;
            sj_op_pair_coef(op, e, &c);
            offdiag(&c, op->nx[e], op->ny[e], B);
            double *F = S->fB + 9 * (size_t)S->eslot[2 * e];
            double *G = S->fB + 9 * (size_t)S->eslot[2 * e + 1];
            for (int u = 0; u < 3; u++)
                for (int v = 0; v < 3; v++) {
                    F[3 * u + v] = B[3 * u + v];
                    G[3 * u + v] = B[3 * v + u];
                }
        }
    }
    S->Dpc = S->Dpk;
    S->Dpc.inv = S->pD;
    return 0;
}

void sj_ssor_set_superset(sj_ssor *S, int ne, const int *i, const int *j, long long generation)
{
    S->sup_on = i && j && ne >= 0;
    S->sup_n = ne;
    S->sup_i = i;
    S->sup_j = j;
    S->sup_gen = generation;
}

void sj_ssor_free(sj_ssor *S)
{
    free(S->B); free(S->u);
    free(S->Dpk.inv);
    free(S->acc); free(S->t); free(S->s); free(S->bh); free(S->yh);
    free(S->colour); free(S->ord); free(S->cptr); free(S->fmid); free(S->adjp); free(S->mark);
    free(S->frow); free(S->adjn); free(S->fcol); free(S->fB);
    free(S->pv); free(S->pw); free(S->px); free(S->rank); free(S->pinv); free(S->pD); free(S->pu);
    free(S->eslot); free(S->g_rowp); free(S->g_col);
    free(S->ei); free(S->ej);
    memset(S, 0, sizeof *S);
}

/* ---- sweeps --------------------------------------------------------------------------------- */

/* acc_c += B^T w for the blocks [k0, k1) of a row. */
static inline void scatter_t(const double *restrict Bs, const int32_t *restrict col, int k0,
                             int k1, const double *w, double *restrict acc)
{
    for (int k = k0; k < k1; k++) {
        const double *B = Bs + 9 * (size_t)k;
        double *ac = acc + 3 * (size_t)col[k];
        ac[0] += B[0] * w[0] + B[3] * w[1] + B[6] * w[2];
        ac[1] += B[1] * w[0] + B[4] * w[1] + B[7] * w[2];
        ac[2] += B[2] * w[0] + B[5] * w[1] + B[8] * w[2];
    }
}

/* s -= B t_c for the blocks [k0, k1) of a row. */
static inline void gather(const double *restrict Bs, const int32_t *restrict col, int k0, int k1,
                          const double *restrict t, double *s)
{
    for (int k = k0; k < k1; k++) {
        const double *B = Bs + 9 * (size_t)k, *tc = t + 3 * (size_t)col[k];
        s[0] -= B[0] * tc[0] + B[1] * tc[1] + B[2] * tc[2];
        s[1] -= B[3] * tc[0] + B[4] * tc[1] + B[5] * tc[2];
        s[2] -= B[6] * tc[0] + B[7] * tc[1] + B[8] * tc[2];
    }
}

/* w = Lt^-1 v, and with add != NULL w += add after (the Eisenstat sum). */
static void forward(sj_ssor *S, const double *restrict v, double *restrict w,
                    const double *restrict add)
{
    const int nm = S->nm;
    double *restrict acc = S->acc;
    const double *restrict inv = S->Dinv->inv;
    memset(acc, 0, (size_t)3 * nm * sizeof(double));
    double uw = 0.0;
    for (int r = 0; r < nm; r++) {
        const double s[3] = {v[3 * r] - acc[3 * r], v[3 * r + 1] - acc[3 * r + 1],
                             v[3 * r + 2] - acc[3 * r + 2]};
        double wr[3];
        sj_sym3(inv + 6 * (size_t)r, s, wr);
        scatter_t(S->B, S->col, S->rowp[r], S->rowp[r + 1], wr, acc);
        if (S->wall) {
            const double *u = S->u + 3 * (size_t)r;
            uw += u[0] * wr[0] + u[1] * wr[1] + u[2] * wr[2];
        }
        for (int a = 0; a < 3; a++) w[3 * r + a] = add ? wr[a] + add[3 * r + a] : wr[a];
    }
    if (S->wall) {
        const double ww = (v[3 * nm] - uw) / S->Dw;
        w[3 * nm] = add ? ww + add[3 * nm] : ww;
    }
}

/* t = Lt^-T v, and with dres != NULL dres = v - D t as well (the Eisenstat middle term). */
static void backward(const sj_ssor *S, const double *restrict v, double *restrict t,
                     double *restrict dres)
{
    const int nm = S->nm;
    const double *restrict inv = S->Dinv->inv, *restrict Dp = S->Dpk.inv;
    const double tw = S->wall ? v[3 * nm] / S->Dw : 0.0;
    if (S->wall) {
        t[3 * nm] = tw;
        if (dres) dres[3 * nm] = v[3 * nm] - S->Dw * tw;
    }
    for (int r = nm - 1; r >= 0; r--) {
        double s[3] = {v[3 * r], v[3 * r + 1], v[3 * r + 2]};
        gather(S->B, S->col, S->rowp[r], S->rowp[r + 1], t, s);
        if (S->wall) {
            const double *u = S->u + 3 * (size_t)r;
            s[0] -= u[0] * tw;
            s[1] -= u[1] * tw;
            s[2] -= u[2] * tw;
        }
        double *tr = t + 3 * (size_t)r;
        sj_sym3(inv + 6 * (size_t)r, s, tr);
        if (dres) {
            double d[3];
            sj_sym3(Dp + 6 * (size_t)r, tr, d);
            for (int a = 0; a < 3; a++) dres[3 * r + a] = v[3 * r + a] - d[a];
        }
    }
}

/* ---- multicolour sweeps ---------------------------------------------------------------------
 * In the sweep ("rank") order: vectors indexed by the position q of a particle in ord (the wall
 * unknown last), the per-particle data (D, D^-1, u) copied in that order, the blocks' columns
 * ranks. A colour is then one contiguous range of rows, split over the threads; the colours
 * follow one another with a barrier. */

/* s -= sum_k F_k x_{col k} over the full-CSR entries [k0, k1) (block (row, col), row-major). */
static inline void gather_full(const double *restrict F, const int32_t *restrict col, int k0,
                               int k1, const double *restrict x, double *restrict s)
{
    double s0 = s[0], s1 = s[1], s2 = s[2];
    for (int k = k0; k < k1; k++) {
        const double *B = F + 9 * (size_t)k, *xc = x + 3 * (size_t)col[k];
        const double x0 = xc[0], x1 = xc[1], x2 = xc[2];
        s0 -= B[0] * x0 + B[1] * x1 + B[2] * x2;
        s1 -= B[3] * x0 + B[4] * x1 + B[5] * x2;
        s2 -= B[6] * x0 + B[7] * x1 + B[8] * x2;
    }
    s[0] = s0; s[1] = s1; s[2] = s2;
}

/* The backward sweep over the colours, last first (inside a parallel region): t = Lt^-T v for
 * the particles, with tw the wall's t already known; dres = v - D t when non-NULL. */
static void mc_backward_rows(const sj_ssor *S, const double *restrict v, double *restrict t,
                             double *restrict dres, double tw)
{
    const double *restrict F = S->fB, *restrict inv = S->pinv, *restrict Dp = S->Dpc.inv;
    const double *restrict pu = S->pu;
    const int32_t *restrict col = S->fcol;
    const int *restrict fmid = S->fmid, *restrict frow = S->frow, *restrict cptr = S->cptr;
    const int wall = S->wall;
    for (int c = S->ncol - 1; c >= 0; c--) {
#pragma omp for schedule(static)
        for (int q = cptr[c]; q < cptr[c + 1]; q++) {
            const size_t e = 3 * (size_t)q;
            double s[3] = {v[e], v[e + 1], v[e + 2]};
            gather_full(F, col, fmid[q], frow[q + 1], t, s);
            if (wall)
                for (int a = 0; a < 3; a++) s[a] -= pu[e + a] * tw;
            sj_sym3(inv + 6 * (size_t)q, s, t + e);
            if (dres) {
                double d[3];
                sj_sym3(Dp + 6 * (size_t)q, t + e, d);
                for (int a = 0; a < 3; a++) dres[e + a] = v[e + a] - d[a];
            }
        }
    }
}

/* The forward sweep over the colours, first first (inside a parallel region): wp = Lt^-1 v for
 * the particles (wp is read by later colours), w = wp (+ add); returns this thread's share of
 * u . wp for the wall row. */
static double mc_forward_rows(const sj_ssor *S, const double *restrict v, double *restrict wp,
                              double *restrict w, const double *restrict add)
{
    const double *restrict F = S->fB, *restrict inv = S->pinv, *restrict pu = S->pu;
    const int32_t *restrict col = S->fcol;
    const int *restrict fmid = S->fmid, *restrict frow = S->frow, *restrict cptr = S->cptr;
    const int wall = S->wall;
    double uw = 0.0;
    for (int c = 0; c < S->ncol; c++) {
#pragma omp for schedule(static)
        for (int q = cptr[c]; q < cptr[c + 1]; q++) {
            const size_t e = 3 * (size_t)q;
            double s[3] = {v[e], v[e + 1], v[e + 2]}, wr[3];
            gather_full(F, col, frow[q], fmid[q], wp, s);
            sj_sym3(inv + 6 * (size_t)q, s, wr);
            for (int a = 0; a < 3; a++) {
                wp[e + a] = wr[a];
                w[e + a] = add ? wr[a] + add[e + a] : wr[a];
            }
            if (wall) uw += pu[e] * wr[0] + pu[e + 1] * wr[1] + pu[e + 2] * wr[2];
        }
    }
    return uw;
}

/* The wall row of the forward sweep, after the particles: w_w = (v_w - u . wp) / D_w (+ add). */
static void mc_forward_wall(const sj_ssor *S, const double *v, double *w, const double *add,
                            const sj_padded *part, int nt)
{
    if (!S->wall) return;
    const int nm = S->nm;
    const double ww = (v[3 * nm] - sj_partials_sum(part, nt)) / S->Dw;
    w[3 * nm] = add ? ww + add[3 * nm] : ww;
}

/* w = Lt^-1 v (+ add), rank order */
static void mc_forward(sj_ssor *S, const double *v, double *w, const double *add)
{
    sj_padded part[SJ_PCG_MAX_THREADS];
    int nt = mc_threads(S);
    if (nt == 1) {
        part[0].v[0] = mc_forward_rows(S, v, S->acc, w, add);
    } else {
#pragma omp parallel num_threads(nt)
        {
            const double uw = mc_forward_rows(S, v, S->acc, w, add);
            part[omp_get_thread_num()].v[0] = uw;
            if (omp_get_thread_num() == 0) nt = omp_get_num_threads();
        }
    }
    mc_forward_wall(S, v, w, add, part, nt);
}

/* t = Lt^-T v, rank order */
static void mc_backward(const sj_ssor *S, const double *v, double *t)
{
    const double tw = S->wall ? v[3 * S->nm] / S->Dw : 0.0;
    if (S->wall) t[3 * S->nm] = tw;
    const int nt = mc_threads(S);
    if (nt == 1) {
        mc_backward_rows(S, v, t, NULL, tw);
    } else {
#pragma omp parallel num_threads(nt)
        mc_backward_rows(S, v, t, NULL, tw);
    }
}

/* Eisenstat's y = t + Lt^-1 (v - D t), t = Lt^-T v, in one parallel region, rank order (the
 * operator of the CG in sj_ssor_solve; ctx is the sj_ssor). */
static void mc_eisenstat(void *ctx, const double *v, double *y)
{
    sj_ssor *S = ctx;
    const int nm = S->nm;
    double *t = S->t, *s = S->s;
    const double tw = S->wall ? v[3 * nm] / S->Dw : 0.0;
    if (S->wall) {
        t[3 * nm] = tw;
        s[3 * nm] = v[3 * nm] - S->Dw * tw;
    }
    sj_padded part[SJ_PCG_MAX_THREADS];
    int nt = mc_threads(S);
    if (nt == 1) {
        mc_backward_rows(S, v, t, s, tw);
        part[0].v[0] = mc_forward_rows(S, s, S->acc, y, t);
    } else {
#pragma omp parallel num_threads(nt)
        {
            mc_backward_rows(S, v, t, s, tw);
            const double uw = mc_forward_rows(S, s, S->acc, y, t);
            part[omp_get_thread_num()].v[0] = uw;
            if (omp_get_thread_num() == 0) nt = omp_get_num_threads();
        }
    }
    mc_forward_wall(S, s, y, t, part, nt);
}

/* y = Lt^T x = D x + (the later neighbours' blocks) x + u x_w, rank order. */
static void mc_upper_mul(const sj_ssor *S, const double *restrict x, double *restrict y)
{
    const int nm = S->nm;
    const double xw = S->wall ? x[3 * nm] : 0.0;
#pragma omp parallel for schedule(static) if (mc_threads(S) > 1) num_threads(mc_threads(S))
    for (int q = 0; q < nm; q++) {
        const size_t e = 3 * (size_t)q;
        double s[3] = {0.0, 0.0, 0.0};
        gather_full(S->fB, S->fcol, S->fmid[q], S->frow[q + 1], x, s);
        sj_sym3(S->Dpc.inv + 6 * (size_t)q, x + e, y + e);
        for (int a = 0; a < 3; a++) y[e + a] += S->pu[e + a] * xw - s[a];
    }
    if (S->wall) y[3 * nm] = S->Dw * xw;
}

/* xp = x in rank order (to_rank = 1), or x = xp back in particle order (to_rank = 0). */
static void mc_permute(const sj_ssor *S, const double *restrict from, double *restrict to,
                       int to_rank)
{
    const int nm = S->nm;
#pragma omp parallel for schedule(static) if (mc_threads(S) > 1) num_threads(mc_threads(S))
    for (int q = 0; q < nm; q++) {
        const size_t e = 3 * (size_t)q, f = 3 * (size_t)S->ord[q];
        for (int a = 0; a < 3; a++) {
            if (to_rank) to[e + a] = from[f + a];
            else to[f + a] = from[e + a];
        }
    }
    if (S->wall) to[3 * nm] = from[3 * nm];
}

/* The public sweeps take and return particle order; in the multicolour order they permute in
 * and out around the rank-order kernels (sj_ssor_solve works in rank order throughout). */
void sj_ssor_forward(sj_ssor *S, const double *v, double *w)
{
    if (S->order != SJ_SSOR_COLOUR) {
        forward(S, v, w, NULL);
        return;
    }
    mc_permute(S, v, S->pv, 1);
    mc_forward(S, S->pv, S->pw, NULL);
    mc_permute(S, S->pw, w, 0);
}

void sj_ssor_backward(const sj_ssor *S, const double *v, double *t)
{
    if (S->order != SJ_SSOR_COLOUR) {
        backward(S, v, t, NULL);
        return;
    }
    mc_permute(S, v, S->pv, 1);
    mc_backward(S, S->pv, S->pw);
    mc_permute(S, S->pw, t, 0);
}

void sj_ssor_upper_mul(const sj_ssor *S, const double *restrict x, double *restrict y)
{
    if (S->order == SJ_SSOR_COLOUR) {
        mc_permute(S, x, S->pv, 1);
        mc_upper_mul(S, S->pv, S->pw);
        mc_permute(S, S->pw, y, 0);
        return;
    }
    sj_bjacobi3_apply((void *)&S->Dpk, x, y); /* D x */
    const double xw = S->wall ? x[3 * S->nm] : 0.0;
    for (int r = 0; r < S->nm; r++) {
        double s[3] = {0.0, 0.0, 0.0};
        gather(S->B, S->col, S->rowp[r], S->rowp[r + 1], x, s);
        for (int a = 0; a < 3; a++) y[3 * r + a] -= s[a] - S->u[3 * (size_t)r + a] * xw;
    }
}

void sj_ssor_dmul(void *ctx, const double *r, double *z)
{
    sj_bjacobi3_apply(&((sj_ssor *)ctx)->Dpk, r, z);
}

void sj_ssor_eisenstat_apply(void *ctx, const double *v, double *y)
{
    sj_ssor *S = ctx;
    if (S->order == SJ_SSOR_COLOUR) {
        mc_permute(S, v, S->pv, 1);
        mc_eisenstat(S, S->pv, S->pw);
        mc_permute(S, S->pw, y, 0);
        return;
    }
    backward(S, v, S->t, S->s); /* t = Lt^-T v, s = v - D t */
    forward(S, S->s, y, S->t);  /* y = Lt^-1 s + t */
}

void sj_ssor_apply_ref(void *ctx, const double *r, double *z)
{
    sj_ssor *S = ctx;
    sj_ssor_forward(S, r, S->t);
    sj_ssor_dmul(S, S->t, S->s);
    sj_ssor_backward(S, S->s, z);
}

/* ---- solve ---------------------------------------------------------------------------------- */

static double norm2(int n, const double *v)
{
    double s = 0.0;
    for (int k = 0; k < n; k++) s += v[k] * v[k];
    return sqrt(s);
}

sj_pcg_reason sj_ssor_solve(sj_ssor *S, const sj_op *op, const sj_pcg_opts *o, const double *b,
                            double *x, sj_pcg_result *res, sj_pcg_work *w)
{
    const int n = S->n;
    memset(res, 0, sizeof *res);
    if (!o || !b || !x || !w || w->n < n || n != op->n_dof || !(o->tol > 0.0)) {
        res->reason = SJ_PCG_BADARG;
        return res->reason;
    }
    const double bn = norm2(n, b);
    res->bnorm = bn;
    if (bn == 0.0) {
        memset(x, 0, (size_t)n * sizeof(double));
        res->relres = 0.0;
        return res->reason = SJ_PCG_CONVERGED;
    }
    double *bh = S->bh, *yh = S->yh;
    const int mc = S->order == SJ_SSOR_COLOUR; /* then CG runs in the rank order */
    if (mc) {
        mc_permute(S, b, S->pv, 1);
        mc_forward(S, S->pv, bh, NULL);
        mc_permute(S, x, S->px, 1);
        mc_upper_mul(S, S->px, yh);
    } else {
        sj_ssor_forward(S, b, bh);
        sj_ssor_upper_mul(S, x, yh);
    }
    sj_pcg_opts oh = *o;
    oh.force_bound = 0.0; /* a per-body test means nothing on the transformed residual */
    sj_pcg_reason why = SJ_PCG_CONVERGED;
    double relres = INFINITY;
    for (int pass = 0; pass < 3; pass++) {
        sj_pcg_result rh;
        /* z = D r as the block "inverse" of PCG's fused block-Jacobi update */
        why = sj_pcg_solve(&oh, n, mc ? mc_eisenstat : sj_ssor_eisenstat_apply, S,
                           sj_bjacobi3_apply, mc ? &S->Dpc : &S->Dpk, bh, yh, &rh, w);
        res->iterations += rh.iterations;
        res->restarts += rh.restarts;
        res->applies_A += rh.applies_A;
        res->applies_M += rh.applies_M;
        if (pass == 0) res->relres0 = rh.relres0;
        res->relres_rec = rh.relres_rec;
        if (mc) {
            mc_backward(S, yh, S->px);
            mc_permute(S, S->px, x, 0);
        } else {
            sj_ssor_backward(S, yh, x);
        }
        if (why == SJ_PCG_NAN || why == SJ_PCG_BADARG) break;
        /* the true residual, into w->r (the inner CG's is recomputed at its next entry) */
        double *r = w->r;
        sj_op_apply((void *)op, x, r);
        res->applies_A++;
        for (int k = 0; k < n; k++) r[k] = b[k] - r[k];
        relres = norm2(n, r) / bn;
        if (!isfinite(relres)) {
            why = SJ_PCG_NAN;
            break;
        }
        if (why != SJ_PCG_CONVERGED || relres < o->tol) break;
        /* the transformed residual met tol, the true one did not: go on with a tighter one */
        oh.tol *= 0.5 * o->tol / relres;
        why = SJ_PCG_BREAKDOWN;
        if (oh.maxit > rh.iterations) oh.maxit -= rh.iterations;
    }
    res->relres = relres;
    res->reason = why;
    return why;
}
