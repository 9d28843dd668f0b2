/* Tests of solver/pcg: PCG on manufactured SPD systems, reason codes, the true-residual check,
 * the 3x3 block-Jacobi preconditioner (with and without the trailing wall unknown), the CSR
 * reference operator and 1-vs-2-thread agreement (docs/style.md practices 5, 7, 8).
 *
 * Error bound used throughout: for A x̂ = b and any x, |x - x̂| / |x̂| <= kappa |b - A x| / |b|,
 * with kappa bounded above from the construction (exact spectrum of the 2D Laplacian,
 * Gershgorin otherwise).
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "solver/pcg.h"

/* ---- helpers -------------------------------------------------------------------------------- */

static uint64_t rng_next(uint64_t *s) /* splitmix64 */
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}
static double rng_u(uint64_t *s) { return (double)(rng_next(s) >> 11) * 0x1.0p-53; } /* [0,1) */
static double rng_pm(uint64_t *s) { return 2.0 * rng_u(s) - 1.0; }                   /* [-1,1) */

static double *vec(int n)
{
    double *v = calloc((size_t)(n > 0 ? n : 1), sizeof *v);
    assert_non_null(v);
    return v;
}
static void vrand(int n, double *v, uint64_t *s)
{
    for (int i = 0; i < n; i++) v[i] = rng_pm(s);
}
static double dot(int n, const double *a, const double *b)
{
    double s = 0;
    for (int i = 0; i < n; i++) s += a[i] * b[i];
    return s;
}
static double nrm(int n, const double *a) { return sqrt(dot(n, a, a)); }
static double rel_diff(int n, const double *a, const double *b)
{
    double d = 0;
    for (int i = 0; i < n; i++) d += (a[i] - b[i]) * (a[i] - b[i]);
    return sqrt(d) / nrm(n, b);
}
/* |b - A x| / |b| computed here, independently of the solver */
static double true_rel(sj_csr *A, const double *b, const double *x)
{
    int n = A->n;
    double *y = vec(n);
    sj_csr_apply(A, x, y);
    for (int i = 0; i < n; i++) y[i] = b[i] - y[i];
    double r = nrm(n, y) / nrm(n, b);
    free(y);
    return r;
}

/* COO -> CSR with duplicates summed */
typedef struct { int i, j; double v; } trip;
typedef struct { trip *t; int n, cap; } coo;
static void coo_add(coo *c, int i, int j, double v)
{
    if (c->n == c->cap) {
        c->cap = c->cap ? 2 * c->cap : 1024;
        c->t = realloc(c->t, (size_t)c->cap * sizeof *c->t);
        assert_non_null(c->t);
    }
    c->t[c->n++] = (trip){i, j, v};
}
static void coo_sym(coo *c, int i, int j, double v) /* A_ij = A_ji += v */
{
    coo_add(c, i, j, v);
    if (i != j) coo_add(c, j, i, v);
}
static int trip_cmp(const void *a, const void *b)
{
    const trip *x = a, *y = b;
    if (x->i != y->i) return (x->i > y->i) - (x->i < y->i);
    return (x->j > y->j) - (x->j < y->j);
}
static sj_csr *coo_to_csr(coo *c, int n)
{
    qsort(c->t, (size_t)c->n, sizeof *c->t, trip_cmp);
    sj_csr *A = sj_csr_alloc(n, c->n);
    assert_non_null(A);
    int k = -1;
    for (int e = 0; e < c->n; e++) {
        if (k >= 0 && c->t[e].i == c->t[e - 1].i && c->t[e].j == c->t[e - 1].j) {
            A->val[k] += c->t[e].v;
            continue;
        }
        k++;
        A->col[k] = c->t[e].j;
        A->val[k] = c->t[e].v;
        A->rowptr[c->t[e].i + 1] = k + 1;
    }
    for (int i = 1; i <= n; i++)
        if (A->rowptr[i] < A->rowptr[i - 1]) A->rowptr[i] = A->rowptr[i - 1];
    free(c->t);
    c->t = NULL;
    c->n = c->cap = 0;
    return A;
}

/* 5-point Dirichlet Laplacian on an m x m grid plus shift: the spectrum is exactly
 * shift + 4 - 2 cos(i pi/(m+1)) - 2 cos(j pi/(m+1)), i, j = 1..m. */
static sj_csr *laplace2d(int m, double shift, double *kappa)
{
    coo c = {0};
    for (int a = 0; a < m; a++)
        for (int b = 0; b < m; b++) {
            int i = a * m + b;
            coo_add(&c, i, i, 4.0 + shift);
            if (a > 0) coo_add(&c, i, i - m, -1.0);
            if (a < m - 1) coo_add(&c, i, i + m, -1.0);
            if (b > 0) coo_add(&c, i, i - 1, -1.0);
            if (b < m - 1) coo_add(&c, i, i + 1, -1.0);
        }
    double cs = cos(acos(-1.0) / (m + 1));
    *kappa = (shift + 4 + 4 * cs) / (shift + 4 - 4 * cs);
    return coo_to_csr(&c, m * m);
}

/* Gershgorin bound on the spectrum of a symmetric CSR matrix */
static void gershgorin(const sj_csr *A, double *lo, double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    for (int i = 0; i < A->n; i++) {
        double d = 0, off = 0;
        for (int k = A->rowptr[i]; k < A->rowptr[i + 1]; k++)
            if (A->col[k] == i) d = A->val[k];
            else off += fabs(A->val[k]);
        *lo = fmin(*lo, d - off);
        *hi = fmax(*hi, d + off);
    }
}

/* random symmetric banded matrix, diagonally dominant by `margin` (SPD by Gershgorin) */
static sj_csr *banded(int n, int bw, double margin, uint64_t *s, double *kappa)
{
    coo c = {0};
    double *rowsum = vec(n);
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j <= i + bw && j < n; j++) {
            double v = rng_pm(s);
            coo_sym(&c, i, j, v);
            rowsum[i] += fabs(v);
            rowsum[j] += fabs(v);
        }
    for (int i = 0; i < n; i++) coo_add(&c, i, i, rowsum[i] + margin * (1.0 + rng_u(s)));
    free(rowsum);
    sj_csr *A = coo_to_csr(&c, n);
    double lo, hi;
    gershgorin(A, &lo, &hi);
    assert_true(lo > 0);
    *kappa = hi / lo;
    return A;
}

/* Block-structured SPD matrix mimicking R (docs/physics.md §5): nb SPD 3x3 blocks of widely varying scale
 * and anisotropy, B_k = s_k Q_k diag(1, e1, e2) Q_k^T, plus a weak PSD coupling (graph Laplacian
 * between neighbouring blocks) and, with tail = 1, a wall unknown coupled to the v_y entries of
 * the last blocks (also PSD: weighted-Laplacian rows) with a large diagonal of its own.
 * A = blockdiag(B_k, d0) + C with C PSD, so lambda_min(A) >= min(min_k s_k min(e), d0). */
static sj_csr *blocky(int nb, int tail, uint64_t *s, double *kappa)
{
    coo c = {0};
    double lmin = INFINITY;
    for (int k = 0; k < nb; k++) {
        double sc = pow(10.0, 3.0 * rng_u(s));
        double e[3] = {1.0, pow(10.0, -2.0 * rng_u(s)), pow(10.0, -2.0 * rng_u(s))};
        lmin = fmin(lmin, sc * fmin(e[1], e[2]));
        double q[4];
        double qn = 0;
        for (int a = 0; a < 4; a++) {
            q[a] = rng_pm(s);
            qn += q[a] * q[a];
        }
        qn = sqrt(qn);
        for (int a = 0; a < 4; a++) q[a] /= qn;
        double w = q[0], x = q[1], y = q[2], z = q[3];
        double Q[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)},
                          {2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)},
                          {2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)}};
        for (int a = 0; a < 3; a++)
            for (int b = a; b < 3; b++) { /* upper triangle, mirrored: exactly symmetric */
                double v = 0;
                for (int l = 0; l < 3; l++) v += Q[a][l] * e[l] * Q[b][l];
                coo_sym(&c, 3 * k + a, 3 * k + b, sc * v);
            }
        if (k + 1 < nb) /* coupling to the next block, weight 0.05 (PSD edge) */
            for (int a = 0; a < 3; a++) {
                double wgt = 0.05 * (0.5 + rng_u(s));
                coo_add(&c, 3 * k + a, 3 * k + a, wgt);
                coo_add(&c, 3 * (k + 1) + a, 3 * (k + 1) + a, wgt);
                coo_sym(&c, 3 * k + a, 3 * (k + 1) + a, -wgt);
            }
    }
    if (tail) {
        int t = 3 * nb, nwall = nb / 20 > 1 ? nb / 20 : 1;
        double d0 = 50.0, sum = 0;
        for (int k = nb - nwall; k < nb; k++) {
            double cj = 2.0 * (0.5 + rng_u(s));
            coo_add(&c, 3 * k + 1, 3 * k + 1, cj);
            coo_sym(&c, t, 3 * k + 1, -cj);
            sum += cj;
        }
        coo_add(&c, t, t, sum + d0);
        lmin = fmin(lmin, d0);
    }
    sj_csr *A = coo_to_csr(&c, 3 * nb + tail);
    double lo, hi;
    gershgorin(A, &lo, &hi);
    *kappa = hi / lmin;
    return A;
}

typedef struct { sj_csr *A; sj_bjacobi3 *P; double *blocks; } bj_setup;
/* sj_bjacobi3_apply behind another address: sj_pcg_solve then runs its unfused loop */
static void bj_unfused(void *ctx, const double *r, double *z) { sj_bjacobi3_apply(ctx, r, z); }
static bj_setup bj_make(sj_csr *A, int tail)
{
    int nb = (A->n - tail) / 3;
    bj_setup s = {A, sj_bjacobi3_alloc(nb, tail), malloc(9 * (size_t)nb * sizeof(double))};
    assert_non_null(s.P);
    assert_non_null(s.blocks);
    double td = 0;
    assert_int_equal(sj_csr_diag_blocks3(A, nb, s.blocks, tail ? &td : NULL, NULL), 0);
    assert_int_equal(sj_bjacobi3_build(s.P, s.blocks, td, NULL), SJ_OK);
    assert_int_equal(s.P->bad_block, -1);
    return s;
}
static void bj_free(bj_setup *s)
{
    sj_bjacobi3_free(&s->P);
    assert_null(s->P);
    free(s->blocks);
}

/* solve A x = A xhat from x = 0 and check convergence, true residual and the kappa error bound */
static sj_pcg_result solve_check(sj_csr *A, sj_apply_fn M, void *mctx, double tol, double kappa,
                                 uint64_t seed)
{
    int n = A->n;
    uint64_t s = seed;
    double *xh = vec(n), *b = vec(n), *x = vec(n);
    vrand(n, xh, &s);
    sj_csr_apply(A, xh, b);
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    o.tol = tol;
    sj_pcg_result r;
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, M, mctx, b, x, &r, w), SJ_PCG_CONVERGED);
    assert_int_equal(r.reason, SJ_PCG_CONVERGED);
    assert_true(r.iterations > 0);
    double tr = true_rel(A, b, x);
    assert_true(tr < tol);                          /* the TRUE residual is below tol */
    assert_true(fabs(tr - r.relres) <= 1e-6 * tr);  /* and is what the solver reports */
    assert_true(fabs(r.relres0 - 1.0) < 1e-14);     /* cold start: r0 = b */
    double err = rel_diff(n, x, xh);
    assert_true(err <= kappa * tr * 1.001 + 1e-15);
    assert_true(err <= kappa * tol);
    sj_pcg_work_free(&w);
    assert_null(w);
    free(xh);
    free(b);
    free(x);
    return r;
}

/* ---- CSR helper ----------------------------------------------------------------------------- */

static void test_csr_symmetric(void **state)
{
    uint64_t s = 11;
    double k;
    sj_csr *As[3] = {laplace2d(30, 0.1, &k), banded(2000, 5, 0.2, &s, &k), blocky(500, 1, &s, &k)};
    for (int m = 0; m < 3; m++) {
        sj_csr *A = As[m];
        int n = A->n;
        assert_true(sj_csr_symmetry_error(A) == 0.0);
        double *x = vec(n), *y = vec(n), *Ax = vec(n), *Ay = vec(n);
        vrand(n, x, &s);
        vrand(n, y, &s);
        sj_csr_apply(A, x, Ax);
        sj_csr_apply(A, y, Ay);
        double a = dot(n, y, Ax), b = dot(n, x, Ay);
        assert_true(fabs(a - b) <= 1e-12 * sqrt(dot(n, Ax, Ax) * dot(n, y, y)));
        assert_true(dot(n, x, Ax) > 0); /* x^T A x > 0 */
        free(x); free(y); free(Ax); free(Ay);
        sj_csr_free(&As[m]);
    }
    /* an unsymmetric entry is detected */
    coo c = {0};
    coo_add(&c, 0, 0, 2.0);
    coo_add(&c, 0, 1, 1.0);
    coo_add(&c, 1, 0, 0.5);
    coo_add(&c, 1, 1, 2.0);
    sj_csr *A = coo_to_csr(&c, 2);
    assert_true(fabs(sj_csr_symmetry_error(A) - 0.25) < 1e-15);
    sj_csr_free(&A);
}

/* ---- recovery of manufactured solutions ----------------------------------------------------- */

static void test_laplace_recovers_xhat(void **state)
{
    double kappa;
    sj_csr *A = laplace2d(170, 0.05, &kappa); /* n = 28 900, kappa = 160.6 */
    assert_true(kappa > 150 && kappa < 170);
    const double tol = 1e-10;
    sj_pcg_result r = solve_check(A, NULL, NULL, tol, kappa, 5);
    /* CG bound: |r_k|/|b| <= 2 sqrt(kappa) rho^k, rho = (sqrt k - 1)/(sqrt k + 1) (x0 = 0) */
    double sk = sqrt(kappa), rho = (sk - 1) / (sk + 1);
    int kmax = (int)ceil(log(2 * sk / tol) / -log(rho));
    assert_true(r.iterations <= kmax);
    assert_int_equal(r.applies_A, r.iterations + 2); /* initial and final true residual */
    assert_int_equal(r.restarts, 0);
    sj_csr_free(&A);
}

static void test_banded_recovers_xhat(void **state)
{
    uint64_t s = 7;
    double kappa;
    sj_csr *A = banded(30000, 6, 0.02, &s, &kappa);
    assert_true(kappa > 10); /* a non-trivial problem */
    solve_check(A, NULL, NULL, 1e-10, kappa, 9);
    sj_csr_free(&A);
}

/* ---- warm start ---------------------------------------------------------------------------- */

static void test_warm_start_fewer_iterations(void **state)
{
    double kappa;
    sj_csr *A = laplace2d(150, 0.02, &kappa);
    int n = A->n;
    uint64_t s = 3;
    double *x1 = vec(n), *x2 = vec(n), *b1 = vec(n), *b2 = vec(n), *xc = vec(n);
    vrand(n, x1, &s);
    for (int i = 0; i < n; i++) x2[i] = x1[i] * (1.0 + 0.007 * rng_pm(&s)); /* 0.7 % change */
    sj_csr_apply(A, x1, b1);
    sj_csr_apply(A, x2, b2);
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    sj_pcg_result r1, rc, rw;
    double *x = vec(n);
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b1, x, &r1, w),
                     SJ_PCG_CONVERGED);
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b2, xc, &rc, w),
                     SJ_PCG_CONVERGED); /* cold */
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b2, x, &rw, w),
                     SJ_PCG_CONVERGED); /* warm from the previous solution */
    assert_true(rw.relres0 < 0.05);
    assert_true(rw.iterations < 0.85 * rc.iterations);
    assert_true(true_rel(A, b2, x) < o.tol);
    assert_true(rel_diff(n, x, x2) <= kappa * o.tol);
    /* an exact warm start converges without iterating */
    sj_pcg_result r0;
    memcpy(xc, x2, (size_t)n * sizeof *xc);
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b2, xc, &r0, w),
                     SJ_PCG_CONVERGED);
    assert_int_equal(r0.iterations, 0);
    sj_pcg_work_free(&w);
    free(x1); free(x2); free(b1); free(b2); free(xc); free(x);
    sj_csr_free(&A);
}

static void test_zero_rhs(void **state)
{
    double kappa;
    sj_csr *A = laplace2d(20, 0.1, &kappa);
    int n = A->n;
    uint64_t s = 1;
    double *b = vec(n), *x = vec(n);
    vrand(n, x, &s); /* a non-zero warm start must be discarded */
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    sj_pcg_result r;
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b, x, &r, w),
                     SJ_PCG_CONVERGED);
    assert_int_equal(r.iterations, 0);
    assert_true(r.relres == 0.0);
    for (int i = 0; i < n; i++) assert_true(x[i] == 0.0);
    sj_pcg_work_free(&w);
    free(b); free(x);
    sj_csr_free(&A);
}

/* ---- reason codes ------------------------------------------------------------------------- */

typedef struct { int n; const double *d; } diag_op;
static void diag_apply(void *ctx, const double *x, double *y)
{
    const diag_op *D = ctx;
    for (int i = 0; i < D->n; i++) y[i] = D->d[i] * x[i];
}
static void neg_identity(void *ctx, const double *x, double *y)
{
    int n = *(const int *)ctx;
    for (int i = 0; i < n; i++) y[i] = -x[i];
}

static void test_indefinite_A(void **state)
{
    const int n = 1000;
    double *d = vec(n), *b = vec(n), *x = vec(n);
    uint64_t s = 4;
    for (int i = 0; i < n; i++) d[i] = i % 2 ? -3.0 : 1.0; /* p0 = b: p^T A p ~ -n */
    vrand(n, b, &s);
    diag_op D = {n, d};
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    sj_pcg_result r;
    assert_int_equal(sj_pcg_solve(&o, n, diag_apply, &D, NULL, NULL, b, x, &r, w),
                     SJ_PCG_INDEFINITE_A);
    assert_int_equal(r.iterations, 0);
    assert_true(isfinite(r.relres));
    /* negative definite A (-Laplacian) too, and behind an SPD preconditioner */
    double kappa;
    sj_csr *L = laplace2d(20, 0.1, &kappa);
    for (int k = 0; k < L->rowptr[L->n]; k++) L->val[k] = -L->val[k];
    int m = L->n;
    for (int i = 0; i < m; i++) d[i] = 0.25;
    diag_op Mj = {m, d};
    memset(x, 0, (size_t)n * sizeof *x);
    assert_int_equal(sj_pcg_solve(&o, m, sj_csr_apply, L, diag_apply, &Mj, b, x, &r, w),
                     SJ_PCG_INDEFINITE_A);
    sj_csr_free(&L);
    sj_pcg_work_free(&w);
    free(d); free(b); free(x);
}

static void test_indefinite_M(void **state)
{
    double kappa;
    sj_csr *A = laplace2d(20, 0.1, &kappa);
    int n = A->n;
    uint64_t s = 5;
    double *b = vec(n), *x = vec(n);
    vrand(n, b, &s);
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    sj_pcg_result r;
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, neg_identity, &n, b, x, &r, w),
                     SJ_PCG_INDEFINITE_M);
    assert_int_equal(r.applies_M, 1);
    sj_pcg_work_free(&w);
    free(b); free(x);
    sj_csr_free(&A);
}

static void test_maxit(void **state)
{
    double kappa;
    sj_csr *A = laplace2d(60, 0.01, &kappa);
    int n = A->n;
    uint64_t s = 6;
    double *b = vec(n), *x = vec(n);
    vrand(n, b, &s);
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    o.maxit = 5;
    sj_pcg_result r;
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b, x, &r, w), SJ_PCG_MAXIT);
    assert_int_equal(r.iterations, 5);
    assert_int_equal(r.applies_A, 7);
    assert_true(r.relres > o.tol && r.relres < 1.0);
    assert_true(fabs(r.relres - true_rel(A, b, x)) <= 1e-10 * r.relres);
    /* maxit = 0: only the initial residual */
    o.maxit = 0;
    memset(x, 0, (size_t)n * sizeof *x);
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b, x, &r, w), SJ_PCG_MAXIT);
    assert_int_equal(r.iterations, 0);
    sj_pcg_work_free(&w);
    free(b); free(x);
    sj_csr_free(&A);
}

typedef struct { sj_csr *A; int calls, bad_call; double glitch; uint64_t s; double noise; } wrap_op;
/* the CSR apply, with a NaN at call bad_call, or a one-off additive glitch at call bad_call, or
 * relative noise on every call: operators that are not exactly the matrix */
static void wrap_apply(void *ctx, const double *x, double *y)
{
    wrap_op *W = ctx;
    sj_csr_apply(W->A, x, y);
    W->calls++;
    if (W->calls == W->bad_call) {
        if (isnan(W->glitch)) y[0] = NAN;
        else
            for (int i = 0; i < W->A->n; i++) y[i] += W->glitch * rng_pm(&W->s);
    }
    if (W->noise > 0)
        for (int i = 0; i < W->A->n; i++) y[i] *= 1.0 + W->noise * rng_pm(&W->s);
}

static void test_nan(void **state)
{
    double kappa;
    sj_csr *A = laplace2d(20, 0.1, &kappa);
    int n = A->n;
    uint64_t s = 8;
    double *b = vec(n), *x = vec(n);
    vrand(n, b, &s);
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    sj_pcg_result r;
    b[17] = NAN; /* NaN in b */
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b, x, &r, w), SJ_PCG_NAN);
    assert_int_equal(r.applies_A, 0);
    b[17] = INFINITY;
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b, x, &r, w), SJ_PCG_NAN);
    b[17] = 0.5;
    x[3] = NAN; /* NaN in the warm start */
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b, x, &r, w), SJ_PCG_NAN);
    memset(x, 0, (size_t)n * sizeof *x);
    wrap_op W = {.A = A, .bad_call = 4, .glitch = NAN}; /* NaN from the operator mid-solve */
    assert_int_equal(sj_pcg_solve(&o, n, wrap_apply, &W, NULL, NULL, b, x, &r, w), SJ_PCG_NAN);
    assert_int_equal(r.iterations, 2);
    sj_pcg_work_free(&w);
    free(b); free(x);
    sj_csr_free(&A);
}

static void test_badarg(void **state)
{
    double kappa;
    sj_csr *A = laplace2d(10, 0.1, &kappa);
    int n = A->n;
    double *b = vec(n), *x = vec(n);
    b[0] = 1;
    sj_pcg_work *w = sj_pcg_work_alloc(n - 1); /* too short */
    sj_pcg_opts o = sj_pcg_defaults();
    sj_pcg_result r;
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b, x, &r, w), SJ_PCG_BADARG);
    sj_pcg_work_free(&w);
    w = sj_pcg_work_alloc(n);
    o.tol = 0;
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b, x, &r, w), SJ_PCG_BADARG);
    assert_string_equal(sj_pcg_reason_str(SJ_PCG_INDEFINITE_M), "indefinite_M");
    sj_pcg_work_free(&w);
    free(b); free(x);
    sj_csr_free(&A);
}

/* ---- residual history and the true-residual check ------------------------------------------ */

static void test_history(void **state)
{
    double kappa;
    sj_csr *A = laplace2d(40, 0.1, &kappa);
    int n = A->n;
    uint64_t s = 12;
    double *b = vec(n), *x = vec(n);
    vrand(n, b, &s);
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    double hist[400];
    o.hist = hist;
    o.hist_cap = 399;
    hist[399] = -1; /* sentinel */
    sj_pcg_result r;
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b, x, &r, w),
                     SJ_PCG_CONVERGED);
    assert_int_equal(r.hist_len, r.iterations + 1);
    assert_true(hist[0] == r.relres0);
    assert_true(hist[r.iterations] == r.relres); /* the last entry is the true check */
    assert_true(hist[r.iterations - 1] >= o.tol);
    /* a buffer shorter than the run is filled and not overrun */
    o.hist_cap = 5;
    hist[5] = -7;
    memset(x, 0, (size_t)n * sizeof *x);
    sj_pcg_solve(&o, n, sj_csr_apply, A, NULL, NULL, b, x, &r, w);
    assert_int_equal(r.hist_len, 5);
    assert_true(hist[5] == -7 && hist[399] == -1);
    for (int k = 1; k < 5; k++) assert_true(hist[k] > 0 && hist[k] < 2 * hist[0]);
    sj_pcg_work_free(&w);
    free(b); free(x);
    sj_csr_free(&A);
}

/* One corrupted apply early on makes the recurrence residual drift from b - A x: the
 * true-residual check must catch it, restart, and still return a truly converged x. */
static void test_true_residual_restart(void **state)
{
    double kappa;
    sj_csr *A = laplace2d(60, 0.1, &kappa);
    int n = A->n;
    uint64_t s = 13;
    double *xh = vec(n), *b = vec(n), *x = vec(n);
    vrand(n, xh, &s);
    sj_csr_apply(A, xh, b);
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    o.tol = 1e-10;
    wrap_op W = {.A = A, .bad_call = 3, .glitch = 1e-3, .s = 99};
    sj_pcg_result r;
    assert_int_equal(sj_pcg_solve(&o, n, wrap_apply, &W, NULL, NULL, b, x, &r, w),
                     SJ_PCG_CONVERGED);
    assert_true(r.restarts >= 1);
    assert_true(true_rel(A, b, x) < o.tol);
    assert_true(rel_diff(n, x, xh) <= kappa * o.tol);
    /* with restarts forbidden the same glitch is reported, not hidden */
    o.max_restarts = 0;
    W.calls = 0;
    memset(x, 0, (size_t)n * sizeof *x);
    assert_int_equal(sj_pcg_solve(&o, n, wrap_apply, &W, NULL, NULL, b, x, &r, w),
                     SJ_PCG_BREAKDOWN);
    assert_true(r.relres >= o.tol && r.relres_rec < o.tol);
    sj_pcg_work_free(&w);
    free(xh); free(b); free(x);
    sj_csr_free(&A);
}

/* An operator with 1e-7 relative noise cannot deliver 1e-10: BREAKDOWN after the restarts. */
static void test_noisy_operator_breakdown(void **state)
{
    double kappa;
    sj_csr *A = laplace2d(40, 0.1, &kappa);
    int n = A->n;
    uint64_t s = 14;
    double *b = vec(n), *x = vec(n);
    vrand(n, b, &s);
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    o.tol = 1e-10;
    o.max_restarts = 3;
    wrap_op W = {.A = A, .noise = 1e-7, .s = 5};
    sj_pcg_result r;
    sj_pcg_reason why = sj_pcg_solve(&o, n, wrap_apply, &W, NULL, NULL, b, x, &r, w);
    assert_int_equal(why, SJ_PCG_BREAKDOWN);
    assert_int_equal(r.restarts, 3);
    assert_true(r.relres > o.tol);
    sj_pcg_work_free(&w);
    free(b); free(x);
    sj_csr_free(&A);
}

/* ---- block-Jacobi --------------------------------------------------------------------------- */

static void check_bj_spd(int tail)
{
    uint64_t s = 21 + tail;
    double kappa;
    sj_csr *A = blocky(400, tail, &s, &kappa);
    bj_setup B = bj_make(A, tail);
    int n = A->n;
    assert_int_equal(B.P->n, n);
    double *x = vec(n), *y = vec(n), *Mx = vec(n), *My = vec(n);
    for (int t = 0; t < 50; t++) {
        vrand(n, x, &s);
        vrand(n, y, &s);
        sj_bjacobi3_apply(B.P, x, Mx);
        sj_bjacobi3_apply(B.P, y, My);
        assert_true(dot(n, x, Mx) > 0);                            /* z^T M z > 0 */
        double a = dot(n, x, My), c = dot(n, y, Mx);              /* x^T M y = y^T M x */
        assert_true(fabs(a - c) <= 1e-13 * sqrt(dot(n, x, Mx) * dot(n, y, My)));
    }
    /* M is the inverse of the block diagonal: M (D v) = v */
    vrand(n, x, &s);
    for (int k = 0; k < B.P->nb; k++)
        for (int a = 0; a < 3; a++) {
            double v = 0;
            for (int c = 0; c < 3; c++) v += B.blocks[9 * k + 3 * a + c] * x[3 * k + c];
            y[3 * k + a] = v;
        }
    if (tail) {
        double td;
        sj_csr_diag_blocks3(A, B.P->nb, B.blocks, &td, NULL);
        y[n - 1] = td * x[n - 1];
    }
    sj_bjacobi3_apply(B.P, y, Mx);
    assert_true(rel_diff(n, Mx, x) < 1e-11); /* block condition <= 100: rounding only */
    free(x); free(y); free(Mx); free(My);
    bj_free(&B);
    sj_csr_free(&A);
}
static void test_bjacobi_spd(void **state) { check_bj_spd(0); }
static void test_bjacobi_spd_tail(void **state) { check_bj_spd(1); }

static void check_bj_iterations(int tail)
{
    uint64_t s = 31 + tail;
    double kappa;
    sj_csr *A = blocky(3000, tail, &s, &kappa);
    bj_setup B = bj_make(A, tail);
    const double tol = 1e-10;
    sj_pcg_result none = solve_check(A, NULL, NULL, tol, kappa, 41);
    sj_pcg_result bj = solve_check(A, sj_bjacobi3_apply, B.P, tol, kappa, 41);
    /* fused into the update pass: the start and every iteration, the converging one too */
    assert_int_equal(bj.applies_M, bj.iterations + 1);
    assert_true(bj.iterations * 3 < none.iterations);
    /* the same preconditioner behind another callback runs the unfused loop */
    sj_pcg_result un = solve_check(A, bj_unfused, B.P, tol, kappa, 41);
    assert_int_equal(un.applies_M, un.iterations); /* none after the converging iteration */
    assert_true(abs(un.iterations - bj.iterations) <= 1);
    bj_free(&B);
    sj_csr_free(&A);
}

/* The fused update + block-Jacobi pass (sj_pcg_solve with M = sj_bjacobi3_apply) gives the
 * unfused loop's solution to rounding, in the same number of iterations, on 1 and 2 threads. */
static void check_fused_matches(int tail)
{
    uint64_t s = 71 + tail;
    double kappa;
    sj_csr *A = blocky(6000, tail, &s, &kappa); /* 3 n >= SJ_PCG_PAR_MIN: threaded loops */
    bj_setup B = bj_make(A, tail);
    int n = A->n;
    double *xh = vec(n), *b = vec(n), *xf = vec(n), *xu = vec(n);
    vrand(n, xh, &s);
    sj_csr_apply(A, xh, b);
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    o.tol = 1e-10;
    int save = omp_get_max_threads();
    for (int T = 1; T <= 2; T++) {
        omp_set_num_threads(T);
        sj_pcg_result rf, ru;
        memset(xf, 0, (size_t)n * sizeof(double));
        memset(xu, 0, (size_t)n * sizeof(double));
        assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, sj_bjacobi3_apply, B.P, b, xf, &rf, w),
                         SJ_PCG_CONVERGED);
        assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, bj_unfused, B.P, b, xu, &ru, w),
                         SJ_PCG_CONVERGED);
        assert_true(abs(rf.iterations - ru.iterations) <= 1);
        double d = rel_diff(n, xf, xu);
        print_message("  fused vs unfused (tail %d, %d threads): %d / %d iterations, rel diff %.2e\n",
                      tail, T, rf.iterations, ru.iterations, d);
        assert_true(d <= 1e-9);
    }
    omp_set_num_threads(save);
    sj_pcg_work_free(&w);
    free(xh); free(b); free(xf); free(xu);
    bj_free(&B);
    sj_csr_free(&A);
}
static void test_fused_matches_unfused(void **state) { check_fused_matches(0); }
static void test_fused_matches_unfused_tail(void **state) { check_fused_matches(1); }
static void test_bjacobi_fewer_iterations(void **state) { check_bj_iterations(0); }
static void test_bjacobi_fewer_iterations_tail(void **state) { check_bj_iterations(1); }

/* A failed build: SJ_ERR_NUMERIC, recorded where it was detected, with the kind in words. */
static void expect_bj_fail(sj_bjacobi3 *P, const double *blocks, double tail, const char *needle)
{
    sj_status st = SJ_STATUS_INIT;
    assert_int_equal(sj_bjacobi3_build(P, blocks, tail, &st), SJ_ERR_NUMERIC);
    assert_int_equal(st.code, SJ_ERR_NUMERIC);
    assert_non_null(strstr(st.file, "solver/pcg.c"));
    assert_true(st.line > 0);
    if (!strstr(st.msg, needle)) fail_msg("'%s' does not say '%s'", st.msg, needle);
}

static void test_bjacobi_failures(void **state)
{
    const int nb = 10;
    double blocks[9 * 10];
    for (int k = 0; k < nb; k++) {
        double B[9] = {4, 1, 0, 1, 3, 0.5, 0, 0.5, 2};
        memcpy(blocks + 9 * k, B, sizeof B);
    }
    sj_bjacobi3 *P = sj_bjacobi3_alloc(nb, 1);
    assert_int_equal(sj_bjacobi3_build(P, blocks, 1.0, NULL), SJ_OK);
    blocks[9 * 7 + 8] = -2.0; /* block 7: last pivot negative */
    blocks[9 * 9 + 0] = 0.0;  /* block 9: zero first pivot */
    expect_bj_fail(P, blocks, 1.0, "not positive");
    assert_int_equal(P->bad_block, 7);
    blocks[9 * 3 + 1] = 1.5; /* block 3: B01 != B10 */
    expect_bj_fail(P, blocks, 1.0, "not symmetric");
    assert_int_equal(P->bad_block, 3);
    blocks[9 * 3 + 1] = 1.0;
    blocks[9 * 7 + 8] = 2.0;
    blocks[9 * 9 + 0] = 4.0;
    assert_int_equal(sj_bjacobi3_build(P, blocks, 1.0, NULL), SJ_OK);
    blocks[9 * 2 + 4] = 0.25; /* B11 = B01^2 / B00: singular */
    expect_bj_fail(P, blocks, 1.0, "not positive");
    assert_int_equal(P->bad_block, 2);
    blocks[9 * 2 + 4] = 3.0;
    expect_bj_fail(P, blocks, 0.0, "not positive"); /* the tail */
    assert_int_equal(P->bad_block, nb);
    expect_bj_fail(P, blocks, NAN, "not positive");
    blocks[5] = NAN;
    expect_bj_fail(P, blocks, 1.0, "not positive");
    assert_int_equal(P->bad_block, 0);
    sj_bjacobi3_free(&P);
    assert_null(P);
    /* inverse of one block against the hand-computed adjugate */
    double B[9] = {4, 1, 0, 1, 3, 0.5, 0, 0.5, 2}, r[3] = {1, 2, 3}, z[3];
    P = sj_bjacobi3_alloc(1, 0);
    assert_int_equal(sj_bjacobi3_build(P, B, 0, NULL), SJ_OK);
    sj_bjacobi3_apply(P, r, z);
    /* det = 4 (6 - 0.25) - 1 (2 - 0) = 21; B^-1 r = adj(B) r / det */
    double adj[9] = {5.75, -2, 0.5, -2, 8, -2, 0.5, -2, 11};
    for (int a = 0; a < 3; a++)
        assert_true(fabs(z[a] - (adj[3 * a] * r[0] + adj[3 * a + 1] * r[1] + adj[3 * a + 2] * r[2]) /
                                    21.0) < 1e-15);
    sj_bjacobi3_free(&P);
}

/* ---- threads -------------------------------------------------------------------------------- */

static void test_threads_1_vs_2(void **state)
{
    uint64_t s = 51;
    double kappa;
    sj_csr *A = blocky(10000, 1, &s, &kappa); /* n = 30 001 >= SJ_PCG_PAR_MIN */
    bj_setup B = bj_make(A, 1);
    int n = A->n;
    double *xh = vec(n), *b = vec(n), *x1 = vec(n), *x2 = vec(n), *x3 = vec(n);
    vrand(n, xh, &s);
    sj_csr_apply(A, xh, b);
    sj_pcg_work *w = sj_pcg_work_alloc(n);
    sj_pcg_opts o = sj_pcg_defaults();
    o.tol = 1e-12;
    sj_pcg_result r1, r2, r3;
    int saved = omp_get_max_threads();
    omp_set_num_threads(1);
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, sj_bjacobi3_apply, B.P, b, x1, &r1, w),
                     SJ_PCG_CONVERGED);
    omp_set_num_threads(2);
    assert_int_equal(omp_get_max_threads(), 2);
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, sj_bjacobi3_apply, B.P, b, x2, &r2, w),
                     SJ_PCG_CONVERGED);
    assert_int_equal(sj_pcg_solve(&o, n, sj_csr_apply, A, sj_bjacobi3_apply, B.P, b, x3, &r3, w),
                     SJ_PCG_CONVERGED);
    omp_set_num_threads(saved);
    double d = 0, xm = 0;
    for (int i = 0; i < n; i++) {
        d = fmax(d, fabs(x1[i] - x2[i]));
        xm = fmax(xm, fabs(x1[i]));
    }
    assert_true(d <= 1e-12 * xm);
    /* fixed thread count: bitwise reproducible */
    assert_int_equal(r2.iterations, r3.iterations);
    assert_memory_equal(x2, x3, (size_t)n * sizeof *x2);
    sj_pcg_work_free(&w);
    free(xh); free(b); free(x1); free(x2); free(x3);
    bj_free(&B);
    sj_csr_free(&A);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_csr_symmetric),
        cmocka_unit_test(test_laplace_recovers_xhat),
        cmocka_unit_test(test_banded_recovers_xhat),
        cmocka_unit_test(test_warm_start_fewer_iterations),
        cmocka_unit_test(test_zero_rhs),
        cmocka_unit_test(test_indefinite_A),
        cmocka_unit_test(test_indefinite_M),
        cmocka_unit_test(test_maxit),
        cmocka_unit_test(test_nan),
        cmocka_unit_test(test_badarg),
        cmocka_unit_test(test_history),
        cmocka_unit_test(test_true_residual_restart),
        cmocka_unit_test(test_noisy_operator_breakdown),
        cmocka_unit_test(test_bjacobi_spd),
        cmocka_unit_test(test_bjacobi_spd_tail),
        cmocka_unit_test(test_bjacobi_fewer_iterations),
        cmocka_unit_test(test_bjacobi_fewer_iterations_tail),
        cmocka_unit_test(test_fused_matches_unfused),
        cmocka_unit_test(test_fused_matches_unfused_tail),
        cmocka_unit_test(test_bjacobi_failures),
        cmocka_unit_test(test_threads_1_vs_2),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
