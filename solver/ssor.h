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
 *                                    (its rowp and j are borrowed)
 *   crowp, ccol, cB                  the implicit contact blocks, a second CSR (a pair and a
 *                                    contact block of the same two particles are two entries:
 *                                    the sweeps add them)
 *   u[3 nm]                          the column of the top-wall unknown (0 without it)
 *   D (packed), Dw; Dinv             the diagonal blocks and their block-Jacobi inverses
 * 72 bytes per block; a sweep reads each block once (9 multiply-adds).
 *
 * The sweeps run in index order, serially (a multicolour order would make them parallel).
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

typedef struct sj_ssor {
    int nm, n, wall;        /* mobile particles, unknowns 3 nm + wall */
    /* the operator's mobile-mobile pairs, already a CSR by the lower index (sj_op rowp, j) */
    const int *rowp;        /* borrowed from the operator: nm + 1 */
    const int32_t *col;     /* borrowed: the higher index of stream pair p */
    double *B;              /* 9 per stream pair: block (i, j), row-major */
    int np, cap;
    /* the implicit contact blocks between mobile particles: a second, small CSR */
    int nc, cap_c;
    int *crowp, *ccol, *cfill;
    double *cB;
    int *tmp_r, *tmp_c;     /* build scratch */
    double *tmp_B;
    double *u;              /* 3 nm: the column of the top-wall unknown (0 without it) */
    int cap_nm;
    sj_bjacobi3 Dpk;        /* D itself, packed like an inverse (inv = D, tail_inv = D_w): the
                               Eisenstat preconditioner z = D r runs PCG's fused update */
    double Dw;
    const sj_bjacobi3 *Dinv;/* the inverses of D (block-Jacobi), borrowed */
    double *t, *s, *bh, *yh;/* n-vectors: scratch, the transformed rhs and unknown */
    double *acc;
    int cap_n;
} sj_ssor;

/* Build the blocks of op (after sj_op_build and sj_op_set_stiffness) with the diagonal blocks D
 * (sj_op_diag_blocks: 9 nm values and wall_diag; copied, packed) and their inverses P
 * (sj_bjacobi3_build of the same D; borrowed, like op's pair index: both must outlive the
 * solves). Buffers are reused and grown.
 * Returns SJ_OK, or SJ_ERR_NOMEM / SJ_ERR_INPUT (sizes that do not match) in st. */
int sj_ssor_build(sj_ssor *S, const sj_op *op, const double *D, double wall_diag,
                  const sj_bjacobi3 *P, sj_status *st);
void sj_ssor_free(sj_ssor *S);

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
 * res: as sj_pcg_solve, iterations summed, relres the true residual of x. w: work of size n. */
sj_pcg_reason sj_ssor_solve(sj_ssor *S, const sj_op *op, const sj_pcg_opts *o, const double *b,
                            double *x, sj_pcg_result *res, sj_pcg_work *w);

#endif
