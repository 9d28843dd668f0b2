/* Symmetric block Gauss–Seidel (SSOR, omega = 1) for the resistance operator, and CG on the
 * system it preconditions with Eisenstat's trick (docs/numerics.md "SSOR with Eisenstat's trick").
 *
 *   R = D + L + L^T      D: the 3x3 diagonal blocks (and the top-wall scalar, the last unknown),
 *                        L: the strictly lower block part, one stored 3x3 block per pair
 *   Lt = D + L           SSOR: M = Lt D^-1 Lt^T
 *   Eisenstat: CG on  Rh = Lt^-1 R Lt^-T = t + Lt^-1 (v - D t), t = Lt^-T v, with the
 *              preconditioner z = D r (Rh ~ D^-1), rhs bh = Lt^-1 b, start yh = Lt^T x0, and
 *              x = Lt^-T yh at the end: one backward and one forward sweep per iteration and no
 *              separate apply of R.
 *
 * Storage (built once per step from the operator of the step, sj_ssor_build):
 *   B[9 np]                          block (i, j) of stream pair p (i < j, row-major): the
 *                                    operator's pair stream is a CSR by the lower index already
 *                                    (its rowp and j are borrowed); an implicit spring is an
 *                                    entry of its own beside its pair's (the sweeps add them)
 *   u[3 nm]                          the column of the top-wall unknown (0 without it)
 *   D (packed), Dw; Dinv             the diagonal blocks and their block-Jacobi inverses
 * 72 bytes per block; a sweep reads each block once (9 multiply-adds).
 *
 * The order of the sweeps (sj_ssor_order):
 *   SJ_SSOR_NATURAL   index order, serial (the Morton order of the particles)
 *   SJ_SSOR_COLOUR    multicolour: a greedy colouring of the block graph, colour by colour, the
 *                     rows of one colour in parallel (no block couples two of them); both
 *                     orientations of every block are stored again in sweep order (144 bytes
 *                     per block) at every build. The colouring is kept while the block graph
 *                     is unchanged, or, with a superset graph (sj_ssor_set_superset: the pair
 *                     list), while the superset's generation is; the sweep structure is redone
 *                     when the block graph changed (a pair crossing the cutoff, a contact made
 *                     or lost). A different preconditioner from the natural one (other
 *                     iterates), deterministic for a fixed thread count. sj_ssor_solve
 *                     runs CG in the sweep order (vectors permuted once per solve); the
 *                     functions below take and return particle order either way.
 *
 *   sj_ssor_apply_ref   z = M^-1 r = Lt^-T D Lt^-1 r, the plain SSOR preconditioner: with
 *                       sj_op_apply in sj_pcg_solve it is the readable twin of the Eisenstat
 *                       solve (the same iterates in exact arithmetic)
 */
#ifndef SJ_SSOR_H
#define SJ_SSOR_H
#include <stdint.h>

#include "core/status.h"
#include "solver/operator.h"
#include "solver/pcg.h"

typedef enum { SJ_SSOR_NATURAL = 0, SJ_SSOR_COLOUR = 1 } sj_ssor_order;

typedef struct sj_ssor {
    sj_ssor_order order;
    int nm, n, wall;        /* mobile particles, unknowns 3 nm + wall */
    /* the operator's mobile-mobile pairs, already a CSR by the lower index (sj_op rowp, j) */
    const int *rowp;        /* borrowed from the operator: nm + 1 */
    const int32_t *col;     /* borrowed: the higher index of stream pair p */
    double *B;              /* 9 per stream pair: block (i, j), row-major */
    int np, cap;
    double *u;              /* 3 nm: the column of the top-wall unknown (0 without it) */
    int cap_nm;
    sj_bjacobi3 Dpk;        /* D itself, packed like an inverse (inv = D, tail_inv = D_w): the
                               Eisenstat preconditioner z = D r runs PCG's fused update */
    double Dw;
    const sj_bjacobi3 *Dinv;/* the inverses of D (block-Jacobi), borrowed */
    double *t, *s, *bh, *yh;/* n-vectors: scratch, the transformed rhs and unknown */
    double *acc;
    int cap_n;
    /* SJ_SSOR_COLOUR: ncol colours, the particles in sweep ("rank") order ord, rank its inverse
     * (colour c: ranks cptr[c] .. cptr[c + 1]); row q of the sweep (particle ord[q]) holds the
     * blocks (ord[q], ord[fcol[k]]) fB[9 k] for k in frow[q] .. frow[q + 1], the earlier
     * colours' before fmid[q]; pinv, pD (in Dpc), pu: D^-1, D and u in rank order; the forward
     * sweep keeps its own result, read by later colours, in acc; pv, pw, px rank-order
     * scratch */
    int ncol;
    int *colour, *ord, *rank, *cptr, *frow, *fmid;
    int32_t *fcol;
    double *fB, *pv, *pw, *px, *pinv, *pD, *pu;
    sj_bjacobi3 Dpc;
    int *eslot;             /* edge e's entries: block (lo, hi) in lo's row, its transpose */
    int g_nm, g_np, g_valid; /* the block graph of the sweep structure (its CSR) */
    int *g_rowp;
    int32_t *g_col;
    long long n_colourings; /* colourings made */
    /* the superset graph (sj_ssor_set_superset; borrowed) and the generation last coloured */
    int sup_on, sup_n;
    const int *sup_i, *sup_j;
    long long sup_gen, col_gen;
    int *adjp, *adjn, *mark, *ei, *ej; /* build scratch: adjacency, edge lists */
    int cap_col, cap_ord, cap_rank, cap_cptr, cap_frow, cap_fmid, cap_fcol, cap_fB;
    int cap_pv, cap_pw, cap_px, cap_pinv, cap_pD, cap_pu;
    int cap_adjp, cap_adjn, cap_mark, cap_ei, cap_ej, cap_eslot, cap_g_rowp, cap_g_col;
} sj_ssor;

/* Build the blocks of op (after sj_op_build or sj_op_build_springs) with the diagonal blocks D
 * (sj_op_diag_blocks: 9 nm values and wall_diag; copied, packed) and their inverses P
 * (sj_bjacobi3_build of the same D; borrowed, like op's pair index: both must outlive the
 * solves), in the sweep order given. Buffers are reused and grown; S starts zeroed.
 * Returns SJ_OK, or SJ_ERR_NOMEM / SJ_ERR_INPUT (sizes that do not match) in st. */
int sj_ssor_build(sj_ssor *S, const sj_op *op, const double *D, double wall_diag,
                  const sj_bjacobi3 *P, sj_ssor_order order, sj_status *st);
void sj_ssor_free(sj_ssor *S);

/* For the multicolour order: colour the graph of the ne edges (i[e], j[e]) (ends outside the
 * mobile particles skipped; borrowed until the next call) instead of each build's block graph,
 * and keep that colouring while generation stays the same -- e.g. the pair list, which holds
 * every pair a block can come from until the list is rebuilt. Each build checks that the
 * colouring separates the ends of every block and colours again when it does not (the superset
 * first, the blocks' own graph if the superset still misses one), so a wrong superset costs time,
 * never correctness. i = NULL switches it off. */
void sj_ssor_set_superset(sj_ssor *S, int ne, const int *i, const int *j, long long generation);

/* w = Lt^-1 v (forward sweep) and t = Lt^-T v (backward sweep); w, t may not alias v. */
void sj_ssor_forward(sj_ssor *S, const double *v, double *w);
void sj_ssor_backward(const sj_ssor *S, const double *v, double *t);
/* y = Lt^T x = D x + L^T x. */
void sj_ssor_upper_mul(const sj_ssor *S, const double *x, double *y);
/* z = D r (the preconditioner of the Eisenstat system); ctx is the sj_ssor. */
void sj_ssor_dmul(void *ctx, const double *r, double *z);
/* y = Rh v = Lt^-1 R Lt^-T v by Eisenstat's trick; ctx is the sj_ssor. */
void sj_ssor_eisenstat_apply(void *ctx, const double *v, double *y);
/* z = M^-1 r = Lt^-T D Lt^-1 r; ctx is the sj_ssor (the readable twin's preconditioner). */
void sj_ssor_apply_ref(void *ctx, const double *r, double *z);

/* sj_ssor_solve -- R x = b by Eisenstat-SSOR CG: transform (bh = Lt^-1 b, yh = Lt^T x), CG on Rh
 * with z = D r to o->tol relative to |bh|, back-transform, then the true residual |b - R x| / |b|
 * with one apply of op; while it is above o->tol (at most twice) CG continues on the transformed
 * system with the tolerance lowered by the ratio. x: in the warm start, out the solution.
 * res: as sj_pcg_solve, iterations summed, relres the true residual of x. w: work of size n;
 * as for sj_pcg_solve, w->r holds b - R x on return (b != 0; not after NaN or a bad argument).
 * The test is always the relative one at o->tol (o->force_bound is not used): a caller that
 * wants the per-body test checks w->r and calls again with a lower tol (sim/sim.c). */
sj_pcg_reason sj_ssor_solve(sj_ssor *S, const sj_op *op, const sj_pcg_opts *o, const double *b,
                            double *x, sj_pcg_result *res, sj_pcg_work *w);

#endif
