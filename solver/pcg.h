/* Preconditioned conjugate gradients on callbacks, a 3x3 block-Jacobi preconditioner and a CSR
 * reference operator (docs/physics.md §5 main path; docs/numerics.md "What follows"; docs/style.md practices 4, 5).
 *
 *   caller                         sj_pcg_solve(o, n, A, actx, M, mctx, b, x, res, w)
 *   ------                         -------------------------------------------------
 *   sj_pcg_work_alloc(n)   once    r = b - A x            (true residual, 1 apply of A)
 *   sj_bjacobi3_alloc(nb, tail)    z = M r, p = z
 *   per step:                      loop: q = A p;  alpha = rz / pq
 *     sj_bjacobi3_build(...)             x += alpha p, r -= alpha q, rr = |r|^2   (fused)
 *     sj_pcg_solve(..., x warm)          |r|/|b| < tol ?  -> recompute r = b - A x (true check)
 *   sj_pcg_work_free(&w)                 z = M r, rz';  p = z + (rz'/rz) p
 * With M = sj_bjacobi3_apply itself (not a wrapper), z = M r and rz' are computed in the same
 * pass as the update (one pass over x, p, q, r, the inverses and z instead of three); z is then
 * also formed in the iteration that converges, so applies_M = iterations + 1.
 *
 * Operators and preconditioners are sj_apply_fn callbacks y = Op(ctx) x, so the same solver runs
 * on the matrix-free resistance operator, on the assembled matrix (sj_csr_apply) and on test
 * matrices. The preconditioner callback applies M ~ A^-1 (z = M r), never a factor of it.
 *
 * Threading and determinism. Vector operations run in OpenMP parallel regions with static
 * schedules when n >= SJ_PCG_PAR_MIN (below that, the fork/join costs more than the loop).
 * Reductions do not use the OpenMP reduction clause, whose combination order the standard leaves
 * unspecified (and whose inner loop cannot vectorise without reassociation). Instead each thread
 * accumulates its static share (the OpenMP rule: the same iterations go to the same thread for
 * the same n and thread count) in 8 fixed lanes, stores its partial sum at its thread index, and
 * the partials are added in thread order after the region. For a fixed binary, n and thread
 * count a solve is therefore bitwise reproducible, provided the callbacks are too (sj_csr_apply
 * and sj_bjacobi3_apply are: each output entry is one thread's sequential sum). Different thread
 * counts differ at rounding level only (tested: 1 vs 2 threads agree to 1e-12 relative; measured
 * 6e-15). Call the solver from serial code; inside a parallel region the vector loops run on one
 * thread (nested parallelism off). Oversubscribed cores hurt: each iteration opens 4 parallel
 * regions, and a descheduled thread stalls every one of them.
 */
#ifndef SJ_PCG_H
#define SJ_PCG_H
#include <stddef.h>
#include "core/status.h"

/* y = Op x for vectors of the length the operator was built for; x and y never alias. */
typedef void (*sj_apply_fn)(void *ctx, const double *x, double *y);

/* Vectors shorter than this are processed by one thread. */
#define SJ_PCG_PAR_MIN 4096
/* Threads beyond this many are not used by the vector operations. */
#define SJ_PCG_MAX_THREADS 64

typedef enum sj_pcg_reason {
    SJ_PCG_CONVERGED = 0,    /* true residual |b - A x| / |b| < tol (b = 0: x = 0) */
    SJ_PCG_MAXIT = 1,        /* maxit iterations done, true residual still >= tol */
    SJ_PCG_INDEFINITE_A = 2, /* p^T A p <= 0: A not SPD (or lost definiteness by rounding) */
    SJ_PCG_INDEFINITE_M = 3, /* r^T M r <= 0 with r != 0: preconditioner not SPD */
    SJ_PCG_NAN = 4,          /* NaN/Inf in b, the warm start, or produced by A or M */
    SJ_PCG_BREAKDOWN = 5,    /* the recurrence residual fell below tol but the true residual
                                stayed above it after max_restarts restarts: the attainable
                                accuracy of A (noisy or inconsistent operator) is above tol */
    SJ_PCG_BADARG = 6        /* n < 0, NULL pointers, work arrays too short, tol <= 0 */
} sj_pcg_reason;

typedef struct sj_pcg_opts {
    double tol;        /* stop when |r| / |b| < tol (2-norms, unpreconditioned residual) */
    int maxit;         /* iterations (applies of A, not counting true-residual checks) */
    int max_restarts;  /* after a failed true-residual check, restart CG from the true residual
                          at most this many times before reporting SJ_PCG_BREAKDOWN */
    double *hist;      /* optional (NULL): hist[k] = |r_k| / |b| for k = 0..iterations;
                          hist[0] and entries at restarts are true residuals, the others the
                          recurrence. At most hist_cap entries are written. */
    int hist_cap;
    /* The per-body test (force_bound > 0; docs/numerics.md "Stopping test"): for n = 3 nb + tail
     * (tail 0 or 1, force_nb = nb), converged means every 3-block k of the residual has
     * |r_k| < force_bound and, with a tail, |r_tail| < tail_bound; tol is then not used (but
     * must still be > 0). 0: the relative test at tol. sj_pcg_solve and sj_pcg_solve_op
     * (not sj_ssor_solve, whose CG runs on a transformed residual). */
    double force_bound, tail_bound;
    int force_nb;
} sj_pcg_opts;

typedef struct sj_pcg_result {
    sj_pcg_reason reason;
    int iterations;    /* CG iterations (one A and one M apply each) */
    int restarts;      /* failed true-residual checks that restarted the recurrence */
    int applies_A;     /* total applies of A, true residuals included */
    int applies_M;
    int hist_len;      /* entries written to opts->hist */
    double bnorm;      /* |b| */
    double relres0;    /* |b - A x0| / |b| of the warm start (1 for x0 = 0) */
    double relres;     /* |b - A x| / |b| of the returned x, recomputed (NaN after SJ_PCG_NAN) */
    double relres_rec; /* the recurrence's last |r| / |b| */
} sj_pcg_result;

/* Work vectors r, z, p, q (64-byte aligned), reusable across solves of size <= n. */
typedef struct sj_pcg_work {
    int n;
    double *r, *z, *p, *q;
} sj_pcg_work;

/* sj_pcg_defaults -- tol 1e-8 (docs/numerics.md), maxit 10000, max_restarts 2, no history. */
sj_pcg_opts sj_pcg_defaults(void);

/* sj_pcg_work_alloc -- allocate work vectors for systems of size up to n (n >= 0).
 * Returns NULL when out of memory. Free with sj_pcg_work_free, which NULLs the pointer. */
sj_pcg_work *sj_pcg_work_alloc(int n);
void sj_pcg_work_free(sj_pcg_work **w);

/* sj_pcg_solve -- solve A x = b by preconditioned CG.
 *   o        options (tol, maxit, max_restarts, optional history buffer)
 *   n        system size
 *   A, actx  SPD operator
 *   M, mctx  SPD preconditioner z = M r (M == NULL: none)
 *   b        right-hand side (length n)
 *   x        in: warm start (zero it for a cold start), out: the last iterate
 *   res      out: reason, iterations, residuals (may not be NULL)
 *   w        work from sj_pcg_work_alloc(n' >= n); nothing is allocated here
 * Converged means the TRUE residual b - A x, recomputed at the end, is below tol |b|: when the
 * recurrence says converged and the true residual disagrees, CG restarts from the true residual
 * (up to o->max_restarts times). b = 0 returns x = 0, converged, 0 iterations. On every exit but
 * SJ_PCG_NAN and SJ_PCG_BADARG, res->relres is the recomputed true residual of the returned x,
 * and (b != 0) w->r holds that residual, b - A x (the caller's per-body stopping test reads it).
 * Returns res->reason. The caller decides what to do with a failure (fall back to the direct
 * solve, shrink dt, stop): nothing here prints or exits. */
sj_pcg_reason sj_pcg_solve(const sj_pcg_opts *o, int n, sj_apply_fn A, void *actx, sj_apply_fn M,
                           void *mctx, const double *b, double *x, sj_pcg_result *res,
                           sj_pcg_work *w);

/* sj_pcg_body_excess -- the per-body stopping measure of a residual r of n = 3 nb + tail
 * entries (tail 0 or 1): max over the 3-blocks of |r_k| / force_bound and, with a tail,
 * |r_tail| / tail_bound; below 1 the per-body test of sj_pcg_opts is met. */
double sj_pcg_body_excess(const double *r, int nb, int tail, double force_bound,
                          double tail_bound);

/* sj_pcg_reason_str -- a short name for a reason code ("converged", "maxit", ...). */
const char *sj_pcg_reason_str(sj_pcg_reason r);

/* ---- 3x3 block-Jacobi preconditioner (docs/numerics.md: cuts iterations ~25 %, 1.3 applies) ----
 *
 *   unknowns  [ b_0 (3) | b_1 (3) | ... | b_{nb-1} (3) | tail (0 or 1) ],  n = 3 nb + tail
 *   z_k = B_k^-1 r_k for each diagonal 3x3 block B_k of A; z_tail = r_tail / A_tail,tail
 * The trailing scalar is the augmented top-wall unknown v_y of docs/physics.md §5 (b), preconditioned by
 * plain (diagonal) Jacobi. The inverses are formed explicitly from the Cholesky factor of each
 * block (B^-1 = L^-T L^-1) and stored packed-symmetric (6 doubles: 00 01 02 11 12 22), so the
 * apply streams 48 bytes of inverse per block instead of 72.
 */
typedef struct sj_bjacobi3 {
    int nb;        /* number of 3x3 blocks */
    int tail;      /* 1 if a trailing 1x1 block follows the blocks */
    int n;         /* 3 nb + tail */
    double *inv;   /* 6 nb packed inverses */
    double tail_inv;
    int bad_block; /* after a failed build: first failing block (nb = the tail), else -1 */
} sj_bjacobi3;

/* sj_bjacobi3_alloc -- storage for nb blocks and an optional (tail = 1) trailing scalar.
 * NULL when out of memory or nb < 0. Free with sj_bjacobi3_free (NULLs the pointer). */
sj_bjacobi3 *sj_bjacobi3_alloc(int nb, int tail);
void sj_bjacobi3_free(sj_bjacobi3 **P);

/* sj_bjacobi3_build -- invert the diagonal blocks.
 *   blocks    9 nb doubles: block k row-major at blocks + 9 k
 *   tail_diag the trailing diagonal entry (ignored when P->tail == 0)
 * Returns SJ_OK, or SJ_ERR_NUMERIC (a block not symmetric, |B_ij - B_ji| > 1e-10 max|B_kk|, or
 * not positive definite: a Cholesky pivot <= 0 or not finite; the tail diagonal <= 0; st says
 * which) with P->bad_block set to the first failing block (P->nb for the tail), or SJ_ERR_INPUT;
 * P must not be applied after a failure. No allocation. */
int sj_bjacobi3_build(sj_bjacobi3 *P, const double *blocks, double tail_diag, sj_status *st);

/* sj_bjacobi3_apply -- z = M r with M the block-diagonal inverse; ctx is the sj_bjacobi3. */
void sj_bjacobi3_apply(void *ctx, const double *r, double *z);

/* ---- CSR reference operator (full storage, both triangles) ---- */
typedef struct sj_csr {
    int n;
    int *rowptr;   /* n + 1 */
    int *col;      /* rowptr[n]; sorted within each row */
    double *val;
} sj_csr;

/* sj_csr_alloc -- an n x n matrix with room for nnz entries (rowptr zeroed). NULL on failure. */
sj_csr *sj_csr_alloc(int n, int nnz);
void sj_csr_free(sj_csr **A);

/* sj_csr_apply -- y = A x; ctx is the sj_csr. Rows are split statically over threads and each
 * y_i is summed in column order, so y does not depend on the thread count. */
void sj_csr_apply(void *ctx, const double *x, double *y);

/* sj_csr_diag_blocks3 -- copy the nb diagonal 3x3 blocks (row-major, 9 per block; missing
 * entries are 0) into blocks and, when tail_diag != NULL, A[3 nb][3 nb] into *tail_diag.
 * Requires n == 3 nb or n == 3 nb + 1. Returns SJ_OK, or SJ_ERR_INPUT (st) on a size mismatch. */
int sj_csr_diag_blocks3(const sj_csr *A, int nb, double *blocks, double *tail_diag,
                        sj_status *st);

/* sj_csr_symmetry_error -- max_ij |A_ij - A_ji| / max_ij |A_ij| (0 for a symmetric matrix);
 * entries missing on one side count as 0. For tests; O(nnz log(row length)). */
double sj_csr_symmetry_error(const sj_csr *A);

#endif
