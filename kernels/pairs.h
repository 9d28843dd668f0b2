/* Batch per-pair kernels over struct-of-arrays (docs/style.md practices 1–3): the gap functions of the
 * lubrication coefficients and the contact springs, for n pairs at a time.
 *
 *   per step, once:                                     used by
 *     sj_pairs_gap:    h[p]  -> ig[p] = 1/g, L[p] = log(1/g)   operator (sj_opk.ginv, .L),
 *                      g = max(h, 0) + delta                   right-hand side, pair forces:
 *                      (h >= h_cut: ig = L = 0)                xa = k.xa ig, ya = k.ya L, ...
 *                                                              (sj_lub_coef_from_class)
 *     sj_pairs_spring: (a[pi], a[pj], h, n, xi) -> state,      spring forces per particle
 *                      xi (critical-load rule), fi, tj         (caller scatters, see below)
 *
 * Both exist as a readable _ref (kernels/pairs_ref.c, the test oracle) and an AVX2 + FMA twin
 * (kernels/pairs_avx2.c), reached only through the kernels/dispatch.h table (fields pairs_gap,
 * pairs_spring), which picks the twin after the CPU check unless SJ_FORCE_REF=1.
 *
 * Kernels are pure: no allocation, no OpenMP, no globals; arrays must not alias (restrict).
 * Any sub-range [p0, p0 + n) may be passed (offset pointers), e.g. one per thread; the results
 * of a pair do not depend on where the range starts or ends (the AVX2 tails use the same vector
 * arithmetic as the body, or the ref where the body is bitwise equal to it), so chunking by
 * thread count keeps a run bitwise reproducible.
 */
#ifndef SJ_PAIRS_H
#define SJ_PAIRS_H

#include "kernels/contact.h"

/* sj_pairs_gap_* — gap functions of n pairs (docs/physics.md §4, kernels/lubrication.h).
 *   n >= 0 pairs; h[n] reduced gaps; delta > 0 regularisation; h_cut the lubrication cutoff.
 *   Out: ig[p] = 1/g and L[p] = log(1/g) with g = max(h[p], 0) + delta (computed as 1.0 / g,
 *   then log of that double, exactly the operations of sj_lub_coef_ref: ig * k.xa and L * k.ya
 *   equal its coefficients to rounding); for h[p] >= h_cut, ig[p] = L[p] = 0 (out of range:
 *   a zero contribution, so callers may skip the h_cut test). NaN h behaves as in the scalar
 *   code (h > 0 false: g = delta).
 *   The _ref uses libm log; the _avx2 twin its own log (range reduction x = 2^k m, m in
 *   [sqrt(1/2), sqrt(2)), log(m) = 2 atanh((m-1)/(m+1)) with a degree-6 minimax polynomial in
 *   s^2), within 1e-15 relative of libm (tests/test_simd.c) for 1/g a positive normal double;
 *   ig is bitwise equal to the _ref's. */
typedef void (*sj_pairs_gap_fn)(int n, const double *restrict h, double delta, double h_cut,
                                double *restrict ig, double *restrict L);
void sj_pairs_gap_ref(int n, const double *restrict h, double delta, double h_cut,
                      double *restrict ig, double *restrict L);

/* sj_pairs_spring_* — contact springs with the critical-load rule of n pairs (docs/physics.md §4; batch
 * form of sj_contact_spring_ref, kernels/contact.h, with exactly its semantics).
 *   n >= 0 pairs; pi[p], pj[p] particle indices into a[] (radii); h[p] reduced gap; (nx, ny)[p]
 *   unit vector i -> j; xi[p] tangential spring stretch, updated in place (reset to 0 when
 *   h > 0 or frictionless, projected onto the Coulomb cone when sliding); cp the spring
 *   constants (kn, kt, mu_p, f_rep).
 *   Out: state[p] = SJ_CT_NONE / FRICTIONLESS / STICK / SLIDE; fi[3p .. 3p+2] = (fx, fy, torque)
 *   on i; tj[p] = torque on j. The force on j is -(fi[3p], fi[3p+1]). For SJ_CT_NONE all four
 *   outputs are +0. Every output is overwritten (not accumulated): the caller adds them into its
 *   per-thread buffers (sim/sim.c springs()).
 *   The _avx2 twin does the same IEEE operations in the same order (no fused multiply-add:
 *   the on-cone test |kt xi| >= bound (1 - 1e-12) must flip exactly where the ref's does), so
 *   states and xi are bitwise equal to the _ref and forces too. */
typedef void (*sj_pairs_spring_fn)(int n, const int *restrict pi, const int *restrict pj,
                                   const double *restrict a, const double *restrict h,
                                   const double *restrict nx, const double *restrict ny,
                                   double *restrict xi, const sj_contact_params *cp,
                                   unsigned char *restrict state, double *restrict fi,
                                   double *restrict tj);
void sj_pairs_spring_ref(int n, const int *restrict pi, const int *restrict pj,
                         const double *restrict a, const double *restrict h,
                         const double *restrict nx, const double *restrict ny,
                         double *restrict xi, const sj_contact_params *cp,
                         unsigned char *restrict state, double *restrict fi,
                         double *restrict tj);

/* AVX2 + FMA twins (kernels/pairs_avx2.c, built with -mavx2 -mfma): only through the
 * kernels/dispatch.h table, after its CPU check. Same contracts as the _ref above. */
void sj_pairs_gap_avx2(int n, const double *restrict h, double delta, double h_cut,
                       double *restrict ig, double *restrict L);
void sj_pairs_spring_avx2(int n, const int *restrict pi, const int *restrict pj,
                          const double *restrict a, const double *restrict h,
                          const double *restrict nx, const double *restrict ny,
                          double *restrict xi, const sj_contact_params *cp,
                          unsigned char *restrict state, double *restrict fi,
                          double *restrict tj);

#endif
