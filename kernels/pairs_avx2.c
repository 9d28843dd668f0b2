/* AVX2 + FMA twins of the batch pair kernels (kernels/pairs.h; readable twins in
 * kernels/pairs_ref.c). Built with -mavx2 -mfma (Makefile *_avx2.c rule) and reached only
 * through kernels/dispatch.c after the CPU check.
 *
 * sj_pairs_gap_avx2: 4 pairs per iteration, unit-stride loads of h, one vdivpd for 1/g (the
 *   same correctly rounded division as the ref, so ig is bitwise the ref's) and the vector log
 *   below for L. The tail (n mod 4 pairs) runs the same vector code on masked loads/stores, so
 *   a pair's L does not depend on where a caller's chunk boundaries fall.
 *
 * vlog (x a positive normal double): x = 2^k m with m in [v, 2v), v = 0x3fe6a09e00000000
 *   (just below sqrt(1/2)), found by integer arithmetic on the bits: adding 0x3ff0.. - v moves
 *   the exponent boundary from 1 to v, so (bits + that) >> 52 is k + 1023 without an arithmetic
 *   64-bit shift (AVX2 has none) and m = bits - (k << 52). With f = m - 1 (exact, Sterbenz) and
 *   s = f / (2 + f):
 *     log(m) = 2 atanh(s) = 2 s + s R(z),  z = s^2,  R(z) = sum_{k>=1} 2 z^k / (2k + 1)
 *   and, since 2 s = f - s f = f - f^2/2 + s f^2/2, log(m) = f - (hf - s (hf + R)), hf = f^2/2:
 *   the large term f is exact and the rounded correction is at most ~20 % of the result.
 *   R(z) = z P(z), P of degree 6: a Chebyshev (near-minimax) fit of R(z)/z on
 *   [0, 1.001 s_max^2], s_max = 0.171573 (tools: mpmath chebyfit at 50 digits; relative fit
 *   error 4.7e-16 in P with the rounded coefficients, i.e. < 1e-17 in log(m)). Then
 *   log(x) = k ln2_hi + (log(m) + k ln2_lo) with ln2_hi = ln 2 rounded to 31 bits (k ln2_hi
 *   exact for |k| < 2^11). Measured: within 2.3e-16 relative of glibc log over the
 *   tests/test_simd.c sweep (limit there 1e-15), and < 0.75 ulp from the exact value (mpmath,
 *   40 000 arguments over 1e-300 .. 1e300, the lubrication range and near 1).
 *
 * sj_pairs_spring_avx2: 4 pairs per iteration; a[pi], a[pj] by 4 scalar loads each (vgatherdpd
 *   was slower on this AMD core: 2.4 vs 1.9 ns/pair at 500 000 pairs, 1 thread, as for the
 *   operator kernel); the critical-load branches become masks and blends, the states integer
 *   lane arithmetic; (fx, fy, ti) of the 4 lanes are interleaved into the
 *   stride-3 fi by unpack / blend / lane permutes (3 stores). Deliberately no FMA: the on-cone
 *   test |kt xi| >= bound (1 - 1e-12) decides a discrete state, which must flip exactly where
 *   the ref's does, so every operation is the ref's IEEE operation in the ref's order and the
 *   results are bitwise the ref's (ISO C mode does not contract a*b + c in the ref either).
 *   The tail (n mod 4 pairs) therefore simply calls the ref.
 */
#include <immintrin.h>
#include <stdint.h>
#include <string.h>

#include "kernels/pairs.h"

/* P(z) coefficients, highest degree first (see the header comment). */
#define LOG_P6 0.14617809228905193
#define LOG_P5 0.15331611553973326
#define LOG_P4 0.18182892437598555
#define LOG_P3 0.22222211089309954
#define LOG_P2 0.28571428626254264
#define LOG_P1 0.3999999999989889
#define LOG_P0 0.666666666666667
#define LN2_HI 0x1.62e42fee00000p-1 /* 0.6931471803691238, 31 significant bits */
#define LN2_LO 1.9082149292705877e-10

static inline __m256d vlog(__m256d x)
{
    const __m256i bits = _mm256_castpd_si256(x);
    const __m256i kb = _mm256_srli_epi64(
        _mm256_add_epi64(bits, _mm256_set1_epi64x(0x3ff0000000000000LL - 0x3fe6a09e00000000LL)),
        52); /* k + 1023 */
    const __m256i ke = _mm256_slli_epi64(_mm256_sub_epi64(kb, _mm256_set1_epi64x(1023)), 52);
    const __m256d m = _mm256_castsi256_pd(_mm256_sub_epi64(bits, ke));
    /* k to double: kb in the low mantissa bits of 2^52, then subtract 2^52 + 1023 (exact) */
    const __m256d k = _mm256_sub_pd(
        _mm256_castsi256_pd(_mm256_or_si256(kb, _mm256_set1_epi64x(0x4330000000000000LL))),
        _mm256_set1_pd(0x1p52 + 1023.0));
    const __m256d one = _mm256_set1_pd(1.0);
    const __m256d f = _mm256_sub_pd(m, one);
    const __m256d s = _mm256_div_pd(f, _mm256_add_pd(_mm256_set1_pd(2.0), f));
    const __m256d z = _mm256_mul_pd(s, s);
    __m256d P = _mm256_fmadd_pd(_mm256_set1_pd(LOG_P6), z, _mm256_set1_pd(LOG_P5));
    P = _mm256_fmadd_pd(P, z, _mm256_set1_pd(LOG_P4));
    P = _mm256_fmadd_pd(P, z, _mm256_set1_pd(LOG_P3));
    P = _mm256_fmadd_pd(P, z, _mm256_set1_pd(LOG_P2));
    P = _mm256_fmadd_pd(P, z, _mm256_set1_pd(LOG_P1));
    P = _mm256_fmadd_pd(P, z, _mm256_set1_pd(LOG_P0));
    const __m256d R = _mm256_mul_pd(z, P);
    const __m256d hf = _mm256_mul_pd(_mm256_mul_pd(_mm256_set1_pd(0.5), f), f);
    /* s (hf + R) + k ln2_lo, then f - (hf - that): log(m) + k ln2_lo */
    const __m256d corr =
        _mm256_fmadd_pd(s, _mm256_add_pd(hf, R), _mm256_mul_pd(k, _mm256_set1_pd(LN2_LO)));
    const __m256d lm = _mm256_sub_pd(f, _mm256_sub_pd(hf, corr));
    return _mm256_fmadd_pd(k, _mm256_set1_pd(LN2_HI), lm);
}

/* The 4 pairs of h: (ig, L). */
static inline void gap4(__m256d h, __m256d delta, __m256d h_cut, __m256d *ig, __m256d *L)
{
    const __m256d zero = _mm256_setzero_pd();
    /* g = max(h, 0) + delta as the ref: h > 0 false (also for NaN) gives 0 + delta */
    const __m256d g = _mm256_add_pd(_mm256_and_pd(_mm256_cmp_pd(h, zero, _CMP_GT_OQ), h), delta);
    const __m256d r = _mm256_div_pd(_mm256_set1_pd(1.0), g);
    const __m256d out = _mm256_cmp_pd(h, h_cut, _CMP_GE_OQ);
    *ig = _mm256_andnot_pd(out, r);
    *L = _mm256_andnot_pd(out, vlog(r));
}

void sj_pairs_gap_avx2(int n, const double *restrict h, double delta, double h_cut,
                       double *restrict ig, double *restrict L)
{
    const __m256d vd = _mm256_set1_pd(delta), vc = _mm256_set1_pd(h_cut);
    int p = 0;
    for (; p + 4 <= n; p += 4) {
        __m256d r, l;
        gap4(_mm256_loadu_pd(h + p), vd, vc, &r, &l);
        _mm256_storeu_pd(ig + p, r);
        _mm256_storeu_pd(L + p, l);
    }
    if (p < n) {
        /* lanes >= n - p load 0 (a harmless g = delta) and are not stored */
        const __m256i lane = _mm256_set_epi64x(3, 2, 1, 0);
        const __m256i mask = _mm256_cmpgt_epi64(_mm256_set1_epi64x(n - p), lane);
        __m256d r, l;
        gap4(_mm256_maskload_pd(h + p, mask), vd, vc, &r, &l);
        _mm256_maskstore_pd(ig + p, mask, r);
        _mm256_maskstore_pd(L + p, mask, l);
    }
}

/* the state arithmetic below relies on the SJ_CT_* numbering (kernels/contact.h) */
_Static_assert(SJ_CT_NONE == 0 && SJ_CT_FRICTIONLESS == SJ_CT_STICK - 1 &&
                   SJ_CT_SLIDE == SJ_CT_STICK + 1,
               "SJ_CT_* numbering");

void sj_pairs_spring_avx2(int n, const int *restrict pi, const int *restrict pj,
                          const double *restrict a, const double *restrict h,
                          const double *restrict nx, const double *restrict ny,
                          double *restrict xi, const sj_contact_params *cp,
                          unsigned char *restrict state, double *restrict fi,
                          double *restrict tj)
{
    const __m256d zero = _mm256_setzero_pd(), sign = _mm256_set1_pd(-0.0);
    const __m256d kn0 = _mm256_set1_pd(cp->kn), kt0 = _mm256_set1_pd(cp->kt);
    const __m256d mu = _mm256_set1_pd(cp->mu_p), frep = _mm256_set1_pd(cp->f_rep);
    const __m256d cone_tol = _mm256_set1_pd(1.0 - 1e-12), half = _mm256_set1_pd(0.5);
    const int kt_pos = cp->kt > 0.0;
    int p = 0;
    for (; p + 4 <= n; p += 4) {
        const __m256d ai = _mm256_set_pd(a[pi[p + 3]], a[pi[p + 2]], a[pi[p + 1]], a[pi[p]]);
        const __m256d aj = _mm256_set_pd(a[pj[p + 3]], a[pj[p + 2]], a[pj[p + 1]], a[pj[p]]);
        /* sj_contact_k: kn r^2, kt r with r = (ai + aj) / 2 (kn_scaling = pair_size) */
        __m256d kn = kn0, kt = kt0;
        if (cp->pair_size) {
            const __m256d r = _mm256_mul_pd(half, _mm256_add_pd(ai, aj));
            kn = _mm256_mul_pd(kn0, _mm256_mul_pd(r, r));
            kt = _mm256_mul_pd(kt0, r);
        }
        const __m256d hv = _mm256_loadu_pd(h + p);
        const __m256d nxv = _mm256_loadu_pd(nx + p), nyv = _mm256_loadu_pd(ny + p);
        const __m256d x0 = _mm256_loadu_pd(xi + p);
        const __m256d sep = _mm256_cmp_pd(hv, zero, _CMP_GT_OQ);
        const __m256d fn = _mm256_mul_pd(kn, hv);
        const __m256d fn_abs = _mm256_andnot_pd(sign, fn);
        const __m256d fric = _mm256_cmp_pd(fn_abs, frep, _CMP_LE_OQ);
        const __m256d bound = _mm256_mul_pd(mu, _mm256_sub_pd(fn_abs, frep));
        const __m256d ft_abs = _mm256_andnot_pd(sign, _mm256_mul_pd(kt, x0));
        const __m256d cone = _mm256_cmp_pd(ft_abs, _mm256_mul_pd(bound, cone_tol), _CMP_GE_OQ);
        /* Coulomb projection onto the cone keeping the sign of xi (xi < 0: -xs) */
        const __m256d xs = kt_pos ? _mm256_div_pd(bound, kt) : zero;
        const __m256d xproj =
            _mm256_blendv_pd(xs, _mm256_xor_pd(xs, sign), _mm256_cmp_pd(x0, zero, _CMP_LT_OQ));
        const __m256d slide = _mm256_andnot_pd(fric, cone);
        /* separated or frictionless: xi reset to +0 */
        const __m256d x1 =
            _mm256_andnot_pd(_mm256_or_pd(sep, fric), _mm256_blendv_pd(x0, xproj, slide));
        const __m256d ft = _mm256_mul_pd(kt, x1);
        /* forces on i (t = (-ny, nx)), zero when separated */
        const __m256d tx_ = _mm256_xor_pd(nyv, sign); /* -ny */
        const __m256d Fx =
            _mm256_andnot_pd(sep, _mm256_add_pd(_mm256_mul_pd(fn, nxv), _mm256_mul_pd(ft, tx_)));
        const __m256d Fy =
            _mm256_andnot_pd(sep, _mm256_add_pd(_mm256_mul_pd(fn, nyv), _mm256_mul_pd(ft, nxv)));
        const __m256d Ti = _mm256_andnot_pd(sep, _mm256_mul_pd(ai, ft));
        const __m256d Tj = _mm256_andnot_pd(sep, _mm256_mul_pd(aj, ft));
        _mm256_storeu_pd(xi + p, x1);
        _mm256_storeu_pd(tj + p, Tj);
        /* (Fx, Fy, Ti) x 4 lanes -> fi[3p .. 3p+11] = x0 y0 t0 x1 | y1 t1 x2 y2 | t2 x3 y3 t3 */
        const __m256d xy02 = _mm256_unpacklo_pd(Fx, Fy);  /* x0 y0 | x2 y2 */
        const __m256d xy13 = _mm256_unpackhi_pd(Fx, Fy);  /* x1 y1 | x3 y3 */
        const __m256d tx = _mm256_unpacklo_pd(Ti, xy13);  /* t0 x1 | t2 x3 */
        const __m256d yt = _mm256_unpackhi_pd(xy13, Ti);  /* y1 t1 | y3 t3 */
        double *f = fi + 3 * (size_t)p;
        _mm256_storeu_pd(f, _mm256_permute2f128_pd(xy02, tx, 0x20));
        _mm256_storeu_pd(f + 4, _mm256_blend_pd(yt, xy02, 0xC));
        _mm256_storeu_pd(f + 8, _mm256_permute2f128_pd(tx, yt, 0x31));
        /* states as 64-bit lanes (masks are 0 / -1): 2 - slide + fric is STICK, SLIDE or
         * FRICTIONLESS (slide excludes fric), cleared to NONE where separated; then the low
         * byte of each lane into state[p .. p+3] */
        const __m256i sti = _mm256_andnot_si256(
            _mm256_castpd_si256(sep),
            _mm256_add_epi64(_mm256_sub_epi64(_mm256_set1_epi64x(SJ_CT_STICK),
                                              _mm256_castpd_si256(slide)),
                             _mm256_castpd_si256(fric)));
        const __m128i st32 = _mm256_castsi256_si128(
            _mm256_permutevar8x32_epi32(sti, _mm256_set_epi32(7, 5, 3, 1, 6, 4, 2, 0)));
        const int st4 = _mm_cvtsi128_si32(_mm_packus_epi16(_mm_packus_epi32(st32, st32), st32));
        memcpy(state + p, &st4, sizeof st4);
    }
    if (p < n)
        sj_pairs_spring_ref(n - p, pi + p, pj + p, a, h + p, nx + p, ny + p, xi + p, cp, state + p,
                            fi + 3 * (size_t)p, tj + p);
}
