/* bench_kernels -- ns per pair of the pair kernels, against the bandwidth of the same run.
 *
 *   usage: bench_kernels [--quick] [--n N1,N2,..] [--reps R] [--json PATH]
 *
 *   sheared LE frictional state, N = 2000 (sj_sim_init + prep steps, bench_common.h)
 *      -> exact periodic tilings to N = 20 000, 200 000 (quick: 2000, 200 000)
 *      -> per N, SoA arrays of the lubrication pairs (h < h_cut) and of all listed pairs
 *   kernels (one call = every pair once; threads: one, the kernels are pure functions):
 *      lub_coef_ref      sj_lub_coef_ref(ai, aj, h, delta)         -> 7 coefficients per pair
 *      lub_coef_class    sj_lub_coef_from_class(class[c], h, delta) -> 7 coefficients per pair
 *      lub_apply_ref     y += M_q (x_i, x_j) with stored coefficients (sj_lub_pair_apply_ref)
 *      lub_apply_lean    coefficients recomputed from (class, h) then applied: the matrix-free
 *                        pattern of the lean operator (docs/numerics.md), on the _ref kernels
 *      contact_ref       sj_contact_spring_ref on every listed pair, forces summed per particle
 *   Each kernel is validated before it is timed (VALID / INVALID), against an independent coding:
 *      coefficients: class path vs direct path (rel. 1e-12); apply: vs the explicit 6x6 blocks of
 *      sj_lub_pair_matrix_ref (rel. 1e-12); lean vs stored (1e-12); contact: Newton's third law,
 *      f.n = kn h and the friction cone re-derived here (1e-12).
 *   Byte model (bytes that must cross the memory interface per call; particle vectors counted
 *   once per particle, i.e. perfect reuse):
 *      lub_coef_ref    per pair: i, j 8 + ai, aj 16 + h 8 + 7 coefficients written 56 = 88 B
 *      lub_coef_class  per pair: class 1 + h 8 + 56 written                          = 65 B
 *      lub_apply_ref   per pair: i, j 8 + 7 coefficients 56 + nx, ny 16 = 80 B;
 *                      per particle: x read 24 + y read and written 48             = 72 B
 *      lub_apply_lean  per pair: i, j 8 + class 1 + h 8 + nx, ny 16 = 33 B; + 72 B/particle
 *      contact_ref     per pair: i, j 8 + ai, aj 16 + h, nx, ny 24 + xi r/w 16 + state 1 = 65 B;
 *                      per particle: force read and written 48 B
 *   GB/s = bytes / median time; bw_frac = GB/s / triad GB/s measured (harness/probe.h) on a
 *   working set of the same size, one thread. GFLOP/s only for the apply (38 flops per pair:
 *   the multiplies and adds of sj_lub_pair_apply_ref including the accumulation; the
 *   coefficient kernels are log/division-bound and get no flop model).
 *      op_pairs_ref / op_pairs_avx2 / op_pairs_avx2_pf   the matrix-free operator's pair kernel
 *                        and its SIMD twin (without / with the software prefetch), from the
 *                        kernels/dispatch.h table, on the lean stream (i, j, n, 1/g,
 *                        log(1/g), class): 41 B per pair + 72 B per particle, 45 flops;
 *                        validated against lub_apply_ref (ref) and against the ref (avx2).
 *                        n/a until solver/operator.h and kernels/dispatch.h are in the build.
 *      pairs_gap_ref / _avx2      the per-step lubrication gap functions (kernels/pairs.h):
 *                        1/g and log(1/g) of every lubrication pair; 24 B per pair; validated
 *                        against the definition (1e-15)
 *      pairs_spring_ref / _avx2   the batch contact springs (kernels/pairs.h) on every listed
 *                        pair; 97 B per pair; validated pair by pair against
 *                        sj_contact_spring_ref (states equal, forces to 1e-13 of the largest)
 */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench_common.h"
#include "harness/probe.h"
#include "harness/report.h"
#include "harness/stats.h"
#include "kernels/contact.h"
#include "kernels/lubrication.h"

/* The operator's pair kernels and their SIMD twins (kernels/dispatch.h) are benchmarked once
 * the matrix-free operator has landed (solver/operator.h next to kernels/dispatch.h): before
 * that the table's kernels are not in the library and the rows print n/a. */
#if defined(__has_include)
#if __has_include("kernels/dispatch.h") && __has_include("solver/operator.h")
#define BENCH_HAVE_OPK 1
#include "kernels/dispatch.h"
#endif
#endif
#ifndef BENCH_HAVE_OPK
#define BENCH_HAVE_OPK 0
#endif

typedef struct kdata {
    int n;          /* particles */
    int nl;         /* lubrication pairs */
    int nc;         /* listed pairs (contact kernel) */
    double delta;
    const double *a;
    /* lubrication pairs */
    int *li, *lj;
    uint8_t *cls;
    double *h, *nx, *ny;
    double *c[7];   /* xa, ya, b1, b2, c1, c2, c12 */
    sj_lub_class k[4];
    double *x, *y;  /* 3 n */
    /* listed pairs */
    int *ci, *cj;
    double *ch, *cnx, *cny, *cxi;
    uint8_t *cst;
    double *fs;     /* 3 n */
    sj_contact_params cp;
    double h_cut;
#if BENCH_HAVE_OPK
    /* the batch kernels of kernels/pairs.h (dispatch table t): outputs */
    const sj_kernels *t;
    double *gig, *gL;                /* nl: 1/g, log(1/g) */
    double *sxi, *sfi, *stj;         /* nc: spring stretch (in place), 3 nc forces, nc torques */
    uint8_t *sst;
#endif
} kdata;

static void store_coef(kdata *d, int q, const sj_lub_coef *c)
{
    d->c[0][q] = c->xa; d->c[1][q] = c->ya; d->c[2][q] = c->b1; d->c[3][q] = c->b2;
    d->c[4][q] = c->c1; d->c[5][q] = c->c2; d->c[6][q] = c->c12;
}

static sj_lub_coef load_coef(const kdata *d, int q)
{
    sj_lub_coef c = {d->c[0][q], d->c[1][q], d->c[2][q], d->c[3][q], d->c[4][q], d->c[5][q],
                     d->c[6][q]};
    return c;
}

/* ---- the timed kernels (each: all pairs once) ---- */

static void k_coef_ref(void *ctx)
{
    kdata *d = ctx;
    for (int q = 0; q < d->nl; q++) {
        sj_lub_coef c;
        sj_lub_coef_ref(d->a[d->li[q]], d->a[d->lj[q]], d->h[q], d->delta, &c);
        store_coef(d, q, &c);
    }
}

static void k_coef_class(void *ctx)
{
    kdata *d = ctx;
    for (int q = 0; q < d->nl; q++) {
        sj_lub_coef c;
        sj_lub_coef_from_class(&d->k[d->cls[q]], d->h[q], d->delta, &c);
        store_coef(d, q, &c);
    }
}

static void k_apply_ref(void *ctx)
{
    kdata *d = ctx;
    for (int q = 0; q < d->nl; q++) {
        int i = d->li[q], j = d->lj[q];
        sj_lub_coef c = load_coef(d, q);
        sj_lub_pair_apply_ref(&c, d->nx[q], d->ny[q], d->x + 3 * i, d->x + 3 * j,
                              d->y + 3 * i, d->y + 3 * j);
    }
}

static void k_apply_lean(void *ctx)
{
    kdata *d = ctx;
    for (int q = 0; q < d->nl; q++) {
        int i = d->li[q], j = d->lj[q];
        sj_lub_coef c;
        sj_lub_coef_from_class(&d->k[d->cls[q]], d->h[q], d->delta, &c);
        sj_lub_pair_apply_ref(&c, d->nx[q], d->ny[q], d->x + 3 * i, d->x + 3 * j,
                              d->y + 3 * i, d->y + 3 * j);
    }
}

static void k_contact(void *ctx)
{
    kdata *d = ctx;
    for (int q = 0; q < d->nc; q++) {
        int i = d->ci[q], j = d->cj[q];
        double fi[3], fj[3];
        int st = sj_contact_spring_ref(&d->cp, d->a[i], d->a[j], d->ch[q], d->cnx[q], d->cny[q],
                                       &d->cxi[q], fi, fj);
        d->cst[q] = (uint8_t)st;
        if (st == SJ_CT_NONE) continue;
        for (int c = 0; c < 3; c++) { d->fs[3 * i + c] += fi[c]; d->fs[3 * j + c] += fj[c]; }
    }
}

#if BENCH_HAVE_OPK
/* The per-step batch kernels (kernels/pairs.h) of the table d->t: the gap functions of every
 * lubrication pair, and the springs of every listed pair (xi projected in place: after the first
 * call every call does the same work). */
static void k_pairs_gap(void *ctx)
{
    kdata *d = ctx;
    d->t->pairs_gap(d->nl, d->h, d->delta, d->h_cut, d->gig, d->gL);
}

static void k_pairs_spring(void *ctx)
{
    kdata *d = ctx;
    d->t->pairs_spring(d->nc, d->ci, d->cj, d->a, d->ch, d->cnx, d->cny, d->sxi, &d->cp, d->sst,
                       d->sfi, d->stj);
}

/* The lean pair stream of kernels/dispatch.h built from the same pairs: gap functions
 * precomputed (as the operator does once per step), prefactors in the class table. */
typedef struct opdata {
    sj_opk k;
    const sj_kernels *t;
    int np, n;
    const double *x;
    double *y;
    double *ginv, *L, *ktab;
} opdata;

static void k_op_pairs(void *ctx)
{
    opdata *o = ctx;
    o->t->op_pairs(&o->k, 0, o->np, o->n, o->x, o->y);
}
#endif

/* ---- data from a tiled state ---- */

static void *xmalloc(size_t n) { return aligned_alloc(64, (n + 63) & ~(size_t)63); }

static int kdata_from_sim(kdata *d, const sj_sim *s)
{
    memset(d, 0, sizeof *d);
    const sj_particles *p = &s->p;
    const sj_pairs *pl = &s->pl;
    d->n = p->n;
    d->a = p->a;
    d->delta = s->prm.delta;
    d->cp = s->cp;
    /* size classes: the distinct radii (two for the bidisperse mixture) */
    double rad[2] = {p->a[0], p->a[0]};
    int nrad = 1;
    for (int k = 0; k < p->n; k++)
        if (p->a[k] != rad[0]) {
            if (nrad == 1) { rad[1] = p->a[k]; nrad = 2; }
            else if (p->a[k] != rad[1]) return -2; /* more than two radii */
        }
    for (int u = 0; u < 2; u++)
        for (int v = 0; v < 2; v++) sj_lub_class_ref(rad[u], rad[v], &d->k[2 * u + v]);
    int nl = 0;
    for (int q = 0; q < pl->np; q++) nl += pl->h[q] < s->prm.h_cut;
    d->nl = nl;
    d->nc = pl->np;
    size_t L = (size_t)(nl ? nl : 1), C = (size_t)(pl->np ? pl->np : 1), N3 = 3 * (size_t)p->n;
    d->li = xmalloc(L * sizeof(int)); d->lj = xmalloc(L * sizeof(int)); d->cls = xmalloc(L);
    d->h = xmalloc(L * 8); d->nx = xmalloc(L * 8); d->ny = xmalloc(L * 8);
    for (int m = 0; m < 7; m++) d->c[m] = xmalloc(L * 8);
    d->x = xmalloc(N3 * 8); d->y = xmalloc(N3 * 8); d->fs = xmalloc(N3 * 8);
    d->ci = xmalloc(C * sizeof(int)); d->cj = xmalloc(C * sizeof(int)); d->cst = xmalloc(C);
    d->ch = xmalloc(C * 8); d->cnx = xmalloc(C * 8); d->cny = xmalloc(C * 8); d->cxi = xmalloc(C * 8);
    if (!d->li || !d->lj || !d->cls || !d->h || !d->nx || !d->ny || !d->c[6] || !d->x ||
        !d->y || !d->fs || !d->ci || !d->cj || !d->cst || !d->ch || !d->cnx || !d->cny || !d->cxi)
        return -1;
    for (int m = 0; m < 6; m++) if (!d->c[m]) return -1;
    d->h_cut = s->prm.h_cut;
#if BENCH_HAVE_OPK
    d->gig = xmalloc(L * 8); d->gL = xmalloc(L * 8);
    d->sxi = xmalloc(C * 8); d->sfi = xmalloc(3 * C * 8); d->stj = xmalloc(C * 8);
    d->sst = xmalloc(C);
    if (!d->gig || !d->gL || !d->sxi || !d->sfi || !d->stj || !d->sst) return -1;
#endif
    int m = 0;
    for (int q = 0; q < pl->np; q++) {
        int i = pl->i[q], j = pl->j[q];
        d->ci[q] = i; d->cj[q] = j;
        d->ch[q] = pl->h[q]; d->cnx[q] = pl->nx[q]; d->cny[q] = pl->ny[q]; d->cxi[q] = pl->xi[q];
        if (pl->h[q] >= s->prm.h_cut) continue;
        d->li[m] = i; d->lj[m] = j;
        d->cls[m] = (uint8_t)(2 * (p->a[i] != rad[0]) + (p->a[j] != rad[0]));
        d->h[m] = pl->h[q]; d->nx[m] = pl->nx[q]; d->ny[m] = pl->ny[q];
        m++;
    }
    uint64_t st[4];
    sj_rng_seed(st, 12345);
    for (size_t k = 0; k < N3; k++) d->x[k] = 2.0 * sj_rng_uniform(st) - 1.0;
    memset(d->y, 0, N3 * 8);
    memset(d->fs, 0, N3 * 8);
    return 0;
}

static void kdata_free(kdata *d)
{
    free(d->li); free(d->lj); free(d->cls); free(d->h); free(d->nx); free(d->ny);
    for (int m = 0; m < 7; m++) free(d->c[m]);
    free(d->x); free(d->y); free(d->fs);
    free(d->ci); free(d->cj); free(d->cst); free(d->ch); free(d->cnx); free(d->cny); free(d->cxi);
#if BENCH_HAVE_OPK
    free(d->gig); free(d->gL); free(d->sxi); free(d->sfi); free(d->stj); free(d->sst);
#endif
    memset(d, 0, sizeof *d);
}

/* ---- validation (before timing) ---- */

/* class path vs direct path, every pair and coefficient */
static double check_coef(kdata *d)
{
    double err = 0.0;
    for (int q = 0; q < d->nl; q++) {
        sj_lub_coef a, b;
        sj_lub_coef_ref(d->a[d->li[q]], d->a[d->lj[q]], d->h[q], d->delta, &a);
        sj_lub_coef_from_class(&d->k[d->cls[q]], d->h[q], d->delta, &b);
        const double *pa = &a.xa, *pb = &b.xa;
        for (int m = 0; m < 7; m++) {
            double sc = fabs(pa[m]) > 1e-300 ? fabs(pa[m]) : 1.0;
            double e = fabs(pa[m] - pb[m]) / sc;
            err = e > err ? e : err;
        }
    }
    return err;
}

/* y from the apply kernel (yk) against the explicit 6x6 blocks */
static double check_apply(kdata *d, const double *yk)
{
    size_t N3 = 3 * (size_t)d->n;
    double *ym = calloc(N3, sizeof(double));
    if (!ym) return NAN;
    for (int q = 0; q < d->nl; q++) {
        int i = d->li[q], j = d->lj[q];
        sj_lub_coef c = load_coef(d, q);
        double M[36], v[6] = {d->x[3 * i], d->x[3 * i + 1], d->x[3 * i + 2], d->x[3 * j],
                              d->x[3 * j + 1], d->x[3 * j + 2]};
        sj_lub_pair_matrix_ref(&c, d->nx[q], d->ny[q], M);
        for (int r = 0; r < 6; r++) {
            double acc = 0.0;
            for (int cc = 0; cc < 6; cc++) acc += M[r * 6 + cc] * v[cc];
            ym[(r < 3 ? 3 * i : 3 * j) + r % 3] += acc;
        }
    }
    double e = bench_rel_maxdiff(yk, ym, (long)N3);
    free(ym);
    return e;
}

/* contact forces: the sum of all spring forces vanishes (third law) and every contact's force
 * satisfies f.n = kn h and |f.t| <= mu_p max(|kn h| - f_rep, 0) (re-derived here) */
static double check_contact(kdata *d)
{
    double sum[3] = {0, 0, 0}, err = 0.0, fmax_ = 0.0;
    for (int q = 0; q < d->nc; q++) {
        int i = d->ci[q], j = d->cj[q];
        double xi = d->cxi[q], fi[3], fj[3];
        int st = sj_contact_spring_ref(&d->cp, d->a[i], d->a[j], d->ch[q], d->cnx[q], d->cny[q],
                                       &xi, fi, fj);
        if (st == SJ_CT_NONE) continue;
        for (int c = 0; c < 2; c++) sum[c] += fi[c] + fj[c];
        double fn = fi[0] * d->cnx[q] + fi[1] * d->cny[q];
        double ft = -fi[0] * d->cny[q] + fi[1] * d->cnx[q];
        double fkn = d->cp.kn * d->ch[q];
        double bound = d->cp.mu_p * fmax(fabs(fkn) - d->cp.f_rep, 0.0);
        double sc = fabs(fkn) + d->cp.f_rep;
        fmax_ = fmax(fmax_, fabs(fkn));
        err = fmax(err, fabs(fn - fkn) / sc);
        err = fmax(err, fmax(fabs(ft) - bound, 0.0) / sc);
        err = fmax(err, fabs(fi[2] - d->a[i] * ft) / sc); /* torque a_i kt xi (contact.h) */
    }
    double third = (fabs(sum[0]) + fabs(sum[1])) / (fmax_ > 0 ? fmax_ : 1.0) / (d->nc + 1.0);
    return fmax(err, third);
}

#if BENCH_HAVE_OPK
/* Gap functions of table d->t against the definition 1/g, log(1/g), g = max(h, 0) + delta
 * (h < h_cut for these pairs); the result stays in d->gig, d->gL. */
static double check_gap(kdata *d)
{
    k_pairs_gap(d);
    double err = 0.0;
    for (int q = 0; q < d->nl; q++) {
        double g = fmax(d->h[q], 0.0) + d->delta, ig = 1.0 / g, L = log(ig);
        err = fmax(err, fabs(d->gig[q] - ig) / ig);
        err = fmax(err, fabs(d->gL[q] - L) / fmax(fabs(L), 1.0));
    }
    return err;
}

/* Springs of table d->t against sj_contact_spring_ref pair by pair (states equal, forces,
 * torques and stretch to rounding), from the same stretch. */
static double check_spring(kdata *d)
{
    memcpy(d->sxi, d->cxi, (size_t)d->nc * 8);
    k_pairs_spring(d);
    double err = 0.0, sc = d->cp.f_rep;
    for (int q = 0; q < d->nc; q++) sc = fmax(sc, fabs(d->cp.kn * d->ch[q]));
    for (int q = 0; q < d->nc; q++) {
        int i = d->ci[q], j = d->cj[q];
        double xi = d->cxi[q], fi[3], fj[3];
        int st = sj_contact_spring_ref(&d->cp, d->a[i], d->a[j], d->ch[q], d->cnx[q], d->cny[q],
                                       &xi, fi, fj);
        if (st != d->sst[q]) return INFINITY;
        for (int c = 0; c < 3; c++) err = fmax(err, fabs(d->sfi[3 * q + c] - fi[c]) / sc);
        err = fmax(err, fabs(d->stj[q] - fj[2]) / sc);
        err = fmax(err, fabs(d->sxi[q] - xi) * d->cp.kt / sc);
    }
    return err;
}

static int opdata_build(opdata *o, const kdata *d)
{
    memset(o, 0, sizeof *o);
    size_t L = (size_t)(d->nl ? d->nl : 1);
    o->ginv = aligned_alloc(64, ((L * 8) + 63) & ~(size_t)63);
    o->L = aligned_alloc(64, ((L * 8) + 63) & ~(size_t)63);
    o->ktab = aligned_alloc(64, SJ_OPK_NCOEF * SJ_OPK_MAX_CLASS * sizeof(double));
    o->y = aligned_alloc(64, ((24 * (size_t)d->n) + 63) & ~(size_t)63);
    if (!o->ginv || !o->L || !o->ktab || !o->y) return -1;
    for (int q = 0; q < d->nl; q++) {
        double g = fmax(d->h[q], 0.0) + d->delta; /* kernels/lubrication.h */
        o->ginv[q] = 1.0 / g;
        o->L[q] = log(1.0 / g);
    }
    memset(o->ktab, 0, SJ_OPK_NCOEF * SJ_OPK_MAX_CLASS * sizeof(double));
    for (int c = 0; c < 4; c++) {
        const double *f = &d->k[c].xa; /* xa, ya, b1, b2, c1, c2, c12: the SJ_OPK_* rows */
        for (int m = 0; m < SJ_OPK_NCOEF; m++) o->ktab[m * SJ_OPK_MAX_CLASS + c] = f[m];
    }
    o->k = (sj_opk){.i = d->li, .j = d->lj, .nx = d->nx, .ny = d->ny, .ginv = o->ginv,
                    .L = o->L, .cls = d->cls, .ktab = o->ktab, .n_cls = 4};
    o->np = d->nl;
    o->n = d->n;
    o->x = d->x;
    return 0;
}

static void opdata_free(opdata *o)
{
    free(o->ginv); free(o->L); free(o->ktab); free(o->y);
    memset(o, 0, sizeof *o);
}
#endif

/* ---- one benchmark row ---- */

typedef struct krow {
    const char *name;
    sj_bench_fn fn;
    double bytes_pair, bytes_particle, flops_pair;
    double err;   /* validation error, NaN: not validated */
    double tol;
} krow;

/* Time k->fn(ctx) (npairs pairs, nparticles particles) and add its row. */
static void run_row(sj_report *rep, void *ctx, int nparticles, const krow *k, int npairs,
                    int reps, int N)
{
    char label[64];
    snprintf(label, sizeof label, "%s N=%d", k->name, N);
    double bytes = k->bytes_pair * npairs + k->bytes_particle * nparticles;
    int valid = isfinite(k->err) && k->err <= k->tol;
    sj_repeat_opts o = sj_repeat_defaults();
    o.reps = reps;
    o.min_batch_s = 5e-3;
    sj_stats t, bw;
    if (sj_repeat(k->fn, ctx, &o, NULL, NULL, &t, NULL)) t.median = NAN;
    size_t ws = bytes < 192 ? 192 : (size_t)bytes;
    if (sj_probe_triad(ws, 1, reps, &bw, NULL)) bw.median = NAN;
    double gbs = bytes / t.median * 1e-9;
    double vals[9] = {N, npairs, t.median * 1e9 / npairs, k->bytes_pair, gbs, bw.median,
                      gbs / bw.median,
                      k->flops_pair > 0 ? k->flops_pair * npairs / t.median * 1e-9 : NAN, k->err};
    sj_report_row(rep, label, vals, valid ? "VALID" : "INVALID", NULL);
}

static void na_row(sj_report *rep, const char *name, int N, int npairs)
{
    char label[64];
    snprintf(label, sizeof label, "%s N=%d", name, N);
    double vals[9] = {N, npairs, NAN, NAN, NAN, NAN, NAN, NAN, NAN};
    sj_report_row(rep, label, vals, "n/a", NULL);
}

int main(int argc, char **argv)
{
    int quick = 0, reps = 0, ns[8], nn = 0;
    const char *json = NULL;
    for (int k = 1; k < argc; k++) {
        if (!strcmp(argv[k], "--quick")) quick = 1;
        else if (!strcmp(argv[k], "--full")) quick = 0;
        else if (!strcmp(argv[k], "--reps") && k + 1 < argc) reps = atoi(argv[++k]);
        else if (!strcmp(argv[k], "--n") && k + 1 < argc) nn = bench_parse_list(argv[++k], ns, 8);
        else if (!strcmp(argv[k], "--json") && k + 1 < argc) json = argv[++k];
        else {
            fprintf(stderr, "usage: %s [--quick|--full] [--n N1,N2,..] [--reps R] [--json PATH]\n",
                    argv[0]);
            return 2;
        }
    }
    if (!nn) {
        if (quick) { ns[0] = 2000; ns[1] = 200000; nn = 2; }
        else { ns[0] = 2000; ns[1] = 20000; ns[2] = 200000; nn = 3; }
    }
    if (reps <= 0) reps = quick ? 5 : 7;
    if (!json) json = bench_json_path();
    omp_set_num_threads(1);
    bench_banner(stdout, "bench_kernels", reps);

    const int n0 = 2000;
    sj_params prm;
    bench_case_params(&prm, "lees_edwards", "frictional", n0);
    sj_sim base;
    sj_status st = SJ_STATUS_INIT;
    double t0 = sj_wtime();
    int rc = bench_prepare(&base, &prm, quick ? 60 : 200, NULL, &st);
    if (rc) {
        fprintf(stderr, "bench_kernels: preparing the state failed: %s\n", st.msg);
        return 1;
    }
    printf("# state: Lees-Edwards frictional N=%d phi=%.3f strain %.4f after %lld steps "
           "(%.1f s); larger N are periodic tilings\n",
           n0, sj_sim_phi(&base), base.strain, base.step, sj_wtime() - t0);
    sj_stats fma;
    sj_probe_isa isa;
    if (sj_probe_fma(SJ_PROBE_AUTO, 3, &fma, &isa, NULL) == 0)
        printf("# FMA peak one core (%s): %.1f GFLOP/s\n", isa == SJ_PROBE_AVX2 ? "avx2" : "ref",
               fma.median);

    const char *cols[9] = {"N", "pairs", "ns_pair", "B_pair", "GB_s", "triad_GB_s", "bw_frac",
                           "GFLOP_s", "valid_err"};
    sj_report *rep = sj_report_new("kernels", 9, cols);
    if (!rep) return 1;
    int ok = 1;
    for (int u = 0; u < nn; u++) {
        int T = ns[u] / n0, mx, my;
        if (T < 1 || T * n0 != ns[u]) {
            fprintf(stderr, "bench_kernels: N = %d is not a multiple of %d, skipped\n", ns[u], n0);
            continue;
        }
        bench_tiling_of(T, 0, &mx, &my);
        sj_sim big, *s = &base;
        if (T > 1) {
            if ((rc = bench_tile(&base, mx, my, &big, &st))) {
                fprintf(stderr, "bench_kernels: %s\n", st.msg);
                return 1;
            }
            sj_sim_geometry(&big);
            s = &big;
        }
        kdata d;
        if ((rc = kdata_from_sim(&d, s))) {
            fprintf(stderr, "bench_kernels: %s\n", rc == -2 ? "more than two radii" : "no memory");
            return 1;
        }
        size_t N3 = 3 * (size_t)d.n;
        /* validation first */
        k_coef_ref(&d);
        double e_coef = check_coef(&d);
        memset(d.y, 0, N3 * 8);
        k_apply_ref(&d);
        double e_apply = check_apply(&d, d.y);
        double *ystore = malloc(N3 * 8);
        if (!ystore) return 1;
        memcpy(ystore, d.y, N3 * 8);
        memset(d.y, 0, N3 * 8);
        k_apply_lean(&d);
        double e_lean = bench_rel_maxdiff(d.y, ystore, (long)N3);
        free(ystore);
        double e_contact = check_contact(&d);
        krow rows[5] = {
            {"lub_coef_ref", k_coef_ref, 88, 0, 0, e_coef, 1e-12},
            {"lub_coef_class", k_coef_class, 65, 0, 0, e_coef, 1e-12},
            {"lub_apply_ref", k_apply_ref, 80, 72, 38, e_apply, 1e-12},
            {"lub_apply_lean", k_apply_lean, 33, 72, 38, fmax(e_lean, e_apply), 1e-12},
            {"contact_ref", k_contact, 65, 48, 0, e_contact, 1e-12},
        };
        for (int r = 0; r < 5; r++) {
            int np = r == 4 ? d.nc : d.nl;
            run_row(rep, &d, d.n, &rows[r], np, reps, ns[u]);
            ok &= isfinite(rows[r].err) && rows[r].err <= rows[r].tol;
        }
#if BENCH_HAVE_OPK
        /* the per-step batch kernels, _ref and AVX2 twin (kernels/pairs.h); byte models:
         * gap h 8 + 1/g, log(1/g) written 16 = 24 B per pair; spring i, j 8 + ai, aj 16 +
         * h, nx, ny 24 + xi r/w 16 + state 1 + fi 24 + tj 8 = 97 B per pair */
        {
            const sj_kernels *tabs[2] = {sj_dispatch_ref(), sj_dispatch_avx2()};
            const char *gname[2] = {"pairs_gap_ref", "pairs_gap_avx2"};
            const char *sname[2] = {"pairs_spring_ref", "pairs_spring_avx2"};
            for (int v = 0; v < 2; v++) {
                if (!tabs[v]) {
                    na_row(rep, gname[v], ns[u], d.nl);
                    na_row(rep, sname[v], ns[u], d.nc);
                    continue;
                }
                d.t = tabs[v];
                krow kg = {gname[v], k_pairs_gap, 24, 0, 0, check_gap(&d), 1e-15};
                run_row(rep, &d, d.n, &kg, d.nl, reps, ns[u]);
                krow ks = {sname[v], k_pairs_spring, 97, 0, 0, check_spring(&d), 1e-13};
                run_row(rep, &d, d.n, &ks, d.nc, reps, ns[u]);
                ok &= kg.err <= kg.tol && ks.err <= ks.tol;
            }
        }
#else
        na_row(rep, "pairs_gap_ref", ns[u], d.nl);
        na_row(rep, "pairs_gap_avx2", ns[u], d.nl);
        na_row(rep, "pairs_spring_ref", ns[u], d.nc);
        na_row(rep, "pairs_spring_avx2", ns[u], d.nc);
#endif
        /* the operator's pair kernel, _ref and SIMD twin from the dispatch table; n/a (never
         * a number that was not measured) until they exist */
#if BENCH_HAVE_OPK
        {
            opdata o;
            if (opdata_build(&o, &d)) return 1;
            size_t N3b = N3 * sizeof(double);
            /* the SIMD twin without and with the software prefetch of the scattered rows
             * (solver/operator.h SJ_OP_PREFETCH_MIN picks between them by N) */
            const sj_kernels *tabs[3] = {sj_dispatch_ref(), sj_dispatch_avx2(), sj_dispatch_avx2()};
            const char *names[3] = {"op_pairs_ref", "op_pairs_avx2", "op_pairs_avx2_pf"};
            double *yref = malloc(N3b);
            if (!yref) return 1;
            for (int v = 0; v < 3; v++) {
                if (!tabs[v]) { na_row(rep, names[v], ns[u], d.nl); continue; }
                o.t = tabs[v];
                o.k.prefetch = v == 2;
                memset(o.y, 0, N3b);
                k_op_pairs(&o);
                /* ref against the stored-coefficient apply above; the twin against the ref */
                double e;
                if (v == 0) {
                    memset(d.y, 0, N3 * 8);
                    k_apply_ref(&d);
                    e = bench_rel_maxdiff(o.y, d.y, (long)N3);
                    memcpy(yref, o.y, N3b);
                } else {
                    e = bench_rel_maxdiff(o.y, yref, (long)N3);
                }
                /* per pair: i, j 8 + nx, ny 16 + ginv, L 16 + class 1 = 41 B;
                 * 45 flops: the apply's 38 and the 7 prefactor products */
                krow kr = {names[v], k_op_pairs, 41, 72, 45, e, 1e-12};
                run_row(rep, &o, d.n, &kr, d.nl, reps, ns[u]);
                ok &= isfinite(e) && e <= 1e-12;
            }
            free(yref);
            opdata_free(&o);
        }
#else
        na_row(rep, "op_pairs_ref", ns[u], d.nl);
        na_row(rep, "op_pairs_avx2", ns[u], d.nl);
        na_row(rep, "op_pairs_avx2_pf", ns[u], d.nl);
#endif
        kdata_free(&d);
        if (T > 1) sj_sim_free(&big);
    }
    sj_report_print(rep, stdout);
#if BENCH_HAVE_OPK
    printf("# op_pairs: the operator's pair kernel from kernels/dispatch.h (selected: %s); "
           "pairs_gap / pairs_spring: the per-step batch kernels of kernels/pairs.h (the "
           "lubrication gap functions, the contact springs); lub_* and contact_ref: the scalar "
           "per-pair functions\n", sj_dispatch_name());
#else
    printf("# op_pairs rows n/a: the matrix-free operator (solver/operator.h, kernels/dispatch.h "
           "table) is not in this build; no SIMD twins to compare yet\n");
#endif
    if (sj_report_append_json(rep, json, NULL)) fprintf(stderr, "bench_kernels: cannot write %s\n", json);
    else printf("# appended to %s\n", json);
    sj_report_free(&rep);
    sj_sim_free(&base);
    return ok ? 0 : 1;
}
