/* Tests of the batch pair kernels (kernels/pairs.h) and their AVX2 + FMA twins reached through
 * the dispatch table (kernels/dispatch.h; docs/style.md practices 1–3, 8).
 *
 *   gap_ref_vs_scalar      sj_pairs_gap_ref over all gap regimes: L is bitwise log(1/g) of
 *                          sj_lub_coef_ref's g; the class prefactors times (ig, L) give
 *                          sj_lub_coef_ref's coefficients to 1e-15 relative (both size
 *                          ratios); h >= h_cut gives ig = L = 0
 *   spring_ref_vs_scalar   sj_pairs_spring_ref equals sj_contact_spring_ref pair by pair,
 *                          bitwise (state, xi, fi, fj = (-fi[0], -fi[1], tj)), with every
 *                          state and the on-cone cases present, for four parameter sets
 *                          (frictional, kt = 0, mu_p = 0, frictional with kn_scaling =
 *                          pair_size)
 *   gap_avx2               sj_pairs_gap_avx2 vs the ref: ig bitwise, L to 1e-14 relative, all
 *                          tail lengths; results independent of the chunking (bitwise)
 *   spring_avx2            sj_pairs_spring_avx2 vs the ref: states and xi exactly, forces to
 *                          1e-14 relative (designed bitwise), all tail lengths, outputs
 *                          overwritten (prefilled NaN)
 *   vlog_sweep             the AVX2 log vs libm log over a dense sweep (geometric over
 *                          1e-300..1e300, the lubrication range g in [delta, h_cut + delta],
 *                          tiny g, g within a few ulp of 1 and of 1 +- 10^-k, the range
 *                          reduction boundaries 2^k sqrt(1/2)): relative error <= 1e-15
 *   dispatch_entries       the table's pairs_gap / pairs_spring are the _ref ones in the ref
 *                          table, the _avx2 ones in the AVX2 table, and sj_dispatch() follows
 *                          the CPU and SJ_FORCE_REF
 * AVX2 checks are skipped, with a message, on CPUs without AVX2 or FMA.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "kernels/contact.h"
#include "kernels/dispatch.h"
#include "kernels/lubrication.h"
#include "kernels/pairs.h"

static const double DELTA = 1e-3, H_CUT = 0.5;
static const sj_contact_params CPS[4] = {
    {.kn = 2000.0, .kt = 1000.0, .mu_p = 0.5, .f_rep = 1.0},
    {.kn = 2000.0, .kt = 0.0, .mu_p = 1.0, .f_rep = 1.0},  /* kt = 0: projection to xi = 0 */
    {.kn = 1e4, .kt = 5e3, .mu_p = 0.0, .f_rep = 0.5},     /* mu_p = 0: every contact slides */
    /* kn_scaling = pair_size (LF_DEM): kn r^2, kt r per pair */
    {.kn = 2000.0, .kt = 1000.0, .mu_p = 0.5, .f_rep = 1.0, .pair_size = 1},
};
#define NCPS ((int)(sizeof CPS / sizeof CPS[0]))

/* ---- random pair sets -------------------------------------------------------------------- */

typedef struct rng {
    uint64_t s;
} rng;

static uint64_t rng_next(rng *r)
{
    /* splitmix64 */
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static double rng_u(rng *r) { return (double)(rng_next(r) >> 11) * 0x1p-53; }

typedef struct pairset {
    int n, np;     /* pairs, particles */
    int *pi, *pj;
    double *a, *h, *nx, *ny, *xi;
} pairset;

/* Gap regimes (docs/physics.md §4): deep overlap, |h| tiny (both signs), h = +0 and -0, lubrication
 * range (0, h_cut), h_cut exactly and beyond. */
static double draw_h(rng *r)
{
    switch (rng_next(r) % 8) {
    case 0: return -0.05 + 0.045 * rng_u(r);                       /* deep overlap */
    case 1: return -pow(10.0, -12.0 + 6.0 * rng_u(r));             /* tiny overlap */
    case 2: return pow(10.0, -12.0 + 6.0 * rng_u(r));              /* tiny gap */
    case 3: return (rng_next(r) & 1) ? 0.0 : -0.0;                 /* touching */
    case 4: return H_CUT * rng_u(r);                               /* lubrication range */
    case 5: return (rng_next(r) & 1) ? H_CUT : nextafter(H_CUT, 0.0);
    case 6: return H_CUT + 2.0 * rng_u(r);                         /* beyond the cutoff */
    default: return -0.002 * rng_u(r);                              /* light contact */
    }
}

/* Stretch regimes for the contact h: zero, sticking, sliding, exactly on the cone, on the cone
 * to rounding (inside the 1e-12 rule), just inside; random sign. */
static double draw_xi(rng *r, const sj_contact_params *cp, double ai, double aj, double h)
{
    double kn, kt;
    sj_contact_k(cp, ai, aj, &kn, &kt);
    double fn_abs = fabs(kn * h), bound = cp->mu_p * (fn_abs - cp->f_rep);
    double cone = (kt > 0.0 && bound > 0.0) ? bound / kt : 0.01;
    double sg = (rng_next(r) & 1) ? -1.0 : 1.0, x;
    switch (rng_next(r) % 6) {
    case 0: x = 0.0; break;
    case 1: x = cone * 0.9 * rng_u(r); break;
    case 2: x = cone * (1.0 + 2.0 * rng_u(r)) + 1e-6; break;
    case 3: x = cone; break;
    case 4: x = cone * (1.0 - 1e-13); break;
    default: x = cone * (1.0 - 1e-11); break;
    }
    return sg * x;
}

static void pairset_make(pairset *s, int n, uint64_t seed, const sj_contact_params *cp)
{
    rng r = {seed};
    s->n = n;
    s->np = n < 8 ? 8 : n / 2;
    s->pi = malloc((size_t)n * sizeof(int));
    s->pj = malloc((size_t)n * sizeof(int));
    s->a = malloc((size_t)s->np * sizeof(double));
    s->h = malloc((size_t)n * sizeof(double));
    s->nx = malloc((size_t)n * sizeof(double));
    s->ny = malloc((size_t)n * sizeof(double));
    s->xi = malloc((size_t)n * sizeof(double));
    assert_non_null(s->pi); assert_non_null(s->pj); assert_non_null(s->a);
    assert_non_null(s->h); assert_non_null(s->nx); assert_non_null(s->ny);
    assert_non_null(s->xi);
    /* bidisperse radii 1/1.2 and 1.4/1.2 (docs/physics.md §2): both size ratios and both orders */
    for (int k = 0; k < s->np; k++) s->a[k] = (rng_next(&r) & 1) ? 1.4 : 1.0; /* docs/physics.md §2 radii */
    for (int p = 0; p < n; p++) {
        int i = (int)(rng_next(&r) % (uint64_t)s->np), j;
        do j = (int)(rng_next(&r) % (uint64_t)s->np); while (j == i);
        s->pi[p] = i;
        s->pj[p] = j;
        double th = 2.0 * M_PI * rng_u(&r);
        s->nx[p] = cos(th);
        s->ny[p] = sin(th);
        s->h[p] = draw_h(&r);
        s->xi[p] = draw_xi(&r, cp, s->a[i], s->a[j], s->h[p]);
    }
}

static void pairset_free(pairset *s)
{
    free(s->pi); free(s->pj); free(s->a); free(s->h); free(s->nx); free(s->ny); free(s->xi);
}

/* |got - want| <= rtol |want| (exact where want = 0); NaNs fail. */
static int close_rel(double got, double want, double rtol)
{
    return fabs(got - want) <= rtol * fabs(want);
}

static double rel_err(double got, double want)
{
    if (got == want) return 0.0;
    return want != 0.0 ? fabs(got - want) / fabs(want) : INFINITY;
}

/* ---- ref vs scalar ----------------------------------------------------------------------- */

static void test_gap_ref_vs_scalar(void **state)
{
    (void)state;
    const int n = 20001;
    pairset s;
    pairset_make(&s, n, 11, &CPS[0]);
    double *ig = malloc((size_t)n * sizeof(double)), *L = malloc((size_t)n * sizeof(double));
    assert_non_null(ig); assert_non_null(L);
    sj_pairs_gap_ref(n, s.h, DELTA, H_CUT, ig, L);
    double worst = 0.0;
    int n_in = 0, n_cut = 0;
    for (int p = 0; p < n; p++) {
        if (s.h[p] >= H_CUT) {
            n_cut++;
            assert_true(ig[p] == 0.0 && L[p] == 0.0);
            continue;
        }
        n_in++;
        double ai = s.a[s.pi[p]], aj = s.a[s.pj[p]];
        double g = (s.h[p] > 0.0 ? s.h[p] : 0.0) + DELTA;
        assert_true(ig[p] == 1.0 / g);
        assert_true(L[p] == log(1.0 / g)); /* the very operations of sj_lub_coef_ref */
        sj_lub_coef c;
        sj_lub_class k;
        sj_lub_coef_ref(ai, aj, s.h[p], DELTA, &c);
        sj_lub_class_ref(ai, aj, &k);
        const double got[7] = {k.xa * ig[p], k.ya * L[p], k.b1 * L[p], k.b2 * L[p],
                               k.c1 * L[p], k.c2 * L[p], k.c12 * L[p]};
        const double want[7] = {c.xa, c.ya, c.b1, c.b2, c.c1, c.c2, c.c12};
        for (int m = 0; m < 7; m++) {
            if (!close_rel(got[m], want[m], 1e-15)) {
                print_error("pair %d h %.17g coef %d: %.17g vs %.17g\n", p, s.h[p], m, got[m],
                            want[m]);
                fail();
            }
            worst = fmax(worst, rel_err(got[m], want[m]));
        }
    }
    assert_true(n_in > n / 2 && n_cut > n / 10);
    print_message("  gap ref: %d pairs in range, %d cut; coefficients vs sj_lub_coef_ref: "
                  "max rel %.2e\n", n_in, n_cut, worst);
    free(ig); free(L);
    pairset_free(&s);
}

static void test_spring_ref_vs_scalar(void **state)
{
    (void)state;
    const int n = 20001;
    for (int c = 0; c < NCPS; c++) {
        const sj_contact_params *cp = &CPS[c];
        pairset s;
        pairset_make(&s, n, 100 + (uint64_t)c, cp);
        unsigned char *state = malloc((size_t)n);
        double *fi = malloc((size_t)3 * n * sizeof(double));
        double *tj = malloc((size_t)n * sizeof(double));
        double *xi0 = malloc((size_t)n * sizeof(double));
        assert_non_null(state); assert_non_null(fi); assert_non_null(tj); assert_non_null(xi0);
        memcpy(xi0, s.xi, (size_t)n * sizeof(double));
        sj_pairs_spring_ref(n, s.pi, s.pj, s.a, s.h, s.nx, s.ny, s.xi, cp, state, fi, tj);
        int count[4] = {0, 0, 0, 0}, on_cone = 0;
        for (int p = 0; p < n; p++) {
            double x = xi0[p], f_i[3], f_j[3];
            int want = sj_contact_spring_ref(cp, s.a[s.pi[p]], s.a[s.pj[p]], s.h[p], s.nx[p],
                                             s.ny[p], &x, f_i, f_j);
            assert_int_equal(state[p], want);
            count[want]++;
            /* bitwise: the same operations in the same order (memcmp also tells -0 from +0) */
            assert_memory_equal(&s.xi[p], &x, sizeof x);
            assert_memory_equal(fi + 3 * p, f_i, sizeof f_i);
            assert_memory_equal(&tj[p], &f_j[2], sizeof(double));
            assert_true(f_j[0] == -fi[3 * p] && f_j[1] == -fi[3 * p + 1]);
            /* an exactly-on-cone stretch slides and keeps its magnitude to rounding */
            double kn, kt;
            sj_contact_k(cp, s.a[s.pi[p]], s.a[s.pj[p]], &kn, &kt);
            double bound = cp->mu_p * (fabs(kn * s.h[p]) - cp->f_rep);
            if (want != SJ_CT_NONE && want != SJ_CT_FRICTIONLESS && kt > 0.0 && bound > 0.0 &&
                fabs(xi0[p]) == bound / kt) {
                on_cone++;
                assert_int_equal(want, SJ_CT_SLIDE);
            }
        }
        /* kt = 0: |kt xi| = 0 never reaches a positive bound, nothing slides; mu_p = 0: the
         * bound is 0, every frictional contact slides */
        for (int k = 0; k < 4; k++)
            if (!(c == 1 && k == SJ_CT_SLIDE) && !(c == 2 && k == SJ_CT_STICK))
                assert_true(count[k] > 100);
        if (c == 1) assert_int_equal(count[SJ_CT_SLIDE], 0);
        if (c == 2) assert_int_equal(count[SJ_CT_STICK], 0);
        if (c == 0 || c == 3) assert_true(on_cone > 50);
        print_message("  spring ref, params %d: none %d frictionless %d stick %d slide %d "
                      "(exactly on cone %d): bitwise equal to sj_contact_spring_ref\n",
                      c, count[0], count[1], count[2], count[3], on_cone);
        free(state); free(fi); free(tj); free(xi0);
        pairset_free(&s);
    }
}

/* ---- AVX2 twins vs the refs -------------------------------------------------------------- */

static const sj_kernels *avx2_or_skip(void)
{
    const sj_kernels *k = sj_dispatch_avx2();
    if (!k) {
        print_message("  skipped: this CPU lacks AVX2 or FMA, the AVX2 kernels cannot run\n");
        skip();
    }
    return k;
}

static void test_gap_avx2(void **state)
{
    (void)state;
    const sj_kernels *k = avx2_or_skip();
    const int sizes[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 4097, 20001};
    double worst = 0.0;
    for (size_t t = 0; t < sizeof sizes / sizeof *sizes; t++) {
        const int n = sizes[t];
        pairset s;
        pairset_make(&s, n, 500 + t, &CPS[0]);
        size_t bytes = (size_t)(n + 4) * sizeof(double);
        double *ig0 = malloc(bytes), *L0 = malloc(bytes), *ig1 = malloc(bytes), *L1 = malloc(bytes);
        double *ig2 = malloc(bytes), *L2 = malloc(bytes);
        assert_true(ig0 && L0 && ig1 && L1 && ig2 && L2);
        for (int p = 0; p < n + 4; p++) ig1[p] = L1[p] = 7.0; /* guard past the end */
        sj_pairs_gap_ref(n, s.h, DELTA, H_CUT, ig0, L0);
        k->pairs_gap(n, s.h, DELTA, H_CUT, ig1, L1);
        for (int p = 0; p < n; p++) {
            assert_memory_equal(&ig1[p], &ig0[p], sizeof(double));
            if (!close_rel(L1[p], L0[p], 1e-14)) {
                print_error("n %d pair %d h %.17g: L %.17g vs ref %.17g\n", n, p, s.h[p], L1[p],
                            L0[p]);
                fail();
            }
            worst = fmax(worst, rel_err(L1[p], L0[p]));
        }
        for (int p = n; p < n + 4; p++) assert_true(ig1[p] == 7.0 && L1[p] == 7.0);
        /* chunked at odd boundaries (as threads would): bitwise the same per pair */
        for (int p0 = 0; p0 < n;) {
            int len = 1 + (p0 * 7 + 3) % 11;
            if (p0 + len > n) len = n - p0;
            k->pairs_gap(len, s.h + p0, DELTA, H_CUT, ig2 + p0, L2 + p0);
            p0 += len;
        }
        if (n > 0) {
            assert_memory_equal(ig2, ig1, (size_t)n * sizeof(double));
            assert_memory_equal(L2, L1, (size_t)n * sizeof(double));
        }
        free(ig0); free(L0); free(ig1); free(L1); free(ig2); free(L2);
        pairset_free(&s);
    }
    print_message("  gap avx2 vs ref: ig bitwise, L max rel %.2e, chunking-independent\n", worst);
}

static void test_spring_avx2(void **state)
{
    (void)state;
    const sj_kernels *k = avx2_or_skip();
    const int sizes[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 4097, 20001};
    double worst = 0.0;
    for (int c = 0; c < NCPS; c++) {
        const sj_contact_params *cp = &CPS[c];
        for (size_t t = 0; t < sizeof sizes / sizeof *sizes; t++) {
            const int n = sizes[t];
            pairset s;
            pairset_make(&s, n, 900 + 31 * (uint64_t)c + t, cp);
            unsigned char *st0 = malloc((size_t)n), *st1 = malloc((size_t)n);
            double *fi0 = malloc((size_t)3 * n * sizeof(double));
            double *fi1 = malloc((size_t)3 * n * sizeof(double));
            double *tj0 = malloc((size_t)n * sizeof(double));
            double *tj1 = malloc((size_t)n * sizeof(double));
            double *xr = malloc((size_t)n * sizeof(double));
            assert_true(st0 && st1 && fi0 && fi1 && tj0 && tj1 && xr);
            memcpy(xr, s.xi, (size_t)n * sizeof(double));
            memset(st1, 0xff, (size_t)n);
            for (int p = 0; p < 3 * n; p++) fi1[p] = NAN;
            for (int p = 0; p < n; p++) tj1[p] = NAN;
            sj_pairs_spring_ref(n, s.pi, s.pj, s.a, s.h, s.nx, s.ny, xr, cp, st0, fi0, tj0);
            k->pairs_spring(n, s.pi, s.pj, s.a, s.h, s.nx, s.ny, s.xi, cp, st1, fi1, tj1);
            assert_memory_equal(st1, st0, (size_t)n);
            assert_memory_equal(s.xi, xr, (size_t)n * sizeof(double));
            for (int p = 0; p < n; p++) {
                const double got[4] = {fi1[3 * p], fi1[3 * p + 1], fi1[3 * p + 2], tj1[p]};
                const double want[4] = {fi0[3 * p], fi0[3 * p + 1], fi0[3 * p + 2], tj0[p]};
                for (int m = 0; m < 4; m++) {
                    if (!close_rel(got[m], want[m], 1e-14)) {
                        print_error("params %d n %d pair %d out %d: %.17g vs ref %.17g\n", c, n,
                                    p, m, got[m], want[m]);
                        fail();
                    }
                    worst = fmax(worst, rel_err(got[m], want[m]));
                }
            }
            free(st0); free(st1); free(fi0); free(fi1); free(tj0); free(tj1); free(xr);
            pairset_free(&s);
        }
    }
    print_message("  spring avx2 vs ref: states and xi exact, forces max rel %.2e\n", worst);
}

/* The AVX2 log, reached through the gap kernel: with delta = 0 and h = g > 0, ig = 1/g and
 * L = log(ig) of that double, compared with libm's log(ig). */
static void check_log_sweep(const sj_kernels *k, int n, const double *g, double *worst,
                            double *worst_at)
{
    double *ig = malloc((size_t)n * sizeof(double)), *L = malloc((size_t)n * sizeof(double));
    assert_true(ig && L);
    k->pairs_gap(n, g, 0.0, INFINITY, ig, L);
    for (int p = 0; p < n; p++) {
        assert_true(ig[p] == 1.0 / g[p]);
        double want = log(ig[p]);
        if (!close_rel(L[p], want, 1e-15)) {
            print_error("log(%.17g) = %.17g, libm %.17g (rel %.3g)\n", ig[p], L[p], want,
                        rel_err(L[p], want));
            fail();
        }
        double e = rel_err(L[p], want);
        if (e > *worst) { *worst = e; *worst_at = ig[p]; }
    }
    free(ig); free(L);
}

static void test_vlog_sweep(void **state)
{
    (void)state;
    const sj_kernels *k = avx2_or_skip();
    const int cap = 400000;
    double *g = malloc((size_t)cap * sizeof(double));
    assert_non_null(g);
    int n = 0;
    /* geometric over 1e-300 .. 1e300 (1/g stays normal) */
    for (int q = 0; q < 150000; q++) g[n++] = pow(10.0, -300.0 + 600.0 * q / 149999.0);
    /* the lubrication range g in [delta, h_cut + delta] and beyond to 2 (L < 0 past g = 1) */
    for (int q = 0; q < 100000; q++) g[n++] = DELTA + (2.0 - DELTA) * q / 99999.0;
    /* tiny g (small delta regularisations) */
    for (int q = 0; q < 20000; q++) g[n++] = 1e-16 * pow(1e13, q / 19999.0);
    /* a few ulp around 1 and around 1 +- 10^-j: L tiny, relative accuracy needs exact f */
    for (int q = -2000; q <= 2000; q++) g[n++] = 1.0 + q * 0x1p-52;
    for (int j = 1; j <= 15; j++)
        for (int q = -200; q <= 200; q++) {
            g[n++] = (1.0 + pow(10.0, -j)) * (1.0 + q * 0x1p-52);
            g[n++] = (1.0 - pow(10.0, -j)) * (1.0 + q * 0x1p-52);
        }
    /* the range-reduction boundary: 1/g near 2^e sqrt(1/2) */
    for (int e = -60; e <= 60; e++) {
        double b = ldexp(M_SQRT1_2, e);
        for (int q = -150; q <= 150; q++) g[n++] = 1.0 / (b * (1.0 + q * 0x1p-52));
    }
    assert_true(n <= cap);
    double worst = 0.0, at = 0.0;
    check_log_sweep(k, n, g, &worst, &at);
    print_message("  vector log vs libm: %d arguments, max rel %.2e = %.2f x 2^-52 (at x = "
                  "%.17g)\n", n, worst, worst / 0x1p-52, at);
    free(g);
}

/* ---- dispatch ---------------------------------------------------------------------------- */

static void test_dispatch_entries(void **state)
{
    (void)state;
    const sj_kernels *r = sj_dispatch_ref(), *v = sj_dispatch_avx2(), *d = sj_dispatch();
    assert_ptr_equal(r->pairs_gap, sj_pairs_gap_ref);
    assert_ptr_equal(r->pairs_spring, sj_pairs_spring_ref);
    const char *force = getenv("SJ_FORCE_REF");
    int forced = force && strcmp(force, "1") == 0;
    if (v) {
        assert_ptr_equal(v->pairs_gap, sj_pairs_gap_avx2);
        assert_ptr_equal(v->pairs_spring, sj_pairs_spring_avx2);
    }
    const sj_kernels *want = (!forced && v) ? v : r;
    assert_ptr_equal(d->pairs_gap, want->pairs_gap);
    assert_ptr_equal(d->pairs_spring, want->pairs_spring);
    assert_ptr_equal(d->op_pairs, want->op_pairs); /* the existing entries follow too */
    print_message("  dispatch: %s (SJ_FORCE_REF=%s)\n", sj_dispatch_name(), force ? force : "");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gap_ref_vs_scalar), cmocka_unit_test(test_spring_ref_vs_scalar),
        cmocka_unit_test(test_gap_avx2),          cmocka_unit_test(test_spring_avx2),
        cmocka_unit_test(test_vlog_sweep),        cmocka_unit_test(test_dispatch_entries),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
