/* Preconditioned CG, 3x3 block-Jacobi and the CSR reference operator (see solver/pcg.h).
 *
 * The CG is the textbook Hestenes–Stiefel recurrence (Saad, Iterative Methods, Alg. 9.1) with
 * three additions: reason codes instead of silent failure, a true-residual check at the end
 * (the recurrence residual drifts from b - A x by ~ eps kappa |x| |A| in finite precision, and
 * by much more when the operator is not exactly linear), and restarts from the true residual
 * when the two disagree.
 */
#include "solver/pcg.h"

#include "harness/timer.h"
#include "solver/pcg_blocks.h"

#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* ---- deterministic vector kernels ----------------------------------------------------------
 * Reductions: each thread sums its static share of 8-element blocks into 8 lanes (the inner
 * loop vectorises without reassociation), stores one partial per thread in a padded slot, and
 * the partials plus the n % 8 tail are added in thread order after the region. */

#define LANES 8

static int par_threads(void)
{
    int t = omp_get_max_threads();
    return t < SJ_PCG_MAX_THREADS ? t : SJ_PCG_MAX_THREADS;
}

static double lanes_sum(const double *acc)
{
    return ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
}

/* a . b */
static double vdot(int n, const double *restrict a, const double *restrict b)
{
    sj_padded part[SJ_PCG_MAX_THREADS];
    int nt = 1;
    const int nblk = n / LANES;
#pragma omp parallel if (n >= SJ_PCG_PAR_MIN) num_threads(par_threads())
    {
        double acc[LANES] = {0};
#pragma omp for schedule(static) nowait
        for (int k = 0; k < nblk; k++) {
            const double *pa = a + (size_t)k * LANES, *pb = b + (size_t)k * LANES;
            for (int l = 0; l < LANES; l++) acc[l] += pa[l] * pb[l];
        }
        part[omp_get_thread_num()].v[0] = lanes_sum(acc);
        if (omp_get_thread_num() == 0) nt = omp_get_num_threads();
    }
    double s = sj_partials_sum(part, nt);
    for (int i = nblk * LANES; i < n; i++) s += a[i] * b[i];
    return s;
}

/* r = b - q, returns |r|^2 (the true residual after q = A x) */
static double vresid(int n, const double *restrict b, const double *restrict q,
                     double *restrict r)
{
    sj_padded part[SJ_PCG_MAX_THREADS];
    int nt = 1;
    const int nblk = n / LANES;
#pragma omp parallel if (n >= SJ_PCG_PAR_MIN) num_threads(par_threads())
    {
        double acc[LANES] = {0};
#pragma omp for schedule(static) nowait
        for (int k = 0; k < nblk; k++) {
            const size_t o = (size_t)k * LANES;
            for (int l = 0; l < LANES; l++) {
                double ri = b[o + l] - q[o + l];
                r[o + l] = ri;
                acc[l] += ri * ri;
            }
        }
        part[omp_get_thread_num()].v[0] = lanes_sum(acc);
        if (omp_get_thread_num() == 0) nt = omp_get_num_threads();
    }
    double s = sj_partials_sum(part, nt);
    for (int i = nblk * LANES; i < n; i++) {
        r[i] = b[i] - q[i];
        s += r[i] * r[i];
    }
    return s;
}

/* x += alpha p, r -= alpha q, returns |r|^2: one pass over four vectors */
static double vupdate(int n, double alpha, const double *restrict p, const double *restrict q,
                      double *restrict x, double *restrict r)
{
    sj_padded part[SJ_PCG_MAX_THREADS];
    int nt = 1;
    const int nblk = n / LANES;
#pragma omp parallel if (n >= SJ_PCG_PAR_MIN) num_threads(par_threads())
    {
        double acc[LANES] = {0};
#pragma omp for schedule(static) nowait
        for (int k = 0; k < nblk; k++) {
            const size_t o = (size_t)k * LANES;
            for (int l = 0; l < LANES; l++) {
                x[o + l] += alpha * p[o + l];
                double ri = r[o + l] - alpha * q[o + l];
                r[o + l] = ri;
                acc[l] += ri * ri;
            }
        }
        part[omp_get_thread_num()].v[0] = lanes_sum(acc);
        if (omp_get_thread_num() == 0) nt = omp_get_num_threads();
    }
    double s = sj_partials_sum(part, nt);
    for (int i = nblk * LANES; i < n; i++) {
        x[i] += alpha * p[i];
        r[i] -= alpha * q[i];
        s += r[i] * r[i];
    }
    return s;
}

/* The block-Jacobi preconditioner fused into the update (M = sj_bjacobi3_apply): one pass
 *   x += alpha p, r -= alpha q, z = B_k^-1 r per 3x3 block (the tail scalar by its diagonal),
 *   *rr = |r|^2, *rz = r . z
 * instead of three (update, M, dot): 72 bytes per unknown moved (x, p, q, r and the packed
 * inverse read; x, r, z written) instead of 96, and one parallel region instead of three. z is
 * the same number as sj_bjacobi3_apply's (sj_sym3); the sums are added in another order (3
 * lanes per block, then threads in order), so rr and rz differ from the unfused ones at
 * rounding level, deterministically for a fixed thread count. */
static void vupdate_bj3(int n, double alpha, const double *restrict p, const double *restrict q,
                        double *restrict x, double *restrict r, double *restrict z,
                        const sj_bjacobi3 *P, double *rr_out, double *rz_out)
{
    sj_padded prr[SJ_PCG_MAX_THREADS], prz[SJ_PCG_MAX_THREADS];
    int nt = 1;
    const int nb = P->nb;
#pragma omp parallel if (n >= SJ_PCG_PAR_MIN) num_threads(par_threads())
    {
        /* the static split of schedule(static) in libgomp: the first nb % T threads one more */
        const int T = omp_get_num_threads(), t = omp_get_thread_num();
        const int q0 = nb / T, rem = nb % T;
        const int k0 = t * q0 + (t < rem ? t : rem), k1 = k0 + q0 + (t < rem);
        double m2;
        sj_update_bj3_range(k0, k1, alpha, P->inv, p, q, x, r, z, &prr[t].v[0], &prz[t].v[0],
                            &m2);
        if (t == 0) nt = T;
    }
    double rr = sj_partials_sum(prr, nt), rz = sj_partials_sum(prz, nt);
    for (int i = 3 * nb; i < n; i++) { /* the tail (P->tail = 1: n = 3 nb + 1) */
        x[i] += alpha * p[i];
        r[i] -= alpha * q[i];
        z[i] = P->tail_inv * r[i];
        rr += r[i] * r[i];
        rz += r[i] * z[i];
    }
    *rr_out = rr;
    *rz_out = rz;
}

/* p = z + beta p (no reduction: element-wise, thread-count independent) */
static void vxpby(int n, const double *restrict z, double beta, double *restrict p)
{
#pragma omp parallel for schedule(static) if (n >= SJ_PCG_PAR_MIN) num_threads(par_threads())
    for (int i = 0; i < n; i++) p[i] = z[i] + beta * p[i];
}

static void vcopy(int n, const double *restrict a, double *restrict b)
{
    memcpy(b, a, (size_t)n * sizeof *a);
}

/* ---- PCG ----------------------------------------------------------------------------------- */

sj_pcg_opts sj_pcg_defaults(void)
{
    sj_pcg_opts o = {.tol = 1e-8, .maxit = 10000, .max_restarts = 2, .hist = NULL,
                     .hist_cap = 0};
    return o;
}

static double *vec_alloc(int n)
{
    /* aligned_alloc wants a size that is a multiple of the alignment */
    size_t bytes = ((size_t)(n > 0 ? n : 1) * sizeof(double) + 63) & ~(size_t)63;
    return aligned_alloc(64, bytes);
}

sj_pcg_work *sj_pcg_work_alloc(int n)
{
    if (n < 0) return NULL;
    sj_pcg_work *w = calloc(1, sizeof *w);
    if (!w) return NULL;
    w->n = n;
    w->r = vec_alloc(n);
    w->z = vec_alloc(n);
    w->p = vec_alloc(n);
    w->q = vec_alloc(n);
    if (!w->r || !w->z || !w->p || !w->q) sj_pcg_work_free(&w);
    return w;
}

void sj_pcg_work_free(sj_pcg_work **w)
{
    if (!w || !*w) return;
    free((*w)->r);
    free((*w)->z);
    free((*w)->p);
    free((*w)->q);
    free(*w);
    *w = NULL;
}

double sj_pcg_body_excess(const double *r, int nb, int tail, double force_bound,
                          double tail_bound)
{
    return sj_body_excess(r, nb, tail, force_bound, tail_bound);
}

const char *sj_pcg_reason_str(sj_pcg_reason r)
{
    switch (r) {
    case SJ_PCG_CONVERGED: return "converged";
    case SJ_PCG_MAXIT: return "maxit";
    case SJ_PCG_INDEFINITE_A: return "indefinite_A";
    case SJ_PCG_INDEFINITE_M: return "indefinite_M";
    case SJ_PCG_NAN: return "nan";
    case SJ_PCG_BREAKDOWN: return "breakdown";
    case SJ_PCG_BADARG: return "badarg";
    }
    return "unknown";
}

static void hist_put(const sj_pcg_opts *o, sj_pcg_result *res, int k, double v)
{
    if (o->hist && k < o->hist_cap) {
        o->hist[k] = v;
        if (k + 1 > res->hist_len) res->hist_len = k + 1;
    }
}

/* r = b - A x into w->r; returns |r| / |b| */
static double true_relres(int n, sj_apply_fn A, void *actx, const double *b, const double *x,
                          double bnorm, sj_pcg_work *w, sj_pcg_result *res)
{
    A(actx, x, w->q);
    res->applies_A++;
    return sqrt(vresid(n, b, w->q, w->r)) / bnorm;
}

static sj_pcg_reason finish(sj_pcg_result *res, sj_pcg_reason why)
{
    res->reason = why;
    return why;
}

sj_pcg_reason sj_pcg_solve(const sj_pcg_opts *o, int n, sj_apply_fn A, void *actx, sj_apply_fn M,
                           void *mctx, const double *b, double *x, sj_pcg_result *res,
                           sj_pcg_work *w)
{
    if (!res) return SJ_PCG_BADARG;
    memset(res, 0, sizeof *res);
    res->relres = res->relres0 = res->relres_rec = NAN;
    if (!o || n < 0 || !A || !b || !x || !w || w->n < n || !(o->tol > 0.0) || o->maxit < 0 ||
        !sj_pcg_body_test_ok(o, n))
        return finish(res, SJ_PCG_BADARG);

    const double bnorm = sqrt(vdot(n, b, b));
    res->bnorm = bnorm;
    if (!isfinite(bnorm)) return finish(res, SJ_PCG_NAN);
    if (bnorm == 0.0) { /* A x = 0 has the unique solution 0 for SPD A */
        memset(x, 0, (size_t)n * sizeof *x);
        res->relres = res->relres0 = res->relres_rec = 0.0;
        hist_put(o, res, 0, 0.0);
        return finish(res, SJ_PCG_CONVERGED);
    }

    double *r = w->r, *p = w->p, *q = w->q;
    double *z = M ? w->z : w->r; /* no preconditioner: z aliases r, r^T z = |r|^2 */
    /* the block-Jacobi preconditioner runs inside the update pass (vupdate_bj3) */
    const int fused = M == sj_bjacobi3_apply && mctx && ((const sj_bjacobi3 *)mctx)->n == n;
    int it = 0;
    double rz = 0.0;

    /* Entry and every restart: (re)compute the true residual. The first entry is the warm
     * start's residual; later entries are the true-residual checks after the recurrence
     * reported convergence. */
    for (int entry = 0;; entry++) {
        double rel = true_relres(n, A, actx, b, x, bnorm, w, res);
        if (!isfinite(rel)) return finish(res, SJ_PCG_NAN);
        res->relres = rel;
        if (entry == 0) {
            res->relres0 = rel;
            res->relres_rec = rel;
        }
        hist_put(o, res, it, rel);
        if (sj_pcg_met(o, n, r, rel)) return finish(res, SJ_PCG_CONVERGED);
        if (entry > 0) {
            if (res->restarts >= o->max_restarts) return finish(res, SJ_PCG_BREAKDOWN);
            res->restarts++;
        }
        if (it >= o->maxit) return finish(res, SJ_PCG_MAXIT);

        if (M) {
            M(mctx, r, z);
            res->applies_M++;
        }
        rz = vdot(n, r, z);
        if (!isfinite(rz)) return finish(res, SJ_PCG_NAN);
        if (rz <= 0.0) return finish(res, SJ_PCG_INDEFINITE_M);
        vcopy(n, z, p);

        for (;;) {
            SJ_TIMER_START(pcg_A);
            A(actx, p, q);
            SJ_TIMER_STOP(pcg_A);
            res->applies_A++;
            SJ_TIMER_START(pcg_vec);
            double pq = vdot(n, p, q);
            SJ_TIMER_STOP(pcg_vec);
            if (!isfinite(pq)) return finish(res, SJ_PCG_NAN);
            if (pq <= 0.0) {
                res->relres = true_relres(n, A, actx, b, x, bnorm, w, res);
                return finish(res, SJ_PCG_INDEFINITE_A);
            }
            const double alpha = rz / pq;
            double rr, rz_fused = 0.0;
            SJ_TIMER_START(pcg_vec);
            if (fused) {
                vupdate_bj3(n, alpha, p, q, x, r, z, mctx, &rr, &rz_fused);
                res->applies_M++; /* also in the iteration that converges */
            } else {
                rr = vupdate(n, alpha, p, q, x, r);
            }
            SJ_TIMER_STOP(pcg_vec);
            it++;
            res->iterations = it;
            if (!isfinite(rr)) return finish(res, SJ_PCG_NAN);
            res->relres_rec = sqrt(rr) / bnorm;
            hist_put(o, res, it, res->relres_rec);
            if (sj_pcg_met(o, n, r, res->relres_rec)) break; /* -> true-residual check */
            if (it >= o->maxit) {
                res->relres = true_relres(n, A, actx, b, x, bnorm, w, res);
                if (!isfinite(res->relres)) return finish(res, SJ_PCG_NAN);
                const int ok = sj_pcg_met(o, n, w->r, res->relres);
                return finish(res, ok ? SJ_PCG_CONVERGED : SJ_PCG_MAXIT);
            }
            double rz_new = rr;
            if (fused) {
                rz_new = rz_fused;
            } else if (M) {
                SJ_TIMER_START(pcg_M);
                M(mctx, r, z);
                SJ_TIMER_STOP(pcg_M);
                res->applies_M++;
                SJ_TIMER_START(pcg_vec);
                rz_new = vdot(n, r, z);
                SJ_TIMER_STOP(pcg_vec);
            }
            if (!isfinite(rz_new)) return finish(res, SJ_PCG_NAN);
            if (rz_new <= 0.0) {
                res->relres = true_relres(n, A, actx, b, x, bnorm, w, res);
                return finish(res, SJ_PCG_INDEFINITE_M);
            }
            SJ_TIMER_START(pcg_vec);
            vxpby(n, z, rz_new / rz, p);
            SJ_TIMER_STOP(pcg_vec);
            rz = rz_new;
        }
    }
}

/* ---- 3x3 block-Jacobi ---------------------------------------------------------------------- */

sj_bjacobi3 *sj_bjacobi3_alloc(int nb, int tail)
{
    if (nb < 0 || (tail != 0 && tail != 1)) return NULL;
    sj_bjacobi3 *P = calloc(1, sizeof *P);
    if (!P) return NULL;
    P->nb = nb;
    P->tail = tail;
    P->n = 3 * nb + tail;
    P->bad_block = -1;
    P->inv = vec_alloc(6 * nb);
    if (!P->inv) {
        free(P);
        return NULL;
    }
    return P;
}

void sj_bjacobi3_free(sj_bjacobi3 **P)
{
    if (!P || !*P) return;
    free((*P)->inv);
    free(*P);
    *P = NULL;
}

/* Invert one SPD 3x3 block B (row-major) into packed symmetric inv[6] via B = L L^T,
 * B^-1 = L^-T L^-1. Returns INV3_OK, INV3_ASYM or INV3_NOT_PD. */
enum { INV3_OK = 0, INV3_ASYM, INV3_NOT_PD };
static int inv3_spd(const double *B, double *inv)
{
    double scale = fmax(fabs(B[0]), fmax(fabs(B[4]), fabs(B[8])));
    double asym = fmax(fabs(B[1] - B[3]), fmax(fabs(B[2] - B[6]), fabs(B[5] - B[7])));
    if (!isfinite(scale) || !isfinite(asym)) return INV3_NOT_PD;
    if (asym > 1e-10 * scale) return INV3_ASYM;
    /* Cholesky of the symmetric part (lower triangle, averaged: asymmetry is at rounding level) */
    double b10 = 0.5 * (B[3] + B[1]), b20 = 0.5 * (B[6] + B[2]), b21 = 0.5 * (B[7] + B[5]);
    double d0 = B[0];
    if (!(d0 > 0.0) || !isfinite(d0)) return INV3_NOT_PD;
    double l00 = sqrt(d0);
    double l10 = b10 / l00, l20 = b20 / l00;
    double d1 = B[4] - l10 * l10;
    if (!(d1 > 0.0) || !isfinite(d1)) return INV3_NOT_PD;
    double l11 = sqrt(d1);
    double l21 = (b21 - l20 * l10) / l11;
    double d2 = B[8] - l20 * l20 - l21 * l21;
    if (!(d2 > 0.0) || !isfinite(d2)) return INV3_NOT_PD;
    double l22 = sqrt(d2);
    /* W = L^-1 (lower triangular) */
    double w00 = 1.0 / l00, w11 = 1.0 / l11, w22 = 1.0 / l22;
    double w10 = -l10 * w00 * w11;
    double w21 = -l21 * w11 * w22;
    double w20 = -(l20 * w00 + l21 * w10) * w22;
    /* B^-1 = W^T W */
    inv[0] = w00 * w00 + w10 * w10 + w20 * w20;
    inv[1] = w10 * w11 + w20 * w21;
    inv[2] = w20 * w22;
    inv[3] = w11 * w11 + w21 * w21;
    inv[4] = w21 * w22;
    inv[5] = w22 * w22;
    return INV3_OK;
}

int sj_bjacobi3_build(sj_bjacobi3 *P, const double *blocks, double tail_diag, sj_status *st)
{
    if (!P || (!blocks && P->nb > 0))
        return sj_fail(st, SJ_ERR_INPUT, "sj_bjacobi3_build: no preconditioner or no blocks");
    P->bad_block = -1;
    const int nb = P->nb;
    int first_bad = nb + 1;
#pragma omp parallel for schedule(static) if (3 * nb >= SJ_PCG_PAR_MIN) \
    num_threads(par_threads()) reduction(min : first_bad)
    for (int k = 0; k < nb; k++) {
        if (inv3_spd(blocks + 9 * (size_t)k, P->inv + 6 * (size_t)k) != INV3_OK && k < first_bad)
            first_bad = k;
    }
    if (first_bad <= nb - 1) {
        double scratch[6];
        P->bad_block = first_bad;
        const int why = inv3_spd(blocks + 9 * (size_t)first_bad, scratch);
        return sj_fail(st, SJ_ERR_NUMERIC, "3x3 diagonal block %d of %d is %s", first_bad, nb,
                       why == INV3_ASYM ? "not symmetric (|B_ij - B_ji| > 1e-10 max|B_kk|)"
                                        : "not positive definite (or not finite)");
    }
    if (P->tail) {
        if (!(tail_diag > 0.0) || !isfinite(tail_diag)) {
            P->bad_block = nb;
            return sj_fail(st, SJ_ERR_NUMERIC, "trailing diagonal entry %g of the preconditioner "
                           "is not positive", tail_diag);
        }
        P->tail_inv = 1.0 / tail_diag;
    }
    return SJ_OK;
}

void sj_bjacobi3_apply(void *ctx, const double *restrict r, double *restrict z)
{
    const sj_bjacobi3 *P = ctx;
    const int nb = P->nb;
    const double *restrict inv = P->inv;
#pragma omp parallel for schedule(static) if (3 * nb >= SJ_PCG_PAR_MIN) num_threads(par_threads())
    for (int k = 0; k < nb; k++)
        sj_sym3(inv + 6 * (size_t)k, r + 3 * (size_t)k, z + 3 * (size_t)k);
    if (P->tail) z[3 * nb] = P->tail_inv * r[3 * nb];
}

/* ---- CSR ----------------------------------------------------------------------------------- */

sj_csr *sj_csr_alloc(int n, int nnz)
{
    if (n < 0 || nnz < 0) return NULL;
    sj_csr *A = calloc(1, sizeof *A);
    if (!A) return NULL;
    A->n = n;
    A->rowptr = calloc((size_t)n + 1, sizeof *A->rowptr);
    A->col = malloc((size_t)(nnz > 0 ? nnz : 1) * sizeof *A->col);
    A->val = malloc((size_t)(nnz > 0 ? nnz : 1) * sizeof *A->val);
    if (!A->rowptr || !A->col || !A->val) sj_csr_free(&A);
    return A;
}

void sj_csr_free(sj_csr **A)
{
    if (!A || !*A) return;
    free((*A)->rowptr);
    free((*A)->col);
    free((*A)->val);
    free(*A);
    *A = NULL;
}

void sj_csr_apply(void *ctx, const double *restrict x, double *restrict y)
{
    const sj_csr *A = ctx;
    const int n = A->n;
    const int *restrict rp = A->rowptr, *restrict ci = A->col;
    const double *restrict v = A->val;
#pragma omp parallel for schedule(static) if (n >= SJ_PCG_PAR_MIN) num_threads(par_threads())
    for (int i = 0; i < n; i++) {
        double s = 0.0;
        for (int k = rp[i]; k < rp[i + 1]; k++) s += v[k] * x[ci[k]];
        y[i] = s;
    }
}

/* A[i][j], or 0 if not stored (binary search in the sorted row) */
static double csr_get(const sj_csr *A, int i, int j)
{
    int lo = A->rowptr[i], hi = A->rowptr[i + 1] - 1;
    while (lo <= hi) {
        int mid = lo + (hi - lo) / 2;
        if (A->col[mid] == j) return A->val[mid];
        if (A->col[mid] < j) lo = mid + 1;
        else hi = mid - 1;
    }
    return 0.0;
}

int sj_csr_diag_blocks3(const sj_csr *A, int nb, double *blocks, double *tail_diag,
                        sj_status *st)
{
    if (!A || nb < 0 || (A->n != 3 * nb && A->n != 3 * nb + 1))
        return sj_fail(st, SJ_ERR_INPUT, "sj_csr_diag_blocks3: %d blocks do not fit a matrix of "
                       "order %d", nb, A ? A->n : -1);
    for (int k = 0; k < nb; k++)
        for (int a = 0; a < 3; a++)
            for (int c = 0; c < 3; c++)
                blocks[9 * (size_t)k + 3 * a + c] = csr_get(A, 3 * k + a, 3 * k + c);
    if (tail_diag) *tail_diag = A->n == 3 * nb + 1 ? csr_get(A, 3 * nb, 3 * nb) : 0.0;
    return SJ_OK;
}

double sj_csr_symmetry_error(const sj_csr *A)
{
    double amax = 0.0, emax = 0.0;
    for (int i = 0; i < A->n; i++)
        for (int k = A->rowptr[i]; k < A->rowptr[i + 1]; k++) {
            amax = fmax(amax, fabs(A->val[k]));
            emax = fmax(emax, fabs(A->val[k] - csr_get(A, A->col[k], i)));
        }
    return amax > 0.0 ? emax / amax : 0.0;
}
