/* AVX2 + FMA pair kernels of the matrix-free resistance operator (twins of sj_op_pairs_ref and
 * sj_op_pairs_j_ref in solver/operator.c; formula in solver/operator.h). Built with
 * -mavx2 -mfma (Makefile *_avx2.c rule) and reached only through kernels/dispatch.c after the
 * CPU check.
 *
 * Four pairs per iteration, one per lane:
 *   x_i, x_j: one 4-wide load of (vx, vy, w, next) per particle (masked for j, which may be
 *     the last particle), then a 4x4 transpose into lanes. vgatherdpd was tried first and was
 *     no faster than the plain C ref on this AMD core (6.0 vs 5.7 ns/pair, N = 2000, 1
 *     thread); loads + shuffles give 4.0 ns/pair
 *   nx, ny, 1/g, L, s: unit-stride loads
 *   prefactors of the classes: n_cls <= 4 (bidisperse: 4 ordered classes) -> one vpermps per
 *     coefficient from a register holding the 4 class values; n_cls <= 8 (the 4 lubrication
 *     and the 4 implicit-spring classes of a frictional bidisperse run) -> two vpermps and a
 *     blend on bit 2 of the class; else vgatherdpd from ktab
 *   block action in registers (13 mul/fma-type ops + 2 sub)
 *   4x4 transpose of (Fx, Fy, Ti, Tj), then per lane, in pair order: y_i += (Fx, Fy, Ti),
 *     y_j += (-Fx, -Fy, Tj) if j < jlim (128-bit + scalar read-modify-writes; no scatter in
 *     AVX2, and the sequential lane order keeps repeated rows in a group exact; 4-wide
 *     read-modify-writes would touch the next row, which may belong to another thread)
 *   k->prefetch: _mm_prefetch of x_j and y_j PF_DIST pairs ahead. The j rows are the scattered
 *     accesses (i is sequential); once x and y outgrow the L2 the plain kernel waits on them:
 *     at N = 200 000 the scatter and the gather each cost ~5 ns per pair without it (measured
 *     by taking either out). bench_kernels, one thread, ns per pair without / with prefetch at
 *     N = 10^6: 9.6 / 6.5 (distance 32 pairs), 8.8 / 5.2 (128), 8.8 / 5.0 (256); 128 is kept.
 *     In cache the extra instructions cost 5-10 %, so solver/operator.h switches it on by N.
 * The scalar twin pair1() (tail, boundary pairs) does the same operations with fma() in the
 * same order, so a pair's result is bitwise the same whichever path computes it: the operator's
 * thread-count independence (solver/operator.h) holds for these kernels too.
 * ISO C mode does not contract a*b + c, so every fused operation is explicit.
 */
#include <immintrin.h>
#include <math.h>
#include <string.h>

#include "kernels/dispatch.h"

#define KT(m) (k->ktab + (m) * SJ_OPK_MAX_CLASS)
/* Prefetch distance in pairs when k->prefetch > 0 (a multiple of 4; ~30 iterations ahead). */
#define PF_DIST 128

/* Scalar twin of the vector lanes below (same operations, same order). */
static inline void pair1(const sj_opk *k, int p, const double *xi, const double *xj, double *Fx,
                         double *Fy, double *Ti, double *Tj)
{
    const int c = k->cls[p];
    const double nx = k->nx[p], ny = k->ny[p], L = k->L[p];
    const double dx = xi[0] - xj[0], dy = xi[1] - xj[1], wi = xi[2], wj = xj[2];
    const double du = fma(dx, nx, dy * ny);
    const double q = fma(dx, ny, -(dy * nx));
    const double fn = (KT(SJ_OPK_XA)[c] * k->ginv[p]) * du;
    const double Qp = fma(KT(SJ_OPK_YA)[c], q, fma(KT(SJ_OPK_B1)[c], wi, KT(SJ_OPK_B2)[c] * wj));
    const double fq = L * Qp;
    *Fx = fma(fn, nx, fq * ny);
    *Fy = fma(fn, ny, -(fq * nx));
    *Ti = L * fma(KT(SJ_OPK_B1)[c], q, fma(KT(SJ_OPK_C1)[c], wi, KT(SJ_OPK_C12)[c] * wj));
    *Tj = L * fma(KT(SJ_OPK_B2)[c], q, fma(KT(SJ_OPK_C12)[c], wi, KT(SJ_OPK_C2)[c] * wj));
}

/* Lane l of the transposed results: (Fx, Fy) and (Ti, Tj) of one pair into y. */
static inline void scatter1(double *restrict y, int i, int j, int jlim, __m128d fxy, __m128d tt)
{
    double *yi = y + 3 * (size_t)i;
    _mm_storeu_pd(yi, _mm_add_pd(_mm_loadu_pd(yi), fxy));
    _mm_store_sd(yi + 2, _mm_add_sd(_mm_load_sd(yi + 2), tt));
    if (j < jlim) {
        double *yj = y + 3 * (size_t)j;
        _mm_storeu_pd(yj, _mm_sub_pd(_mm_loadu_pd(yj), fxy));
        _mm_store_sd(yj + 2, _mm_add_sd(_mm_load_sd(yj + 2), _mm_unpackhi_pd(tt, tt)));
    }
}

/* Rows (a, b, c, .) of 4 particles -> columns a, b, c over the 4 lanes. */
static inline void transpose3(__m256d r0, __m256d r1, __m256d r2, __m256d r3, __m256d *a,
                              __m256d *b, __m256d *c)
{
    const __m256d t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
    const __m256d t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
    *a = _mm256_permute2f128_pd(t0, t2, 0x20);
    *b = _mm256_permute2f128_pd(t1, t3, 0x20);
    *c = _mm256_permute2f128_pd(t0, t2, 0x31);
}

/* The values of classes c0 .. c0 + 3 of row m, for the permute path. */
static inline __m256d class_row(const sj_opk *k, int m, int c0)
{
    return _mm256_load_pd(KT(m) + c0);
}

/* Select per lane the double of `row` at class c (lane index pairs 2c, 2c+1 for vpermps). */
static inline __m256d by_class(__m256d row, __m256i idx)
{
    return _mm256_castps_pd(_mm256_permutevar8x32_ps(_mm256_castpd_ps(row), idx));
}

/* The same for 8 classes: lo holds classes 0-3, hi 4-7; vpermps reads the low 3 bits of the
 * index pair (2c, 2c + 1), the same lanes for c and c + 4, and bit 2 of c picks the register
 * (hi4: c << 61, its sign bit). */
static inline __m256d by_class8(__m256d lo, __m256d hi, __m256i idx, __m256d hi4)
{
    return _mm256_blendv_pd(by_class(lo, idx), by_class(hi, idx), hi4);
}

/* perm: 0 gathers, 1 the 4-class permute, 2 the 8-class permute-and-blend. */
static inline __attribute__((always_inline)) void
pairs_body(const sj_opk *k, int p0, int p1, int jlim, const double *restrict x,
           double *restrict y, int perm, int pf)
{
    /* the last pf pairs of the range prefetch nothing (no reads past p1) */
    const int p1pf = pf ? p1 - pf : p0;
    __m256d kr[SJ_OPK_NCOEF], kh[SJ_OPK_NCOEF];
    if (perm)
        for (int m = 0; m < SJ_OPK_NCOEF; m++) kr[m] = class_row(k, m, 0);
    if (perm == 2)
        for (int m = 0; m < SJ_OPK_NCOEF; m++) kh[m] = class_row(k, m, 4);
    const __m256i m3 = _mm256_set_epi64x(0, -1, -1, -1);
    int p = p0;
    for (; p + 4 <= p1; p += 4) {
        const int32_t *ip = k->i + p, *jp = k->j + p;
        if (pf && p + 4 <= p1pf)
            for (int l = 0; l < 4; l++) {
                /* the j rows are scattered (the i rows are sequential: the hardware follows) */
                const size_t jq = 3 * (size_t)jp[pf + l];
                _mm_prefetch((const char *)(x + jq), _MM_HINT_T0);
                _mm_prefetch((const char *)(y + jq), _MM_HINT_T0);
            }
        __m256d xi0, xi1, wi, xj0, xj1, wj;
        /* i < j <= n_mob - 1, so x[3i + 3] is inside x: 4-wide loads of (vx, vy, w, next) */
        transpose3(_mm256_loadu_pd(x + 3 * (size_t)ip[0]),
                   _mm256_loadu_pd(x + 3 * (size_t)ip[1]),
                   _mm256_loadu_pd(x + 3 * (size_t)ip[2]),
                   _mm256_loadu_pd(x + 3 * (size_t)ip[3]), &xi0, &xi1, &wi);
        /* j may be the last particle: masked loads never touch the 4th element */
        transpose3(_mm256_maskload_pd(x + 3 * (size_t)jp[0], m3),
                   _mm256_maskload_pd(x + 3 * (size_t)jp[1], m3),
                   _mm256_maskload_pd(x + 3 * (size_t)jp[2], m3),
                   _mm256_maskload_pd(x + 3 * (size_t)jp[3], m3), &xj0, &xj1, &wj);
        const __m256d nx = _mm256_loadu_pd(k->nx + p), ny = _mm256_loadu_pd(k->ny + p);
        const __m256d L = _mm256_loadu_pd(k->L + p);
        const __m256d ginv = _mm256_loadu_pd(k->ginv + p);
        int32_t c4;
        memcpy(&c4, k->cls + p, sizeof c4);
        const __m128i c = _mm_cvtepu8_epi32(_mm_cvtsi32_si128(c4));
        __m256d kxa, kya, kb1, kb2, kc1, kc2, kc12;
        if (perm == 2) {
            const __m256i c64 = _mm256_cvtepu32_epi64(c);
            const __m256i c2 = _mm256_slli_epi64(c64, 1);
            const __m256i idx = _mm256_or_si256(
                c2, _mm256_slli_epi64(_mm256_add_epi64(c2, _mm256_set1_epi64x(1)), 32));
            const __m256d hi4 = _mm256_castsi256_pd(_mm256_slli_epi64(c64, 61));
            kxa = by_class8(kr[SJ_OPK_XA], kh[SJ_OPK_XA], idx, hi4);
            kya = by_class8(kr[SJ_OPK_YA], kh[SJ_OPK_YA], idx, hi4);
            kb1 = by_class8(kr[SJ_OPK_B1], kh[SJ_OPK_B1], idx, hi4);
            kb2 = by_class8(kr[SJ_OPK_B2], kh[SJ_OPK_B2], idx, hi4);
            kc1 = by_class8(kr[SJ_OPK_C1], kh[SJ_OPK_C1], idx, hi4);
            kc2 = by_class8(kr[SJ_OPK_C2], kh[SJ_OPK_C2], idx, hi4);
            kc12 = by_class8(kr[SJ_OPK_C12], kh[SJ_OPK_C12], idx, hi4);
        } else if (perm) {
            const __m256i c2 = _mm256_slli_epi64(_mm256_cvtepu32_epi64(c), 1);
            const __m256i idx = _mm256_or_si256(
                c2, _mm256_slli_epi64(_mm256_add_epi64(c2, _mm256_set1_epi64x(1)), 32));
            kxa = by_class(kr[SJ_OPK_XA], idx);
            kya = by_class(kr[SJ_OPK_YA], idx);
            kb1 = by_class(kr[SJ_OPK_B1], idx);
            kb2 = by_class(kr[SJ_OPK_B2], idx);
            kc1 = by_class(kr[SJ_OPK_C1], idx);
            kc2 = by_class(kr[SJ_OPK_C2], idx);
            kc12 = by_class(kr[SJ_OPK_C12], idx);
        } else {
            kxa = _mm256_i32gather_pd(KT(SJ_OPK_XA), c, 8);
            kya = _mm256_i32gather_pd(KT(SJ_OPK_YA), c, 8);
            kb1 = _mm256_i32gather_pd(KT(SJ_OPK_B1), c, 8);
            kb2 = _mm256_i32gather_pd(KT(SJ_OPK_B2), c, 8);
            kc1 = _mm256_i32gather_pd(KT(SJ_OPK_C1), c, 8);
            kc2 = _mm256_i32gather_pd(KT(SJ_OPK_C2), c, 8);
            kc12 = _mm256_i32gather_pd(KT(SJ_OPK_C12), c, 8);
        }
        const __m256d dx = _mm256_sub_pd(xi0, xj0), dy = _mm256_sub_pd(xi1, xj1);
        const __m256d du = _mm256_fmadd_pd(dx, nx, _mm256_mul_pd(dy, ny));
        const __m256d q = _mm256_fmsub_pd(dx, ny, _mm256_mul_pd(dy, nx));
        const __m256d fn = _mm256_mul_pd(_mm256_mul_pd(kxa, ginv), du);
        const __m256d Qp =
            _mm256_fmadd_pd(kya, q, _mm256_fmadd_pd(kb1, wi, _mm256_mul_pd(kb2, wj)));
        const __m256d fq = _mm256_mul_pd(L, Qp);
        const __m256d Fx = _mm256_fmadd_pd(fn, nx, _mm256_mul_pd(fq, ny));
        const __m256d Fy = _mm256_fmsub_pd(fn, ny, _mm256_mul_pd(fq, nx));
        const __m256d Ti = _mm256_mul_pd(
            L, _mm256_fmadd_pd(kb1, q, _mm256_fmadd_pd(kc1, wi, _mm256_mul_pd(kc12, wj))));
        const __m256d Tj = _mm256_mul_pd(
            L, _mm256_fmadd_pd(kb2, q, _mm256_fmadd_pd(kc12, wi, _mm256_mul_pd(kc2, wj))));
        /* transpose: t0 = (Fx0 Fy0 | Fx2 Fy2), t1 = (Fx1 Fy1 | Fx3 Fy3), t2/t3 the same for T */
        const __m256d t0 = _mm256_unpacklo_pd(Fx, Fy), t1 = _mm256_unpackhi_pd(Fx, Fy);
        const __m256d t2 = _mm256_unpacklo_pd(Ti, Tj), t3 = _mm256_unpackhi_pd(Ti, Tj);
        scatter1(y, ip[0], jp[0], jlim, _mm256_castpd256_pd128(t0), _mm256_castpd256_pd128(t2));
        scatter1(y, ip[1], jp[1], jlim, _mm256_castpd256_pd128(t1), _mm256_castpd256_pd128(t3));
        scatter1(y, ip[2], jp[2], jlim, _mm256_extractf128_pd(t0, 1),
                 _mm256_extractf128_pd(t2, 1));
        scatter1(y, ip[3], jp[3], jlim, _mm256_extractf128_pd(t1, 1),
                 _mm256_extractf128_pd(t3, 1));
    }
    for (; p < p1; p++) {
        const int i = k->i[p], j = k->j[p];
        double Fx, Fy, Ti, Tj;
        pair1(k, p, x + 3 * (size_t)i, x + 3 * (size_t)j, &Fx, &Fy, &Ti, &Tj);
        scatter1(y, i, j, jlim, _mm_set_pd(Fy, Fx), _mm_set_pd(Tj, Ti));
    }
}

void sj_op_pairs_avx2(const sj_opk *k, int p0, int p1, int jlim, const double *restrict x,
                      double *restrict y)
{
    /* instances of the body, so neither the class path nor the prefetch is a branch inside the
     * loop; one prefetch distance, on or off (solver/operator.h SJ_OP_PREFETCH_MIN) */
    const int pf = k->prefetch > 0 ? PF_DIST : 0;
    if (k->n_cls <= 4) {
        if (pf) pairs_body(k, p0, p1, jlim, x, y, 1, PF_DIST);
        else pairs_body(k, p0, p1, jlim, x, y, 1, 0);
    } else if (k->n_cls <= 8) {
        if (pf) pairs_body(k, p0, p1, jlim, x, y, 2, PF_DIST);
        else pairs_body(k, p0, p1, jlim, x, y, 2, 0);
    } else {
        if (pf) pairs_body(k, p0, p1, jlim, x, y, 0, PF_DIST);
        else pairs_body(k, p0, p1, jlim, x, y, 0, 0);
    }
}

void sj_op_pairs_j_avx2(const sj_opk *k, const int32_t *restrict idx, int n,
                        const double *restrict x, double *restrict y)
{
    /* boundary pairs: a few per cent of the pairs, scattered in the stream: scalar */
    for (int m = 0; m < n; m++) {
        const int p = idx[m], i = k->i[p], j = k->j[p];
        double Fx, Fy, Ti, Tj;
        pair1(k, p, x + 3 * (size_t)i, x + 3 * (size_t)j, &Fx, &Fy, &Ti, &Tj);
        double *yj = y + 3 * (size_t)j;
        yj[0] -= Fx;
        yj[1] -= Fy;
        yj[2] += Tj;
    }
}
