/* Runtime kernel dispatch (docs/style.md practices 1–3: a _ref twin for every fast kernel, one table).
 *
 *   sj_dispatch_init()  (once; idempotent, thread-safe)
 *      table = { "ref",  sj_op_pairs_ref,  sj_op_pairs_j_ref,
 *                        sj_pairs_gap_ref, sj_pairs_spring_ref }     always valid
 *      if CPU has AVX2 and FMA and SJ_FORCE_REF is not "1":
 *      table.{op_pairs, op_pairs_j, pairs_gap, pairs_spring} = *_avx2, name "avx2"
 *   sj_dispatch()  -> the table      sj_dispatch_name() -> "ref" | "avx2" (for reports)
 *
 * The portable build compiles only kernels/<name>_avx2.c with -mavx2 -mfma (Makefile), so every
 * _avx2 symbol must be reached through this table, after the CPU check, and never called
 * directly by code that may run on an older CPU.
 *
 * Kernels of the matrix-free resistance operator (solver/operator.h has the data model, the
 * block formula and the threading). A kernel sees a read-only view of the pair stream: struct of
 * arrays over pairs p, mobile indices i[p] < ... (i is the row owner of the pair), unit vector
 * n = (nx, ny) from i to j, the gap functions ginv = 1/g and L = log(1/g) and a size
 * class cls[p] into the prefactor table (sj_lub_class, one column
 * per class). Kernels are pure: no allocation, no OpenMP, no globals; they add into y.
 */
#ifndef SJ_DISPATCH_H
#define SJ_DISPATCH_H
#include <stdint.h>

#include "kernels/pairs.h"

/* Rows of the class prefactor table: the sj_lub_class fields (kernels/lubrication.h). */
enum { SJ_OPK_XA, SJ_OPK_YA, SJ_OPK_B1, SJ_OPK_B2, SJ_OPK_C1, SJ_OPK_C2, SJ_OPK_C12,
       SJ_OPK_NCOEF };
/* Columns of the table (size classes, mobile-mobile first, then wall classes): uint8 index. */
#define SJ_OPK_MAX_CLASS 64

typedef struct sj_opk {
    const int32_t *i, *j;     /* mobile particle indices (unknowns 3i..3i+2), i < j: the
                                 AVX2 kernel reads x[3i .. 3i+3] unmasked */
    const double *nx, *ny;    /* unit vector i -> j */
    const double *ginv, *L;   /* 1/g and log(1/g), g = max(h, 0) + delta */
    const uint8_t *cls;       /* size class */
    const double *ktab;       /* ktab[m * SJ_OPK_MAX_CLASS + c]: prefactor m of class c;
                                 32-byte aligned */
    int n_cls;                /* classes used by the pairs of this view (all cls[p] < n_cls) */
    int prefetch;             /* SIMD kernels, nonzero: software-prefetch x_j and y_j a fixed
                                 distance ahead in the stream (a hint: results do not change) */
} sj_opk;

/* Block action of pair p at velocities (xi, xj): F = force on the fluid at i (at j: -F), Ti, Tj
 * torques; the formula of solver/operator.h, plain C (ISO C: no contraction into fma). */
static inline void sj_op_pair_action_ref(const sj_opk *k, int p, const double *xi,
                                         const double *xj, double *Fx, double *Fy, double *Ti,
                                         double *Tj)
{
    const double *kt = k->ktab;
    const int c = k->cls[p];
    const double nx = k->nx[p], ny = k->ny[p], L = k->L[p];
    const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], wi = xi[2], wj = xj[2];
    const double du = dx * nx + dy * ny;
    const double q = dx * ny - dy * nx;
    const double fn = kt[SJ_OPK_XA * SJ_OPK_MAX_CLASS + c] * k->ginv[p] * du;
    const double Qp = kt[SJ_OPK_YA * SJ_OPK_MAX_CLASS + c] * q +
                      (kt[SJ_OPK_B1 * SJ_OPK_MAX_CLASS + c] * wi +
                       kt[SJ_OPK_B2 * SJ_OPK_MAX_CLASS + c] * wj);
    const double fq = L * Qp;
    *Fx = fn * nx + fq * ny;
    *Fy = fn * ny - fq * nx;
    *Ti = L * (kt[SJ_OPK_B1 * SJ_OPK_MAX_CLASS + c] * q +
               (kt[SJ_OPK_C1 * SJ_OPK_MAX_CLASS + c] * wi +
                kt[SJ_OPK_C12 * SJ_OPK_MAX_CLASS + c] * wj));
    *Tj = L * (kt[SJ_OPK_B2 * SJ_OPK_MAX_CLASS + c] * q +
               (kt[SJ_OPK_C12 * SJ_OPK_MAX_CLASS + c] * wi +
                kt[SJ_OPK_C2 * SJ_OPK_MAX_CLASS + c] * wj));
}

/* sj_op_pairs_* -- y += block action of the pairs p in [p0, p1) on x:
 *   y_i += f_i for every pair; y_j += f_j only where j < jlim (the caller owns rows < jlim;
 *   the j end of the others is added by the owner of j, see solver/operator.h).
 * Updates are applied pair by pair in increasing p, i end before j end. */
typedef void (*sj_op_pairs_fn)(const sj_opk *k, int p0, int p1, int jlim,
                               const double *restrict x, double *restrict y);
/* sj_op_pairs_j_* -- y_j += f_j (j end only) for the n pairs idx[0..n), in that order. */
typedef void (*sj_op_pairs_j_fn)(const sj_opk *k, const int32_t *restrict idx, int n,
                                 const double *restrict x, double *restrict y);

void sj_op_pairs_ref(const sj_opk *k, int p0, int p1, int jlim, const double *restrict x,
                     double *restrict y);
void sj_op_pairs_j_ref(const sj_opk *k, const int32_t *restrict idx, int n,
                       const double *restrict x, double *restrict y);
/* AVX2 + FMA twins (kernels/operator_avx2.c): only through the table. */
void sj_op_pairs_avx2(const sj_opk *k, int p0, int p1, int jlim, const double *restrict x,
                      double *restrict y);
void sj_op_pairs_j_avx2(const sj_opk *k, const int32_t *restrict idx, int n,
                        const double *restrict x, double *restrict y);

typedef struct sj_kernels {
    const char *name;           /* "ref" or "avx2" */
    sj_op_pairs_fn op_pairs;
    sj_op_pairs_j_fn op_pairs_j;
    sj_pairs_gap_fn pairs_gap;       /* gap functions 1/g, log(1/g) (kernels/pairs.h) */
    sj_pairs_spring_fn pairs_spring; /* contact springs, critical load (kernels/pairs.h) */
} sj_kernels;

/* sj_cpu_has_avx2_fma -- 1 when this CPU runs AVX2 and FMA code (the one CPU check, shared by
 * the dispatch table and the harness probes). */
int sj_cpu_has_avx2_fma(void);

/* sj_dispatch_init -- select the kernels once: the AVX2 ones when the CPU has AVX2 and FMA
 * (__builtin_cpu_supports) and the environment variable SJ_FORCE_REF is not "1". Later calls
 * do nothing (thread-safe: pthread_once). */
void sj_dispatch_init(void);

/* sj_dispatch -- the selected table (calls sj_dispatch_init). Never NULL. */
const sj_kernels *sj_dispatch(void);

/* sj_dispatch_name -- "ref" or "avx2": which kernels sj_dispatch() returns (for reports). */
const char *sj_dispatch_name(void);

/* sj_dispatch_ref -- the all-reference table (tests, benchmarks). Never NULL. */
const sj_kernels *sj_dispatch_ref(void);

/* sj_dispatch_avx2 -- the AVX2 table, or NULL when the CPU lacks AVX2 or FMA (ignores
 * SJ_FORCE_REF: for tests and benchmarks that compare the two). */
const sj_kernels *sj_dispatch_avx2(void);

#endif
